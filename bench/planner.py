"""Benchmark of the roadmap planner (``auto``) against the visibility-graph reference and OMPL.

Per case: the roadmap's build time and size (built fresh, in memory), then the case's query on it (our
time is the query's, after the build), its gap and OMPL's time to our cost. Then station-to-station
queries (median of many, seeded random free stations at a cruise altitude) on Helsinki and a thesis
world, an in-flight re-plan under a new no-fly zone, the walled goal's time to exit 3, and the roadmap of
10,000 boxes (build time and megabytes).

    .venv/bin/python bench/planner.py            # default: 3 thesis counts, 5 heights, dense, maze,
                                                 #   Helsinki; 3 s OMPL budgets (a few minutes)
    .venv/bin/python bench/planner.py --quick    # 4 cases, 1 s OMPL budgets (about a minute)
    .venv/bin/python bench/planner.py --full     # every thesis count, Table 7 sizes, 3 seeds, 30 s OMPL
    .venv/bin/python bench/planner.py --hidden   # issue 25's worlds, no margins: per world our time and
                                                 #   gap against OMPL's best median time to that gap

For each case, in one process: our time, peak memory (resident, above the level at the call), nodes
expanded and cost gap to the reference (planner.reference); then OMPL's RRT*, InformedRRT* and BIT* on
the same inflated obstacles with an exact motion validator (a class that calls our CollisionChecker, not
a discrete one), as the time to reach our cost (a cost threshold on OMPL's path-length objective),
or ">budget" when they do not within the budget, which is at least 3x our time on that case. All
planners minimise path length here (OMPL's objective;
the thesis' figures are lengths). Prints a table and ends with one JSON line.

``--hidden``: the worlds of issue 25 (thesis boxes at 1,000 and 2,000 in 1,500 m and 10,000 in 5,500 m,
five heights, the dense floor, the maze, the walled goal), seeded by ``--seed`` (default 1: not the
seed the tests and the other modes use), at zero clearance and drone radius as ``skyrelay plan
--clearance 0 --drone-radius 0`` was measured there, the roadmap built before the query (as when it is
cached: the query's plane added by a first query, the second timed). Per world: our query time and gap
to the reference, and for each of RRT*, InformedRRT* and BIT* the median over ``--ompl-runs`` seeded
runs (default 3) of its time to reach our cost (a run that does not counts as infinite), the best of
the three medians and our time over it. Without OMPL installed the OMPL columns say so and no ratio is
given.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner import LENGTH_ONLY, PlanningProblem, World, plan  # noqa: E402
from planner.environments import TABLE7, THESIS_COUNTS, dense_city, maze, thesis_boxes  # noqa: E402
from planner.problem import PeakMemory  # noqa: E402
from planner.reference import reference_path  # noqa: E402
from planner.roadmap import context  # noqa: E402

RADIUS_M, CLEARANCE_M = 0.5, 0.5
HELSINKI = ROOT / "data" / "helsinki.json"

try:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    OMPL = True
except Exception:  # noqa: BLE001 - the columns stay empty and the JSON says why
    OMPL = False


def cases(mode: str):
    from planner.environments import Environment

    if mode == "quick":
        yield "thesis", thesis_boxes(1000, seed=0)
        yield "dense", dense_city(seed=0)
        if HELSINKI.exists():
            w = World.load(HELSINKI)
            yield "helsinki", Environment("helsinki-west-east", w, (-540.0, 0.0, 15.0), (540.0, 100.0, 15.0))
        return
    seeds = (0, 1, 2) if mode == "full" else (0,)
    counts = THESIS_COUNTS if mode == "full" else (1000,)
    for s in seeds:
        for n in counts:
            yield "thesis", thesis_boxes(n, seed=s)
        for n in ((100, 550, 1000) if mode == "full" else (1000,)):
            yield "thesis-5h", thesis_boxes(n, seed=s, five_heights=True)
        if mode == "full":
            for n, size in TABLE7:
                yield "table7", thesis_boxes(n, size=size, seed=s)
        yield "dense", dense_city(seed=s)
        yield "maze", maze(seed=s)
    if HELSINKI.exists():
        w = World.load(HELSINKI)
        yield "helsinki", Environment("helsinki-diagonal", w, (-500.0, -800.0, 10.0), (500.0, 800.0, 10.0))
        yield "helsinki", Environment("helsinki-west-east", w, (-540.0, 0.0, 15.0), (540.0, 100.0, 15.0))


class ExactMotionValidator(ob.MotionValidator if OMPL else object):
    """OMPL motion validator asking our exact CollisionChecker (no sampling along the motion)."""

    def __init__(self, si, checker):
        super().__init__(si)
        self.checker = checker

    def checkMotion(self, s1, s2, *rest):  # noqa: N802 - OMPL's name
        return self.checker.segment_free((s1[0], s1[1], s1[2]), (s2[0], s2[1], s2[2]))


def ompl_setup(name: str, problem: PlanningProblem, target: float):
    """OMPL planner ``name`` on the problem's inflated obstacles with the exact motion validator, its
    problem definition and its path-length objective with cost threshold ``target`` (metres)."""
    checker = problem.checker
    b = problem.world.bounds
    space = ob.RealVectorStateSpace(3)
    rb = ob.RealVectorBounds(3)
    for i, (lo, hi) in enumerate(((b.xmin, b.xmax), (b.ymin, b.ymax), (b.zmin, b.zmax))):
        rb.setLow(i, lo)
        rb.setHigh(i, hi)
    space.setBounds(rb)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: checker.point_free((s[0], s[1], s[2])))
    mv = ExactMotionValidator(si, checker)
    si.setMotionValidator(mv)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    st, gl = space.allocState(), space.allocState()
    for i in range(3):
        st[i], gl[i] = float(problem.start[i]), float(problem.goal[i])
    pdef.setStartAndGoalStates(st, gl)
    obj = ob.PathLengthOptimizationObjective(si)
    obj.setCostThreshold(ob.Cost(target))
    pdef.setOptimizationObjective(obj)
    planner = {"RRT*": og.RRTstar, "InformedRRT*": og.InformedRRTstar, "BIT*": og.BITstar}[name](si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    # the space information and the validator are kept alive with the planner (nanobind)
    return planner, pdef, obj, (si, mv)


def ompl_cost(pdef) -> float | None:
    """Length (metres) of the problem definition's exact solution, None without one."""
    if not pdef.hasExactSolution():
        return None
    path = pdef.getSolutionPath()
    pts = np.array([[path.getState(i)[k] for k in range(3)] for i in range(path.getStateCount())])
    return float(LENGTH_ONLY.cost(pts))


