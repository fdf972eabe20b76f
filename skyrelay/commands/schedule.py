"""``skyrelay schedule``: schedule every job of an instance (thesis chapter 7) and write schedule.json.

Exit codes: 0 scheduled, 2 bad input (instance file, a destination outside every cell, a leg longer
than a full charge, a station with no drones, a bad option). The summary goes to stdout (one line, or
one JSON object with ``--json``); ``--out`` writes the self-contained schedule.json (see
``fleet.schedule``), ``--gantt`` the Gantt chart and ``--map`` the map (PNG).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from skyrelay.argtypes import SEED, int_in

SUMMARY = "schedule the jobs of a delivery instance over the drone network"


def register(sub: argparse._SubParsersAction) -> None:
    from fleet import ALGORITHMS

    p = sub.add_parser("schedule", help=SUMMARY,
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("instance", type=Path, help="instance JSON (skyrelay fleet generate writes one)")
    p.add_argument("--algorithm", choices=ALGORITHMS, default="ga",
                   help="ga (default, thesis 7.2.2), pso, fjf, fcfs, or ga-ls (ours: GA with local search)")
    p.add_argument("--seed", type=SEED, default=0, help="random seed of the search (default 0)")
    p.add_argument("--generations", type=int_in(1, 10**6), metavar="N",
                   help="GA generations / PSO iterations (default 600)")
    p.add_argument("--population", type=int_in(2, 10**5), metavar="N",
                   help="GA chromosomes / PSO particles (default 150)")
    p.add_argument("--handoff", choices=("home", "dropped"),
                   help="when a job's next leg may start (default: the instance's, normally 'home')")
    p.add_argument("--out", type=Path, metavar="PATH", help="write schedule.json")
    p.add_argument("--gantt", type=Path, metavar="PNG", help="write the Gantt chart")
    p.add_argument("--map", type=Path, metavar="PNG", help="write the map of cells, stations and routes")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=_schedule)


def _schedule(args: argparse.Namespace) -> int:
    from fleet import Instance, solve

    inst = Instance.load(args.instance)
    if args.handoff:
        inst.handoff = args.handoff
    params = {}
    if args.generations is not None:
        params["iterations" if args.algorithm == "pso" else "generations"] = args.generations
    if args.population is not None:
        params["particles" if args.algorithm == "pso" else "population"] = args.population
    if args.algorithm in ("fcfs", "fjf"):
        params = {}
    s = solve(inst, args.algorithm, seed=args.seed, **params)
    if args.out:
        s.save(args.out)
    if args.gantt or args.map:
        from fleet.plots import gantt, route_map

        if args.gantt:
            gantt(s, args.gantt)
        if args.map:
            route_map(s, args.map, world=inst.load_world(args.instance.parent))
    gap = 100.0 * (s.makespan / s.lower_bound - 1.0) if s.lower_bound else 0.0
    summary = {"algorithm": s.algorithm, "seed": s.seed, "jobs": len(s.table.jobs),
               "operations": s.table.n_ops, "drones": s.table.n_drones, "makespan": s.makespan,
               "lower_bound": s.lower_bound, "gap_pct": gap, "idle_drones_pct": s.idle_drones_pct,
               "idle_time_pct": s.idle_time_pct, "time_s": s.stats.get("time_s")}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{s.algorithm}: {len(s.table.jobs)} jobs, {s.table.n_ops} operations, {s.table.n_drones} drones: "
              f"makespan {s.makespan:.2f} s (lower bound {s.lower_bound:.2f}, gap {gap:.1f} %), "
              f"idle drones {s.idle_drones_pct:.1f} %, {summary['time_s']:.2f} s"
              + (f" -> {args.out}" if args.out else ""))
    return 0
