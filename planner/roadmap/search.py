"""Answer one start-goal query on a :class:`~planner.roadmap.Roadmap`: connect, search, prune.

1. Straight: when the segment start-goal is free, that is the path.
2. Connect (:func:`anchor_geometry`, once per query): the start (and the goal) is joined to the
   vertices it sees (exact 3D segment tests) among the ``connect_k`` (default 24) nearest in x, y on
   every plane (``8 x`` as many when none is seen), and, through its lifted points (itself moved
   straight up or down to each plane's height, where that vertical is free), to the nearest vertices of
   that plane the lifted point sees; and the fly-over start, lifted point, lifted goal point, goal is a
   candidate of its own. Every plane, not only the nearest: a climb over the blocks is often how the
   best path leaves a street canyon. A height with no plane within 0.5 m gets one first
   (:meth:`Roadmap.add_layer`).
3. Reachability: when the connected components of the start's and the goal's links share none, the graph
   holds no path (:class:`RoadmapMiss`; the caller decides whether that is a proof).
4. Search: A* compiled with numba over the CSR graph (on per-thread scratch arrays whose entries are
   valid only under the search's stamp, so no array of one value per vertex is filled per search), edge
   costs ``EnergyCost.move_cost`` of the edge's displacement computed on the fly (turns are left to
   pruning), the straight-move heuristic (consistent: the graph's cheapest path). Choice: the search
   runs once per ``vertical_weights`` (default 1.0 and 0.3), the factor on the vertical part of an
   edge's *length* (climb and descent weights count whole): the planes are joined by short, steep edges,
   so a path that climbs over a block is a staircase on the graph, which pruning turns into one gentle
   diagonal; at full weight the search refuses every climb the final path would gain by, at 0.3 it
   climbs where going round is better. Each weight is searched twice (``any_angle``): by Lazy Theta*
   (:func:`_astar`: a vertex takes its parent's parent where that line of sight is free, so a
   corridor is judged by its straightened cost, not by its zig-zag between the corners the candidate
   edges reach) and by plain A* (Lazy Theta* is not optimal either: on thesis-1000 seed 3 its path
   pruned to 0.085 % over the reference where A*'s pruned to 0.040 %). The distinct paths are shortcut
   and tightened (two sweeps): the cheapest is the first answer; then each is pruned in full while time
   is left, and the cheapest result kept.
5. Prune (anytime): a first path at once (above); then, while time is left, the full
   :func:`planner.prune.prune` (shortcut, tighten, refine, tighten), which slides the bends off the
   corners and between planes as the cost model allows.

Choice: the query costs what the world makes hard. The straight segment's cost is a lower bound of
every path's (length, climb and descent obey the triangle inequality; turns only add), so a first
answer within ``bound_gap`` (default 0.2 %, issue 25's gap target) of it is within that of the optimum:
it is returned after the search that found it, without the other searches or the full pruning.
Measured (margins 0, length only, seed 1, median of 3 queries; gap to the visibility-graph reference):
thesis-1000 0.054 s -> 0.024 s (gap 0.004 % -> 0.033 %), five heights 0.044 s -> 0.013 s (0.000 %),
thesis-10000 in 5,500 m 0.647 s -> 0.145 s (0.010 % -> 0.029 %); no change on thesis-2000 (its first
answer is 0.3 % over the straight line), dense and maze, where the path is a detour.

Frame: ENU metres; costs in level-metre equivalents (:mod:`planner.cost`).
"""

from __future__ import annotations

import heapq
import math
import threading
import time

import numba
import numpy as np

from planner.cost import EnergyCost
from planner.errors import NoPathError
from planner.prune import prune, shortcut, tighten
from planner.prune_kernels import certainly_free
from planner.roadmap.build import Roadmap

__all__ = ["query", "anchors", "anchor_geometry", "links", "RoadmapMiss", "DEFAULT_CONNECT_K",
           "DEFAULT_VERTICAL_WEIGHTS", "DEFAULT_ANY_ANGLE", "DEFAULT_BOUND_GAP"]

