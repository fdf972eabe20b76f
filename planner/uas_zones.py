"""Published UAS geographical zones (EUROCAE ED-269, and ED-318 where it differs) into a world's no-fly zones.

What the field set is based on (ED-269 and ED-318 themselves are sold by EUROCAE, not read here): the
InterUSS ``uas_standards`` Python models of both formats (``src/uas_standards/eurocae_ed269.py``:
``ED269Schema``, ``UASZoneVersion``, ``UASZoneAirspaceVolume``, ``CircleOrPolygonType``,
``ApplicableTimePeriod``, ``DailyPeriod``, ``ED269TimeType``; ``src/uas_standards/eurocae_ed318.py``:
``ED318Schema``, ``Feature``, ``UASZone``, ``VerticalLayer``, ``ExtentCircle``, ``TimePeriod``) and their
sample file ``tests/test_eurocae_ed269.json`` (the Swiss test zones of the InterUSS geo-awareness tests:
circles, polygons, several volumes a zone, AGL and AMSL limits in M and FT, a weekend schedule).

**ED-269** is ``{"title", "description", "features": [UASZoneVersion, ...]}``; a zone has ``identifier``,
``country`` (three letters), ``name``, ``type`` (COMMON / CUSTOMIZED), ``restriction`` (PROHIBITED,
REQ_AUTHORISATION, CONDITIONAL, NO_RESTRICTION), ``reason`` (a list of AIR_TRAFFIC, SENSITIVE, PRIVACY,
POPULATION, NATURE, NOISE, FOREIGN_TERRITORY, EMERGENCY, OTHER), ``applicability`` (a list of periods:
``permanent`` YES/NO, ``startDateTime``, ``endDateTime``, ``schedule`` of daily periods) and ``geometry``
(a list of volumes: ``uomDimensions`` M/FT, ``lowerLimit`` / ``upperLimit``, ``lowerVerticalReference`` /
``upperVerticalReference`` AGL/AMSL/WGS84, ``horizontalProjection`` a ``Polygon`` with GeoJSON
``coordinates`` or a ``Circle`` with ``center`` and ``radius``). The other fields (``title``,
``restrictionConditions``, ``region``, ``otherReasonInfo``, ``regulationExemption``, ``uSpaceClass``,
``message``, ``zoneAuthority``, ``extendedProperties``) are checked for their type and not used.

**ED-318** is a GeoJSON ``FeatureCollection`` with ``metadata``: each feature's ``properties`` is the zone
(``type`` is the restriction, spelt REQ_AUTHORIZATION, plus USPACE; ``variant`` COMMON/CUSTOMIZED;
``name``, ``message`` and ``otherReasonInfo`` lists of ``{"text", "lang"}``; ``limitedApplicability``,
absent for a permanent zone, a list of periods without ``permanent``), and its ``geometry`` a GeoJSON
``Polygon``, ``MultiPolygon`` or ``Point`` with ``extent`` ``{"subType": "Circle", "radius"}``, each
carrying its vertical ``layer`` (``lower``/``upper``, ``lowerReference``/``upperReference``, ``uom`` m/ft).

Choices, with reasons:

* **Which zones.** PROHIBITED and REQ_AUTHORISATION are flown around (we hold no authorisation);
  CONDITIONAL only with ``include_conditional`` (its conditions may allow us); NO_RESTRICTION never, nor
  ED-318's USPACE (airspace flown with U-space services, not around). A zone skipped, and a zone wholly
  outside the world's bounds, is listed in :attr:`ZoneImport.skipped` with the reason: nothing silently.
  Every field of a skipped zone is checked all the same.
* **One no-fly entry a volume.** A zone is one ``no_fly`` entry of the world, ``id`` its identifier;
  a zone of several volumes (a "wedding cake" of rising floors) is one entry a volume, ids
  ``IDENT#0``, ``IDENT#1``, ..., as one prism has one floor and one top. ``tags`` keep ``name``,
  ``restriction``, ``reason``, ``country`` and ``source`` (the format and the file's name).
* **Positions** are [lon, lat] (GeoJSON order, as the InterUSS sample writes circle centres too),
  converted with the world's origin (:func:`planner.geo.geodetic_to_enu`) vertex by vertex; edges are
  straight in ENU. A polygon's holes are filled (a prism has none; filling is the safe side).
* **Circles** become the world's ``circle`` entries: every planner sees the circumscribed
  :data:`planner.prism.CIRCLE_SIDES`-gon (32 sides), which contains the circle. The ENU radius is the
  largest ENU distance from the centre of 72 points on the geodesic circle of the published radius
  (:func:`pymap3d.vincenty.vreckon`), so the local flat frame's distortion cannot put a point of the
  real circle outside. ED-269's radius is in ``uomDimensions`` (the unit of the volume's dimensions);
  ED-318's ``extent`` radius in metres.
* **Heights.** The world's z = 0 is the ground, at the origin's altitude (AMSL), and the world knows no
  terrain (:mod:`planner.world`). So AGL heights are z as they are; AMSL heights are
  ``h - origin.alt``; WGS84 (ellipsoidal) heights are ``h - geoid_height_m - origin.alt``, where
  ``geoid_height_m`` is the geoid's height above the ellipsoid at the origin (the caller's; 0 by
  default, which takes WGS84 heights as AMSL as :mod:`planner.geo` does, and says so in a note).
  Feet are 0.3048 m. A missing (``null``) lower limit is the world's floor, a missing upper limit its
  ceiling (nothing may fly over it).
* **Times** (:mod:`planner.zone_schedule`, :mod:`planner.time_windows`): a permanent period makes the
  zone permanent (no ``windows``); otherwise each period's ``startDateTime`` .. ``endDateTime`` (either
  may be missing: open on that side) is a window, and a period with a ``schedule`` is expanded over the
  horizon ``horizon_start`` .. ``horizon_end`` into one window a day it applies, and in force at all
  times outside the horizon. ``permanent`` YES beside dates or a schedule is refused as contradictory;
  ED-318's daylight events (sunrise, sunset) are refused as unsupported.
* **Ids** must be unique: a zone whose id is already in the world or in the file is refused.
* ED-269's identifier is at most 7 characters in its schema, but published and sample files use longer
  ones ("Lausanne Airport"); any non-empty string of at most 200 characters is taken.

Every refusal is a :class:`WorldError` of one line naming the file, the feature's index and
identifier and the field, for instance
``zones.json: features[2] (identifier 'EFHK-T'): geometry[0].lowerVerticalReference must be one of ...``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from pymap3d.vincenty import vreckon

from planner.errors import WorldError
from planner.geo import Origin, geodetic_to_enu
from planner.json_input import finite_number, read_json, show
from planner.prism import Prism
from planner.time_windows import Window, parse_rfc3339
from planner.world import World
from planner.world_io import MAX_COORDINATE_M, parse_outline, within_bounds
from planner.zone_schedule import WEEKDAYS, DailyPeriod, expand_schedule, merge_windows, time_of_day

__all__ = ["ZoneImport", "import_zones", "FOOT_M", "CIRCLE_SAMPLES", "DEFAULT_HORIZON_DAYS"]

FOOT_M = 0.3048
CIRCLE_SAMPLES = 72
DEFAULT_HORIZON_DAYS = 7.0

_RESTRICTIONS = ("PROHIBITED", "REQ_AUTHORISATION", "CONDITIONAL", "NO_RESTRICTION")
_ED318_TYPES = ("USPACE", "PROHIBITED", "REQ_AUTHORIZATION", "REQ_AUTHORISATION", "CONDITIONAL", "NO_RESTRICTION")
_REASONS = ("AIR_TRAFFIC", "SENSITIVE", "PRIVACY", "POPULATION", "NATURE", "NOISE", "FOREIGN_TERRITORY",
            "EMERGENCY", "DAR", "OTHER")
_REFERENCES = ("AGL", "AMSL", "WGS84")
_ED269_KEYS = {"title", "identifier", "country", "name", "type", "restriction", "restrictionConditions", "region",
               "reason", "otherReasonInfo", "regulationExemption", "uSpaceClass", "message", "applicability",
               "zoneAuthority", "geometry", "extendedProperties"}
_ED318_KEYS = {"identifier", "country", "name", "type", "variant", "restrictionConditions", "region", "reason",
               "otherReasonInfo", "regulationExemption", "message", "extendedProperties", "limitedApplicability",
               "zoneAuthority", "dataSource"}
_VOLUME_KEYS = {"uomDimensions", "lowerLimit", "lowerVerticalReference", "upperLimit", "upperVerticalReference",
                "horizontalProjection"}


@dataclass(frozen=True)
class ZoneImport:
    """The world with the zones added, and what was done with each zone (for the command's summary).

    ``added``: per no-fly entry ``{"id", "restriction", "shape", "zmin", "zmax", "windows"}`` (``windows``
    the count, 0 for a permanent zone); ``skipped``: per zone ``{"index", "id", "reason"}``; ``notes``:
    conversions the caller should know of (clipped to the bounds, WGS84 heights without a geoid height)."""

    world: World
    added: list[dict[str, Any]] = field(default_factory=list)
    skipped: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


@dataclass
class _Zone:
    """One zone as read, before it becomes prisms."""

    identifier: str
    restriction: str
    tags: dict[str, str]
    # {"ring": (n, 2) lon/lat or None, "circle": (lon, lat, r_m) or None, "zmin", "zmax", "where" (the volume),
    # "ring_where" (a polygon's coordinates)}
    volumes: list[dict[str, Any]]
    windows: tuple[Window, ...]  # () = permanent


def import_zones(world: World, source: str | Path, *, include_conditional: bool = False,
                 horizon_start: float, horizon_days: float = DEFAULT_HORIZON_DAYS,
                 geoid_height_m: float = 0.0) -> ZoneImport:
    """``world`` with the zones of the ED-269 / ED-318 file ``source`` added to its no-fly zones (module
    docstring). ``horizon_start``: Unix seconds UTC where schedules are expanded from, for
    ``horizon_days`` days; ``geoid_height_m``: geoid above the WGS84 ellipsoid at the origin, metres."""
    name = str(source)
    data = read_json(source, WorldError)
    if not isinstance(data, dict) or not isinstance(data.get("features"), list):
        raise WorldError(f"{name}: not an ED-269 or ED-318 file: an object with a list of features is expected")
    ed318 = data.get("type") == "FeatureCollection"
    reader = _Reader(name, world, horizon_start, horizon_start + horizon_days * 86400.0, geoid_height_m,
                     "ED-318" if ed318 else "ED-269")
    for key in ("title", "description", "name"):
        if key in data and not isinstance(data[key], str):
            raise WorldError(f"{name}: {key} must be a string, got {show(data[key])}")
    if ed318 and not isinstance(data.get("metadata", {}), dict):
        raise WorldError(f"{name}: metadata must be an object")
    _only(data, ({"type", "name", "metadata", "title", "bbox", "features"} if ed318 else
                 {"title", "description", "features"}), name)
    zones = [(i, reader.ed318_zone(f, i) if ed318 else reader.ed269_zone(f, i)) for i, f in enumerate(data["features"])]
    return reader.assemble(zones, include_conditional)


class _Reader:
    """The checks and conversions of one file, each naming the file, feature and field."""

    def __init__(self, name: str, world: World, horizon_start: float, horizon_end: float, geoid_height_m: float,
                 fmt: str) -> None:
        self.name, self.world, self.fmt = name, world, fmt
        self.origin: Origin = world.origin
        self.horizon = (horizon_start, horizon_end)
        self.geoid_height_m = geoid_height_m
        self.notes: list[str] = []
        self.wgs84_used = False

    # ---- ED-269 ----------------------------------------------------------------------------------
    def ed269_zone(self, f: Any, i: int) -> _Zone:
        where = f"{self.name}: features[{i}]"
        if not isinstance(f, dict):
            raise WorldError(f"{where}: a zone is an object (UASZoneVersion), got {show(f)}")
        ident = _text(f.get("identifier"), f"{where}: identifier", required=True)
        where += f" (identifier {show(ident)})"
        _only(f, _ED269_KEYS, where)
        country = _country(f.get("country"), where)
        name = _text(f.get("name"), f"{where}: name")
        _choice(f.get("type"), ("COMMON", "CUSTOMIZED"), f"{where}: type")
        restriction = _choice(f.get("restriction"), _RESTRICTIONS, f"{where}: restriction")
        reasons = _reasons(f.get("reason"), where)
        for key in ("title", "otherReasonInfo", "message"):
            _text(f.get(key), f"{where}: {key}")
        _common_fields(f, where)
        if "uSpaceClass" in f and not (isinstance(f["uSpaceClass"], str) or (
                isinstance(f["uSpaceClass"], list) and all(isinstance(c, str) for c in f["uSpaceClass"]))):
            raise WorldError(f"{where}: uSpaceClass must be a string or a list of strings")
        periods = f.get("applicability")
        if not isinstance(periods, list) or not periods:
            raise WorldError(f"{where}: applicability must be a non-empty list of periods, got {show(periods)}")
        windows = self._windows([self._period(p, f"{where}: applicability[{j}]", ed318=False)
                                 for j, p in enumerate(periods)])
        geometry = f.get("geometry")
        if not isinstance(geometry, list) or not geometry:
            raise WorldError(f"{where}: geometry must be a non-empty list of volumes, got {show(geometry)}")
        volumes = [self._ed269_volume(v, f"{where}: geometry[{k}]") for k, v in enumerate(geometry)]
        return _Zone(ident, restriction, self._tags(name, restriction, reasons, country), volumes, windows)

    def _ed269_volume(self, v: Any, where: str) -> dict[str, Any]:
        if not isinstance(v, dict):
            raise WorldError(f"{where} must be an object (UASZoneAirspaceVolume), got {show(v)}")
        _only(v, _VOLUME_KEYS, where)
        unit = _unit(v.get("uomDimensions"), f"{where}.uomDimensions")
        zmin, zmax = self._heights(v.get("lowerLimit"), v.get("lowerVerticalReference"), v.get("upperLimit"),
                                   v.get("upperVerticalReference"), unit, where,
                                   ("lowerLimit", "lowerVerticalReference", "upperLimit", "upperVerticalReference"))
        hp = v.get("horizontalProjection")
        at = f"{where}.horizontalProjection"
        if not isinstance(hp, dict):
            raise WorldError(f"{at} must be an object, got {show(hp)}")
        kind = _choice(hp.get("type"), ("Polygon", "Circle"), f"{at}.type")
        if kind == "Circle":
            _only(hp, {"type", "center", "radius"}, at)
            lon, lat = _position(hp.get("center"), f"{at}.center")
            radius = _positive(hp.get("radius"), f"{at}.radius") * unit
            return {"ring": None, "circle": (lon, lat, radius), "zmin": zmin, "zmax": zmax, "where": where}
        _only(hp, {"type", "coordinates"}, at)
        return {"ring": _polygon(hp.get("coordinates"), f"{at}.coordinates"), "circle": None, "zmin": zmin,
                "zmax": zmax, "where": where, "ring_where": f"{at}.coordinates"}

    # ---- ED-318 ----------------------------------------------------------------------------------
    def ed318_zone(self, f: Any, i: int) -> _Zone:
        where = f"{self.name}: features[{i}]"
        if not isinstance(f, dict) or f.get("type") != "Feature":
            raise WorldError(f"{where}: a zone is a GeoJSON Feature, got {show(f)}")
        _only(f, {"type", "id", "properties", "geometry", "bbox"}, where)
        p = f.get("properties")
        if not isinstance(p, dict):
            raise WorldError(f"{where}: properties must be an object (UASZone), got {show(p)}")
        ident = _text(p.get("identifier"), f"{where}: properties.identifier", required=True)
        where += f" (identifier {show(ident)})"
        _only(p, _ED318_KEYS, f"{where}: properties")
        country = _country(p.get("country"), f"{where}: properties")
        names = _texts(p.get("name"), f"{where}: properties.name")
        for key in ("otherReasonInfo", "message"):
            _texts(p.get(key), f"{where}: properties.{key}")
        restriction = _choice(p.get("type"), _ED318_TYPES, f"{where}: properties.type")
        restriction = "REQ_AUTHORISATION" if restriction == "REQ_AUTHORIZATION" else restriction
        _choice(p.get("variant"), ("COMMON", "CUSTOMIZED"), f"{where}: properties.variant")
        reasons = _reasons(p.get("reason"), f"{where}: properties")
        _common_fields(p, f"{where}: properties")
        periods = p.get("limitedApplicability")
        if periods is None:
            windows: tuple[Window, ...] = ()
        elif not isinstance(periods, list) or not periods:
            raise WorldError(f"{where}: properties.limitedApplicability must be a non-empty list of periods "
                             f"(leave it out for a permanent zone), got {show(periods)}")
        else:
            windows = self._windows([self._period(q, f"{where}: properties.limitedApplicability[{j}]", ed318=True)
                                     for j, q in enumerate(periods)])
        volumes = self._ed318_geometry(f.get("geometry"), f"{where}: geometry")
        return _Zone(ident, restriction, self._tags(names[0] if names else None, restriction, reasons, country),
                     volumes, windows)

    def _ed318_geometry(self, g: Any, where: str) -> list[dict[str, Any]]:
        if not isinstance(g, dict):
            raise WorldError(f"{where} must be a GeoJSON geometry object, got {show(g)}")
        kind = _choice(g.get("type"), ("Polygon", "MultiPolygon", "Point"), f"{where}.type")
        _only(g, {"type", "coordinates", "layer", "bbox", "extent"}, where)
        layer = g.get("layer")
        if not isinstance(layer, dict):
            raise WorldError(f"{where}.layer must be an object with lower, upper, their references and uom, "
                             f"got {show(layer)}")
        _only(layer, {"upper", "upperReference", "lower", "lowerReference", "uom"}, f"{where}.layer")
        unit = _unit(layer.get("uom"), f"{where}.layer.uom")
        zmin, zmax = self._heights(layer.get("lower"), layer.get("lowerReference"), layer.get("upper"),
                                   layer.get("upperReference"), unit, f"{where}.layer",
                                   ("lower", "lowerReference", "upper", "upperReference"))
        if kind == "Point":
            extent = g.get("extent")
            if not isinstance(extent, dict) or extent.get("subType") != "Circle" or set(extent) - {"subType", "radius"}:
                raise WorldError(f"{where}.extent must be {{\"subType\": \"Circle\", \"radius\": metres}} for a "
                                 f"Point zone, got {show(extent)}")
            lon, lat = _position(g.get("coordinates"), f"{where}.coordinates")
            radius = _positive(extent.get("radius"), f"{where}.extent.radius")
            return [{"ring": None, "circle": (lon, lat, radius), "zmin": zmin, "zmax": zmax, "where": where}]
        if "extent" in g:
            raise WorldError(f"{where}.extent: only a Point zone has an extent")
        polygons = [g.get("coordinates")] if kind == "Polygon" else g.get("coordinates")
        if not isinstance(polygons, list) or not polygons:
            raise WorldError(f"{where}.coordinates must be a non-empty list of polygons, got {show(polygons)}")
        at = ([f"{where}.coordinates"] if kind == "Polygon" else
              [f"{where}.coordinates[{k}]" for k in range(len(polygons))])
        return [{"ring": _polygon(c, w), "circle": None, "zmin": zmin, "zmax": zmax, "where": w, "ring_where": w}
                for c, w in zip(polygons, at, strict=True)]

    # ---- shared ----------------------------------------------------------------------------------
    def _heights(self, lower: Any, lower_ref: Any, upper: Any, upper_ref: Any, unit: float, where: str,
                 names: tuple[str, str, str, str]) -> tuple[float, float]:
        b = self.world.bounds
        zmin = b.zmin if lower is None else self._z(lower, lower_ref, unit, f"{where}.{names[0]}",
                                                     f"{where}.{names[1]}")
        zmax = b.zmax if upper is None else self._z(upper, upper_ref, unit, f"{where}.{names[2]}",
                                                     f"{where}.{names[3]}")
        for limit, ref, name in ((lower, lower_ref, names[1]), (upper, upper_ref, names[3])):
            if limit is None and ref is not None:
                _choice(ref, _REFERENCES, f"{where}.{name}")
        if not zmax > zmin:
            raise WorldError(f"{where}.{names[2]}: the top (z {zmax:g} m) is not above the floor (z {zmin:g} m)")
        return zmin, zmax

    def _z(self, value: Any, ref: Any, unit: float, where: str, ref_where: str) -> float:
        """A height in the world's z (metres above its ground, the origin's altitude)."""
        h = finite_number(value, where, WorldError) * unit
        if abs(h) > MAX_COORDINATE_M:
            raise WorldError(f"{where} {h:g} m is beyond +-{MAX_COORDINATE_M:g} m")
        reference = _choice(ref, _REFERENCES, ref_where)
        if reference == "AGL":
            return h
        if reference == "AMSL":
            return h - self.origin.alt
        self.wgs84_used = True
        return h - self.geoid_height_m - self.origin.alt

    def _period(self, p: Any, where: str, ed318: bool) -> tuple[Window, ...] | None:
        """A period's windows; None for a permanent one."""
        if not isinstance(p, dict):
            raise WorldError(f"{where} must be an object, got {show(p)}")
        keys = {"startDateTime", "endDateTime", "schedule"} | (set() if ed318 else {"permanent"})
        _only(p, keys, where)
        if not ed318:
            permanent = _choice(p.get("permanent"), ("YES", "NO"), f"{where}.permanent")
            if permanent == "YES":
                given = sorted(set(p) & {"startDateTime", "endDateTime", "schedule"})
                if given:
                    raise WorldError(f"{where}.permanent: YES beside {', '.join(given)}: a permanent period has "
                                     "no dates or schedule")
                return None
        start = parse_rfc3339(p["startDateTime"], f"{where}.startDateTime") if p.get("startDateTime") is not None \
            else -math.inf
        end = parse_rfc3339(p["endDateTime"], f"{where}.endDateTime") if p.get("endDateTime") is not None else math.inf
        if not end > start:
            raise WorldError(f"{where}.endDateTime {p['endDateTime']} is not after startDateTime {p['startDateTime']}")
        schedule = p.get("schedule")
        if schedule is None:
            if math.isinf(start) and math.isinf(end):
                raise WorldError(f"{where}: a period that is not permanent needs startDateTime, endDateTime or "
                                 "a schedule")
            return ((start, end),)
        if not isinstance(schedule, list) or not schedule:
            raise WorldError(f"{where}.schedule must be a non-empty list of daily periods, got {show(schedule)}")
        daily = [_daily(d, f"{where}.schedule[{k}]", ed318) for k, d in enumerate(schedule)]
        return tuple(expand_schedule(daily, start, end, *self.horizon))

    def _windows(self, periods: list[tuple[Window, ...] | None]) -> tuple[Window, ...]:
        if any(p is None for p in periods):
            return ()
        return tuple(merge_windows([w for p in periods for w in p]))

    def _tags(self, name: str | None, restriction: str, reasons: list[str], country: str) -> dict[str, str]:
        tags = {"restriction": restriction, "country": country, "source": f"{self.fmt} {Path(self.name).name}"}
        if name:
            tags["name"] = name
        if reasons:
            tags["reason"] = ",".join(reasons)
        return tags

    # ---- the world -------------------------------------------------------------------------------
    def assemble(self, zones: list[tuple[int, _Zone]], include_conditional: bool) -> ZoneImport:
        taken = {p.id: "the world" for p in self.world.prisms if p.id is not None}
        added: list[dict[str, Any]] = []
        skipped: list[dict[str, Any]] = []
        prisms: list[Prism] = []
        for i, zone in zones:
            reason = _skip_reason(zone.restriction, include_conditional)
            if reason is not None:
                skipped.append({"index": i, "id": zone.identifier, "reason": reason})
                continue
            several = len(zone.volumes) > 1
            kept = 0
            for k, volume in enumerate(zone.volumes):
                pid = f"{zone.identifier}#{k}" if several else zone.identifier
                where = volume["where"]
                if pid in taken:
                    raise WorldError(f"{where}: identifier: a zone {pid!r} is in {taken[pid]} already")
                taken[pid] = f"{self.name}: features[{i}]"
                prism = self._prism(volume, pid, zone)
                try:
                    clipped = within_bounds(prism, self.world.bounds, where)
                except WorldError:
                    skipped.append({"index": i, "id": pid, "reason": "wholly outside the world's bounds"})
                    continue
                if clipped is not prism:
                    self.notes.append(f"{pid}: straddles the world's bounds; its footprint is clipped to them")
                    clipped = replace(clipped, tags=dict(prism.tags), windows=prism.windows)
                prisms.append(clipped)
                kept += 1
                added.append({"id": pid, "restriction": zone.restriction, "shape": clipped.kind,
                              "zmin": clipped.zmin, "zmax": clipped.zmax, "windows": len(clipped.windows)})
        if self.wgs84_used and self.geoid_height_m == 0.0:
            self.notes.append("WGS84 (ellipsoidal) heights were taken as AMSL: no geoid height was given")
        world = replace(self.world, no_fly=self.world.no_fly + tuple(prisms))
        world = World.from_dict(world.to_dict(), source=self.name)  # every entry as the world file's reader checks it
        return ZoneImport(world, added, skipped, self.notes)

    def _prism(self, volume: dict[str, Any], pid: str, zone: _Zone) -> Prism:
        o = self.origin
        if volume["circle"] is not None:
            lon, lat, radius = volume["circle"]
            cx, cy, _ = geodetic_to_enu(lat, lon, o.alt, o)
            r = _enu_radius(lat, lon, radius, float(cx), float(cy), o)
            _check_coordinates((float(cx), float(cy), r), volume["where"])
            prism = Prism.circular(float(cx), float(cy), r, volume["zmin"], volume["zmax"], pid)
            return replace(prism, tags=dict(zone.tags), windows=zone.windows)
        ring = volume["ring"]
        x, y, _ = geodetic_to_enu(ring[:, 1], ring[:, 0], np.full(len(ring), o.alt), o)
        _check_coordinates(np.concatenate([x, y]), volume["where"])
        outline = parse_outline(np.column_stack([x, y]).tolist(), f"{volume['ring_where']} (in ENU metres)")
        return Prism(outline, volume["zmin"], volume["zmax"], pid, "polygon", None, dict(zone.tags), zone.windows)


