"""A timetabled leg that cannot take off on time: its new slot, and the later legs that give theirs up.

Methods of :class:`LateLegs`, a base of :class:`~fleet.dispatch.departures.Departures` (the state lives
on the core). A leg is late when it cannot take off within half of ``intent_slack_s`` of its slot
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

from fleet.airspace import IntentState
from fleet.dispatch.airspace import AirspaceError
from fleet.dispatch.operation import Leg
from fleet.dispatch.timetable import Planned

__all__ = ["LateLegs", "LATE_S"]

LATE_S = 1.0  # a hold shorter than this is not logged as one


class LateLegs:
    """See the module docstring."""

    def late_take_off(self, v: str, e: Planned, now_s: float, lead: float) -> bool:
        """Leg ``e`` of ``v``, due to be started ``lead`` seconds before it takes off, is late at
        ``now_s``: reserve it again (module docstring); True when it may take off at once."""
        late = now_s + lead - e.start_s
        if e.intent is not None and self.slots is not None:
            self.slots.air.end(e.intent, now_s)
            try:
                leg, start, intent, resolution = self._late_slot(v, e, now_s + lead, now_s)
            except AirspaceError:  # nothing free within the longest hold: the first-come path retries
                e.intent = None
                self.drop_entries([e.key], now_s)
                self.unplannable.add(e.key)
                return False
            e.intent, e.resolution = intent, resolution
            if leg.items != e.leg.items:  # another layer: the mission on board is not this one
                e.leg = leg
                self.onboard.pop(v, None)
        else:
            start = self.reserve(v, e.leg, now_s + lead)
        e.earliest_s, e.start_s = now_s + lead, start
        self.store.log("late", now_s, v, e.job, index=e.index, late_s=late, new_start_s=start,
                       cruise_alt_m=e.leg.cruise_alt_m)
        return start <= now_s + lead + LATE_S and self.onboard.get(v) == e.key

    def _late_slot(self, v: str, e: Planned, earliest: float, now_s: float) -> tuple[Leg, float, str | None, str]:
        """A new slot for late leg ``e`` (its intent ended) from ``earliest``: (leg, take-off, intent,
        resolution), by the module's two rules."""
        later = self._later_entries(v, e)
        got = self._reserve(v, lambda alt, leg=e.leg: leg, e.leg.cruise_alt_m, earliest, layers=False,
                            max_hold_s=self.slots.max_hold_s, ignore=later)
        if got is None:
            return self._plan_leg(e.job, e.index, v, earliest + self.link.upload_s())
        moved = self.slots.air.in_the_way(got[2], later)
        if moved:  # every later leg planned again, in queue order, after this one (module docstring)
            self.store.log("bumped", now_s, v, e.job, index=e.index, hold_s=got[1] - earliest,
                           legs=[f"{later[i].job}.{later[i].index}" for i in moved], replanned=len(later))
            self.drop_entries([x.key for x in later.values()], now_s)
        return got

    def _later_entries(self, v: str, e: Planned) -> dict[str, Planned]:
        """The timetable's legs of other drones, by intent, that take off after ``e``'s slot and are
        not flown yet (reserved, Accepted; their drone may be flying its leg before): those a late
        ``e`` may take the airspace from."""
        out = {}
        for x in self.timetable.values():
            if (x.intent is not None and x.vehicle != v and x.start_s > e.start_s
                    and self.slots.air.intent(x.intent).state is IntentState.ACCEPTED):
                out[x.intent] = x
        return out
