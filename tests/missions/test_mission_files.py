"""The files people exchange: .plan, QGC WPL 110 and GeoJSON, round trips and errors."""

from __future__ import annotations

import json
import math
import warnings

import pytest
from missions_fixtures import mission_plan
from pymavlink.dialects.v20 import common as mavlink

from missions.errors import MissionFileError, MissionFileWarning
from missions.fence import Fence, FenceCircle, FencePolygon
from missions.items import MissionItem, items_match
from missions.plan_file import MissionPlan, dumps_plan, loads_plan, read_plan, write_plan
from missions.track_geojson import items_from_geojson, mission_geojson, read_mission_geojson, write_mission_geojson
from missions.wpl_file import WaypointFile, loads_wpl, read_wpl, write_wpl

REFERENCE_PLAN = {
    "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
    "mission": {
        "version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 15, "hoverSpeed": 5,
        "globalPlanAltitudeMode": 1, "plannedHomePosition": [47.397742, 8.545594, 488.0],
        "items": [
            {"type": "SimpleItem", "command": 22, "frame": 3, "autoContinue": True, "doJumpId": 1,
             "params": [0, 0, 0, None, 47.397742, 8.545594, 20],
             "Altitude": 20, "AltitudeMode": 1, "AMSLAltAboveTerrain": None},
            {"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": True, "doJumpId": 2,
             "params": [0, 0, 0, None, 47.398500, 8.546500, 30],
             "Altitude": 30, "AltitudeMode": 1, "AMSLAltAboveTerrain": None},
            {"type": "SimpleItem", "command": 20, "frame": 2, "autoContinue": True, "doJumpId": 3,
             "params": [0, 0, 0, 0, 0, 0, 0]}]},
    "geoFence": {
        "version": 2,
        "polygons": [{"version": 1, "inclusion": False, "fenceAction": 1,
                      "polygon": [[47.3980, 8.5450], [47.3980, 8.5460], [47.3975, 8.5460], [47.3975, 8.5450]]}],
        "circles": [{"inclusion": False, "circle": {"center": [47.3990, 8.5440], "radius": 25.0}}]},
    "rallyPoints": {"version": 2, "points": [[47.3970, 8.5470, 30.0]]},
}


def full_plan() -> MissionPlan:
    fence = Fence(
        (FencePolygon(((473980000, 85450000), (473980000, 85460000), (473975000, 85460000)), True),
         FencePolygon(((473981000, 85451000), (473982000, 85451000), (473982000, 85452000),
                       (473981000, 85452000)), False)),
        (FenceCircle((473990000, 85440000), 25.5, False),),
        (473977420, 85455940, 15.0))
    return MissionPlan(mission=tuple(mission_plan(30)), fence=fence.items(), rally=tuple(mission_plan(3, 2)),
                       home=(47.397742, 8.545594, 488.0))


def test_reference_plan_reads_with_nan_yaw_and_all_three_types():
    plan = loads_plan(json.dumps(REFERENCE_PLAN))
    assert [i.command for i in plan.mission] == [22, 16, 20]
    assert math.isnan(plan.mission[0].param4) and plan.mission[0].x == 473977420
    assert plan.mission[0].current == 1 and plan.mission[2].frame == 2
    assert [i.command for i in plan.fence] == [5002] * 4 + [5004]
    assert plan.fence[0].param1 == 4 and plan.fence[4].param1 == 25.0
    assert plan.rally[0].command == mavlink.MAV_CMD_NAV_RALLY_POINT and plan.rally[0].z == 30.0
    assert plan.rally[0].mission_type == mavlink.MAV_MISSION_TYPE_RALLY
    assert plan.home == (47.397742, 8.545594, 488.0)


def test_plan_round_trip_is_lossless(tmp_path):
    plan = full_plan()
    path = tmp_path / "p.plan"
    write_plan(plan, path)
    back = read_plan(path)
    assert items_match(back.mission, plan.mission)
    assert items_match(back.fence, plan.fence) and items_match(back.rally, plan.rally)
    assert back.home == plan.home
    assert dumps_plan(back) == path.read_text()
    doc = json.loads(path.read_text())
    assert doc["mission"]["items"][0]["params"][3] is None  # NaN yaw written as null
    assert doc["geoFence"]["breachReturn"] == [47.397742, 8.545594, 15]


