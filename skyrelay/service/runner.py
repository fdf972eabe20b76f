"""The service as a running thing: the dispatcher's loop in one thread, uvicorn in another.

:class:`Service` starts both and stops both (``with Service(...) as s:``); ``s.url`` is the API's
address; :func:`serve_until_interrupted` runs one until Ctrl-C (``skyrelay serve``, ``demo --serve``).
The dispatcher must have been built with ``DispatchOptions(serve=True)`` so that it keeps taking orders
when every parcel is done. :func:`load_token` handles ``--token-file``.
"""

from __future__ import annotations

import os
import secrets
import socket
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import uvicorn

from fleet.dispatch import Dispatcher
from planner.plan import planner_names
from skyrelay.service.api import create_app
from skyrelay.service.intake import Intake
from skyrelay.service.nofly import NoFlyWindows
from skyrelay.service.operations import Operations

__all__ = ["Service", "ServiceFailed", "load_token", "TokenError", "serve_until_interrupted"]


class TokenError(ValueError):
    exit_code = 2


class ServiceFailed(RuntimeError):
    """A part of the running service stopped unasked (:meth:`Service.wait`); the message says which and
    why. Exit code 1: the operator's input was fine, the service was not."""

    exit_code = 1


def load_token(path: str | Path | None) -> tuple[str, bool]:
    """(token, generated): the token in ``path``; where the file does not exist (or no path is given) a
    new one, written to ``path`` with mode 0600 when a path is given."""
    if path is not None and Path(path).exists():
        token = Path(path).read_text(encoding="utf-8").strip()
        if len(token) < 16 or any(c.isspace() for c in token):
            raise TokenError(f"{path}: the token must be one word of at least 16 characters")
        return token, False
    token = secrets.token_urlsafe(32)
    if path is not None:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(token + "\n")
    return token, True


