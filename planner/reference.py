"""A reference path for judging planners: a visibility-graph shortest path (thesis 5.4.1 and 6.2).

``reference_path(problem) -> PlanResult`` (algorithm ``"reference"``):

1. Nodes: start, goal and every inflated footprint corner at the heights of its prism's bottom (when above
   the floor) and top (when under the ceiling) - the thesis' eight box vertices - and also at the start's
   and goal's heights where the prism spans them (a path at 10 m bends around a tall building at 10 m,
   not at its foot or top). Only free nodes inside the ellipsoid ``|q - s| + |q - g| <= L`` are kept.
2. A* with the admissible straight-move heuristic over the complete visibility graph of those nodes;
   edges are tested lazily (all of them from a node when it is expanded, one vectorised query) with the
   exact collision checker. This is Dijkstra's order with a consistent heuristic: the result is the
   shortest path of the graph.
3. ``L`` starts at ``1.02 * |s - g|`` and grows; a path of cost ``C <= w_length * L`` is optimal over the
   visibility graph of *all* corners (a cheaper path could not use a node outside the ellipsoid).
4. Refinement: each bend slides along its vertical obstacle edge to the height that minimises the cost
   (a grid of heights, zoomed in, kept only where both segments stay free), alternated with shortcuts, until
   the cost stops falling. The bends of a shortest 3D path lie on obstacle edges; vertical edges are
   the ones the corner graph places badly.
5. The result is verified collision-free before it is returned.

It is a judge, not a product planner: it costs O(nodes) collision tests per expansion.
"""

from __future__ import annotations

import heapq
import math
import time

import numpy as np

from planner.collision import CollisionChecker
from planner.cost import EnergyCost
from planner.errors import NoPathError
from planner.problem import PlanningProblem, PlanResult
from planner.prune import shortcut

__all__ = ["reference_path", "corner_nodes"]



