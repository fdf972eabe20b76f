"""The bounded search region of thesis chapter 4: a padded rectangle around start and goal, widened until
a path is found or the whole world has been searched.

Frame: ENU metres; a region is a rectangle in x, y (it always spans the full height of the bounds).

Choices:

* The first padding is proportional to the straight distance (thesis 4.1): ``0.2 * d_xy + 30 m``. When the
  search exhausts a region without a path, the padding doubles (``recalculate()`` of Algorithm 2), until
  the region is the whole world; only then is "no path" reported.
* When a path of cost ``C`` is found, :func:`exit_bound` gives a lower bound of the cost of any path that
  leaves the region (every such path touches a side of the region, and ``move_cost >= w_length * length``).
  When ``C`` exceeds it, the planner searches once more in the bounding box of the ellipsoid that holds
  every path of length ``<= C / w_length`` (:func:`ellipse_region`), so no cheaper path can lie outside
  the searched region.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.world import Bounds

__all__ = ["Region", "initial_region", "widened", "ellipse_region", "exit_bound"]


@dataclass(frozen=True)
class Region:
    """A rectangle in x, y (metres) clipped to the world's bounds; ``whole`` when it is the whole world."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float
    bounds: Bounds

    @property
    def whole(self) -> bool:
        b = self.bounds
        return (self.xmin <= b.xmin and self.ymin <= b.ymin and self.xmax >= b.xmax
                and self.ymax >= b.ymax)

    def union(self, other: Region) -> Region:
        return _clipped(min(self.xmin, other.xmin), min(self.ymin, other.ymin),
                        max(self.xmax, other.xmax), max(self.ymax, other.ymax), self.bounds)

    def open_sides(self) -> dict[str, float]:
        """The sides of the region that are not sides of the world (a path could leave through them)."""
        b = self.bounds
        sides = {}
        if self.xmin > b.xmin:
            sides["xmin"] = self.xmin
        if self.xmax < b.xmax:
            sides["xmax"] = self.xmax
        if self.ymin > b.ymin:
            sides["ymin"] = self.ymin
        if self.ymax < b.ymax:
            sides["ymax"] = self.ymax
        return sides

    def as_list(self) -> list[float]:
        return [self.xmin, self.ymin, self.xmax, self.ymax]


def _clipped(x0: float, y0: float, x1: float, y1: float, b: Bounds) -> Region:
    return Region(max(x0, b.xmin), max(y0, b.ymin), min(x1, b.xmax), min(y1, b.ymax), b)


def initial_region(bounds: Bounds, start: np.ndarray, goal: np.ndarray, pad_m: float | None = None) -> Region:
    """The rectangle with start and goal at opposite corners, padded by ``pad_m`` (default 0.2 d + 30 m)."""
    if pad_m is None:
        pad_m = 0.2 * float(np.hypot(*(goal[:2] - start[:2]))) + 30.0
    lo = np.minimum(start[:2], goal[:2]) - pad_m
    hi = np.maximum(start[:2], goal[:2]) + pad_m
    return _clipped(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]), bounds)


def widened(region: Region, start: np.ndarray, goal: np.ndarray) -> Region:
    """The next region after an exhausted one: padding doubled (at least 100 m more on each side)."""
    lo = np.minimum(start[:2], goal[:2])
    hi = np.maximum(start[:2], goal[:2])
    pad = max(lo[0] - region.xmin, lo[1] - region.ymin, region.xmax - hi[0], region.ymax - hi[1], 0.0)
    pad = max(2.0 * pad, pad + 100.0)
    return _clipped(float(lo[0] - pad), float(lo[1] - pad), float(hi[0] + pad), float(hi[1] + pad),
                    region.bounds)


def ellipse_region(bounds: Bounds, start: np.ndarray, goal: np.ndarray, length_m: float) -> Region:
    """The x-y bounding box of {q : |q - start| + |q - goal| <= length_m} (a prolate spheroid), clipped."""
    c = (start + goal) / 2.0
    f = float(np.linalg.norm(goal - start)) / 2.0
    a = max(length_m / 2.0, f)
    b = math.sqrt(max(a * a - f * f, 0.0))
    u = (goal - start) / (2 * f) if f > 0 else np.array([1.0, 0.0, 0.0])
    half = [math.sqrt(a * a * u[i] ** 2 + b * b * (1 - u[i] ** 2)) for i in (0, 1)]
    return _clipped(c[0] - half[0] - 1.0, c[1] - half[1] - 1.0, c[0] + half[0] + 1.0, c[1] + half[1] + 1.0,
                    bounds)


def exit_bound(region: Region, start: np.ndarray, goal: np.ndarray) -> float:
    """Lower bound (metres) of the length of any path from start to goal that leaves ``region``.

    Such a path touches an open side (a vertical plane); the shortest path touching a plane is the
    straight line to the goal mirrored in it. ``inf`` for the whole world.
    """
    best = math.inf
    for side, v in region.open_sides().items():
        axis = 0 if side.startswith("x") else 1
        mirrored = goal.copy()
        mirrored[axis] = 2 * v - goal[axis]
        best = min(best, float(np.linalg.norm(mirrored - start)))
    return best
