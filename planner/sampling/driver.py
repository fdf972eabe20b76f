"""What every sampling planner does around its search: settings, budget, memory, pruning, the result.

A planner subclasses :class:`SamplingPlanner`, names itself, sets its default settings and implements
``search(space, term) -> SamplingOutcome``. :meth:`SamplingPlanner.solve` is the
``solve(problem, budget) -> PlanResult`` every planner of the package offers.

Settings come from the algorithm's defaults, then ``problem.options["sampling"]`` (a
:class:`SamplingSettings` or a dict of its fields), then any option named like a field (``seed``,
``eta_m``, ...). The budget's ``time_s`` caps ``time_limit_s`` and its ``max_expansions`` (if set) caps
``max_samples``.

Pruning is the package's one routine, :func:`planner.prune.prune` (the shortcuts of thesis 5.3.4, then
the same tightening and refinement the layered planner gets, ``refine_rounds`` of them; 0 is the
thesis' plain shortcut), on the raw path; ``raw_cost`` in the stats is the cost before it.

Memory is measured as for every planner of the package: :class:`planner.problem.PeakMemory`, the peak
resident set (Linux VmHWM, reset at entry) above the resident set at entry, MB. The stats name the
method (``mem_method``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from planner.errors import NoPathError
from planner.problem import Budget, PeakMemory, PlanningProblem, PlanResult
from planner.prune import prune
from planner.sampling.settings import SamplingSettings
from planner.sampling.space import SamplingSpace
from planner.sampling.termination import Termination

__all__ = ["SamplingPlanner", "SamplingOutcome", "settings_for"]

_FIELDS = {f.name for f in fields(SamplingSettings)}


@dataclass
class SamplingOutcome:
    """What a search hands back: the raw (unpruned) path or None, and planner-specific figures."""

    path: np.ndarray | None
    stats: dict[str, Any] = field(default_factory=dict)


def settings_for(problem: PlanningProblem, budget: Budget, defaults: SamplingSettings) -> SamplingSettings:
    """Merge the algorithm's defaults, the problem's options and the budget (see the module docstring)."""
    s = defaults
    given = problem.options.get("sampling")
    if isinstance(given, SamplingSettings):
        s = given
    elif isinstance(given, dict):
        s = s.with_(**given)
    direct = {k: v for k, v in problem.options.items() if k in _FIELDS and v is not None}
    if direct:
        s = s.with_(**direct)
    changes: dict[str, Any] = {"time_limit_s": min(s.time_limit_s, budget.time_s)}
    if budget.max_expansions is not None:
        changes["max_samples"] = min(s.max_samples, int(budget.max_expansions))
    return s.with_(**changes)


class SamplingPlanner:
    """Base of the RRT family: see the module docstring."""

    name = "sampling"
    defaults = SamplingSettings()

    def __init__(self, settings: SamplingSettings | None = None):
        if settings is not None:
            self.defaults = settings

    def search(self, space: SamplingSpace, term: Termination) -> SamplingOutcome:  # pragma: no cover
        raise NotImplementedError

    def solve(self, problem: PlanningProblem, budget: Budget | None = None) -> PlanResult:
        """Plan ``problem`` within ``budget``; :class:`NoPathError` (with ``.stats``) when no path is found."""
        budget = budget or Budget()
        settings = settings_for(problem, budget, self.defaults)
        checker = problem.checker
        q0 = checker.stats.segment_queries
        o0 = checker.stats.obstacles_tested
        t0 = time.perf_counter()
        with PeakMemory() as mem:
            space = SamplingSpace(problem, settings)
            term = Termination(settings, settings.time_limit_s, t0)
            outcome = self.search(space, term)
            raw = outcome.path
            path = raw
            if raw is not None and settings.prune:
                path = prune(raw, checker, problem.cost, settings.refine_rounds)
        stats: dict[str, Any] = {
            "time_s": time.perf_counter() - t0,
            "expanded": term.nodes,
            "tree_nodes": term.nodes,
            "samples": term.samples,
            "first_path_sample": term.first_path_sample,
            "first_path_time_s": term.first_path_time_s,
            "stop": term.reason,
            "collision_queries": checker.stats.segment_queries - q0,
            "obstacles_tested": checker.stats.obstacles_tested - o0,
            "peak_mem_mb": mem.peak_mb,
            "mem_method": "peak RSS above entry (VmHWM)",
            "seed": settings.seed,
            "gamma": space.gamma,
            "eta_m": space.eta,
            "dims": settings.dims,
        }
        stats.update(outcome.stats)
        if raw is None:
            err = NoPathError(f"{self.name}: {term.failure()}")
            err.stats = stats
            raise err
        stats["raw_cost"] = problem.cost.cost(raw)
        stats["raw_vertices"] = len(raw)
        return PlanResult.from_path(path, self.name, problem.cost, stats)
