"""Re-scheduling: the rest of a schedule re-planned at ``now_s`` without some drones (the dispatcher's call).

:func:`reschedule` keeps what has happened and re-plans what has not:

* an operation that **started before** ``now_s`` is fixed: its drone, times and energy stay as they were
  (done, or under way and assumed to finish as planned);
* except one under way on a **removed** drone that has not put its parcel down by ``now_s``: that flight is
  aborted (listed in ``stats["aborted"]``) and the operation is flown again from its pickup, i.e. the
  parcel is taken to be back at, or recovered to, the pickup point. One whose parcel was put down
  counts as done;
* every other operation is re-planned by ``algorithm`` with Algorithm 9, starting no earlier than
  ``now_s``, by the drones that remain: each starts from where its fixed flights leave it (back home at
  its last fixed ``end``, with the battery those flights and the charging since leave it);
* removed drones never fly again. An operation that no remaining drone can fly (every drone of its
  candidate stations removed) raises :class:`~fleet.errors.ScheduleError` naming the job.

The result is a full :class:`~fleet.schedule.Schedule` (fixed plus new operations), feasible by the same
checks as any other.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from fleet.decoder import Decoder, DecoderState
from fleet.errors import ScheduleError
from fleet.schedule import Schedule, ScheduledOperation, from_decoded
from fleet.schedulers.solve import solve_decoder

__all__ = ["reschedule", "state_at"]


def state_at(schedule: Schedule, now_s: float, removed_drones: Iterable[int] = ()
             ) -> tuple[DecoderState, dict[int, ScheduledOperation], list[int]]:
    """The decoder state at ``now_s``: (state, fixed operations by id, aborted operation ids)."""
    t = schedule.table
    removed = set(int(d) for d in removed_drones)
    for d in removed:
        if not 0 <= d < t.n_drones:
            raise ScheduleError(f"drone {d} does not exist (the instance has {t.n_drones})")
    fixed: dict[int, ScheduledOperation] = {}
    aborted: list[int] = []
    for j in range(len(t.jobs)):
        for o in range(t.first[j], t.first[j] + t.count[j]):
            op = schedule.operations[o]
            if op.start_s >= now_s:
                break
            if op.drone in removed and op.dropped_s > now_s:
                aborted.append(o)
                break
            fixed[o] = op
    ready = np.zeros(t.n_drones)
    battery = np.full(t.n_drones, t.capacity_s)
    clock = np.zeros(t.n_drones)
    for op in sorted(fixed.values(), key=lambda o: o.start_s):
        d = op.drone
        if schedule.charge_while_idle:
            battery[d] = min(t.capacity_s, battery[d] + (op.start_s - clock[d]) * t.charge_rate) - op.energy_s
        else:
            battery[d] = max(battery[d], op.energy_s) - op.energy_s
        clock[d] = ready[d] = op.end_s
    if schedule.charge_while_idle:  # it goes on charging until now: full_at counts from its return
        full_at = ready + (t.capacity_s - battery) / t.charge_rate
        ready = np.maximum(ready, now_s)
    else:  # the decoder reads the battery back as capacity - rate * (full_at - ready)
        ready = np.maximum(ready, now_s)
        full_at = ready + (t.capacity_s - battery) / t.charge_rate
    ready[list(removed)] = np.inf
    release = np.maximum(t.release, now_s)
    next_op = t.first.copy()
    for o, op in fixed.items():
        j = op.job
        next_op[j] = max(next_op[j], o + 1)
        done = op.end_s if schedule.handoff == "home" else op.dropped_s
        release[j] = max(release[j], done, now_s)
    return DecoderState(ready, full_at, release, next_op), fixed, aborted


def reschedule(schedule: Schedule, now_s: float, removed_drones: Iterable[int] = (), algorithm: str = "ga",
               seed: int = 0, **params: Any) -> Schedule:
    """Re-plan the operations of ``schedule`` not started by ``now_s`` (s), without ``removed_drones``
    (drone ids as in ``schedule.json``), with ``algorithm`` (see :data:`fleet.schedulers.ALGORITHMS`)
    and ``params`` as :func:`fleet.schedulers.solve_decoder`. See the module docstring for the rules."""
    removed = sorted(set(int(d) for d in removed_drones))
    state, fixed, aborted = state_at(schedule, now_s, removed)
    decoder = Decoder(schedule.table, schedule.handoff, state, 0.0, schedule.charge_while_idle)
    order, _, stats = solve_decoder(decoder, algorithm, seed, **params)
    if stats.get("energy_weight"):
        decoder = Decoder(schedule.table, schedule.handoff, state, stats["energy_weight"],
                          schedule.charge_while_idle)
    decoded = decoder.decode(order)
    stats.update({"rescheduled_at": now_s, "removed_drones": removed, "aborted": aborted,
                  "speed": schedule.stats.get("speed", 1.0)})
    return from_decoded(schedule.table, schedule.handoff, decoded, fixed, algorithm=algorithm, seed=seed,
                        stats=stats, charge_while_idle=schedule.charge_while_idle)
