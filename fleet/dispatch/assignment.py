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
    live = sorted(set(live))
    plan = {op: d for op, d in assign.items() if d is not None and d in live}
    ranks = dict(rank)
    unplaceable: list[int] = []
    jobs_of = (table.op_job.tolist(), table.op_index.tolist())
    durations: dict[tuple[int, int], float | None] = {}

    def duration(op: int, station: int) -> float | None:
        key = (op, station)
        if key not in durations:
            durations[key] = op_duration(table, op, station)
        return durations[key]

    def run(p: Mapping[int, int]):
        return _simulate(jobs_of, p, ranks, station_of, free_s, job_ready_s, next_index, duration)

    def cost(p: Mapping[int, int]) -> tuple[float, float]:
        """Makespan first; the sum of the ends breaks ties (else, with one long flight under way, every
        new operation would pile onto the first drone at no cost to the makespan)."""
        m, _, total, _, _ = run(p)
        return m, total

    def candidates(op: int) -> list[int]:
        return [d for d in live if duration(op, station_of[d]) is not None]

    last_index: dict[int, int] = {}  # job -> highest index of its operations in the plan
    for o in plan:
        last_index[jobs_of[0][o]] = max(last_index.get(jobs_of[0][o], -1), jobs_of[1][o])
    state = run(plan)
    if math.isfinite(state[0]):  # the ranks as the starts (the same order): a new one is then comparable
        ranks.update(state[1])
    for op in sorted((o for o, d in assign.items() if d is None or d not in live),
                     key=lambda o: (jobs_of[0][o], jobs_of[1][o])):
        best, best_cost = None, (math.inf, math.inf)
        ranks[op] = math.inf  # at the end of whichever queue it joins
        j, idx = jobs_of[0][op], jobs_of[1][op]
        m, _, total, free, ready = state
        # at the end of a queue, with nothing in the plan after it in its job, the operation delays no
        # other: its start is its drone's and its parcel's readiness, as simulate() would find it
        alone = math.isfinite(m) and last_index.get(j, -1) < idx and (
            idx == next_index.get(j, 0) if last_index.get(j, -1) < 0 else last_index[j] == idx - 1)
        for d in candidates(op):
            if alone:
                s = max(free.get(d, float(free_s.get(d, 0.0))), ready.get(j, 0.0))
                e = s + duration(op, station_of[d])
                c = (max(m, e), total + e)
            else:
                c = cost({**plan, op: d})
            if c < best_cost:
                best, best_cost = d, c
        if best is None:
            unplaceable.append(op)
            continue
        plan[op] = best
        last_index[j] = max(last_index.get(j, -1), idx)
        if alone:  # the plan's state with it, without simulating it all again
            s = max(free.get(best, float(free_s.get(best, 0.0))), ready.get(j, 0.0))
            free[best] = ready[j] = e = s + duration(op, station_of[best])
            state[1][op] = ranks[op] = s
            state = (max(m, e), state[1], total + e, free, ready)
        else:
            state = run(plan)
            ranks.update(state[1])
    moving = [o for o in set(movable) | {o for o, d in assign.items() if d is None} if o in plan]
    current = cost(plan)
    trials = 0
    for _ in range(passes):
        improved = False
        for op in sorted(moving):
            for d in candidates(op):
                if d == plan[op] or (max_trials is not None and trials >= max_trials):
                    continue
                trials += 1
                trial = {**plan, op: d}
                c = cost(trial)
                if c[0] < current[0] - 1e-6 or (c[0] <= current[0] + 1e-6 and c[1] < current[1] - 1e-6):
                    plan, current, improved = trial, c, True
        if not improved:
            break
    starts = run(plan)[1]
    return {op: (d, starts.get(op, ranks.get(op, math.inf))) for op, d in plan.items()}, unplaceable


def queue_heads(rows: list[OperationRow], jobs: Mapping[str, JobRow]) -> dict[str, OperationRow]:
    """Each drone's first pending operation (``rows`` in queue order, the store's) whose job is not
    ended, in one pass (a scan per drone per tick was 15,000 row checks a tick with 126 drones)."""
    heads: dict[str, OperationRow] = {}
    for r in rows:
        if r.status == "pending" and r.drone not in heads and jobs[r.job].status not in ENDED:
            heads[r.drone] = r
    return heads