def run_ompl(name: str, problem: PlanningProblem, target: float, budget_s: float) -> dict:
    checker = problem.checker
    planner, pdef, _, keep = ompl_setup(name, problem, target)
    checker.reset_stats()
    with PeakMemory() as mem:
        t0 = time.perf_counter()
        planner.solve(budget_s)
        dt = time.perf_counter() - t0
    cost = ompl_cost(pdef)
    reached = cost is not None and cost <= target * (1 + 1e-9)
    return {"planner": name, "time_s": dt, "cost": cost, "reached": reached,
            "time_to_gap_s": dt if reached else None, "peak_mem_mb": mem.peak_mb,
            "motion_checks": checker.stats.segment_queries}


def run_ompl_levels(name: str, problem: PlanningProblem, targets: list[float], budget_s: float,
                    seed: int) -> dict:
    """One seeded OMPL run that meets the cost ``targets`` (metres) loosest first, continuing its tree
    after each (``solve`` again with the next threshold): the time each was reached (None: not within
    ``budget_s`` in all) and the final cost."""
    ou.RNG.setSeed(seed)
    targets = sorted(targets, reverse=True)
    planner, pdef, obj, keep = ompl_setup(name, problem, targets[0])
    used, times, cost = 0.0, [], None
    for target in targets:
        obj.setCostThreshold(ob.Cost(target))
        left = budget_s - used
        if left > 0:
            t0 = time.perf_counter()
            planner.solve(left)
            used += time.perf_counter() - t0
        cost = ompl_cost(pdef)
        reached = cost is not None and cost <= target * (1 + 1e-9)
        times.append(used if reached else None)
        if not reached:
            times += [None] * (len(targets) - len(times))
            break
    return {"targets": targets, "times_s": times, "cost": cost}