# ---- field checks -------------------------------------------------------------------------------------

def _only(obj: dict, allowed: set[str] | frozenset[str], where: str) -> None:
    """Raise :class:`WorldError` naming the fields of ``obj`` that are not in ``allowed``."""
    unknown = set(obj) - allowed
    if unknown:
        raise WorldError(f"{where}: unknown field(s) {show(sorted(unknown))}")

def _text(value: Any, where: str, required: bool = False, limit: int = 200) -> str | None:
    if value is None and not required:
        return None
    if not isinstance(value, str) or not value.strip() or len(value) > limit:
        raise WorldError(f"{where} must be a non-empty string of at most {limit} characters, got {show(value)}")
    return value


def _texts(value: Any, where: str) -> list[str]:
    """ED-318's ``[{"text": .., "lang": ..}]``: the texts."""
    if value is None:
        return []
    if not isinstance(value, list) or not all(isinstance(t, dict) and set(t) <= {"text", "lang"}
                                              and isinstance(t.get("lang", ""), str) for t in value):
        raise WorldError(f"{where} must be a list of {{\"text\", \"lang\"}} objects, got {show(value)}")
    return [_text(t.get("text"), f"{where}[{k}].text", limit=1000) or "" for k, t in enumerate(value)
            if t.get("text") is not None]


