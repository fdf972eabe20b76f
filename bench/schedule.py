"""Table 10 and Table 11 of the thesis reproduced on our generator, with a lower bound and gaps.

    .venv/bin/python bench/schedule.py            # quick (default): one instance per cell, ~2 min
    .venv/bin/python bench/schedule.py --full     # five instances per cell (seeds 0-4)
    .venv/bin/python bench/schedule.py --jobs 100 200 --k 1     # a part of the table

For 10, 50, 100, 200 jobs and k = 1, 5, 15 drones a station on the thesis layout (fleet.thesis_instance:
45 x 40, 37 cells of side 5, 66 stations, depot at the centre, speed 1, capacity 30 = the perimeter,
charge rate 1), FCFS, FJF, PSO, GA (thesis 7.2.2, Table 8 settings) and GA-LS (ours: energy-aware
decoder + local search, fleet.schedulers.memetic) are run; the figures are means over the instances:
makespan F, gap to the lower bound (fleet.schedulers.bound) in percent, the GA's idle drones (Table 11)
and run time. The thesis' Table 10 / 11 values are printed beside ours.

Modelling choices that move the numbers: a job's next leg starts only after the previous drone is back
home (``handoff="home"``, what the thesis' flat k = 15 values imply); drones charge whenever idle at home
(start full, never above capacity); the decoder's ties go to the cheapest option, then to the drone
that has been ready longest; searches stop early once they reach the lower bound. ``--no-idle-charging``
runs the other reading of getRequiredRechargeTime (charge only in the wait before a flight).
The last line is one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fleet import solve, thesis_instance  # noqa: E402

ALGS = ("fcfs", "fjf", "pso", "ga", "ga-ls")
THESIS_T10 = {  # jobs -> algorithm -> (k=1, k=5, k=15), Table 10 (FCFS 200/k15 printed as 15.41, a typo)
    10: {"fcfs": (76.88, 48.86, 48.58), "fjf": (63.61, 48.58, 48.58), "pso": (58.29, 48.58, 48.58),
         "ga": (56.60, 48.58, 48.58)},
    50: {"fcfs": (303.85, 89.16, 58.75), "fjf": (281.22, 61.40, 54.77), "pso": (208.96, 65.48, 54.77),
         "ga": (179.64, 56.51, 54.77)},
    100: {"fcfs": (579.98, 149.63, 73.02), "fjf": (570.43, 114.79, 55.37), "pso": (398.89, 101.86, 57.17),
          "ga": (352.30, 82.28, 55.23)},
    200: {"fcfs": (1154.59, 274.11, 15.41), "fjf": (1151.33, 240.82, 83.19), "pso": (808.10, 177.86, 82.20),
          "ga": (734.09, 150.03, 68.62)},
}
THESIS_T11 = {10: (60.84, 90.97, 97.02), 50: (20.95, 60.49, 84.31), 100: (7.86, 44.40, 70.14),
              200: (1.50, 31.08, 55.79)}
KS = (1, 5, 15)


def run_cell(jobs: int, k: int, seeds: list[int], idle_charging: bool = True) -> dict:
    out: dict = {"jobs": jobs, "k": k, "seeds": seeds}
    per = {a: {"makespan": [], "time_s": [], "cpu_s": [], "idle": [], "gap": []} for a in ALGS}
    bounds = []
    for seed in seeds:
        inst = thesis_instance(jobs, k, seed, charge_while_idle=idle_charging)
        inst.table()
        for alg in ALGS:
            t0, c0 = time.perf_counter(), time.process_time()
            s = solve(inst, alg, seed=seed)
            dt = time.perf_counter() - t0
            per[alg]["makespan"].append(s.makespan)
            per[alg]["time_s"].append(dt)
            per[alg]["cpu_s"].append(time.process_time() - c0)
            per[alg]["idle"].append(s.idle_drones_pct)
            per[alg]["gap"].append(100.0 * (s.makespan / s.lower_bound - 1.0))
        bounds.append(s.lower_bound)
    out["lower_bound"] = statistics.fmean(bounds)
    for alg in ALGS:
        out[alg] = {key: statistics.fmean(v) for key, v in per[alg].items()}
        out[alg]["time_max_s"] = max(per[alg]["time_s"])
        out[alg]["cpu_max_s"] = max(per[alg]["cpu_s"])
    return out


def fmt_row(cell: dict) -> str:
    j, k = cell["jobs"], cell["k"]
    ki = KS.index(k) if k in KS else None
    parts = [f"{j:>4} {k:>3} {cell['lower_bound']:8.2f}"]
    for alg in ALGS:
        a = cell[alg]
        parts.append(f"{a['makespan']:8.2f} {a['gap']:5.1f}%")
    thesis = THESIS_T10.get(j, {})
    parts.append(" | " + " ".join(f"{thesis[a][ki]:8.2f}" if thesis and ki is not None else "       -"
                                  for a in ("fcfs", "fjf", "pso", "ga")))
    return " ".join(parts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--full", action="store_true", help="five instances per cell (seeds 0-4)")
    ap.add_argument("--quick", action="store_true", help="one instance per cell (the default)")
    ap.add_argument("--seeds", type=int, nargs="+", help="instance seeds (overrides --quick/--full)")
    ap.add_argument("--jobs", type=int, nargs="+", default=[10, 50, 100, 200])
    ap.add_argument("--k", type=int, nargs="+", default=list(KS))
    ap.add_argument("--no-idle-charging", action="store_true",
                    help="drones charge only in the wait before a flight that needs it")
    args = ap.parse_args(argv)
    seeds = args.seeds or ([0, 1, 2, 3, 4] if args.full else [0])
    t_start = time.perf_counter()
    charging = "only before a flight that needs it" if args.no_idle_charging else "while idle"
    print(f"Thesis layout, instances seeded {seeds}; handoff after the drone is back home; drones charge "
          f"{charging}. Mean makespan (s) and gap to the lower bound; thesis Table 10 on the right.")
    head = f"{'jobs':>4} {'k':>3} {'bound':>8} " + " ".join(f"{a.upper():>15}" for a in ALGS)
    print(head + " | " + " ".join(f"{'T10 ' + a.upper():>8}" for a in ("fcfs", "fjf", "pso", "ga")))
    cells = []
    for jobs in args.jobs:
        for k in args.k:
            cell = run_cell(jobs, k, seeds, not args.no_idle_charging)
            cells.append(cell)
            print(fmt_row(cell), flush=True)
    print("\nTable 11 (idle drones %, GA) and run times (s of CPU, mean / max; wall time in the JSON):")
    print(f"{'jobs':>4} {'k':>3} {'GA idle':>8} {'T11':>6} {'GA-LS idle':>10} " +
          " ".join(f"{a.upper() + ' s':>11}" for a in ALGS))
    for c in cells:
        t11 = THESIS_T11.get(c["jobs"])
        ki = KS.index(c["k"]) if c["k"] in KS else None
        t11s = f"{t11[ki]:6.2f}" if t11 and ki is not None else "     -"
        print(f"{c['jobs']:>4} {c['k']:>3} {c['ga']['idle']:8.2f} {t11s} {c['ga-ls']['idle']:10.2f} " +
              " ".join(f"{c[a]['cpu_s']:5.2f}/{c[a]['cpu_max_s']:5.2f}" for a in ALGS))
    print("\nTargets:")
    for c in cells:
        ga, fcfs, fjf, ls = c["ga"], c["fcfs"], c["fjf"], c["ga-ls"]
        notes = []
        if c["jobs"] == 10 or (c["k"] == 15 and c["jobs"] <= 100):
            at = "yes" if ga["gap"] < 1e-6 else f"no ({ga['gap']:.2f}%)"
            notes.append(f"GA at bound: {at}")
        if c["k"] == 1:
            notes.append(f"GA vs FCFS: {100 * (1 - ga['makespan'] / fcfs['makespan']):.1f}% shorter, FCFS "
                         f"{100 * (fcfs['makespan'] / ga['makespan'] - 1):.1f}% longer (thesis: 42)")
        notes.append(f"GA <= FJF: {'yes' if ga['makespan'] <= fjf['makespan'] + 1e-9 else 'NO'}")
        if c["k"] == 1 and c["jobs"] >= 100:
            notes.append(f"GA-LS vs GA {100 * (1 - ls['makespan'] / ga['makespan']):.1f}% shorter (>= 5 where "
                         f"GA gap >= 20 %: GA gap {ga['gap']:.1f}%)")
        if c["k"] == 15 and c["jobs"] == 200:
            notes.append(f"GA time {ga['time_s']:.2f} s mean, {ga['time_max_s']:.2f} s max wall; "
                         f"{ga['cpu_s']:.2f} s mean, {ga['cpu_max_s']:.2f} s max CPU (< 10)")
        print(f"  {c['jobs']:>3} jobs k={c['k']:>2}: " + "; ".join(notes))
    # the decoder's speed without the early stop: the GA's whole budget (600 x 150) at 200 jobs, k = 15
    inst = thesis_instance(200, 15, 0)
    inst.table()
    t0, c0 = time.perf_counter(), time.process_time()
    s = solve(inst, "ga", seed=0, stop_at=0.0)
    full_budget = {"time_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
                   "generations": s.stats["generations"],
                   "decodes": s.stats["decodes"], "operations": inst.table().n_ops, "makespan": s.makespan}
    print(f"\nGA, 200 jobs, k = 15, whole budget (no early stop): {full_budget['cpu_s']:.2f} s CPU "
          f"({full_budget['time_s']:.2f} s wall) for {full_budget['decodes']} decodes of "
          f"{full_budget['operations']} operations ({1e6 * full_budget['cpu_s'] / full_budget['decodes']:.1f} us "
          f"CPU a decode), makespan {s.makespan:.2f}")
    total = time.perf_counter() - t_start
    print(f"total {total:.1f} s")
    print(json.dumps({"bench": "schedule", "seeds": seeds, "charge_while_idle": not args.no_idle_charging,
                      "cells": cells, "ga_full_budget_200_k15": full_budget,
                      "total_s": total}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
