"""What other threads ask of the dispatcher's running loop (new orders, cancels, no-fly zones, status,
the intents document), queued and carried out by the loop between its turns.

Two objects, one on each side of the thread boundary, both owned by the
:class:`~fleet.dispatch.driver.Dispatcher`:

* :class:`RequestQueue` (any thread): puts a :class:`Request` and waits on its
  :class:`~concurrent.futures.Future`, which the loop completes with the answer or the core's error, so
  a caller in another thread (the HTTP service) waits on its own request only;
* :class:`RequestHandler` (the loop's thread): carries out what was queued on the
  :class:`~fleet.dispatch.core.DispatchCore` and executes the actions the core returns.

Orders queued together are added together (one operation table and one re-schedule for them all: a
service taking 20 orders a second would otherwise rebuild both for each); if the core refuses the
batch, each order is tried on its own so that only the bad one gets its error.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any

from fleet.dispatch.events import Action, CancelOrder, NewOrder, NewOrders, NoFly, Notify

if TYPE_CHECKING:
    from fleet.dispatch.core import DispatchCore

__all__ = ["RequestKind", "Request", "RequestQueue", "RequestHandler"]


class RequestKind(Enum):
    """What a request asks; its payload in brackets."""

    ORDER = "order"                  # a new order (a Job); answered with its id
    CANCEL = "cancel"                # withdraw an order (its id); answered with the id
    NO_FLY = "no-fly"                # a new no-fly zone (a Prism); answered with the vehicles re-planning
    NO_FLY_LIFTED = "no-fly-lifted"  # a zone that applies no more (a Prism); answered with its id
    STATUS = "status"                # counts for a live display (None); answered with the core's status
    INTENTS = "intents"              # the intents GeoJSON document (None); answered with the document


@dataclass(frozen=True)
class Request:
    """One request: what it asks, its payload, and the future the loop completes."""

    kind: RequestKind
    payload: Any
    answer: Future


class RequestQueue:
    """The thread-safe side: any thread puts requests, the loop takes them (see the module docstring)."""

    def __init__(self) -> None:
        self._queue: queue.Queue[Request] = queue.Queue()
        self._loop_thread: int | None = None

    def serve_from_this_thread(self) -> None:
        """Called by the loop as it starts: requests are carried out in this thread from now on."""
        self._loop_thread = threading.get_ident()

    @property
    def loop_started(self) -> bool:
        """Whether a loop has started taking requests."""
        return self._loop_thread is not None

    def on_loop_thread(self) -> bool:
        """Whether the caller is the loop itself (which must not wait on its own queue)."""
        return threading.get_ident() == self._loop_thread

    def put(self, kind: RequestKind, payload: Any) -> Future:
        """Queue a request without waiting; the returned future holds its answer or the core's error."""
        answer: Future = Future()
        self._queue.put(Request(kind, payload, answer))
        return answer

    def ask(self, kind: RequestKind, payload: Any, timeout_s: float) -> Any:
        """Queue a request and wait up to ``timeout_s`` seconds for its answer (raises the core's error,
        or :class:`TimeoutError` when no loop answered)."""
        return self.put(kind, payload).result(timeout=timeout_s)

    def take_all(self) -> list[Request]:
        """Everything queued now, oldest first (the loop's thread)."""
        taken = []
        while True:
            try:
                taken.append(self._queue.get_nowait())
            except queue.Empty:
                return taken


class RequestHandler:
    """The loop's side: carries requests out on ``core``. ``execute`` carries out the actions the core
    returns, ``clock_s`` reads the vehicles' clock (seconds), ``intents_document`` builds the intents
    GeoJSON (all three the driver's)."""

    def __init__(self, core: DispatchCore, execute: Callable[[list[Action]], None],
                 clock_s: Callable[[], float], intents_document: Callable[[], dict[str, Any]]) -> None:
        self._core = core
        self._execute = execute
        self._clock_s = clock_s
        self._intents_document = intents_document

    def carry_out(self, requests: list[Request]) -> None:
        """Carry out ``requests`` in order, the orders that wait together in one go."""
        pending = list(requests)
        while pending:
            n_orders = next((i for i, r in enumerate(pending) if r.kind is not RequestKind.ORDER), len(pending))
            if n_orders > 1 and self._orders(pending[:n_orders]):
                pending = pending[n_orders:]
                continue
            self._one(pending.pop(0))

    def _orders(self, batch: list[Request]) -> bool:
        """Add the orders of ``batch`` in one go; False (nothing added) if the core refuses any: then each
        is tried on its own."""
        try:
            self._execute(self._core.handle(NewOrders(tuple(r.payload for r in batch)), self._clock_s()))
        except Exception:  # noqa: BLE001 - refused as a whole (nothing written): one by one instead
            return False
        for r in batch:
            r.answer.set_result(r.payload.id)
        return True

    def _one(self, request: Request) -> None:
        try:
            request.answer.set_result(self._answer(request.kind, request.payload))
        except Exception as exc:  # noqa: BLE001 - the caller gets the error, the loop goes on
            request.answer.set_exception(exc)

    def _answer(self, kind: RequestKind, payload: Any) -> Any:
        if kind is RequestKind.STATUS:
            return self._core.status()
        if kind is RequestKind.INTENTS:
            return self._intents_document()
        now_s = self._clock_s()
        if kind is RequestKind.ORDER:
            self._execute(self._core.handle(NewOrder(payload), now_s))
            return payload.id
        if kind is RequestKind.CANCEL:
            self._execute(self._core.handle(CancelOrder(payload), now_s))
            return payload
        if kind is RequestKind.NO_FLY_LIFTED:
            self._execute(self._core.handle(NoFly(payload, lifted=True), now_s))
            return payload.id
        actions = self._core.handle(NoFly(payload), now_s)
        self._execute(actions)
        return next(a.data["replanning"] for a in actions if isinstance(a, Notify) and a.kind == "no-fly-added")
