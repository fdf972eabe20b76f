"""An independent check of planned paths: sampled 3D distances to the *real* prisms with shapely.

It shares nothing with ``planner.collision``: no inflation, no broad phase, no slab test. A point is
safe when its distance to every real prism is at least the margin (drone radius + clearance): the
inflated prisms the planners avoid contain the Minkowski sum of each prism with a ball of that radius.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon


def samples(path: np.ndarray, step_m: float = 0.05) -> np.ndarray:
    path = np.asarray(path, dtype=float)
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / step_m)) + 1)
        t = np.linspace(0.0, 1.0, n)[1:, None]
        out.append(a + t * (b - a))
    return np.concatenate(out)


def min_clearance(world, path: np.ndarray, step_m: float = 0.05, horizon_m: float = 10.0) -> float:
    """Smallest 3D distance (m) from the sampled path to any real obstacle or no-fly zone (capped at
    ``horizon_m``: prisms farther from every sample than that are skipped)."""
    pts = samples(path, step_m)
    best = horizon_m
    b = world.bounds
    for p in world.prisms:
        poly = Polygon(p.footprint)
        x0, y0, x1, y1 = poly.bounds
        near = ((pts[:, 0] > x0 - horizon_m) & (pts[:, 0] < x1 + horizon_m)
                & (pts[:, 1] > y0 - horizon_m) & (pts[:, 1] < y1 + horizon_m))
        if not near.any():
            continue
        dh = shapely.distance(poly, shapely.points(pts[near, :2]))
        inside = shapely.contains_xy(poly, pts[near, 0], pts[near, 1])
        dh = np.where(inside, 0.0, dh)
        z = pts[near, 2]
        below = np.where(p.zmin <= b.zmin, 0.0, np.maximum(p.zmin - z, 0.0))
        above = np.where(p.zmax >= b.zmax, 0.0, np.maximum(z - p.zmax, 0.0))
        dv = np.maximum(below, above)
        d = np.sqrt(dh * dh + dv * dv)
        if len(d):
            best = min(best, float(d.min()))
    return best


def assert_path_safe(world, path: np.ndarray, margin_m: float, start=None, goal=None) -> None:
    path = np.asarray(path, dtype=float)
    if start is not None:
        assert np.allclose(path[0], start), (path[0], start)
    if goal is not None:
        assert np.allclose(path[-1], goal), (path[-1], goal)
    b = world.bounds
    lo = np.array([b.xmin, b.ymin, b.zmin]) - 1e-9
    hi = np.array([b.xmax, b.ymax, b.zmax]) + 1e-9
    assert np.all(path >= lo) and np.all(path <= hi), "path leaves the bounds"
    clearance = min_clearance(world, path)
    assert clearance >= margin_m - 1e-3, f"path comes within {clearance:.4f} m of an obstacle (margin {margin_m})"
