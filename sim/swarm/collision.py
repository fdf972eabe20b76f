"""Crash detection against the buildings of a world (``--world``), for all vehicles at once.

A vehicle crashes when its position is inside a building prism (footprint and ``zmin..zmax``). The
broad phase compares every vehicle with every prism's bounding box in one numpy expression; only the
pairs inside a box are tested exactly (shapely ``contains_xy``). Checked every physics step: at 12 m/s
and 50 Hz a vehicle moves 0.24 m per step, less than any wall is thick. No-fly zones are not solid;
they are the planner's and the fence's business.
"""

from __future__ import annotations

import numpy as np
import shapely

from planner.world import World

__all__ = ["BuildingChecker"]


class BuildingChecker:
    """Which vehicles are inside which building of ``world`` (ENU metres of the world's frame)."""

    def __init__(self, world: World | None) -> None:
        prisms = world.obstacles if world is not None else ()
        self.prisms = prisms
        self.box = np.array([p.bbox for p in prisms], dtype=float).reshape(-1, 6)
        self.shapes = [p.shape for p in prisms]
        for s in self.shapes:
            shapely.prepare(s)

    def hits(self, pos: np.ndarray, mask: np.ndarray) -> list[tuple[int, int]]:
        """(vehicle row, prism index) of every vehicle in ``mask`` that is inside a building."""
        if not len(self.box) or not mask.any():
            return []
        rows = np.nonzero(mask)[0]
        p = pos[rows]
        b = self.box
        inside = ((p[:, None, 0] >= b[None, :, 0]) & (p[:, None, 0] <= b[None, :, 3])
                  & (p[:, None, 1] >= b[None, :, 1]) & (p[:, None, 1] <= b[None, :, 4])
                  & (p[:, None, 2] >= b[None, :, 2]) & (p[:, None, 2] < b[None, :, 5]))
        out = []
        for r, k in zip(*np.nonzero(inside), strict=True):
            if shapely.contains_xy(self.shapes[k], p[r, 0], p[r, 1]):
                out.append((int(rows[r]), int(k)))
        return out

    def name(self, k: int) -> str:
        return self.prisms[k].label(k)