def build_roadmap(world, clearance_m: float = CLEARANCE_M, radius_m: float = RADIUS_M) -> dict:
    """Build the roadmap of ``world`` from scratch (in memory) and time it (margins in metres)."""
    ctx = context(world, clearance_m, radius_m, disk=False)
    t0 = time.perf_counter()
    rm = ctx.roadmap
    return {"build_s": time.perf_counter() - t0, "roadmap_mb": rm.nbytes / 1e6, "vertices": rm.n_vertices,
            "edges": rm.n_edges}


def one_case(family: str, env, args) -> dict:
    kw = dict(cost=LENGTH_ONLY, clearance=CLEARANCE_M, drone_radius=RADIUS_M, roadmap_cache=False)
    row = {"family": family, "case": env.name, "obstacles": len(env.world.obstacles)}
    row.update(build_roadmap(env.world))
    try:
        r = plan(env.world, env.start, env.goal, **kw)
    except Exception as exc:  # noqa: BLE001 - a failure is a figure of the benchmark
        row.update(ok=False, error=str(exc))
        return row
    row.update(ok=True, time_s=r.stats["time_s"], peak_mem_mb=r.stats["peak_mem_mb"], expanded=r.stats["expanded"],
               cost=r.cost, length=r.length, turns=r.turns, collision_queries=r.stats["collision_queries"],
               algorithm=r.algorithm, first_s=r.stats.get("first_s"), first_cost=r.stats.get("first_cost"))
    if args.check_determinism:
        r2 = plan(env.world, env.start, env.goal, **kw)
        row["deterministic"] = bool(np.array_equal(r.path, r2.path))
    problem = PlanningProblem.create(env.world, env.start, env.goal, LENGTH_ONLY, CLEARANCE_M, RADIUS_M)
    if not args.no_reference and row["obstacles"] <= args.reference_max_obstacles:
        try:
            ref = reference_path(problem, upper_bound=r.cost, time_limit_s=args.reference_limit)
            row.update(ref_cost=ref.cost, ref_time_s=ref.stats["time_s"], gap_pct=100 * (r.cost / ref.cost - 1))
            if row.get("first_cost") is not None:
                row["first_gap_pct"] = 100 * (row["first_cost"] / ref.cost - 1)
        except Exception as exc:  # noqa: BLE001
            row["ref_error"] = str(exc)
    row["ompl"] = []
    if OMPL and not args.no_ompl:
        # OMPL gets at least 3x our time: "not reached" then means it is more than 3x slower
        budget = min(max(args.ompl_budget, 3.0 * row["time_s"]), args.ompl_max_budget)
        row["ompl_budget_s"] = budget
        for name in ("RRT*", "InformedRRT*", "BIT*"):
            row["ompl"].append(run_ompl(name, problem, r.cost, budget))
    return row


def stations(world, n: int, z: float, seed: int) -> list[tuple[float, float, float]]:
    """``n`` seeded random free points at height ``z`` (metres), at least 50 m from each other."""
    ctx = context(world, CLEARANCE_M, RADIUS_M, disk=False)
    rng = np.random.default_rng(seed)
    b = world.bounds
    out: list[tuple[float, float, float]] = []
    for _ in range(200 * n):
        p = (float(rng.uniform(b.xmin + 5, b.xmax - 5)), float(rng.uniform(b.ymin + 5, b.ymax - 5)), z)
        if ctx.checker.point_free(p) and all(np.hypot(p[0] - q[0], p[1] - q[1]) > 50 for q in out):
            out.append(p)
        if len(out) == n:
            break
    return out


