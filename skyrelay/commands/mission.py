"""``skyrelay mission``: build missions from planned paths, and upload, download, clear and fly them.

File formats by extension: ``.plan`` (QGroundControl: mission, geofence, rally points), ``.waypoints``,
``.wpl`` or ``.txt`` (QGC WPL 110: mission only, home at item 0), ``.geojson`` (the mission track and
items). Connections are pymavlink strings: ``udpin:0.0.0.0:14540`` (listen, as MAVSDK on 14540),
``udpout:127.0.0.1:18570``, ``tcp:127.0.0.1:5760``, ``/dev/ttyACM0``.

Exit codes: 0 done, 2 bad input (file, world, option), 3 no path, 4 the vehicle failed or did not answer
(timeout, refusal, verify mismatch).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from missions.client import MissionClient, MissionProgress
    from missions.plan_file import MissionPlan

SUMMARY = "build MAVLink missions from paths; upload, download, clear, fly them"

DEFAULT_CONNECT = "udpin:0.0.0.0:14540"
WPL_SUFFIXES = (".waypoints", ".wpl", ".txt")
TYPE_NAMES = {"mission": 0, "fence": 1, "rally": 2, "all": 255}


def register(sub: argparse._SubParsersAction) -> None:
    from missions.builder import ENDINGS

    m = sub.add_parser("mission", help=SUMMARY,
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    msub = m.add_subparsers(dest="mission_command", metavar="ACTION", required=True)

    p = msub.add_parser("build", help="plan a path through a world and write it as a mission file")
    p.add_argument("world", help="world JSON (version 1)")
    p.add_argument("--start", type=_xyz, required=True, metavar="X,Y,Z",
                   help="start (home station), ENU metres; write --start=-5,2,10 when X is negative")
    p.add_argument("--goal", type=_xyz, metavar="X,Y,Z", help="goal, ENU metres (a single path)")
    p.add_argument("--pickup", type=_xyz, metavar="X,Y,Z", help="delivery leg: pickup station, ENU metres")
    p.add_argument("--dropoff", type=_xyz, metavar="X,Y,Z", help="delivery leg: drop-off station, ENU metres")
    p.add_argument("--cruise-alt", type=float, default=30.0, metavar="M",
                   help="delivery leg: cruise altitude above the stations, metres (default 30)")
    p.add_argument("--grab", choices=("hover", "land"), default="hover", help="delivery leg: how to grab/release")
    p.add_argument("--ending", choices=ENDINGS, default="land", help="single path: what to do at the goal")
    p.add_argument("--speed", type=float, metavar="M/S", help="cruise speed (DO_CHANGE_SPEED), m/s")
    p.add_argument("--acceptance-radius", type=float, default=2.0, metavar="M",
                   help="waypoint acceptance radius, metres (default 2)")
    p.add_argument("--algorithm", default="layered", metavar="NAME", help="planner (default layered)")
    p.add_argument("--clearance", type=float, default=2.0, metavar="M",
                   help="distance kept from obstacles while planning, metres (default 2)")
    p.add_argument("--thin", type=float, default=0.25, metavar="M",
                   help="drop path points within M metres of the straight line (default 0.25; 0 keeps all)")
    p.add_argument("--fence", action="store_true", help="add the geofence: bounds and no-fly zones")
    p.add_argument("--fence-buildings", action="store_true",
                   help="also fence every building footprint (forbids flying over them)")
    p.add_argument("--rally", type=_xyz, action="append", default=[], metavar="X,Y,Z",
                   help="a rally point over this ENU point (repeatable), 30 m above it")
    p.add_argument("-o", "--output", type=Path, required=True, help="mission file (.plan, .waypoints, .geojson)")
    p.set_defaults(func=_build)

    def connection(p: argparse.ArgumentParser) -> None:
        p.add_argument("--connect", default=DEFAULT_CONNECT, metavar="URL",
                       help=f"pymavlink connection string (default {DEFAULT_CONNECT})")
        p.add_argument("--sysid", type=int, metavar="N",
                       help="target system id 1..255 (default: the one vehicle heard)")
        p.add_argument("--timeout", type=float, default=10.0, metavar="S",
                       help="seconds to wait for the vehicle's heartbeat, and for a vehicle that is not ready "
                            "for a mission yet (default 10)")
        p.add_argument("--signing-key", metavar="FILE",
                       help="MAVLink 2 signing key file (32 bytes, 64 hex digits, or a passphrase), as for "
                            "skyrelay sim --signing-key")

    p = msub.add_parser("upload", help="upload a mission file (mission, fence, rally) to a vehicle")
    p.add_argument("file", type=Path)
    connection(p)
    p.add_argument("--verify", action="store_true", help="download again and compare")
    p.set_defaults(func=_upload)

    p = msub.add_parser("download", help="download a vehicle's plans into a file")
    connection(p)
    p.add_argument("-o", "--output", type=Path, required=True)
    p.set_defaults(func=_download)

    p = msub.add_parser("clear", help="clear a vehicle's plans")
    connection(p)
    p.add_argument("--type", choices=tuple(TYPE_NAMES), default="all", help="which plan (default all)")
    p.set_defaults(func=_clear)

    p = msub.add_parser("fly", help="upload, arm, start and follow a mission to its end")
    p.add_argument("file", type=Path)
    connection(p)
    p.add_argument("--max-time", type=float, default=3600.0, metavar="S",
                   help="give up following after S seconds (default 3600)")
    p.set_defaults(func=_fly)


def _check_connection_options(args: argparse.Namespace) -> None:
    """One error line (exit 2) for option values argparse lets through: durations must be finite and
    > 0 (``--timeout nan`` would wait forever), a system id is 1..255."""
    from missions.errors import MissionError

    for option, value in (("--timeout", args.timeout), ("--max-time", getattr(args, "max_time", 1.0))):
        if not (math.isfinite(value) and value > 0):
            raise MissionError(f"{option}: must be a finite number of seconds > 0, got {value}")
    if args.sysid is not None and not 1 <= args.sysid <= 255:
        raise MissionError(f"--sysid: a MAVLink system id is 1..255, got {args.sysid}")


def _xyz(text: str) -> tuple[float, ...]:
    try:
        parts = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not numbers X,Y[,Z]: {text!r}") from None
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f"not X,Y[,Z]: {text!r}")
    return parts


# -- files ------------------------------------------------------------------------------------------
def read_mission_file(path: Path) -> MissionPlan:
    """A mission file of any supported format, as a MissionPlan."""
    from missions.errors import MissionFileError
    from missions.plan_file import MissionPlan, read_plan
    from missions.track_geojson import read_mission_geojson
    from missions.wpl_file import read_wpl

    suffix = path.suffix.lower()
    if suffix == ".plan":
        return read_plan(path)
    if suffix in WPL_SUFFIXES:
        wp = read_wpl(path)
        return MissionPlan(mission=wp.items, home=wp.home)
    if suffix in (".geojson", ".json"):
        return MissionPlan(mission=read_mission_geojson(path))
    raise MissionFileError(f"{path}: unknown mission file type {suffix!r} (use .plan, .waypoints or .geojson)")


def write_mission_file(plan: MissionPlan, path: Path) -> None:
    from missions.errors import MissionFileError, MissionFileWarning
    from missions.plan_file import write_plan
    from missions.track_geojson import write_mission_geojson
    from missions.wpl_file import WaypointFile, write_wpl

    suffix = path.suffix.lower()
    if suffix == ".plan":
        write_plan(plan, path)
        return
    if plan.fence or plan.rally:
        warnings.warn(f"{path}: {suffix} holds the mission only; fence and rally points not written",
                      MissionFileWarning, stacklevel=2)
    if suffix in WPL_SUFFIXES:
        write_wpl(WaypointFile(plan.mission, plan.home), path)
    elif suffix in (".geojson", ".json"):
        write_mission_geojson(plan.mission, path)
    else:
        raise MissionFileError(f"{path}: unknown mission file type {suffix!r} (use .plan, .waypoints or .geojson)")


# -- handlers ---------------------------------------------------------------------------------------
def _build(args: argparse.Namespace) -> int:
    from missions.builder import FlightSettings, delivery_mission, path_to_mission, planner_paths
    from missions.errors import MissionFileError
    from missions.fence import fence_from_world, rally_items
    from missions.plan_file import MissionPlan
    from planner import World

    world = World.load(args.world)
    settings = FlightSettings(acceptance_radius_m=args.acceptance_radius, speed_mps=args.speed)
    thin = args.thin if args.thin > 0 else None
    plan_path = planner_paths(world, algorithm=args.algorithm, clearance=args.clearance)
    home_xyz = (*args.start[:2], args.start[2] if len(args.start) > 2 else 0.0)
    if args.pickup is not None or args.dropoff is not None:
        if args.pickup is None or args.dropoff is None or args.goal is not None:
            raise MissionFileError("mission build: a delivery leg needs --pickup and --dropoff and no --goal")
        leg = delivery_mission(world.origin, args.start, args.pickup, args.dropoff, plan_path,
                               cruise_alt_m=args.cruise_alt, grab=args.grab, settings=settings,
                               thin_tolerance_m=thin)
        items, n_points = leg.items, sum(len(p) for p in leg.paths)
        home_z = leg.paths[0][0][2] - args.cruise_alt
    else:
        if args.goal is None or len(args.goal) != 3 or len(args.start) != 3:
            raise MissionFileError("mission build: give --start X,Y,Z and --goal X,Y,Z (or --pickup/--dropoff)")
        path = plan_path(args.start, args.goal)
        items = path_to_mission(path, world.origin, ending=args.ending, settings=settings, thin_tolerance_m=thin)
        n_points, home_z = len(path), 0.0
    fence = fence_from_world(world, include_buildings=args.fence_buildings) if (
        args.fence or args.fence_buildings) else ()
    rally = rally_items(args.rally, world.origin) if args.rally else ()
    lat, lon, alt = world.to_geodetic([[home_xyz[0], home_xyz[1], home_z]])[0]
    plan = MissionPlan(mission=items, fence=fence, rally=rally, home=(float(lat), float(lon), float(alt)))
    write_mission_file(plan, args.output)
    print(f"{args.output}: {len(items)} mission items from {n_points} path points, "
          f"{len(fence)} fence items, {len(rally)} rally points")
    return 0


def _open(args: argparse.Namespace) -> tuple[MissionClient, int]:
    from missions.client import MissionClient

    _check_connection_options(args)
    key = None
    if args.signing_key:
        from sim.wire import load_key  # the same key files as ``skyrelay sim --signing-key``

        key = load_key(args.signing_key)
    client = MissionClient(args.connect, signing_key=key)
    try:
        return client, client.wait_vehicle(args.sysid, timeout_s=args.timeout)
    except BaseException:
        client.close()
        raise


def _bar(label: str):
    def show(done: int, total: int) -> None:
        width = 30
        filled = width * done // max(total, 1)
        end = "\n" if done >= total else ""
        print(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total}", end=end, file=sys.stderr)
    return show


def _waiting(sysid: int):
    def show(text: str, left_s: float) -> None:
        print(f"system {sysid} not ready ({text}): retrying, {left_s:.0f} s left", file=sys.stderr)
    return show


def _upload_plan(client: MissionClient, sysid: int, plan: MissionPlan, verify: bool, ready_timeout_s: float) -> None:
    from pymavlink.dialects.v20 import common as mavlink

    kinds = ((mavlink.MAV_MISSION_TYPE_MISSION, plan.mission, "mission"),
             (mavlink.MAV_MISSION_TYPE_FENCE, plan.fence, "fence"),
             (mavlink.MAV_MISSION_TYPE_RALLY, plan.rally, "rally"))
    for mtype, items, label in kinds:
        if items or mtype == mavlink.MAV_MISSION_TYPE_MISSION:
            client.upload(items, system=sysid, mission_type=mtype, verify=verify, home=plan.home,
                          progress=_bar(f"{label:8s}") if items else None, ready_timeout_s=ready_timeout_s,
                          waiting=_waiting(sysid))
        else:
            client.clear(mtype, system=sysid)


def _upload(args: argparse.Namespace) -> int:
    plan = read_mission_file(args.file)
    client, sysid = _open(args)
    with client:
        _upload_plan(client, sysid, plan, args.verify, args.timeout)
    print(f"system {sysid}: uploaded {len(plan.mission)} mission items, {len(plan.fence)} fence items, "
          f"{len(plan.rally)} rally points" + (" (verified)" if args.verify else ""))
    return 0


def _download(args: argparse.Namespace) -> int:
    client, sysid = _open(args)
    with client:
        plan = client.download_plan(system=sysid)
    write_mission_file(plan, args.output)
    print(f"{args.output}: {len(plan.mission)} mission items, {len(plan.fence)} fence items, "
          f"{len(plan.rally)} rally points from system {sysid}")
    return 0


def _clear(args: argparse.Namespace) -> int:
    client, sysid = _open(args)
    with client:
        client.clear(TYPE_NAMES[args.type], system=sysid)
    print(f"system {sysid}: cleared {args.type}")
    return 0


def _fly(args: argparse.Namespace) -> int:
    plan = read_mission_file(args.file)
    client, sysid = _open(args)
    with client:
        _upload_plan(client, sysid, plan, verify=True, ready_timeout_s=args.timeout)
        client.start_flight(system=sysid)
        bar = _bar("flying  ")

        def show(p: MissionProgress) -> None:
            bar(max(p.reached + 1, 0), p.total or len(plan.mission))

        try:
            final = client.follow(system=sysid, progress=show, timeout_s=args.max_time)
        except Exception:
            print(file=sys.stderr)  # end the progress line before the error line
            raise
    print(f"system {sysid}: mission finished at item {final.current} ({final.reached + 1} items reached)")
    return 0
