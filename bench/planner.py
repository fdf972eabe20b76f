"""Benchmark of the layered-graph planner against the visibility-graph reference and OMPL.

    .venv/bin/python bench/planner.py            # default: 3 thesis counts, 5 heights, dense, maze,
                                                 #   Helsinki; 3 s OMPL budgets (a few minutes)
    .venv/bin/python bench/planner.py --quick    # 4 cases, 1 s OMPL budgets (about a minute)
    .venv/bin/python bench/planner.py --full     # every thesis count, Table 7 sizes, 3 seeds, 30 s OMPL

For each case, in one process: our time, peak memory (resident, above the level at the call), nodes
expanded and cost gap to the reference (planner.reference); then OMPL's RRT*, InformedRRT* and BIT* on
the same inflated obstacles with an exact motion validator (a class that calls our CollisionChecker, not
a discrete one), as the time to reach our cost (a cost threshold on OMPL's path-length objective),
or ">budget" when they do not within the budget, which is at least 3x our time on that case. All
planners minimise path length here (OMPL's objective;
the thesis' figures are lengths). Prints a table and ends with one JSON line.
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
        yield "thesis", thesis_boxes(100, seed=0)
        yield "thesis", thesis_boxes(1000, seed=0)
        yield "dense", dense_city(seed=0)
        if HELSINKI.exists():
            w = World.load(HELSINKI)
            yield "helsinki", Environment("helsinki-west-east", w, (-540.0, 0.0, 15.0), (540.0, 100.0, 15.0))
        return
    seeds = (0, 1, 2) if mode == "full" else (0,)
    counts = THESIS_COUNTS if mode == "full" else (100, 550, 1000)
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


def run_ompl(name: str, problem: PlanningProblem, target: float, budget_s: float) -> dict:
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
    checker.reset_stats()
    with PeakMemory() as mem:
        t0 = time.perf_counter()
        planner.solve(budget_s)
        dt = time.perf_counter() - t0
    cost = None
    if pdef.hasExactSolution():
        path = pdef.getSolutionPath()
        pts = np.array([[path.getState(i)[k] for k in range(3)] for i in range(path.getStateCount())])
        cost = float(LENGTH_ONLY.cost(pts))
    reached = cost is not None and cost <= target * (1 + 1e-9)
    return {"planner": name, "time_s": dt, "cost": cost, "reached": reached,
            "time_to_gap_s": dt if reached else None, "peak_mem_mb": mem.peak_mb,
            "motion_checks": checker.stats.segment_queries}


def one_case(family: str, env, args) -> dict:
    kw = dict(cost=LENGTH_ONLY, clearance=CLEARANCE_M, drone_radius=RADIUS_M)
    row = {"family": family, "case": env.name, "obstacles": len(env.world.obstacles)}
    try:
        r = plan(env.world, env.start, env.goal, **kw)
    except Exception as exc:  # noqa: BLE001 - a failure is a figure of the benchmark
        row.update(ok=False, error=str(exc))
        return row
    row.update(ok=True, time_s=r.stats["time_s"], peak_mem_mb=r.stats["peak_mem_mb"], expanded=r.stats["expanded"],
               cost=r.cost, length=r.length, turns=r.turns, collision_queries=r.stats["collision_queries"])
    if args.check_determinism:
        r2 = plan(env.world, env.start, env.goal, **kw)
        row["deterministic"] = bool(np.array_equal(r.path, r2.path))
    problem = PlanningProblem.create(env.world, env.start, env.goal, LENGTH_ONLY, CLEARANCE_M, RADIUS_M)
    if not args.no_reference and row["obstacles"] <= args.reference_max_obstacles:
        try:
            ref = reference_path(problem, upper_bound=r.cost, time_limit_s=args.reference_limit)
            row.update(ref_cost=ref.cost, ref_time_s=ref.stats["time_s"], gap_pct=100 * (r.cost / ref.cost - 1))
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
    print(f"{row['case']:<22} {row['obstacles']:>6} {row['time_s']:>7.2f} {fmt(row['peak_mem_mb'], '.1f'):>6} "
          f"{row['expanded']:>7} {row['cost']:>9.1f} {fmt(row.get('ref_cost'), '.1f'):>9} "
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
    ap.add_argument("--no-ompl", action="store_true")
    ap.add_argument("--no-reference", action="store_true")
    ap.add_argument("--ompl-budget", type=float, help="seconds per OMPL run, at least (and >= 3x ours)")
    ap.add_argument("--ompl-max-budget", type=float, default=60.0, help="seconds per OMPL run, at most")
    ap.add_argument("--reference-limit", type=float, default=300.0)
    ap.add_argument("--reference-max-obstacles", type=int, default=4000)
    ap.add_argument("--family", action="append", help="only these families")
    args = ap.parse_args()
    mode = "quick" if args.quick else "full" if args.full else "default"
    if args.ompl_budget is None:
        args.ompl_budget = {"quick": 1.0, "default": 3.0, "full": 30.0}[mode]
    args.check_determinism = True
    print(f"planner benchmark ({mode}); OMPL {'available' if OMPL else 'NOT available: columns empty'}; "
          f"OMPL cell = time to reach our cost (s, '>budget' if not) / its final gap to the reference (%)")
    print(f"{'case':<22} {'obst':>6} {'time_s':>7} {'mem_MB':>6} {'expand':>7} {'cost':>9} {'ref':>9} "
          f"{'gap_%':>7}  {'RRT*':>12}  {'InfRRT*':>12}  {'BIT*':>12}")
    rows = []
    for family, env in cases(mode):
        if args.family and family not in args.family:
            continue
        row = one_case(family, env, args)
        rows.append(row)
        print_row(row)
    fams = summary(rows)
    print()
    for fam, d in fams.items():
        print(f"{fam:<10} success {d['success_pct']:.0f}%  median {fmt(d.get('median_time_s'))} s  "
              f"max gap {fmt(d.get('max_gap_pct'), '.3f')} %  OMPL best median to same cost "
              f"{fmt(d.get('ompl_best_median_s'), '.2f', 'not reached')}")
    determinism = all(r.get("deterministic", True) for r in rows if r["ok"])
    print(json.dumps({"bench": "planner", "mode": mode, "ompl": OMPL, "ompl_budget_s": args.ompl_budget,
                      "deterministic": determinism, "families": fams, "cases": rows}))
    sys.stdout.flush()
    os._exit(0)  # skip nanobind's leak report of OMPL's Python subclasses at interpreter exit


if __name__ == "__main__":
    sys.exit(main())
