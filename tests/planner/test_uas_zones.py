"""ED-269 / ED-318 zones into a world (planner.uas_zones), the world's optional ``windows`` field
(planner.time_windows) and weekly schedules (planner.zone_schedule); the command's one-line refusals."""

from __future__ import annotations

import copy
import json
import math
import pickle
from pathlib import Path

import numpy as np
import pytest
from pymap3d.vincenty import vreckon
from shapely.geometry import Point, Polygon

from planner import World, WorldError
from planner.prism import CIRCLE_SIDES
from planner.time_windows import in_force, parse_rfc3339, rfc3339
from planner.uas_zones import FOOT_M, import_zones
from planner.zone_schedule import DailyPeriod, expand_schedule, time_of_day
from skyrelay.cli import main

DATA = Path(__file__).resolve().parents[2] / "data"
ORIGIN = {"lat": 60.17, "lon": 24.94, "alt": 12.5}
BASE = {"version": 1, "origin": ORIGIN, "bounds": [-3000, -3000, 0, 3000, 3000, 150], "obstacles": [], "no_fly": []}
SAT = parse_rfc3339("2027-06-05T00:00:00Z", "t")  # a Saturday


def _lonlat(x: float, y: float) -> list[float]:
    lat, lon, _ = World.from_dict(BASE).to_geodetic([[x, y, 0.0]])[0]
    return [float(lon), float(lat)]


def _square(x0: float, y0: float, side: float) -> list[list[list[float]]]:
    ring = [_lonlat(x0, y0), _lonlat(x0 + side, y0), _lonlat(x0 + side, y0 + side), _lonlat(x0, y0 + side)]
    return [[*ring, ring[0]]]


def _zone(**changes) -> dict:
    z = {"identifier": "Z1", "country": "FIN", "name": "zone", "type": "COMMON", "restriction": "PROHIBITED",
         "reason": ["OTHER"], "applicability": [{"permanent": "YES"}], "zoneAuthority": [],
         "geometry": [{"uomDimensions": "M", "lowerLimit": 0, "lowerVerticalReference": "AGL", "upperLimit": 100,
                       "upperVerticalReference": "AGL",
                       "horizontalProjection": {"type": "Polygon", "coordinates": _square(100, 100, 50)}}]}
    z.update(changes)
    return z


def _volume(**changes) -> dict:
    v = copy.deepcopy(_zone()["geometry"][0])
    v.update(changes)
    return v


def _import(tmp_path: Path, features: list, world: dict | None = None, **kw):
    path = tmp_path / "zones.json"
    path.write_text(json.dumps({"title": "t", "features": features}))
    kw.setdefault("horizon_start", SAT)
    return import_zones(World.from_dict(world or BASE), path, **kw)


# ---- the test file of data/ ---------------------------------------------------------------------------
def test_the_helsinki_test_file_imports_into_the_helsinki_world(tmp_path, capsys):
    out = tmp_path / "hel.json"
    assert main(["world", "import-zones", str(DATA / "helsinki.json"), str(DATA / "uas-zones-helsinki.json"),
                 "-o", str(out), "--from", "2027-06-05T00:00:00Z"]) == 0
    err = capsys.readouterr().err
    assert "HEL-CND: CONDITIONAL" in err and "HEL-FRE: NO_RESTRICTION" in err
    world = World.load(out)
    zones = {z.id: z for z in world.no_fly}
    assert set(zones) == {"HEL-PRO", "HEL-AUT", "HEL-WKD", "HEL-OLD"}
    assert len(world.obstacles) == 446
    assert zones["HEL-AUT"].kind == "circle" and zones["HEL-AUT"].circle[2] == pytest.approx(82 * FOOT_M, rel=1e-4)
    assert zones["HEL-AUT"].zmax == pytest.approx(400 * FOOT_M)  # AMSL, origin at 0 m
    assert zones["HEL-WKD"].zmax == pytest.approx(300 * FOOT_M)
    assert zones["HEL-WKD"].tags["restriction"] == "PROHIBITED"
    assert zones["HEL-AUT"].tags["reason"] == "PRIVACY,POPULATION"
    assert not zones["HEL-PRO"].windows and not zones["HEL-AUT"].windows
    assert in_force(zones["HEL-WKD"].windows, parse_rfc3339("2027-06-05T09:00:00Z", "t"))
    assert not in_force(zones["HEL-WKD"].windows, parse_rfc3339("2027-06-07T09:00:00Z", "t"))  # Monday
    assert [rfc3339(t) for t in zones["HEL-OLD"].windows[0]] == ["2027-06-01T06:00:00Z", "2027-06-02T18:00:00Z"]
    # the conditional zone by option
    assert main(["world", "import-zones", str(DATA / "helsinki.json"), str(DATA / "uas-zones-helsinki.json"),
                 "-o", str(out), "--include-conditional"]) == 0
    assert "HEL-CND" in {z.id for z in World.load(out).no_fly}


