"""``skyrelay dispatch``: fly a delivery instance on real or simulated MAVLink vehicles.

Inputs: ``--world`` (world JSON), ``--stations`` (an instance file from ``skyrelay fleet generate``, or its
``cells`` object alone), ``--jobs`` (an instance file, or a JSON list of ``{"id", "destination": [x, y]}``),
``--vehicles`` (a JSON list of ``{"id", "connect", "sysid", "station"}``: a pymavlink connection string,
the vehicle's system id, and the index of its home station; each station needs as many vehicles as it has
drones). The run is recorded in ``--db`` (a new file: an existing one is refused unless ``--force-new``);
``--resume DB`` continues a run after a crash (a finished run is reported and left alone). Progress is
one line per event; the report goes to ``--out``. Remote ID: ``--operator-id`` is the operator id sent
to every vehicle (OPEN_DRONE_ID_OPERATOR_ID), ``--no-remote-id`` flies vehicles whose Remote ID is not
healthy (by default their legs are refused, :mod:`fleet.remote_id`).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from skyrelay.argtypes import operator_id, utc_time

__all__ = ["register"]

SUMMARY = "fly a delivery instance on MAVLink vehicles (or resume a run)"


def register(subparsers) -> None:
    p = subparsers.add_parser("dispatch", help=SUMMARY,
                              description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument("--world", metavar="W", help="world JSON")
    p.add_argument("--stations", metavar="S", help="instance file or cells JSON")
    p.add_argument("--jobs", metavar="J", help="instance file or JSON list of jobs")
    p.add_argument("--vehicles", metavar="V", help="vehicles JSON")
    p.add_argument("--db", default="run.sqlite", metavar="FILE",
                   help="run database, a new file (default run.sqlite)")
    p.add_argument("--force-new", action="store_true", help="replace the --db file if it exists (its run is lost)")
    p.add_argument("--resume", metavar="DB", help="resume the run recorded in DB (other inputs come from it)")
    p.add_argument("--out", default="dispatch-out", metavar="DIR", help="report folder (default dispatch-out)")
    p.add_argument("--algorithm", default="ga-ls", help="scheduler: fcfs, fjf, pso, ga, ga-ls (default)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cruise-alt", type=float, default=40.0, metavar="M", help="cruise altitude, metres")
    p.add_argument("--speed", type=float, default=10.0, metavar="MPS", help="cruise speed, m/s")
    p.add_argument("--operator-id", type=operator_id, default=None, metavar="ID",
                   help="the operator registration number sent as OPEN_DRONE_ID_OPERATOR_ID "
                        "(default: a placeholder, SKYRELAY-OPERATOR)")
    p.add_argument("--no-remote-id", action="store_true",
                   help="fly vehicles whose Remote ID is not healthy (an operation exempt from Remote ID)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--start-time", type=utc_time, metavar="TIME",
                   help="the UTC time the run starts at (RFC 3339, 2027-06-05T10:00:00Z): the world's no-fly "
                        "zones with time windows apply in their windows on the vehicles' clock from it (default: now)")
    p.set_defaults(func=_dispatch)


class _InputError(ValueError):
    exit_code = 2


def _instance(stations: str, jobs: str):
    from fleet.dispatch.inputs import read_instance

    return read_instance(stations, jobs)


def _vehicles(path: str):
    from fleet.dispatch.inputs import read_vehicles

    return read_vehicles(path)


def _printer(quiet: bool):
    from skyrelay.event_lines import format_event

    def on_event(kind: str, data: dict[str, Any]) -> None:
        line = None if quiet else format_event(kind, data)
        if line is not None:
            print(line, flush=True)
    return on_event


def _dispatch(args: argparse.Namespace) -> int:
    from fleet.dispatch import Dispatcher, DispatchOptions, RunFinished
    from fleet.dispatch.report import write_outputs
    from planner import World

    if args.resume:
        try:
            dispatcher = Dispatcher.resume(args.resume, on_event=_printer(args.quiet))
        except RunFinished as done:
            print(f"skyrelay: {done}")
            return 0
    else:
        missing = [n for n in ("world", "stations", "jobs", "vehicles") if getattr(args, n) is None]
        if missing:
            raise _InputError("missing " + ", ".join(f"--{m}" for m in missing) + " (or give --resume DB)")
        world = World.load(args.world)
        instance = _instance(args.stations, args.jobs)
        remote_id = {"require_remote_id": not args.no_remote_id,
                     **({"operator_id": args.operator_id} if args.operator_id else {})}
        options = DispatchOptions(algorithm=args.algorithm, seed=args.seed, cruise_alt_m=args.cruise_alt,
                                  speed_mps=args.speed, start_unix_s=args.start_time, **remote_id)
        if Path(args.db).exists() and not args.force_new:  # before any vehicle link is opened
            raise _InputError(f"{args.db} already exists: continue that run with --resume {args.db}, "
                              f"or replace it with --force-new")
        dispatcher = Dispatcher(world, instance, _vehicles(args.vehicles), args.db, options,
                                on_event=_printer(args.quiet), force_new=args.force_new)
    try:
        report = dispatcher.run()
        model = dispatcher.instance.model
        files = write_outputs(args.out, report, dispatcher.store, dispatcher.world, model,
                              dispatcher.planned_schedule,
                              [(j.id, j.destination[0], j.destination[1]) for j in dispatcher.instance.jobs],
                              dispatcher.intents_geojson())
    finally:
        dispatcher.close()
    print(f"delivered {report['delivered']}/{len(report['parcels'])}, lost {report['lost']}, "
          f"hand-offs {report['handoffs']}, failures {len(report['failures'])}; report in {files[0]}")
    return 0 if report["lost"] == 0 else 1