class Service:
    """The dispatcher and the HTTP API on ``host:port`` (port 0: a free one)."""

    def __init__(self, dispatcher: Dispatcher, token: str, host: str = "127.0.0.1", port: int = 8080,
                 place_parcel: Callable[[str, list[float]], None] | None = None, ws_period_s: float = 0.5,
                 simulated: bool = False) -> None:
        if not dispatcher.options.serve:
            raise ValueError("the service needs a dispatcher built with DispatchOptions(serve=True)")
        self.d, self.token, self.host, self.port = dispatcher, token, host, port
        self.place_parcel, self.ws_period_s = place_parcel, ws_period_s
        self.simulated = simulated  # the vehicles are a simulator's: Remote ID says so of their flights
        self.ops: Operations | None = None
        self.intake: Intake | None = None
        self.nofly: NoFlyWindows | None = None
        self.report: dict | None = None
        self.error: BaseException | None = None
        self._run_thread: threading.Thread | None = None
        self._http_thread: threading.Thread | None = None
        self._server: uvicorn.Server | None = None
        self._stopping = threading.Event()

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    def start(self, timeout_s: float = 60.0) -> Service:
        """Start the loop, wait for its run record, then the HTTP server; raises if either fails.

        The interpreter's thread switch interval goes down to 1 ms (from 5): the dispatcher's loop and
        the links' readers are busy threads, and each time the HTTP thread waits for the GIL it would
        otherwise wait up to 5 ms, a request doing so a dozen times."""
        sys.setswitchinterval(min(sys.getswitchinterval(), 0.001))
        # the planner's plug-ins are imported here, in the starting thread, not lazily at the first plan
        # in the loop's or a request's thread: CPython 3.11 fails such an import ("AST constructor
        # recursion depth mismatch") when another thread changes the recursion limit meanwhile, and the
        # sampling planners would be missing for the whole run (seen under the API's fuzz test)
        planner_names()
        self._run_thread = threading.Thread(target=self._run, name="dispatcher", daemon=True)
        self._run_thread.start()
        deadline = time.monotonic() + timeout_s
        while self.d.read_model is None and self.error is None and time.monotonic() < deadline:
            time.sleep(0.05)
        if self.error is not None:
            raise self.error
        if self.d.read_model is None:
            raise TimeoutError("the dispatcher did not start in time")
        self.intake = Intake(self.d, self.d.links.clock_s)
        if self.place_parcel is not None:
            self._hook_parcels()
            self._place_waiting()
        self.intake.start()
        self.nofly = NoFlyWindows(self.d, self.d.links.clock_s)
        self.nofly.start()
        self.ops = Operations(self.d, self.intake, self.nofly, simulated=self.simulated)
        sock = socket.socket(socket.AF_INET6 if ":" in self.host else socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((self.host, self.port))
        self.port = sock.getsockname()[1]
        self.d.uss_base_url = self.url  # the USS the run's intents name (F3548 uss_base_url)
        config = uvicorn.Config(create_app(self.ops, self.token, self.ws_period_s), log_level="warning",
                                access_log=False, lifespan="on", ws="websockets-sansio")
        self._server = uvicorn.Server(config)
        self._http_thread = threading.Thread(target=self._server.run, kwargs={"sockets": [sock]}, name="http",
                                             daemon=True)
        self._http_thread.start()
        while not self._server.started and self._http_thread.is_alive() and time.monotonic() < deadline:
            time.sleep(0.02)
        if not self._server.started:
            self.stop()
            raise TimeoutError("the HTTP server did not start")
        return self

    def _place_waiting(self) -> None:
        """On a resume, the parcels of the orders added before and still at their pickup are placed
        again: a service killed between its ``order-added`` write and the placement left none (a drone
        missed its grab three times and the parcel was lost). Placing a parcel that lies on the ground
        moves it to the same spot, so one placed already is unchanged; a parcel that has left its
        pickup is not touched. Read through the intake's own connection, before its thread starts."""
        store, rm = self.intake.store, self.d.read_model
        for oid, job in store.jobs().items():
            c = store.custody(oid)
            if oid not in self.intake.received or job.status != "pending" or (c is not None and c.kind != "depot"):
                continue
            spot = rm.depot_spot(oid)
            if spot is None:
                continue  # not in the loop's first turn: added since, and placed as it was (_hook_parcels)
            try:
                self.place_parcel(oid, list(spot))
            except Exception as exc:  # noqa: BLE001 - as for a new order's parcel
                print(f"skyrelay serve: order {oid}: its parcel was not placed again ({exc})", file=sys.stderr)

    def _hook_parcels(self) -> None:
        """Each API order's parcel is put at its pickup spot when the dispatcher adds the order, in the
        dispatcher's loop before its next turn, so before any drone can fly to it (the spot by
        :meth:`~fleet.dispatch.Dispatcher.order_spot`, which such a callback may ask)."""
        seen, place = self.d.on_event, self.place_parcel

        def on_event(kind: str, data: dict) -> None:
            seen(kind, data)
            oid = data.get("job")
            if kind == "order-added" and oid in self.intake.received:
                try:
                    place(oid, list(self.d.order_spot(oid)))
                except Exception as exc:  # noqa: BLE001 - a drone will miss the grab: the run says so, goes on
                    print(f"skyrelay serve: order {oid}: its parcel was not placed ({exc})", file=sys.stderr)

        self.d.on_event = on_event

    def _run(self) -> None:
        try:
            self.report = self.d.run()
        except BaseException as exc:  # noqa: BLE001 - handed to start()/wait() in the caller's thread
            self.error = exc

    def wait(self, poll_s: float = 0.5) -> None:
        """Serve until the dispatcher's loop ends (interrupt it with :meth:`stop`).

        Raises :class:`ServiceFailed` when a part stops that nobody asked to stop: the dispatcher's loop
        with an exception, or the HTTP server (its thread ended).
        A NaN no-fly vertex once ended the loop: requests hung, then the process stopped its server and
        exited 0 with nothing said. The caller stops the rest (``skyrelay serve`` prints the reason and exits 1)."""
        while self._run_thread is not None and self._run_thread.is_alive():
            if self._stopping.is_set():
                return
            if self._http_thread is not None and not self._http_thread.is_alive():
                raise ServiceFailed("the HTTP server stopped (its thread ended); the dispatcher is stopped too")
            self._run_thread.join(poll_s)
        if self.error is not None and not self._stopping.is_set():
            exc = self.error
            raise ServiceFailed(f"the dispatcher's loop failed: {type(exc).__name__}: {exc}") from exc

    def stop(self) -> None:
        """Stop the HTTP server, the intake, the windows and the loop, and close the run; a second call
        does nothing."""
        if self._stopping.is_set():
            return
        self._stopping.set()
        if self._server is not None:
            self._server.should_exit = True
            if self._http_thread is not None:
                self._http_thread.join(10.0)
        if self.intake is not None:
            self.intake.stop()
        if self.nofly is not None:
            self.nofly.stop()
        self.d.stop()
        if self._run_thread is not None:
            self._run_thread.join(30.0)
        if self.ops is not None:
            self.ops.close()
        self.d.close()

    def __enter__(self) -> Service:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def serve_until_interrupted(service: Service, token: str, generated: bool, token_file: str | None,
                            print_fn: Callable[[str], None] = print) -> None:
    """Start ``service``, print where it is (and the token, once, if it was generated and not written
    to a file), serve until Ctrl-C or the loop ends, then stop everything."""
    service.start()
    try:
        if generated and token_file is None:
            print_fn(f"token (shown once): {token}")
        elif generated:
            print_fn(f"token written to {token_file}")
        print_fn(f"serving on {service.url}/ - live page: {service.url}/#token=<token>, API docs: {service.url}/docs")
        service.wait()
    except KeyboardInterrupt:
        print_fn("stopping")
    finally:
        service.stop()
