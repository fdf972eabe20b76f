"""The first-come path: a drone on the ground takes its next leg when it is ready, :class:`FirstCome`.

It flies every leg when the run has no timetable (``options.timetable`` False), and otherwise the legs
the timetable could not plan (no path, no slot within the longest hold). A leg is planned and
reserved when its drone and parcel are ready (a *booking*, ``RunState.reserved``): in the airspace at
the cruise layer, another layer or after a ground hold (the drone waits on its pad, ``RunState.held``),
then charged if its pack is short, then uploaded and started at once through
:func:`fleet.dispatch.take_off.take_off`. A leg no one can plan loses its parcel; an airspace with
nothing free within the longest hold is asked again 10 s later. Times are seconds on the dispatcher's
clock.
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from fleet.airspace import AirspaceError
from fleet.dispatch.events import Action
from fleet.dispatch.leg_planning import LegPlanning
from fleet.dispatch.recovery import Recovery
from fleet.dispatch.run_state import Booking, Hold, RunState
from fleet.dispatch.run_timetable import Timetable
from fleet.dispatch.store import OperationRow
from fleet.dispatch.take_off import take_off
from planner import PlanningError

__all__ = ["FirstCome", "AIRSPACE_RETRY_S"]

#: seconds before an airspace that had nothing free within the longest hold is asked again
AIRSPACE_RETRY_S = 10.0


class FirstCome:
    """See the module docstring: ``run``, the run; ``timetable``, told when another mission goes on
    board; ``legs``, how a leg is built and reserved without an airspace; ``recovery``, a parcel lost
    or a vehicle refused."""

    def __init__(self, run: RunState, timetable: Timetable, legs: LegPlanning, recovery: Recovery) -> None:
        self.run = run
        self.timetable = timetable
        self.legs = legs
        self.recovery = recovery

    def launch(self, vehicle: str, row: OperationRow, now_s: float) -> list[Action]:
        """``vehicle``, on the ground and ready, with operation ``row`` (a store row) at the head of its
        queue: book it, wait for its slot or its charge, or take off (module docstring)."""
        run = self.run
        key = (row.job, int(row.index))
        booking = run.reserved.get(vehicle)
        if booking is None and vehicle in run.held and now_s < run.held[vehicle].until_s:
            return []  # the airspace was full, or the pack short: wait before asking again
        if booking is None or booking.key != key:
            if booking is not None and run.slots is not None:  # its queue changed while it was held
                run.slots.end(vehicle, now_s)
            refused = self._book(vehicle, row, now_s)
            if refused is not None:
                return refused
        booking = run.reserved[vehicle]
        charge_s = run.charge_wait_s(vehicle, booking.leg)
        if charge_s > 0:  # the pack is short of the leg and its reserve: charge, then book again
            del run.reserved[vehicle]
            if run.slots is not None:
                run.slots.end(vehicle, now_s)
            self._wait(vehicle, now_s + charge_s, now_s)
            return []
        if booking.takeoff_s > now_s + 1e-6:
            if vehicle not in run.held:
                run.held[vehicle] = Hold(now_s, booking.takeoff_s)
                run.store.log("hold", now_s, vehicle, row.job, index=row.index, until_s=booking.takeoff_s)
                return [run.note("hold", vehicle, row.job, index=row.index, until_s=booking.takeoff_s)]
            return []
        refused = self.recovery.remote_id_refusal(vehicle, row.job, int(row.index), now_s)
        if refused is not None:
            return refused
        del run.reserved[vehicle]
        self.timetable.loaded.pop(vehicle, None)  # another mission goes on board
        return take_off(run, vehicle, row.job, row.index, booking.leg, now_s)

    def _book(self, vehicle: str, row: OperationRow, now_s: float) -> list[Action] | None:
        """Plan ``row``'s leg for ``vehicle`` and reserve its take-off (``RunState.reserved``); None when
        booked, else what happened instead (the parcel lost, or the airspace full)."""
        run = self.run
        try:
            booking, reserved = self._plan(vehicle, row, now_s)
        except PlanningError as exc:  # no one can fly it: the parcel stays where it is
            return self.recovery.lose(row.job, f"leg {row.index} cannot be planned: {exc}", now_s)
        except AirspaceError as exc:  # nothing free within the longest hold: try again later
            self._wait(vehicle, now_s + AIRSPACE_RETRY_S, now_s)
            return [run.note("airspace-full", vehicle, row.job, index=row.index, reason=str(exc))]
        run.reserved[vehicle] = booking
        if reserved is not None:
            run.store.log("intent-reserved", now_s, vehicle, row.job, index=row.index, **reserved)
        return None

    def _wait(self, vehicle: str, until_s: float, now_s: float) -> None:
        """``vehicle`` waits on the ground until ``until_s`` (a hold under way keeps its beginning)."""
        hold = self.run.held.get(vehicle)
        self.run.held[vehicle] = Hold(now_s if hold is None else hold.began_s, until_s)

    def _plan(self, vehicle: str, row: OperationRow, now_s: float) -> tuple[Booking, dict[str, Any] | None]:
        """(the booking, what was reserved in the airspace: None without one) of ``row``'s leg for
        ``vehicle`` from ``now_s``: the pickup where its parcel is, the drop-off spot."""
        run = self.run
        key = (row.job, int(row.index))
        op = run.op_id(row.job, row.index)
        home = run.spots.home(run.drone_of[vehicle])
        stops = [(run.spots.pickup(op, run.store.custody(row.job)), mavlink.GRIPPER_ACTION_GRAB),
                 (run.spots.dropoff(op), mavlink.GRIPPER_ACTION_RELEASE)]
        build = run.leg_builder(home, stops)
        cruise_alt_m = run.options.cruise_alt_m
        if run.slots is None:
            leg = build(cruise_alt_m)
            return Booking(key, leg, self.legs.slot_without_airspace(vehicle, leg, now_s)), None
        leg, reservation = run.slots.reserve(vehicle, run.home_station(vehicle), build, cruise_alt_m, now_s)
        reserved = {"intent": reservation.intent_id, "start_s": reservation.start_s,
                    "cruise_alt_m": reservation.cruise_alt_m, "resolution": reservation.resolution,
                    "hold_s": reservation.hold_s}
        return Booking(key, leg, reservation.start_s), reserved
