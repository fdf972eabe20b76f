"""What a run delivered, as an operator reads it: the report's ``throughput`` and ``eta`` blocks (issue 23
item 5), from the store's rows and events alone.

``throughput``:

* ``parcels_per_hour``: parcels delivered over the delivery window, from the first order's arrival to
  the last delivery, times 3,600. An order's arrival is its ``order-received`` event (an order through
  the service's intake, ``POST /orders``); a parcel known when the run was planned (the demo's batch,
  ``skyrelay dispatch``) arrives at the run's first take-off. Choice: the window ends at the last
  delivery, not at the run's end, so a run that idles after its work does not dilute the rate;
* ``delivery_s_p50`` / ``delivery_s_p95``: each delivered parcel's arrival to its delivery, seconds;
* ``drones``, ``drones_flown`` (those that flew at least once) and ``drone_busy``: the fleet's flight
  seconds over (drones x the flown makespan), a fraction;
* ``holds_s``: the ground holds, seconds in all (the take-offs the airspace delayed).

``eta``: the ETA each order's 201 gave (``order-received`` ``eta_s``) against its delivery, for the
delivered orders that had one: ``orders``, the relative error ``|delivered - eta| / (eta - received)``
(the issue's measure: 0 is exact, 1 is off by as long as it was promised to take) at ``error_p50`` and
``error_p95``, and the lateness ``delivered - eta`` (seconds, negative when early) at ``late_s_p50``
and ``late_s_p95``; None without such orders. Only the first ETA is measured: the later ones the
service answers (``GET /orders/{id}``) are read from the plan and not recorded.

Percentiles are numpy's (linear between the closest ranks); every figure is None where nothing was
counted. Times are seconds on the vehicles' clock, as the store has them.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from fleet.dispatch.store import EventRow, JobRow

__all__ = ["throughput_figures", "eta_figures", "arrivals"]

Flight = tuple[float, float, str]  # (take-off s, end s, "job.index")


def arrivals(jobs: Mapping[str, JobRow], events: Iterable[EventRow], run_start_s: float | None) -> dict[str, float]:
    """When each parcel arrived (s): its ``order-received`` event, else the run's first take-off
    (``run_start_s``; a parcel with neither is left out)."""
    received = {e.job: float(e.t_s) for e in events if e.kind == "order-received" and e.job is not None
                and e.t_s is not None}
    out = {}
    for jid in jobs:
        at = received.get(jid, run_start_s)
        if at is not None:
            out[jid] = at
    return out


def throughput_figures(jobs: Mapping[str, JobRow], arrived: Mapping[str, float],
                       flights: Mapping[str, Sequence[Flight]], n_drones: int, flown_s: float | None,
                       holds_s: float) -> dict[str, Any]:
    """The ``throughput`` block (module docstring); ``flights`` by drone, ``flown_s`` the flown makespan."""
    done = {jid: j.delivered_at_s for jid, j in jobs.items()
            if j.status == "delivered" and j.delivered_at_s is not None and jid in arrived}
    delivery = [done[jid] - arrived[jid] for jid in done]
    start = min(arrived.values(), default=None)
    end = max(done.values(), default=None)
    window = (end - start) if start is not None and end is not None else None
    flight_s = sum(b - a for fs in flights.values() for a, b, _ in fs)
    busy = flight_s / (n_drones * flown_s) if n_drones and flown_s else None
    return {"parcels_per_hour": len(done) / window * 3600.0 if window else None,
            "window_s": window,
            "delivery_s_p50": _percentile(delivery, 50), "delivery_s_p95": _percentile(delivery, 95),
            "drones": n_drones, "drones_flown": sum(1 for fs in flights.values() if fs),
            "drone_busy": busy, "holds_s": holds_s}


def eta_figures(jobs: Mapping[str, JobRow], events: Iterable[EventRow]) -> dict[str, Any] | None:
    """The ``eta`` block (module docstring), or None when no delivered order had an ETA."""
    errors, late = [], []
    for e in events:
        if e.kind != "order-received" or e.job is None or e.t_s is None:
            continue
        job, eta = jobs.get(e.job), e.data.get("eta_s")
        if job is None or job.status != "delivered" or job.delivered_at_s is None or eta is None:
            continue
        late.append(job.delivered_at_s - eta)
        if eta > e.t_s:
            errors.append(abs(job.delivered_at_s - eta) / (eta - e.t_s))
    if not late:
        return None
    return {"orders": len(late), "error_p50": _percentile(errors, 50), "error_p95": _percentile(errors, 95),
            "late_s_p50": _percentile(late, 50), "late_s_p95": _percentile(late, 95)}


def _percentile(values: Sequence[float], q: float) -> float | None:
    return float(np.percentile(np.asarray(values, dtype=float), q)) if len(values) else None