@pytest.mark.parametrize(("mutate", "message"), [
    (lambda d: d.update(fileType="Mission"), "fileType: expected \"Plan\""),
    (lambda d: d["mission"]["items"][1]["params"].pop(), "mission.items[1].params: expected 7 values, got 6"),
    (lambda d: d["mission"]["items"][0].update(command="22"), "mission.items[0].command: expected an integer"),
    (lambda d: d["mission"]["items"][1]["params"].__setitem__(4, 95.0), "mission.items[1].params: latitude"),
    (lambda d: d["mission"].update(version=3), "mission.version: unsupported version 3"),
    (lambda d: d["geoFence"]["polygons"][0]["polygon"].pop(), None),
    (lambda d: d["geoFence"]["polygons"][0]["polygon"][1:], None),
    (lambda d: d["geoFence"]["circles"][0]["circle"].update(radius=-1), "geoFence.circles[0].circle.radius"),
    (lambda d: d["rallyPoints"]["points"].__setitem__(0, [47.0, 8.0]), "rallyPoints.points[0]"),
    (lambda d: d.pop("mission"), "mission: missing"),
])
def test_bad_plan_files_give_one_line_naming_the_field(mutate, message):
    doc = json.loads(json.dumps(REFERENCE_PLAN))
    mutate(doc)
    if message is None:  # a 3-vertex polygon is still valid
        loads_plan(json.dumps(doc), "x.plan")
        return
    with pytest.raises(MissionFileError) as exc:
        loads_plan(json.dumps(doc), "x.plan")
    text = str(exc.value)
    assert text.startswith("x.plan: ") and message in text and "\n" not in text


def test_not_json_names_the_line():
    with pytest.raises(MissionFileError, match=r"x.plan: line 3: not JSON"):
        loads_plan('{\n"fileType": "Plan",\n oops}', "x.plan")


def test_survey_items_are_expanded_or_skipped_with_a_warning():
    doc = json.loads(json.dumps(REFERENCE_PLAN))
    simple = doc["mission"]["items"][1]
    doc["mission"]["items"].insert(1, {"type": "ComplexItem", "complexItemType": "survey",
                                       "TransectStyleComplexItem": {"Items": [simple, simple]}})
    doc["mission"]["items"].insert(1, {"type": "ComplexItem", "complexItemType": "StructureScan"})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plan = loads_plan(json.dumps(doc))
    assert [i.command for i in plan.mission] == [22, 16, 16, 16, 20]
    assert [i.seq for i in plan.mission] == [0, 1, 2, 3, 4]
    assert any(issubclass(w.category, MissionFileWarning) and "StructureScan" in str(w.message) for w in caught)


def test_wpl_round_trip_keeps_home_at_item_zero(tmp_path):
    items = tuple(mission_plan(25))
    path = tmp_path / "m.waypoints"
    write_wpl(WaypointFile(items, home=(47.397742, 8.545594, 488.0)), path)
    lines = path.read_text().splitlines()
    assert lines[0] == "QGC WPL 110" and lines[1].split("\t")[:4] == ["0", "1", "0", "16"]
    assert lines[2].split("\t")[0] == "1" and len(lines) == 27
    back = read_wpl(path)
    assert back.home == (47.397742, 8.545594, 488.0)
    assert items_match(back.items, items)
    as_px4 = read_wpl(path, home_at_zero=False)
    assert len(as_px4.items) == 26 and as_px4.home is None


def test_wpl_reads_the_reference_example_with_spaces_and_comments():
    text = ("QGC WPL 110\n# a comment\n"
            "0 1 0 16 0 0 0 0 47.3977420 8.5455940 488.000000 1\n"
            "1\t0\t3\t22\t0\t0\t0\t0\t47.3977420\t8.5455940\t20.000000\t1\n"
            "\n2\t0\t3\t16\t0\t0\t0\t0\t47.3985000\t8.5465000\t30.000000\t1\n"
            "3\t0\t3\t20\t0\t0\t0\t0\t0.0000000\t0.0000000\t0.000000\t1\n")
    wp = loads_wpl(text)
    assert [i.command for i in wp.items] == [22, 16, 20] and wp.items[1].x == 473985000
    assert wp.home[2] == 488.0


@pytest.mark.parametrize(("text", "message"), [
    ("QGC WPL 100\n", "line 1: expected 'QGC WPL 110'"),
    ("QGC WPL 110\n0 1 0 16 0 0 0 0 47.39 8.54 488\n", "line 2: expected 12 fields, got 11"),
    ("QGC WPL 110\n0 1 0 16 0 0 0 0 47.39 8.54 488 1\n2 0 3 16 0 0 0 0 47.39 8.54 20 1\n", "line 3: index 2"),
    ("QGC WPL 110\n0 1 0 16 0 0 0 0 97.39 8.54 488 1\n", "line 2: latitude/longitude out of range"),
    ("QGC WPL 110\n0 1 0 16 0 zero 0 0 47.39 8.54 488 1\n", "line 2: a parameter is not a number"),
])
def test_bad_wpl_files_name_the_line(text, message):
    with pytest.raises(MissionFileError, match="m.txt: " + message):
        loads_wpl(text, "m.txt")


def test_geojson_track_round_trip(tmp_path):
    rtl = MissionItem(12, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    items = (*mission_plan(12), rtl)
    doc = mission_geojson(items)
    assert doc["features"][0]["geometry"]["type"] == "LineString"
    lon, lat, alt = doc["features"][0]["geometry"]["coordinates"][0]
    assert (lat, lon) == (items[0].lat, items[0].lon) and alt == items[0].z
    path = tmp_path / "t.geojson"
    write_mission_geojson(items, path)
    assert items_match(read_mission_geojson(path), items)
    with pytest.raises(MissionFileError, match="features"):
        bad = json.loads(json.dumps(doc))
        del bad["features"][2]["properties"]["command"]
        items_from_geojson(bad)
