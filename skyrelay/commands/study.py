"""``skyrelay study SPEC --out DIR``: a fleet-sizing and layout study (see :mod:`skyrelay.study.spec`).

Plans the legs and schedules every grid point on Ray: ``ray.init()`` on this machine with all cores by
default, a cluster with ``--address`` (or ``RAY_ADDRESS``); ``--serial`` runs everything in this process
instead (same table). Writes ``DIR/results.csv`` and ``DIR/makespan.png``, ``DIR/on_time.png``,
``DIR/pareto.png``; progress bars on stderr. A study with a ``fly`` block also flies its first points in
the simulator (records under ``DIR/flights/``). Exit codes: 0 written, 2 bad study file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

SUMMARY = "fleet-sizing study over a grid of k, cell side, charging, parcels, ..."


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("study", help=SUMMARY,
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("spec", type=Path, help="study file, YAML or JSON (examples/study.yaml)")
    p.add_argument("--out", type=Path, default=Path("study-out"), metavar="DIR",
                   help="directory for results.csv and the plots (default study-out)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--address", metavar="ADDR", help="Ray cluster to run on (default: RAY_ADDRESS, else local)")
    where.add_argument("--serial", action="store_true", help="no Ray: plan and schedule in this process")
    p.add_argument("--cpus", type=int, metavar="N", help="CPUs of a local Ray (default: all cores)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_study)


def _study(args: argparse.Namespace) -> int:
    from skyrelay.study import load_spec, run_study, write_csv, write_plots

    spec = load_spec(args.spec)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.serial:
        rows = run_study(spec, None, show_progress=not args.quiet, fly_dir=args.out / "flights")
    else:
        from skyrelay.study.ray_executor import RayExecutor

        with RayExecutor(args.address, args.cpus) as ex:
            print(f"ray: {ex.workers} CPUs", file=sys.stderr)
            rows = run_study(spec, ex, show_progress=not args.quiet, fly_dir=args.out / "flights")
    write_csv(rows, args.out / "results.csv")
    plots = write_plots(rows, args.out)
    ok = sum(r["status"] == "ok" for r in rows)
    print(f"{args.out / 'results.csv'}: {len(rows)} points ({ok} scheduled); plots: "
          + (", ".join(p.name for p in plots) or "none"))
    return 0


__all__ = ["register"]
