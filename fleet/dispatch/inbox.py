"""The dispatcher's inbox: what other threads ask of the running loop (new orders, cancels, no-fly
zones, status), queued and carried out by the loop between its turns.

:class:`Inbox` is a base class of :class:`~fleet.dispatch.driver.Dispatcher`; it needs the driver's
``_inbox`` (a :class:`queue.Queue`), ``core``, ``links``, ``_execute``, ``_loop_thread`` and
``_intents_document``. Every request carries a :class:`~concurrent.futures.Future` that the loop completes
with the answer or the core's error, so a caller in another thread (the HTTP service) waits on its own
request only.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Sequence
from concurrent.futures import Future

from fleet.dispatch.events import CancelOrder, NewOrder, NewOrders, NoFly, Notify
from fleet.jobs import Job
from planner import Prism

__all__ = ["Inbox"]


class Inbox:
    """Requests from other threads to the dispatcher's loop (see the module docstring)."""

    def submit(self, job: Job, timeout_s: float = 30.0) -> str:
        """Add an order to the running plan (from any thread); returns its id once it is scheduled.
        Raises the core's error (duplicate id, destination outside the cells)."""
        return self._ask("order", job, timeout_s)

    def submit_all(self, jobs: Sequence[Job]) -> list[Future]:
        """Add orders to the running plan together, without waiting (from any thread): one future per
        job, its id once it is scheduled or the core's error. Orders waiting together in the inbox are
        added in one go (one table extension and one re-schedule)."""
        futures = []
        for job in jobs:
            f: Future = Future()
            self._inbox.put(("order", job, f))
            futures.append(f)
        return futures

    def add_no_fly(self, zone: Prism, timeout_s: float = 30.0) -> list[str]:
        """A new no-fly zone, now; returns the vehicles asked to re-plan their flight under way."""
        return self._ask("no-fly", zone, timeout_s)

    def lift_no_fly(self, zone: Prism, timeout_s: float = 30.0) -> str:
        """The no-fly zone of ``zone.id`` applies no more (from now on legs are planned without it)."""
        return self._ask("no-fly-lifted", zone, timeout_s)

    def cancel(self, job_id: str, timeout_s: float = 30.0) -> str:
        """Withdraw an order still at its pickup (from any thread); raises
        :class:`~fleet.dispatch.options.DispatchError` for an unknown id or a parcel that has left."""
        return self._ask("cancel", job_id, timeout_s)

    def status(self) -> dict[str, int]:
        """Counts for a live display (:meth:`DispatchCore.status`); all zero before the run."""
        if self.core is None:
            return {}
        if threading.get_ident() == self._loop_thread:
            return self.core.status()
        f: Future = Future()
        self._inbox.put(("status", None, f))
        return f.result(timeout=10.0)

    def _ask(self, kind: str, payload, timeout_s: float):
        f: Future = Future()
        self._inbox.put((kind, payload, f))
        return f.result(timeout=timeout_s)

    def _drain_inbox(self) -> None:
        items = []
        while True:
            try:
                items.append(self._inbox.get_nowait())
            except queue.Empty:
                break
        while items:
            # orders waiting together are added together: one operation table and one re-schedule for
            # them all (a service taking 20 orders a second would otherwise rebuild both for each)
            n = next((i for i, it in enumerate(items) if it[0] != "order"), len(items))
            if n > 1 and self._orders(items[:n]):
                items = items[n:]
                continue
            self._one(*items.pop(0))

    def _orders(self, batch: list) -> bool:
        """Add the orders of ``batch`` in one go; False (nothing added) if any is refused: then each is
        tried on its own, so that only the bad one gets its error."""
        try:
            self._execute(self.core.handle(NewOrders(tuple(job for _, job, _ in batch)), self.links.clock_s()))
        except Exception:  # noqa: BLE001 - refused as a whole (nothing written): one by one instead
            return False
        for _, job, fut in batch:
            fut.set_result(job.id)
        return True

    def _one(self, kind: str, payload, fut: Future) -> None:
        now = self.links.clock_s()
        try:
            if kind == "status":
                fut.set_result(self.core.status())
                return
            if kind == "intents":
                fut.set_result(self._intents_document())
                return
            event = {"order": NewOrder, "cancel": CancelOrder, "no-fly": NoFly,
                     "no-fly-lifted": lambda z: NoFly(z, lifted=True)}[kind](payload)
            actions = self.core.handle(event, now)
            self._execute(actions)
            if kind in ("order", "cancel", "no-fly-lifted"):
                fut.set_result(payload.id if kind != "cancel" else payload)
            else:
                fut.set_result(next(a.data["replanning"] for a in actions
                                    if isinstance(a, Notify) and a.kind == "no-fly-added"))
        except Exception as exc:  # noqa: BLE001 - the caller gets the error, the loop goes on
            fut.set_exception(exc)
