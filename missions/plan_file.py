"""QGroundControl ``.plan`` files (JSON): mission, geofence and rally points, read and written.

The three plans are held as MAVLink items (:class:`MissionPlan`); the file's shapes are converted by
:class:`missions.fence.Fence`. Coordinates follow ``.plan``: ``[lat, lon(, alt)]`` in degrees (the order
is :mod:`planner.geo`'s), params 5/6 of a SimpleItem in degrees for global frames, ``null`` for NaN.

Tolerance (what QGC and forks write): mission version 1 or 2, geoFence 1 or 2, rallyPoints 1 or 2;
unknown keys ignored; circles with no ``version``; ComplexItems (surveys, scans) are skipped with a
:class:`~missions.errors.MissionFileWarning` unless they carry ``TransectStyleComplexItem.Items``, whose
SimpleItems are read. Errors are one :class:`~missions.errors.MissionFileError` line naming the file and
the field, e.g. ``plan.plan: mission.items[3].params: expected 7 values, got 6``.

Round trips are lossless for what the format holds: every item field except ``current`` (item 0 is
current) and, for fences, the inclusion group (``param2``) and the frame (GLOBAL_INT).

>>> from missions.items import MissionItem
>>> p = MissionPlan(mission=(MissionItem.at(0, 16, 47.3977421, 8.5455944, 20.0,
...                                         params=(0, 2, 0, float("nan")), current=1),))
>>> loads_plan(dumps_plan(p)).mission[0].matches(p.mission[0])
True
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from missions.errors import MissionBuildError, MissionFileError, MissionFileWarning
from missions.fence import Fence, FenceCircle, FencePolygon, rally_point
from missions.items import GLOBAL_FRAMES, LOCAL_FRAMES, MAX_PLAN_ITEMS, MissionItem, local_xy, renumber
from planner.geo import from_e7, from_plan_coordinate, plan_coordinate, to_e7

__all__ = ["MissionPlan", "read_plan", "write_plan", "loads_plan", "dumps_plan"]

#: frame -> QGC's AltitudeMode (1 relative to home, 2 AMSL, 3 above terrain: QGC's ``AltitudeMode`` enum)
_ALT_MODE = {mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT: 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: 1,
             mavlink.MAV_FRAME_GLOBAL: 2, mavlink.MAV_FRAME_GLOBAL_INT: 2,
             mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT: 3, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: 3}


@dataclass(frozen=True)
class MissionPlan:
    """The three plans of a vehicle plus the ``.plan`` header fields.

    ``home`` is the planned home ``(lat deg, lon deg, alt m AMSL)`` or None; speeds are m/s.
    """

    mission: tuple[MissionItem, ...] = ()
    fence: tuple[MissionItem, ...] = ()
    rally: tuple[MissionItem, ...] = ()
    home: tuple[float, float, float] | None = None
    firmware_type: int = mavlink.MAV_AUTOPILOT_PX4
    vehicle_type: int = mavlink.MAV_TYPE_QUADROTOR
    cruise_speed: float = 15.0
    hover_speed: float = 5.0


def _num(v: float) -> float | int | None:
    if isinstance(v, float) and math.isnan(v):
        return None
    if isinstance(v, float) and v.is_integer() and abs(v) < 2**53:
        return int(v)
    return v


def _simple_item(item: MissionItem, jump_id: int) -> dict[str, Any]:
    if item.frame in GLOBAL_FRAMES:
        x, y = from_e7(item.x), from_e7(item.y)
    elif item.frame in LOCAL_FRAMES:
        x, y = item.x / 1e4, item.y / 1e4
    else:
        x, y = item.x, item.y
    out: dict[str, Any] = {
        "type": "SimpleItem", "command": item.command, "frame": item.frame,
        "autoContinue": bool(item.autocontinue), "doJumpId": jump_id,
        "params": [_num(v) for v in (item.param1, item.param2, item.param3, item.param4)] + [
            _num(float(x)) if not isinstance(x, int) else x, _num(float(y)) if not isinstance(y, int) else y,
            _num(item.z)],
    }
    if item.frame in _ALT_MODE:
        out.update({"Altitude": _num(item.z), "AltitudeMode": _ALT_MODE[item.frame], "AMSLAltAboveTerrain": None})
    return out


def dumps_plan(plan: MissionPlan, indent: int = 4) -> str:
    """The ``.plan`` JSON text of a plan."""
    home = plan.home
    if home is None:
        first = next((i for i in plan.mission if i.is_global), None)
        home = (first.lat, first.lon, 0.0) if first is not None else (0.0, 0.0, 0.0)
    fence = Fence.from_items(plan.fence) if plan.fence else Fence()
    doc = {
        "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
        "mission": {
            "version": 2, "firmwareType": plan.firmware_type, "vehicleType": plan.vehicle_type,
            "cruiseSpeed": plan.cruise_speed, "hoverSpeed": plan.hover_speed, "globalPlanAltitudeMode": 1,
            "plannedHomePosition": plan_coordinate(*home),
            "items": [_simple_item(it, i + 1) for i, it in enumerate(plan.mission)],
        },
        "geoFence": {
            "version": 2,
            "polygons": [{"version": 1, "inclusion": p.inclusion,
                          "polygon": [plan_coordinate(from_e7(a), from_e7(b)) for a, b in p.vertices]}
                         for p in fence.polygons],
            "circles": [{"version": 1, "inclusion": c.inclusion,
                         "circle": {"center": plan_coordinate(from_e7(c.center[0]), from_e7(c.center[1])),
                                    "radius": _num(c.radius_m)}} for c in fence.circles],
        },
        "rallyPoints": {"version": 2, "points": [plan_coordinate(r.lat, r.lon, _num(r.z)) for r in plan.rally]},
    }
    if fence.return_point is not None:
        lat, lon, alt = fence.return_point
        doc["geoFence"]["breachReturn"] = plan_coordinate(from_e7(lat), from_e7(lon), _num(alt))
    return json.dumps(doc, indent=indent, allow_nan=False) + "\n"


def write_plan(plan: MissionPlan, path: str | Path) -> None:
    """Write a ``.plan`` file."""
    Path(path).write_text(dumps_plan(plan))


def read_plan(path: str | Path) -> MissionPlan:
    """Read a ``.plan`` file; errors name the file and the field."""
    p = Path(path)
    return loads_plan(_read_text(p), source=str(p))


def _read_text(path: Path) -> str:
    """The file as UTF-8 text; bytes that are not UTF-8 are a MissionFileError naming the offset."""
    data = path.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MissionFileError(f"{path}: not UTF-8 text (byte {exc.start})") from None


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, what: str) -> MissionFileError:
        return MissionFileError(f"{self.source}: {where}: {what}")

    def get(self, obj: Any, key: str, where: str, kind: type | tuple[type, ...], default: Any = ...) -> Any:
        if not isinstance(obj, dict):
            raise self.fail(where, "expected an object")
        if key not in obj:
            if default is ...:
                raise self.fail(f"{where}.{key}" if where else key, "missing")
            return default
        value = obj[key]
        if not isinstance(value, kind) or (isinstance(value, bool) and bool not in _tuple(kind)):
            raise self.fail(f"{where}.{key}" if where else key, f"expected {_kind_name(kind)}, got {value!r}")
        return value

    def number(self, v: Any, where: str, allow_null: bool = False) -> float:
        if v is None and allow_null:
            return math.nan
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(where, f"expected a number, got {v!r:.40}")
        try:
            value = float(v)
        except OverflowError:
            raise self.fail(where, "number too large") from None
        if math.isinf(value):
            raise self.fail(where, f"expected a finite number, got {value}")
        return value

    def coordinate(self, c: Any, where: str, n: tuple[int, ...] = (2, 3)) -> tuple[float, float, float | None]:
        if not isinstance(c, list) or len(c) not in n:
            raise self.fail(where, f"expected [lat, lon{', alt' if 3 in n else ''}], got {c!r}")
        for i, v in enumerate(c):
            self.number(v, f"{where}[{i}]", allow_null=(i == 2))
        lat, lon, alt = from_plan_coordinate(c)
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise self.fail(where, f"latitude/longitude out of range: {c!r}")
        return lat, lon, alt


def _tuple(kind) -> tuple:
    return kind if isinstance(kind, tuple) else (kind,)


def _kind_name(kind) -> str:
    names = {dict: "an object", list: "a list", str: "a string", bool: "true/false", int: "an integer",
             float: "a number"}
    return " or ".join(names.get(k, k.__name__) for k in _tuple(kind))


def loads_plan(text: str, source: str = "<plan>") -> MissionPlan:
    """Parse ``.plan`` JSON text (``source`` names it in errors)."""
    r = _Reader(source)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MissionFileError(f"{source}: line {exc.lineno}: not JSON ({exc.msg})") from None
    except RecursionError:
        raise MissionFileError(f"{source}: nested too deeply to read") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise MissionFileError(f"{source}: not readable JSON ({exc})") from None
    if r.get(doc, "fileType", "", str) != "Plan":
        raise r.fail("fileType", f"expected \"Plan\", got {doc['fileType']!r}")
    version = r.get(doc, "version", "", int)
    if version != 1:
        raise r.fail("version", f"unsupported plan file version {version} (expected 1)")
    mission = r.get(doc, "mission", "", dict)
    mversion = r.get(mission, "version", "mission", int)
    if mversion not in (1, 2):
        raise r.fail("mission.version", f"unsupported version {mversion} (expected 1 or 2)")
    home = None
    if mission.get("plannedHomePosition") is not None:
        lat, lon, alt = r.coordinate(mission["plannedHomePosition"], "mission.plannedHomePosition")
        home = (lat, lon, 0.0 if alt is None else alt)
    items = _read_items(r, r.get(mission, "items", "mission", list), "mission.items")
    fence = _read_fence(r, doc.get("geoFence"))
    rally = _read_rally(r, doc.get("rallyPoints"))
    for name, plan in (("mission.items", items), ("geoFence", fence), ("rallyPoints", rally)):
        if len(plan) > MAX_PLAN_ITEMS:
            raise r.fail(name, f"{len(plan)} items; a MAVLink plan holds at most {MAX_PLAN_ITEMS} "
                               "(MISSION_COUNT is a uint16)")
    num = (int, float)
    return MissionPlan(
        mission=renumber(items, 0), fence=fence, rally=rally, home=home,
        firmware_type=r.get(mission, "firmwareType", "mission", int, mavlink.MAV_AUTOPILOT_PX4),
        vehicle_type=r.get(mission, "vehicleType", "mission", int, mavlink.MAV_TYPE_QUADROTOR),
        cruise_speed=float(r.get(mission, "cruiseSpeed", "mission", num, 15.0)),
        hover_speed=float(r.get(mission, "hoverSpeed", "mission", num, 5.0)))


def _read_items(r: _Reader, raw: list, where: str) -> list[MissionItem]:
    items: list[MissionItem] = []
    for i, obj in enumerate(raw):
        w = f"{where}[{i}]"
        kind = r.get(obj, "type", w, str)
        if kind == "SimpleItem":
            items.append(_read_simple(r, obj, w))
        elif kind == "ComplexItem":
            transect = obj.get("TransectStyleComplexItem")
            if transect is not None and not isinstance(transect, dict):
                raise r.fail(f"{w}.TransectStyleComplexItem", f"expected an object, got {transect!r:.40}")
            inner = transect.get("Items") if transect is not None else None
            if isinstance(inner, list):
                items += _read_items(r, inner, f"{w}.TransectStyleComplexItem.Items")
            else:
                warnings.warn(f"{r.source}: {w}: {obj.get('complexItemType', 'complex')} item skipped "
                              "(no TransectStyleComplexItem.Items)", MissionFileWarning, stacklevel=3)
        else:
            raise r.fail(f"{w}.type", f"expected \"SimpleItem\" or \"ComplexItem\", got {kind!r}")
    return items


def _read_simple(r: _Reader, obj: dict, w: str) -> MissionItem:
    command = r.get(obj, "command", w, int)
    frame = r.get(obj, "frame", w, int)
    auto = r.get(obj, "autoContinue", w, bool, True)
    params = r.get(obj, "params", w, list)
    if len(params) != 7:
        raise r.fail(f"{w}.params", f"expected 7 values, got {len(params)}")
    vals = [r.number(v, f"{w}.params[{k}]", allow_null=True) for k, v in enumerate(params)]
    if frame in GLOBAL_FRAMES:
        lat, lon = vals[4], vals[5]
        if math.isnan(lat) or math.isnan(lon) or not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise r.fail(f"{w}.params", f"latitude/longitude out of range or null: {params[4]}, {params[5]}")
        x, y = to_e7(lat), to_e7(lon)
    try:
        if frame in LOCAL_FRAMES:
            x, y = local_xy(vals[4], "params[4]"), local_xy(vals[5], "params[5]")
        elif frame not in GLOBAL_FRAMES:  # MAV_FRAME_MISSION and unknown frames: raw integers (NaN: 0)
            x, y = (0 if math.isnan(v) else int(round(v)) for v in vals[4:6])
        return MissionItem(0, frame, command, *vals[:4], x, y, vals[6], int(auto))
    except ValueError as exc:
        raise r.fail(w, str(exc).replace("mission item 0: ", "")) from None


def _read_fence(r: _Reader, raw: Any) -> tuple[MissionItem, ...]:
    if raw is None:
        return ()
    version = r.get(raw, "version", "geoFence", int, 2)
    if version not in (1, 2):
        raise r.fail("geoFence.version", f"unsupported version {version} (expected 1 or 2)")
    polys, circles, ret = [], [], None
    for i, p in enumerate(r.get(raw, "polygons", "geoFence", list, [])):
        w = f"geoFence.polygons[{i}]"
        inclusion = r.get(p, "inclusion", w, bool, True)
        pts = [r.coordinate(c, f"{w}.polygon[{k}]") for k, c in enumerate(r.get(p, "polygon", w, list))]
        if len(pts) < 3:
            raise r.fail(f"{w}.polygon", f"a polygon needs at least 3 vertices, got {len(pts)}")
        polys.append(FencePolygon(tuple((to_e7(a), to_e7(b)) for a, b, _ in pts), inclusion))
    for i, c in enumerate(r.get(raw, "circles", "geoFence", list, [])):
        w = f"geoFence.circles[{i}]"
        inclusion = r.get(c, "inclusion", w, bool, True)
        circle = r.get(c, "circle", w, dict)
        lat, lon, _ = r.coordinate(r.get(circle, "center", f"{w}.circle", list), f"{w}.circle.center", (2,))
        radius = r.number(r.get(circle, "radius", f"{w}.circle", (int, float)), f"{w}.circle.radius")
        if not radius > 0:
            raise r.fail(f"{w}.circle.radius", f"must be > 0 m, got {radius:g}")
        circles.append(FenceCircle((to_e7(lat), to_e7(lon)), radius, inclusion))
    if raw.get("breachReturn") is not None:
        lat, lon, alt = r.coordinate(raw["breachReturn"], "geoFence.breachReturn")
        ret = (to_e7(lat), to_e7(lon), 0.0 if alt is None else alt)
    try:
        return Fence(tuple(polys), tuple(circles), ret).items()
    except MissionBuildError as exc:
        raise r.fail("geoFence", str(exc)) from None


def _read_rally(r: _Reader, raw: Any) -> tuple[MissionItem, ...]:
    if raw is None:
        return ()
    version = r.get(raw, "version", "rallyPoints", int, 2)
    if version not in (1, 2):
        raise r.fail("rallyPoints.version", f"unsupported version {version} (expected 1 or 2)")
    out = []
    for i, c in enumerate(r.get(raw, "points", "rallyPoints", list, [])):
        lat, lon, alt = r.coordinate(c, f"rallyPoints.points[{i}]", (3,))
        out.append(rally_point(to_e7(lat), to_e7(lon), 0.0 if alt is None else alt))
    return renumber(out, 2)
