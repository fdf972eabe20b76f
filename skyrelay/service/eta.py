"""The ETA a new order gets in its 201, before the dispatcher has put it into the plan.

``eta_s = start + sum of its legs``, seconds on the vehicles' clock, where

* each **leg**'s time is the operation table's for it (:func:`fleet.jobs.operations_for`: the
  instance's legs model, straight lines at the cruise speed, timed take-off to landing by
  :mod:`fleet.timing` where the instance's legs are timed): from its drone's start at home to the
  parcel put down, of its quickest candidate home; the next leg is taken to start then (a hand-off
  drone waiting for the parcel);
* **start** is when a drone for the first leg is free, from the plan as last read
  (:class:`QueueEstimate`, refreshed after each batch the dispatcher schedules): the end of each
  candidate drone's queue (its flight under way and its pending legs at their planned starts and
  table times), at the earliest now; the orders received before this one and not yet scheduled are
  taken to go first, one per free drone in turn, each holding its drone for this order's first leg's
  round trip.

Once the order is scheduled, its answers give the plan's own ETA
(:meth:`skyrelay.service.Operations.order`).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable

from fleet.dispatch import DispatchStore, ReadModel
from fleet.jobs import Job, StationGraph, operations_for

__all__ = ["QueueEstimate", "order_legs"]


def order_legs(graph: StationGraph, job: Job) -> tuple[list[float], float]:
    """(each leg's time from its start to the drop, s; the first leg's round trip, s) of ``job``;
    raises :class:`fleet.errors.InstanceError` when no chain of legs reaches its destination."""
    ops = operations_for(graph, job)
    first = min(ops[0].options, key=lambda o: o.time_s)
    return [min(o.drop_s for o in op.options) for op in ops], first.time_s


class QueueEstimate:
    """When each drone is free in the plan as last read from the store (see the module docstring).
    ``read_model()``: the dispatcher's read model as last published (its table, job index, cells and
    vehicles); ``store``: a connection of this estimate's own."""

    def __init__(self, read_model: Callable[[], ReadModel], store: DispatchStore) -> None:
        self.read_model, self.store = read_model, store
        self._lock = threading.Lock()
        self.free_s: dict[str, float] = {}  # vehicle -> end of its queue, s

    def refresh(self) -> None:
        rm = self.read_model()
        table, index = rm.table, rm.job_index
        station = {spec.id: spec.station for spec in rm.specs}
        free: dict[str, float] = {}
        for o in self.store.operations(legs=False):
            v, j = o.drone, index.get(o.job)
            if v not in station or j is None or j >= len(table.jobs) or o.status not in ("pending", "active"):
                continue
            op = int(table.first[j]) + int(o.index)
            lo, hi = int(table.opt_ptr[op]), int(table.opt_ptr[op + 1])
            times = [float(table.opt_time[k]) for k in range(lo, hi) if int(table.opt_station[k]) == station[v]]
            if o.status == "active":
                dur = o.leg_duration_s or (times[0] if times else 0.0)
                end = (o.started_at_s or 0.0) + dur
            elif math.isfinite(o.rank):
                end = o.rank + (times[0] if times else 0.0)
            else:
                continue
            free[v] = max(free.get(v, 0.0), end)
        with self._lock:
            self.free_s = free

    def start_s(self, depot_cell: int, now_s: float, ahead: int, slot_s: float) -> float:
        """When the first leg of an order from a depot in ``depot_cell`` may start, with ``ahead``
        orders before it not yet scheduled, each holding a drone ``slot_s`` seconds."""
        rm = self.read_model()
        stations = set(rm.model.cells[depot_cell].stations)
        with self._lock:
            free = sorted(max(now_s, self.free_s.get(s.id, now_s)) for s in rm.specs if s.station in stations)
        if not free:
            return now_s
        rounds, k = divmod(ahead, len(free))
        return free[k] + rounds * slot_s
