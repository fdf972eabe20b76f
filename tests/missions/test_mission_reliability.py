"""Issue 16, missions side: ``skyrelay mission`` never hangs and never shows a traceback.

Every field of a .plan / WPL item is checked against its MISSION_ITEM_INT wire type when the file is
read (exit 2, one line naming the file, the item and the field), more than 65,535 items is refused, an
exception in the connection's reader thread fails the pending transfers at once, bad options are one
line, and the commands talk to a simulator that signs (``--signing-key``). A hypothesis property test
feeds random JSON and text to the readers: a MissionFileError or a plan, never another exception."""

from __future__ import annotations

import json
import math
import socket
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from missions_fixtures import encode, mission_plan
from pymavlink.dialects.v20 import common as mavlink
from sim_fixtures import api_url, open_swarm

from missions.client import MissionClient
from missions.errors import MissionError, MissionFileError
from missions.fence import circle_items
from missions.items import MissionItem, renumber
from missions.plan_file import MissionPlan, dumps_plan, loads_plan, write_plan
from missions.protocol import TransferTimeouts
from missions.track_geojson import items_from_geojson, mission_geojson
from missions.transfer import MissionTransferServer, UploadFailed
from missions.wpl_file import loads_wpl
from planner.geo import to_e7
from sim.swarm import PX4_HOME
from sim.wire import key_from_passphrase
from skyrelay.cli import main

NO_VEHICLE = "udpin:127.0.0.1:0"  # never reached: a bad file is refused before connecting


def _plan_doc(item: dict) -> dict:
    doc = json.loads(dumps_plan(MissionPlan(mission=tuple(mission_plan(2)))))
    doc["mission"]["items"].append(item)
    return doc


def _simple(frame: int = 6, command: int = 16, params=(0, 0, 0, None, 47.4, 8.5, 20)) -> dict:
    return {"type": "SimpleItem", "frame": frame, "command": command, "autoContinue": True,
            "doJumpId": 3, "params": list(params)}


PLAN_CASES = {
    "local 1e308": (_simple(1, params=(0, 0, 0, 0, 1e308, 0, 5)), "mission.items[2]: params[4]=1e+308 m does not fit"),
    "local Infinity": ('LOCAL_INF', "mission.items[2].params[4]: expected a finite number"),
    "local NaN": ('LOCAL_NAN', "mission.items[2]: params[4]=nan m does not fit"),
    "command 70000": (_simple(command=70000), "mission.items[2]: command=70000 does not fit uint16"),
    "frame 300": (_simple(frame=300), "mission.items[2]: frame=300 does not fit uint8"),
    "param 1e308": (_simple(params=(1e308, 0, 0, 0, 47.4, 8.5, 20)), "mission.items[2]: param1=1e+308 does not fit"),
    "transect string": ({"type": "ComplexItem", "complexItemType": "survey", "TransectStyleComplexItem": "x"},
                        "mission.items[2].TransectStyleComplexItem: expected an object"),
}


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("skyrelay: error: "), err
    return err[0]


@pytest.mark.parametrize("case", sorted(PLAN_CASES))
def test_plan_items_out_of_wire_range_exit_2_naming_item_and_field(case, tmp_path, capsys):
    item, expected = PLAN_CASES[case]
    path = tmp_path / "bad.plan"
    if item in ("LOCAL_INF", "LOCAL_NAN"):  # JSON has no such literals; Python's json writes them
        value = math.inf if item == "LOCAL_INF" else math.nan
        item = _simple(1, params=(0, 0, 0, 0, value, 0, 5))
    path.write_text(json.dumps(_plan_doc(item)))
    assert main(["mission", "upload", str(path), "--connect", NO_VEHICLE]) == 2
    line = _one_error_line(capsys)
    assert str(path) in line and expected in line


WPL_CASES = {
    "local NaN": ("0\t0\t1\t16\t0\t0\t0\t0\tnan\t0\t5\t1", "line 4: x = nan is not a finite number"),
    "local inf": ("0\t0\t1\t16\t0\t0\t0\t0\t0\tinf\t5\t1", "line 4: y = inf is not a finite number"),
    "local x 3e9": ("0\t0\t1\t16\t0\t0\t0\t0\t3e9\t0\t5\t1", "line 4: x=3000000000.0 m does not fit"),
    "command 70000": ("0\t0\t3\t70000\t0\t0\t0\t0\t47.4\t8.5\t5\t1", "line 4: command=70000 does not fit uint16"),
    "param 1e308": ("0\t0\t3\t16\t1e308\t0\t0\t0\t47.4\t8.5\t5\t1", "line 4: param1=1e+308 does not fit float32"),
}
WPL_HEAD = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.4\t8.5\t500\t1\n1\t0\t3\t16\t0\t0\t0\t0\t47.4\t8.5\t20\t1\n"