# ---- heights ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("volume, zmin, zmax", [
    (dict(lowerLimit=10, upperLimit=100), 10.0, 100.0),
    (dict(lowerLimit=50, lowerVerticalReference="AMSL", upperLimit=120, upperVerticalReference="AMSL"), 37.5, 107.5),
    (dict(uomDimensions="FT", lowerLimit=100, upperLimit=400), 100 * FOOT_M, 400 * FOOT_M),
    (dict(uomDimensions="FT", lowerLimit=0, upperLimit=500, upperVerticalReference="AMSL"), 0.0, 500 * FOOT_M - 12.5),
    (dict(lowerLimit=None, upperLimit=None), 0.0, 150.0),  # missing limits: the world's floor and ceiling
])
def test_vertical_limits_agl_amsl_and_feet(tmp_path, volume, zmin, zmax):
    result = _import(tmp_path, [_zone(geometry=[_volume(**volume)])])
    z = result.world.no_fly[0]
    assert (z.zmin, z.zmax) == (pytest.approx(zmin), pytest.approx(zmax))


def test_wgs84_heights_use_the_geoid_height_and_say_so_without_it(tmp_path):
    v = _volume(lowerLimit=40, lowerVerticalReference="WGS84", upperLimit=140, upperVerticalReference="WGS84")
    with_geoid = _import(tmp_path, [_zone(geometry=[v])], geoid_height_m=17.0)
    assert (with_geoid.world.no_fly[0].zmin, with_geoid.world.no_fly[0].zmax) == (40 - 17 - 12.5, 140 - 17 - 12.5)
    assert not with_geoid.notes
    without = _import(tmp_path, [_zone(geometry=[v])])
    assert without.world.no_fly[0].zmin == 40 - 12.5
    assert any("WGS84" in n for n in without.notes)


# ---- shapes -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("x, y, radius_m", [(0.0, 0.0, 100.0), (2500.0, -2000.0, 400.0), (-1500.0, 2600.0, 30.0)])
def test_a_circle_becomes_a_polygon_that_contains_the_geodesic_circle(tmp_path, x, y, radius_m):
    lon, lat = _lonlat(x, y)
    hp = {"type": "Circle", "center": [lon, lat], "radius": radius_m}
    z = _import(tmp_path, [_zone(geometry=[_volume(horizontalProjection=hp)])]).world.no_fly[0]
    assert z.kind == "circle" and len(z.footprint) == CIRCLE_SIDES
    polygon = Polygon(z.footprint)
    lats, lons = vreckon(np.full(720, lat), np.full(720, lon), radius_m, np.arange(720) * 0.5)
    world = World.from_dict(BASE)
    enu = world.from_geodetic(np.column_stack([lats, lons, np.full(720, ORIGIN["alt"])]))
    assert all(polygon.contains(Point(px, py)) for px, py, _ in enu)
    # circumscribed, not much more: the vertices at r / cos(pi / 32) of the ENU radius
    cx, cy, r = z.circle
    assert r == pytest.approx(radius_m, rel=2e-3)
    assert np.hypot(z.footprint[:, 0] - cx, z.footprint[:, 1] - cy) == pytest.approx(
        r / math.cos(math.pi / CIRCLE_SIDES))


