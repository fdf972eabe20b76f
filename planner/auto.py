"""``algorithm="auto"``: the roadmap, then the layered graph, then BiRRT*-AB when that exceeds its budget.

First the roadmap planner (:mod:`planner.roadmap.solver`): the layered graph built once per world and
reused by every call on the same world; it answers a leg in milliseconds, and proves "no path" for an
enclosed start or goal. Only when the roadmap holds no path (it is sparse, so that proves nothing) does
the lazily built layered graph of :mod:`planner.layered` search, as below. ``roadmap=False`` in the
options skips the first stage; ``stats["roadmap_miss"]`` holds the roadmap's message when it missed.

The layered planner (chapter 6) is exact on the graph and can prove that no path exists; it can also,
in a degenerate world, need more nodes, memory or time than the call allows. Then the sampling planner
of 5.2.5 is the fallback: it needs memory proportional to its trees only, and it returns the best path
found when its own budget ends.

The layered graph's budget, from ``problem.options`` (all optional):

* ``layered_max_expansions`` (default 400,000): A* expansions (the node budget);
* ``layered_max_mem_mb`` (default 2048): memory. The layered planner has no memory check of its own, so
  the cap is turned into expansions with ``layered_bytes_per_expansion`` (default 5,000 B: we measured
  about 4,300 B of peak resident memory per expansion on the thesis' 1000- and 2000-box worlds), and
  the smaller of the two expansion caps is the one given to it; which cap bound is reported;
* ``layered_time_share`` (default 0.5): the share of the call's ``Budget.time_s`` it may use (the
  deadline); BiRRT*-AB gets whatever remains.

Only a budget failure falls back. A layered "no path" that is a proof (the whole world searched, the
start or goal walled in) is raised as it is: a sampling planner could only search until its own budget
ran out and then say the same thing with less certainty.

The result is the path of whichever planner produced it (``result.algorithm`` is ``"layered"`` or
``"birrt-star-ab"``) with ``stats["requested"] = "auto"``, ``stats["fallback_reason"]`` (None when the
layered graph answered; otherwise ``"nodes"``, ``"memory"`` or ``"deadline"``), ``stats["fallback_detail"]``
(the layered planner's message) and ``stats["layered_time_s"]``; ``time_s`` covers both planners.
Memory is measured the same way for both (:class:`planner.problem.PeakMemory`), and ``peak_mem_mb`` is
the larger of the two peaks.
"""

from __future__ import annotations

import time
from typing import Any

from planner.errors import NoPathError
from planner.layered import solve_layered
from planner.problem import Budget, PeakMemory, PlanningProblem, PlanResult
from planner.roadmap import solve_roadmap
from planner.sampling.birrt_star_ab import BiRRTStarAB

__all__ = ["solve_auto", "layered_budget", "DEFAULTS"]

DEFAULTS: dict[str, float] = {
    "layered_max_expansions": 400_000,
    "layered_max_mem_mb": 2048.0,
    "layered_bytes_per_expansion": 5000.0,
    "layered_time_share": 0.5,
}

_BUDGET_MARKERS = ("budget ran out", "budget of")


def _option(problem: PlanningProblem, name: str) -> float:
    v = problem.options.get(name)
    return DEFAULTS[name] if v is None else v


def layered_budget(problem: PlanningProblem, budget: Budget) -> tuple[Budget, str]:
    """The layered graph's share of ``budget`` and which cap bounds its expansions (``nodes``/``memory``)."""
    by_nodes = int(_option(problem, "layered_max_expansions"))
    by_mem = int(_option(problem, "layered_max_mem_mb") * 1e6 / _option(problem, "layered_bytes_per_expansion"))
    cap, bound = (by_nodes, "nodes") if by_nodes <= by_mem else (by_mem, "memory")
    if budget.max_expansions is not None and budget.max_expansions < cap:
        cap, bound = int(budget.max_expansions), "nodes"
    share = float(_option(problem, "layered_time_share"))
    return Budget(time_s=budget.time_s * share, max_expansions=cap), bound


def _is_budget_failure(err: NoPathError) -> str | None:
    """``"deadline"`` or ``"expansions"`` when the layered planner stopped for its budget, else None."""
    msg = str(err).lower()
    if not any(m in msg for m in _BUDGET_MARKERS):
        return None
    return "deadline" if "time" in msg else "expansions"


def solve_auto(problem: PlanningProblem, budget: Budget | None = None) -> PlanResult:
    """Layered graph within its budget, else BiRRT*-AB (see the module docstring)."""
    from planner.roadmap import RoadmapMiss  # with the query it names (numba), as solve_roadmap

    budget = budget or Budget()
    t0 = time.perf_counter()
    miss = None
    if problem.options.get("roadmap", True):
        try:
            result = solve_roadmap(problem, budget)
            result.stats.update(_auto_stats(None, None, 0.0, t0))
            return result
        except RoadmapMiss as exc:
            miss = str(exc)
        budget = Budget(time_s=max(budget.time_s - (time.perf_counter() - t0), 1e-3),
                        max_expansions=budget.max_expansions)
    try:
        result = _layered_then_sampling(problem, budget, t0)
    except NoPathError as err:
        if miss is not None:
            err.stats = {**getattr(err, "stats", {}), "roadmap_miss": miss}
        raise
    if miss is not None:
        result.stats["roadmap_miss"] = miss
    return result


def _layered_then_sampling(problem: PlanningProblem, budget: Budget, t0: float) -> PlanResult:
    lb, bound = layered_budget(problem, budget)
    mem = PeakMemory()
    try:
        with mem:
            result = solve_layered(problem, lb)
    except NoPathError as err:
        kind = _is_budget_failure(err)
        if kind is None:
            raise
        layered_s = time.perf_counter() - t0
        reason = "deadline" if kind == "deadline" else bound
        remaining = max(budget.time_s - layered_s, 1e-3)
        fallback_budget = Budget(time_s=remaining, max_expansions=budget.max_expansions)
        try:
            result = BiRRTStarAB().solve(problem, fallback_budget)
        except NoPathError as fallback_err:
            stats: dict[str, Any] = dict(getattr(fallback_err, "stats", {}))
            stats.update(_auto_stats(reason, str(err), layered_s, t0))
            stats["peak_mem_mb"] = _max_mem(mem.peak_mb, stats.get("peak_mem_mb"))
            msg = f"auto: layered graph stopped ({err}); fallback {fallback_err}"
            final = NoPathError(msg)
            final.stats = stats
            raise final from fallback_err
        result.stats.update(_auto_stats(reason, str(err), layered_s, t0))
        result.stats["layered_peak_mem_mb"] = mem.peak_mb
        result.stats["peak_mem_mb"] = _max_mem(mem.peak_mb, result.stats.get("peak_mem_mb"))
        return result
    result.stats.update(_auto_stats(None, None, time.perf_counter() - t0, t0))
    return result


def _auto_stats(reason: str | None, detail: str | None, layered_s: float, t0: float) -> dict[str, Any]:
    return {"requested": "auto", "fallback_reason": reason, "fallback_detail": detail,
            "layered_time_s": layered_s, "time_s": time.perf_counter() - t0}


def _max_mem(a: float | None, b: float | None) -> float | None:
    vals = [v for v in (a, b) if v is not None]
    return max(vals) if vals else None
