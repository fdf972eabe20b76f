"""Crash detection against the buildings of a world (``--world``), for all vehicles at once, through the
planner's :class:`~planner.CollisionChecker` (ENU metres of the world's frame).

A vehicle crashes when its position is inside a building prism (its footprint, from ``zmin`` to
``zmax``). The positions of the vehicles asked about go to :meth:`CollisionChecker.points_free` in one
call: its grid broad phase tests each vehicle against the buildings of the cells it is in, not against
every building, and its exact narrow phase decides the rest. Only a vehicle found inside a building (once
in its life: it crashes and stops) is then asked about with :meth:`CollisionChecker.containing`, which
names the buildings it is in. Checked every physics step: at 12 m/s and 50 Hz a vehicle moves 0.24 m per
step, less than any wall is thick. No-fly zones are not solid; they are the planner's and the fence's
business, so the checker is given the buildings only.

Choices, where the checker's rules (made for planning) differ from a vehicle's, and why:

* **Floor and ceiling.** The checker extends a prism standing on the floor of the bounds to ``-inf`` and
  one reaching the ceiling to ``+inf`` (a planned path cannot pass under or over them). A vehicle can
  fly over any building that it climbs above, so the checker is built on the world's bounds with the
  floor lowered and the ceiling raised 1 m past every building: every building then keeps its own
  ``zmin`` and ``zmax``, as this module always judged.
* **Faces.** The checker is built with no tolerance (``tol_m=0``): a vehicle on a wall or a roof is in
  the building (the closed prism), where this module used shapely's ``contains_xy`` (the open
  footprint) and ``zmin <= z < zmax``; the two differ only for a vehicle that ends a step exactly on a
  face. A planner's tolerance would shrink every building by a micrometre and then close the slits that
  leaves between touching buildings (the checker's "closed contacts"): for Helsinki, where 311 of 446
  footprints touch another, that is 0.55 s of the checker's 0.7 s build, for no difference to a
  vehicle; without it the checker is built in about 0.13 s.
* **Outside the bounds.** The world clips its buildings to its bounds (x, y), so a vehicle outside them
  is in no building; the checker calls such a point not free, so those vehicles are left out before
  asking which building holds them.
"""

from __future__ import annotations

import numpy as np

from planner import Bounds, CollisionChecker, World

__all__ = ["BuildingChecker"]

#: how far past every building the checker's floor and ceiling are moved (metres), see the docstring
_HEADROOM_M = 1.0


class BuildingChecker:
    """Which vehicles are inside which building of ``world`` (ENU metres of the world's frame)."""

    def __init__(self, world: World | None) -> None:
        self.prisms = world.obstacles if world is not None else ()
        self.checker: CollisionChecker | None = None
        if self.prisms:
            b = world.bounds
            floor = min(b.zmin, min(p.zmin for p in self.prisms)) - _HEADROOM_M
            ceiling = max(b.zmax, max(p.zmax for p in self.prisms)) + _HEADROOM_M
            bounds = Bounds(b.xmin, b.ymin, floor, b.xmax, b.ymax, ceiling)
            self.checker = CollisionChecker(World(world.origin, bounds, self.prisms), tol_m=0.0)
            self._lo = np.array([b.xmin, b.ymin, floor])
            self._hi = np.array([b.xmax, b.ymax, ceiling])

    def hits(self, pos: np.ndarray, mask: np.ndarray) -> list[tuple[int, int]]:
        """(vehicle row, building index into ``world.obstacles``) of every vehicle in ``mask`` that is
        inside a building; ``pos`` is (n, 3) ENU metres, ``mask`` (n,) bool. A vehicle inside two
        buildings gives two pairs, in the buildings' order."""
        if self.checker is None or not mask.any():
            return []
        rows = np.nonzero(mask)[0]
        p = pos[rows]
        inside = ~self.checker.points_free(p) & ((p >= self._lo) & (p <= self._hi)).all(axis=1)
        out = []
        for r in np.nonzero(inside)[0]:
            for k in self.checker.containing(p[r]):
                out.append((int(rows[r]), int(k)))
        return out

    def name(self, k: int) -> str:
        """The building's label for messages (``obstacles[3] (id 'tower')``)."""
        return self.prisms[k].label(k)
