"""Lower bounds on the makespan (s), so every schedule can be quoted as a gap to the bound.

Three families, all valid whatever the order or the drone choice:

* **Chain**: a job cannot finish before its release plus, for each operation, the fastest option's
  round trip (handoff "home") or the fastest time to put the parcel down (handoff "dropped"; the last
  operation counts in full).
* **Load and energy** of a group of stations S: the operations whose every option is based in S must be
  flown by S's ``n`` drones. Flight time: ``sum(min time) <= n F``. Energy: a drone starts full (C),
  drains ``e`` per operation and regains at most ``rate`` per second idle, so over the makespan
  ``sum(e) + rate * sum(time) <= n (C + rate F)``, i.e. ``F >= (sum(min(e + rate time)) / n - C) / rate``.
  The groups are the option sets of the operations (the depot's cell is the one that binds at k = 1).
* **Pairs**: two jobs whose first operations compete for the same drone. For a pair, every choice of
  homes for the two first operations is tried: on different drones they run in parallel, on the one
  drone of a station one after the other (in the better order); each job then needs at least the rest
  of its chain. The pair's makespan is at least the best of these (battery ignored, which only
  relaxes). Only the jobs whose chain is within the largest first-operation time of the best bound so
  far are paired, so this stays cheap.
"""

from __future__ import annotations

import numpy as np

from fleet.jobs import OperationTable

__all__ = ["lower_bound", "chain_bound", "load_bound", "pair_bound"]


def _chains(table: OperationTable, handoff: str) -> tuple[np.ndarray, np.ndarray]:
    """Per job: release + the shortest chain (s), and the same without the first operation."""
    chain = np.zeros(len(table.jobs))
    tail = np.zeros(len(table.jobs))
    for j in range(len(table.jobs)):
        last = table.first[j] + table.count[j] - 1
        for o in range(table.first[j], last + 1):
            lo, hi = table.opt_ptr[o], table.opt_ptr[o + 1]
            step = float(table.opt_drop[lo:hi].min() if handoff == "dropped" and o < last
                         else table.opt_time[lo:hi].min())
            chain[j] += step
            if o > table.first[j]:
                tail[j] += step
        chain[j] += float(table.release[j])
    return chain, tail


def chain_bound(table: OperationTable, handoff: str = "home") -> float:
    chain, _ = _chains(table, handoff)
    return float(chain.max(initial=0.0))


def _first_op_span(table: OperationTable, o: int, handoff: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lo, hi = table.opt_ptr[o], table.opt_ptr[o + 1]
    busy = table.opt_time[lo:hi]
    done = table.opt_drop[lo:hi] if handoff == "dropped" and table.count[table.op_job[o]] > 1 else busy
    return table.opt_station[lo:hi], busy, done


def pair_bound(table: OperationTable, handoff: str = "home", floor: float = 0.0) -> float:
    chain, tail = _chains(table, handoff)
    if len(chain) < 2:
        return 0.0
    widest = max(float(table.opt_time[table.opt_ptr[table.first[j]]: table.opt_ptr[table.first[j] + 1]].max())
                 for j in range(len(chain)))
    floor = max(floor, float(chain.max()))
    cand = [j for j in np.argsort(-chain) if chain[j] > floor - widest][:60]
    drones = np.diff(table.drone_ptr)
    best = 0.0
    for x, a in enumerate(cand):
        sa, ba, da = _first_op_span(table, table.first[a], handoff)
        ra, ta = float(table.release[a]), float(tail[a])
        for b in cand[x + 1:]:
            sb, bb, db = _first_op_span(table, table.first[b], handoff)
            rb, tb = float(table.release[b]), float(tail[b])
            pair = np.inf
            for i in range(len(sa)):
                end_a = ra + da[i] + ta
                for k in range(len(sb)):
                    end_b = rb + db[k] + tb
                    if sa[i] != sb[k] or drones[sa[i]] > 1:
                        v = max(end_a, end_b)
                    else:  # one drone flies both first operations, one after the other
                        a_first = max(end_a, max(rb, ra + ba[i]) + db[k] + tb)
                        b_first = max(end_b, max(ra, rb + bb[k]) + da[i] + ta)
                        v = min(a_first, b_first)
                    pair = min(pair, v)
                    if pair <= best:
                        break
                if pair <= best:
                    break
            best = max(best, pair)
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
    """The largest of the chain, load-and-energy and pair bounds (s)."""
    base = max(chain_bound(table, handoff), load_bound(table))
    return max(base, pair_bound(table, handoff, base))
