"""Each operation's leg built and given its take-off slot: :class:`LegPlanning`, over the run state.

A leg is built for the drone that flies it (its home pad, the parcel's pickup and drop-off spots) by
a :class:`~fleet.dispatch.operation.LegBuilder`, and reserved in the airspace
(:class:`~fleet.dispatch.flight_slots.FlightSlots`: the cruise layer, another layer or a ground hold).
Without an airspace (``options.airspace`` off) a leg takes off when it is ready:
:attr:`LegPlanning.slot_without_airspace`, a function of (vehicle, leg, earliest take-off) so that a
test can stand in for an airspace's answer. Times are seconds on the dispatcher's clock.
"""

from __future__ import annotations

from collections.abc import Callable, Collection

from pymavlink.dialects.v20 import common as mavlink

from fleet.airspace import AirspaceError
from fleet.dispatch.operation import LegBuilder, PlannedLeg
from fleet.dispatch.run_state import RunState
from fleet.dispatch.timetable import LegSlot

__all__ = ["LegPlanning", "at_once"]


def at_once(vehicle: str, leg: PlannedLeg, earliest_s: float) -> float:
    """The take-off of ``leg`` without an airspace model: as early as it may (``earliest_s``)."""
    return earliest_s


class LegPlanning:
    """See the module docstring."""

    def __init__(self, run: RunState) -> None:
        self.run = run
        self.slot_without_airspace: Callable[[str, PlannedLeg, float], float] = at_once

    def builder(self, job: str, index: int, vehicle: str) -> LegBuilder:
        """Leg ``index`` of ``job`` flown by ``vehicle`` from its home pad: the pickup where the parcel
        is when that leg is its next one (else its planned spot), the drop-off spot."""
        run = self.run
        op = run.op_id(job, index)
        custody = run.store.custody(job) if index == run.next_index(job) else None
        stops = [(run.spots.pickup(op, custody), mavlink.GRIPPER_ACTION_GRAB),
                 (run.spots.dropoff(op), mavlink.GRIPPER_ACTION_RELEASE)]
        return run.leg_builder(run.spots.home(run.drone_of[vehicle]), stops)

    def plan(self, job: str, index: int, vehicle: str, earliest_s: float,
             build: Callable[[float], PlannedLeg] | None = None) -> LegSlot:
        """Leg ``index`` of ``job`` (built by ``build``, default :meth:`builder`) reserved for ``vehicle``
        from ``earliest_s`` at any layer or hold; raises PlanningError or AirspaceError."""
        build = build or self.builder(job, index, vehicle)
        cruise_alt_m = self.run.options.cruise_alt_m
        if self.run.slots is None:
            leg = build(cruise_alt_m)
            return LegSlot(leg, self.slot_without_airspace(vehicle, leg, earliest_s), None, "none")
        return self.reserve(vehicle, build, cruise_alt_m, earliest_s)

    def reserve(self, vehicle: str, build: Callable[[float], PlannedLeg], cruise_alt_m: float, earliest_s: float, *,
                max_hold_s: float | None = None, layers: bool = True, ignore: Collection[str] = ()) -> LegSlot | None:
        """``build``'s leg reserved for ``vehicle`` from ``earliest_s`` (at ``cruise_alt_m`` only unless
        ``layers``; the intents in ``ignore`` as if absent). Without ``max_hold_s`` the slots' longest
        hold applies and AirspaceError is raised when nothing is free; with it, None is returned.

        Reserving ahead must not lose the intent ``vehicle`` is flying: the slots remember one intent
        per vehicle, and it is put back."""
        slots = self.run.slots
        flying = slots.intent_of.get(vehicle)
        try:
            leg, reservation = slots.reserve(vehicle, self.run.home_station(vehicle), build, cruise_alt_m, earliest_s,
                                             max_hold_s=max_hold_s, layers=layers, ignore=ignore)
        except AirspaceError:
            if max_hold_s is None:
                raise
            return None
        finally:
            if flying is None:
                slots.intent_of.pop(vehicle, None)
            else:
                slots.intent_of[vehicle] = flying
        return LegSlot(leg, reservation.start_s, reservation.intent_id, reservation.resolution)
