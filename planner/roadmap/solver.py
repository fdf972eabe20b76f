"""The roadmap planner (``algorithm="roadmap"``, and the first stage of ``"auto"``): the layered graph
built once per world (:mod:`planner.roadmap`), queried per leg (:mod:`planner.roadmap.search`).

``solve_roadmap(problem, budget)`` takes the shared :class:`~planner.roadmap.cache.Context` of the
problem's world and margins (built, or loaded from the cache file beside the world, on first use), proves
"no path" where the enclosure test can (:mod:`planner.reachability`), and otherwise answers from the
roadmap. Options (``problem.options``): ``roadmap_layers`` (plane heights, metres; default: from the
world), ``roadmap_cache`` (default True: use the file beside the world), ``refine_rounds`` (default 12),
``connect_k`` (default 24), ``any_angle`` (default ``(True, False)``: per vertical weight a Lazy Theta*
and a plain A* search), ``bound_gap`` (default 0.002: a first answer this close to the straight
segment's cost is returned at once; both in :func:`planner.roadmap.search.query`). It raises
:class:`~planner.roadmap.search.RoadmapMiss` when the roadmap holds no path: the roadmap is sparse, so
that is not a proof, and ``"auto"`` then asks the layered planner.

``stats``: ``time_s``, ``expanded``, ``collision_queries``, ``peak_mem_mb``, ``roadmap`` (vertices, edges,
planes, components, MB, build seconds, ``loaded_from``), ``first_cost``/``first_s`` (the shortcut-only
path, the anytime first answer), ``graph_cost``.
"""

from __future__ import annotations

import time

from planner.errors import NoPathError
from planner.problem import Budget, PeakMemory, PlanningProblem, PlanResult
from planner.roadmap.cache import Context, context
from planner.world import World

__all__ = ["solve_roadmap", "problem_context", "options_context", "prove_no_path"]


def options_context(world: World, clearance_m: float, drone_radius_m: float, options: dict) -> Context:
    """The shared context of a world, its margins (metres) and the roadmap options of a call."""
    layers = options.get("roadmap_layers")
    return context(world, clearance_m, drone_radius_m, None if layers is None else tuple(layers),
                   bool(options.get("roadmap_cache", True)))


def problem_context(problem: PlanningProblem) -> Context:
    """The shared context of the problem's world, margins and roadmap options."""
    return options_context(problem.world, problem.clearance_m, problem.drone_radius_m, problem.options)


def prove_no_path(problem: PlanningProblem, ctx: Context | None = None) -> None:
    """Raise :class:`NoPathError` naming the enclosing walls when the start or goal is enclosed."""
    ctx = ctx or problem_context(problem)
    why = ctx.enclosures.proof(problem.start, problem.goal)
    if why is not None:
        raise NoPathError(why)


def solve_roadmap(problem: PlanningProblem, budget: Budget) -> PlanResult:
    """Plan on the shared roadmap (see the module docstring)."""
    # the query (and the roadmap's compiled kernels, numba) is imported here: a proof of "no path"
    # (prove_no_path, plan()'s first step) needs neither
    from planner.roadmap.search import DEFAULT_ANY_ANGLE, DEFAULT_BOUND_GAP, DEFAULT_CONNECT_K, query

    t0 = time.perf_counter()
    ctx = problem_context(problem)
    prove_no_path(problem, ctx)
    checker = ctx.checker
    checker.reset_stats()
    opts = problem.options
    with PeakMemory() as mem:
        roadmap = ctx.roadmap
        path, stats = query(roadmap, problem.start, problem.goal, problem.cost, budget.deadline(t0),
                            int(opts.get("refine_rounds", 12)), int(opts.get("connect_k", DEFAULT_CONNECT_K)),
                            any_angle=tuple(opts.get("any_angle", DEFAULT_ANY_ANGLE)),
                            bound_gap=float(opts.get("bound_gap", DEFAULT_BOUND_GAP)))
    ctx.save_if_grown()
    stats.update(checker.stats.as_dict())
    stats["collision_queries"] = stats["segment_queries"]
    stats["roadmap"] = {**roadmap.summary(), "loaded_from": ctx.loaded_from}
    stats["time_s"] = time.perf_counter() - t0
    stats["peak_mem_mb"] = mem.peak_mb
    return PlanResult.from_path(path, "roadmap", problem.cost, stats)
