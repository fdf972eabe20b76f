"""Orders as they arrive: in SQLite at once, scheduled after, in batches, by a thread of their own.

``POST /orders`` must answer within milliseconds while the dispatcher's loop may be busy for a second
planning a leg or re-scheduling. So :meth:`Intake.receive` only checks the order (a vehicle can come
down to its destination: no building or no-fly zone of the world in force covers it, grown by the drone's
radius and the clearance, :func:`planner.free_space.ground_defect`; and it has a chain of legs through
the cells, each within a charge: the check the operation table makes), writes it
to the run's SQLite file as an ``order-received`` event (destination, pickup, priority, ``deadline_s``,
the first ETA; one transaction, committed before it returns) and queues it. The intake's thread hands
the queued orders to the dispatcher in batches (:meth:`fleet.dispatch.Dispatcher.submit_all`: one table
extension and one re-schedule per batch) and waits for each batch before the next, so that the
dispatcher's loop, which also flies the fleet, is never handed more than ``batch_max`` at once.

Durable means: an order is in the file from its 201 on; until the dispatcher has added it (a ``jobs``
row) it is *received*. A service killed in between finds, on ``--resume``, the received orders that
have no job and schedules them (:meth:`Intake.start`). An order the dispatcher refuses all the same (a
leg its own legs model finds too long) gets an ``order-refused`` event and the status ``cancelled``
with the reason; one cancelled before it was handed over gets an ``order-cancelled`` event.

Overload: more than ``max_waiting`` received orders not yet scheduled is a 429 (retry later); an
intake thread that has died or a batch the dispatcher has not answered for ``stall_s`` is a 503.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import wait
from typing import Any

from fleet.dispatch import Dispatcher, DispatchStore, ReadModel
from fleet.errors import FleetError
from fleet.jobs import Job
from planner.free_space import ground_defect
from planner.problem import DEFAULT_DRONE_RADIUS_M
from skyrelay.service.eta import QueueEstimate, order_legs

__all__ = ["Intake", "Overloaded", "Refused"]


class Overloaded(Exception):
    """Too much at once (HTTP 429) or the scheduler not answering (HTTP 503); ``str`` is the reason."""

    def __init__(self, reason: str, status: int = 429) -> None:
        super().__init__(reason)
        self.status = status


class Refused(ValueError):
    """An order that cannot be flown (HTTP 422 naming the field); ``body``: more fields of the answer
    (``nearest``: the free drop point nearest a refused destination)."""

    def __init__(self, reason: str, body: dict[str, Any] | None = None) -> None:
        super().__init__(reason)
        self.body = body or {}


class Intake:
    """See the module docstring. ``clock()``: seconds on the vehicles' clock."""

    def __init__(self, dispatcher: Dispatcher, clock: Callable[[], float], batch_max: int = 25,
                 max_waiting: int = 1000, stall_s: float = 60.0) -> None:
        self.d, self.clock = dispatcher, clock
        self.batch_max, self.max_waiting, self.stall_s = batch_max, max_waiting, stall_s
        self.store = DispatchStore.open(dispatcher.db_path)  # its own connection: receipts do not wait for reads
        self._lock = threading.Condition()
        self.received: dict[str, dict[str, Any]] = {}  # every order that came through the API
        self.waiting: deque[str] = deque()  # received, not yet handed to the dispatcher
        self.handing: set[str] = set()  # handed over, not yet answered
        self.closed: dict[str, str] = {}  # id -> reason: refused or cancelled before it was handed over
        self._batch_since: float | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        rm = dispatcher.read_model
        self.graph = rm.order_legs.station_graph(rm.model)  # straight legs: a planner's would take seconds here
        self.queue = QueueEstimate(lambda: dispatcher.read_model, DispatchStore.open(dispatcher.db_path))
        jobs = self.store.jobs()
        self._next = 0
        self._taken = set(jobs)
        for e in self.store.events("order-received"):
            self.received[e.job] = {k: e.data.get(k) for k in ("destination", "pickup", "priority", "deadline_s",
                                                                "eta_s", "legs_s")} | {"received_at_s": e.t_s}
            self._taken.add(e.job)
        for kind in ("order-refused", "order-cancelled"):
            for e in self.store.events(kind):
                if e.job in self.received and e.job not in jobs:
                    self.closed[e.job] = e.data.get("reason", kind)
        self.waiting.extend(oid for oid in self.received if oid not in jobs and oid not in self.closed)

    # ---- the thread -------------------------------------------------------------------------------
    def start(self) -> None:
        """Start scheduling (first the orders a killed service had received and not scheduled)."""
        self._thread = threading.Thread(target=self._run, name="intake", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        with self._lock:
            self._lock.notify_all()
        if self._thread is not None:
            self._thread.join(10.0)
        self.store.close()
        self.queue.store.close()

    def _run(self) -> None:
        refreshed = 0.0
        while not self._stop.is_set():
            with self._lock:
                if not self.waiting:
                    self._lock.wait(1.0)
                batch = [self.waiting.popleft() for _ in range(min(self.batch_max, len(self.waiting)))]
                self.handing.update(batch)
                self._batch_since = time.monotonic() if batch else None
                jobs = [self.job(oid) for oid in batch]
            if batch:
                futures = dict(zip(batch, self.d.submit_all(jobs), strict=True))
                while not self._stop.is_set() and wait(futures.values(), timeout=0.5).not_done:
                    pass
                for oid, f in futures.items():
                    if f.done() and f.exception() is not None:
                        self._close(oid, "order-refused", f"refused by the scheduler: {f.exception()}")
            if batch and not self._stop.is_set():  # the ETAs below read the turn that added the batch
                self.d.next_read_model(5.0)
            if batch or time.monotonic() - refreshed > 5.0:  # the drones' queue ends, for the next ETAs
                self.queue.refresh()
                refreshed = time.monotonic()
            with self._lock:
                self.handing.difference_update(batch)
                self._batch_since = None

    def job(self, oid: str) -> Job:
        r = self.received[oid]
        depot = self.d.read_model.model.depots[r["pickup"]]
        return Job(oid, tuple(r["destination"]), depot.id, int(r["priority"]))

    # ---- the API's side ---------------------------------------------------------------------------
    def receive(self, destination: tuple[float, float], pickup: int, priority: int,
                deadline_s: float | None, snap: bool = False) -> str:
        """Check an order, write it to SQLite, queue it; its id. Raises :class:`Refused` (a destination
        inside a building or a no-fly zone, with the nearest free drop point; no chain of legs reaches
        it) or :class:`Overloaded`. ``snap``: a covered destination is moved to that nearest free point
        instead of refused (the order keeps the point it is flown to)."""
        rm = self.d.read_model
        model = rm.model
        if not 0 <= pickup < len(model.depots):
            raise Refused(f"pickup: no depot {pickup} (the run has {len(model.depots)})")
        self._check_running()
        if len(self.waiting) >= self.max_waiting:
            raise Overloaded(f"{len(self.waiting)} orders are waiting to be scheduled; retry in a few seconds")
        dest = self._drop_point(rm, destination, snap)
        try:
            legs_s, slot_s = order_legs(self.graph, Job("new", dest, model.depots[pickup].id, int(priority)))
        except FleetError as exc:
            raise Refused(f"destination: {str(exc).removeprefix('job new: ')}") from None
        now = self.clock()
        with self._lock:
            self._next += 1
            while f"o{self._next}" in self._taken:
                self._next += 1
            oid = f"o{self._next}"
            self._taken.add(oid)
            start = self.queue.start_s(model.depots[pickup].cell, now, len(self.waiting) + len(self.handing), slot_s)
            eta = round(start + sum(legs_s), 1)
            order = {"destination": list(dest), "pickup": pickup, "priority": int(priority), "deadline_s": deadline_s,
                     "eta_s": eta, "legs_s": [round(t, 1) for t in legs_s]}
            self.store.log("order-received", now, None, oid, **order)  # committed: durable from here on
            self.received[oid] = order | {"received_at_s": now}
            self.waiting.append(oid)
            self._lock.notify_all()
        return oid

    def _drop_point(self, rm: ReadModel, destination: tuple[float, float], snap: bool
                    ) -> tuple[float, float, float]:
        """The ground point (ENU metres) the order is flown to: ``destination``, or with ``snap`` the
        nearest free one when a building or no-fly zone of the world in force covers it (grown by the
        drone's radius and the dispatcher's clearance: the margin the planner keeps at the point above
        it). Raises :class:`Refused` naming the prism and that nearest point."""
        world = rm.world  # the world in force as of the loop's last turn
        margin_m = DEFAULT_DRONE_RADIUS_M + rm.options.clearance_m
        here = (float(destination[0]), float(destination[1]), 0.0)
        if not world.bounds.contains(here):
            return here  # the cells' check names it ("outside every cell")
        defect = ground_defect(world, destination, margin_m)
        if defect is None:
            return here
        if snap and defect.nearest is not None:
            return (defect.nearest[0], defect.nearest[1], 0.0)
        if defect.nearest is None:
            raise Refused(f"destination: {defect.reason}, and no free drop point is near it")
        x, y = defect.nearest
        lat, lon, _ = (float(v) for v in world.to_geodetic([[x, y, 0.0]])[0])
        nearest = {"x": x, "y": y, "lat": round(lat, 7), "lon": round(lon, 7)}
        raise Refused(f"destination: {defect.reason}; the nearest free drop point is ({x:g}, {y:g}) "
                      f'(send "snap": true to deliver there)', {"nearest": nearest})

    def _check_running(self) -> None:
        if self._thread is not None and not self._thread.is_alive() and not self._stop.is_set():
            raise Overloaded("the scheduler has stopped; orders cannot be taken", 503)
        since = self._batch_since
        if since is not None and time.monotonic() - since > self.stall_s:
            raise Overloaded(f"the dispatcher has not scheduled the last batch for {time.monotonic() - since:.0f} s; "
                             "retry later", 503)

    def state(self, oid: str) -> str | None:
        """``"waiting"`` / ``"handing"`` (received, not scheduled yet), ``"closed"``, or None (not an
        order of the API's, or scheduled)."""
        with self._lock:
            if oid in self.closed:
                return "closed"
            if oid in self.handing:
                return "handing"
            return "waiting" if oid in self.waiting else None

    def cancel(self, oid: str) -> bool:
        """Withdraw a received order not yet handed over; False if it has been (or is being) handed over."""
        with self._lock:
            if oid not in self.waiting:
                return False
            self.waiting.remove(oid)
        self._close(oid, "order-cancelled", "cancelled by the operator before it was scheduled")
        return True

    def wait_scheduled(self, oid: str, timeout_s: float) -> None:
        """Until ``oid`` is no longer being handed over (it is scheduled, or refused)."""
        end = time.monotonic() + timeout_s
        while self.state(oid) == "handing" and time.monotonic() < end:
            time.sleep(0.05)
        if self.state(oid) == "handing":
            raise Overloaded("the dispatcher did not schedule the order in time", 503)

    def _close(self, oid: str, kind: str, reason: str) -> None:
        with self._lock:
            self.store.log(kind, self.clock(), None, oid, reason=reason)
            self.closed[oid] = reason
