"""Where leg durations come from: straight lines at a speed (the thesis) or planned paths through a world.

A *leg* is one straight-or-planned flight between two points (ENU metres). A leg source answers
:meth:`LegSource.leg` with a :class:`LegEstimate`: the flight time in seconds and the energy in
**seconds of flight** (the battery is measured the way the thesis measures it, as flight time: a full
charge is ``capacity`` seconds of level cruise). Sources cache every answer by the ordered pair of points
(rounded to the millimetre), so a leg is computed once per instance whatever the scheduler does.

* :class:`EuclideanLegs` (thesis assumption 6): time = distance / speed, energy = time.
* :class:`PathLegs` (the thesis' future work): time = planned path length / cruise speed, energy =
  the path's ``EnergyCost`` cost (level-metre equivalents) ``/ (w_length * speed)``, i.e. the planner's
  energy expressed as seconds of level flight, so climbs and turns drain the battery more than their
  duration alone. Take-off and
  landing are not timed: legs are planned between the points lifted to ``altitude_m`` when given.
  A leg the planner cannot fly raises :class:`~fleet.errors.LegError`: the operation option that needs
  it is dropped (another home may still fly the operation), and a failure is cached like a leg.

**Timed legs** (either source given ``kinematics``, a :class:`planner.kinematics.Kinematics`): a leg is
timed as the fleet's delivery mission flies it (:func:`fleet.timing.flight_timeline`): climb from the
low hover over ``a`` (``grab_alt_m`` above its ground) to ``cruise_alt_m`` above it, the path at cruise
altitude (straight, or planned and thinned as ``missions.delivery_mission`` thins it), descent to the
low hover over ``b`` and the gripper hold there, with the acceleration, turn slow-down and climb and
descent rates of the vehicle flying at ``speed_mps`` (PX4 clips it to ``MPC_XY_VEL_MAX``).
:meth:`CachedLegSource.trip` times a whole operation (home -> pickup -> drop-off -> home): the first part
takes off from the ground instead, the last lands and waits for the disarm, so an operation's time is
take-off to disarm. The vehicle is at rest at each hover, so the parts add up exactly. Energy: the
simulator's battery (``SIM_J_PER_M`` x EnergyCost + ``SIM_HOVER_W`` x airborne time, joules), expressed in
seconds of level cruise at ``speed_mps``: ``J / (SIM_J_PER_M * w_length * speed + SIM_HOVER_W)``
(:func:`battery_seconds` converts a pack's joules the same way).
Without ``kinematics`` legs are the thesis' (time = length / speed) and ``trip`` is the sum of the legs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from fleet.errors import InstanceError, LegError
from fleet.timing import FlightTimeline, flight_energy_j, flight_timeline
from planner.cost import EnergyCost
from planner.kinematics import Kinematics

if TYPE_CHECKING:
    from planner.world import World

__all__ = ["LegEstimate", "Trip", "LegSource", "CachedLegSource", "EuclideanLegs", "PathLegs", "battery_seconds"]

Point = Sequence[float]


@dataclass(frozen=True)
class LegEstimate:
    """One flight: ``time_s`` seconds, ``energy_s`` seconds of level flight drained from the battery."""

    time_s: float
    energy_s: float


@dataclass(frozen=True)
class Trip:
    """One operation flown from home: ``time_s`` from the start to the end (home, disarmed when timed),
    ``energy_s`` seconds of level flight, ``drop_s`` from the start until the parcel is put down."""

    time_s: float
    energy_s: float
    drop_s: float


@runtime_checkable
class LegSource(Protocol):
    """Anything that can say how long and how costly a flight from ``a`` to ``b`` (ENU m) is, and a whole
    operation home -> pickup -> drop-off -> home."""

    def leg(self, a: Point, b: Point) -> LegEstimate: ...

    def trip(self, home: Point, pickup: Point, dropoff: Point) -> Trip: ...


class CachedLegSource:
    """Base class: caches :meth:`compute` (and timed parts) by the ordered points rounded to 1 mm.

    ``kinematics`` None: the thesis' legs. Else timed legs (module docstring) at ``cruise_alt_m`` above
    each point's ground, hovering ``grab_alt_m`` above it for the gripper; subclasses give the path at
    cruise altitude (:meth:`air_path`).
    """

    def __init__(self, kinematics: Kinematics | None = None, speed_mps: float | None = None, *,
                 cruise_alt_m: float = 40.0, grab_alt_m: float = 1.5, cost: EnergyCost | None = None) -> None:
        self._cache: dict[tuple[tuple[float, ...], tuple[float, ...]], LegEstimate | LegError] = {}
        self._parts: dict[tuple, tuple[FlightTimeline, float] | LegError] = {}
        self.computed = 0
        self.kinematics = kinematics.at_speed(speed_mps) if kinematics is not None else None
        if kinematics is not None and not (cruise_alt_m > grab_alt_m >= 0):
            raise InstanceError(f"cruise altitude {cruise_alt_m} m must be above the grab altitude {grab_alt_m} m")
        self.cruise_alt_m = float(cruise_alt_m)
        self.grab_alt_m = float(grab_alt_m)
        self.cost = cost if cost is not None else EnergyCost()

    def leg(self, a: Point, b: Point) -> LegEstimate:
        def compute() -> LegEstimate:
            self.computed += 1
            return self.compute(_point3(a), _point3(b)) if self.kinematics is None else self._timed_leg(a, b)

        return _cached(self._cache, (_key(a), _key(b)), compute)

    def trip(self, home: Point, pickup: Point, dropoff: Point) -> Trip:
        """An operation flown from ``home`` (ENU m); :class:`LegError` when a part cannot be flown."""
        if self.kinematics is None:
            out, carry, back = self.leg(home, pickup), self.leg(pickup, dropoff), self.leg(dropoff, home)
            return Trip(out.time_s + carry.time_s + back.time_s, out.energy_s + carry.energy_s + back.energy_s,
                        out.time_s + carry.time_s)
        parts = [self.part(home, pickup, start="ground"), self.part(pickup, dropoff),
                 self.part(dropoff, home, end="ground")]
        times = [tl.duration_s for tl, _ in parts]
        joules = sum(j for _, j in parts)
        return Trip(sum(times), self._seconds(joules), times[0] + times[1])

    def part(self, a: Point, b: Point, *, start: str = "low", end: str = "low") -> tuple[FlightTimeline, float]:
        """The timeline and joules of one part of a delivery, from ``a`` to ``b`` (ground points, ENU m):
        ``start`` "ground" (take-off) or "low" (from rest at the low hover), ``end`` "low" (descend and
        hold for the gripper) or "ground" (land and disarm). Cached; raises :class:`LegError`."""
        if self.kinematics is None:
            raise InstanceError("timed parts need kinematics")
        return _cached(self._parts, (_key(a), _key(b), start, end),
                       lambda: self._time_part(_point3(a), _point3(b), start, end))

    def _time_part(self, a, b, start: str, end: str) -> tuple[FlightTimeline, float]:
        k = self.kinematics
        up = np.array([0.0, 0.0, self.cruise_alt_m])
        low = np.array([0.0, 0.0, self.grab_alt_m])
        ga, gb = np.array(a), np.array(b)
        air = np.asarray(self.air_path(tuple(ga + up), tuple(gb + up)), dtype=float).reshape(-1, 3)
        first = ga if start == "ground" else ga + low
        last = gb if end == "ground" else gb + low
        path = np.vstack([first[None, :], air, last[None, :]])
        holds = () if end == "ground" else ((len(path) - 1, k.gripper_hold_s),)
        tl = flight_timeline(path, k, holds=holds, ground_start=start == "ground", ground_end=end == "ground",
                             cost=self.cost)
        return tl, flight_energy_j(tl, k)

    def _timed_leg(self, a: Point, b: Point) -> LegEstimate:
        tl, joules = self.part(a, b)
        return LegEstimate(tl.duration_s, self._seconds(joules))

    def _seconds(self, joules: float) -> float:
        return battery_seconds(joules, self.kinematics, self.cost)

    def air_path(self, a: tuple[float, float, float], b: tuple[float, float, float]) -> np.ndarray:
        """The (n, 3) ENU path flown at cruise altitude from ``a`` to ``b`` (both already lifted)."""
        return np.array([a, b], dtype=float)
    def known(self, a: Point, b: Point) -> bool:
        """Whether the leg ``a -> b`` (or its failure) is in the cache already."""
        return (_key(a), _key(b)) in self._cache

    def remember(self, a: Point, b: Point, leg: LegEstimate | LegError) -> None:
        """Put a leg (or its failure) computed elsewhere, e.g. by :mod:`fleet.leg_matrix`, in the cache."""
        self._cache[(_key(a), _key(b))] = leg

    def compute(self, a: tuple[float, float, float], b: tuple[float, float, float]) -> LegEstimate:
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        raise NotImplementedError

    def _describe_timing(self) -> dict[str, Any]:
        if self.kinematics is None:
            return {}
        return {"kinematics": self.kinematics.to_params(), "gripper_hold_s": self.kinematics.gripper_hold_s,
                "cruise_alt_m": self.cruise_alt_m, "grab_alt_m": self.grab_alt_m}


def battery_seconds(joules: float, kinematics: Kinematics, cost: EnergyCost | None = None) -> float:
    """Joules as seconds of level cruise at ``kinematics.cruise_mps`` (the unit of a leg's energy): one
    such second costs ``SIM_J_PER_M * w_length * cruise + SIM_HOVER_W`` joules."""
    w_length = (cost if cost is not None else EnergyCost()).w_length
    return float(joules) / (kinematics.j_per_m * w_length * kinematics.cruise_mps + kinematics.hover_w)


class EuclideanLegs(CachedLegSource):
    """Straight lines at ``speed_mps``: time = energy = distance / speed (thesis assumption 6); timed
    (straight at cruise altitude, see the module docstring) when ``kinematics`` is given."""

    def __init__(self, speed_mps: float = 1.0, kinematics: Kinematics | None = None, **timing: Any) -> None:
        if not speed_mps > 0:
            raise InstanceError(f"speed must be > 0, got {speed_mps}")
        super().__init__(kinematics, speed_mps, **timing)
        self.speed_mps = float(speed_mps)

    def compute(self, a, b) -> LegEstimate:
        t = math.dist(a, b) / self.speed_mps
        return LegEstimate(t, t)

    def describe(self) -> dict[str, Any]:
        return {"source": "euclidean", **self._describe_timing()}


class PathLegs(CachedLegSource):
    """Legs planned through ``world`` with ``planner.plan`` at ``speed_mps`` (see module docstring).

    ``plan_options`` go to ``planner.plan`` unchanged (algorithm, clearance, ...); ``cost`` defaults to
    ``planner.cost.EnergyCost()``. A leg the planner cannot fly raises :class:`LegError` naming it.
    Timed (``kinematics`` given): the path at ``cruise_alt_m`` above the points (``altitude_m`` is then
    not used), thinned to ``thin_tolerance_m`` as the delivery mission is; :meth:`air_path` is that path.
    """

    def __init__(self, world: World, speed_mps: float, altitude_m: float | None = None, cost: Any = None,
                 world_path: str | None = None, *, kinematics: Kinematics | None = None,
                 cruise_alt_m: float = 40.0, grab_alt_m: float = 1.5, thin_tolerance_m: float | None = 0.25,
                 **plan_options: Any) -> None:
        if not speed_mps > 0:
            raise InstanceError(f"speed must be > 0, got {speed_mps}")
        try:
            import planner
        except ImportError as exc:  # the planner is built in parallel; say so plainly
            raise InstanceError(f"planned legs need planner.plan ({exc})") from None
        if not hasattr(planner, "plan"):
            raise InstanceError("planned legs need planner.plan, which this build does not have")
        super().__init__(kinematics, speed_mps, cruise_alt_m=cruise_alt_m, grab_alt_m=grab_alt_m, cost=cost)
        self._plan = planner.plan
        self.world = world
        self.world_path = world_path
        self.speed_mps = float(speed_mps)
        self.altitude_m = altitude_m
        self.thin_tolerance_m = thin_tolerance_m
        self.plan_options = plan_options
        self._air: dict[tuple, np.ndarray | LegError] = {}

    def compute(self, a, b) -> LegEstimate:
        if self.altitude_m is not None:
            a = (a[0], a[1], max(a[2], self.altitude_m))
            b = (b[0], b[1], max(b[2], self.altitude_m))
        if math.dist(a, b) < 1e-9:
            return LegEstimate(0.0, 0.0)
        result = self._planned(a, b)
        time_s = float(result.length) / self.speed_mps
        w_length = float(getattr(self.cost, "w_length", 1.0)) or 1.0
        cost = getattr(result, "cost", None)
        if cost is None:
            cost = getattr(self.cost.path_cost(result.path), "cost", 0.0)
        energy_s = float(cost) / (w_length * self.speed_mps)
        return LegEstimate(time_s, max(energy_s, 0.0))

    def _planned(self, a, b):
        from planner.errors import PlanningError

        try:
            return self._plan(self.world, a, b, cost=self.cost, **self.plan_options)
        except PlanningError as exc:
            raise LegError(f"leg ({a[0]:.1f}, {a[1]:.1f}) -> ({b[0]:.1f}, {b[1]:.1f}): {exc}") from None

    def air_path(self, a, b) -> np.ndarray:
        """The planned (and thinned) path between two points at cruise altitude; cached."""
        key = (_key(a), _key(b))
        hit = self._air.get(key)
        if hit is None:
            if math.dist(a, b) < 1e-9:
                hit = np.array([a, b], dtype=float)
            else:
                try:
                    hit = np.asarray(self._planned(a, b).path, dtype=float)
                    if self.thin_tolerance_m is not None:
                        from missions.thinning import thin_path

                        hit = thin_path(hit, self.thin_tolerance_m)
                except LegError as exc:
                    hit = exc
            self._air[key] = hit
        if isinstance(hit, LegError):
            raise hit
        return hit

    def describe(self) -> dict[str, Any]:
        d: dict[str, Any] = {"source": "planner"}
        if self.world_path is not None:
            d["world"] = self.world_path
        if self.altitude_m is not None:
            d["altitude"] = self.altitude_m
        return {**d, **self._describe_timing()}


def _point3(p: Point) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]) if len(p) > 2 else 0.0)


def _key(p: Point) -> tuple[float, ...]:
    return tuple(round(float(v), 3) for v in _point3(p))


def _cached(cache: dict, key: tuple, compute: Callable[[], Any]) -> Any:
    """``cache[key]``, computed once; a :class:`LegError` is cached like an answer and raised again."""
    hit = cache.get(key)
    if hit is None:
        try:
            hit = compute()
        except LegError as exc:
            hit = exc
        cache[key] = hit
    if isinstance(hit, LegError):
        raise hit
    return hit
