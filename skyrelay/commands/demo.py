"""``skyrelay demo``: parcels relayed across Helsinki by simulated drones (see :mod:`skyrelay.demo`)."""

from __future__ import annotations

import argparse

from skyrelay.argtypes import SEED, float_in, int_in, utc_time

__all__ = ["register"]

SUMMARY = "deliver parcels across Helsinki with simulated drones, end to end"


def register(subparsers) -> None:
    p = subparsers.add_parser("demo", help=SUMMARY,
                              description="Generates cells and stations over the real Helsinki buildings, "
                              "starts the simulator with one vehicle per drone, dispatches a batch of parcels "
                              "relayed across stations, injects one motor failure, and writes the report.")
    p.add_argument("--jobs", type=int_in(1, 1000), default=12, metavar="N", help="parcels, 1..1000 (default 12)")
    p.add_argument("--k", type=int_in(1, 20), default=1, metavar="K", help="drones per station, 1..20 (default 1)")
    p.add_argument("--seed", type=SEED, default=1, metavar="S", help="seed of destinations and schedule (default 1)")
    p.add_argument("--speedup", type=float_in(0, 1000, lo_open=True), default=16.0, metavar="X",
                   help="simulated seconds per wall second, > 0 and <= 1000 (default 16)")
    p.add_argument("--cell-side", type=float_in(1, 1e5), default=200.0, metavar="M",
                   help="hexagon side, metres (default 200)")
    p.add_argument("--no-failures", action="store_true", help="do not inject the motor failure")
    p.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4",
                   help="what the simulated drones are on the wire: PX4 or ArduCopter 4.5 (default px4)")
    p.add_argument("--out", default="demo-out", metavar="DIR", help="output folder (default demo-out)")
    p.add_argument("--world", metavar="W", help="world JSON to fly over (default data/helsinki.json; for "
                                                "instance one with zones from world import-zones)")
    p.add_argument("--start-time", type=utc_time, metavar="TIME",
                   help="the UTC time the run starts at (RFC 3339): the world's windowed no-fly zones apply "
                        "in their windows from it (default: now)")
    # skyrelay serve (issue 12): the demo flown by the service, watched on its live page
    p.add_argument("--serve", action="store_true", help="fly it as a service with a live page; serve until Ctrl-C")
    p.add_argument("--port", type=int_in(0, 65535), default=8080, help="with --serve: the port (default 8080)")
    p.add_argument("--token-file", metavar="F", help="with --serve: bearer token file (generated if missing)")
    p.set_defaults(func=_demo)


def _demo(args: argparse.Namespace) -> int:
    from skyrelay.demo import HELSINKI, run_demo

    world = args.world or HELSINKI
    if args.serve:
        from skyrelay.service.demo import serve_demo

        serve_demo(jobs=args.jobs, k=args.k, seed=args.seed, speedup=args.speedup, cell_side_m=args.cell_side,
                   out=args.out, port=args.port, token_file=args.token_file, world_path=world,
                   start_unix_s=args.start_time)
        return 0
    report = run_demo(jobs=args.jobs, k=args.k, seed=args.seed, speedup=args.speedup,
                      failures=not args.no_failures, out=args.out, cell_side_m=args.cell_side,
                      autopilot=args.autopilot, world_path=world, start_unix_s=args.start_time)
    return 0 if report["delivered"] + report["lost"] == len(report["parcels"]) else 1
