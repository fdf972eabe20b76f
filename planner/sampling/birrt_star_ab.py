"""BiRRT*-AB, the thesis' hybrid (5.2.5): IB-RRT*'s two trees with RRT*-AB's bounds, rejection, pruning.

:class:`~planner.sampling.ib_rrt_star.BidirectionalPlanner` (sorted near lists, best tree parent,
connection through each sample) sampling from the connectivity region (:mod:`planner.sampling.region`;
the stall that widens it is the two trees not getting closer), rejecting a sample whose cost through it
(the larger of cost from the start + straight line to the goal and straight line from the start + cost
to the goal) cannot beat the best path, and pruning the result (5.3.4).

Defaults (5.4.2): m = 2 (m = 4 bought 0.45 % shorter paths for 19 % more time, Table 5), gamma factor
v = 1 (the best row of Table 3 for BiRRT*-AB), x + 2,000 samples after the first path (Table 6).
"""

from __future__ import annotations

from planner.sampling.ib_rrt_star import BidirectionalPlanner
from planner.sampling.settings import SamplingSettings

__all__ = ["BiRRTStarAB"]


class BiRRTStarAB(BidirectionalPlanner):
    """BiRRT*-AB: the fallback planner of ``algorithm="auto"``."""

    name = "birrt-star-ab"
    reject = True
    region_default_m = 2.0
    defaults = SamplingSettings(extra_after_first=2000, gamma_factor=2.0)
