"""Who flies which operation, and in what order, once the run has started: insertion and local search.

The first plan is the scheduler's (:func:`fleet.schedulers.solve`, GA with local search by default):
each operation's drone and its planned start, which becomes its ``rank`` in the drone's queue. During
the run the plan changes twice over: a drone fails (its operations need new drones) and an order arrives
(its operations need drones at all). Both go through :func:`replan_queues`:

1. operations done or under way are **frozen**: their drones are busy until their estimated end;
2. every operation without a drone is **inserted**, in job order, where it ends the estimated plan
   soonest (each candidate drone of its stations tried at the end of its queue; where nothing in the
   plan waits for it, as for a new order's legs, its end is read off the plan's estimate rather than
   simulating the plan again for each candidate: the same result, in a fraction of the time);
3. a **local search** then moves each movable operation to another candidate drone while that lowers the
   estimated makespan, or keeps it and lowers the sum of the operations' ends (bounded passes and, if
   asked, a bounded number of moves tried; first improvement). Insertion compares the same pair.

The estimate (:func:`simulate`) is list scheduling: a drone flies its queue in rank order, an operation
starts when its drone is free and its job's previous operation has ended, and lasts the operation
table's time for that drone's station (the legs' model, :class:`fleet.legs.LegSource`). Battery
charging between flights is left out of the estimate (each leg is feasible on a full charge by
construction of the table; the vehicles' own batteries, not the estimate, decide in flight). The
estimated starts become the new ranks, so every queue is in an order consistent with the jobs'
precedence and no two drones can wait on each other.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping

from fleet.dispatch.store import ENDED, JobRow, OperationRow
from fleet.jobs import OperationTable

__all__ = ["replan_queues", "simulate", "op_duration", "queue_heads"]


def op_duration(table: OperationTable, op: int, station: int) -> float | None:
    """Seconds operation ``op`` takes for a drone of ``station``; None if that station cannot fly it."""
    for k in range(int(table.opt_ptr[op]), int(table.opt_ptr[op + 1])):
        if int(table.opt_station[k]) == station:
            return float(table.opt_time[k])
    return None


def simulate(table: OperationTable, assign: Mapping[int, int], rank: Mapping[int, float],
             station_of: Mapping[int, int], free_s: Mapping[int, float], job_ready_s: Mapping[int, float],
             next_index: Mapping[int, int], *, duration: Callable[[int, int], float | None] | None = None
             ) -> tuple[float, dict[int, float], float]:
    """(makespan, start by operation, sum of the operations' ends) of the plan ``assign`` (op -> drone)
    flown in ``rank`` order.

    ``free_s``: when each drone is free (its frozen work done); ``job_ready_s``: when each job's parcel is
    at the pickup of its next operation ``next_index[job]``; ``duration(op, station)``: as
    :func:`op_duration` (a cached one, when the plan is evaluated many times). A plan in which a drone
    waits for an operation that waits behind it has makespan infinity."""
    m, start, total, _, _ = _simulate((table.op_job.tolist(), table.op_index.tolist()), assign, rank, station_of,
                                      free_s, job_ready_s, next_index,
                                      duration or (lambda op, st: op_duration(table, op, st)))
    return m, start, total


def _simulate(jobs_of, assign, rank, station_of, free_s, job_ready_s, next_index, duration):
    """:func:`simulate`, and also when each drone of a queue is free and each job ready at the end."""
    queues: dict[int, list[int]] = {}
    for op, d in assign.items():
        queues.setdefault(d, []).append(op)
    for q in queues.values():
        q.sort(key=lambda o: (rank.get(o, math.inf), o))
    free = {d: float(free_s.get(d, 0.0)) for d in queues}
    ready = dict(job_ready_s)
    nxt = dict(next_index)
    start: dict[int, float] = {}
    heads = {d: 0 for d in queues}
    end = max([0.0, *free_s.values(), *job_ready_s.values()])
    total = 0.0
    progressed = True
    while progressed:
        progressed = False
        for d, q in queues.items():
            while heads[d] < len(q):
                op = q[heads[d]]
                j, idx = jobs_of[0][op], jobs_of[1][op]
                if nxt.get(j, 0) != idx:
                    break
                dur = duration(op, station_of[d])
                s = max(free[d], ready.get(j, 0.0))
                start[op] = s
                free[d] = ready[j] = s + (dur if dur is not None else math.inf)
                nxt[j] = idx + 1
                end = max(end, free[d])
                total += free[d]
                heads[d] += 1
                progressed = True
    if len(start) < len(assign):
        return math.inf, start, math.inf, free, ready
    return end, start, total, free, ready


def replan_queues(table: OperationTable, assign: Mapping[int, int | None], rank: Mapping[int, float],
                  station_of: Mapping[int, int], live: Iterable[int], free_s: Mapping[int, float],
                  job_ready_s: Mapping[int, float], next_index: Mapping[int, int], movable: Iterable[int] = (),
                  passes: int = 2, max_trials: int | None = None) -> tuple[dict[int, tuple[int, float]], list[int]]:
    """Insertion then local search (module docstring) over the pending operations ``assign`` (op ->
    drone, None: to place); the search tries at most ``max_trials`` moves (None: no bound but
    ``passes``). Returns ({op: (drone, new rank)}, operations no live drone can fly)."""
    replan = _Replanning(table, assign, rank, station_of, live, free_s, job_ready_s, next_index)
    unplaceable = replan.insert_unassigned(assign)
    moving = [o for o in set(movable) | {o for o, d in assign.items() if d is None} if o in replan.plan]
    replan.improve(moving, passes, max_trials)
    starts = replan.run(replan.plan)[1]
    return ({op: (d, starts.get(op, replan.ranks.get(op, math.inf))) for op, d in replan.plan.items()},
            unplaceable)


class _Replanning:
    """One :func:`replan_queues` call's state: the plan (op -> drone), the ranks (op -> start, seconds),
    the operations' durations per station (cached), and the fixed inputs they are simulated with."""

    def __init__(self, table: OperationTable, assign: Mapping[int, int | None], rank: Mapping[int, float],
                 station_of: Mapping[int, int], live: Iterable[int], free_s: Mapping[int, float],
                 job_ready_s: Mapping[int, float], next_index: Mapping[int, int]) -> None:
        self.table = table
        self.live = sorted(set(live))
        self.plan = {op: d for op, d in assign.items() if d is not None and d in self.live}
        self.ranks = dict(rank)
        self.station_of = station_of
        self.free_s = free_s
        self.job_ready_s = job_ready_s
        self.next_index = next_index
        self.jobs_of = (table.op_job.tolist(), table.op_index.tolist())
        self._durations: dict[tuple[int, int], float | None] = {}

    def duration(self, op: int, station: int) -> float | None:
        key = (op, station)
        if key not in self._durations:
            self._durations[key] = op_duration(self.table, op, station)
        return self._durations[key]

    def run(self, plan: Mapping[int, int]):
        return _simulate(self.jobs_of, plan, self.ranks, self.station_of, self.free_s, self.job_ready_s,
                         self.next_index, self.duration)

    def cost(self, plan: Mapping[int, int]) -> tuple[float, float]:
        """Makespan first; the sum of the ends breaks ties (else, with one long flight under way, every
        new operation would pile onto the first drone at no cost to the makespan)."""
        m, _, total, _, _ = self.run(plan)
        return m, total

    def candidates(self, op: int) -> list[int]:
        return [d for d in self.live if self.duration(op, self.station_of[d]) is not None]

    def insert_unassigned(self, assign: Mapping[int, int | None]) -> list[int]:
        """Put each operation without a live drone, in job order, where it costs least; returns those no
        live drone can fly."""
        jobs, indices = self.jobs_of
        last_index: dict[int, int] = {}  # job -> highest index of its operations in the plan
        for o in self.plan:
            last_index[jobs[o]] = max(last_index.get(jobs[o], -1), indices[o])
        state = self.run(self.plan)
        if math.isfinite(state[0]):  # the ranks as the starts (the same order): a new one is then comparable
            self.ranks.update(state[1])
        unplaceable: list[int] = []
        for op in sorted((o for o, d in assign.items() if d is None or d not in self.live),
                         key=lambda o: (jobs[o], indices[o])):
            placed = self._insert(op, state, last_index)
            if placed is None:
                unplaceable.append(op)
            else:
                state = placed
        return unplaceable

    def _insert(self, op: int, state, last_index: dict[int, int]):
        """Insert ``op`` at its cheapest drone; returns the plan's new state (None: no drone can fly it)."""
        self.ranks[op] = math.inf  # at the end of whichever queue it joins
        j, idx = self.jobs_of[0][op], self.jobs_of[1][op]
        m, _, total, free, ready = state
        # at the end of a queue, with nothing in the plan after it in its job, the operation delays no
        # other: its start is its drone's and its parcel's readiness, as simulate() would find it
        alone = math.isfinite(m) and last_index.get(j, -1) < idx and (
            idx == self.next_index.get(j, 0) if last_index.get(j, -1) < 0 else last_index[j] == idx - 1)
        best, best_cost = None, (math.inf, math.inf)
        for d in self.candidates(op):
            if alone:
                start = max(free.get(d, float(self.free_s.get(d, 0.0))), ready.get(j, 0.0))
                end = start + self.duration(op, self.station_of[d])
                c = (max(m, end), total + end)
            else:
                c = self.cost({**self.plan, op: d})
            if c < best_cost:
                best, best_cost = d, c
        if best is None:
            return None
        self.plan[op] = best
        last_index[j] = max(last_index.get(j, -1), idx)
        if alone:  # the plan's state with it, without simulating it all again
            start = max(free.get(best, float(self.free_s.get(best, 0.0))), ready.get(j, 0.0))
            end = start + self.duration(op, self.station_of[best])
            free[best] = ready[j] = end
            state[1][op] = self.ranks[op] = start
            return (max(m, end), state[1], total + end, free, ready)
        state = self.run(self.plan)
        self.ranks.update(state[1])
        return state

    def improve(self, moving: list[int], passes: int, max_trials: int | None) -> None:
        """Local search: move one operation of ``moving`` to another drone while that lowers the cost,
        at most ``passes`` rounds and ``max_trials`` moves tried (None: no bound)."""
        current = self.cost(self.plan)
        trials = 0
        for _ in range(passes):
            improved = False
            for op in sorted(moving):
                for d in self.candidates(op):
                    if d == self.plan[op] or (max_trials is not None and trials >= max_trials):
                        continue
                    trials += 1
                    trial = {**self.plan, op: d}
                    c = self.cost(trial)
                    if c[0] < current[0] - 1e-6 or (c[0] <= current[0] + 1e-6 and c[1] < current[1] - 1e-6):
                        self.plan, current, improved = trial, c, True
            if not improved:
                break


def queue_heads(rows: list[OperationRow], jobs: Mapping[str, JobRow]) -> dict[str, OperationRow]:
    """Each drone's first pending operation (``rows`` in queue order, the store's) whose job is not
    ended, in one pass (a scan per drone per tick was 15,000 row checks a tick with 126 drones)."""
    heads: dict[str, OperationRow] = {}
    for r in rows:
        if r.status == "pending" and r.drone not in heads and jobs[r.job].status not in ENDED:
            heads[r.drone] = r
    return heads
