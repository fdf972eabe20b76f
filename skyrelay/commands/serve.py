"""``skyrelay serve``: the dispatcher as a long-running service with an HTTP API and a live page.

Inputs as ``skyrelay dispatch`` (``--world``, ``--stations``, ``--vehicles``; ``--jobs`` optional: parcels
known at start); orders then arrive through ``POST /orders`` until the service is interrupted. The run
is recorded in ``--db`` (a new file) and ``--resume`` continues it after a crash, every accepted order
included. The API wants ``Authorization: Bearer T``: ``--token-file F`` reads T from F, or generates it
and writes F (mode 0600) where F does not exist; without the option a generated token is printed once.
``--sim-control PORT`` places each new order's parcel at its pickup through the simulator's control
channel (against ``skyrelay sim``; with real drones a person puts it there).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from skyrelay.argtypes import int_in, utc_time

__all__ = ["register"]

SUMMARY = "run the dispatcher as a service: HTTP API, live map, orders any time"


def register(subparsers) -> None:
    p = subparsers.add_parser("serve", help=SUMMARY,
                              description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument("--world", metavar="W", help="world JSON")
    p.add_argument("--stations", metavar="S", help="instance file or cells JSON")
    p.add_argument("--vehicles", metavar="V", help="vehicles JSON")
    p.add_argument("--jobs", metavar="J", help="parcels known at start (instance file or JSON list); optional")
    p.add_argument("--db", default="run.sqlite", metavar="FILE", help="run database, a new file (default run.sqlite)")
    p.add_argument("--resume", action="store_true", help="continue the run recorded in --db")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int_in(0, 65535), default=8080, help="port (default 8080; 0: a free one)")
    p.add_argument("--token-file", metavar="F", help="bearer token file (generated with mode 0600 if missing)")
    p.add_argument("--start-time", type=utc_time, metavar="TIME",
                   help="the UTC time the run starts at (RFC 3339, 2027-06-05T10:00:00Z): the world's no-fly "
                        "zones with time windows apply in their windows on the vehicles' clock from it (default: now)")
    p.add_argument("--sim-control", type=int_in(1, 65535), metavar="PORT",
                   help="simulator control port: place new parcels")
    p.add_argument("--algorithm", default="ga-ls", help="scheduler for the parcels known at start (default ga-ls)")
    p.set_defaults(func=_serve)


class _InputError(ValueError):
    exit_code = 2


def _cells_only(path: str):
    """The instance of a stations file (an instance file or its cells object) without its jobs."""
    from fleet import Instance
    from planner.json_input import read_json

    s = read_json(path, _InputError, "stations")
    if not isinstance(s, dict):
        raise _InputError(f"{path}: expected an instance file or a cells object")
    base = Instance.from_dict({**s, "jobs": []} if "cells" in s else {"cells": s}, source=path,
                              base=Path(path).parent)
    return replace(base, jobs=(), _table=None)


def _serve(args: argparse.Namespace) -> int:
    from fleet.dispatch import Dispatcher, DispatchOptions, RunFinished
    from fleet.dispatch.inputs import read_instance, read_vehicles
    from planner import World
    from skyrelay.service import Service, load_token, serve_until_interrupted

    token, generated = load_token(args.token_file)
    if args.resume:
        try:
            dispatcher = Dispatcher.resume(args.db)
        except RunFinished as done:
            print(f"skyrelay: {done}")
            return 0
        if not dispatcher.options.serve:
            dispatcher.close()
            raise _InputError(f"{args.db}: a run of skyrelay dispatch, not of serve: resume it with dispatch --resume")
    else:
        missing = [n for n in ("world", "stations", "vehicles") if getattr(args, n) is None]
        if missing:
            raise _InputError("missing " + ", ".join(f"--{m}" for m in missing) + " (or give --resume)")
        if Path(args.db).exists():
            raise _InputError(f"{args.db} already exists: continue that run with --resume, or give another --db")
        world = World.load(args.world)
        # without --jobs every parcel comes through POST /orders (the stations file's own jobs are not flown)
        instance = read_instance(args.stations, args.jobs) if args.jobs else _cells_only(args.stations)
        dispatcher = Dispatcher(world, instance, read_vehicles(args.vehicles), args.db,
                                DispatchOptions(algorithm=args.algorithm, serve=True, start_unix_s=args.start_time))
        dispatcher.plan_schedule()
    place = None
    if args.sim_control is not None:
        from sim.swarm import ControlClient

        def place(oid: str, enu: list[float]) -> None:
            with ControlClient(args.sim_control) as c:
                c.request("add_parcel", parcel=oid, enu=enu)
    # --sim-control names a simulator's control port: the vehicles are simulated (Remote ID says so)
    service = Service(dispatcher, token, args.host, args.port, place, simulated=args.sim_control is not None)
    serve_until_interrupted(service, token, generated, args.token_file)
    return 0
