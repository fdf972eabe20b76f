"""The run's timetable: every operation's planned take-off, reserved in the airspace in the plan's order,
by the same rules before the run (:mod:`fleet.dispatch.preflight`) and during it (the core).

Why: a dispatcher that reserves a leg when its drone happens to be ready grants the airspace first come,
first served, so the flight meets the ground holds in another order than any prediction made before it
(the demo's 598 s and 1,664 s of holds flown against 388 s predicted). Here the timetable is the
reference: each operation is reserved once, in queue order, at its planned take-off, and its drone
takes off then, not when it happens to be ready.

:func:`fly_on_paper` is the one rule set: operations in queue order (rank: the schedule's start); one
can leave once its drone is back from its previous leg and turned round, and its parcel is down at
the pickup (the previous leg's release); its leg is built and reserved from that earliest moment
(another altitude layer, or a ground hold: the planned take-off is the reservation's start); its
drone is then busy until the leg's timeline ends (the disarm) plus the turn-round.

The turn-round is the time a drone needs on the ground between two legs, and it is physical: the next
mission can only be uploaded once the previous one is flown (a vehicle flies the mission on board),
and uploading it (verified by read-back) then arming and starting it take link round trips.
:class:`LinkTimes` measures both on this run's links (upload issued to answered; start issued to the
mission seen active); before anything is measured they count 0 (the pre-run prediction has none).
A drone that waits on the ground for its planned take-off uploads its next leg at once, so upload time
delays a take-off only where the timetable left no slack, and the timetable counts it there.

Times are seconds: on the dispatcher's clock in the core, from 0 in the prediction.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

from fleet.airspace import AirspaceError
from fleet.dispatch.operation import PlannedLeg
from fleet.dispatch.options import DispatchOptions
from fleet.schedule import Schedule
from planner import PlanningError

__all__ = ["Planned", "LinkTimes", "PackForecast", "fly_on_paper", "release_s", "round_trips", "Key", "queue_ranks",
           "TIE_S", "LegSlot"]

Key = tuple[str, int]  # (job id, operation index within the job)


#: the most a rank moves an operation ahead of its scheduled start, seconds: only ties are reordered
TIE_S = 1e-3


def queue_ranks(schedule: Schedule) -> dict[int, float]:
    """Each operation's rank (its place in the queues and in the reservation order, :func:`fly_on_paper`),
    by operation id: its scheduled start, less up to :data:`TIE_S` for the work that waits on it.

    The schedule's model has no airspace, so many operations share a start (every drone's first leg at
    0 s) and their order decides who gets the free airspace first: ties broken by job name put the
    longest queue's first leg behind the others, and on the 40-parcel demo it was held 230 s at the
    depot and ended the run 100 s late. Ties go to the longest **tail** first (the operation's duration
    plus the longer of its drone's and its job's tails after it, in the schedule's times: its critical
    path to the end, list scheduling's classic priority); operations that do not tie keep their order."""
    ops = sorted(schedule.operations, key=lambda o: (o.start_s, o.op))
    tail: dict[int, float] = {}
    after_drone: dict[int, float] = {}
    after_job: dict[int, float] = {}
    for o in reversed(ops):
        t = max(0.0, o.end_s - o.start_s) + max(after_drone.get(o.drone, 0.0), after_job.get(o.job, 0.0))
        tail[o.op] = after_drone[o.drone] = t
        after_job[o.job] = max(after_job.get(o.job, 0.0), t)
    top = max(tail.values(), default=0.0) or 1.0
    return {o.op: float(o.start_s) - TIE_S * tail[o.op] / top for o in ops}


def release_s(leg: PlannedLeg) -> float:
    """Seconds from take-off until the parcel is down (the end of the last hover: the release)."""
    tl = leg.timeline
    if tl is None or not tl.holds:
        return leg.duration_s
    i, hold = tl.holds[-1]
    return float(tl.times_s[i]) + hold


@dataclass
class Planned:
    """One operation in the timetable: flown by ``vehicle`` with ``leg``; it could leave at
    ``earliest_s`` and is reserved to take off at ``start_s`` (the difference is its planned ground
    hold); ``intent``: its operational intent (None without an airspace)."""

    job: str
    index: int
    vehicle: str
    leg: PlannedLeg
    earliest_s: float
    start_s: float
    intent: str | None = None
    resolution: str = "none"

    @property
    def key(self) -> Key:
        return (self.job, self.index)

    @property
    def hold_s(self) -> float:
        return max(0.0, self.start_s - self.earliest_s)

    @property
    def release_s(self) -> float:
        return self.start_s + release_s(self.leg)

    @property
    def end_s(self) -> float:
        return self.start_s + self.leg.duration_s


def round_trips(*transfers: Sequence | None, verified: Sequence | None = None) -> int:
    """Link round trips of an upload: each transfer of n items is a count and n item requests (n + 1);
    the ``verified`` one is read back as well (as many again)."""
    n = sum(len(t) + 1 for t in transfers if t is not None)
    return n + (2 * (len(verified) + 1) if verified is not None else 0)


@dataclass
class LinkTimes:
    """Measured seconds (vehicle clock) of the two link exchanges before a take-off: the mission upload
    and the arm-and-start, medians of what this run has seen (0 before any).

    An upload is timed over its round trips (:func:`round_trips`): a drone's first also carries the
    fence and the rally points (the demo's 42 stations: as many round trips as its mission), so its
    time alone would overstate a turn-round's; the estimate of a turn-round's upload is the median
    round trip times the median mission's round trips."""

    round_trip_s: list[float] = field(default_factory=list)
    mission_round_trips: list[int] = field(default_factory=list)
    starts_s: list[float] = field(default_factory=list)

    def add_upload(self, seconds: float, trips: int, mission_trips: int) -> None:
        self.round_trip_s.append(seconds / max(1, trips))
        self.mission_round_trips.append(mission_trips)

    def upload_s(self) -> float:
        if not self.round_trip_s:
            return 0.0
        return statistics.median(self.round_trip_s) * statistics.median(self.mission_round_trips)

    def start_s(self) -> float:
        return statistics.median(self.starts_s) if self.starts_s else 0.0

    def turnaround_s(self) -> float:
        """Disarm to the next mission flying, when nothing could be done ahead: upload, then start."""
        return self.upload_s() + self.start_s()


class PackForecast:
    """Each drone's energy as the timetable flies it on paper: joules left at a time (on the ground from
    then on, charging at ``charge_w`` up to ``capacity_j``). A leg needing ``need_j`` leaves once the
    pack holds ``need_j + reserve_j``: :meth:`ready_s` is when that is; :meth:`spend` books the leg.

    Why: the schedulers' model has its own battery (a flight time per charge); the vehicles have
    theirs. A service's depot drones fly leg after leg, and at 5 s turn-rounds a 35 kJ leg is charged
    back at 2.5 kJ: the fifth or sixth leg took off at 16 % and the vehicle's own failsafe brought it
    home (bench/serve.py, four drones out and every parcel queued behind them lost)."""

    def __init__(self, capacity_j: float, reserve_j: float, charge_w: float) -> None:
        self.capacity_j, self.reserve_j, self.charge_w = float(capacity_j), float(reserve_j), float(charge_w)
        self.state: dict[str, tuple[float, float]] = {}  # vehicle -> (joules, at s)

    @classmethod
    def of(cls, options: DispatchOptions) -> PackForecast:
        """Empty (every pack full) for a run's :class:`~fleet.dispatch.options.DispatchOptions`: its
        ``battery_j``, ``battery_reserve`` (a fraction of it) and ``charge_w``."""
        return cls(options.battery_j, options.battery_reserve * options.battery_j, options.charge_w)

    def set(self, vehicle: str, joules: float, at_s: float) -> None:
        self.state[vehicle] = (min(self.capacity_j, max(0.0, float(joules))), float(at_s))

    def at(self, vehicle: str, t_s: float) -> float:
        """Joules in ``vehicle``'s pack at ``t_s`` (full if unknown)."""
        j, since = self.state.get(vehicle, (self.capacity_j, t_s))
        return min(self.capacity_j, j + self.charge_w * max(0.0, t_s - since))

    def ready_s(self, vehicle: str, earliest_s: float, need_j: float) -> float:
        """The first take-off >= ``earliest_s`` with ``need_j`` plus the reserve in the pack (a leg that
        needs more than a full pack leaves when it is full)."""
        want = min(self.capacity_j, need_j + self.reserve_j)
        short = want - self.at(vehicle, earliest_s)
        return earliest_s + max(0.0, short) / self.charge_w if self.charge_w > 0 else earliest_s

    def spend(self, vehicle: str, start_s: float, end_s: float, joules: float) -> None:
        self.set(vehicle, self.at(vehicle, start_s) - joules, end_s)


class LegSlot(NamedTuple):
    """A leg planned and reserved: flown as ``leg``, taking off at ``start_s``; ``intent``: its
    operational intent (None without an airspace), ``resolution``: how the airspace fitted it in
    ("none", "altitude", "hold")."""

    leg: PlannedLeg
    start_s: float
    intent: str | None
    resolution: str


#: (job, index, vehicle, earliest take-off s) -> its LegSlot (or a tuple of the same four); raises
#: PlanningError (no path) or AirspaceError (no slot)
PlanLeg = Callable[[str, int, str, float], LegSlot | tuple[PlannedLeg, float, str | None, str]]


def fly_on_paper(order: Iterable[tuple[str, int, str]], plan_leg: PlanLeg, *, free_s: dict[str, float],
                 ready_s: dict[str, float], turnaround_s: float, blocked: Iterable[str] = (),
                 first_only: bool = False, limit: int | None = None, batteries: PackForecast | None = None,
                 need_j: Callable[[str, int, str], float] | None = None
                 ) -> tuple[list[Planned], list[tuple[Key, str]]]:
    """Plan ``order`` ((job, index, vehicle) in queue order) by the module's rules.

    ``free_s``: when each vehicle can next take off (its turn-round included); ``ready_s``: when each
    job's parcel is down at the pickup of its next operation in ``order``; both are updated as
    operations are planned. A vehicle or job in ``blocked``, or missing from those maps, plans nothing
    (nor does any later operation of it). ``first_only``: at most one operation per vehicle (the legs
    that can be uploaded now); ``limit``: stop after that many are planned (the rest another time, in
    the same order: the core spreads planning over its loop turns). With ``batteries`` and ``need_j``
    (the energy a leg needs, J), a leg also waits for its drone's pack to hold that and the reserve,
    and its energy is spent (:class:`PackForecast`). Returns (planned, [(key, why) for
    those that could not be planned]); an operation that cannot be planned blocks its vehicle and job
    for the rest."""
    stop = set(blocked)
    planned: list[Planned] = []
    failed: list[tuple[Key, str]] = []
    for job, index, vehicle in order:
        if limit is not None and len(planned) >= limit:
            break
        if vehicle in stop or job in stop or vehicle not in free_s or job not in ready_s:
            stop.update((vehicle, job))
            continue
        earliest = max(free_s[vehicle], ready_s[job])
        try:
            if batteries is not None and need_j is not None:
                earliest = batteries.ready_s(vehicle, earliest, need_j(job, index, vehicle))
            leg, start, intent, resolution = plan_leg(job, index, vehicle, earliest)
        except (PlanningError, AirspaceError) as exc:
            failed.append(((job, index), str(exc)))
            stop.update((vehicle, job))
            continue
        p = Planned(job, index, vehicle, leg, earliest, start, intent, resolution)
        if batteries is not None:
            batteries.spend(vehicle, p.start_s, p.end_s, leg.energy_j)
        planned.append(p)
        free_s[vehicle] = p.end_s + turnaround_s
        ready_s[job] = p.release_s
        if first_only:
            stop.add(vehicle)
    return planned, failed