def _choice(value: Any, allowed: tuple[str, ...], where: str) -> str:
    if value not in allowed or not isinstance(value, str):
        raise WorldError(f"{where} must be one of {', '.join(allowed)}, got {show(value)}")
    return value


def _country(value: Any, where: str) -> str:
    if not isinstance(value, str) or not re.fullmatch(r"[A-Z]{3}", value):
        raise WorldError(f"{where}: country must be three capital letters (ISO 3166-1 alpha-3), got {show(value)}")
    return value


def _reasons(value: Any, where: str) -> list[str]:
    if value is None:
        return []
    if not isinstance(value, list) or len(value) > 9:
        raise WorldError(f"{where}: reason must be a list of at most 9 reasons, got {show(value)}")
    return [_choice(r, _REASONS, f"{where}: reason[{k}]") for k, r in enumerate(value)]


def _common_fields(f: dict[str, Any], where: str) -> None:
    """Fields both formats carry and the import does not use: checked for their type."""
    region = f.get("region")
    if region is not None and (isinstance(region, bool) or not isinstance(region, int)):
        raise WorldError(f"{where}: region must be an integer, got {show(f['region'])}")
    if f.get("regulationExemption") is not None:
        _choice(f["regulationExemption"], ("YES", "NO"), f"{where}: regulationExemption")
    conditions = f.get("restrictionConditions")
    if conditions is not None and not isinstance(conditions, str) and not (
            isinstance(conditions, list) and all(isinstance(c, str) for c in conditions)):
        raise WorldError(f"{where}: restrictionConditions must be a string or a list of strings")
    authorities = f.get("zoneAuthority", [])
    if not isinstance(authorities, list) or not all(isinstance(a, dict) for a in authorities):
        raise WorldError(f"{where}: zoneAuthority must be a list of objects, got {show(authorities)}")
    for k, a in enumerate(authorities):
        if a.get("purpose") is not None:
            _choice(a["purpose"], ("AUTHORIZATION", "NOTIFICATION", "INFORMATION"),
                    f"{where}: zoneAuthority[{k}].purpose")
    for key in ("extendedProperties", "dataSource"):
        if f.get(key) is not None and not isinstance(f[key], dict):
            raise WorldError(f"{where}: {key} must be an object, got {show(f[key])}")


