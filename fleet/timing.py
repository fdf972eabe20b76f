"""What a flight will take: the time at every point of a planned path, take-off to disarm.

:func:`flight_timeline` flies a one-vehicle copy of the multicopter position controller that
``sim/vehicle/physics.py`` implements, PX4's AUTO-mode behaviour simplified: toward the current target the
horizontal speed is ``min(cruise, sqrt(2 a d))`` (arrive without overshoot), the vertical speed
``sqrt(2 a_z |dz|)`` clipped to the climb or descent rate (the land speed in the last ``MPC_LAND_ALT1``
metres of a landing), velocity changes limited by the accelerations, no sideways motion below 1 m while
taking off. A waypoint is passed once the vehicle is within the acceptance radius horizontally and
``NAV_MC_ALT_RAD`` vertically, so the speed through a corner is about ``sqrt(2 a r)`` and the turn costs
the braking and the re-acceleration (also at a waypoint where the path goes straight on: this
controller brakes for every waypoint, which is why missions are thinned); a hold starts at that moment.
Integrating that model (step ``dt_s``, 0.02 s as the simulator's 50 Hz) rather than adding up
closed-form pieces is the choice: a corner's cost depends on the angle, the acceptance radius and
whether the segments are long enough to reach cruise, and the model *is* the definition of those.
Real PX4 plans jerk-limited trajectories and keeps speed through gentle corners, so against a real
vehicle this is a conservative estimate. Numba compiles the loop: a delivery takes a few milliseconds.

Path convention (ENU metres): ``path`` holds the mission's waypoints in order. With ``ground_start``
``path[0]`` is the take-off point **on the ground** (its z is the ground height); the take-off is
vertical to the altitude of ``path[1]`` (the climb point above it is inserted unless ``path[1]`` is
already directly above). With ``ground_end`` ``path[-1]`` is the landing point **on the ground**: the
vehicle flies over it at the altitude it arrives with (a point inserted unless ``path[-2]`` is already
above it) and lands, then stays ``COM_DISARM_LAND`` seconds on the ground until it disarms (the end of
the flight). Without them the first / last point is in the air and the flight starts from rest there /
ends on arrival there. ``holds`` are ``(index into path, seconds)``: hover there after arriving (the
grab and release); the timeline's own ``holds`` index its ``points``.

Energy (:func:`flight_energy_j`) is counted along the integrated track as the simulator's battery
counts it: ``SIM_J_PER_M`` joules per level-metre of ``planner.cost.EnergyCost`` of every step's
displacement (length, climb, descent) and of every turn (the direction of travel more than the turn
threshold away from the last turn's, steps under 1 mm ignored), plus ``SIM_HOVER_W`` for every airborne
second (holds included). Counting the integrated track rather than the planned polyline matters: the
controller's millimetre oscillation around a target while it holds reverses the direction every few
steps, and the battery charges each reversal as a turn (3.4 kJ of a 34 kJ delivery with MPC_ACC_HOR 4).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner.cost import EnergyCost
from planner.kinematics import DEFAULT_KINEMATICS, Kinematics

try:  # numba is a dependency; without it the same loop runs as plain Python (slowly)
    from numba import njit
except ImportError:  # pragma: no cover
    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f

__all__ = ["FlightTimeline", "flight_timeline", "flight_energy_j", "delivery_path", "delivery_timeline",
           "vertical_pass_s"]

_WAYPOINT, _TAKEOFF, _LAND = 0, 1, 2
_TAKEOFF_DZ_M = 0.5      # the navigator's altitude tolerance for a take-off
_AIRBORNE_M = 0.05       # the simulator's airborne height (touchdown below it)
_SAME_XY_M = 0.01
_MIN_MOVE_M = 1e-3       # the battery ignores the direction of shorter steps


@dataclass(frozen=True, eq=False)
class FlightTimeline:
    """A planned flight: ``points`` (n, 3) ENU m, including the take-off from the ground and the landing;
    ``times_s`` (n,) seconds from the start of the flight (the mission start) at which each point is
    reached; ``holds`` ``(point index, hover s)`` begin at those times; ``ground_s`` seconds on the ground
    after the touchdown until the disarm; ``airborne_s`` seconds in the air and ``cost_m`` the
    EnergyCost of the integrated track (level-metre equivalents), for :func:`flight_energy_j`."""

    points: np.ndarray
    times_s: np.ndarray
    holds: tuple[tuple[int, float], ...] = ()
    ground_s: float = 0.0
    airborne_s: float = 0.0
    cost_m: float = 0.0

    @property
    def duration_s(self) -> float:
        """Start to end (disarm after a landing; the last hold's end otherwise), seconds."""
        end = float(self.times_s[-1]) if len(self.times_s) else 0.0
        last = len(self.points) - 1
        return end + sum(s for i, s in self.holds if i == last) + self.ground_s

    def departures_s(self) -> np.ndarray:
        """(n,) when the vehicle leaves each point: the arrival plus its hold, seconds."""
        dep = np.asarray(self.times_s, dtype=float).copy()
        for i, s in self.holds:
            dep[i] += s
        return dep

    def time_at(self, index: int) -> float:
        """When point ``index`` is left (its hold done), seconds from the start."""
        return float(self.departures_s()[index])

    def at(self, t_s: float | np.ndarray) -> np.ndarray:
        """Planned position (3,) (or (m, 3) for an array of times) at ``t_s`` seconds from the start,
        linear between points, still during a hold; clamped to the first and last point."""
        arrive, leave = np.asarray(self.times_s, dtype=float), self.departures_s()
        knots_t = np.empty(2 * len(arrive))
        knots_t[0::2], knots_t[1::2] = arrive, leave
        knots_p = np.repeat(np.asarray(self.points, dtype=float), 2, axis=0)
        t = np.asarray(t_s, dtype=float)
        out = np.stack([np.interp(t, knots_t, knots_p[:, k]) for k in range(3)], axis=-1)
        return out


def flight_timeline(path: np.ndarray, kinematics: Kinematics = DEFAULT_KINEMATICS, *,
                    holds: Sequence[tuple[int, float]] = (), ground_start: bool = True,
                    ground_end: bool = True, dt_s: float = 0.02, cost: EnergyCost | None = None) -> FlightTimeline:
    """The timeline of flying ``path`` (see the module docstring for the path convention); ``cost``
    (default ``EnergyCost()``) weighs the track for the energy."""
    pts = np.asarray(path, dtype=float).reshape(-1, 3)
    if len(pts) < 1 or not np.all(np.isfinite(pts)):
        raise ValueError(f"a flight path must be (n, 3) finite ENU metres, got shape {pts.shape}")
    if (ground_start or ground_end) and len(pts) < 2:
        raise ValueError("a flight from or to the ground needs at least two points")
    if not dt_s > 0:
        raise ValueError(f"dt_s must be > 0, got {dt_s}")
    k = kinematics
    index = list(range(len(pts)))  # path index -> timeline index
    points: list[np.ndarray] = list(pts)
    kinds = [_WAYPOINT] * len(pts)
    if ground_start:
        kinds[0] = _TAKEOFF  # the start point itself: reached at t = 0
        top = np.array([pts[0, 0], pts[0, 1], pts[1, 2]])
        if np.hypot(*(pts[1, :2] - pts[0, :2])) <= _SAME_XY_M:
            kinds[1] = _TAKEOFF
        else:
            points.insert(1, top)
            kinds.insert(1, _TAKEOFF)
            index = [0] + [i + 1 for i in index[1:]]
    if ground_end:
        kinds[-1] = _LAND
        before = points[-2]
        if np.hypot(*(points[-1][:2] - before[:2])) > k.acceptance_m:
            points.insert(len(points) - 1, np.array([points[-1][0], points[-1][1], before[2]]))
            kinds.insert(len(kinds) - 1, _WAYPOINT)
            index[-1] += 1
    targets = np.array(points)
    kind = np.array(kinds, dtype=np.int64)
    hold = np.zeros(len(targets))
    tl_holds = []
    for i, s in holds:
        if not -len(pts) <= i < len(pts):
            raise ValueError(f"hold at point {i}: the path has {len(pts)} points")
        if not (math.isfinite(s) and s >= 0):
            raise ValueError(f"hold at point {i}: {s!r} s is not a duration")
        j = index[i]
        hold[j] += s
        tl_holds.append((j, float(s)))
    arrive = np.zeros(len(targets))
    ground_z = float(pts[0, 2]) if ground_start else -1e9
    land_z = float(pts[-1, 2]) if ground_end else -1e9
    # enough steps for the slowest possible flight (every metre at the slowest rate, thrice) and holds
    span = float(np.abs(np.diff(targets, axis=0)).sum()) if len(targets) > 1 else 0.0
    slowest = min(k.cruise_mps, k.up_mps, k.down_mps, k.land_mps, math.sqrt(k.acc_hor_mps2))
    max_steps = int((3.0 * span / slowest + hold.sum() + 60.0 + 30.0 * len(targets)) / dt_s) + 10
    c = cost if cost is not None else EnergyCost()
    weights = np.array([c.w_length, c.w_climb, c.w_descent, c.w_turn, c.turn_threshold_deg])
    totals = np.zeros(2)  # airborne s, track cost
    failed = _fly(targets, kind, hold, ground_z, land_z, k.cruise_mps, k.max_hor_mps, k.acc_hor_mps2,
                  k.acc_ver_mps2, k.up_mps, k.down_mps, k.land_mps, k.land_alt1_m, k.acceptance_m,
                  k.alt_acceptance_m, float(dt_s), max_steps, weights, arrive, totals)
    if failed >= 0:
        raise ValueError(f"the flight does not reach point {failed} of its path")
    return FlightTimeline(targets, arrive, tuple(tl_holds), k.disarm_land_s if ground_end else 0.0,
                          float(totals[0]), float(totals[1]))


@njit(cache=True)
def _fly(targets, kind, hold, ground_z, land_z, cruise, vmax, acc_h, acc_z, v_up, v_down, v_land, land_alt,
         radius, dz_tol, dt, max_steps, weights, arrive, totals):
    """Integrate the controller through ``targets``; fill ``arrive`` (s) and ``totals`` (airborne s,
    track cost). Returns -1, or the index of the first target not reached in ``max_steps`` steps.

    Each step: the goal (the next target, or the point held), the velocity setpoint toward it
    (:func:`_velocity_setpoint`), the velocity after the acceleration limits (:func:`_accelerate`), the
    position, the energy cost of the step (:func:`_step_cost`), then whether the hold is over or the
    target reached (:func:`_reached`)."""
    m = targets.shape[0]
    px, py, pz = targets[0, 0], targets[0, 1], targets[0, 2]
    vx = vy = vz = 0.0
    ground = ground_z if kind[0] == _TAKEOFF else -1e9
    arrive[0] = 0.0
    i = 1
    holding = hold[0] > 0.0
    hold_end = hold[0] if holding else 0.0
    t = 0.0
    air_s = 0.0
    cost = 0.0
    rx = ry = rz = 0.0  # the direction of travel at the last turn counted (has_ref: there is one)
    has_ref = False
    cruise = min(cruise, vmax)
    for _ in range(max_steps):
        if i >= m and not holding:
            totals[0], totals[1] = air_s, cost
            return -1
        g = i - 1 if holding else i  # a hold stays on the point just reached
        gx, gy, gz = targets[g, 0], targets[g, 1], targets[g, 2]
        landing = kind[g] == _LAND and not holding
        if landing:
            ground = land_z
        if kind[g] == _TAKEOFF and not holding:
            gx, gy = px, py  # the take-off climbs from where the vehicle is
        wx, wy, wz = _velocity_setpoint(gx - px, gy - py, gz - pz, pz - ground, landing, cruise, vmax, acc_h,
                                        acc_z, v_up, v_down, v_land, land_alt)
        vx, vy, vz = _accelerate(vx, vy, vz, wx, wy, wz, acc_h, acc_z, dt)
        px += vx * dt
        py += vy * dt
        pz += vz * dt
        if pz < ground:
            pz = ground
            vz = max(vz, 0.0)
        t += dt
        in_air = pz - ground > _AIRBORNE_M
        if in_air:
            air_s += dt
            level, turn, rx, ry, rz, has_ref = _step_cost(vx * dt, vy * dt, vz * dt, weights, rx, ry, rz, has_ref)
            cost += level
            cost += turn
        else:
            has_ref = False
        if holding:
            if t >= hold_end - 1e-9:
                holding = False
            continue
        if _reached(kind[i], landing, in_air, gx - px, gy - py, gz - pz, radius, dz_tol):
            arrive[i] = t
            if hold[i] > 0.0:
                holding, hold_end = True, t + hold[i]
            i += 1
    totals[0], totals[1] = air_s, cost
    if i >= m and not holding:
        return -1
    return i


@njit(cache=True)
def _velocity_setpoint(ex, ey, ez, height, landing, cruise, vmax, acc_h, acc_z, v_up, v_down, v_land, land_alt):
    """The velocity (m/s, ENU) the controller asks for toward a goal ``(ex, ey, ez)`` metres away, the
    vehicle ``height`` m above the ground below it: horizontally ``min(cruise, sqrt(2 a d))`` (none
    while it is below 1 m and still has to climb more than 0.5 m: a take-off), vertically
    ``sqrt(2 a_z |dz|)`` within the climb and descent rates (the land speed in the last ``land_alt``
    metres of a ``landing``), the horizontal speed clipped to ``vmax``."""
    dist = math.sqrt(ex * ex + ey * ey)
    wx = wy = 0.0
    if dist > 1e-6:
        speed = min(cruise, math.sqrt(2.0 * acc_h * dist))
        wx, wy = ex * speed / dist, ey * speed / dist
    if height < 1.0 and ez > 0.5:
        wx = wy = 0.0
    wz = math.copysign(math.sqrt(2.0 * acc_z * abs(ez)), ez)
    down = v_land if (landing and height < land_alt) else v_down
    wz = min(max(wz, -down), v_up)
    wh = math.sqrt(wx * wx + wy * wy)
    if wh > vmax:
        wx, wy = wx * vmax / wh, wy * vmax / wh
    return wx, wy, wz


@njit(cache=True)
def _accelerate(vx, vy, vz, wx, wy, wz, acc_h, acc_z, dt):
    """The velocity (m/s) after one step of ``dt`` s from ``(vx, vy, vz)`` toward the setpoint
    ``(wx, wy, wz)``: the horizontal change at most ``acc_h * dt`` (its direction kept), the vertical
    at most ``acc_z * dt``."""
    dvx, dvy = wx - vx, wy - vy
    dvh = math.sqrt(dvx * dvx + dvy * dvy)
    share = min(1.0, acc_h * dt / max(dvh, 1e-12))
    vx += dvx * share
    vy += dvy * share
    vz += min(max(wz - vz, -acc_z * dt), acc_z * dt)
    return vx, vy, vz


@njit(cache=True)
def _step_cost(dx, dy, dz, weights, rx, ry, rz, has_ref):
    """The EnergyCost of one airborne step ``(dx, dy, dz)`` m (``weights``: length, climb, descent, turn
    weights and the turn threshold in degrees): ``(level, turn, rx, ry, rz, has_ref)``, the length and
    climb part, the turn part (0 unless the direction moved more than the threshold from the last turn
    counted, ``(rx, ry, rz)`` if ``has_ref``), and that reference direction afterwards. A step under
    :data:`_MIN_MOVE_M` has no direction and leaves the reference as it is."""
    step = math.sqrt(dx * dx + dy * dy + dz * dz)
    level = weights[0] * step + weights[1] * max(dz, 0.0) + weights[2] * max(-dz, 0.0)
    turn = 0.0
    if step > _MIN_MOVE_M:
        ux, uy, uz = dx / step, dy / step, dz / step
        if not has_ref:
            return level, turn, ux, uy, uz, True
        angle = math.degrees(math.acos(min(1.0, max(-1.0, rx * ux + ry * uy + rz * uz))))
        if angle > weights[4]:
            turn = weights[3] * math.radians(angle)
            rx, ry, rz = ux, uy, uz
    return level, turn, rx, ry, rz, has_ref


@njit(cache=True)
def _reached(kind, landing, in_air, ex, ey, ez, radius, dz_tol):
    """Whether the target of ``kind``, ``(ex, ey, ez)`` m from the vehicle, is reached: a landing at the
    touchdown, a take-off within the navigator's altitude tolerance, a waypoint within the acceptance
    ``radius`` horizontally and ``dz_tol`` vertically."""
    if landing:
        return not in_air
    if kind == _TAKEOFF:
        return abs(ez) <= _TAKEOFF_DZ_M
    return math.hypot(ex, ey) <= radius and abs(ez) <= dz_tol


def vertical_pass_s(height_m: float, kinematics: Kinematics = DEFAULT_KINEMATICS) -> tuple[float, float]:
    """(take-off s, landing s): how long a vertical take-off from the ground takes to pass ``height_m``
    metres above it, and a vertical landing from passing ``height_m`` to the touchdown (the disarm's
    ``COM_DISARM_LAND`` on the ground not counted), seconds, both from :func:`flight_timeline` itself.

    Upper bounds, on the safe side: the take-off is flown to a stop 1 m above ``height_m`` (passed
    there 0.5 m above it, later than a climb that goes on), the landing from rest 1 m above it (slower
    than a vehicle already descending). A flight timeline's knots are only its waypoints, so a
    take-off to a 40 m cruise is one straight piece in them; this is what a vertiport uses for the time
    its approach volume is taken (:class:`fleet.airspace.Vertiport`), instead of the whole climb."""
    h = float(height_m) + 1.0
    if not (math.isfinite(h) and h > 1.0):
        raise ValueError(f"height_m must be a finite number > 0, got {height_m!r}")
    up = flight_timeline(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, h]]), kinematics, ground_end=False)
    down = flight_timeline(np.array([[0.0, 0.0, h], [0.0, 0.0, 0.0]]), kinematics, ground_start=False)
    return float(up.times_s[-1]), float(down.times_s[-1])


