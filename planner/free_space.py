"""Is what a vehicle will fly free of the world, and where is the nearest free ground point.

The planner proves each path it returns free (``plan``'s last guard), but a mission is more than the
planned paths: its take-off, the descents to a drop point and the climbs back, the landing. Those
vertical parts are added by the mission builders, after planning. :func:`track_defect` checks a whole
track, every segment of it, against the world in force: buildings and no-fly zones grown by the drone's
radius, and the world's bounds. :func:`nearest_free_ground` answers where a parcel could be dropped
instead when the asked point is inside a building or a zone.

Frame: the world's ENU metres (z above the ground of the origin). The margin here is the drone's radius
alone (:data:`~planner.problem.DEFAULT_DRONE_RADIUS_M`): this is the hard limit a vehicle must never
cross, not the planner's comfort clearance on top of it, so a track planned with clearance always passes
and a descent that brushes a wall closer than the drone's own radius does not.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.ops import nearest_points

from planner.problem import DEFAULT_DRONE_RADIUS_M
from planner.roadmap import context
from planner.world import World

__all__ = ["track_defect", "ground_defect", "nearest_free_ground", "GroundDefect"]

#: how far past the grown outline :func:`nearest_free_ground` puts its point (metres), so that the point
#: is free with room to spare rather than on the boundary
SNAP_MARGIN_M = 0.5
#: how far around the asked point :func:`nearest_free_ground` looks (metres)
SNAP_SEARCH_M = 200.0


def track_defect(world: World, track: np.ndarray, drone_radius_m: float = DEFAULT_DRONE_RADIUS_M) -> str | None:
    """None when every segment of ``track`` ((n, 3) ENU metres, the points in flying order) stays inside
    the bounds and out of every prism grown by ``drone_radius_m``; else the first segment that does not,
    in words naming the prism ("segment 7 (120.0, 80.0, 40.0) -> (120.0, 80.0, 1.5) enters obstacles[43]
    (id 'w22328074')")."""
    points = np.asarray(track, dtype=float).reshape(-1, 3)
    outside = [i for i, p in enumerate(points) if not world.bounds.contains(p)]
    if outside:
        first = outside[0]
        return f"point {first} {_fmt(points[first])} is outside the world bounds {list(world.bounds.as_tuple())}"
    checker = context(world, 0.0, drone_radius_m).checker
    if len(points) == 1:
        inside = checker.containing(points[0])
        return None if not inside else f"point 0 {_fmt(points[0])} is inside {_label(world, inside[0])}"
    free = checker.segments_free(points[:-1], points[1:])
    if bool(np.all(free)):
        return None
    i = int(np.argmin(free))
    a, b = points[i], points[i + 1]
    hit = checker.blocking(a, b) or checker.containing(a) or checker.containing(b)
    what = _label(world, hit[0]) if hit else "a prism"
    return f"segment {i} {_fmt(a)} -> {_fmt(b)} enters {what} (grown by the drone's radius, {drone_radius_m:g} m)"


@dataclass(frozen=True)
class GroundDefect:
    """Why a ground point cannot take a parcel, and the nearest one that can (None: none within
    :data:`SNAP_SEARCH_M`)."""

    reason: str
    nearest: tuple[float, float] | None


def ground_defect(world: World, xy: Sequence[float], margin_m: float) -> GroundDefect | None:
    """None when a vehicle can descend to the ground point ``xy`` (ENU metres): it is inside the bounds
    and no building or no-fly zone grown by ``margin_m`` covers it, at any height (a vehicle comes down
    the whole column from its cruise). Else the reason, naming the prism, and
    :func:`nearest_free_ground`."""
    x, y = float(xy[0]), float(xy[1])
    b = world.bounds
    if not (b.xmin <= x <= b.xmax and b.ymin <= y <= b.ymax):
        return GroundDefect(f"({x:g}, {y:g}) is outside the world bounds {list(b.as_tuple())}", None)
    point = shapely.Point(x, y)
    grown = context(world, 0.0, margin_m).checker  # the prisms grown by margin_m, with their tree
    for i in grown.prisms_near(x, y, x, y):
        if grown.world.prisms[i].shape.intersects(point):
            where = "inside" if world.prisms[i].shape.intersects(point) else f"within {margin_m:g} m of"
            return GroundDefect(f"({x:g}, {y:g}) is {where} {_label(world, int(i))}",
                                nearest_free_ground(world, (x, y), margin_m))
    return None


def nearest_free_ground(world: World, xy: Sequence[float], margin_m: float) -> tuple[float, float] | None:
    """The ground point nearest ``xy`` (ENU metres) that is at least ``margin_m`` from every building and
    no-fly zone footprint and inside the bounds, :data:`SNAP_MARGIN_M` past the grown outlines; None
    when there is none within :data:`SNAP_SEARCH_M`. The grown footprints near the point are joined
    (shapely ``union_all``), so a point between two buildings is moved out of both at once; a courtyard
    (a hole of the union) is free ground too."""
    x, y = float(xy[0]), float(xy[1])
    lo_x, lo_y, hi_x, hi_y = x - SNAP_SEARCH_M, y - SNAP_SEARCH_M, x + SNAP_SEARCH_M, y + SNAP_SEARCH_M
    window = shapely.box(lo_x, lo_y, hi_x, hi_y)
    checker = context(world, 0.0, margin_m).checker
    grown = [checker.world.prisms[i].shape.buffer(SNAP_MARGIN_M) for i in checker.prisms_near(lo_x, lo_y, hi_x, hi_y)]
    b = world.bounds
    inner = shapely.box(b.xmin, b.ymin, b.xmax, b.ymax)
    free = inner.intersection(window).difference(shapely.union_all(grown)) if grown else inner.intersection(window)
    if free.is_empty:
        return None
    point = shapely.Point(x, y)
    if free.contains(point):
        return (x, y)
    nearest = nearest_points(free, point)[0]
    return (round(nearest.x, 2), round(nearest.y, 2))


def _label(world: World, index: int) -> str:
    n_obs = len(world.obstacles)
    group, i = ("obstacles", index) if index < n_obs else ("no_fly", index - n_obs)
    return world.prisms[index].label(i, group)


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{float(v):.1f}" for v in p) + ")"
