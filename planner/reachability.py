"""Proofs that no path exists: a start or goal enclosed by walls that rise from the floor to the ceiling.

A prism of the inflated world that spans the whole height of the bounds (its bottom on the floor, its
top at the ceiling; the collision checker makes both unbounded) can be neither overflown nor underflown,
so a path must go around it in x, y. The free plan ``bounds - union(those footprints)`` splits into
connected faces (shapely polygons); a start and a goal in different faces have no path between them,
whatever the other, lower obstacles do. This is sound (the verdict is never wrong: a path would be a
curve in the plan from one face to the other) but not complete (walls that close only together with
lower prisms, or overlapping height ranges stacked to the ceiling, are not detected): every other case is
left to the planners.

Touching counts as closed: footprints that touch merge in the union, and a wall touching a lateral side
of the bounds closes that side, which is what :class:`~planner.collision.CollisionChecker` does with
closed contacts (no path runs through a slit of zero width).
"""

from __future__ import annotations

import numpy as np
import shapely

from planner.collision import CollisionChecker, pack_geometries, unpack_geometries

__all__ = ["Enclosures"]

_ON_M = 1e-6


class Enclosures:
    """The faces of the free plan among floor-to-ceiling prisms of ``checker``'s (inflated) world."""

    def __init__(self, checker: CollisionChecker):
        self.checker = checker
        full = np.nonzero(np.isneginf(checker._zlo) & np.isposinf(checker._zhi))[0]
        self.walls = full
        self._faces: list = []
        if len(full):
            shapes = [checker.prisms[i].shape for i in full.tolist()]
            free = shapely.difference(checker.bounds.footprint, shapely.union_all(shapes))
            self._faces = list(getattr(free, "geoms", [free])) if not free.is_empty else []
            self._wall_tree = shapely.STRtree(np.array(shapes, dtype=object))

    def __getstate__(self) -> dict:
        """The faces and the walls' footprints as WKB blobs (:func:`~planner.collision.shapes.pack_geometries`,
        why there); the walls' STRtree is rebuilt on load over the same shapes in the same order."""
        state = {"checker": self.checker, "walls": self.walls, "faces": pack_geometries(np.array(self._faces,
                                                                                               dtype=object))}
        if len(self.walls):
            state["wall_shapes"] = pack_geometries(self._wall_tree.geometries)
        return state

    def __setstate__(self, state: dict) -> None:
        self.checker, self.walls = state["checker"], state["walls"]
        self._faces = list(unpack_geometries(*state["faces"]))
        if "wall_shapes" in state:
            self._wall_tree = shapely.STRtree(unpack_geometries(*state["wall_shapes"]))

    def face_of(self, p) -> int | None:
        """Index of the face holding the point's x, y (None when there are no walls or it is in one)."""
        if not self._faces:
            return None
        pt = shapely.Point(float(p[0]), float(p[1]))
        for k, f in enumerate(self._faces):
            if f.distance(pt) <= _ON_M:
                return k
        return None

    def proof(self, start, goal) -> str | None:
        """Why no path joins ``start`` and ``goal`` (ENU metres), or None when this test cannot tell."""
        fs, fg = self.face_of(start), self.face_of(goal)
        if fs is None or fg is None or fs == fg:
            return None
        # the enclosed one is the point in the smaller face
        who, face, p = (("goal", fg, goal) if self._faces[fg].area <= self._faces[fs].area
                        else ("start", fs, start))
        ids = self.enclosing(face)
        where = "(" + ", ".join(f"{v:g}" for v in np.asarray(p, dtype=float)[:3]) + ")"
        return (f"no path: the {who} {where} is enclosed by {', '.join(ids)} (walls from the floor to the "
                f"ceiling of the world, inflated by the drone radius and clearance)")

    def enclosing(self, face: int) -> list[str]:
        """Labels (``obstacles[i] (id ...)``) of the walls around one face, in index order."""
        near = self._wall_tree.query(self._faces[face].boundary, predicate="dwithin", distance=_ON_M)
        world = self.checker.world
        n_obs = len(world.obstacles)
        out = []
        for i in sorted(self.walls[near].tolist()):
            group, j = ("obstacles", i) if i < n_obs else ("no_fly", i - n_obs)
            out.append(world.prisms[i].label(j, group))
        return out