def station_queries(name: str, world, z: float, n_stations: int, n_queries: int) -> dict:
    """Median time of station-to-station queries after the build (roadmap warm, query plane added)."""
    kw = dict(cost=LENGTH_ONLY, clearance=CLEARANCE_M, drone_radius=RADIUS_M, roadmap_cache=False)
    st = stations(world, n_stations, z, seed=1)
    rng = np.random.default_rng(2)
    pairs = [tuple(rng.choice(len(st), 2, replace=False)) for _ in range(n_queries)]
    plan(world, st[pairs[0][0]], st[pairs[0][1]], **kw)          # adds the cruise plane, once
    times, firsts, ok = [], [], 0
    for a, b in pairs:
        try:
            r = plan(world, st[a], st[b], **kw)
        except Exception:  # noqa: BLE001 - a failed query is counted, not fatal
            continue
        ok += 1
        times.append(r.stats["time_s"])
        firsts.append(r.stats.get("first_s") or r.stats["time_s"])
    d = {"world": name, "altitude_m": z, "queries": len(pairs), "ok": ok,
         "median_query_s": statistics.median(times) if times else None,
         "median_first_s": statistics.median(firsts) if firsts else None,
         "p90_query_s": float(np.percentile(times, 90)) if times else None}
    print(f"stations {name:<14} z={z:g} m  {ok}/{len(pairs)} ok  median query {fmt(d['median_query_s'], '.3f')} s"
          f"  (first path {fmt(d['median_first_s'], '.3f')} s, p90 {fmt(d['p90_query_s'], '.3f')} s)", flush=True)
    return d


def replan_under_new_zone(world) -> dict:
    """The dispatcher's in-flight re-plan: the world plus one no-fly zone across the first leg's path."""
    from dataclasses import replace

    from planner.world import Prism

    kw = dict(cost=LENGTH_ONLY, clearance=CLEARANCE_M, drone_radius=RADIUS_M, roadmap_cache=False)
    a, b = (-540.0, 0.0, 15.0), (540.0, 100.0, 15.0)
    r0 = plan(world, a, b, **kw)
    # the zone sits on the straight line half-way; the vehicle is at the first bend of its path
    mid = (np.asarray(a) + np.asarray(b)) / 2
    here = tuple(r0.path[1]) if len(r0.path) > 2 else a
    zone = Prism.polygon([(mid[0] - 40, mid[1] - 40), (mid[0] + 40, mid[1] - 40), (mid[0] + 40, mid[1] + 40),
                          (mid[0] - 40, mid[1] + 40)], 0, 1000, id="new-nfz")
    w2 = replace(world, no_fly=world.no_fly + (zone,))
    t0 = time.perf_counter()
    r = plan(w2, here, b, **kw)
    dt = time.perf_counter() - t0
    d = {"replan_s": dt, "replan_roadmap_build_s": r.stats.get("roadmap", {}).get("build_s")}
    print(f"re-plan under a new no-fly zone (Helsinki): {dt:.3f} s, of which roadmap rebuild "
          f"{fmt(d['replan_roadmap_build_s'], '.3f')} s", flush=True)
    return d


def walled_goal() -> dict:
    from dataclasses import replace

    from planner.world import Prism

    env = thesis_boxes(1000, seed=0)
    walls = [Prism.box(1180, 1180, 0, 1220, 1182, 100, id="wS"), Prism.box(1180, 1218, 0, 1220, 1220, 100, id="wN"),
             Prism.box(1180, 1182, 0, 1182, 1218, 100, id="wW"), Prism.box(1218, 1182, 0, 1220, 1218, 100, id="wE")]
    obs = tuple(o for o in env.world.obstacles if not (1160 < o.bbox[0] < 1240 and 1160 < o.bbox[1] < 1240))
    w = replace(env.world, obstacles=obs + tuple(walls))
    t0 = time.perf_counter()
    try:
        plan(w, env.start, (1200.0, 1200.0, 10.0), clearance=0.0, drone_radius=0.0)
        code, msg = 0, "a path"
    except Exception as exc:  # noqa: BLE001
        code, msg = getattr(exc, "exit_code", 1), str(exc)
    dt = time.perf_counter() - t0
    print(f"walled goal in thesis-1000 (zero clearance): exit {code} in {dt:.3f} s: {msg[:90]}", flush=True)
    return {"walled_exit": code, "walled_s": dt}


