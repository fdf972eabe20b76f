"""``skyrelay serve``: the dispatcher as a long-running service with an HTTP API and a live page.

Modules by concern (imports flow down this list):

* :mod:`~skyrelay.service.runner` - :class:`Service`, the dispatcher's loop and uvicorn in their threads;
  :func:`load_token`;
* :mod:`~skyrelay.service.api` - the FastAPI app: routes, the bearer token, errors, the page's shell;
* :mod:`~skyrelay.service.live` - the WebSocket's feed (vehicles at 2 Hz as changes, store events, alerts);
* :mod:`~skyrelay.service.metrics` - ``GET /metrics``: the report's counters for Prometheus;
* :mod:`~skyrelay.service.models` - request bodies;
* :mod:`~skyrelay.service.operations` - reads from the run's store and the links, changes through the
  dispatcher's request queue;
* :mod:`~skyrelay.service.remote_id` - network Remote ID (ASTM F3411-22a display answers), pure.

The live page is ``static/`` (a canvas drawn by ``live.js`` in one animation loop: no library, no tiles,
nothing from the internet).
"""

from skyrelay.service.api import create_app
from skyrelay.service.operations import Operations
from skyrelay.service.runner import Service, ServiceFailed, TokenError, load_token, serve_until_interrupted

__all__ = ["Service", "ServiceFailed", "Operations", "create_app", "load_token", "TokenError",
           "serve_until_interrupted"]
