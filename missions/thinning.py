"""Thinning a planned path: drop points that add nothing, never leave the planned corridor.

A planner's path may carry many (nearly) collinear points: grid steps, densified segments, layers.
:func:`thin_path` removes them with a 3-D Douglas-Peucker pass: a run of points is replaced by the chord
between its ends only if every removed point lies within ``tolerance_m`` of that chord. Because the
chord's tube is convex and the original run goes continuously from one end to the other, the thinned
path and the planned one are then within ``tolerance_m`` of each other everywhere (Hausdorff distance):
the thinned path stays inside the corridor of that half-width around the plan.

Choice: the corridor is the plan's, so ``tolerance_m`` should stay well below the clearance the path was
planned with (default 0.25 m against the planner's 2 m). For a hard guarantee pass ``segment_free``
(e.g. ``CollisionChecker(world.inflated(r)).segment_free``): a chord it refuses is split again.

>>> import numpy as np
>>> thin_path(np.array([[0, 0, 10], [1, 0, 10], [2, 0.01, 10], [3, 0, 10], [3, 5, 10]])).tolist()
[[0.0, 0.0, 10.0], [3.0, 0.0, 10.0], [3.0, 5.0, 10.0]]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["thin_path", "max_deviation"]

SegmentCheck = Callable[[Sequence[float], Sequence[float]], bool]


def _distances_to_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    denom = float(ab @ ab)
    if denom == 0.0:
        return np.linalg.norm(points - a, axis=1)
    t = np.clip((points - a) @ ab / denom, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def thin_path(path, tolerance_m: float = 0.25, segment_free: SegmentCheck | None = None) -> np.ndarray:
    """Remove points of an (n, 3) ENU path (metres) that lie within ``tolerance_m`` of the chord that
    replaces them; first and last points always stay. Returns a new (m, 3) float array, m <= n.

    Consecutive duplicate points are dropped first.
    """
    pts = np.asarray(path, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"path must be (n, 3) ENU metres, got shape {pts.shape}")
    if len(pts) <= 2:
        return pts.copy()
    keep_dup = np.ones(len(pts), dtype=bool)
    keep_dup[1:] = np.any(np.abs(np.diff(pts, axis=0)) > 1e-9, axis=1)
    pts = pts[keep_dup]
    if len(pts) <= 2:
        return pts.copy()
    keep = np.zeros(len(pts), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        d = _distances_to_segment(pts[i + 1:j], pts[i], pts[j])
        k = int(np.argmax(d))
        if d[k] > tolerance_m or (segment_free is not None and not segment_free(pts[i], pts[j])):
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return pts[keep]


def max_deviation(original, thinned) -> float:
    """Largest distance (metres) from a point of ``original`` to the polyline ``thinned``."""
    orig = np.asarray(original, dtype=float)
    thin = np.asarray(thinned, dtype=float)
    if len(thin) == 1:
        return float(np.max(np.linalg.norm(orig - thin[0], axis=1)))
    best = np.full(len(orig), np.inf)
    for a, b in zip(thin[:-1], thin[1:], strict=True):
        best = np.minimum(best, _distances_to_segment(orig, a, b))
    return float(best.max())