def big_roadmap(n: int, size: float) -> dict:
    env = thesis_boxes(n, size=size, seed=0)
    with PeakMemory() as mem:
        d = build_roadmap(env.world)
    d["build_peak_mb"] = mem.peak_mb
    print(f"roadmap of {n} boxes ({size:g} m): {d['build_s']:.2f} s, {d['roadmap_mb']:.1f} MB of arrays "
          f"({d['vertices']} vertices, {d['edges']} edges), peak {fmt(mem.peak_mb, '.0f')} MB", flush=True)
    return d


def warm_up() -> None:
    """Load (or compile) the numba search once, so no case's query time holds it."""
    env = thesis_boxes(30, size=200.0, seed=0)
    plan(env.world, env.start, env.goal, cost=LENGTH_ONLY, roadmap_cache=False)


def extras(mode: str) -> dict:
    out: dict = {"stations": []}
    print()
    if HELSINKI.exists():
        w = World.load(HELSINKI)
        out["stations"].append(station_queries("helsinki", w, 15.0, 20, 20 if mode == "quick" else 40))
        out.update(replan_under_new_zone(w))
    env = thesis_boxes(1000, seed=0)
    out["stations"].append(station_queries(env.name, env.world, 10.0, 12, 4 if mode == "quick" else 6))
    out.update(walled_goal())
    out["roadmap_2000"] = big_roadmap(2000, 1500.0)
    if mode != "quick":
        out["roadmap_10000"] = big_roadmap(10000, 5500.0)
    return out


HIDDEN_MARGIN_M = 0.0
#: issue 25's gap target (per cent over the reference): OMPL's time to it is the second comparison
TARGET_GAP_PCT = 0.2
OMPL_NAMES = ("RRT*", "InformedRRT*", "BIT*")


def hidden_cases(seed: int):
    """Issue 25's world families (see the module docstring), seeded."""
    yield "thesis-1000", thesis_boxes(1000, seed=seed)
    yield "thesis-2000", thesis_boxes(2000, size=1500.0, seed=seed)
    yield "thesis-10000", thesis_boxes(10000, size=5500.0, seed=seed)
    yield "thesis-5h", thesis_boxes(1000, seed=seed, five_heights=True)
    yield "dense", dense_city(seed=seed)
    yield "maze", maze(seed=seed)


def ompl_to_gap(problem: PlanningProblem, levels: dict[str, float], budget_s: float, runs: int) -> dict:
    """Per OMPL planner and cost level (name -> metres), the median over ``runs`` seeded runs of the time
    to reach it (infinite where a run does not within ``budget_s``); per level the best median and its
    planner; and each planner's best final cost."""
    out: dict = {"budget_s": budget_s, "runs": runs, "levels": levels, "planners": {}, "best": {}}
    names = sorted(levels, key=levels.get, reverse=True)
    for name in OMPL_NAMES:
        rs = [run_ompl_levels(name, problem, [levels[k] for k in names], budget_s, seed=1000 + i)
              for i in range(runs)]
        d: dict = {"best_cost": min((r["cost"] for r in rs if r["cost"] is not None), default=None)}
        for j, level in enumerate(names):
            ts = [r["times_s"][j] if r["times_s"][j] is not None else float("inf") for r in rs]
            med = statistics.median(ts)
            d[level] = None if med == float("inf") else med
        out["planners"][name] = d
    for level in names:
        meds = {n: out["planners"][n][level] for n in OMPL_NAMES if out["planners"][n][level] is not None}
        best = min(meds, key=meds.get) if meds else None
        out["best"][level] = {"planner": best, "median_s": meds.get(best)}
    return out