DEFAULT_CONNECT_K = 24
DEFAULT_VERTICAL_WEIGHTS = (1.0, 0.3)
#: per vertical weight, Lazy Theta* and plain A* (see :func:`_astar` and "Choices" in the module docstring)
DEFAULT_ANY_ANGLE = (True, False)
#: a first answer this close to the straight segment's cost is returned at once (see query): issue 25's
#: gap target, 0.2 %
DEFAULT_BOUND_GAP = 0.002
#: tightening stops when a sweep gains less than this share of the cost (the default 1e-7 of
#: :func:`planner.prune.prune` spends most of a query on gains under a centimetre per kilometre)
PRUNE_REL_TOL = 1e-5


class RoadmapMiss(NoPathError):
    """The roadmap holds no path between the start and the goal (not by itself a proof)."""


def links(roadmap: Roadmap, p: np.ndarray, k: int = DEFAULT_CONNECT_K) -> np.ndarray:
    """Indices of roadmap vertices the point ``p`` (3,) metres sees, from the planes around its height."""
    roadmap.add_layer(float(p[2]))
    planes = range(len(roadmap.heights))
    for kk in (k, 8 * k):
        cand = [roadmap.nearest(q, p, kk) for q in planes]
        cand = [c for c in cand if len(c)]
        if not cand:
            return np.zeros(0, dtype=np.int64)
        c = np.unique(np.concatenate(cand))
        ok = roadmap.checker.segments_free(np.repeat(p[None], len(c), axis=0), roadmap.V[c])
        if ok.any():
            return c[ok]
        if all(len(roadmap.plane_ids(q)) <= kk for q in planes):
            break
    return np.zeros(0, dtype=np.int64)


@numba.njit(cache=True)
def _move(dx, dy, dz, wl, wc, wd, lam):
    vz = lam * dz
    c = wl * math.sqrt(dx * dx + dy * dy + vz * vz)
    if dz > 0:
        c += wc * dz
    else:
        c -= wd * dz
    return c


@numba.njit(cache=True)
def _astar(indptr, indices, V, src, src_cost, goal_ids, goal_costs, goal, wl, wc, wd, lam, g, parent, seen, closed,  # noqa: C901 a compiled search loop (numba): one expansion read at once, its Lazy Theta* parent choice inline
           goalc, goal_seen, gen, lazy, any_angle, box_lo, box_hi, los_state, los_stamp, kernel_args):
    """A* from the virtual start (links ``src`` at ``src_cost``) to the virtual goal (links ``goal_ids``
    at ``goal_costs``). Returns (cost, last vertex, expansions); the path is in ``parent``.

    ``g``, ``parent``, ``goalc`` and ``lazy`` are a thread's scratch arrays (:func:`_scratch_arrays`),
    valid at a vertex only where its stamp (``seen``, ``goal_seen``) is ``gen``; ``closed[v] == gen``
    marks it expanded. A vertex without this search's stamp reads as unreached (cost inf), so the search
    is the one over freshly filled arrays, without filling them.

    ``any_angle``: Lazy Theta* (Nash, Koenig and Tovey, "Lazy Theta*: Any-Angle Path Planning and Path
    Length Analysis in 3D", AAAI 2010): a vertex ``v`` reached from ``u`` takes ``u``'s parent as its
    own, at the cost of the straight move from it, and that line of sight is checked (the collision
    checker's compiled test, :func:`planner.prune_kernels.certainly_free`; not certain counts as blocked)
    only when ``v`` is expanded; where it is blocked, ``v`` takes its best expanded graph neighbour as
    before. Why: the roadmap's candidate edges reach only about 128 neighbours, so the graph's cost of a
    corridor is its zig-zag between corners, and on thesis-2000 the plain search chose the corridor whose
    zig-zag was cheaper, not the one whose straightened path was (0.11 % longer after pruning). The
    straight moves satisfy the triangle inequality (length plus positive climb and descent parts), so the
    heuristic stays consistent and every parent link of an expanded vertex is a free segment."""
    for i in range(len(goal_ids)):
        goalc[goal_ids[i]] = goal_costs[i]
        goal_seen[goal_ids[i]] = gen
    heap = [(0.0, np.int64(0))]
    heap.pop()
    for i in range(len(src)):
        v = src[i]
        gv = g[v] if seen[v] == gen else np.inf
        if src_cost[i] < gv:
            g[v] = src_cost[i]
            seen[v] = gen
            parent[v] = -2
            lazy[v] = 0
            h = _move(goal[0] - V[v, 0], goal[1] - V[v, 1], goal[2] - V[v, 2], wl, wc, wd, lam)
            heapq.heappush(heap, (g[v] + h, np.int64(v)))
    best = np.inf
    last = -1
    expanded = 0
    while len(heap) > 0:
        f, u = heapq.heappop(heap)
        if closed[u] == gen:
            continue
        if f >= best:
            break
        closed[u] = gen
        expanded += 1
        if lazy[u] == 1 and not certainly_free(V[parent[u]], V[u], box_lo, box_hi, los_state, los_stamp,
                                               kernel_args):
            # the line of sight from the grandparent is blocked: the best expanded graph neighbour
            gbest = np.inf
            pbest = -1
            for e in range(indptr[u], indptr[u + 1]):
                w = indices[e]
                if closed[w] == gen and w != u:
                    c = g[w] + _move(V[u, 0] - V[w, 0], V[u, 1] - V[w, 1], V[u, 2] - V[w, 2], wl, wc, wd, lam)
                    if c < gbest:
                        gbest = c
                        pbest = w
            g[u] = gbest
            parent[u] = pbest
        lazy[u] = 0
        gu = g[u]
        gcu = goalc[u] if goal_seen[u] == gen else np.inf
        if gu + gcu < best:
            best = gu + gcu
            last = u
        pu = parent[u]
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            if closed[v] == gen:
                continue
            if any_angle and pu >= 0:
                c = g[pu] + _move(V[v, 0] - V[pu, 0], V[v, 1] - V[pu, 1], V[v, 2] - V[pu, 2], wl, wc, wd, lam)
                via = pu
            else:
                c = gu + _move(V[v, 0] - V[u, 0], V[v, 1] - V[u, 1], V[v, 2] - V[u, 2], wl, wc, wd, lam)
                via = u
            gv = g[v] if seen[v] == gen else np.inf
            if c < gv:
                g[v] = c
                seen[v] = gen
                parent[v] = via
                lazy[v] = 1 if via != u else 0
                h = _move(goal[0] - V[v, 0], goal[1] - V[v, 1], goal[2] - V[v, 2], wl, wc, wd, lam)
                heapq.heappush(heap, (c + h, np.int64(v)))
    return best, last, expanded


