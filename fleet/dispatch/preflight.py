"""The run flown on paper before it is flown: the schedule's legs built, reserved and timed in order.

The re-timed schedule (:meth:`fleet.dispatch.Dispatcher.plan_schedule`) knows each leg's duration but
not the airspace: the holds a conflicting take-off needs are found only when the leg is reserved.
:func:`predict` reserves the schedule's intents when it is made, so that those holds are in the plan
rather than discovered in flight. It follows the dispatcher's own rules on a scratch airspace: every
operation in the schedule's order, on its drone, leaves as soon as the drone is back and its parcel is
down at the pickup (the previous leg's release), is built with the very function the core uses
(:func:`~fleet.dispatch.operation.build_leg`, same spots, same path cache, so the flights' planning is
done here once), reserved (layer or ground hold), and lasts its timeline. The rules are
:func:`fleet.dispatch.timetable.fly_on_paper`, the ones the core flies the run by: each drone's first
leg reserved first (those are uploaded at once, before the first take-off), then the rest in queue
order. The result is the predicted makespan (first take-off to the last drone home, the figure the
report's flown makespan is measured the same way), the holds, and each operation's predicted start.

Before the run no upload has been timed, so this prediction has no turn-round (upload and start
between two legs of a drone; :class:`~fleet.dispatch.timetable.LinkTimes`). The core makes the
timetable it flies by the same rules once the first legs' uploads are measured (the report's
``makespan_planned_s``); this one is the report's ``makespan_predicted_s``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from fleet.dispatch.flight_slots import flight_slots
from fleet.dispatch.operation import LegBuilder
from fleet.dispatch.options import DispatchOptions
from fleet.dispatch.parcels import Spots
from fleet.dispatch.timetable import LinkTimes, PackForecast, fly_on_paper, queue_ranks
from fleet.instance import Instance
from fleet.schedule import Schedule
from fleet.telemetry import VehicleSpec
from planner import World
from planner.cost import EnergyCost

__all__ = ["predict", "predicted_schedule"]


def predict(world: World, instance: Instance, schedule: Schedule, vehicles: Mapping[int, VehicleSpec],
            options: DispatchOptions, paths: dict, link: LinkTimes | None = None) -> dict[str, Any]:
    """``{makespan_s, holds_s, starts: {op: s}, ops: {op: (start, release, end)}, legs, unplanned}``
    (module docstring; times in seconds from the first predicted take-off); ``paths`` is the planner
    cache the core will use; ``link``: measured upload and start times (none before the run: 0)."""
    table = schedule.table
    spots = Spots(world, instance, instance.table(), options.pad_spacing_m)
    o = options
    link = link or LinkTimes()
    slots = flight_slots(world, instance, spots, o)
    cost = EnergyCost()
    by_key = {(table.jobs[so.job].id, so.index): so for so in schedule.operations}
    station_of = {spec.id: spec.station for spec in vehicles.values()}
    drone_of = {spec.id: d for d, spec in vehicles.items()}

    def builder(job: str, index: int, vehicle: str) -> LegBuilder:
        op = by_key[(job, index)].op
        home = spots.home(drone_of[vehicle])
        stops = [(spots.pickup(op), mavlink.GRIPPER_ACTION_GRAB), (spots.dropoff(op), mavlink.GRIPPER_ACTION_RELEASE)]
        return LegBuilder(world, home, stops, speed_mps=o.speed_mps, clearance_m=o.clearance_m, cost=cost,
                          path_cache=paths)

    def need_j(job: str, index: int, vehicle: str) -> float:
        return builder(job, index, vehicle)(o.cruise_alt_m).energy_j

    def plan_leg(job: str, index: int, vehicle: str, earliest: float):
        build = builder(job, index, vehicle)
        if slots is None:
            return build(o.cruise_alt_m), earliest, None, "none"
        station = f"s{instance.model.stations[station_of[vehicle]].id}"
        leg, r = slots.reserve(vehicle, station, build, o.cruise_alt_m, earliest)
        return leg, r.start_s, r.intent_id, r.resolution

    ranks = queue_ranks(schedule)  # the store's queue order: rank, job, index
    order = [(table.jobs[so.job].id, so.index, vehicles[so.drone].id)
             for so in sorted(schedule.operations, key=lambda s: (ranks[s.op], table.jobs[s.job].id, s.index))]
    first = link.upload_s() + link.start_s()  # every first leg is uploaded at once before the first take-off
    free = {v.id: first for v in vehicles.values()}
    ready = {j.id: 0.0 for j in table.jobs}
    # the legs that can be uploaded at once (each drone's first) are reserved first, then the rest
    packs = PackForecast.of(o)  # every pack full at the start
    heads, failed = fly_on_paper(order, plan_leg, free_s=free, ready_s=ready, turnaround_s=link.turnaround_s(),
                                 first_only=True, batteries=packs, need_j=need_j)
    done = {p.key for p in heads} | {k for k, _ in failed}
    rest, failed2 = fly_on_paper([x for x in order if x[:2] not in done], plan_leg, free_s=free, ready_s=ready,
                                 turnaround_s=link.turnaround_s(), blocked=[k[0] for k, _ in failed],
                                 batteries=packs, need_j=need_j)
    planned = heads + rest
    ops = {by_key[p.key].op: (p.start_s, p.release_s, p.end_s) for p in planned}
    first_s = min((v[0] for v in ops.values()), default=0.0)
    return {"makespan_s": (max(v[2] for v in ops.values()) - first_s) if ops else 0.0,
            "holds_s": sum(p.hold_s for p in planned),
            "starts": {int(k): v[0] - first_s for k, v in ops.items()},
            "ops": {int(k): tuple(t - first_s for t in v) for k, v in ops.items()},
            "legs": len(planned), "unplanned": len(failed) + len(failed2),
            "table_ops": table.n_ops}


def predicted_schedule(schedule: Schedule, prediction: Mapping[str, Any]) -> Schedule:
    """``schedule`` with each operation at its predicted times (:func:`predict`'s ``ops``, seconds from
    the first take-off) and the predicted makespan: the plan as it will be flown, which the Gantt chart
    sets beside the flight (the schedule's own times are the scheduler's model, before the legs were
    built and reserved). An operation the prediction could not plan keeps its scheduled times; the
    lower bound, a figure of the scheduler's model, is dropped."""
    ops = prediction.get("ops") or {}
    moved = tuple(replace(so, start_s=ops[so.op][0], dropped_s=ops[so.op][1], end_s=ops[so.op][2])
                  if so.op in ops else so for so in schedule.operations)
    return replace(schedule, operations=moved, makespan=float(prediction.get("makespan_s", schedule.makespan)),
                   lower_bound=None)