@pytest.mark.parametrize("case", sorted(WPL_CASES))
def test_wpl_items_out_of_wire_range_exit_2_naming_line_and_field(case, tmp_path, capsys):
    line, expected = WPL_CASES[case]
    path = tmp_path / "bad.waypoints"
    path.write_text(WPL_HEAD + line.replace("0\t0\t", "2\t0\t", 1) + "\n")
    assert main(["mission", "upload", str(path), "--connect", NO_VEHICLE]) == 2
    got = _one_error_line(capsys)
    assert str(path) in got and expected in got


def test_files_that_are_not_utf8_and_plans_over_65535_items_exit_2(tmp_path, capsys):
    raw = tmp_path / "latin1.waypoints"
    raw.write_bytes(WPL_HEAD.encode() + b"# caf\xe9\n")
    assert main(["mission", "upload", str(raw), "--connect", NO_VEHICLE]) == 2
    assert "not UTF-8 text (byte" in _one_error_line(capsys)
    big = tmp_path / "big.waypoints"
    row = "\t0\t3\t16\t0\t0\t0\t0\t47.4\t8.5\t20\t1\n"
    big.write_text("QGC WPL 110\n" + "".join(f"{i}{row}" for i in range(65537)))  # home + 65,536 items
    assert main(["mission", "upload", str(big), "--connect", NO_VEHICLE]) == 2
    assert "65536 items; a MAVLink plan holds at most 65535" in _one_error_line(capsys)
    with MissionClient(NO_VEHICLE) as client, pytest.raises(MissionError, match="MISSION_COUNT holds at most"):
        speed = MissionItem(0, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_CHANGE_SPEED)
        client.upload([speed] * 65536, system=1)  # not a struct.error in the reader


@pytest.mark.parametrize("argv,expected", [
    (["mission", "clear", "--connect", "udpin:127.0.0.1:99999"], "port '99999' is not in 0..65535"),
    (["mission", "clear", "--connect", "udpin:127.0.0.1:1", "--timeout", "nan"], "--timeout: must be a finite"),
    (["mission", "clear", "--connect", "udpin:127.0.0.1:1", "--sysid", "300"], "--sysid: a MAVLink system id"),
])
def test_bad_connection_options_exit_2_in_one_line(argv, expected, capsys):
    assert main(argv) == 2
    assert expected in _one_error_line(capsys)


def test_an_exception_in_the_reader_thread_fails_the_pending_upload_at_once():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vehicle:
        vehicle.bind(("127.0.0.1", 0))
        client = MissionClient(f"udpout:127.0.0.1:{vehicle.getsockname()[1]}",
                               timeouts=TransferTimeouts(default_s=60.0))  # so only the failure can end it

        def broken(msg, now):  # stands for any bug in code the reader thread runs
            raise RuntimeError("boom")

        with client:
            fut = client.upload_async(mission_plan(3), system=1)
            client.conn.subscribe(broken)
            fc = mavlink.MAVLink(None, 1, 1)
            addr = vehicle.recvfrom(65535)[1]  # the client's MISSION_COUNT or HEARTBEAT
            vehicle.sendto(mavlink.MAVLink_mission_request_int_message(255, 190, 0, 0).pack(fc), addr)
            with pytest.raises(MissionError, match="reader failed \\(RuntimeError: boom\\)"):
                fut.result(timeout=5)  # on main: the reader thread died and this waited forever


def test_mission_commands_talk_to_a_simulator_that_signs(tmp_path, capsys):
    key = tmp_path / "key.txt"
    key.write_text("skyrelay test key\n")
    swarm = open_swarm(1, signing_key=key_from_passphrase("skyrelay test key"))
    try:
        plan = tmp_path / "m.plan"
        write_plan(MissionPlan(mission=tuple(mission_plan(4))), plan)
        argv = ["mission", "upload", str(plan), "--connect", api_url(swarm), "--verify", "--signing-key", str(key)]
        assert main(argv) == 0, capsys.readouterr().err  # on main: no such option (exit 2)
        assert "uploaded 4 mission items" in capsys.readouterr().out
    finally:
        swarm.stop()


# -- property tests: random input never escapes as another exception ---------------------------------
_json = st.recursive(
    st.none() | st.booleans() | st.integers(min_value=-(10**30), max_value=10**30)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=8), inner, max_size=6),
    max_leaves=30)
_keys = st.sampled_from(["type", "command", "frame", "params", "autoContinue", "TransectStyleComplexItem",
                         "Items", "polygon", "circle", "center", "radius", "inclusion", "version", "points"])