def _unit(value: Any, where: str) -> float:
    """Metres per unit: M / FT (ED-269), m / ft (ED-318); either case is taken."""
    unit = value.upper() if isinstance(value, str) else value
    return {"M": 1.0, "FT": FOOT_M}[_choice(unit, ("M", "FT"), where)]


def _positive(value: Any, where: str) -> float:
    v = finite_number(value, where, WorldError)
    if not 0 < v <= MAX_COORDINATE_M:
        raise WorldError(f"{where} must be > 0 and at most {MAX_COORDINATE_M:g}, got {v:g}")
    return v


def _position(value: Any, where: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) not in (2, 3):
        raise WorldError(f"{where} must be a [lon, lat] position, got {show(value)}")
    lon = finite_number(value[0], f"{where}[0] (lon)", WorldError)
    lat = finite_number(value[1], f"{where}[1] (lat)", WorldError)
    if not -180.0 <= lon <= 180.0:
        raise WorldError(f"{where}[0] (lon) {lon} is outside [-180, 180]")
    if not -90.0 <= lat <= 90.0:
        raise WorldError(f"{where}[1] (lat) {lat} is outside [-90, 90]")
    return lon, lat


def _polygon(value: Any, where: str) -> np.ndarray:
    """A GeoJSON polygon's outer ring as (n, 2) [lon, lat], closed point dropped, repeats removed; the holes
    (further rings) are checked and filled."""
    if not isinstance(value, list) or not value:
        raise WorldError(f"{where} must be a list of rings of [lon, lat] positions, got {show(value)}")
    rings = []
    for r, ring in enumerate(value):
        if not isinstance(ring, list) or len(ring) < 4:
            raise WorldError(f"{where}[{r}] must be a closed ring of at least 4 positions, got {show(ring)}")
        points = [_position(c, f"{where}[{r}][{k}]") for k, c in enumerate(ring)]
        if points[0] != points[-1]:
            raise WorldError(f"{where}[{r}] is not closed: its last position must repeat its first")
        rings.append(points)
    outer = [p for k, p in enumerate(rings[0][:-1]) if k == 0 or p != rings[0][k - 1]]
    if len(outer) < 3:
        raise WorldError(f"{where}[0] has {len(outer)} distinct position(s); a zone needs at least 3")
    return np.asarray(outer, dtype=float)