def flight_energy_j(timeline: FlightTimeline, kinematics: Kinematics = DEFAULT_KINEMATICS) -> float:
    """Joules the flight drains, as the simulator's battery counts them (see the module docstring)."""
    return kinematics.j_per_m * timeline.cost_m + kinematics.hover_w * timeline.airborne_s


def delivery_path(home, pickup, dropoff, parts: Sequence[np.ndarray], *, grab_alt_m: float = 1.5,
                  hold_s: float = 2.0) -> tuple[np.ndarray, tuple[tuple[int, float], ...], tuple[int, int]]:
    """The waypoints of ``missions.delivery_mission`` (hover grab) as one path for
    :func:`flight_timeline`: home on the ground, ``parts`` (the three planned paths at cruise altitude:
    home -> pickup, pickup -> drop-off, drop-off -> home, ENU m), the low hover over pickup and drop-off
    at ``grab_alt_m`` above their ground, home on the ground. Returns ``(path, holds, (grab, release))``
    where grab / release are the path indices of the two low hovers."""
    ground = [np.array([p[0], p[1], p[2] if len(p) > 2 else 0.0], dtype=float) for p in (home, pickup, dropoff)]
    a, b, c = (np.asarray(p, dtype=float).reshape(-1, 3) for p in parts)
    low_b, low_c = ground[1] + (0, 0, grab_alt_m), ground[2] + (0, 0, grab_alt_m)
    chunks = [ground[0][None, :], a, low_b[None, :], a[-1:], b[1:], low_c[None, :], b[-1:], c[1:],
              ground[0][None, :]]
    path = np.vstack(chunks)
    grab = 1 + len(a)
    release = grab + 1 + len(b)
    return path, ((grab, hold_s), (release, hold_s)), (grab, release)


def delivery_timeline(home, pickup, dropoff, parts: Sequence[np.ndarray],
                      kinematics: Kinematics = DEFAULT_KINEMATICS, *, grab_alt_m: float = 1.5,
                      cost: EnergyCost | None = None) -> tuple[FlightTimeline, tuple[int, int]]:
    """:func:`flight_timeline` of a delivery (see :func:`delivery_path`; holds of
    ``kinematics.gripper_hold_s``); also the timeline indices of the grab and release hovers."""
    path, holds, _ = delivery_path(home, pickup, dropoff, parts, grab_alt_m=grab_alt_m,
                                                 hold_s=kinematics.gripper_hold_s)
    tl = flight_timeline(path, kinematics, holds=holds, cost=cost)
    return tl, (tl.holds[0][0], tl.holds[1][0])
