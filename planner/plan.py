"""``plan()``, the facade of every planner, and the registry of planners by name.

>>> from planner import World, plan, EnergyCost             # doctest: +SKIP
>>> r = plan(world, (0, 0, 10), (1500, 1500, 10), algorithm="layered", clearance=2.0)  # doctest: +SKIP
>>> r.path, r.length, r.cost, r.turns, r.stats["time_s"]     # doctest: +SKIP

Registry. ``PLANNERS`` maps a name to a solver ``solve(problem: PlanningProblem, budget: Budget) ->
PlanResult`` that raises :class:`~planner.errors.NoPathError` when it ends without a path. Another module
adds its planners with :func:`register_planner` (for instance ``register_planner("birrt_ab", solve)``)
at import time; ``plan()`` imports ``planner.sampling`` lazily if that module exists, so its planners
are registered before a lookup. ``ALIASES`` maps names like ``"auto"`` to a registered name; a module
may re-point ``"auto"`` (e.g. to a planner with a fallback) with :func:`register_alias`.
"""

from __future__ import annotations

import importlib
import math
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from planner.cost import EnergyCost
from planner.errors import PlanningError
from planner.layered import solve_layered
from planner.problem import (
    DEFAULT_CLEARANCE_M,
    DEFAULT_DRONE_RADIUS_M,
    Budget,
    PlanningProblem,
    PlanResult,
)
from planner.roadmap import options_context, prove_no_path, solve_roadmap
from planner.world import World

__all__ = ["plan", "PLANNERS", "ALIASES", "register_planner", "register_alias", "planner_names", "Solver"]

Solver = Callable[[PlanningProblem, Budget], PlanResult]

PLANNERS: dict[str, Solver] = {"layered": solve_layered, "roadmap": solve_roadmap}
ALIASES: dict[str, str] = {"auto": "layered"}

#: Modules that register more planners when imported (absent ones are skipped).
PLUGIN_MODULES = ("planner.sampling",)
_plugins_loaded = False


def register_planner(name: str, solver: Solver, replace: bool = False) -> None:
    """Make ``solver`` available as ``plan(..., algorithm=name)``."""
    if name in PLANNERS and not replace and PLANNERS[name] is not solver:
        raise ValueError(f"a planner named {name!r} is already registered")
    PLANNERS[name] = solver


def register_alias(alias: str, name: str) -> None:
    """Let ``alias`` (e.g. ``"auto"``) stand for the registered planner ``name``."""
    ALIASES[alias] = name


def _load_plugins() -> None:
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for mod in PLUGIN_MODULES:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                warnings.warn(f"planners of {mod} unavailable: {exc}", RuntimeWarning, stacklevel=3)
        except Exception as exc:  # noqa: BLE001 - a broken plug-in must not take the layered planner down
            warnings.warn(f"planners of {mod} unavailable: {exc}", RuntimeWarning, stacklevel=3)


def planner_names() -> list[str]:
    """Every name ``plan()`` accepts: registered planners and aliases."""
    _load_plugins()
    return sorted(set(PLANNERS) | set(ALIASES))


def resolve(algorithm: str) -> tuple[str, Solver]:
    _load_plugins()
    name = ALIASES.get(algorithm, algorithm)
    if name not in PLANNERS:
        raise PlanningError(f"unknown algorithm {algorithm!r}; choose one of {', '.join(planner_names())}")
    return name, PLANNERS[name]


def plan(world: World, start: Sequence[float], goal: Sequence[float], algorithm: str = "auto",
         cost: EnergyCost | None = None, clearance: float = DEFAULT_CLEARANCE_M,
         drone_radius: float = DEFAULT_DRONE_RADIUS_M, budget: Budget | None = None,
         **options: Any) -> PlanResult:
    """Plan a collision-free path from ``start`` to ``goal`` (ENU metres) in ``world``.

    ``clearance`` and ``drone_radius`` (metres) inflate every prism; ``cost`` defaults to
    ``EnergyCost()``; ``options`` go to the planner (see :mod:`planner.layered`). Raises
    :class:`PlanningError` (start or goal out of bounds, inside an obstacle or a no-fly zone, unknown
    algorithm) or :class:`NoPathError` (no path, or the budget ran out).
    """
    _, solver = resolve(algorithm)
    # one inflated world, checker and roadmap per world and margins, shared by every call on that world
    ctx = _context(world, clearance, drone_radius, options)
    problem = PlanningProblem.create(world, start, goal, cost, clearance, drone_radius,
                                     checker=None if ctx is None else ctx.checker, **options)
    prove_no_path(problem, ctx)   # a proven "no path" is never handed to a planner that would search
    result = solver(problem, budget or Budget())
    if not problem.checker.path_free(result.path):  # a last guard: no planner bug reaches a vehicle
        raise PlanningError(f"{result.algorithm} returned a path that is not collision-free from {tuple(start)} "
                            f"to {tuple(goal)}; refusing it (please report this as a planner bug)")
    if result.algorithm != algorithm and algorithm in ALIASES:
        result.stats.setdefault("requested", algorithm)
    return result



def _context(world: World, clearance: float, drone_radius: float, options: dict):
    """The shared context, or None when the margins are invalid (``PlanningProblem.create`` says why)."""
    ok = all(isinstance(v, int | float) and math.isfinite(v) and v >= 0 for v in (clearance, drone_radius))
    if not ok or not isinstance(world, World):
        return None
    return options_context(world, float(clearance), float(drone_radius), options)
