"""The layered-graph planner of thesis chapter 6: A* over a lazily built layered graph, then pruning.

``solve_layered(problem, budget) -> PlanResult`` is registered as ``"layered"`` in :mod:`planner.plan`.

Search. A* from the start node to the goal node of :class:`~planner.layered_graph.LayeredGraph`, edges
checked by the shared collision checker when first needed. Options (``PlanningProblem.options``):

* ``heuristic``: ``"admissible"`` (default) is ``EnergyCost.heuristic``, the cost of the straight move to
  the goal, a consistent lower bound; ``"squared"`` is the thesis' squared Euclidean distance (6.1),
  much greedier, with no bound on the result.
* ``any_angle`` (default True): when a node is reached, it may take its predecessor's parent as parent
  if that straight segment is free (Theta*). The node's cost is then the cost of a real, nearly taut
  path instead of a staircase on the grid, which keeps ``f = g + h`` tight along the best corridor so
  the admissible heuristic does not flood the ellipse of grid paths that are a few per cent longer.
  ``any_angle=False`` is the thesis' plain A* on the graph's edges.
* Turns (``w_turn > 0``): the cost of a move includes the turn at its first end, measured from the
  parent's incoming segment, so the search ranks states by (node, incoming direction of the kept
  parent). This is exact for the kept parent chain but, like Theta*, does not keep several headings
  per node; pruning re-evaluates every turn afterwards on the whole path.
* ``jumps`` (default (1, 4, 16); ``(1,)`` is the thesis' graph): see :mod:`planner.layered_graph`.
* ``weights`` (default (3.0, 1.5, 1.2, 1.05)) or one ``weight``: the admissible heuristic is multiplied by the
  weight (weighted A*). With 1.0 the search must expand every node whose f is under the optimum, in 3D
  a thick ellipsoid of nodes (117,000 expansions for 100 boxes). The first weight finds a path fast
  (it is the one the region logic uses); each later weight searches again, within
  ``min(improve_expansions (default 20000), 4 * expansions of the stage before + F, max(all expansions
  so far, F))`` expansions with ``F = improve_floor`` (default 3000) (so a stage at most doubles
  the work, and results do not depend on the clock),
  and only while half the time budget is left; and its pruned path
  replaces the first when cheaper (an anytime scheme in the spirit of ARA*). Figures: bench/planner.py.
* ``first_planes`` (default 4): the first search in a region uses only the start, goal, lowest and top
  planes; only when that finds nothing does the full graph search the region (the walled-in verdicts
  come from the full graph). The improvement stages run on the full graph.
* ``max_planes`` (default 12): the cap of 8.1. ``pad_m``: first padding of the search region.
* ``refine_rounds`` (default 12): rounds of :func:`planner.prune.refine` after shortcutting.

Region. The search runs in the padded region of chapter 4 (:mod:`planner.search_region`), widened when it
is exhausted; a start or goal whose reachable set never touches an open side of the region is walled in
and reported at once (no widening needed: no path exists anywhere). A found path whose cost exceeds the
lower bound of any path leaving the region triggers one more search over the ellipse that holds every
cheaper path (within ``4 * expansions so far + 3000`` expansions; ``stats["certified"]`` says whether
the final region provably holds every cheaper path of the graph).
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np

from planner.collision import CollisionChecker
from planner.cost import EnergyCost
from planner.errors import NoPathError
from planner.layered_graph import DEFAULT_JUMPS, DEFAULT_MAX_PLANES, LayeredGraph
from planner.problem import Budget, PeakMemory, PlanningProblem, PlanResult
from planner.prune import prune
from planner.search_region import ellipse_region, exit_bound, initial_region, widened

__all__ = ["solve_layered", "AStarOutcome", "astar", "DEFAULT_WEIGHTS"]

DEFAULT_WEIGHTS = (3.0, 1.5, 1.2, 1.05)
DEFAULT_IMPROVE_EXPANSIONS = 20000
DEFAULT_FIRST_PLANES = 4
DEFAULT_IMPROVE_FLOOR = 3000


@dataclass
class AStarOutcome:
    """One A* run: the node path (or None), expansions and whether an open region side was reached."""

    path: np.ndarray | None
    expanded: int
    touched_open_side: bool
    generated: int


def astar(graph: LayeredGraph, checker: CollisionChecker, cost: EnergyCost, source: int, target: int,  # noqa: C901 the planner's hot loop, one expansion read at once; a call per step would cost the bench
          deadline: float, max_expansions: int | None = None, heuristic: str = "admissible",
          any_angle: bool = True, weight: float = 1.0, stop_on_open_side: bool = False) -> AStarOutcome:
    """A* (Theta* relaxation when ``any_angle``) from ``source`` to ``target`` over ``graph``.

    Raises :class:`NoPathError` when ``deadline`` (perf_counter seconds) or ``max_expansions`` is hit.
    """
    goal_p = graph.point(target)
    start_p = graph.point(source)
    w_len = cost.w_length
    turns = cost.has_turn_cost

    def h_of(P: np.ndarray) -> np.ndarray:
        if heuristic == "squared":
            d = goal_p - P
            return w_len * np.einsum("ij,ij->i", d, d)
        return weight * cost.heuristic(P, goal_p)

    g: dict[int, float] = {source: 0.0}
    parent: dict[int, int] = {source: source}
    pos: dict[int, np.ndarray] = {source: start_p}
    closed: set[int] = set()
    heap: list[tuple[float, float, int]] = [(float(h_of(start_p[None])[0]), 0.0, source)]
    expanded = 0
    generated = 1
    touched = False
    while heap:
        _, _, u = heapq.heappop(heap)
        if u in closed:
            continue
        closed.add(u)
        if u == target:
            return AStarOutcome(_trace(parent, pos, u), expanded, touched, generated)
        expanded += 1
        if expanded & 255 == 0 and time.perf_counter() > deadline:
            raise NoPathError(f"layered planner: time budget ran out after {expanded} expansions")
        if max_expansions is not None and expanded > max_expansions:
            raise NoPathError(f"layered planner: expansion budget of {max_expansions} ran out")
        if not touched and graph.on_open_side(u):
            touched = True
            if stop_on_open_side:
                return AStarOutcome(None, expanded, touched, generated)
        nb = [v for v in graph.neighbours(u).tolist() if v not in closed]
        if not nb:
            continue
        V = graph.coords(np.array(nb))
        pu = pos[u]
        gu = g[u]
        gv = np.array([g.get(v, math.inf) for v in nb])
        p = parent[u]
        c_u = gu + cost.move_cost(V - pu)
        if turns and p != u:
            c_u = c_u + _turns(cost, pu - pos[p], V - pu)
        best = np.minimum(gv, math.inf)
        new_parent = np.full(len(nb), -1, dtype=np.int64)
        # one collision query per expansion: the Theta* shortcuts from the parent and the graph edges
        m2 = np.nonzero(c_u < gv)[0]
        m1 = np.zeros(0, dtype=np.int64)
        if any_angle and p != u:
            pp = pos[p]
            c_p = g[p] + cost.move_cost(V - pp)
            if turns and parent[p] != p:
                c_p = c_p + _turns(cost, pp - pos[parent[p]], V - pp)
            m1 = np.nonzero((c_p < gv) & (c_p <= c_u))[0]
        if len(m1) or len(m2):
            starts = [np.repeat(pu[None], len(m2), axis=0)]
            if len(m1):
                starts.insert(0, np.repeat(pp[None], len(m1), axis=0))
            ok = checker.segments_free(np.concatenate(starts), V[np.concatenate([m1, m2])])
            ok1, ok2 = ok[:len(m1)], ok[len(m1):]
            if len(m1):
                win = m1[ok1]
                best[win] = c_p[win]
                new_parent[win] = p
            w2 = m2[ok2]
            w2 = w2[new_parent[w2] < 0]
            best[w2] = c_u[w2]
            new_parent[w2] = u
        upd = np.nonzero(new_parent >= 0)[0]
        if len(upd):
            hv = h_of(V[upd])
            for r, idx in enumerate(upd.tolist()):
                v = nb[idx]
                g[v] = float(best[idx])
                parent[v] = int(new_parent[idx])
                pos[v] = V[idx]
                heapq.heappush(heap, (g[v] + float(hv[r]), float(hv[r]), v))
                generated += 1
    return AStarOutcome(None, expanded, touched, generated)


def _turns(cost: EnergyCost, d_in: np.ndarray, D: np.ndarray) -> np.ndarray:
    n_in = float(np.linalg.norm(d_in))
    n_out = np.linalg.norm(D, axis=1)
    if n_in <= 0:
        return np.zeros(len(D))
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = (D @ d_in) / (n_out * n_in)
    ang = np.degrees(np.arccos(np.clip(np.nan_to_num(cos, nan=1.0), -1.0, 1.0)))
    return cost.turn_costs(ang)


def _trace(parent: dict[int, int], pos: dict[int, np.ndarray], node: int) -> np.ndarray:
    out = [pos[node]]
    while parent[node] != node:
        node = parent[node]
        out.append(pos[node])
    return np.array(out[::-1])


def solve_layered(problem: PlanningProblem, budget: Budget) -> PlanResult:
    """Plan with the layered graph (see the module docstring); raises :class:`NoPathError`."""
    t0 = time.perf_counter()
    deadline = budget.deadline(t0)
    opts = problem.options
    checker = problem.checker
    checker.reset_stats()
    cost = problem.cost
    s, goal = problem.start, problem.goal
    b = problem.world.bounds
    weights = [float(w) for w in (opts["weights"] if "weights" in opts else
                                  (opts["weight"],) if "weight" in opts else DEFAULT_WEIGHTS)]
    kw = dict(heuristic=opts.get("heuristic", "admissible"), any_angle=bool(opts.get("any_angle", True)),
              weight=weights[0])
    rounds = int(opts.get("refine_rounds", 12))
    max_planes = int(opts.get("max_planes", DEFAULT_MAX_PLANES))
    stats = {"expanded": 0, "generated": 0, "regions": [], "graph_nodes_max": 0, "stages": []}
    best: np.ndarray | None = None
    with PeakMemory() as mem:
        if not checker.segment_free(s, goal):
            region = initial_region(b, s, goal, opts.get("pad_m"))
            first_planes = int(opts.get("first_planes", DEFAULT_FIRST_PLANES))
            while True:
                out = None
                if 0 < first_planes < max_planes:
                    # few planes first (start, goal, lowest, top): a cheap flood when the path need not
                    # change height much; the full graph only when it finds nothing
                    out, graph = _search_region(problem, region, deadline, budget, first_planes, kw, stats)
                if out is None or out.path is None:
                    out, graph = _search_region(problem, region, deadline, budget, max_planes, kw, stats)
                if out.path is not None:
                    best = prune(out.path, checker, cost, rounds)
                    break
                _raise_if_walled_in(problem, graph, out, deadline, budget, kw, stats)
                if region.whole:
                    raise NoPathError(f"no path from start to goal: the whole world was searched "
                                      f"({stats['expanded']} nodes expanded)")
                region = widened(region, s, goal)
            c = cost.cost(best)
            stats["certified"] = c <= cost.w_length * exit_bound(region, s, goal)
            if not stats["certified"]:
                wider = region.union(ellipse_region(b, s, goal, c / cost.w_length))
                limit = 4 * max(stats["expanded"], 1) + 3000
                try:
                    planes = first_planes if 0 < first_planes < max_planes else max_planes
                    out, graph2 = _search_region(problem, wider, deadline, budget, planes, kw, stats, limit)
                    region, graph = wider, graph2
                    stats["certified"] = True
                    if out.path is not None:
                        other = prune(out.path, checker, cost, rounds)
                        if cost.cost(other) < c:
                            best = other
                except NoPathError:
                    stats["regions"].append({"region": wider.as_list(), "stopped": f"expansion cap {limit}"})
            if graph.nh < min(max_planes, _distinct_heights(graph)):
                graph = LayeredGraph(checker, region, s, goal, max_planes,
                                     tuple(opts.get("jumps", DEFAULT_JUMPS)))
            best = _improve_by_weights(problem, graph, best, weights[1:], t0, deadline, budget, kw, stats, rounds)
        else:
            best = np.array([s, goal])
    stats.update(checker.stats.as_dict())
    stats["collision_queries"] = stats["segment_queries"]
    stats["time_s"] = time.perf_counter() - t0
    stats["peak_mem_mb"] = mem.peak_mb
    return PlanResult.from_path(best, "layered", cost, stats)


def _improve_by_weights(problem: PlanningProblem, graph: LayeredGraph, best: np.ndarray, weights: list[float],
                        t0: float, deadline: float, budget: Budget, kw: dict, stats: dict,
                        rounds: int) -> np.ndarray:
    """The anytime stages after the first path: A* again over ``graph`` with each later heuristic
    weight, while half the time budget (``t0``: perf_counter seconds at the start) is left; the
    cheapest pruned path of all is kept. Each stage is appended to ``stats["stages"]``."""
    opts = problem.options
    checker = problem.checker
    cost = problem.cost
    cap = int(opts.get("improve_expansions", DEFAULT_IMPROVE_EXPANSIONS))
    last = max(stats["expanded"], 1)
    for w in weights:
        if time.perf_counter() > t0 + 0.5 * budget.time_s:
            break
        # each stage may take a few times the expansions of the one before (bounded by cap)
        floor = int(opts.get("improve_floor", DEFAULT_IMPROVE_FLOOR))
        limit = min(cap, 4 * last + floor, max(stats["expanded"], floor))
        try:
            out = astar(graph, checker, cost, graph.start_id, graph.goal_id, deadline,
                        min(limit, _remaining(budget, stats) or limit), **{**kw, "weight": w})
        except NoPathError:
            stats["stages"].append({"weight": w, "stopped": f"cap of {limit} expansions or time"})
            break
        stats["expanded"] += out.expanded
        last = max(out.expanded, 1)
        stats["stages"].append({"weight": w, "expanded": out.expanded})
        if out.path is not None:
            other = prune(out.path, checker, cost, rounds)
            if cost.cost(other) < cost.cost(best):
                best = other
    return best


def _search_region(problem: PlanningProblem, region, deadline: float, budget: Budget, max_planes: int,
                   kw: dict, stats: dict, limit: int | None = None) -> tuple[AStarOutcome, LayeredGraph]:
    jumps = tuple(problem.options.get("jumps", DEFAULT_JUMPS))
    graph = LayeredGraph(problem.checker, region, problem.start, problem.goal, max_planes, jumps)
    cap = _remaining(budget, stats)
    if limit is not None:
        cap = limit if cap is None else min(cap, limit)
    out = astar(graph, problem.checker, problem.cost, graph.start_id, graph.goal_id, deadline, cap, **kw)
    stats["expanded"] += out.expanded
    stats["generated"] += out.generated
    stats["graph_nodes_max"] = max(stats["graph_nodes_max"], graph.size)
    stats["regions"].append({"region": region.as_list(), "lines_x": graph.nx, "lines_y": graph.ny,
                             "planes": graph.nh, "obstacles": graph.obstacles_in_region,
                             "expanded": out.expanded, "found": out.path is not None})
    return out, graph


def _distinct_heights(graph: LayeredGraph) -> int:
    return graph.distinct_heights


def _remaining(budget: Budget, stats: dict) -> int | None:
    if budget.max_expansions is None:
        return None
    return max(budget.max_expansions - stats["expanded"], 0)


def _raise_if_walled_in(problem: PlanningProblem, graph: LayeredGraph, out: AStarOutcome, deadline: float,
                        budget: Budget, kw: dict, stats: dict) -> None:
    """No path in this region: is the start or the goal enclosed (then no region can help)?"""
    if not graph.region.open_sides():
        return
    if not out.touched_open_side and graph.region.open_sides():
        raise NoPathError("no path: the start is walled in (its reachable space is enclosed, "
                          f"{out.expanded} nodes expanded)")
    # the goal's side only has to reach an open side of the region to show it is not enclosed
    back = astar(graph, problem.checker, problem.cost, graph.goal_id, graph.start_id, deadline,
                 _remaining(budget, stats), **kw, stop_on_open_side=True)
    stats["expanded"] += back.expanded
    if not back.touched_open_side:
        raise NoPathError("no path: the goal is walled in (its reachable space is enclosed, "
                          f"{back.expanded} nodes expanded)")
