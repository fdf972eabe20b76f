"""Geofence (mission type 1) and rally points (mission type 2) from a world.

* The world's bounds become one inclusion polygon (the vehicle must stay over it).
* Each no-fly zone becomes an exclusion polygon, or an exclusion circle when the zone is a circle;
  with ``include_buildings=True`` every building footprint does too.
* A fence has no heights: MAVLink fence vertices carry no altitude, so an exclusion polygon forbids
  the whole column over the footprint, and the autopilot checks only footprints (PX4 checks only
  waypoints, not the legs between them). A building the plan flies *over* must therefore stay out of
  the fence (the default), and the heights are the planner's to respect: it checks every segment
  against the prisms.
* Charging stations (ENU points) become rally points (frame 3: see :func:`rally_point`).

Encoding as in common.xml and MAVSDK's geofence plugin: frame GLOBAL_INT (5), polygon vertices sent
consecutively with param1 = the vertex count on every vertex, circles with param1 = radius in metres,
z = 0 (reserved), counter-clockwise rings (any orientation is valid MAVLink; QGC's docs say clockwise).

>>> from planner import World
>>> w = World.from_dict({"version": 1, "origin": {"lat": 47.4, "lon": 8.5, "alt": 400},
...     "bounds": [0, 0, 0, 100, 100, 50], "obstacles": [],
...     "no_fly": [{"circle": [50, 50, 10], "zmin": 0, "zmax": 50}]})
>>> [(i.command, i.param1) for i in fence_from_world(w)][-2:]
[(5001, 4.0), (5004, 10.0)]
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from pymavlink.dialects.v20 import common as mavlink

from missions.errors import MissionBuildError
from missions.items import MissionItem, renumber
from planner.geo import Origin, enu_to_geodetic, to_e7

__all__ = [
    "FencePolygon",
    "FenceCircle",
    "Fence",
    "fence_from_world",
    "rally_items",
    "rally_point",
    "polygon_items",
    "circle_items",
    "return_point_item",
]

#: Fence polygon vertices (inclusion, exclusion): param1 is the vertex count of their polygon.
_VERTEX_COMMANDS = (mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)


@dataclass(frozen=True)
class FencePolygon:
    """A fence polygon: vertices as (lat_e7, lon_e7) pairs, not closed; inclusion or exclusion."""

    vertices: tuple[tuple[int, int], ...]
    inclusion: bool


@dataclass(frozen=True)
class FenceCircle:
    """A fence circle: centre (lat_e7, lon_e7), radius metres; inclusion or exclusion."""

    center: tuple[int, int]
    radius_m: float
    inclusion: bool


@dataclass(frozen=True)
class Fence:
    """A fence plan as shapes: what ``.plan`` files hold; :meth:`items` / :meth:`from_items` convert.

    ``return_point`` is (lat_e7, lon_e7, alt_m) or None.
    """

    polygons: tuple[FencePolygon, ...] = ()
    circles: tuple[FenceCircle, ...] = ()
    return_point: tuple[int, int, float] | None = None

    def items(self) -> tuple[MissionItem, ...]:
        out: list[MissionItem] = []
        if self.return_point is not None:
            out.append(return_point_item(*self.return_point))
        for poly in self.polygons:
            out += polygon_items(poly.vertices, poly.inclusion)
        for c in self.circles:
            out += circle_items(c.center, c.radius_m, c.inclusion)
        return renumber(out, mavlink.MAV_MISSION_TYPE_FENCE)

    @classmethod
    def from_items(cls, items: Sequence[MissionItem]) -> Fence:
        """Group consecutive vertices into polygons (a new one when the kind or count changes)."""
        polys, circles, ret = [], [], None
        i = 0
        while i < len(items):
            it = items[i]
            if it.command in _VERTEX_COMMANDS:
                n = int(it.param1 + 0.5)
                run = items[i:i + n]
                if n < 3 or len(run) < n or any(v.command != it.command for v in run):
                    raise MissionBuildError(f"fence item {it.seq}: polygon of {it.param1:g} vertices is broken")
                polys.append(FencePolygon(tuple((v.x, v.y) for v in run),
                                          it.command == mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION))
                i += n
                continue
            if it.command in (mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION):
                circles.append(FenceCircle((it.x, it.y), it.param1,
                                           it.command == mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION))
            elif it.command == mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT:
                ret = (it.x, it.y, it.z)
            else:
                raise MissionBuildError(f"fence item {it.seq}: command {it.command} is not a fence command")
            i += 1
        return cls(tuple(polys), tuple(circles), ret)


def _fence_item(command: int, lat_e7: int, lon_e7: int, param1: float, z: float = 0.0) -> MissionItem:
    return MissionItem(0, mavlink.MAV_FRAME_GLOBAL_INT, command, float(param1), 0.0, 0.0, 0.0, lat_e7, lon_e7, z,
                       autocontinue=0, mission_type=mavlink.MAV_MISSION_TYPE_FENCE)


def polygon_items(vertices: Sequence[tuple[int, int]], inclusion: bool) -> list[MissionItem]:
    """Vertex items of one polygon ((lat_e7, lon_e7) pairs, >= 3, not closed); seq 0, renumber later."""
    if len(vertices) < 3:
        raise MissionBuildError(f"a fence polygon needs at least 3 vertices, got {len(vertices)}")
    cmd = (mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if inclusion
           else mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
    return [_fence_item(cmd, lat, lon, len(vertices)) for lat, lon in vertices]


def circle_items(center: tuple[int, int], radius_m: float, inclusion: bool) -> list[MissionItem]:
    cmd = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION if inclusion else mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
    return [_fence_item(cmd, center[0], center[1], radius_m)]


def return_point_item(lat_e7: int, lon_e7: int, alt_m: float) -> MissionItem:
    return _fence_item(mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT, lat_e7, lon_e7, 0.0, alt_m)


def _ring_e7(xy: np.ndarray, origin: Origin) -> tuple[tuple[int, int], ...]:
    ring = shapely.geometry.polygon.orient(shapely.Polygon(xy), sign=1.0)  # counter-clockwise
    pts = np.asarray(ring.exterior.coords)[:-1]
    lat, lon, _ = enu_to_geodetic(pts[:, 0], pts[:, 1], np.zeros(len(pts)), origin)
    return tuple(zip(to_e7(lat).tolist(), to_e7(lon).tolist(), strict=True))


def _center_e7(cx: float, cy: float, origin: Origin) -> tuple[int, int]:
    lat, lon, _ = enu_to_geodetic(cx, cy, 0.0, origin)
    return to_e7(float(lat)), to_e7(float(lon))


def fence_from_world(world, *, include_buildings: bool = False, inclusion: bool = True,
                     return_point_enu: Sequence[float] | None = None) -> tuple[MissionItem, ...]:
    """The geofence plan of a world: bounds as inclusion polygon, no-fly zones (and optionally
    buildings) as exclusion polygons or circles. Items numbered 0..n-1, mission_type 1."""
    origin = world.origin
    polys: list[FencePolygon] = []
    circles: list[FenceCircle] = []
    if inclusion:
        b = world.bounds
        rect = np.array([[b.xmin, b.ymin], [b.xmax, b.ymin], [b.xmax, b.ymax], [b.xmin, b.ymax]])
        polys.append(FencePolygon(_ring_e7(rect, origin), True))
    zones = list(world.no_fly) + (list(world.obstacles) if include_buildings else [])
    for prism in zones:
        if prism.kind == "circle" and prism.circle is not None:
            cx, cy, r = prism.circle
            circles.append(FenceCircle(_center_e7(cx, cy, origin), float(r), False))
        else:
            polys.append(FencePolygon(_ring_e7(np.asarray(prism.footprint), origin), False))
    ret = None
    if return_point_enu is not None:
        x, y, z = (float(v) for v in return_point_enu[:3])
        lat, lon = _center_e7(x, y, origin)
        ret = (lat, lon, z)
    return Fence(tuple(polys), tuple(circles), ret).items()


def rally_point(lat_e7: int, lon_e7: int, alt_m: float) -> MissionItem:
    """One rally point (altitude metres above home), in frame GLOBAL_RELATIVE_ALT (3) with degE7 x / y.

    Frame 3, not its _INT twin 6: PX4 v1.15.4 stores a rally point's frame as sent and its RTL takes only
    frames 0 and 3 (``navigator/rtl.cpp``, "RTL: unsupported MAV_FRAME" for any other; seen on its SITL,
    where a frame-6 rally point then had every mission refused with "Switching to Mission is currently
    not available"). ArduCopter reads rally points back in frame 3 whatever was sent."""
    return MissionItem(0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_CMD_NAV_RALLY_POINT, x=lat_e7, y=lon_e7,
                       z=float(alt_m), autocontinue=0, mission_type=mavlink.MAV_MISSION_TYPE_RALLY)


def rally_items(points_enu: Iterable[Sequence[float]], origin: Origin, *, alt_m: float = 30.0,
                home_z_m: float = 0.0) -> tuple[MissionItem, ...]:
    """Rally points over ENU points (e.g. charging stations), ``alt_m`` above home (``home_z_m``)
    plus the point's own height. Numbered 0..n-1, mission_type 2."""
    out = []
    for p in points_enu:
        v = [float(a) for a in p]
        z = v[2] if len(v) > 2 else 0.0
        lat, lon = _center_e7(v[0], v[1], origin)
        out.append(rally_point(lat, lon, z - home_z_m + alt_m))
    return renumber(out, mavlink.MAV_MISSION_TYPE_RALLY)
