"""A vehicle's geofence from its fence plan (mission type 1), checked on the whole flown track.

Zones (common.xml): inclusion and exclusion polygons (NAV_FENCE_POLYGON_VERTEX_*, param1 = vertex
count on every vertex, consecutive items), inclusion and exclusion circles (param1 = radius m).
Fences are 2-D: a zone covers all heights. Inclusion groups (param2) follow the spec: the vehicle must
be inside all zones of some group. The check runs on the segment flown since the last check (not on
waypoints, which is where PX4 stops, PX4/PX4-Autopilot#22255): a track that cuts the corner of an
exclusion zone between two checks is still a breach.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import shapely
from pymavlink.dialects.v20 import common as mavlink
from shapely.geometry import LineString, Point, Polygon

from planner.geo import Origin, geodetic_to_enu

__all__ = ["FenceMonitor"]

_POLY_IN = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
_POLY_OUT = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
_CIRCLE_IN = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
_CIRCLE_OUT = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
_RETURN = mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT


class FenceMonitor:
    """A vehicle's geofence as it checks it: inclusion groups and exclusion zones in the swarm's ENU frame (metres)."""

    def __init__(self, inclusion: dict[int, list] | None = None, exclusion: list | None = None) -> None:
        self.inclusion = inclusion or {}
        self.exclusion = exclusion or []
        for g in self.inclusion.values():
            for z in g:
                shapely.prepare(z)
        for z in self.exclusion:
            shapely.prepare(z)
        self._last: np.ndarray | None = None
        self._breached = False

    @property
    def empty(self) -> bool:
        return not self.inclusion and not self.exclusion

    @classmethod
    def from_items(cls, items, origin: Origin) -> FenceMonitor:
        """Build from fence plan items (MissionItem, degE7 x/y)."""
        inclusion: dict[int, list] = defaultdict(list)
        exclusion: list = []
        items = list(items)
        k = 0
        while k < len(items):
            it = items[k]
            xy = _enu(it, origin)
            if it.command in (_POLY_IN, _POLY_OUT):
                n = max(int(it.param1 + 0.5), 3)
                ring = [_enu(items[j], origin) for j in range(k, min(k + n, len(items)))]
                zone = Polygon(ring)
                (inclusion[int(it.param2)] if it.command == _POLY_IN else exclusion).append(zone)
                k += n
                continue
            if it.command in (_CIRCLE_IN, _CIRCLE_OUT):
                zone = Point(xy).buffer(float(it.param1), quad_segs=32)
                (inclusion[int(it.param2)] if it.command == _CIRCLE_IN else exclusion).append(zone)
            k += 1
        return cls(dict(inclusion), exclusion)

    def check(self, xy: np.ndarray) -> str | None:
        """The breach (a sentence) on the segment from the last checked point to ``xy``, or None.

        Reports a breach once; it is reported again only after the vehicle has been back inside.
        """
        xy = np.asarray(xy, dtype=float)[:2]
        last, self._last = self._last, xy.copy()
        if self.empty:
            return None
        seg = LineString([last, xy]) if last is not None and np.any(last != xy) else Point(xy)
        what = None
        for zone in self.exclusion:
            if zone.intersects(seg):
                what = "entered an exclusion zone"
                break
        if what is None and self.inclusion:
            if not any(all(z.contains(seg) for z in group) for group in self.inclusion.values()):
                what = "left the inclusion zone"
        if what is None:
            self._breached = False
            return None
        if self._breached:
            return None
        self._breached = True
        return what

    @property
    def breached(self) -> bool:
        """True while the vehicle is outside the fence (since the last check)."""
        return self._breached

    def reset_track(self) -> None:
        self._last = None


def _enu(item, origin: Origin) -> tuple[float, float]:
    x, y, _ = geodetic_to_enu(item.x / 1e7, item.y / 1e7, origin.alt, origin)
    return float(x), float(y)