def _daily(d: Any, where: str, ed318: bool) -> DailyPeriod:
    if not isinstance(d, dict):
        raise WorldError(f"{where} must be an object with day, startTime and endTime, got {show(d)}")
    _only(d, ({"day", "startTime", "endTime", "startEvent", "endEvent"} if ed318 else
              {"day", "startTime", "endTime"}), where)
    for event in ("startEvent", "endEvent"):
        if d.get(event) is not None:
            raise WorldError(f"{where}.{event}: daylight events (sunrise, sunset, twilight) are not supported; "
                             "give startTime and endTime")
    days = d.get("day")
    if not isinstance(days, list) or not 1 <= len(days) <= 8:
        raise WorldError(f"{where}.day must be a list of 1 to 7 days (MON .. SUN, ANY), got {show(days)}")
    listed = tuple(_choice(x, (*WEEKDAYS, "ANY"), f"{where}.day[{k}]") for k, x in enumerate(days))
    start = time_of_day(d.get("startTime"), f"{where}.startTime")
    end = time_of_day(d.get("endTime"), f"{where}.endTime", allow_24=True)
    return DailyPeriod(listed, start, end)


def _skip_reason(restriction: str, include_conditional: bool) -> str | None:
    if restriction in ("PROHIBITED", "REQ_AUTHORISATION"):
        return None
    if restriction == "CONDITIONAL":
        return None if include_conditional else (
            "CONDITIONAL: flying there is allowed under its conditions (--include-conditional to fly around it)")
    if restriction == "USPACE":
        return "USPACE: U-space airspace is flown with U-space services, not around"
    return "NO_RESTRICTION: never a no-fly zone"


def _enu_radius(lat: float, lon: float, radius_m: float, cx: float, cy: float, o: Origin) -> float:
    """The largest ENU distance from (cx, cy) of :data:`CIRCLE_SAMPLES` points of the geodesic circle."""
    azimuths = np.arange(CIRCLE_SAMPLES) * (360.0 / CIRCLE_SAMPLES)
    lats, lons = vreckon(np.full(CIRCLE_SAMPLES, lat), np.full(CIRCLE_SAMPLES, lon), radius_m, azimuths)
    x, y, _ = geodetic_to_enu(np.asarray(lats), np.asarray(lons), np.full(CIRCLE_SAMPLES, o.alt), o)
    return float(np.max(np.hypot(np.asarray(x) - cx, np.asarray(y) - cy)))


def _check_coordinates(values, where: str) -> None:
    if not np.all(np.abs(np.asarray(values, dtype=float)) <= MAX_COORDINATE_M):
        raise WorldError(f"{where}: lies more than {MAX_COORDINATE_M:g} m from the world's origin")
