"""``skyrelay plan``: plan one collision-free path in a world file.

Exit codes: 0 a path was found, 2 bad input (world file, start or goal out of bounds or inside an
obstacle or no-fly zone, start equal to goal, bad option), 3 no path (unreachable goal or budget ran
out). With ``--json`` the result is one JSON object on stdout, also for failures (``"status": "error"``
or ``"no_path"``).
``--out`` writes the result as JSON (ENU path and lat/lon/alt path) or, for a ``.geojson`` name, as a
GeoJSON LineString in [lon, lat, alt AMSL] order for a map.

Start equal to goal (within 1 mm) is an error (exit 2), not a 0 m path: a one-point path makes no
mission (nothing to fly), and the likelier cause is a typo in a coordinate, which a silent success hides.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from planner import World
    from planner.problem import PlanResult

SUMMARY = "plan an energy-efficient collision-free path between two points"

SAME_POINT_M = 1e-3
"""Start and goal closer than this (1 mm) are one point: exit 2 rather than a 0 m path (see module)."""


def register(sub: argparse._SubParsersAction) -> None:
    from planner.cost import EnergyCost
    from planner.problem import DEFAULT_CLEARANCE_M, DEFAULT_DRONE_RADIUS_M

    p = sub.add_parser("plan", help=SUMMARY,
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("world", help="world JSON (version 1)")
    p.add_argument("--start", type=_xyz, required=True, metavar="X,Y,Z",
                   help="start, ENU metres (write --start=-5,2,10 when X is negative)")
    p.add_argument("--goal", type=_xyz, required=True, metavar="X,Y,Z", help="goal, ENU metres")
    p.add_argument("--algorithm", default="auto", metavar="NAME",
                   help="planner: roadmap, layered, rrt, rrt-star, ib-rrt-star, rrt-star-ab, birrt-star-ab, or auto"
                   " (default: the roadmap cached beside the world, then the layered graph, BiRRT*-AB when it"
                   " runs out of budget)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="random seed of the sampling planners")
    p.add_argument("--clearance", type=float, default=DEFAULT_CLEARANCE_M, metavar="M",
                   help=f"distance kept from every obstacle, metres (default {DEFAULT_CLEARANCE_M:g})")
    p.add_argument("--drone-radius", type=float, default=DEFAULT_DRONE_RADIUS_M, metavar="M",
                   help=f"radius of the drone, metres (default {DEFAULT_DRONE_RADIUS_M:g})")
    d = EnergyCost()
    for name, default, what in (("length", d.w_length, "per metre flown"),
                                ("climb", d.w_climb, "extra per metre climbed"),
                                ("descent", d.w_descent, "extra per metre descended"),
                                ("turn", d.w_turn, "per radian of a turn above the threshold")):
        p.add_argument(f"--w-{name}", type=float, default=default, metavar="W",
                       help=f"energy weight {what} (default {default:g})")
    p.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                   help="planning budget, seconds (default 60)")
    p.add_argument("--out", type=Path, metavar="PATH", help="write the result (.json, or .geojson for a map)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.set_defaults(func=_plan)


def _xyz(text: str) -> tuple[float, float, float]:
    try:
        parts = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not three numbers X,Y,Z: {text!r}") from None
    if len(parts) != 3 or not all(math.isfinite(v) for v in parts):
        raise argparse.ArgumentTypeError(f"not three finite numbers X,Y,Z: {text!r}")
    return parts  # type: ignore[return-value]


def _check_margin(world: World, clearance: float, radius: float) -> None:
    """--clearance and --drone-radius: finite metres >= 0 that, together, fit in the world."""
    from planner import PlanningError

    for flag, what, v in (("--clearance", "clearance", clearance), ("--drone-radius", "drone radius", radius)):
        if not (math.isfinite(v) and v >= 0):
            raise PlanningError(f"{flag}: {what} must be a finite number of metres >= 0, got {v:g}")
    b = world.bounds
    diagonal = math.dist((b.xmin, b.ymin, b.zmin), (b.xmax, b.ymax, b.zmax))
    if clearance + radius > diagonal:
        raise PlanningError(f"--clearance {clearance:g} m + --drone-radius {radius:g} m exceed the diagonal of the "
                            f"world's bounds ({diagonal:.0f} m): every point would be next to an obstacle")


def _show(p: tuple[float, float, float]) -> str:
    return "(" + ", ".join(f"{v:g}" for v in p) + ")"


def _plan(args: argparse.Namespace) -> int:
    from planner import Budget, EnergyCost, NoPathError, PlanningError, World, WorldError, plan
    from planner.plan import planner_names

    try:
        world = World.load(args.world)
        try:
            cost = EnergyCost(args.w_length, args.w_climb, args.w_descent, args.w_turn)
        except ValueError as exc:
            raise PlanningError(str(exc)) from None
        if args.algorithm not in planner_names():
            raise PlanningError(f"unknown algorithm {args.algorithm!r}; choose one of {', '.join(planner_names())}")
        if not (args.time_limit > 0 and math.isfinite(args.time_limit)):
            raise PlanningError(f"--time-limit must be > 0 seconds, got {args.time_limit}")
        _check_margin(world, args.clearance, args.drone_radius)
        if args.seed < 0:  # numpy's generators take non-negative seeds only
            raise PlanningError(f"--seed must be a non-negative integer, got {args.seed}")
        if math.dist(args.start, args.goal) < SAME_POINT_M:
            raise PlanningError(f"start {_show(args.start)} and goal {_show(args.goal)} are the same point "
                                f"(closer than {SAME_POINT_M * 1000:g} mm): there is no path to plan")
        result = plan(world, args.start, args.goal, algorithm=args.algorithm, cost=cost,
                      clearance=args.clearance, drone_radius=args.drone_radius,
                      budget=Budget(time_s=args.time_limit), seed=args.seed)
    except (PlanningError, WorldError) as exc:
        if not args.json:
            raise
        status = "no_path" if isinstance(exc, NoPathError) else "error"
        print(json.dumps({"status": status, "algorithm": args.algorithm, "message": str(exc)}))
        print(f"skyrelay: error: {exc}", file=sys.stderr)
        return exc.exit_code
    if args.out is not None:
        _write(args.out, result, world)
    if args.json:
        d = result.to_dict()
        print(json.dumps({k: d[k] for k in ("status", "algorithm", "path", "length", "cost", "turns",
                                            "time_s", "expanded", "peak_mem_mb")}))
    else:
        s = result.stats
        print(f"{result.algorithm}: {len(result.path)} waypoints, length {result.length:.1f} m, "
              f"cost {result.cost:.1f}, {result.turns} turns, climb {result.climb:.1f} m, "
              f"{s.get('time_s', 0):.3f} s, {s.get('expanded', 0)} nodes expanded")
    return 0


def _write(path: Path, result: PlanResult, world: World) -> None:
    from planner.geo import geojson_coordinate

    geo = world.to_geodetic(result.path)
    if path.suffix.lower() == ".geojson":
        data = {"type": "FeatureCollection", "features": [{
            "type": "Feature",
            "geometry": {"type": "LineString",
                         "coordinates": [geojson_coordinate(float(a), float(o), float(h)) for a, o, h in geo]},
            "properties": {"algorithm": result.algorithm, "length_m": result.length, "cost": result.cost,
                           "turns": result.turns, "altitude": "metres above mean sea level"}}]}
    else:
        data = result.to_dict()
        data["path_geodetic"] = geo.tolist()
        data["origin"] = world.origin.to_dict()
    path.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
