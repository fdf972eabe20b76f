"""``skyrelay world``: inspect, validate, import and export world files."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from skyrelay.argtypes import float_in, utc_time

if TYPE_CHECKING:
    from planner import Origin, World

SUMMARY = "inspect, validate, import and export world files"


def register(sub: argparse._SubParsersAction) -> None:
    world = sub.add_parser("world", help=SUMMARY)
    wsub = world.add_subparsers(dest="world_command", metavar="ACTION", required=True)

    p = wsub.add_parser("info", help="summary of a world: bounds, counts, footprint area, tallest obstacle")
    p.add_argument("file", help="world JSON (version 1)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=_info)

    p = wsub.add_parser("validate", help="check a world file; exit 2 with the problem named when it is bad")
    p.add_argument("file")
    p.set_defaults(func=_validate)

    for name, helptext in (("import-osm", "buildings of an OpenStreetMap extract (.osm.pbf, .osm)"),
                           ("import-geojson", "footprints of a GeoJSON FeatureCollection with heights")):
        p = wsub.add_parser(name, help=f"make a world from the {helptext}")
        p.add_argument("file")
        p.add_argument("-o", "--output", required=True, help="world JSON to write")
        p.add_argument("--default-height", type=float_in(0, 1e4, lo_open=True), default=10.0, metavar="M",
                       help="height of a building without height tags, metres (default 10)")
        p.add_argument("--origin", type=_origin, metavar="LAT,LON,ALT",
                       help="geodetic origin of the local frame (default: centre of the data, alt 0)")
        p.add_argument("--margin", type=float_in(0, 1e5), default=50.0, metavar="M",
                       help="padding of the bounds around the footprints, metres (default 50)")
        p.set_defaults(func=_import_osm if name == "import-osm" else _import_geojson)

    _register_import_zones(wsub)
    _register_roadmap(wsub)

    p = wsub.add_parser("export-geojson", help="write a world as GeoJSON (lon/lat) for QGIS and web maps")
    p.add_argument("file")
    p.add_argument("-o", "--output", required=True)
    p.set_defaults(func=_export_geojson)

    p = wsub.add_parser("generate-city", help="a procedural city of N buildings (planner.citygen), as world "
                                              "JSON and optionally GeoJSON / OSM XML")
    p.add_argument("--buildings", type=int, required=True, metavar="N", help="number of buildings")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("-o", "--output", required=True, help="world JSON to write")
    p.add_argument("--geojson", metavar="PATH", help="also write the city as GeoJSON (for import-geojson)")
    p.add_argument("--osm", metavar="PATH", help="also write the buildings as OSM XML (for import-osm)")
    p.set_defaults(func=_generate_city)


def _origin(text: str) -> Origin:
    from planner import Origin

    try:
        parts = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not LAT,LON[,ALT]: {text!r}") from None
    if len(parts) not in (2, 3) or not -90 <= parts[0] <= 90 or not -180 <= parts[1] <= 180:
        raise argparse.ArgumentTypeError(f"not a valid LAT,LON[,ALT]: {text!r}")
    return Origin(*parts)


def _info(args: argparse.Namespace) -> int:
    from planner import World

    s = World.load(args.file).summary()
    if args.json:
        print(json.dumps(s))
        return 0
    b = s["bounds"]
    o = s["origin"]
    print(f"world      {s['source']}")
    print(f"origin     lat {o['lat']:.7f}  lon {o['lon']:.7f}  alt {o['alt']:.1f} m")
    print(f"bounds     x {b[0]:g}..{b[3]:g}  y {b[1]:g}..{b[4]:g}  z {b[2]:g}..{b[5]:g} m"
          f"  ({b[3] - b[0]:g} x {b[4] - b[1]:g} x {b[5] - b[2]:g} m)")
    print(f"obstacles  {s['obstacles']} ({s['boxes']} boxes, {s['polygons']} polygon prisms)")
    print(f"no-fly     {s['no_fly']} zones" + (f" ({s['no_fly_windowed']} in time windows only)"
                                              if s["no_fly_windowed"] else ""))
    print(f"footprint  {s['footprint_area_m2']:.0f} m^2 ({s['floor_covered_pct']:.1f} % of the floor)")
    t = s["tallest"]
    if t is not None:
        print(f"tallest    {t['zmax']:g} m" + (f" (id {t['id']})" if t["id"] else ""))
    return 0


def _validate(args: argparse.Namespace) -> int:
    from planner import World

    w = World.load(args.file)
    print(f"{args.file}: ok ({len(w.obstacles)} obstacles, {len(w.no_fly)} no-fly zones)")
    return 0


def _import_osm(args: argparse.Namespace) -> int:
    from planner.importers import world_from_osm

    w = world_from_osm(args.file, default_height=args.default_height, origin=args.origin, margin_m=args.margin)
    return _write(w, args.output)


def _import_geojson(args: argparse.Namespace) -> int:
    from planner.importers import world_from_geojson

    w = world_from_geojson(args.file, origin=args.origin, default_height=args.default_height,
                           margin_m=args.margin)
    return _write(w, args.output)


def _write(w: World, output: str) -> int:
    w.save(output)
    print(f"{output}: {len(w.obstacles)} obstacles, {len(w.no_fly)} no-fly zones", file=sys.stderr)
    return 0


def _export_geojson(args: argparse.Namespace) -> int:
    from planner import World
    from planner.importers import world_to_geojson

    w = World.load(args.file)
    data = world_to_geojson(w)
    Path(args.output).write_text(json.dumps(data) + "\n", encoding="utf-8")
    print(f"{args.output}: {len(data['features'])} features ({len(w.obstacles)} obstacles, {len(w.no_fly)} no-fly "
          "zones, the bounds), lon/lat WGS 84", file=sys.stderr)
    return 0


# ---- skyrelay world import-zones (ED-269 / ED-318 UAS geographical zones) --------------------------
def _register_import_zones(wsub: argparse._SubParsersAction) -> None:
    from planner.uas_zones import DEFAULT_HORIZON_DAYS

    p = wsub.add_parser("import-zones", help="add published UAS geographical zones (EUROCAE ED-269 / ED-318 "
                                             "JSON) to a world's no-fly zones, with their heights and times")
    p.add_argument("world", help="world JSON (version 1) whose origin and bounds the zones are converted to")
    p.add_argument("zones", help="ED-269 or ED-318 JSON file")
    p.add_argument("-o", "--output", required=True, help="world JSON to write")
    p.add_argument("--include-conditional", action="store_true",
                   help="fly around CONDITIONAL zones too (PROHIBITED and REQ_AUTHORISATION always are)")
    p.add_argument("--from", dest="horizon_from", type=utc_time, metavar="TIME",
                   help="weekly schedules are expanded from this RFC 3339 time (default: today 00:00Z)")
    p.add_argument("--days", type=float_in(0, 366, lo_open=True), default=DEFAULT_HORIZON_DAYS, metavar="N",
                   help=f"... for N days; outside them a scheduled zone counts as in force at all times "
                        f"(default {DEFAULT_HORIZON_DAYS:g})")
    p.add_argument("--geoid-height", type=float_in(-200, 200), default=0.0, metavar="M",
                   help="geoid above the WGS84 ellipsoid at the world's origin, metres, for WGS84 heights "
                        "(default 0: taken as AMSL, with a note)")
    p.set_defaults(func=_import_zones)


def _import_zones(args: argparse.Namespace) -> int:
    import time

    from planner import World
    from planner.time_windows import rfc3339
    from planner.uas_zones import import_zones

    start = args.horizon_from if args.horizon_from is not None else (time.time() // 86400) * 86400
    result = import_zones(World.load(args.world), args.zones, include_conditional=args.include_conditional,
                          horizon_start=start, horizon_days=args.days, geoid_height_m=args.geoid_height)
    result.world.save(args.output)
    for a in result.added:
        when = f"{a['windows']} window(s)" if a["windows"] else "permanent"
        print(f"added    {a['id']}: {a['restriction']}, {a['shape']}, z {a['zmin']:g}..{a['zmax']:g} m, {when}",
              file=sys.stderr)
    for s in result.skipped:
        print(f"skipped  features[{s['index']}] {s['id']}: {s['reason']}", file=sys.stderr)
    for note in result.notes:
        print(f"note     {note}", file=sys.stderr)
    print(f"{args.output}: {len(result.added)} no-fly zones added, {len(result.skipped)} skipped "
          f"(schedules expanded from {rfc3339(start)} for {args.days:g} days); "
          f"{len(result.world.no_fly)} no-fly zones in all", file=sys.stderr)
    return 0


# ---- skyrelay world roadmap (planner roadmap cache) ------------------------------------------------
def _register_roadmap(wsub: argparse._SubParsersAction) -> None:
    from planner.problem import DEFAULT_CLEARANCE_M, DEFAULT_DRONE_RADIUS_M

    p = wsub.add_parser("roadmap", help="build the planner's roadmap of a world ahead of time (cached beside it)")
    p.add_argument("file", help="world JSON (version 1)")
    p.add_argument("--clearance", type=float, default=DEFAULT_CLEARANCE_M, metavar="M",
                   help=f"distance kept from every obstacle, metres (default {DEFAULT_CLEARANCE_M:g})")
    p.add_argument("--drone-radius", type=float, default=DEFAULT_DRONE_RADIUS_M, metavar="M",
                   help=f"radius of the drone, metres (default {DEFAULT_DRONE_RADIUS_M:g})")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.set_defaults(func=_roadmap)


def _roadmap(args: argparse.Namespace) -> int:
    from planner import PlanningError, World
    from planner.roadmap import cache_path, context

    for name in ("clearance", "drone_radius"):
        v = getattr(args, name)
        if not v >= 0 or v == float("inf"):
            raise PlanningError(f"--{name.replace('_', '-')} must be a finite number of metres >= 0, got {v}")
    ctx = context(World.load(args.file), args.clearance, args.drone_radius)
    s = {**ctx.roadmap.summary(), "loaded_from": ctx.loaded_from,
         "cache": str(cache_path(ctx.world, ctx.settings) or "")}
    if args.json:
        print(json.dumps(s))
        return 0
    how = f"loaded from {s['loaded_from']}" if s["loaded_from"] else f"built in {s['build_s']:.2f} s"
    print(f"roadmap    {s['vertices']} vertices, {s['edges']} edges, {len(s['layers'])} planes, "
          f"{s['components']} components, {s['megabytes']:.1f} MB ({how})")
    print(f"planes     {', '.join(f'{h:g}' for h in s['layers'])} m")
    print(f"cache      {s['cache']}")
    return 0


def _generate_city(args: argparse.Namespace) -> int:
    from planner.citygen import generate_city
    from planner.citygen_files import city_geojson, city_world_dict, write_city_osm, write_json

    city = generate_city(args.buildings, args.seed)
    write_json(city_world_dict(city), args.output)
    if args.geojson:
        write_json(city_geojson(city), args.geojson)
    if args.osm:
        write_city_osm(city, args.osm)
    b = city.bounds
    print(f"{args.output}: {city.n_buildings} buildings, {len(city.zone_kinds)} no-fly zones, "
          f"{b[3] - b[0]:g} x {b[4] - b[1]:g} m", file=sys.stderr)
    return 0


__all__ = ["register"]
