"""IB-RRT*, intelligent bidirectional RRT* (thesis 5.2.3, Algorithm 7; Qureshi and Ayaz), and the
two-tree loop BiRRT*-AB builds on.

Two trees grow, T_a from the start and T_b from the goal (a reverse tree: its costs are those of flying
to the goal). Each sample p_rand is offered to both:

* Near (eq. 5.2 radius per tree); a tree with no vertex in range offers its nearest vertex instead and
  the sample cannot connect the trees this round (``Connection = false``). When neither tree has a
  vertex in range the sample is first steered (eta) from the nearer of the two nearest vertices; the
  thesis does not steer here, but with eta = l(p_init, p_dest) (5.4.2) this changes nothing, and with a
  short eta it keeps edges short as in RRT*.
* GetSortedList: each tree's candidates sorted by C_k = cost(p_k) + sigma(p_k, p_rand).
* GetBestTreeParent: walk each sorted list, checking edges for collisions only until the first free
  one, which is that tree's best parent: the lists are sorted, so no later candidate can be cheaper.
  The heads of both lists are checked first (one query); a list whose head is blocked is checked whole
  (one query), see :func:`_best_parents`; ``parent_checks`` counts the segments checked against
  ``near_candidates``, the checks RRT*'s ChooseBestParent would have made.
* p_rand joins the tree where its cost from that root is lower (``flag``), then that tree is rewired
  over its own sorted list (Algorithm 7 line 28 says L_a for T_b too: a typo, the vertices of L_a are in
  the other tree); edges already found blocked are not asked again.
* with ``Connection``, the other tree's best parent closes a start-goal path through p_rand; when that
  is cheaper than the best path (line 21) it becomes the solution (its cost follows later rewiring, see
  :mod:`planner.sampling.goal_links`).

The hooks ``region_default_m`` and ``reject`` are BiRRT*-AB's (C_Region sampling and node rejection).
"""

from __future__ import annotations

import numpy as np

from planner.sampling.driver import SamplingOutcome, SamplingPlanner
from planner.sampling.goal_links import Links
from planner.sampling.region import ConnectivityRegion
from planner.sampling.settings import SamplingSettings
from planner.sampling.space import SamplingSpace
from planner.sampling.termination import Termination
from planner.sampling.tree import Tree

__all__ = ["BidirectionalPlanner", "IBRRTStar"]

_EPS = 1e-9


