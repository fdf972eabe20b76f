"""Worlds from the files people have: GeoJSON footprints and OpenStreetMap extracts; world to GeoJSON.

GeoJSON (RFC 7946): a FeatureCollection of Polygon / MultiPolygon features in [lon, lat], each with a
``height`` property (metres above ground, the top) and an optional ``min_height`` (the bottom), as in
the Simple 3D Buildings convention. A feature whose ``kind`` property is ``"no_fly"`` becomes a no-fly
zone (this is also what :func:`world_to_geojson` writes, so export and import round-trip).

OpenStreetMap (``.osm.pbf`` or ``.osm``, read with pyosmium): every closed way or multipolygon relation
tagged ``building`` (or ``building:part``) becomes a prism; the height is ``height`` (metres, feet with
``ft`` or ``'``), else ``building:levels`` x 3 m (plus ``roof:levels``), else the caller's default;
``min_height`` (else ``building:min_level`` x 3 m) is the bottom.

Choices, with reasons:

* Inner rings (courtyards) are dropped: a prism footprint has no holes, and filling a courtyard is
  conservative (a drone never needs to descend into one).
* A footprint that is not a simple polygon is repaired with shapely's ``make_valid``; its largest part
  is kept and a :class:`WorldWarning` names the OSM object. Nothing is dropped silently.
* Without an explicit origin the origin is the centre of the data's bounding box at altitude 0 and the
  bounds are the footprints' box padded by ``margin_m`` (default 50 m) with a ceiling of
  ``max(120 m, tallest + 30 m)``: 120 m is the usual regulatory ceiling for small drones.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.errors import WorldError, WorldWarning
from planner.geo import Origin, enu_to_geodetic, from_geojson_coordinate, geodetic_to_enu, geojson_coordinate
from planner.json_input import read_json, show
from planner.time_windows import parse_windows, windows_to_json
from planner.world import Bounds, Prism, World
from planner.world_io import MAX_COORDINATE_M, clip_to_bounds, parse_world

__all__ = ["world_from_geojson", "world_from_osm", "world_to_geojson", "parse_height", "LEVEL_HEIGHT_M"]

LEVEL_HEIGHT_M = 3.0
_HEIGHT_RE = re.compile(r"^\s*([0-9]+(?:\.[0-9]+)?)\s*(m|meters|metres|ft|feet|')?\s*$", re.IGNORECASE)


@dataclass
class _Footprint:
    """A footprint in lon/lat before projection."""

    ring: list[tuple[float, float]]  # (lon, lat)
    zmin: float
    zmax: float
    id: str
    no_fly: bool
    tags: dict[str, str]
    windows: tuple[tuple[float, float], ...] = ()


def parse_height(text: str | None) -> float | None:
    """An OSM/GeoJSON height string in metres ("12", "12.5 m", "40 ft", "40'"), or None when unreadable."""
    if text is None:
        return None
    m = _HEIGHT_RE.match(str(text).replace(",", "."))
    if not m:
        return None
    value = float(m.group(1))
    unit = (m.group(2) or "m").lower()
    return value * 0.3048 if unit in ("ft", "feet", "'") else value


# ---------------------------------------------------------------------------------------------- GeoJSON
def world_from_geojson(source: str | Path | dict, origin: Origin | None = None,
                       default_height: float = 10.0, margin_m: float = 50.0) -> World:
    """Read a GeoJSON FeatureCollection of building / no-fly footprints into a :class:`World`."""
    if isinstance(source, dict):
        data, name = source, "<geojson>"
    else:
        name = str(source)
        data = read_json(source, WorldError)
    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        raise WorldError(f"{name}: expected a GeoJSON FeatureCollection")
    features = data.get("features")
    if not isinstance(features, list):
        raise WorldError(f"{name}: features must be a list")
    if origin is None and isinstance(data.get("skyrelay_origin"), dict):
        origin = parse_world({"version": 1, "origin": data["skyrelay_origin"], "bounds": [0, 0, 0, 1, 1, 1]},
                             f"{name}: skyrelay_origin").origin
    footprints: list[_Footprint] = []
    bounds_ring: _Footprint | None = None
    for i, feat in enumerate(features):
        is_bounds, found = _feature_footprints(feat, i, f"{name}: features[{i}]", default_height)
        if is_bounds:
            bounds_ring = found[-1]
        else:
            footprints.extend(found)
    return _assemble(footprints, origin, margin_m, name, bounds_ring)


def _feature_footprints(feat: Any, index: int, where: str, default_height: float) -> tuple[bool, list[_Footprint]]:
    """One GeoJSON Feature's footprints (one per polygon of a MultiPolygon) and whether it is the
    world's ``bounds`` feature; ``where`` names the feature in errors."""
    if not isinstance(feat, dict) or not isinstance(feat.get("geometry"), dict):
        raise WorldError(f"{where}: not a Feature with a geometry")
    props = feat.get("properties") or {}
    if not isinstance(props, dict):
        raise WorldError(f"{where}: properties must be an object")
    fid = props.get("id", feat.get("id", f"f{index}"))
    if isinstance(fid, (dict, list)):
        raise WorldError(f"{where}: id must be a string or a number, got {show(fid)}")
    fid = str(fid)
    where += f" (id {show(fid)})"
    zmax = _prop_height(props, "height", where, default_height)
    zmin = _prop_height(props, "min_height", where, 0.0)
    if not zmax > zmin:
        raise WorldError(f"{where}: height {zmax} is not above min_height {zmin}")
    no_fly = props.get("kind") == "no_fly"
    windows: tuple[tuple[float, float], ...] = ()
    if "windows" in props:  # a windowed no-fly zone, as world_to_geojson writes it
        if not no_fly:
            raise WorldError(f"{where}: properties.windows: only a feature of kind no_fly has windows")
        windows = parse_windows(props["windows"], f"{where}: properties.windows")
    tags = {k: str(v) for k, v in props.items()
            if k not in ("height", "min_height", "id", "kind", "windows") and isinstance(v, (str, int, float))}
    rings = _geometry_rings(feat["geometry"], where)
    found = []
    for j, ring in enumerate(rings):
        pid = fid if len(rings) == 1 else f"{fid}-{j}"
        found.append(_Footprint(ring, zmin, zmax, pid, no_fly, tags, windows))
    return props.get("kind") == "bounds", found


