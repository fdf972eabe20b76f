"""A timetabled leg that cannot take off on time: its new slot, and the later legs that give theirs up.

:class:`LateLegs`, an object over the run state and the timetable that
:class:`~fleet.dispatch.departures.Departures` asks when a leg is late. A leg is late when it cannot
take off within half of ``intent_slack_s`` of its slot
(every intent carries that early/late margin): its drone landed late, its parcel came late, its upload
was slow. Its intent is ended and it is reserved again, from the moment it can leave:

1. **Its priority kept.** The mission on board, at its layer, in the first slot left by what is
   committed before it: the flights in the air and the legs whose slots come before its own. The
   later legs of the timetable (not flown yet) do not count. If it meets any of them, all of them
   give their slots up and are planned again from now, in queue order (``bumped`` event), as the
   timetable would have planned them had this leg been known to be late; a leg planned again the
   same keeps the mission it has on board. Why all and not only those it meets: a packed timetable
   has no gap left for one leg alone. A leg 2.9 s late, reserved again against the rest, was held
   267 s (its next legs and its drone's with it: the 40-parcel run flew 1,082 s where its timetable
   said 1,058 s and good runs 940 s); the one leg it met, given up and planned again alone, was held
   290 s (1,293 s flown). Planned again together, each later leg moves by about what the late one took
   (98 legs planned again moved the timetable's end by 16 s).
2. **Else planned again** (no such slot within the longest hold): at any layer, with an upload, a
   ground hold or a layer, whichever lands first, against everything reserved.

Times are seconds on the dispatcher's clock.
"""

from __future__ import annotations

from fleet.airspace import AirspaceError, IntentState
from fleet.dispatch.leg_planning import LegPlanning
from fleet.dispatch.operation import PlannedLeg
from fleet.dispatch.run_state import RunState
from fleet.dispatch.run_timetable import Timetable
from fleet.dispatch.timetable import LegSlot, Planned

__all__ = ["LateLegs", "LATE_S"]

LATE_S = 1.0  # a hold shorter than this is not logged as one


class LateLegs:
    """See the module docstring: ``run``, the run; ``timetable``, its entries; ``legs``, how a leg is
    planned and reserved."""

    def __init__(self, run: RunState, timetable: Timetable, legs: LegPlanning) -> None:
        self.run = run
        self.timetable = timetable
        self.legs = legs

    def late_take_off(self, vehicle: str, entry: Planned, now_s: float, lead_s: float) -> bool:
        """Leg ``entry`` of ``vehicle``, due to be started ``lead_s`` seconds before it takes off, is late
        at ``now_s``: reserve it again (module docstring); True when it may take off at once."""
        run = self.run
        leaves_s = now_s + lead_s
        late_s = leaves_s - entry.start_s
        if entry.intent is not None and run.slots is not None:
            run.slots.air.end(entry.intent, now_s)
            try:
                slot = self._late_slot(vehicle, entry, leaves_s, now_s)
            except AirspaceError:  # nothing free within the longest hold: the first-come path retries
                entry.intent = None
                self.timetable.drop([entry.key], now_s)
                self.timetable.unplannable.add(entry.key)
                return False
            entry.intent = slot.intent
            entry.resolution = slot.resolution
            if slot.leg.items != entry.leg.items:  # another layer: the mission on board is not this one
                entry.leg = slot.leg
                self.timetable.onboard.pop(vehicle, None)
            start_s = slot.start_s
        else:
            start_s = self.legs.slot_without_airspace(vehicle, entry.leg, leaves_s)
        entry.earliest_s = leaves_s
        entry.start_s = start_s
        run.store.log("late", now_s, vehicle, entry.job, index=entry.index, late_s=late_s, new_start_s=start_s,
                      cruise_alt_m=entry.leg.cruise_alt_m)
        return start_s <= leaves_s + LATE_S and self.timetable.onboard.get(vehicle) == entry.key

    def _late_slot(self, vehicle: str, entry: Planned, earliest_s: float, now_s: float) -> LegSlot:
        """A new slot for late leg ``entry`` (its intent ended) from ``earliest_s``, by the module's two rules."""
        later = self._later_entries(vehicle, entry)
        on_board = entry.leg

        def the_leg_on_board(cruise_alt_m: float) -> PlannedLeg:  # at its own layer only (layers=False)
            return on_board

        slot = self.legs.reserve(vehicle, the_leg_on_board, on_board.cruise_alt_m, earliest_s, layers=False,
                                 max_hold_s=self.run.slots.max_hold_s, ignore=later)
        if slot is None:
            return self.legs.plan(entry.job, entry.index, vehicle, earliest_s + self.timetable.link.upload_s())
        moved = self.run.slots.air.in_the_way(slot.intent, later)
        if moved:  # every later leg planned again, in queue order, after this one (module docstring)
            self.run.store.log("bumped", now_s, vehicle, entry.job, index=entry.index,
                               hold_s=slot.start_s - earliest_s,
                               legs=[f"{later[i].job}.{later[i].index}" for i in moved], replanned=len(later))
            self.timetable.drop([x.key for x in later.values()], now_s)
        return slot

    def _later_entries(self, vehicle: str, entry: Planned) -> dict[str, Planned]:
        """The timetable's legs of other drones, by intent, that take off after ``entry``'s slot and are
        not flown yet (reserved, Accepted; their drone may be flying its leg before): those a late
        ``entry`` may take the airspace from."""
        air = self.run.slots.air
        out = {}
        for other in self.timetable.entries.values():
            if (other.intent is not None and other.vehicle != vehicle and other.start_s > entry.start_s
                    and air.intent(other.intent).state is IntentState.ACCEPTED):
                out[other.intent] = other
        return out