def hidden_world(family: str, env, args) -> dict:
    """One world of ``--hidden``: build, query, reference gap, OMPL's best median time to our cost."""
    m = HIDDEN_MARGIN_M
    kw = dict(cost=LENGTH_ONLY, clearance=m, drone_radius=m, roadmap_cache=False)
    row = {"family": family, "case": env.name, "obstacles": len(env.world.obstacles)}
    row.update(build_roadmap(env.world, m, m))
    try:
        # the first query adds the plane of its height to the roadmap (a cached roadmap holds it from
        # the run that added it, as in the issue's second run); the second is the one timed
        r0 = plan(env.world, env.start, env.goal, **kw)
        r = plan(env.world, env.start, env.goal, **kw)
    except Exception as exc:  # noqa: BLE001 - a failure is a figure of the benchmark
        row.update(ok=False, error=str(exc))
        return row
    row.update(ok=True, first_query_s=r0.stats["time_s"], time_s=r.stats["time_s"], cost=r.cost,
               first_s=r.stats.get("first_s"), first_cost=r.stats.get("first_cost"), turns=r.turns)
    problem = PlanningProblem.create(env.world, env.start, env.goal, LENGTH_ONLY, m, m)
    if not args.no_reference:
        try:
            ref = reference_path(problem, upper_bound=r.cost, time_limit_s=args.reference_limit)
            row.update(ref_cost=ref.cost, ref_time_s=ref.stats["time_s"], gap_pct=100 * (r.cost / ref.cost - 1))
        except Exception as exc:  # noqa: BLE001
            row["ref_error"] = str(exc)
    if OMPL and not args.no_ompl:
        budget = min(max(args.ompl_budget, 3.0 * row["time_s"]), args.ompl_max_budget)
        levels = {"ours": r.cost}
        if "ref_cost" in row and row["ref_cost"] * (1 + TARGET_GAP_PCT / 100) > r.cost:
            levels["target"] = row["ref_cost"] * (1 + TARGET_GAP_PCT / 100)
        row["ompl"] = ompl_to_gap(problem, levels, budget, args.ompl_runs)
        for level in levels:
            best = row["ompl"]["best"][level]["median_s"]
            # None: no planner's median reached it within the budget (ours is over budget / ours faster)
            row[f"ratio_{level}"] = row["time_s"] / best if best else None
        bc = [p["best_cost"] for p in row["ompl"]["planners"].values() if p["best_cost"] is not None]
        if bc and "ref_cost" in row:
            row["ompl_best_gap_pct"] = 100 * (min(bc) / row["ref_cost"] - 1)
    else:
        row["ompl"] = "not installed" if not OMPL else "not run (--no-ompl)"
    return row


def print_hidden(row: dict) -> None:
    if not row["ok"]:
        print(f"{row['case']:<22} {row['obstacles']:>6}  FAILED: {row['error']}", flush=True)
        return
    o = row["ompl"]
    head = (f"{row['case']:<20} {row['obstacles']:>6} {row['build_s']:>7.2f} {row['time_s']:>7.3f} "
            f"{fmt(row.get('gap_pct'), '.3f'):>7}")
    if not isinstance(o, dict):
        print(f"{head}  OMPL {o}", flush=True)
        return
    over = ">" + format(o["budget_s"], ".1f")
    cells = []
    for level in ("ours", "target"):
        if level not in o["levels"]:
            cells.append(f"{'(ours within)':>27}")
            continue
        b = o["best"][level]
        ratio = row[f"ratio_{level}"]
        cells.append(f"{fmt(b['median_s'], '.3f', over):>7} {b['planner'] or '-':>12} "
                     f"{fmt(ratio, '.2f', '<' + format(row['time_s'] / o['budget_s'], '.2f')):>6}")
    print(f"{head}  {cells[0]}  {cells[1]}  {fmt(row.get('ompl_best_gap_pct'), '.3f'):>7}", flush=True)


