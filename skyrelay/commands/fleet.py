"""``skyrelay fleet``: delivery instances for the scheduler.

``skyrelay fleet generate --thesis --jobs N --k K --seed S -o INSTANCE.json`` writes the thesis'
experiment (45 x 40 region, 37 hexagonal cells of side 5, 66 stations with K drones each, the depot at the
centre, speed 1, capacity 30, charge rate 1) with N random jobs. ``--world W --cell-side M`` lays the
cells over a world's bounds instead, stations moved out of buildings (one warning each), legs straight
or, with ``--planned``, planned through the world at ``--speed``.

``skyrelay fleet pads --world W --stations S -o HOMES.json`` writes where each drone stands: its home
pad at its station (``fleet.dispatch.home_pads``: the pad ``skyrelay dispatch`` flies it from and back
to), one ``{"lat", "lon", "alt", "station", "drone"}`` per drone in the dispatcher's drone order (station
by station), a homes file ``skyrelay sim --homes`` reads.
Exit codes: 0 written, 2 bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from skyrelay.argtypes import SEED, float_in, int_in

SUMMARY = "delivery instances: cells, stations, drones and jobs"


def register(sub: argparse._SubParsersAction) -> None:
    from fleet.input_fields import MAX_JOBS

    p = sub.add_parser("fleet", help=SUMMARY,
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    group = p.add_subparsers(dest="fleet_command", metavar="COMMAND")
    g = group.add_parser("generate", help="write a delivery instance (thesis layout or over a world)")
    where = g.add_mutually_exclusive_group(required=True)
    where.add_argument("--thesis", action="store_true", help="the thesis' 45 x 40 layout")
    where.add_argument("--world", type=Path, metavar="WORLD", help="lay cells over this world JSON")
    g.add_argument("--jobs", type=int_in(0, MAX_JOBS), required=True, metavar="N", help="number of random jobs")
    g.add_argument("--k", type=int_in(1, 1000), default=1, metavar="K", help="drones per station (default 1)")
    g.add_argument("--seed", type=SEED, default=0, help="random seed of the job destinations (default 0)")
    g.add_argument("--cell-side", type=float_in(0, 1e6, lo_open=True), metavar="M",
                   help="hexagon side, metres (with --world)")
    g.add_argument("--speed", type=float_in(0, 1e3, lo_open=True), default=10.0, metavar="MPS",
                   help="cruise speed with --world (default 10)")
    g.add_argument("--capacity", type=float_in(0, 1e7, lo_open=True), metavar="S",
                   help="flight time of a full charge with --world (default: the cell perimeter at --speed)")
    g.add_argument("--planned", action="store_true", help="legs planned through the world (default straight)")
    g.add_argument("--altitude", type=float_in(0, 1e5), metavar="M", help="cruise altitude of planned legs, metres")
    g.add_argument("--placement", choices=("ground", "roof"), default="ground",
                   help="where a station inside a building goes (default the nearest free ground point)")
    g.add_argument("--handoff", choices=("home", "dropped"), default="home",
                   help="when a job's next leg may start (default home, as the thesis)")
    g.add_argument("--no-idle-charging", action="store_true",
                   help="drones charge only in the wait before a flight that needs it (default: whenever idle)")
    g.add_argument("--express", type=float_in(0, 1), default=0.0, metavar="SHARE",
                   help="share of jobs with priority 1 (express), 0..1 (default 0)")
    g.add_argument("-o", "--out", type=Path, required=True, metavar="INSTANCE.json")
    g.set_defaults(func=_generate)
    pads = group.add_parser("pads", help="write each drone's home pad (a homes file for skyrelay sim --homes)")
    pads.add_argument("--world", type=Path, required=True, metavar="WORLD", help="world JSON")
    pads.add_argument("--stations", type=Path, required=True, metavar="S", help="instance file or cells JSON")
    pads.add_argument("-o", "--out", type=Path, required=True, metavar="HOMES.json")
    pads.set_defaults(func=_pads)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _pads(args: argparse.Namespace) -> int:
    import json

    from fleet.dispatch import fleet_homes
    from fleet.dispatch.inputs import read_stations
    from planner.world import World

    world = World.load(args.world)
    homes, specs = fleet_homes(world, read_stations(args.stations))
    out = [{"lat": round(h[0], 8), "lon": round(h[1], 8), "alt": round(h[2], 3), "station": spec.station, "drone": d}
           for d, (h, spec) in enumerate(zip(homes, specs, strict=True))]
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(f"{args.out}: {len(out)} home pads at {len({spec.station for spec in specs})} stations")
    return 0


def _generate(args: argparse.Namespace) -> int:
    import numpy as np

    from fleet import Instance, thesis_instance, world_instance
    from fleet.errors import InstanceError

    if args.jobs < 0 or args.k < 1:
        raise InstanceError(f"--jobs must be >= 0 and --k >= 1, got {args.jobs} and {args.k}")
    if not 0 <= args.express <= 1:
        raise InstanceError(f"--express must be a share in 0..1, got {args.express}")
    if args.thesis:
        inst = thesis_instance(args.jobs, args.k, args.seed, args.handoff)
        inst.charge_while_idle = not args.no_idle_charging
    else:
        from planner.world import World

        if args.cell_side is None:
            raise InstanceError("--world needs --cell-side M (the hexagon side in metres)")
        world = World.load(args.world)
        rel = Path(args.world).resolve()
        try:
            rel = rel.relative_to(Path(args.out).resolve().parent)
        except ValueError:
            pass
        inst = world_instance(world, str(rel), args.cell_side, args.jobs, args.k, args.seed, args.speed,
                              args.capacity, planned=args.planned, altitude_m=args.altitude,
                              placement=args.placement)
        inst.handoff = args.handoff
        inst.charge_while_idle = not args.no_idle_charging
    if args.express:
        rng = np.random.default_rng(args.seed + 1)
        jobs = tuple(type(j)(j.id, j.destination, j.depot, int(rng.random() < args.express), j.release_s)
                     for j in inst.jobs)
        inst = Instance(inst.model, jobs, inst.speed_mps, inst.capacity_s, inst.charge_rate, inst.handoff,
                        inst.legs, inst.world_path, inst.charge_while_idle)
    inst.table()  # fail now, naming the job, rather than at schedule time
    inst.save(args.out)
    print(f"{args.out}: {len(inst.model.cells)} cells, {len(inst.model.stations)} stations, "
          f"{inst.model.drone_count} drones, {len(inst.jobs)} jobs, {inst.table().n_ops} operations")
    return 0
