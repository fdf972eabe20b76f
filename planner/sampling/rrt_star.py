"""Single-tree planners: RRT* (Algorithms 4 to 6) and the loop RRT (Algorithm 3) and RRT*-AB build on.

:class:`SingleTreePlanner` grows one tree from the start. Each sample is steered from its nearest
vertex by at most eta; if that edge is free the new vertex joins the tree:

* RRT: under the nearest vertex; the run ends at the first path (then pruned, as in 5.4).
* RRT*: under the cheapest vertex of X_near (radius of eq. 5.2) whose edge is free (ChooseBestParent,
  Algorithm 5: every edge of X_near is checked, in one vectorised query), then X_near is rewired through
  it (Algorithm 6). The rewiring reuses the free/blocked answers of ChooseBestParent: the segments are
  the same, so asking again would only cost time.
* the hooks ``region`` (C_Region sampling) and ``reject`` (node rejection) that RRT*-AB switches on.

The goal is reached by a link: a new vertex within eta of the goal whose straight edge to it is free and
would make a cheaper path than the best so far. Costs are :meth:`EnergyCost.move_cost` (see
:mod:`planner.sampling.tree`).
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

__all__ = ["SingleTreePlanner", "RRTStar"]

_EPS = 1e-9


class SingleTreePlanner(SamplingPlanner):
    """One tree from the start; ``star`` chooses parents and rewires, ``region_m``/``reject`` are for AB."""

    star = True
    reject = False
    region_default_m: float | None = None

    def search(self, space: SamplingSpace, term: Termination) -> SamplingOutcome:
        tree = Tree(space.start, space.energy)
        links = Links(tree, None, space.goal)
        m = space.settings.region_m or self.region_default_m
        region = ConnectivityRegion(space, m) if m else None
        sample = region.sample if region else space.sample_uniform
        best, best_k, rejected = np.inf, -1, 0
        term.nodes = 1
        gap = np.inf     # distance from the last inserted vertex to the goal: the stall measure of C_Region
        while not term.stop():
            if region is not None:
                region.progress(gap)
                gap = np.inf
            term.samples += 1
            p_rand = sample()
            i_near, _ = tree.index.nearest(p_rand)
            p_new = space.steer(tree.pos[i_near], p_rand)
            h = space.to_goal(p_new)
            if self.reject and space.from_start(p_new) + h >= best:
                rejected += 1          # outside the ellipse of cheaper paths: no query needed
                continue
            if not space.free(tree.pos[i_near], p_new):
                continue
            if self.star:
                chosen = self._choose_parent(space, tree, i_near, p_new, h, best)
                if chosen is None:
                    rejected += 1
                    continue
                parent, c_new, cand, free = chosen
            else:
                parent = i_near
                c_new = float(tree.cost[i_near] + tree.edge_costs(np.array([i_near]), p_new)[0])
            i_new = tree.add(p_new, parent, c_new)
            term.nodes += 1
            gap = float(np.linalg.norm(space.goal - p_new))
            if self.star:
                _rewire(tree, i_new, parent, cand, free)
            if (c_new + h < best and np.linalg.norm(space.goal - p_new) <= space.eta
                    and space.free(p_new, space.goal)):
                links.add(i_new, -1, h)
            cost_now, k = links.best()
            if cost_now < best - _EPS:
                best, best_k = cost_now, k
                term.path_found()
                if region is not None:
                    region.follow(links.path(k))
            elif k >= 0:
                best, best_k = cost_now, k
        stats = {"rewirings": tree.rewirings, "kd_rebuilds": tree.index.rebuilds, "rejected": rejected,
                 "best_tree_cost": best if best_k >= 0 else None}
        if region is not None:
            stats.update({"region_expansions": region.expansions, "region_m_final": region.m})
        return SamplingOutcome(links.path(best_k) if best_k >= 0 else None, stats)

    def _choose_parent(self, space: SamplingSpace, tree: Tree, i_near: int, p_new: np.ndarray, h: float,
                       best: float):
        """Algorithm 5 (with RRT*-AB's node rejection first): (parent, cost, candidates, free) or None."""
        near = tree.index.within(p_new, space.radius(len(tree)))
        near = near[near != i_near]
        cand = np.concatenate([np.array([i_near], dtype=np.intp), near])
        c = tree.cost[cand] + tree.edge_costs(cand, p_new)
        if self.reject and float(c.min()) + h >= best:
            return None
        free = np.ones(len(cand), dtype=bool)
        if len(near):
            free[1:] = space.free_many(tree.pos[near], p_new)
        j = int(np.argmin(np.where(free, c, np.inf)))
        c_new = float(c[j])
        if self.reject and c_new + h >= best:
            return None
        return int(cand[j]), c_new, cand, free


def _rewire(tree: Tree, i_new: int, parent: int, cand: np.ndarray, free: np.ndarray) -> None:
    """Algorithm 6 over the candidates whose edge to the new vertex is known to be free."""
    others = cand[free & (cand != parent)]
    if not len(others):
        return
    p_new = tree.pos[i_new]
    via = tree.cost[i_new] + tree.edge_costs_from(p_new, others)
    better = via < tree.cost[others] - _EPS
    for k, c in zip(others[better].tolist(), via[better], strict=True):
        if c < tree.cost[k] - _EPS:
            tree.rewire(k, i_new, float(c))


class RRTStar(SingleTreePlanner):
    """RRT* (Algorithms 4 to 6), uniform sampling; Table 6: x + 50,000 samples after the first path.

    gamma_factor 2: Table 3 shows v = 1 not reaching the 1.5 % band with 1000 obstacles.
    """

    name = "rrt-star"
    defaults = SamplingSettings(extra_after_first=50_000, gamma_factor=2.0)
