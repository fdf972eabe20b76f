"""RRT*-AB, RRT* with adjustable bounds (thesis 5.2.4, Algorithm 8; Noreen et al.).

RRT* (:class:`~planner.sampling.rrt_star.SingleTreePlanner`) with three additions:

* sampling from the connectivity region C_Region (:mod:`planner.sampling.region`): a band of
  D_scale = E / m around start -> goal, widened when the tree stalls, then concentrated around the path;
* node rejection: a new vertex whose cost from the start plus the straight-line cost to the goal cannot
  beat the best path is discarded (checked before any collision query, and again with the chosen parent);
* the pruning of 5.3.4 on the result.

Defaults: m = 4 (5.4.2: over 1 % better paths than m = 2 in 3D; the 2D experiments of 5.4.1 found m = 8
best and the benchmark uses that there), Table 6: x + 2,000 samples after the first path.
"""

from __future__ import annotations

from planner.sampling.rrt_star import SingleTreePlanner
from planner.sampling.settings import SamplingSettings

__all__ = ["RRTStarAB"]


class RRTStarAB(SingleTreePlanner):
    """RRT*-AB: RRT* in C_Region with node rejection and pruning."""

    name = "rrt-star-ab"
    star = True
    reject = True
    region_default_m = 4.0
    defaults = SamplingSettings(extra_after_first=2000, gamma_factor=2.0)
