"""Parsing and validation of world JSON (version 1) into :class:`planner.world.World`.

Every rejection is a :class:`WorldError` whose message starts with the file, then the obstacle (its
list, index and id) and the field, for instance
``city.json: obstacles[3] (id 'b17'): zmax 5.0 is not above zmin 10.0``.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, NamedTuple

import numpy as np
from shapely.geometry import Polygon

from planner.errors import WorldError
from planner.geo import Origin
from planner.json_input import finite_number, show
from planner.prism import FORMAT_VERSION, Bounds, Prism, warn_clipped
from planner.time_windows import parse_windows

__all__ = ["parse_world", "clip_to_bounds", "within_bounds", "coordinate", "parse_outline", "MAX_COORDINATE_M"]

_PRISM_KEYS = {"box", "polygon", "circle", "zmin", "zmax", "id", "tags", "windows"}

MAX_COORDINATE_M = 1.0e7
"""Largest coordinate, height or radius a world may hold, metres. A local ENU frame is a flat-earth
approximation good to tens of kilometres; 10,000 km (a quarter of the Earth's circumference) is far past
any sensible world and far below where float arithmetic and polygon clipping lose meaning (1e308 bounds
overflow an area to inf)."""


def coordinate(value: Any, where: str, limit: float = MAX_COORDINATE_M) -> float:
    """A finite JSON number with ``|value| <= limit`` (metres, unless the caller says otherwise), else a
    :class:`WorldError` naming ``where``: the check of every coordinate, height and radius of a world,
    shared by the file reader and the HTTP API (``skyrelay.service.models``)."""
    v = finite_number(value, where, WorldError)
    if abs(v) > limit:
        raise WorldError(f"{where} {v:g} is beyond +-{limit:g} (the largest a world allows)")
    return v


def _numbers(value: Any, n: int, where: str) -> list[float]:
    if not isinstance(value, list) or len(value) != n:
        raise WorldError(f"{where} must be a list of {n} numbers, got {show(value)}")
    return [coordinate(v, f"{where}[{i}]") for i, v in enumerate(value)]


class WorldParts(NamedTuple):
    """A world file's validated contents, which :meth:`planner.world.World.from_dict` assembles."""

    origin: Origin
    bounds: Bounds
    obstacles: tuple[Prism, ...]
    no_fly: tuple[Prism, ...]


def parse_world(data: Any, source: str) -> WorldParts:
    if not isinstance(data, dict):
        raise WorldError(f"{source}: a world is a JSON object, got {type(data).__name__}")
    version = data.get("version")
    if version != FORMAT_VERSION:
        raise WorldError(f"{source}: version: unknown world format version {show(version)} (expected 1)")
    unknown = set(data) - {"version", "origin", "bounds", "obstacles", "no_fly"}
    if unknown:
        raise WorldError(f"{source}: unknown field(s) {show(sorted(unknown))}")
    origin = _parse_origin(data.get("origin"), source)
    b = _numbers(data.get("bounds"), 6, f"{source}: bounds")
    bounds = Bounds(*b)
    if not (bounds.xmax > bounds.xmin and bounds.ymax > bounds.ymin and bounds.zmax > bounds.zmin):
        raise WorldError(f"{source}: bounds {b} are empty (each max must exceed its min)")
    groups = {}
    for group in ("obstacles", "no_fly"):
        items = data.get(group, [])
        if not isinstance(items, list):
            raise WorldError(f"{source}: {group} must be a list")
        groups[group] = tuple(_parse_prism(item, i, group, source, bounds) for i, item in enumerate(items))
    return WorldParts(origin, bounds, groups["obstacles"], groups["no_fly"])


def _parse_origin(o: Any, source: str) -> Origin:
    if not isinstance(o, dict):
        raise WorldError(f"{source}: origin must be an object with lat, lon and alt")
    lat = coordinate(o.get("lat"), f"{source}: origin.lat")
    lon = coordinate(o.get("lon"), f"{source}: origin.lon")
    alt = coordinate(o.get("alt", 0.0), f"{source}: origin.alt", limit=1.0e5)
    if not -90.0 <= lat <= 90.0:
        raise WorldError(f"{source}: origin.lat {lat} is outside [-90, 90]")
    if not -180.0 <= lon <= 180.0:
        raise WorldError(f"{source}: origin.lon {lon} is outside [-180, 180]")
    return Origin(lat, lon, alt)


def _parse_prism(item: Any, index: int, group: str, source: str, bounds: Bounds) -> Prism:
    where = f"{source}: {group}[{index}]"
    if not isinstance(item, dict):
        raise WorldError(f"{where}: must be an object with box, polygon or circle")
    pid = item.get("id")
    if pid is not None and not isinstance(pid, str):
        raise WorldError(f"{where}: id must be a string, got {show(pid)}")
    if pid is not None:
        where += f" (id {show(pid)})"
    unknown = set(item) - _PRISM_KEYS
    if unknown:
        raise WorldError(f"{where}: unknown field(s) {show(sorted(unknown))}")
    tags = item.get("tags", {})
    if not isinstance(tags, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in tags.items()):
        raise WorldError(f"{where}: tags must be an object of strings")
    windows = ()
    if "windows" in item:
        if group != "no_fly":
            raise WorldError(f"{where}: windows: only a no_fly zone is in force in time windows; a building "
                             "stands at all times")
        windows = parse_windows(item["windows"], f"{where}: windows")
    kinds = [k for k in ("box", "polygon", "circle") if k in item]
    if len(kinds) != 1:
        raise WorldError(f"{where}: needs exactly one of box, polygon or circle, has {kinds or 'none'}")
    kind = kinds[0]
    if kind == "box":
        prism = _parse_box(item, pid, where)
    else:
        zmin = coordinate(item.get("zmin"), f"{where}: zmin")
        zmax = coordinate(item.get("zmax"), f"{where}: zmax")
        if not zmax > zmin:
            raise WorldError(f"{where}: zmax {zmax} is not above zmin {zmin}")
        if kind == "circle":
            cx, cy, r = _numbers(item["circle"], 3, f"{where}: circle")
            if not r > 0:
                raise WorldError(f"{where}: circle radius {r} must be > 0")
            prism = Prism.circular(cx, cy, r, zmin, zmax, pid)
        else:
            prism = _parse_polygon(item["polygon"], zmin, zmax, pid, where)
        if tags:
            prism = Prism(prism.footprint, prism.zmin, prism.zmax, prism.id, prism.kind, prism.circle, dict(tags))
    if windows:
        prism = replace(prism, windows=windows)
    return clip_to_bounds(prism, bounds, where)


def _parse_box(item: dict[str, Any], pid: str | None, where: str) -> Prism:
    """A prism's ``box``: ``[xmin, ymin, zmin, xmax, ymax, zmax]`` ENU metres, its heights its own."""
    x0, y0, z0, x1, y1, z1 = _numbers(item["box"], 6, f"{where}: box")
    if "zmin" in item or "zmax" in item:
        raise WorldError(f"{where}: a box carries its heights; zmin/zmax are not allowed beside it")
    if not (x1 > x0 and y1 > y0):
        raise WorldError(f"{where}: box {show(item['box'])} has an empty footprint (xmax <= xmin or ymax <= ymin)")
    if not z1 > z0:
        raise WorldError(f"{where}: box zmax {z1} is not above zmin {z0}")
    return Prism.box(x0, y0, z0, x1, y1, z1, pid)


def _parse_polygon(points: Any, zmin: float, zmax: float, pid: str | None, where: str) -> Prism:
    return Prism(parse_outline(points, f"{where}: polygon"), zmin, zmax, pid, "polygon")


def parse_outline(points: Any, where: str) -> np.ndarray:
    """A footprint outline, a JSON list of [x, y] ENU metres, as an (n, 2) array; else a
    :class:`WorldError` whose message starts with ``where``. Refused: not a list of pairs of finite
    numbers within :data:`MAX_COORDINATE_M`, fewer than 3 points, the first point repeated at the end,
    and an outline that is not simple (crossing itself, or of zero area). The one check of an outline,
    shared by the world file's reader and ``POST /no-fly``."""
    if not isinstance(points, list):
        raise WorldError(f"{where} must be a list of [x, y] points")
    pts = [_numbers(p, 2, f"{where}[{i}]") for i, p in enumerate(points)]
    if len(pts) >= 2 and pts[0] == pts[-1]:
        raise WorldError(f"{where} repeats its first point at the end; list each corner once")
    if len(pts) < 3:
        raise WorldError(f"{where} has {len(pts)} point(s); a footprint needs at least 3")
    poly = Polygon(pts)
    if not poly.is_valid or poly.area <= 0:
        from shapely.validation import explain_validity

        raise WorldError(f"{where} is not simple ({explain_validity(poly)})")
    return np.asarray(pts, dtype=float)


def clip_to_bounds(prism: Prism, bounds: Bounds, where: str) -> Prism:
    """Clip a footprint that straddles the bounds (with a warning); reject a prism wholly outside.

    Heights are kept as written (lossless): a top above the ceiling or a bottom below the floor changes
    nothing for planning, which treats the ceiling and the floor as closed.
    """
    clipped = within_bounds(prism, bounds, where)
    if clipped is not prism:
        warn_clipped(f"{where}: straddles the bounds; footprint clipped to them")
    return clipped


def within_bounds(prism: Prism, bounds: Bounds, where: str) -> Prism:
    """:func:`clip_to_bounds` without the warning: ``prism`` itself when it lies within ``bounds``, a new,
    clipped prism when it straddles them (the caller tells by identity), a :class:`WorldError` naming
    ``where`` when it lies wholly outside. For a caller that reports the clipping in its own answer
    (``POST /no-fly``), where a process-wide warning filter would race between requests."""
    x0, y0, z0, x1, y1, z1 = prism.bbox
    b = bounds
    if z0 >= b.zmax or z1 <= b.zmin:
        raise WorldError(f"{where}: lies wholly outside the bounds {list(b.as_tuple())} (heights {z0}..{z1})")
    if x0 >= b.xmin and y0 >= b.ymin and x1 <= b.xmax and y1 <= b.ymax:
        return prism
    footprint = prism.shape.intersection(b.footprint)
    if footprint.is_empty or footprint.area <= 0:
        raise WorldError(f"{where}: lies wholly outside the bounds {list(b.as_tuple())}")
    if footprint.geom_type != "Polygon":
        footprint = max(footprint.geoms, key=lambda g: g.area)
    if prism.kind == "box":
        fx0, fy0, fx1, fy1 = footprint.bounds
        return replace(Prism.box(fx0, fy0, z0, fx1, fy1, z1, prism.id), windows=prism.windows)
    ring = np.asarray(footprint.exterior.coords)[:-1]
    return Prism(ring, z0, z1, prism.id, "polygon", None, dict(prism.tags), prism.windows)
