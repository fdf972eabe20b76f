"""The HTTP API of ``skyrelay serve`` (FastAPI): orders, vehicles, intents, no-fly zones, the report,
the live WebSocket, and the live page.

Security: every data endpoint, ``/openapi.json`` and the WebSocket want ``Authorization: Bearer T``
(401 otherwise). A browser cannot put a header on the WebSocket handshake, so ``/ws`` also takes the
token as the second of the subprotocols ``["bearer", T]``. The page's static shell (``/``, ``/docs``,
``/static/*``) holds no data and is served without the token - a browser cannot send a header when it
navigates; the page reads the token from the address's ``#token=`` fragment, which never leaves the
browser. No CORS headers are sent: other origins cannot call the API from a browser.

Network Remote ID (ASTM F3411-22a display queries, :mod:`skyrelay.service.remote_id`) is under
``/rid/v2/uss/flights``, behind the same token; its refusals are F3411's ``ErrorResponse``
(``{"message": "..."}``: 400, 401, 404, 413).

Errors are JSON ``{"detail": "..."}``: 422 names the field (``destination.lat: ...``), 404 an unknown
order, 409 a cancel too late, 429/503 with a reason and ``Retry-After`` on overload, and an unexpected
error is a 500 whose detail is one line, never a traceback (:class:`_OneLineErrors`). What a body
may hold is checked by :mod:`skyrelay.service.models` with the world file reader's own checks.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import sys
from pathlib import Path
from typing import Any

from fastapi import Depends, FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles

from skyrelay.service.live import LiveFeed
from skyrelay.service.metrics import CONTENT_TYPE_LATEST, RequestMetrics, exposition, service_registry
from skyrelay.service.models import NoFlyIn, OrderIn
from skyrelay.service.operations import NotCancellable, NotFound, Operations, Overloaded
from skyrelay.service.remote_id import (
    RemoteIdRefusal,
    flight_details,
    parse_recent_positions_duration,
    parse_view,
    search_flights,
)

__all__ = ["create_app", "STATIC", "REMOTE_ID_BASE"]

STATIC = Path(__file__).resolve().parent / "static"
#: where the F3411 Remote ID endpoints live: ``{base}/uss/flights`` as F3411's v2 API appends to a
#: Service Provider's base URL (the InterUSS DSS's v2 base URLs end in ``/rid/v2``)
REMOTE_ID_BASE = "/rid/v2"


class _Unauthorized(Exception):
    pass


def _field(loc) -> str:
    parts = [str(p) for p in loc if p not in ("body", "query", "path")]
    return ".".join(parts) or "body"


def _message(error: dict) -> str:
    """pydantic's message without the "Value error, " it puts before a validator's own words (those of
    the world file's reader, see :mod:`skyrelay.service.models`)."""
    message = str(error.get("msg", "invalid"))
    return message.removeprefix("Value error, ")


def _with_world_limits(schema: dict[str, Any], bounds: tuple[float, ...], depots: int) -> dict[str, Any]:
    """``schema`` (FastAPI's OpenAPI 3.1 document, changed in place) with this world's limits: a
    destination's ``x`` and ``y``, and each ``[x, y]`` of a no-fly footprint, within the bounds (ENU
    metres); an order's ``pickup`` below the number of depots. The models cannot say them (they are
    the same for every world); a client, and a fuzzer generating requests from the schema, can then
    tell a position the world holds. A footprint
    that straddles the bounds is still taken (and clipped, ``"clipped": true``): the limits say what
    the world holds, the 422 is only for a zone wholly outside."""
    xmin, ymin, _zmin, xmax, ymax, _zmax = bounds
    parts = schema.get("components", {}).get("schemas", {})
    axis = {"x": (xmin, xmax), "y": (ymin, ymax)}
    for name, (lo, hi) in axis.items():
        for branch in parts.get("Destination", {}).get("properties", {}).get(name, {}).get("anyOf", []):
            if branch.get("type") == "number":
                branch.update(minimum=lo, maximum=hi)
    pickup = parts.get("OrderIn", {}).get("properties", {}).get("pickup")
    if pickup is not None:
        pickup["maximum"] = depots - 1
    for branch in parts.get("NoFlyIn", {}).get("properties", {}).get("footprint", {}).get("anyOf", []):
        if branch.get("type") == "array":
            branch["minItems"] = 3
            branch["items"] = {"type": "array", "minItems": 2, "maxItems": 2,
                               "prefixItems": [{"type": "number", "minimum": lo, "maximum": hi}
                                               for lo, hi in axis.values()]}
    return schema


def _named(field: str, message: str) -> str:
    """One error of a 422's detail, starting with the field's path: ``field: message``, or the message
    itself where a shared check named the field already (``footprint[1][0] must be finite``), with its
    leaf name made the whole path (``x must be finite`` under ``destination.x``)."""
    if message.startswith(field):
        return message
    leaf = field.rsplit(".", 1)[-1]
    if leaf != field and message.startswith(leaf + " "):
        return field + message[len(leaf):]
    return f"{field}: {message}"


class _OneLineErrors:
    """ASGI middleware: an exception no handler took becomes a 500 ``{"detail": "internal error (T)..."}``
    and one line on stderr naming the request and the error, never a traceback in the log or the answer.

    Pure ASGI rather than an ``Exception`` handler: Starlette's ``ServerErrorMiddleware`` re-raises after
    calling such a handler, and uvicorn then logs the whole traceback. This sits inside Starlette's
    exception middleware, so the API's own errors (401, 404, 409, 422, 429/503) are answered before it
    sees them. A response already under way cannot be replaced; then the connection is closed, as
    Starlette does."""

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = False

        async def watched_send(message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, receive, watched_send)
        except Exception as exc:  # noqa: BLE001 - the one place an unexpected error is turned into a 500
            print(f"skyrelay serve: {scope.get('method')} {scope.get('path')}: {type(exc).__name__}: {exc}",
                  file=sys.stderr)
            if started:
                return
            body = JSONResponse({"detail": f"internal error ({type(exc).__name__}); the service goes on"}, 500)
            await body(scope, receive, send)


def create_app(ops: Operations, token: str, ws_period_s: float = 0.5) -> FastAPI:  # noqa: C901 every route is a closure over ops and the feed, each counted here (FastAPI declares routes so)
    """The ASGI app over ``ops`` with bearer ``token``."""
    feed = LiveFeed(ops, ws_period_s)

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI):
        feed.start()
        yield
        await feed.stop()

    def authorized(header: str | None) -> bool:
        if not header or not header.startswith("Bearer "):
            return False
        return hmac.compare_digest(header[7:].strip().encode(), token.encode())

    async def auth(request: Request) -> None:
        if not authorized(request.headers.get("authorization")):
            raise _Unauthorized()

    async def remote_id_auth(request: Request) -> None:
        """The same token; refused in F3411's ``ErrorResponse`` shape."""
        if not authorized(request.headers.get("authorization")):
            raise RemoteIdRefusal(401, "missing or wrong bearer token (Authorization: Bearer T)")

    app = FastAPI(title="skyrelay serve", version="1", lifespan=lifespan, docs_url=None, redoc_url=None,
                  openapi_url=None, description=__doc__.split("\n\n")[0])
    deps = [Depends(auth)]

    @app.exception_handler(_Unauthorized)
    async def _401(request: Request, exc: _Unauthorized):
        return JSONResponse({"detail": "missing or wrong bearer token (Authorization: Bearer T)"}, 401,
                            headers={"WWW-Authenticate": "Bearer"})

    @app.exception_handler(RequestValidationError)
    async def _422(request: Request, exc: RequestValidationError):
        errors = [{"field": _field(e.get("loc", ())), "message": _message(e)} for e in exc.errors()]
        detail = "; ".join(_named(e["field"], e["message"]) for e in errors)
        return JSONResponse({"detail": detail, "errors": errors}, 422)

    @app.exception_handler(ValueError)
    async def _422v(request: Request, exc: ValueError):
        return JSONResponse({"detail": str(exc), **getattr(exc, "body", {})}, 422)

    @app.exception_handler(NotFound)
    async def _404(request: Request, exc: NotFound):
        return JSONResponse({"detail": str(exc)}, 404)

    @app.exception_handler(NotCancellable)
    async def _409(request: Request, exc: NotCancellable):
        return JSONResponse({"detail": str(exc)}, 409)

    @app.exception_handler(RemoteIdRefusal)
    async def _remote_id(request: Request, exc: RemoteIdRefusal):
        headers = {"WWW-Authenticate": "Bearer"} if exc.status == 401 else None
        return JSONResponse(exc.body(), exc.status, headers=headers)

    @app.exception_handler(Overloaded)
    async def _busy(request: Request, exc: Overloaded):
        return JSONResponse({"detail": str(exc)}, exc.status, headers={"Retry-After": "1"})

    app.add_middleware(_OneLineErrors)
    registry = service_registry(ops)
    app.add_middleware(RequestMetrics, registry=registry)

    # ---- the API ------------------------------------------------------------------------------------
    @app.post("/orders", status_code=201, dependencies=deps, summary="Place an order")
    async def post_order(order: OrderIn) -> dict[str, Any]:
        """In SQLite before the 201, scheduled after it: ``{id, status: "pending", eta_s, chain, ...}``
        (``eta_s`` estimated: see ``skyrelay.service.eta``; ``GET /orders/{id}`` follows the plan)."""
        # on the event loop itself: the receipt is a few milliseconds (a route check and one SQLite
        # transaction), less than the two thread hand-offs of a worker thread cost under load
        d = order.destination
        xy = (d.x, d.y) if d.x is not None else ops.to_enu(d.lat, d.lon)
        return ops.submit(xy, order.pickup, order.priority, order.deadline_s, order.snap)

    @app.get("/orders", dependencies=deps, summary="Every order")
    def get_orders() -> dict[str, Any]:
        return {"now_s": ops.now_s(), "orders": ops.orders()}

    @app.get("/orders/{order_id}", dependencies=deps, summary="One order with its custody chain")
    def get_order(order_id: str) -> dict[str, Any]:
        return ops.order(order_id)

    @app.delete("/orders/{order_id}", dependencies=deps, summary="Cancel an order still at its pickup")
    def delete_order(order_id: str) -> dict[str, Any]:
        return ops.cancel(order_id)

    @app.get("/vehicles", dependencies=deps, summary="Position, mode, battery, parcel and leg of each vehicle")
    def get_vehicles() -> dict[str, Any]:
        return {"now_s": ops.now_s(), "vehicles": ops.vehicles()}

    @app.get("/intents", dependencies=deps, summary="The airspace reservations (intents.geojson)")
    def get_intents() -> dict[str, Any]:
        return ops.intents()

    @app.post("/no-fly", status_code=201, dependencies=deps, summary="Add a no-fly zone, now or for a time window")
    def post_no_fly(zone: NoFlyIn) -> dict[str, Any]:
        """The zone in force now or in its window: ``{replanning, active, start_s, end_s, clipped,
        no_fly}``. A GeoJSON polygon's outer ring is turned into ENU metres and checked there as a
        footprint is (``polygon.coordinates[0]`` names it in a 422)."""
        if zone.footprint is not None:
            ring, where = zone.footprint, "footprint"
        else:
            ring = [list(ops.to_enu(lat, lon)) for lon, lat in zone.polygon.outer_ring()]
            where = "polygon.coordinates[0]"
        window = ops.add_no_fly(ring, zone.floor_m, zone.ceiling_m, zone.id, zone.start_s, zone.end_s,
                                shape_field=where)
        return {**window, "no_fly": ops.world()["no_fly"]}

    @app.get("/report", dependencies=deps, summary="report.json so far")
    def get_report() -> dict[str, Any]:
        return ops.report()

    @app.get("/world", dependencies=deps, summary="What the live page draws (ENU metres)")
    def get_world() -> dict[str, Any]:
        return ops.world()

    @app.get("/metrics", dependencies=deps, summary="The run's counters, Prometheus text format")
    def get_metrics() -> Response:
        """``GET /report``'s totals, orders by status, vehicles and the API's request latency (see
        ``skyrelay.service.metrics``)."""
        return Response(exposition(registry), media_type=CONTENT_TYPE_LATEST)

    # ---- network Remote ID (ASTM F3411-22a Service Provider, skyrelay.service.remote_id) -------------
    rid = [Depends(remote_id_auth)]

    @app.get(f"{REMOTE_ID_BASE}/uss/flights", dependencies=rid, summary="Remote ID: the flights in a view (F3411)")
    def get_remote_id_flights(view: str | None = None, recent_positions_duration: str | None = None) -> dict[str, Any]:
        """F3411 ``GetFlightsResponse`` for ``view=lat1,lng1,lat2,lng2`` (degrees; diagonal at most 7 km,
        else 413) with the positions of the last ``recent_positions_duration`` seconds (0..60)."""
        asked = parse_view(view)
        duration_s = parse_recent_positions_duration(recent_positions_duration)
        return search_flights(ops.remote_id_snapshot(), asked, duration_s)

    @app.get(f"{REMOTE_ID_BASE}/uss/flights/{{flight_id}}/details", dependencies=rid,
             summary="Remote ID: one flight's details (F3411)")
    def get_remote_id_flight_details(flight_id: str) -> dict[str, Any]:
        return flight_details(ops.remote_id_snapshot(), flight_id)

    limited: dict[str, Any] = {}

    @app.get("/openapi.json", dependencies=deps, include_in_schema=False)
    def openapi() -> dict[str, Any]:
        if not limited:
            limited.update(_with_world_limits(app.openapi(), ops.bounds(), ops.depot_count()))
        return limited

    @app.websocket("/ws")
    async def ws(websocket: WebSocket) -> None:
        protocols = [p.strip() for p in websocket.headers.get("sec-websocket-protocol", "").split(",") if p.strip()]
        by_protocol = len(protocols) == 2 and protocols[0] == "bearer" and authorized(f"Bearer {protocols[1]}")
        if not (by_protocol or authorized(websocket.headers.get("authorization"))):
            await websocket.send_denial_response(Response(status_code=401, headers={"WWW-Authenticate": "Bearer"}))
            return
        await websocket.accept(subprotocol="bearer" if by_protocol else None)
        q = feed.subscribe()

        async def pump() -> None:
            with contextlib.suppress(WebSocketDisconnect, RuntimeError):
                while True:
                    await websocket.send_json(await q.get())

        sender = asyncio.get_running_loop().create_task(pump())
        try:  # read too, so that a client's close is answered at once
            while (await websocket.receive())["type"] != "websocket.disconnect":
                pass
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            sender.cancel()
            feed.unsubscribe(q)

    # ---- the page's shell (no data in it; see the module docstring) ---------------------------------
    @app.get("/", include_in_schema=False)
    def page() -> FileResponse:
        return FileResponse(STATIC / "index.html")

    @app.get("/docs", include_in_schema=False)
    def docs() -> FileResponse:
        return FileResponse(STATIC / "docs.html")

    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    return app