def _geometry_rings(geom: dict[str, Any], where: str) -> list[list[tuple[float, float]]]:
    """The outer ring of each polygon of a (Multi)Polygon geometry as (lon, lat) degrees."""
    gtype, coords = geom.get("type"), geom.get("coordinates")
    if gtype == "Polygon":
        polys = [coords]
    elif gtype == "MultiPolygon":
        polys = coords
    else:
        raise WorldError(f"{where}: geometry type {gtype!r} is not Polygon or MultiPolygon")
    rings = []
    for poly in polys:
        try:
            ring = [from_geojson_coordinate(c)[:2][::-1] for c in poly[0]]
            if not all(math.isfinite(v) for p in ring for v in p):
                raise ValueError("not finite")
        except (TypeError, IndexError, KeyError, ValueError, OverflowError):
            raise WorldError(f"{where}: coordinates are not [lon, lat] positions") from None
        if len(ring) < 3:
            raise WorldError(f"{where}: a polygon ring has {len(ring)} position(s); a footprint needs 3")
        rings.append(ring)
    return rings


def _prop_height(props: dict[str, Any], key: str, where: str, default: float) -> float:
    value = props.get(key)
    if value is None:
        return default
    h = float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else parse_height(value)
    if h is None or not math.isfinite(h) or abs(h) > MAX_COORDINATE_M:
        raise WorldError(f"{where}: property {key} {value!r} is not a height in metres")
    return h


