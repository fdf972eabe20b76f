"""Benchmark of the dispatcher: what deconfliction costs, and how well the plan predicts the flight.

Runs the demo (``skyrelay.demo.run_demo``: Helsinki buildings, the simulator in a child process, no
injected failure) twice on the same instance and seed, with the airspace's 4D reservations on and off,
and prints for each: parcels delivered, flown makespan, planned makespan, flown/planned ratios (the
makespan, and the legs' summed durations), energy used/planned, losses of separation measured from the
vehicles' own tracks (10 m horizontal, 5 m vertical), closest approach, ground holds; then the cost of
deconfliction (flown makespan on / off - 1; the issue's target is at most 15 %, with 0 losses when on).
One JSON line last.

The issue's size is the default, ``--jobs 40 --k 3`` (126 drones at 42 stations sharing them); smaller
runs say the same at a lower cost. Each run is bounded by ``--deadline`` wall seconds (the dispatcher's
``deadline_wall_s``: what is not delivered by then counts as lost, and the figures say so); the wall
time of a run is set by how fast the simulator steps 126 vehicles, so the load average before and
after is printed with the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from skyrelay.demo import run_demo  # noqa: E402


def _figures(report: dict, wall_s: float) -> dict:
    legs = [leg for leg in report["legs"] if leg["planned_s"]]
    sep = report["separation"]
    mp, mf = report["makespan_planned_s"], report["makespan_flown_s"]
    ep, eu = report["energy_planned_j"], report["energy_used_j"]
    return {"delivered": report["delivered"], "lost": report["lost"], "parcels": len(report["parcels"]),
            "makespan_flown_s": mf, "makespan_planned_s": mp,
            "makespan_predicted_s": report.get("makespan_predicted_s"),
            "holds_planned_s": report.get("holds_planned_s"), "makespan_ratio": mf / mp if mp and mf else None,
            "legs_ratio": sum(x["flown_s"] for x in legs) / sum(x["planned_s"] for x in legs) if legs else None,
            "energy_ratio": eu / ep if ep else None,
            "losses": sep["losses"], "pairs": sep["pairs"], "min_3d_m": sep["min_3d_m"], "holds_s": report["holds_s"],
            "intents": report["intents"], "wall_s": wall_s}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=40)
    ap.add_argument("--k", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--speedup", type=float, default=16.0)
    ap.add_argument("--deadline", type=float, default=2400.0, help="wall seconds per run at most (default 2400)")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    out: dict = {"jobs": args.jobs, "k": args.k, "seed": args.seed, "speedup": args.speedup,
                 "load_before": os.getloadavg()}
    for on in (True, False):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.monotonic()
            report = run_demo(jobs=args.jobs, k=args.k, seed=args.seed, speedup=args.speedup, failures=False,
                              out=tmp, print_fn=lambda line: None, airspace=on, deadline_wall_s=args.deadline)
            f = _figures(report, time.monotonic() - t0)
        out["airspace_on" if on else "airspace_off"] = f
        print(f"airspace {'on ' if on else 'off'}: delivered {f['delivered']}/{f['parcels']}, makespan flown "
              f"{f['makespan_flown_s']:.0f} s / planned {f['makespan_planned_s']:.0f} s "
              f"(predicted before the run {f['makespan_predicted_s'] or 0:.0f} s) "
              f"({f['makespan_ratio']:.3f}), legs flown/planned {f['legs_ratio']:.3f}, energy used/planned "
              f"{f['energy_ratio']:.3f}, losses of separation {f['losses']} ({f['pairs']} pairs), closest "
              f"{f['min_3d_m']} m, holds {f['holds_s']:.0f} s, wall {f['wall_s']:.0f} s", flush=True)
    out["load_after"] = os.getloadavg()
    print(f"load average before {out['load_before'][0]:.1f}, after {out['load_after'][0]:.1f}")
    on, off = out["airspace_on"]["makespan_flown_s"], out["airspace_off"]["makespan_flown_s"]
    out["deconfliction_cost"] = on / off - 1 if on and off else None
    print(f"cost of deconfliction: flown makespan {out['deconfliction_cost']:+.1%} (target at most +15 %)")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