class _Scratch(threading.local):
    """One thread's search arrays over ``n`` vertices and the stamp of its last search."""

    n = -1
    gen = 0


_scratch = _Scratch()
_STAMP_MAX = np.iinfo(np.int32).max - 1


def _scratch_arrays(n: int) -> _Scratch:
    """This thread's scratch arrays for a search over ``n`` vertices, with a new stamp.

    Why: a search over the 50,000-building city's roadmap (675,560 vertices) used to fill four arrays
    of one value per vertex first (g, parent, closed, the goal costs: 17 MB, about 1.9 ms a search,
    two searches a leg), which was most of a short leg's search and a stream of memory writes that two
    workers on one machine share. Stamps make the fill unnecessary; the arrays are kept per thread
    (the planner may run on several threads) and reallocated when the roadmap grows."""
    s = _scratch
    if s.n != n:
        s.n, s.gen = n, 0
        s.g, s.goalc = np.empty(n), np.empty(n)
        s.parent = np.empty(n, dtype=np.int64)
        s.lazy = np.empty(n, dtype=np.int8)
        s.seen, s.closed, s.goal_seen = (np.zeros(n, dtype=np.int32) for _ in range(3))
    s.gen += 1
    if s.gen > _STAMP_MAX:
        for a in (s.seen, s.closed, s.goal_seen):
            a.fill(0)
        s.gen = 1
    return s


def _graph_cost(cost: EnergyCost, d: np.ndarray, lam: float) -> np.ndarray:
    """The search's edge cost: :meth:`EnergyCost.move_cost` with the vertical part of the length scaled
    by ``lam`` (the climb and descent weights stay whole)."""
    d = np.asarray(d, dtype=float)
    dz = d[..., 2]
    return (cost.w_length * np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + (lam * dz) ** 2)
            + cost.w_climb * np.maximum(dz, 0.0) + cost.w_descent * np.maximum(-dz, 0.0))