def run_hidden(args) -> int:
    print(f"planner benchmark (hidden-style worlds, seed {args.seed}, margins {HIDDEN_MARGIN_M:g} m); OMPL "
          f"{'available' if OMPL else 'NOT installed: OMPL columns empty'}; OMPL: best of RRT*, InformedRRT*, "
          f"BIT* of the median over {args.ompl_runs} seeded runs of the time to a cost (s, '>budget' if not); "
          f"ratio = ours / that ('<x': OMPL not within the budget); last: OMPL's best gap in the budget")
    print(f"{'':<20} {'':>6} {'':>7} {'':>7} {'':>7}  {'OMPL to our cost':<27}  "
          f"{'OMPL to ' + format(TARGET_GAP_PCT, 'g') + ' % gap':<27}  OMPL")
    print(f"{'case':<20} {'obst':>6} {'build_s':>7} {'query_s':>7} {'gap_%':>7}  {'best_s':>7} {'planner':>12} "
          f"{'ratio':>6}  {'best_s':>7} {'planner':>12} {'ratio':>6}  {'gap_%':>7}")
    warm_up()
    rows = []
    for family, env in hidden_cases(args.seed):
        if args.family and family not in args.family:
            continue
        row = hidden_world(family, env, args)
        rows.append(row)
        print_hidden(row)
    walled = walled_goal()
    walled["ompl"] = "cannot prove that no path exists"
    ratios = [r["ratio_ours"] for r in rows if r.get("ratio_ours") is not None]
    print(json.dumps({"bench": "planner", "mode": "hidden", "seed": args.seed, "ompl": OMPL,
                      "worlds": rows, "walled_goal": walled,
                      "max_gap_pct": max((r["gap_pct"] for r in rows if "gap_pct" in r), default=None),
                      "max_ratio": max(ratios) if ratios else None}))
    sys.stdout.flush()
    os._exit(0)  # as main(): skip nanobind's leak report of OMPL's Python subclasses


def fmt(v, spec=".2f", none="-"):
    return none if v is None else format(v, spec)


def print_row(row: dict) -> None:
    if not row["ok"]:
        print(f"{row['case']:<22} {row['obstacles']:>6}  FAILED: {row['error']}", flush=True)
        return
    om = {o["planner"]: o for o in row.get("ompl", [])}
    cells = []
    for name in ("RRT*", "InformedRRT*", "BIT*"):
        o = om.get(name)
        if o is None:
            cells.append(f"{'':>9}")
        else:
            gap = None if o["cost"] is None or "ref_cost" not in row else 100 * (o["cost"] / row["ref_cost"] - 1)
            t = fmt(o["time_to_gap_s"], ".2f", ">" + format(o["time_s"], ".0f"))
            cells.append(f"{t:>6}/{fmt(gap, '.1f'):>5}")
    print(f"{row['case']:<22} {row['obstacles']:>6} {row['build_s']:>7.2f} {row['roadmap_mb']:>6.1f} "
          f"{row['time_s']:>7.3f} {fmt(row.get('first_s'), '.3f'):>7} {row['cost']:>9.1f} "
          f"{fmt(row.get('ref_cost'), '.1f'):>9} {fmt(row.get('first_gap_pct'), '.2f'):>6} "
          f"{fmt(row.get('gap_pct'), '.3f'):>7}  " + "  ".join(cells), flush=True)


