"""RRT (thesis Algorithm 3, LaValle), with the path pruning of 5.3.4 as in the thesis' experiments.

Each sample is steered from its nearest vertex by at most eta and joins the tree under that vertex if
the edge is free; the run ends at the first path (``extra_after_first = 0``), which is then pruned.
"""

from __future__ import annotations

from planner.sampling.rrt_star import SingleTreePlanner
from planner.sampling.settings import SamplingSettings

__all__ = ["RRT"]


class RRT(SingleTreePlanner):
    """RRT: nearest-vertex parent, no rewiring, stops at its first path."""

    name = "rrt"
    star = False
    defaults = SamplingSettings(extra_after_first=0)