def anchor_geometry(roadmap: Roadmap, p: np.ndarray, k: int) -> tuple:
    """Where the search may leave ``p`` (or arrive at it), independent of the cost model: the vertices
    ``p`` sees, the lifted points (``p`` moved straight up or down to each plane's height; NaN rows
    where that vertical is blocked) and, per lifted point, the nearest ``k`` vertices of its plane it
    sees (vertex ids and the plane of the lifted point used). With them a path may climb over the
    blocks around a station first; pruning turns the climb into a diagonal."""
    checker = roadmap.checker
    V = roadmap.V
    direct = links(roadmap, p, k)
    H = roadmap.heights
    lifts = np.repeat(p[None], len(H), axis=0)
    lifts[:, 2] = H
    far = np.abs(H - p[2]) > 1e-9
    ok = np.zeros(len(H), dtype=bool)
    ok[far] = checker.segments_free(np.repeat(p[None], int(far.sum()), axis=0), lifts[far])
    cand, owner = [], []
    for q in np.nonzero(ok)[0].tolist():
        c = roadmap.nearest(q, p, k)
        if not len(c):
            continue
        cand.append(c)
        owner.append(np.full(len(c), q))
    c = np.concatenate(cand) if cand else np.zeros(0, dtype=np.int64)
    o = np.concatenate(owner) if owner else np.zeros(0, dtype=np.int64)
    if len(c):
        free = checker.segments_free(lifts[o], V[c])
        c, o = c[free], o[free]
    return direct, c, o, np.where(ok[:, None], lifts, np.nan)