class BidirectionalPlanner(SamplingPlanner):
    """Two trees, sorted near lists, connection through each sample (see the module docstring)."""

    reject = False
    region_default_m: float | None = None

    def search(self, space: SamplingSpace, term: Termination) -> SamplingOutcome:  # noqa: C901 Algorithm 7's iteration as the thesis writes it, its three rejections each a `continue` of this loop
        trees = (Tree(space.start, space.energy), Tree(space.goal, space.energy, reverse=True))
        links = Links(trees[0], trees[1])
        m = space.settings.region_m or self.region_default_m
        region = ConnectivityRegion(space, m) if m else None
        sample = region.sample if region else space.sample_uniform
        best, best_k = np.inf, -1
        counts = {"parent_checks": 0, "near_candidates": 0, "rejected": 0}
        term.nodes = 2
        while not term.stop():
            term.samples += 1
            p = sample()
            gap = np.inf
            if self.reject and space.from_start(p) + space.to_goal(p) >= best:
                counts["rejected"] += 1            # outside the ellipse of cheaper paths: no query needed
                if region is not None:
                    region.progress(gap)
                continue
            p, lists, connection = self._near_lists(space, trees, p)
            if self.reject:
                lb = max(float(lists[0][1][0]) + space.to_goal(p), space.from_start(p) + float(lists[1][1][0]))
                if lb >= best:
                    counts["rejected"] += 1
                    if region is not None:
                        region.progress(gap)
                    continue
            found = _best_parents(space, trees, lists, p, counts)
            ok = [f[0] >= 0 for f in found]
            if not any(ok):
                if region is not None:
                    region.progress(gap)
                continue
            cost_in = [float(lists[s][1][found[s][0]]) if ok[s] else np.inf for s in (0, 1)]
            side = 0 if cost_in[0] <= cost_in[1] else 1
            tree, idx = trees[side], lists[side][0]
            j, blocked = found[side]
            parent = int(idx[j])
            if self.reject and cost_in[side] + (space.to_goal(p) if side == 0 else space.from_start(p)) >= best:
                counts["rejected"] += 1
                if region is not None:
                    region.progress(gap)
                continue
            i_new = tree.add(p, parent, cost_in[side])
            term.nodes += 1
            self._rewire(space, tree, i_new, parent, idx, blocked)
            if region is not None:
                other = trees[1 - side]
                gap = other.index.nearest(p)[1]
                region.progress(gap)
            if connection and all(ok) and cost_in[0] + cost_in[1] < best - _EPS:
                o = 1 - side
                jo = int(lists[o][0][found[o][0]])
                edge = cost_in[o] - float(trees[o].cost[jo])
                if side == 0:
                    links.add(i_new, jo, edge)
                else:
                    links.add(jo, i_new, edge)
            cost_now, k = links.best()
            if k >= 0 and cost_now < best - _EPS:
                best, best_k = cost_now, k
                term.path_found()
                if region is not None:
                    region.follow(links.path(k))
            elif k >= 0:
                best, best_k = cost_now, k
        stats = {"rewirings": trees[0].rewirings + trees[1].rewirings,
                 "kd_rebuilds": trees[0].index.rebuilds + trees[1].index.rebuilds,
                 "tree_nodes_start": len(trees[0]), "tree_nodes_goal": len(trees[1]),
                 "best_tree_cost": best if best_k >= 0 else None, **counts}
        if region is not None:
            stats.update({"region_expansions": region.expansions, "region_m_final": region.m})
        return SamplingOutcome(links.path(best_k) if best_k >= 0 else None, stats)

    @staticmethod
    def _near_lists(space: SamplingSpace, trees: tuple[Tree, Tree], p: np.ndarray):
        """Near / Nearest of Algorithm 7 (lines 7-16) and GetSortedList: p, [(idx, C) sorted], Connection."""
        near = [t.index.within(p, space.radius(len(t))) for t in trees]
        connection = all(len(n) for n in near)
        if not any(len(n) for n in near):
            nearest = [t.index.nearest(p) for t in trees]
            s = 0 if nearest[0][1] <= nearest[1][1] else 1
            p = space.steer(trees[s].pos[nearest[s][0]], p)
            near = [np.array([nearest[0][0]], dtype=np.intp), np.array([nearest[1][0]], dtype=np.intp)]
        else:
            for s, t in enumerate(trees):
                if not len(near[s]):
                    near[s] = np.array([t.index.nearest(p)[0]], dtype=np.intp)
        lists = []
        for t, idx in zip(trees, near, strict=True):
            c = t.cost[idx] + t.edge_costs(idx, p)
            order = np.argsort(c, kind="stable")
            lists.append((idx[order], c[order]))
        return p, lists, connection

    @staticmethod
    def _rewire(space: SamplingSpace, tree: Tree, i_new: int, parent: int, idx: np.ndarray,
                blocked: np.ndarray) -> None:
        """Rewire ``tree`` over its sorted list, skipping edges already found blocked."""
        p = tree.pos[i_new]
        keep = (idx != parent) & ~blocked
        cand = idx[keep]
        if not len(cand):
            return
        via = tree.cost[i_new] + tree.edge_costs_from(p, cand)
        better = via < tree.cost[cand] - _EPS
        if not better.any():
            return
        cand, via = cand[better], via[better]
        free = space.free_many(tree.pos[cand], p)
        for k, c in zip(cand[free].tolist(), via[free], strict=True):
            if c < tree.cost[k] - _EPS:
                tree.rewire(k, i_new, float(c))


def _best_parents(space: SamplingSpace, trees: tuple[Tree, Tree], lists: list, p: np.ndarray,
                  counts: dict[str, int]) -> list[tuple[int, np.ndarray]]:
    """GetBestTreeParent: per tree, (position in its sorted list of the first free candidate or -1, blocked).

    The two cheapest candidates are checked first, in one query; only a tree whose cheapest edge is
    blocked has the rest of its list checked (again one query for both trees: the checker's cost is
    mostly per call, so one batch is cheaper than walking the list one edge at a time).
    """
    counts["near_candidates"] += len(lists[0][0]) + len(lists[1][0])
    heads = np.stack([trees[0].pos[lists[0][0][0]], trees[1].pos[lists[1][0][0]]])
    free0 = space.free_many(heads, p)
    counts["parent_checks"] += 2
    out: list[tuple[int, np.ndarray]] = []
    rest = []
    for s in (0, 1):
        blocked = np.zeros(len(lists[s][0]), dtype=bool)
        if free0[s]:
            out.append((0, blocked))
        else:
            blocked[0] = True
            out.append((-1, blocked))
            if len(lists[s][0]) > 1:
                rest.append(s)
    if rest:
        pts = np.concatenate([trees[s].pos[lists[s][0][1:]] for s in rest])
        free = space.free_many(pts, p)
        counts["parent_checks"] += len(pts)
        k = 0
        for s in rest:
            n = len(lists[s][0]) - 1
            f = free[k:k + n]
            k += n
            blocked = out[s][1]
            if f.any():
                j = int(np.argmax(f))
                blocked[1:1 + j] = True
                out[s] = (1 + j, blocked)
            else:
                blocked[:] = True
    return out


class IBRRTStar(BidirectionalPlanner):
    """IB-RRT* with uniform sampling; Table 6: x + 15,000 samples after the first path.

    gamma_factor 2: as RRT*, Table 3 has v = 1 too slow to reach the 1.5 % band.
    """

    name = "ib-rrt-star"
    defaults = SamplingSettings(extra_after_first=15_000, gamma_factor=2.0)
