"""What the service does when a part of it stops unasked (issue 27): :meth:`Service.wait` raises
:class:`ServiceFailed` naming the part and the reason, ``skyrelay serve`` prints it and exits 1. Before,
the loop's thread ended, requests hung, and the process stopped its server and exited 0 saying nothing.

The faults are real ones: an exception out of the dispatcher core's turn (where the NaN vertex's
``GEOSException`` came from), and uvicorn told to exit behind the service's back."""

from __future__ import annotations

import math
import time

import httpx
import pytest
from service_fixtures import TOKEN, running_service

from fleet.dispatch import DispatchError
from fleet.dispatch.events import Tick
from planner import Prism
from skyrelay.service import ServiceFailed, serve_until_interrupted

pytestmark = pytest.mark.timeout(240)
AUTH = {"Authorization": f"Bearer {TOKEN}"}


class _Boom(RuntimeError):
    pass


def _fail_next_turn(svc) -> None:
    """The core's next turn (a :class:`Tick`) raises, in the dispatcher's own thread."""
    core = svc.d.core
    handle = core.handle

    def failing(event, now_s):
        if isinstance(event, Tick):
            raise _Boom("a turn failed (injected)")
        return handle(event, now_s)

    core.handle = failing


def test_a_failed_loop_ends_wait_with_the_reason(tmp_path):
    with running_service(tmp_path) as (svc, _sim):
        with httpx.Client(base_url=svc.url, timeout=10.0) as http:
            assert http.get("/vehicles", headers=AUTH).status_code == 200
        _fail_next_turn(svc)
        with pytest.raises(ServiceFailed, match=r"dispatcher's loop failed: _Boom: a turn failed") as caught:
            svc.wait(poll_s=0.05)
        assert caught.value.exit_code == 1 and isinstance(caught.value.__cause__, _Boom)


def test_serve_until_interrupted_stops_everything_and_passes_the_failure_on(tmp_path):
    """``skyrelay serve`` (and ``demo --serve``) run this; ``skyrelay.cli.main`` prints an error with an
    ``exit_code`` as one line ``skyrelay: error: ...`` and exits with that code (1 here)."""
    printed: list[str] = []
    with running_service(tmp_path, started=False) as (svc, _sim):
        def fail_once_serving(line: str) -> None:
            printed.append(line)
            if line.startswith("serving on"):
                _fail_next_turn(svc)

        with pytest.raises(ServiceFailed) as caught:
            serve_until_interrupted(svc, TOKEN, False, None, fail_once_serving)
        assert any(line.startswith("serving on") for line in printed)
        # the HTTP server is stopped by serve_until_interrupted's own finally: the port no longer answers
        with pytest.raises(httpx.TransportError):
            httpx.get(f"{svc.url}/vehicles", headers=AUTH, timeout=2.0)
    assert caught.value.exit_code == 1 and "_Boom" in str(caught.value)


def test_an_http_server_that_stops_unasked_ends_wait(tmp_path):
    with running_service(tmp_path) as (svc, _sim):
        svc._server.should_exit = True  # as a crash of uvicorn's loop would: its thread ends
        started = time.monotonic()
        with pytest.raises(ServiceFailed, match="HTTP server stopped"):
            svc.wait(poll_s=0.05)
        assert time.monotonic() - started < 30.0


def test_a_change_the_loop_cannot_apply_is_refused_and_the_loop_goes_on(tmp_path):
    """Past the API's checks (a caller of ``Dispatcher.add_no_fly`` itself): a NaN vertex is refused
    with its reason before the world changes, and the loop keeps serving."""
    with running_service(tmp_path) as (svc, _sim):
        before = [z.id for z in svc.d.core.world.no_fly]
        with pytest.raises(DispatchError, match=r"no-fly zone 'bad': the footprint has a coordinate that is not"):
            svc.d.add_no_fly(Prism.polygon([[0, 0], [math.nan, 5], [5, 5]], 0, 100, id="bad"), timeout_s=20.0)
        with pytest.raises(DispatchError, match=r"no-fly zone 'bow': the footprint is not simple"):
            svc.d.add_no_fly(Prism.polygon([[0, 0], [50, 50], [50, 0], [0, 50]], 0, 100, id="bow"), timeout_s=20.0)
        assert [z.id for z in svc.d.core.world.no_fly] == before
        ok = Prism.polygon([[0, 145], [12, 145], [12, 158]], 0, 15, id="ok")
        assert svc.d.add_no_fly(ok, timeout_s=20.0) == []
        with httpx.Client(base_url=svc.url, timeout=10.0) as http:
            assert "ok" in [z["id"] for z in http.get("/world", headers=AUTH).json()["no_fly"]]
        assert svc.error is None and svc._run_thread.is_alive()