# -------------------------------------------------------------------------------------- OpenStreetMap
def world_from_osm(path: str | Path, default_height: float = 10.0, origin: Origin | None = None,
                   margin_m: float = 50.0) -> World:
    """Read the buildings of an OSM extract (.osm.pbf, .osm, .osm.bz2) into a :class:`World`."""
    import osmium

    path = Path(path)
    if not path.is_file():
        raise WorldError(f"{path}: no such file")
    footprints: list[_Footprint] = []

    class Buildings(osmium.SimpleHandler):
        def area(self, a) -> None:
            tags = a.tags
            if "building" not in tags:
                return
            oid = ("w" if a.from_way() else "r") + str(a.orig_id())
            zmax, zmin = _osm_heights(tags, default_height)
            if not zmax > zmin:
                if "height" in tags or "building:levels" in tags:
                    warnings.warn(f"{path}: {oid}: min_height {zmin} >= height {zmax}; using 0..{zmax}",
                                  WorldWarning, stacklevel=2)
                    zmin = 0.0
                else:  # an elevated part with no height of its own: give it the default thickness
                    zmax = zmin + default_height
            keep = {k: tags[k] for k in ("name", "building", "addr:street", "addr:housenumber") if k in tags}
            outers = list(a.outer_rings())
            for j, outer in enumerate(outers):
                ring = [(n.lon, n.lat) for n in outer]
                pid = oid if len(outers) == 1 else f"{oid}-{j}"
                footprints.append(_Footprint(ring, zmin, zmax, pid, False, dict(keep)))

    try:
        Buildings().apply_file(str(path), locations=True)
    except RuntimeError as exc:
        raise WorldError(f"{path}: not a readable OSM file ({exc})") from None
    if not footprints:
        raise WorldError(f"{path}: no buildings found")
    return _assemble(footprints, origin, margin_m, str(path))


def _osm_heights(tags, default_height: float) -> tuple[float, float]:
    zmax = parse_height(tags.get("height"))
    if zmax is None:
        levels = parse_height(tags.get("building:levels"))
        roof = parse_height(tags.get("roof:levels")) or 0.0
        zmax = (levels + roof) * LEVEL_HEIGHT_M if levels else default_height
    zmin = parse_height(tags.get("min_height"))
    if zmin is None:
        min_level = parse_height(tags.get("building:min_level"))
        zmin = min_level * LEVEL_HEIGHT_M if min_level else 0.0
    return zmax, zmin


# ------------------------------------------------------------------------------------------ assembly
def _assemble(footprints: list[_Footprint], origin: Origin | None, margin_m: float, name: str,
              bounds_ring: _Footprint | None = None) -> World:
    if not footprints:
        raise WorldError(f"{name}: no footprints found")
    lons = np.array([p[0] for f in footprints for p in f.ring])
    lats = np.array([p[1] for f in footprints for p in f.ring])
    if not (np.all(np.abs(lats) <= 90) and np.all(np.abs(lons) <= 180)):
        raise WorldError(f"{name}: coordinates outside [-90, 90] latitude or [-180, 180] longitude")
    if origin is None:
        origin = Origin(float((lats.min() + lats.max()) / 2), float((lons.min() + lons.max()) / 2), 0.0)
    prisms: list[tuple[bool, Prism]] = []
    for f in footprints:
        lon, lat = np.array(f.ring).T
        x, y, _ = geodetic_to_enu(lat, lon, np.full_like(lat, origin.alt), origin)
        poly = _simple_polygon(np.column_stack([x, y]), f"{name}: {f.id}")
        if poly is None:
            continue
        ring = np.round(np.asarray(poly.exterior.coords)[:-1], 3)
        prisms.append((f.no_fly, Prism(ring, f.zmin, f.zmax, f.id, "polygon", None, f.tags, f.windows)))
    if bounds_ring is not None:
        lon, lat = np.array(bounds_ring.ring).T
        x, y, _ = geodetic_to_enu(lat, lon, np.full_like(lat, origin.alt), origin)
        bounds = Bounds(float(np.round(x.min(), 3)), float(np.round(y.min(), 3)), bounds_ring.zmin,
                        float(np.round(x.max(), 3)), float(np.round(y.max(), 3)), bounds_ring.zmax)
    else:
        allxy = np.vstack([p.footprint for _, p in prisms])
        tallest = max(p.zmax for _, p in prisms)
        lo, hi = allxy.min(axis=0) - margin_m, allxy.max(axis=0) + margin_m
        bounds = Bounds(float(np.floor(lo[0])), float(np.floor(lo[1])), 0.0, float(np.ceil(hi[0])),
                        float(np.ceil(hi[1])), float(max(120.0, math.ceil(tallest + 30.0))))
    obstacles = tuple(clip_to_bounds(p, bounds, f"{name}: {p.id}") for nf, p in prisms if not nf)
    no_fly = tuple(clip_to_bounds(p, bounds, f"{name}: {p.id}") for nf, p in prisms if nf)
    return World(origin, bounds, obstacles, no_fly, source=name)