def summary(rows: list[dict]) -> dict:
    fams: dict[str, dict] = {}
    for fam in dict.fromkeys(r["family"] for r in rows):
        rs = [r for r in rows if r["family"] == fam]
        ok = [r for r in rs if r["ok"]]
        d = {"cases": len(rs), "success_pct": 100.0 * len(ok) / len(rs)}
        if ok:
            d["median_time_s"] = statistics.median(r["time_s"] for r in ok)
            gaps = [r["gap_pct"] for r in ok if "gap_pct" in r]
            d["max_gap_pct"] = max(gaps) if gaps else None
            best = None
            for name in ("RRT*", "InformedRRT*", "BIT*"):
                ts = [o["time_to_gap_s"] for r in ok for o in r.get("ompl", []) if o["planner"] == name]
                if ts:
                    # not reaching the gap counts as the whole budget (a lower bound of its time)
                    ts = [t if t is not None else float("inf") for t in ts]
                    med = statistics.median(ts)
                    d[f"ompl_{name}_median_time_to_gap_s"] = None if med == float("inf") else med
                    best = med if best is None else min(best, med)
            if best is not None:
                d["ompl_best_median_s"] = None if best == float("inf") else best
                d["time_ratio_ours_over_ompl_best"] = 0.0 if best == float("inf") else d["median_time_s"] / best
        fams[fam] = d
    return fams


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="4 cases, 1 s OMPL budgets")
    g.add_argument("--full", action="store_true", help="Table 7 sizes, 3 seeds, 30 s OMPL budgets")
    g.add_argument("--hidden", action="store_true", help="issue 25's worlds, no margins, OMPL medians per world")
    ap.add_argument("--seed", type=int, default=1, help="--hidden: the worlds' seed")
    ap.add_argument("--ompl-runs", type=int, default=3, help="--hidden: seeded OMPL runs per planner and world")
    ap.add_argument("--no-ompl", action="store_true")
    ap.add_argument("--no-reference", action="store_true")
    ap.add_argument("--ompl-budget", type=float, help="seconds per OMPL run, at least (and >= 3x ours)")
    ap.add_argument("--ompl-max-budget", type=float, help="seconds per OMPL run, at most (60; --hidden: 5)")
    ap.add_argument("--reference-limit", type=float, default=300.0)
    ap.add_argument("--reference-max-obstacles", type=int, default=1000)
    ap.add_argument("--family", action="append", help="only these families")
    args = ap.parse_args()
    mode = "quick" if args.quick else "full" if args.full else "hidden" if args.hidden else "default"
    if args.ompl_budget is None:
        args.ompl_budget = {"quick": 1.0, "default": 3.0, "full": 30.0, "hidden": 1.0}[mode]
    if args.ompl_max_budget is None:
        args.ompl_max_budget = 5.0 if mode == "hidden" else 60.0   # hidden: the issue's "never within 5 s"
    if mode == "hidden":
        return run_hidden(args)
    args.check_determinism = True
    print(f"planner benchmark ({mode}); OMPL {'available' if OMPL else 'NOT available: columns empty'}; "
          f"OMPL cell = time to reach our cost (s, '>budget' if not) / its final gap to the reference (%)")
    print(f"{'case':<22} {'obst':>6} {'build_s':>7} {'rm_MB':>6} {'query_s':>7} {'first_s':>7} {'cost':>9} "
          f"{'ref':>9} {'gap1_%':>6} {'gap_%':>7}  {'RRT*':>12}  {'InfRRT*':>12}  {'BIT*':>12}")
    rows = []
    warm_up()
    for family, env in cases(mode):
        if args.family and family not in args.family:
            continue
        row = one_case(family, env, args)
        rows.append(row)
        print_row(row)
    fams = summary(rows)
    extra = {} if args.family else extras(mode)
    print()
    for fam, d in fams.items():
        print(f"{fam:<10} success {d['success_pct']:.0f}%  median {fmt(d.get('median_time_s'))} s  "
              f"max gap {fmt(d.get('max_gap_pct'), '.3f')} %  OMPL best median to same cost "
              f"{fmt(d.get('ompl_best_median_s'), '.2f', 'not reached')}")
    determinism = all(r.get("deterministic", True) for r in rows if r["ok"])
    print(json.dumps({"bench": "planner", "mode": mode, "ompl": OMPL, "ompl_budget_s": args.ompl_budget,
                      "deterministic": determinism, "families": fams, "cases": rows, **extra}))
    sys.stdout.flush()
    os._exit(0)  # skip nanobind's leak report of OMPL's Python subclasses at interpreter exit


if __name__ == "__main__":
    sys.exit(main())