def test_a_circle_radius_in_feet(tmp_path):
    lon, lat = _lonlat(0, 0)
    hp = {"type": "Circle", "center": [lon, lat], "radius": 1000}
    z = _import(tmp_path, [_zone(geometry=[_volume(uomDimensions="FT", horizontalProjection=hp)])]).world.no_fly[0]
    assert z.circle[2] == pytest.approx(1000 * FOOT_M, rel=1e-3)


def test_polygon_vertices_land_where_they_were_in_enu(tmp_path):
    z = _import(tmp_path, [_zone()]).world.no_fly[0]
    assert z.footprint == pytest.approx(np.array([[100, 100], [150, 100], [150, 150], [100, 150]]), abs=1e-3)


def test_zones_of_several_volumes_and_zones_outside_the_world(tmp_path):
    far = _volume(horizontalProjection={"type": "Polygon", "coordinates": _square(9000, 9000, 50)})
    straddling = _volume(horizontalProjection={"type": "Polygon", "coordinates": _square(2950, 0, 100)})
    result = _import(tmp_path, [_zone(geometry=[_volume(), _volume(lowerLimit=50,
                                horizontalProjection={"type": "Polygon", "coordinates": _square(0, 0, 300)})]),
                                _zone(identifier="FAR", geometry=[far]),
                                _zone(identifier="EDGE", geometry=[straddling])])
    assert [z.id for z in result.world.no_fly] == ["Z1#0", "Z1#1", "EDGE"]
    assert result.world.no_fly[1].zmin == 50.0
    assert result.skipped == [{"index": 1, "id": "FAR", "reason": "wholly outside the world's bounds"}]
    assert result.world.no_fly[2].bbox[3] == pytest.approx(3000.0)  # clipped, and said so
    assert any("EDGE" in n and "clipped" in n for n in result.notes)


# ---- times --------------------------------------------------------------------------------------------
def _windows(tmp_path, applicability, **kw):
    return _import(tmp_path, [_zone(applicability=applicability)], **kw).world.no_fly[0].windows


def test_dated_and_permanent_periods(tmp_path):
    dated = [{"permanent": "NO", "startDateTime": "2027-06-05T08:00:00Z", "endDateTime": "2027-06-05T12:00:00+02:00"}]
    assert [tuple(map(rfc3339, w)) for w in _windows(tmp_path, dated)] == [("2027-06-05T08:00:00Z",
                                                                              "2027-06-05T10:00:00Z")]
    open_end = [{"permanent": "NO", "startDateTime": "2027-06-05T08:00:00Z"}]
    assert _windows(tmp_path, open_end) == ((parse_rfc3339("2027-06-05T08:00:00Z", "t"), math.inf),)
    assert _windows(tmp_path, [*dated, {"permanent": "YES"}]) == ()  # any permanent period: always


def test_weekly_schedule_expands_over_the_horizon_and_holds_outside_it(tmp_path):
    period = {"permanent": "NO", "startDateTime": "2027-05-01T00:00:00Z", "endDateTime": "2027-07-01T00:00:00Z",
              "schedule": [{"day": ["SAT", "SUN"], "startTime": "08:00:00.00Z", "endTime": "20:00:00.00Z"}]}
    windows = [tuple(map(rfc3339, w)) for w in _windows(tmp_path, [period], horizon_days=7)]
    assert windows == [("2027-05-01T00:00:00Z", "2027-06-05T00:00:00Z"),  # before the horizon: in force
                       ("2027-06-05T08:00:00Z", "2027-06-05T20:00:00Z"),
                       ("2027-06-06T08:00:00Z", "2027-06-06T20:00:00Z"),
                       ("2027-06-12T00:00:00Z", "2027-07-01T00:00:00Z")]  # after it: in force


