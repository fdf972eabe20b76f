"""The search tree of the RRT family: vertices, parents, costs from the root, and rewiring.

A tree is rooted at the start (``reverse=False``: the cost of a vertex is the cost of flying root ->
vertex) or at the goal (``reverse=True``, the second tree of IB-RRT* and BiRRT*-AB: the cost of flying
vertex -> root). The distinction matters because the energy cost charges climbing more than descending,
so an edge's cost depends on the direction it is flown.

Edge costs are :meth:`EnergyCost.move_cost` (length, climb, descent). Turn costs depend on the
previous segment and are not part of a tree's costs (a vertex can be reached with several headings as
the tree is rewired); they are charged on the final path, after pruning, by the planner's result.
"""

from __future__ import annotations

import numpy as np

from planner.cost import EnergyCost
from planner.sampling.neighbours import NearIndex

__all__ = ["Tree"]


class Tree:
    """Vertices (ENU metres) with parent links and costs from the root, indexed for neighbour queries."""

    def __init__(self, root, cost: EnergyCost, reverse: bool = False, capacity: int = 1024):
        self.energy = cost
        self.reverse = reverse
        self.index = NearIndex(3, capacity)
        self._parent = np.empty(capacity, dtype=np.intp)
        self._cost = np.empty(capacity, dtype=float)
        self.children: list[list[int]] = []
        self.rewirings = 0
        self._append(np.asarray(root, dtype=float), -1, 0.0)

    def __len__(self) -> int:
        return self.index.n

    @property
    def pos(self) -> np.ndarray:
        """(n, 3) vertex positions, metres."""
        return self.index.points

    @property
    def cost(self) -> np.ndarray:
        """(n,) cost from the root (reverse: to the root) of each vertex, level-metre equivalents."""
        return self._cost[: self.index.n]

    @property
    def parent(self) -> np.ndarray:
        """(n,) parent index of each vertex (-1 for the root)."""
        return self._parent[: self.index.n]

    def edge_costs(self, parents: np.ndarray, child) -> np.ndarray:
        """Costs of the edges vertex ``parents[k]`` -> point ``child`` (parent nearer the root).

        Forward trees fly parent -> child; reverse trees fly child -> parent.
        """
        d = np.asarray(child, dtype=float) - self.pos[parents]
        return self.energy.move_cost(-d if self.reverse else d)

    def edge_costs_from(self, parent, children: np.ndarray) -> np.ndarray:
        """Costs of the edges point ``parent`` -> vertex ``children[k]`` (for rewiring under a new vertex)."""
        d = self.pos[children] - np.asarray(parent, dtype=float)
        return self.energy.move_cost(-d if self.reverse else d)

    def add(self, p, parent: int, cost_value: float) -> int:
        """Insert vertex ``p`` under ``parent`` with cost ``cost_value``; returns its index."""
        i = self._append(np.asarray(p, dtype=float), parent, cost_value)
        self.children[parent].append(i)
        return i

    def _append(self, p: np.ndarray, parent: int, cost_value: float) -> int:
        n = self.index.n
        if n == len(self._parent):
            self._parent = np.concatenate([self._parent, np.empty(n, dtype=np.intp)])
            self._cost = np.concatenate([self._cost, np.empty(n, dtype=float)])
        self._parent[n] = parent
        self._cost[n] = cost_value
        self.children.append([])
        return self.index.add(p)

    def rewire(self, i: int, new_parent: int, new_cost: float) -> None:
        """Make ``new_parent`` the parent of ``i`` (Algorithm 6) and lower the costs of its subtree."""
        old = int(self._parent[i])
        self.children[old].remove(i)
        self.children[new_parent].append(i)
        self._parent[i] = new_parent
        delta = self._cost[i] - new_cost
        self.rewirings += 1
        stack = [i]
        while stack:
            k = stack.pop()
            self._cost[k] -= delta
            stack.extend(self.children[k])

    def path_from_root(self, i: int) -> np.ndarray:
        """(k, 3) vertices root ... i."""
        chain = []
        parent = self.parent
        while i >= 0:
            chain.append(i)
            i = int(parent[i])
        return self.pos[chain[::-1]].copy()
