"""From a planned path (ENU metres) to MAVLink mission items, and the fleet's delivery leg.

:func:`path_to_mission` turns one path into: NAV_TAKEOFF (over the first point, to the altitude of the
first point in the air), an optional DO_CHANGE_SPEED, one NAV_WAYPOINT per point (param1 hold s, param2
acceptance radius m, param4 yaw NaN = keep the autopilot's), and an ending: NAV_LAND where the path
ends, NAV_LOITER_UNLIM there, NAV_RETURN_TO_LAUNCH, or nothing. Altitudes are metres above home
(``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``), home being at ENU height ``home_z_m`` (0: the world's ground).

:func:`delivery_mission` is the fleet's leg: home station -> pickup (grab) -> drop-off (release) ->
home, land; each part is planned around the buildings by the ``plan_path`` callable (for instance
:func:`planner_paths`, which calls ``planner.plan``), so this module needs no planner itself.

Choices:

* Takeoff altitude: the first path point if it is at least ``takeoff_min_alt_m`` above home (planners
  start in the air, e.g. ``(x, y, 10)``), else the second point's. The take-off is vertical, so the
  first waypoint sits over the take-off point.
* Grab / release ``"hover"`` (default): descend over the station to ``grab_alt_m`` above the ground,
  hold ``grab_hold_s``, DO_GRIPPER (param1 instance 1, param2 1 grab / 0 release), climb back. With
  ``"land"``: NAV_LAND there, DO_GRIPPER, NAV_TAKEOFF. PX4 disarms after a landing in a mission and
  the remaining items then need a new start, so hovering is what a fleet flies unattended.
* Points are thinned (:func:`missions.thinning.thin_path`) only when ``thin_tolerance_m`` is given.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from missions.errors import MissionBuildError
from missions.items import MissionItem, enu_item, enu_items, renumber
from missions.thinning import thin_path
from planner.geo import Origin

__all__ = [
    "FlightSettings",
    "ENDINGS",
    "path_to_mission",
    "waypoint_items",
    "DeliveryMission",
    "delivery_mission",
    "planner_paths",
    "GRIPPER_RELEASE",
    "GRIPPER_GRAB",
]

ENDINGS = ("land", "loiter", "rtl", "none")
GRIPPER_RELEASE, GRIPPER_GRAB = 0, 1
PathPlanner = Callable[[Sequence[float], Sequence[float]], np.ndarray]


@dataclass(frozen=True)
class FlightSettings:
    """How waypoints are flown: metres, seconds, m/s, degrees.

    ``speed_mps`` None keeps the autopilot's cruise speed (no DO_CHANGE_SPEED); ``yaw_deg`` NaN lets
    the autopilot point the nose along the leg.
    """

    acceptance_radius_m: float = 2.0
    hold_s: float = 0.0
    speed_mps: float | None = None
    yaw_deg: float = math.nan
    takeoff_min_alt_m: float = 2.5


def _as_path(path) -> np.ndarray:
    pts = np.asarray(path, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 1:
        raise MissionBuildError(f"a path must be an (n, 3) array of ENU metres, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise MissionBuildError("a path point is not finite (NaN or inf)")
    return pts


def _speed_item(speed_mps: float) -> MissionItem:
    if not speed_mps > 0:
        raise MissionBuildError(f"speed must be > 0 m/s, got {speed_mps}")
    # param1 1 = ground speed, param3 -1 = throttle unchanged (common.xml)
    return MissionItem(0, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_CHANGE_SPEED, 1.0, float(speed_mps), -1.0, 0.0)


def waypoint_items(path, origin: Origin, settings: FlightSettings = FlightSettings(),
                   home_z_m: float = 0.0) -> list[MissionItem]:
    """One NAV_WAYPOINT per point of an (n, 3) ENU path (seq 0; renumber when assembling)."""
    params = (settings.hold_s, settings.acceptance_radius_m, 0.0, settings.yaw_deg)
    return enu_items(mavlink.MAV_CMD_NAV_WAYPOINT, _as_path(path), origin, home_z_m=home_z_m, params=params)


def path_to_mission(
    path,
    origin: Origin,
    *,
    home_z_m: float = 0.0,
    ending: str = "land",
    takeoff: bool = True,
    settings: FlightSettings = FlightSettings(),
    thin_tolerance_m: float | None = None,
) -> tuple[MissionItem, ...]:
    """A whole mission for one path (ENU metres, the world's ``origin``), numbered 0..n-1.

    ``ending`` is one of ``"land"`` (NAV_LAND at the last point), ``"loiter"`` (NAV_LOITER_UNLIM
    there), ``"rtl"`` (NAV_RETURN_TO_LAUNCH) or ``"none"``.
    """
    if ending not in ENDINGS:
        raise MissionBuildError(f"ending must be one of {', '.join(ENDINGS)}, got {ending!r}")
    pts = _as_path(path)
    if thin_tolerance_m is not None and len(pts) > 2:
        pts = thin_path(pts, thin_tolerance_m)
    items: list[MissionItem] = []
    if takeoff:
        items.append(_takeoff_item(pts, origin, home_z_m, settings))
        if pts[0, 2] - home_z_m < settings.takeoff_min_alt_m and len(pts) > 1:
            pts = pts[1:]  # the first point is on the ground: the take-off replaces it
    if settings.speed_mps is not None:
        items.append(_speed_item(settings.speed_mps))
    items += waypoint_items(pts, origin, settings, home_z_m)
    items += _ending_items(ending, pts[-1], origin, home_z_m)
    return renumber(items)


def _takeoff_item(pts: np.ndarray, origin: Origin, home_z_m: float, settings: FlightSettings) -> MissionItem:
    z = pts[0, 2]
    if z - home_z_m < settings.takeoff_min_alt_m and len(pts) > 1:
        z = pts[1, 2]
    if z - home_z_m < settings.takeoff_min_alt_m:
        raise MissionBuildError(
            f"take-off altitude {z - home_z_m:.1f} m above home is below {settings.takeoff_min_alt_m} m")
    # param1 pitch 0, param4 yaw NaN (keep)
    return enu_item(0, mavlink.MAV_CMD_NAV_TAKEOFF, (pts[0, 0], pts[0, 1], z), origin, home_z_m=home_z_m,
                    params=(0.0, 0.0, 0.0, math.nan))


def _ending_items(ending: str, last: np.ndarray, origin: Origin, home_z_m: float) -> list[MissionItem]:
    if ending == "land":
        ground = (last[0], last[1], home_z_m)
        return [enu_item(0, mavlink.MAV_CMD_NAV_LAND, ground, origin, home_z_m=home_z_m,
                         params=(0.0, 0.0, 0.0, math.nan))]
    if ending == "loiter":
        return [enu_item(0, mavlink.MAV_CMD_NAV_LOITER_UNLIM, last, origin, home_z_m=home_z_m,
                         params=(0.0, 0.0, 0.0, math.nan))]
    if ending == "rtl":
        return [MissionItem(0, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)]
    return []


def _gripper_item(action: int) -> MissionItem:
    return MissionItem(0, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_GRIPPER, 1.0, float(action))


@dataclass(frozen=True)
class DeliveryMission:
    """A delivery leg: the mission items and the three planned paths (ENU metres) it flies."""

    items: tuple[MissionItem, ...]
    paths: tuple[np.ndarray, np.ndarray, np.ndarray]

    @property
    def track(self) -> np.ndarray:
        """The planned paths joined (ENU metres), without the vertical grab / release moves."""
        return np.vstack(self.paths)


def delivery_mission(
    origin: Origin,
    home,
    pickup,
    dropoff,
    plan_path: PathPlanner,
    *,
    cruise_alt_m: float = 30.0,
    grab: str = "hover",
    grab_alt_m: float = 1.5,
    grab_hold_s: float = 2.0,
    settings: FlightSettings = FlightSettings(),
    thin_tolerance_m: float | None = 0.25,
) -> DeliveryMission:
    """Home station -> pickup (grab) -> drop-off (release) -> home, land.

    ``home``, ``pickup``, ``dropoff`` are ENU ground points ``(x, y)`` or ``(x, y, z_ground)``
    (metres); ``plan_path(start, goal)`` returns an (n, 3) ENU path between two points at
    ``cruise_alt_m`` above each station's ground. ``grab`` is ``"hover"`` or ``"land"`` (see the
    module docstring). Home is the home station (altitudes relative to it).
    """
    if grab not in ("hover", "land"):
        raise MissionBuildError(f"grab must be 'hover' or 'land', got {grab!r}")
    stations = [_ground(p, name) for p, name in ((home, "home"), (pickup, "pickup"), (dropoff, "dropoff"))]
    home_z = stations[0][2]
    air = [s + np.array([0.0, 0.0, cruise_alt_m]) for s in stations]
    legs = (air[0], air[1]), (air[1], air[2]), (air[2], air[0])
    paths = []
    for a, b in legs:
        p = _as_path(plan_path(tuple(a), tuple(b)))
        if thin_tolerance_m is not None:
            p = thin_path(p, thin_tolerance_m)
        paths.append(p)
    items = [_takeoff_item(air[0][None, :], origin, home_z, settings)]
    if settings.speed_mps is not None:
        items.append(_speed_item(settings.speed_mps))
    items += waypoint_items(paths[0], origin, settings, home_z)
    items += _station_items(stations[1], cruise_alt_m, GRIPPER_GRAB, grab, grab_alt_m, grab_hold_s,
                            origin, home_z, settings)
    items += waypoint_items(paths[1][1:], origin, settings, home_z)
    items += _station_items(stations[2], cruise_alt_m, GRIPPER_RELEASE, grab, grab_alt_m, grab_hold_s,
                            origin, home_z, settings)
    items += waypoint_items(paths[2][1:], origin, settings, home_z)
    items += _ending_items("land", paths[2][-1], origin, home_z)
    return DeliveryMission(renumber(items), tuple(paths))


def _ground(p, name: str) -> np.ndarray:
    v = np.asarray(p, dtype=float).ravel()
    if v.size not in (2, 3) or not np.all(np.isfinite(v)):
        raise MissionBuildError(f"{name} must be (x, y) or (x, y, z) ENU metres, got {p!r}")
    return np.array([v[0], v[1], v[2] if v.size == 3 else 0.0])


def _station_items(ground: np.ndarray, cruise_alt_m: float, action: int, how: str, grab_alt_m: float,
                   hold_s: float, origin: Origin, home_z: float, settings: FlightSettings) -> list[MissionItem]:
    above = ground + np.array([0.0, 0.0, cruise_alt_m])
    if how == "land":
        land = enu_item(0, mavlink.MAV_CMD_NAV_LAND, ground, origin, home_z_m=home_z, params=(0.0, 0.0, 0.0, math.nan))
        up = enu_item(0, mavlink.MAV_CMD_NAV_TAKEOFF, above, origin, home_z_m=home_z, params=(0.0, 0.0, 0.0, math.nan))
        return [land, _gripper_item(action), up]
    low = ground + np.array([0.0, 0.0, grab_alt_m])
    down = waypoint_items(low[None, :], origin, replace(settings, hold_s=hold_s), home_z)[0]
    back = waypoint_items(above[None, :], origin, settings, home_z)[0]
    return [down, _gripper_item(action), back]


def planner_paths(world, **plan_options) -> PathPlanner:
    """A ``plan_path`` for :func:`delivery_mission` that calls ``planner.plan(world, a, b, **options)``."""
    from planner import plan

    def plan_path(start, goal) -> np.ndarray:
        return plan(world, start, goal, **plan_options).path

    return plan_path
