"""The sampling-based planners of thesis chapter 5: RRT, RRT*, IB-RRT*, RRT*-AB and BiRRT*-AB.

Each is a class with ``solve(problem, budget) -> PlanResult`` (:class:`~planner.problem.PlanningProblem`,
:class:`~planner.problem.Budget`); :data:`SAMPLING_PLANNERS` maps the registry names to them. Options come from
``problem.options`` (``seed``, ``sampling=SamplingSettings(...)`` or any of its fields).

Importing this package registers them in :mod:`planner.plan` under the names of
:data:`SAMPLING_PLANNERS`, and ``"auto"`` (:func:`planner.auto.solve_auto`: layered graph, BiRRT*-AB as
the fallback) in place of the provisional ``auto -> layered`` alias. ``plan()`` imports this package
before any lookup.
"""

from planner.sampling.birrt_star_ab import BiRRTStarAB
from planner.sampling.driver import SamplingOutcome, SamplingPlanner
from planner.sampling.ib_rrt_star import IBRRTStar
from planner.sampling.neighbours import NearIndex
from planner.sampling.rrt import RRT
from planner.sampling.rrt_star import RRTStar
from planner.sampling.rrt_star_ab import RRTStarAB
from planner.sampling.settings import SamplingSettings, gamma_lower_bound, near_radius

#: registry name -> planner class
SAMPLING_PLANNERS: dict[str, type[SamplingPlanner]] = {
    "rrt": RRT,
    "rrt-star": RRTStar,
    "ib-rrt-star": IBRRTStar,
    "rrt-star-ab": RRTStarAB,
    "birrt-star-ab": BiRRTStarAB,
}

__all__ = [
    "SAMPLING_PLANNERS",
    "RRT",
    "RRTStar",
    "IBRRTStar",
    "RRTStarAB",
    "BiRRTStarAB",
    "SamplingPlanner",
    "SamplingOutcome",
    "SamplingSettings",
    "NearIndex",
    "gamma_lower_bound",
    "near_radius",
]


def _register() -> None:
    from planner.auto import solve_auto
    from planner.plan import register_alias, register_planner

    for name, cls in SAMPLING_PLANNERS.items():
        register_planner(name, cls().solve, replace=True)
    register_planner("auto", solve_auto, replace=True)
    register_alias("auto", "auto")


_register()
