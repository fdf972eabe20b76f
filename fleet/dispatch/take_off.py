"""One take-off for both ways a leg leaves: :func:`take_off`.

The first-come path (:mod:`fleet.dispatch.first_come`) uploads the leg as it starts it; the timetable
(:mod:`fleet.dispatch.departures`) uploaded it ahead and only starts it. Either way the same happens:
the vehicle's hold ends (its length goes to the event), the operation starts in the store with the
leg and the vehicle's battery, a :class:`~fleet.dispatch.operation.Flight` follows it, and the driver
is told to upload-and-start or to start. Times are seconds on the dispatcher's clock.
"""

from __future__ import annotations

from fleet.dispatch.events import Action, Start, Upload
from fleet.dispatch.operation import Flight, PlannedLeg
from fleet.dispatch.run_state import RunState
from fleet.dispatch.timetable import Planned

__all__ = ["take_off"]


def take_off(run: RunState, vehicle: str, job: str, index: int, leg: PlannedLeg, now_s: float, *,
             timetabled: Planned | None = None, upload_s: float | None = None) -> list[Action]:
    """``vehicle`` takes off on leg ``index`` of ``job`` flown as ``leg`` at ``now_s``.

    ``timetabled``: the timetable's entry, whose mission is on board already (uploaded ahead, in
    ``upload_s`` seconds): the driver starts it and the flight keeps its planned take-off. Without it the
    mission is uploaded now (with the fence and rally points on the vehicle's first upload,
    :meth:`~fleet.dispatch.run_state.RunState.first_fence`) and started once on board."""
    hold = run.held.pop(vehicle, None)
    snap = run.snaps[vehicle]
    home = run.spots.home(run.drone_of[vehicle])
    planned_takeoff_s = None if timetabled is None else timetabled.start_s
    timetable_data = {} if timetabled is None else {"planned_takeoff_s": planned_takeoff_s, "upload_s": upload_s}
    run.store.start_operation(job, index, vehicle, now_s, leg.to_json(), battery_pct=snap.battery_pct,
                              energy_j=snap.energy_j, planned_j=leg.energy_j, planned_s=leg.duration_s,
                              length_m=leg.length_m, hold_s=0.0 if hold is None else now_s - hold.began_s,
                              **timetable_data)
    run.flights[vehicle] = Flight(run.op_id(job, index), job, index, run.watch(leg, home, now_s),
                                  energy0_j=snap.energy_j, planned_takeoff_s=planned_takeoff_s)
    started = run.note("operation-started", vehicle, job, index=index, planned_duration_s=leg.duration_s)
    if timetabled is not None:
        return [started, Start(vehicle)]
    fence, rally = run.first_fence(vehicle)
    return [started, Upload(vehicle, leg.items, fence, rally)]