def _simple_polygon(xy: np.ndarray, where: str) -> Polygon | None:
    if len(xy) > 1 and np.allclose(xy[0], xy[-1]):
        xy = xy[:-1]
    keep = np.ones(len(xy), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(xy, axis=0)) > 1e-3, axis=1)
    xy = xy[keep]
    if len(xy) < 3:
        warnings.warn(f"{where}: footprint has fewer than 3 distinct points; left out", WorldWarning,
                      stacklevel=3)
        return None
    poly = Polygon(xy)
    if poly.is_valid and poly.area > 0:
        return shapely.geometry.polygon.orient(poly, 1.0)
    fixed = shapely.make_valid(poly)
    parts = [g for g in getattr(fixed, "geoms", [fixed]) if g.geom_type == "Polygon" and g.area > 0]
    if not parts:
        warnings.warn(f"{where}: footprint has no area; left out", WorldWarning, stacklevel=3)
        return None
    best = max(parts, key=lambda g: g.area)
    warnings.warn(f"{where}: footprint was not a simple polygon; repaired", WorldWarning, stacklevel=3)
    return shapely.geometry.polygon.orient(Polygon(best.exterior), 1.0)


# --------------------------------------------------------------------------------------------- export
def world_to_geojson(world: World) -> dict[str, Any]:
    """The world's prisms as a GeoJSON FeatureCollection in [lon, lat] (for QGIS and web maps).

    Properties: ``id``, ``kind`` ("obstacle" or "no_fly"), ``height`` (zmax, metres above the origin)
    and ``min_height`` (zmin), a windowed zone's ``windows`` (as in the world file); tags are copied.
    The bounds are a feature of kind "bounds", and the origin is the foreign member ``skyrelay_origin``
    (RFC 7946 section 6.1), so :func:`world_from_geojson` reads the same world back.
    """
    features = []
    for kind, group in (("obstacle", world.obstacles), ("no_fly", world.no_fly)):
        for p in group:
            features.append(_feature(world, p.footprint, kind, p.id, p.zmin, p.zmax, p.tags, p.windows))
    b = world.bounds
    corners = np.array([[b.xmin, b.ymin], [b.xmax, b.ymin], [b.xmax, b.ymax], [b.xmin, b.ymax]])
    features.append(_feature(world, corners, "bounds", "bounds", b.zmin, b.zmax, {}))
    return {"type": "FeatureCollection", "skyrelay_origin": world.origin.to_dict(), "features": features}


def _feature(world: World, xy: np.ndarray, kind: str, pid: str | None, zmin: float, zmax: float,
             tags: dict[str, str], windows: tuple[tuple[float, float], ...] = ()) -> dict[str, Any]:
    lat, lon, _ = enu_to_geodetic(xy[:, 0], xy[:, 1], np.zeros(len(xy)), world.origin)
    ring = [geojson_coordinate(round(float(a), 9), round(float(o), 9)) for a, o in zip(lat, lon, strict=True)]
    ring.append(ring[0])
    props: dict[str, Any] = dict(tags)
    props.update({"kind": kind, "height": zmax, "min_height": zmin})
    if pid is not None:
        props["id"] = pid
    if windows:
        props["windows"] = windows_to_json(windows)
    return {"type": "Feature", "properties": props, "geometry": {"type": "Polygon", "coordinates": [ring]}}