def corner_nodes(checker: CollisionChecker, start: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Candidate bend points (m, 3) and, per node, the (zmin, zmax) of the vertical edge it lies on."""
    b = checker.bounds
    pts, edges = [], []
    levels = {float(start[2]), float(goal[2])}
    for p in checker.prisms:
        zs = set()
        if p.zmin > b.zmin:
            zs.add(p.zmin)
        if p.zmax < b.zmax:
            zs.add(p.zmax)
        lo, hi = max(p.zmin, b.zmin), min(p.zmax, b.zmax)
        zs |= {z for z in levels if lo <= z <= hi}
        for z in sorted(zs):
            for x, y in p.footprint:
                pts.append((x, y, z))
                edges.append((lo, hi))
    if not pts:
        return np.zeros((0, 3)), np.zeros((0, 2))
    return np.array(pts, dtype=float), np.array(edges, dtype=float)


def reference_path(problem: PlanningProblem, upper_bound: float | None = None,
                   time_limit_s: float = 600.0) -> PlanResult:
    """The refined visibility-graph shortest path of ``problem`` (see the module docstring).

    ``upper_bound``: the cost of any known feasible path, used to size the first ellipsoid.
    """
    t0 = time.perf_counter()
    checker, cost = problem.checker, problem.cost
    s, g = problem.start, problem.goal
    d = float(np.linalg.norm(g - s))
    checker.reset_stats()
    if checker.segment_free(s, g):
        return PlanResult.from_path(np.array([s, g]), "reference", cost, {"time_s": 0.0, "nodes": 2})
    allpts, alledges = corner_nodes(checker, s, g)
    free = checker.points_free(allpts) if len(allpts) else np.zeros(0, bool)
    allpts, alledges = allpts[free], alledges[free]
    L = (upper_bound / cost.w_length) * (1 + 1e-9) if upper_bound else 1.02 * d
    expanded_total = 0
    while True:
        inside = (np.linalg.norm(allpts - s, axis=1) + np.linalg.norm(allpts - g, axis=1)) <= L
        nodes = np.vstack([s[None], g[None], allpts[inside]])
        path, expanded = _astar(nodes, checker, cost, t0 + time_limit_s, cost.w_length * L + 1e-9)
        expanded_total += expanded
        whole = bool(inside.all())
        if path is not None and cost.cost(path) <= cost.w_length * L + 1e-9:
            break
        if path is None and whole:
            raise NoPathError("reference: no path in the visibility graph")
        L = max(2.0 * L - d, cost.cost(path) / cost.w_length if path is not None else 0.0) * (1 + 1e-9)
    graph_cost = cost.cost(path)
    path = _refine(path, nodes, alledges, inside, checker, cost)
    if not checker.path_free(path):
        raise AssertionError("reference path failed its own collision check")
    stats = {"time_s": time.perf_counter() - t0, "nodes": len(nodes), "expanded": expanded_total,
             "graph_cost": graph_cost, "ellipse_length_m": L, **checker.stats.as_dict()}
    return PlanResult.from_path(path, "reference", cost, stats)


def _astar(nodes: np.ndarray, checker: CollisionChecker, cost: EnergyCost, deadline: float, bound: float):
    """A* over the visibility graph, ignoring nodes whose f would exceed ``bound`` (they cannot be on a
    path cheaper than the bound)."""
    n = len(nodes)
    h = cost.heuristic(nodes, nodes[1])
    gs = np.full(n, math.inf)
    gs[0] = 0.0
    parent = np.full(n, -1)
    closed = np.zeros(n, dtype=bool)
    heap = [(h[0], 0)]
    expanded = 0
    while heap:
        _, u = heapq.heappop(heap)
        if closed[u]:
            continue
        closed[u] = True
        if u == 1:
            out = [1]
            while out[-1] != 0:
                out.append(int(parent[out[-1]]))
            return nodes[out[::-1]], expanded
        expanded += 1
        if time.perf_counter() > deadline:
            raise NoPathError("reference: time limit reached")
        cand = np.nonzero(~closed)[0]
        c = gs[u] + cost.move_cost(nodes[cand] - nodes[u])
        better = (c < gs[cand]) & (c + h[cand] <= bound)
        cand, c = cand[better], c[better]
        if not len(cand):
            continue
        ok = checker.segments_free(np.repeat(nodes[u][None], len(cand), axis=0), nodes[cand])
        for v, cv in zip(cand[ok].tolist(), c[ok].tolist(), strict=True):
            gs[v] = cv
            parent[v] = u
            heapq.heappush(heap, (cv + h[v], v))
    return None, expanded


def _refine(path, nodes, alledges, inside, checker, cost, max_rounds: int = 30):
    edge_of = {tuple(np.round(p, 9)): e for p, e in zip(nodes[2:], alledges[inside], strict=True)}
    p = shortcut(path, checker, cost)
    c = cost.cost(p)
    for _ in range(max_rounds):
        q = p.copy()
        for i in range(1, len(q) - 1):
            e = edge_of.get(tuple(np.round(q[i], 9)))
            if e is None:
                e = _edge_at(q[i], checker)
            if e is None:
                continue
            q[i, 2] = _best_height(q, i, e, checker, cost)
        q = shortcut(q, checker, cost)
        cq = cost.cost(q)
        if cq >= c - 1e-9 * max(c, 1.0):
            break
        p, c = q, cq
    return p


def _edge_at(q: np.ndarray, checker: CollisionChecker):
    """(zmin, zmax) of a vertical prism edge through q's x, y, if q sits on a footprint corner."""
    for j in checker.prisms_near(q[0] - 1e-6, q[1] - 1e-6, q[0] + 1e-6, q[1] + 1e-6):
        pr = checker.prisms[j]
        if np.any(np.all(np.abs(pr.footprint - q[:2]) < 1e-9, axis=1)):
            b = checker.bounds
            return (max(pr.zmin, b.zmin), min(pr.zmax, b.zmax))
    return None


def _best_height(q: np.ndarray, i: int, e, checker: CollisionChecker, cost: EnergyCost,
                 samples: int = 33, zooms: int = 4) -> float:
    """Best bend height on [zmin, zmax] of its vertical edge: a grid of heights, zoomed in ``zooms`` times
    around the best free one (both segments checked exactly, one vectorised query per level)."""
    lo, hi = float(e[0]), float(e[1])
    best_z = float(q[i, 2])
    best_f = _local(q, i, np.array([best_z]), cost)[0]
    for _ in range(zooms):
        zs = np.linspace(lo, hi, samples)
        f = _local(q, i, zs, cost)
        order = np.argsort(f)
        order = order[f[order] < best_f - 1e-12]
        if not len(order):
            break
        V = np.repeat(q[i][None], len(order), axis=0)
        V[:, 2] = zs[order]
        m = len(order)
        ok = checker.segments_free(np.concatenate([np.repeat(q[i - 1][None], m, axis=0), V]),
                                   np.concatenate([V, np.repeat(q[i + 1][None], m, axis=0)]))
        ok = ok[:m] & ok[m:]
        if not ok.any():
            break
        k = order[int(np.argmax(ok))]
        best_z, best_f = float(zs[k]), float(f[k])
        step = (hi - lo) / (samples - 1)
        lo, hi = max(float(e[0]), best_z - step), min(float(e[1]), best_z + step)
    return best_z


def _local(q: np.ndarray, i: int, zs: np.ndarray, cost: EnergyCost) -> np.ndarray:
    """Cost of the path around vertex i with its height set to each of ``zs``."""
    lo, hi = max(i - 2, 0), min(i + 3, len(q))
    out = np.empty(len(zs))
    w = q[lo:hi].copy()
    for r, z in enumerate(zs):
        w[i - lo, 2] = z
        out[r] = cost.cost(w)
    return out
