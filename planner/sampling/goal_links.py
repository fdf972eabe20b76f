"""Connections that close a path: tree vertex -> goal (one tree) or vertex of T_a -> vertex of T_b (two).

A link stores the two vertices and the cost of the edge between them; the path's cost is recomputed
from the trees' current costs whenever it is asked for, so rewiring after the link was made lowers it
for free. Vertices and edges never disappear (RRT*-AB rejects samples before inserting them), so a link
stays valid.
"""

from __future__ import annotations

import numpy as np

from planner.sampling.tree import Tree

__all__ = ["Links"]


class Links:
    """Links between a start-rooted tree ``a`` and either the goal (``b=None``) or a goal-rooted tree ``b``."""

    def __init__(self, a: Tree, b: Tree | None, goal: np.ndarray | None = None):
        self.a, self.b, self.goal = a, b, goal
        self._ia: list[int] = []
        self._ib: list[int] = []
        self._edge: list[float] = []

    def __len__(self) -> int:
        return len(self._edge)

    def add(self, ia: int, ib: int, edge_cost: float) -> None:
        """Record the link vertex ``ia`` of ``a`` -> vertex ``ib`` of ``b`` (or the goal, ``ib = -1``)."""
        self._ia.append(ia)
        self._ib.append(ib)
        self._edge.append(float(edge_cost))

    def best(self) -> tuple[float, int]:
        """Cost of the cheapest path through a link now, and the link's index (inf, -1 without links)."""
        if not self._edge:
            return np.inf, -1
        c = self.a.cost[np.asarray(self._ia)] + np.asarray(self._edge)
        if self.b is not None:
            c = c + self.b.cost[np.asarray(self._ib)]
        k = int(np.argmin(c))
        return float(c[k]), k

    def path(self, k: int) -> np.ndarray:
        """(n, 3) start ... goal through link ``k``."""
        head = self.a.path_from_root(self._ia[k])
        if self.b is None:
            return np.vstack([head, self.goal[None, :]])
        tail = self.b.path_from_root(self._ib[k])[::-1]
        return np.vstack([head, tail])