@st.composite
def plan_like(draw):
    """Mostly valid .plan documents with random values planted where the reader looks."""
    doc = json.loads(dumps_plan(MissionPlan(mission=tuple(mission_plan(2)), fence=tuple(mission_plan(1, 1)),
                                            rally=tuple(mission_plan(1, 2)))))
    targets = [doc, doc["mission"], doc["mission"]["items"][0], doc["geoFence"], doc["rallyPoints"],
               doc["mission"]["items"][1]["params"], doc["geoFence"]["circles"][0]]
    for _ in range(draw(st.integers(1, 4))):
        target = draw(st.sampled_from(targets))
        if isinstance(target, list):
            target[draw(st.integers(0, len(target) - 1))] = draw(_json)
        else:
            target[draw(_keys | st.sampled_from(sorted(target)))] = draw(_json)
    return doc


def _read(fn, text):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            fn(text)
        except MissionFileError:
            pass


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(_json, plan_like()))
def test_plan_reader_gives_a_plan_or_a_mission_file_error(doc):
    _read(loads_plan, json.dumps(doc))


_tokens = st.sampled_from(["0", "1", "-1", "3", "6", "16", "70000", "300", "nan", "inf", "-inf", "1e308", "3e9",
                           "47.4", "8.5", "x", "", "1.5", "99999999999999999999"])


@st.composite
def wpl_like(draw):
    rows = draw(st.lists(st.lists(_tokens, min_size=10, max_size=13), max_size=5))
    return "QGC WPL 110\n" + "\n".join("\t".join(r) for r in rows) + "\n"


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(st.text(max_size=200), wpl_like()))
def test_wpl_reader_gives_a_plan_or_a_mission_file_error(text):
    _read(loads_wpl, text)


def test_items_out_of_range_on_the_wire_are_refused_not_raised():
    """A vehicle (our server side, in the simulator) must survive any item a client sends: an infinite
    altitude is MAV_MISSION_INVALID_PARAM7, a NaN legacy latitude INVALID_PARAM5_X."""
    server = MissionTransferServer(1, 1)
    server.handle(encode(mavlink.MAVLink_mission_count_message(1, 1, 2, 0)), 0.0)
    bad = mavlink.MAVLink_mission_item_int_message(1, 1, 0, 6, 16, 0, 1, 0, 0, 0, 0, 473977420, 85455940,
                                                   math.inf, 0)
    step = server.handle(encode(bad), 0.1)
    assert [m.type for m in step.messages] == [12] and isinstance(step.events[0], UploadFailed)
    server.handle(encode(mavlink.MAVLink_mission_count_message(1, 1, 1, 0)), 0.2)
    legacy = mavlink.MAVLink_mission_item_message(1, 1, 0, 6, 16, 0, 1, 0, 0, 0, 0, math.nan, 8.5, 20, 0)
    assert [m.type for m in server.handle(encode(legacy), 0.3).messages] == [10]


def test_mission_fly_reports_a_fence_breach_of_the_simulator_and_exits_4(tmp_path, capsys):
    """Issue 16 item 7: the vehicle breaches an exclusion zone on its way (GF_ACTION 2: it holds); on main
    the command showed "flying 0/N" until its battery ran out and exited 2."""

    lat, lon = PX4_HOME[0], PX4_HOME[1]
    items = [MissionItem.at(0, mavlink.MAV_CMD_NAV_TAKEOFF, lat, lon, 10.0, params=(0, 0, 0, math.nan))]
    items += [MissionItem.at(0, mavlink.MAV_CMD_NAV_WAYPOINT, lat + i * 2e-4, lon, 10.0) for i in range(1, 5)]
    fence = circle_items((to_e7(lat + 2e-4), to_e7(lon)), 5.0, inclusion=False)  # around waypoint 1
    path = tmp_path / "breach.plan"
    write_plan(MissionPlan(mission=renumber(items, 0), fence=renumber(fence, 1)), path)
    swarm = open_swarm(1)
    try:
        argv = ["mission", "fly", str(path), "--connect", api_url(swarm), "--max-time", "60"]
        assert main(argv) == 4
        err = capsys.readouterr().err
        assert "error: system 1 breached its geofence" in err, err
    finally:
        swarm.stop()


@st.composite
def geojson_like(draw):
    """Our own mission GeoJSON with random values planted in an item's properties and geometry."""
    doc = mission_geojson(mission_plan(2))
    items = [f for f in doc["features"] if f["properties"].get("kind") == "item"]
    targets = items + [f["properties"] for f in items]  # taken before any is replaced
    for _ in range(draw(st.integers(1, 3))):
        target = draw(st.sampled_from(targets))
        target[draw(st.sampled_from(sorted(target)))] = draw(_json)
    return doc


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(_json, geojson_like()))
def test_geojson_reader_gives_items_or_a_mission_file_error(doc):
    _read(lambda d: items_from_geojson(d, "<random>"), doc)