def anchors(roadmap: Roadmap, p: np.ndarray, cost: EnergyCost, lam: float, geometry: tuple, to_point: bool,
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The anchors of :func:`anchor_geometry` with their search costs at vertical weight ``lam``:
    vertex ids (sorted), costs, the plane of the lifted point used per vertex (-1: straight from ``p``),
    and the lifted points. ``to_point``: the costs of arriving at ``p`` (the goal)."""
    V = roadmap.V
    direct, c, o, lifts = geometry

    def gcost(a, b):
        return _graph_cost(cost, (a - b) if to_point else (b - a), lam)

    ids_a = np.concatenate([direct, c])
    costs_a = np.concatenate([gcost(p[None], V[direct]), gcost(p[None], lifts[o]) + gcost(lifts[o], V[c])])
    via_a = np.concatenate([np.full(len(direct), -1), o])
    order = np.argsort(costs_a, kind="stable")
    ids_a, costs_a, via_a = ids_a[order], costs_a[order], via_a[order]
    _, first = np.unique(ids_a, return_index=True)
    return ids_a[first].astype(np.int64), costs_a[first], via_a[first], lifts


def query(roadmap: Roadmap, start: np.ndarray, goal: np.ndarray, cost: EnergyCost, deadline: float,
          refine_rounds: int = 12, connect_k: int = DEFAULT_CONNECT_K,
          vertical_weights: tuple[float, ...] = DEFAULT_VERTICAL_WEIGHTS,
          any_angle: tuple[bool, ...] = DEFAULT_ANY_ANGLE, bound_gap: float = DEFAULT_BOUND_GAP,
          ) -> tuple[np.ndarray, dict]:
    """The pruned path (n, 3) and figures; raises :class:`RoadmapMiss` when the graph has no path.

    ``any_angle``: per vertical weight, one search per entry, Lazy Theta* for True (see :func:`_astar`)
    and plain A* for False; a search that returns a path already found adds no candidate.
    ``bound_gap``: a first answer (shortcut and tightened) within this share of the straight segment's
    cost, a lower bound of every path's, is returned at once: no further search, no full pruning
    (0: never; see "Choices" in the module docstring)."""
    checker = roadmap.checker
    stats: dict = {"expanded": 0}
    if checker.segment_free(start, goal):
        return np.array([start, goal]), stats
    t0 = time.perf_counter()
    bound = float(cost.cost(np.array([start, goal]))) * (1.0 + bound_gap)
    roadmap.add_layer(float(start[2]))
    roadmap.add_layer(float(goal[2]))
    found, firsts, costs = [], [], []
    geo = (anchor_geometry(roadmap, start, connect_k), anchor_geometry(roadmap, goal, connect_k))
    searches = [(float(lam), bool(mode)) for lam in vertical_weights for mode in any_angle]
    for lam, mode in searches:
        path, graph_cost, expanded, miss = _search(roadmap, start, goal, cost, lam, geo, mode)
        stats["expanded"] += expanded
        if path is None or any(np.array_equal(path, p) for p, _ in found):
            continue
        found.append((path, graph_cost))
        # the anytime first answer: each search's path shortcut and tightened twice, the cheapest
        firsts.append(tighten(shortcut(path, checker, cost), checker, cost, sweeps=2))
        costs.append(cost.cost(firsts[-1]))
        if bound_gap > 0 and costs[-1] <= bound:
            stats["within_bound"] = True
            break
    if not found:
        raise RoadmapMiss(miss)
    stats["search_s"] = time.perf_counter() - t0
    k = int(np.argmin(costs))
    path = firsts[k]
    stats["graph_cost"] = float(found[k][1])
    stats["first_cost"] = costs[k]
    stats["first_s"] = time.perf_counter() - t0
    if refine_rounds > 0 and not stats.get("within_bound"):
        # then every candidate pruned in full while time is left (which one prunes best is not known
        # before: a climb over a block needs many tightening sweeps to come down), the cheapest kept
        for q in sorted(range(len(firsts)), key=costs.__getitem__):
            if time.perf_counter() >= deadline:
                break
            other = prune(firsts[q], checker, cost, refine_rounds, rel_tol=PRUNE_REL_TOL)
            if cost.cost(other) < cost.cost(path):
                path = other
    return path, stats


def _search(roadmap: Roadmap, start: np.ndarray, goal: np.ndarray, cost: EnergyCost, lam: float,
            geo: tuple, any_angle: bool) -> tuple[np.ndarray | None, float, int, str]:
    """One graph search with vertical weight ``lam``: (path or None, its search cost, expansions, why not)."""
    checker = roadmap.checker
    ls, sc, s_via, s_lift = anchors(roadmap, start, cost, lam, geo[0], to_point=False)
    lg, gcl, g_via, g_lift = anchors(roadmap, goal, cost, lam, geo[1], to_point=True)
    over = _fly_over(checker, cost, lam, start, goal, s_lift, g_lift)
    V = roadmap.V
    best, path, expanded = math.inf, None, 0
    if len(ls) and len(lg) and np.intersect1d(roadmap.comp[ls], roadmap.comp[lg]).size:
        w = _scratch_arrays(len(V))
        los_state = np.zeros(2, dtype=np.int64)
        los_stamp = np.full(max(len(checker.prisms), 1), -1, dtype=np.int64)
        best, last, expanded = _astar(roadmap.indptr, roadmap.indices, V, ls, sc, lg, gcl,
                                      np.asarray(goal, dtype=float), cost.w_length, cost.w_climb, cost.w_descent,
                                      lam, w.g, w.parent, w.seen, w.closed, w.goalc, w.goal_seen, w.gen, w.lazy,
                                      any_angle, checker._box_lo, checker._box_hi, los_state, los_stamp,
                                      checker._kernel_args)
        checker.stats.segment_queries += int(los_state[1])
        parent = w.parent
        if last >= 0:
            chain = [last]
            while parent[chain[-1]] >= 0:
                chain.append(int(parent[chain[-1]]))
            chain = chain[::-1]
            sv = s_via[np.searchsorted(ls, chain[0])]       # anchors are sorted by vertex id
            gv = g_via[np.searchsorted(lg, chain[-1])]
            head = [start] + ([s_lift[sv]] if sv >= 0 else [])
            tail = ([g_lift[gv]] if gv >= 0 else []) + [goal]
            path = np.vstack([np.array(head), V[chain], np.array(tail)])
    if over is not None and over[0] < best:
        best, path = over
    miss = ("roadmap: the start and the goal are in different components of the roadmap" if len(ls) and len(lg)
            else f"roadmap: the {'start' if not len(ls) else 'goal'} sees no roadmap vertex")
    return path, float(best), int(expanded), miss


def _fly_over(checker, cost: EnergyCost, lam: float, start: np.ndarray, goal: np.ndarray, s_lift: np.ndarray,
              g_lift: np.ndarray):
    """The cheapest (search cost, path) of start, straight up to a plane, across, down to the goal."""
    both = np.nonzero(~np.isnan(s_lift[:, 0]) & ~np.isnan(g_lift[:, 0]))[0]
    if not len(both):
        return None
    ok = checker.segments_free(s_lift[both], g_lift[both])
    best = None
    for q in both[ok].tolist():
        p = np.array([start, s_lift[q], g_lift[q], goal])
        c = float(_graph_cost(cost, np.diff(p, axis=0), lam).sum())
        if best is None or c < best[0]:
            best = (c, p)
    return best

