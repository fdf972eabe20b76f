"""Lower bounds on the makespan (s), so every schedule can be quoted as a gap to the bound.

Two families, both valid whatever the order or the drone choice:

* **Chain**: a job cannot finish before its release plus, for each operation, the fastest option's
  round trip (handoff "home") or the fastest time to put the parcel down (handoff "dropped"; the last
  operation counts in full).
* **Load and energy** of a group of stations S: the operations whose every option is based in S must be
  flown by S's ``n`` drones. Flight time: ``sum(min time) <= n F``. Energy: a drone starts full (C),
  drains ``e`` per operation and regains at most ``rate`` per second idle, so over the makespan
  ``sum(e) + rate * sum(time) <= n (C + rate F)``, i.e. ``F >= (sum(min(e + rate time)) / n - C) / rate``.
  The groups are the option sets of the operations (the depot's cell is the one that binds at k = 1).
"""

from __future__ import annotations

import numpy as np

from fleet.jobs import OperationTable

__all__ = ["lower_bound", "chain_bound", "load_bound"]


def chain_bound(table: OperationTable, handoff: str = "home") -> float:
    best = 0.0
    for j in range(len(table.jobs)):
        total = float(table.release[j])
        last = table.first[j] + table.count[j] - 1
        for o in range(table.first[j], last + 1):
            lo, hi = table.opt_ptr[o], table.opt_ptr[o + 1]
            if handoff == "dropped" and o < last:
                total += float(table.opt_drop[lo:hi].min())
            else:
                total += float(table.opt_time[lo:hi].min())
        best = max(best, total)
    return best


def load_bound(table: OperationTable) -> float:
    sets: dict[frozenset, None] = {}
    op_sets = []
    for o in range(table.n_ops):
        s = frozenset(table.opt_station[table.opt_ptr[o]: table.opt_ptr[o + 1]].tolist())
        op_sets.append(s)
        sets[s] = None
    rate, cap = table.charge_rate, table.capacity_s
    drones = np.diff(table.drone_ptr)
    best = 0.0
    min_time = np.array([table.opt_time[table.opt_ptr[o]: table.opt_ptr[o + 1]].min() for o in range(table.n_ops)])
    min_work = np.array([(table.opt_energy[table.opt_ptr[o]: table.opt_ptr[o + 1]]
                          + rate * table.opt_time[table.opt_ptr[o]: table.opt_ptr[o + 1]]).min()
                         for o in range(table.n_ops)])
    for group in sets:
        inside = np.array([s <= group for s in op_sets])
        n = float(drones[list(group)].sum())
        best = max(best, float(min_time[inside].sum()) / n,
                   (float(min_work[inside].sum()) / n - cap) / rate)
    return best


def lower_bound(table: OperationTable, handoff: str = "home") -> float:
    """The larger of the chain and the load-and-energy bounds (s)."""
    return max(chain_bound(table, handoff), load_bound(table))