def test_schedule_time_zones_midnight_and_any_day():
    h0, h1 = SAT, SAT + 3 * 86400
    overnight = DailyPeriod(("SAT",), time_of_day("22:00Z", "s"), time_of_day("02:00Z", "e"))
    assert tuple(map(rfc3339, expand_schedule([overnight], -math.inf, math.inf, h0, h1)[1])) == (
        "2027-06-05T22:00:00Z", "2027-06-06T02:00:00Z")
    helsinki = DailyPeriod(("MON",), time_of_day("09:00+03:00", "s"), time_of_day("17:00+03:00", "e"))
    ws = expand_schedule([helsinki], -math.inf, math.inf, h0, h1)
    assert (rfc3339(ws[1][0]), rfc3339(ws[1][1])) == ("2027-06-07T06:00:00Z", "2027-06-07T14:00:00Z")
    whole_days = DailyPeriod(("ANY",), time_of_day("00:00Z", "s"), time_of_day("24:00Z", "e", allow_24=True))
    assert expand_schedule([whole_days], h0, h1, h0, h1) == [(h0, h1)]  # merged into one


# ---- refusals: one line naming the file, the zone and the field -----------------------------------------
BAD = {
    "no-features": ({"title": "t"}, "a list of features"),
    "identifier": ([_zone(identifier=7)], "features[0]: identifier must be a non-empty string"),
    "country": ([_zone(country="Finland")], "(identifier 'Z1'): country must be three capital letters"),
    "restriction": ([_zone(restriction="FORBIDDEN")], "(identifier 'Z1'): restriction must be one of"),
    "reason": ([_zone(reason=["FUN"])], "(identifier 'Z1'): reason[0] must be one of"),
    "type": ([_zone(type="X")], "(identifier 'Z1'): type must be one of COMMON, CUSTOMIZED"),
    "unknown": ([_zone(colour="red")], "(identifier 'Z1'): unknown field(s) ['colour']"),
    "uom": ([_zone(geometry=[_volume(uomDimensions="KM")])], "geometry[0].uomDimensions must be one of M, FT"),
    "reference": ([_zone(geometry=[_volume(lowerVerticalReference="SFC")])],
                  "geometry[0].lowerVerticalReference must be one of AGL, AMSL, WGS84"),
    "limit": ([_zone(geometry=[_volume(upperLimit="high")])], "geometry[0].upperLimit must be a number"),
    "inverted": ([_zone(geometry=[_volume(lowerLimit=100, upperLimit=50)])],
                 "geometry[0].upperLimit: the top (z 50 m) is not above the floor (z 100 m)"),
    "no-geometry": ([_zone(geometry=[])], "geometry must be a non-empty list of volumes"),
    "shape": ([_zone(geometry=[_volume(horizontalProjection={"type": "Line", "coordinates": []})])],
              "geometry[0].horizontalProjection.type must be one of Polygon, Circle"),
    "radius": ([_zone(geometry=[_volume(horizontalProjection={"type": "Circle", "center": [24.9, 60.1],
                                                              "radius": -5})])],
               "geometry[0].horizontalProjection.radius must be > 0"),
    "center": ([_zone(geometry=[_volume(horizontalProjection={"type": "Circle", "center": [24.9, 95],
                                                              "radius": 5})])],
               "horizontalProjection.center[1] (lat) 95.0 is outside [-90, 90]"),
    "open-ring": ([_zone(geometry=[_volume(horizontalProjection={"type": "Polygon",
                                                                 "coordinates": [_square(0, 0, 10)[0][:-1]]})])],
                  "horizontalProjection.coordinates[0] is not closed"),
    "crossing": ([_zone(geometry=[_volume(horizontalProjection={"type": "Polygon", "coordinates": [[
        _lonlat(0, 0), _lonlat(10, 10), _lonlat(10, 0), _lonlat(0, 10), _lonlat(0, 0)]]})])],
                 "horizontalProjection.coordinates (in ENU metres) is not simple"),
    "no-applicability": ([_zone(applicability=[])], "applicability must be a non-empty list"),
    "permanent": ([_zone(applicability=[{"permanent": "MAYBE"}])], "applicability[0].permanent must be one of YES, NO"),
    "contradiction": ([_zone(applicability=[{"permanent": "YES", "startDateTime": "2027-01-01T00:00:00Z"}])],
                      "applicability[0].permanent: YES beside startDateTime"),
    "no-period": ([_zone(applicability=[{"permanent": "NO"}])], "applicability[0]: a period that is not permanent"),
    "datetime": ([_zone(applicability=[{"permanent": "NO", "startDateTime": "2027-01-01 08:00"}])],
                 "applicability[0].startDateTime must be an RFC 3339 date-time with a time zone"),
    "order": ([_zone(applicability=[{"permanent": "NO", "startDateTime": "2027-01-02T00:00:00Z",
                                     "endDateTime": "2027-01-01T00:00:00Z"}])],
              "applicability[0].endDateTime 2027-01-01T00:00:00Z is not after startDateTime"),
    "day": ([_zone(applicability=[{"permanent": "NO", "schedule": [{"day": ["FRIDAY"], "startTime": "08:00Z",
                                                                    "endTime": "09:00Z"}]}])],
            "applicability[0].schedule[0].day[0] must be one of MON"),
    "time": ([_zone(applicability=[{"permanent": "NO", "schedule": [{"day": ["MON"], "startTime": "08:00",
                                                                     "endTime": "09:00Z"}]}])],
             "applicability[0].schedule[0].startTime must be a time of day with its time zone"),
    "duplicate": ([_zone(), _zone()], "features[1] (identifier 'Z1'): geometry[0]: identifier: a zone 'Z1' is in"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_zones_are_refused_in_one_line_naming_the_field(tmp_path, capsys, name):
    content, expected = BAD[name]
    path = tmp_path / "zones.json"
    path.write_text(json.dumps(content if isinstance(content, dict) else {"features": content}))
    world = tmp_path / "w.json"
    world.write_text(json.dumps(BASE))
    assert main(["world", "import-zones", str(world), str(path), "-o", str(tmp_path / "out.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"skyrelay: error: {path}: ")
    assert expected in err[0]
    assert not (tmp_path / "out.json").exists()


def test_a_skipped_zone_is_checked_all_the_same(tmp_path):
    with pytest.raises(WorldError, match="geometry\\[0\\].uomDimensions"):
        _import(tmp_path, [_zone(restriction="NO_RESTRICTION", geometry=[_volume(uomDimensions="yards")])])


# ---- ED-318 -------------------------------------------------------------------------------------------
def test_ed318_feature_collection(tmp_path):
    lon, lat = _lonlat(-500, -500)
    layer = {"lower": 0, "lowerReference": "AGL", "upper": 400, "upperReference": "AGL", "uom": "ft"}

    def feature(ident, kind, geometry, **props):
        p = {"identifier": ident, "country": "FIN", "name": [{"text": ident, "lang": "en-GB"}], "type": kind,
             "variant": "COMMON", "zoneAuthority": [{"purpose": "AUTHORIZATION"}], **props}
        return {"type": "Feature", "properties": p, "geometry": {**geometry, "layer": layer}}

    features = [
        feature("A", "REQ_AUTHORIZATION", {"type": "Polygon", "coordinates": _square(100, 100, 50)}),
        feature("B", "PROHIBITED", {"type": "Point", "coordinates": [lon, lat],
                                    "extent": {"subType": "Circle", "radius": 200}},
                limitedApplicability=[{"startDateTime": "2027-06-05T08:00:00Z",
                                       "schedule": [{"day": ["SAT"], "startTime": "08:00Z", "endTime": "12:00Z"}]}]),
        feature("C", "PROHIBITED", {"type": "MultiPolygon", "coordinates": [_square(0, 0, 20), _square(40, 0, 20)]}),
        feature("U", "USPACE", {"type": "Polygon", "coordinates": _square(300, 300, 50)}),
    ]
    path = tmp_path / "ed318.json"
    path.write_text(json.dumps({"type": "FeatureCollection", "metadata": {}, "features": features}))
    result = import_zones(World.from_dict(BASE), path, horizon_start=SAT)
    zones = {z.id: z for z in result.world.no_fly}
    assert set(zones) == {"A", "B", "C#0", "C#1"}
    assert zones["A"].tags["restriction"] == "REQ_AUTHORISATION" and zones["A"].tags["source"] == "ED-318 ed318.json"
    assert zones["A"].zmax == pytest.approx(400 * FOOT_M)
    assert zones["B"].kind == "circle" and zones["B"].circle[2] == pytest.approx(200, rel=1e-3)
    assert rfc3339(zones["B"].windows[0][0]) == "2027-06-05T08:00:00Z" and zones["B"].windows[-1][1] == math.inf
    assert result.skipped[0]["id"] == "U" and result.skipped[0]["reason"].startswith("USPACE")
    features[1]["properties"]["limitedApplicability"][0]["schedule"][0]["startEvent"] = "SR"
    path.write_text(json.dumps({"type": "FeatureCollection", "metadata": {}, "features": features}))
    with pytest.raises(WorldError, match="startEvent: daylight events"):
        import_zones(World.from_dict(BASE), path, horizon_start=SAT)


# ---- the world format's windows -------------------------------------------------------------------------
def test_windows_round_trip_and_old_worlds_keep_their_meaning():
    d = {**BASE, "no_fly": [{"polygon": [[0, 0], [10, 0], [10, 10]], "zmin": 0.0, "zmax": 50.0, "id": "w",
                             "windows": [{"start": "2027-06-05T08:00:00Z", "end": "2027-06-05T20:00:00.250000Z"},
                                         {"start": "2027-06-12T08:00:00Z"}]}]}
    world = World.from_dict(d)
    assert world.to_dict()["no_fly"] == d["no_fly"]
    again = pickle.loads(pickle.dumps(world))
    assert again.no_fly[0].windows == world.no_fly[0].windows
    helsinki = json.loads((DATA / "helsinki.json").read_text())
    assert World.from_dict(helsinki).to_dict() == helsinki  # no windows field appears


@pytest.mark.parametrize("windows, expected", [
    ([], "windows must be a non-empty list"),
    ([{}], "windows[0] needs a start or an end"),
    ([{"start": "2027-06-05T08:00:00"}], "windows[0].start must be an RFC 3339 date-time with a time zone"),
    ([{"start": "2027-06-05T08:00:00Z", "end": "2027-06-05T07:00:00Z"}], "windows[0]: end"),
    ([{"start": "2027-06-05T08:00:00Z", "until": "x"}], "windows[0]: unknown field(s) ['until']"),
])
def test_bad_windows_are_refused(windows, expected):
    d = {**BASE, "no_fly": [{"circle": [0, 0, 5], "zmin": 0, "zmax": 9, "id": "z", "windows": windows}]}
    with pytest.raises(WorldError) as refused:
        World.from_dict(d)
    assert str(refused.value).startswith("<data>: no_fly[0] (id 'z'): windows") and expected in str(refused.value)


def test_a_building_has_no_windows():
    d = {**BASE, "obstacles": [{"box": [0, 0, 0, 5, 5, 5], "windows": [{"start": "2027-06-05T08:00:00Z"}]}]}
    with pytest.raises(WorldError, match="obstacles\\[0\\]: windows: only a no_fly zone"):
        World.from_dict(d)


def test_windows_survive_export_and_import_of_geojson(tmp_path, capsys):
    world = tmp_path / "zoned.json"
    assert main(["world", "import-zones", str(DATA / "helsinki.json"), str(DATA / "uas-zones-helsinki.json"),
                 "-o", str(world), "--from", "2027-06-05T00:00:00Z"]) == 0
    gj = tmp_path / "zoned.geojson"
    assert main(["world", "export-geojson", str(world), "-o", str(gj)]) == 0
    again = tmp_path / "again.json"
    assert main(["world", "import-geojson", str(gj), "-o", str(again)]) == 0
    before = {z.id: z.windows for z in World.load(world).no_fly}
    after = {z.id: z.windows for z in World.load(again).no_fly}
    assert after == before and after["HEL-WKD"]
