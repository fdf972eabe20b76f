"""The HTTP API of ``skyrelay serve`` (FastAPI): orders, vehicles, intents, no-fly zones, the report,
the live WebSocket, and the live page.

Security: every data endpoint, ``/openapi.json`` and the WebSocket want ``Authorization: Bearer T``
(401 otherwise). A browser cannot put a header on the WebSocket handshake, so ``/ws`` also takes the
token as the second of the subprotocols ``["bearer", T]``. The page's static shell (``/``, ``/docs``,
``/static/*``) holds no data and is served without the token - a browser cannot send a header when it
navigates; the page reads the token from the address's ``#token=`` fragment, which never leaves the
browser. No CORS headers are sent: other origins cannot call the API from a browser.

Errors are JSON ``{"detail": "..."}``: 422 names the field (``destination.lat: ...``), 404 an unknown
order, 409 a cancel too late, 429/503 with a reason and ``Retry-After`` on overload, and an unexpected
error is a 500 whose detail is one line, never a traceback.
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
from skyrelay.service.models import NoFlyIn, OrderIn
from skyrelay.service.operations import Conflict, NotFound, Operations, Overloaded

__all__ = ["create_app", "STATIC"]

STATIC = Path(__file__).resolve().parent / "static"


class _Unauthorized(Exception):
    pass


def _field(loc) -> str:
    parts = [str(p) for p in loc if p not in ("body", "query", "path")]
    return ".".join(parts) or "body"


def create_app(ops: Operations, token: str, ws_period_s: float = 0.5) -> FastAPI:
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

    app = FastAPI(title="skyrelay serve", version="1", lifespan=lifespan, docs_url=None, redoc_url=None,
                  openapi_url=None, description=__doc__.split("\n\n")[0])
    deps = [Depends(auth)]

    @app.exception_handler(_Unauthorized)
    async def _401(request: Request, exc: _Unauthorized):
        return JSONResponse({"detail": "missing or wrong bearer token (Authorization: Bearer T)"}, 401,
                            headers={"WWW-Authenticate": "Bearer"})

    @app.exception_handler(RequestValidationError)
    async def _422(request: Request, exc: RequestValidationError):
        errors = [{"field": _field(e.get("loc", ())), "message": e.get("msg", "invalid")} for e in exc.errors()]
        detail = "; ".join(f"{e['field']}: {e['message']}" for e in errors)
        return JSONResponse({"detail": detail, "errors": errors}, 422)

    @app.exception_handler(ValueError)
    async def _422v(request: Request, exc: ValueError):
        return JSONResponse({"detail": str(exc)}, 422)

    @app.exception_handler(NotFound)
    async def _404(request: Request, exc: NotFound):
        return JSONResponse({"detail": str(exc)}, 404)

    @app.exception_handler(Conflict)
    async def _409(request: Request, exc: Conflict):
        return JSONResponse({"detail": str(exc)}, 409)

    @app.exception_handler(Overloaded)
    async def _busy(request: Request, exc: Overloaded):
        return JSONResponse({"detail": str(exc)}, exc.status, headers={"Retry-After": "1"})

    @app.exception_handler(Exception)
    async def _500(request: Request, exc: Exception):
        print(f"skyrelay serve: {request.method} {request.url.path}: {type(exc).__name__}: {exc}", file=sys.stderr)
        return JSONResponse({"detail": f"internal error ({type(exc).__name__}); the service goes on"}, 500)

    # ---- the API ------------------------------------------------------------------------------------
    @app.post("/orders", status_code=201, dependencies=deps, summary="Place an order")
    async def post_order(order: OrderIn) -> dict[str, Any]:
        """In SQLite before the 201, scheduled after it: ``{id, status: "pending", eta_s, chain, ...}``
        (``eta_s`` estimated: see ``skyrelay.service.eta``; ``GET /orders/{id}`` follows the plan)."""
        # on the event loop itself: the receipt is a few milliseconds (a route check and one SQLite
        # transaction), less than the two thread hand-offs of a worker thread cost under load
        d = order.destination
        xy = (d.x, d.y) if d.x is not None else ops.to_enu(d.lat, d.lon)
        return ops.submit(xy, order.pickup, order.priority, order.deadline_s)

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
        if zone.footprint is not None:
            ring = [[float(p[0]), float(p[1])] for p in zone.footprint]
        else:
            ring = [list(ops.to_enu(p[1], p[0])) for p in zone.polygon.coordinates[0]]
        window = ops.add_no_fly(ring, zone.floor_m, zone.ceiling_m, zone.id, zone.start_s, zone.end_s)
        return {**window, "no_fly": ops.world()["no_fly"]}

    @app.get("/report", dependencies=deps, summary="report.json so far")
    def get_report() -> dict[str, Any]:
        return ops.report()

    @app.get("/world", dependencies=deps, summary="What the live page draws (ENU metres)")
    def get_world() -> dict[str, Any]:
        return ops.world()

    @app.get("/openapi.json", dependencies=deps, include_in_schema=False)
    def openapi() -> dict[str, Any]:
        return app.openapi()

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
