"""The vehicles' Remote ID: the OPEN_DRONE_ID messages at the rates PX4 and ArduPilot send them, seen by
pymavlink and by MAVSDK (its ``mavlink_direct`` plugin: MAVSDK-Python has no Remote ID plugin, so the
raw messages), their fields, what each relays from the ground, and the arming checks that refuse with
the module failed (``sim.vehicle.remote_id``)."""

from __future__ import annotations

import asyncio
import collections
import json

import pytest
from pymavlink.dialects.v20 import common as mavlink
from sim_harness import command, connect, open_swarm, recv

from sim.vehicle.remote_id import FAILURE_TEXT, RemoteId, RemoteIdState, serial_number
from tests.waiting import wait_until

SPEEDUP = 10.0
ODID = ("OPEN_DRONE_ID_LOCATION", "OPEN_DRONE_ID_SYSTEM", "OPEN_DRONE_ID_BASIC_ID", "OPEN_DRONE_ID_OPERATOR_ID",
        "OPEN_DRONE_ID_ARM_STATUS", "OPEN_DRONE_ID_SYSTEM_UPDATE")


def _state(**over) -> RemoteIdState:
    base = dict(utc_s=1_767_225_600.0 + 125.5, lat=47.4, lon=8.5, alt_m=520.4, home_lat=47.4, home_lon=8.5,
                home_alt_m=488.0, vel_enu=(3.0, 4.0, 1.0), airborne=True, armed=True, gps_fix=True, emergency=False)
    base.update(over)
    return RemoteIdState(**base)


def _text(value) -> str:
    return (value.decode() if isinstance(value, bytes) else value).rstrip("\0")


def _run(rid: RemoteId, seconds: float, step_s: float = 0.02, **state) -> collections.Counter:
    """Drive ``rid`` on a fake clock for ``seconds``; the messages per name."""
    counts: collections.Counter = collections.Counter()
    t = 0.0
    while t < seconds - 1e-9:
        for _, msg in rid.due(t, _state(**state)):
            counts[msg.get_type()] += 1
        t += step_s
    return counts


def test_px4_schedule_and_fields_on_a_fake_clock():
    rid = RemoteId("px4", serial_number(3))
    counts = _run(rid, 10.0)
    # LOCATION and SYSTEM at 1 Hz, the module's ARM_STATUS at 1 Hz, BASIC_ID only when asked for
    assert counts == {"OPEN_DRONE_ID_LOCATION": 10, "OPEN_DRONE_ID_SYSTEM": 10, "OPEN_DRONE_ID_ARM_STATUS": 10}
    assert rid.set_interval("OPEN_DRONE_ID_BASIC_ID", 0.5, 10.0)
    loc = next(m for c, m in rid.due(10.0, _state()) if m.get_type() == "OPEN_DRONE_ID_LOCATION")
    basic = next(m for c, m in rid.due(10.5, _state()) if m.get_type() == "OPEN_DRONE_ID_BASIC_ID")
    assert bytes(basic.uas_id).rstrip(b"\0") == b"SKYR70000003"
    assert basic.id_type == mavlink.MAV_ODID_ID_TYPE_SERIAL_NUMBER
    assert basic.ua_type == mavlink.MAV_ODID_UA_TYPE_HELICOPTER_OR_MULTIROTOR
    assert loc.status == mavlink.MAV_ODID_STATUS_AIRBORNE
    assert loc.direction == 100 * 37 and loc.speed_horizontal == 500 and loc.speed_vertical == 100  # atan2(3, 4)
    assert (loc.latitude, loc.longitude) == (474_000_000, 85_000_000)
    assert loc.altitude_geodetic == 520.0 and loc.height == pytest.approx(32.4, abs=1e-3)  # rounded, above home
    assert loc.height_reference == mavlink.MAV_ODID_HEIGHT_REF_OVER_TAKEOFF
    assert loc.horizontal_accuracy == mavlink.MAV_ODID_HOR_ACC_1_METER
    assert loc.vertical_accuracy == mavlink.MAV_ODID_VER_ACC_3_METER
    assert loc.barometer_accuracy == mavlink.MAV_ODID_VER_ACC_UNKNOWN
    assert loc.speed_accuracy == mavlink.MAV_ODID_SPEED_ACC_1_METERS_PER_SECOND
    assert loc.timestamp == pytest.approx(125.5) and loc.timestamp_accuracy == mavlink.MAV_ODID_TIME_ACC_0_1_SECOND
    ground = rid.location(_state(airborne=False, armed=False, vel_enu=(0.0, 0.0, 0.0)))
    assert ground.status == mavlink.MAV_ODID_STATUS_GROUND and ground.height == pytest.approx(32.4, abs=1e-3)
    assert rid.location(_state(emergency=True)).status == mavlink.MAV_ODID_STATUS_EMERGENCY
    no_fix = rid.location(_state(gps_fix=False, armed=False))
    assert (no_fix.latitude, no_fix.direction, no_fix.altitude_geodetic) == (0, 36100, -1000.0)
    system = rid._system_px4(_state())
    assert system.operator_location_type == mavlink.MAV_ODID_OPERATOR_LOCATION_TYPE_TAKEOFF
    assert (system.area_count, system.area_ceiling, system.operator_altitude_geo) == (1, -1000.0, 488.0)


def test_ardupilot_schedule_relays_the_ground():
    rid = RemoteId("ardupilot", serial_number(0))
    assert _run(rid, 9.0) == {"OPEN_DRONE_ID_LOCATION": 9, "OPEN_DRONE_ID_ARM_STATUS": 9, "OPEN_DRONE_ID_BASIC_ID": 3}
    assert not rid.set_interval("OPEN_DRONE_ID_BASIC_ID", 1.0, 9.0)  # not streams on ArduPilot
    system = mavlink.MAVLink_open_drone_id_system_message(
        1, 1, [0] * 20, 2, 1, 601_700_000, 249_400_000, 4, 300, 125.0, 5.0, 2, 0, 5.0, 0)
    rid2 = RemoteId("ardupilot", serial_number(0), start_s=9.0)
    rid2.handle(system, 9.0)
    rid2.handle(mavlink.MAVLink_open_drone_id_operator_id_message(0, 0, [0] * 20, 0, b"FIN87astrdge12k8"), 9.0)
    out = collections.Counter()
    relayed = {}
    t = 9.0
    while t < 18.0 - 1e-9:
        for _, m in rid2.due(t, _state()):
            out[m.get_type()] += 1
            relayed[m.get_type()] = m
        t += 0.05
    # dynamic: LOCATION and SYSTEM_UPDATE at 1 Hz; static: BASIC_ID, SYSTEM, OPERATOR_ID each every 3 s
    assert out == {"OPEN_DRONE_ID_LOCATION": 9, "OPEN_DRONE_ID_SYSTEM_UPDATE": 9, "OPEN_DRONE_ID_ARM_STATUS": 9,
                   "OPEN_DRONE_ID_BASIC_ID": 3, "OPEN_DRONE_ID_SYSTEM": 3, "OPEN_DRONE_ID_OPERATOR_ID": 3}
    assert relayed["OPEN_DRONE_ID_SYSTEM"].operator_latitude == 601_700_000
    assert _text(relayed["OPEN_DRONE_ID_OPERATOR_ID"].operator_id) == "FIN87astrdge12k8"
    loc = rid2.location(_state(armed=False))
    assert loc.status == mavlink.MAV_ODID_STATUS_GROUND and loc.height == 0.0  # ArduPilot: armed is airborne
    assert loc.timestamp_accuracy == mavlink.MAV_ODID_TIME_ACC_1_0_SECOND


def test_arm_checks_as_each_autopilot_words_them():
    rid = RemoteId("px4", serial_number(0))
    assert rid.px4_arm_check(2) == (None, False)
    rid.set_failed(True)
    assert rid.px4_arm_check(0) == (None, False)
    assert rid.px4_arm_check(1) == ("Preflight Fail: Open Drone ID system not ready", False)
    assert rid.px4_arm_check(2) == ("Preflight Fail: Open Drone ID system not ready", True)
    rid.enabled = False
    assert rid.px4_arm_check(2)[0] == "Preflight Fail: Open Drone ID system missing"
    ap = RemoteId("ardupilot", serial_number(0))
    assert ap.ardupilot_arm_check(0, 0.0) is None
    assert ap.ardupilot_arm_check(1, 0.0) == "operator location must be set"
    ap.handle(mavlink.MAVLink_open_drone_id_system_message(0, 0, [0] * 20, 2, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0), 10.0)
    assert ap.ardupilot_arm_check(1, 12.0) is None
    assert ap.ardupilot_arm_check(1, 13.5) == "SYSTEM not available"
    ap.set_failed(True)
    assert ap.ardupilot_arm_check(1, 12.0) == FAILURE_TEXT


def _arm(conn, timeout_s: float = 5.0):
    """Ask to arm; (COMMAND_ACK, the STATUSTEXTs sent around it: the refusal's text comes before the ACK)."""
    conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    texts = []

    def the_ack():
        m = conn.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=0.5)
        if m is not None and m.get_type() == "STATUSTEXT":
            texts.append(m)
        elif m is not None and m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            return m
        return None

    return wait_until(the_ack, timeout_s, interval_s=0), texts


def _count_over_stream(conn, sim_s: float, timeout_s: float = 20.0):
    """OPEN_DRONE_ID messages per name (and component) between two ATTITUDE stamps ``sim_s`` apart: the
    vehicle's own clock, not the wall's."""
    counts: collections.Counter = collections.Counter()
    components: dict[str, int] = {}
    first = recv(conn, "ATTITUDE", 5.0)
    assert first is not None
    end_ms = first.time_boot_ms + sim_s * 1000
    last = {}

    def clock_ran_out() -> bool:
        m = conn.recv_match(blocking=True, timeout=0.5)
        if m is None:
            return False
        kind = m.get_type()
        if kind == "ATTITUDE" and m.time_boot_ms >= end_ms:
            return True
        if kind in ODID:
            counts[kind] += 1
            components[kind] = m.get_srcComponent()
            last[kind] = m
        return False

    if wait_until(clock_ran_out, timeout_s, interval_s=0):
        return counts, components, last
    raise AssertionError("the stream stopped before its clock ran out")


def test_pymavlink_counts_px4_remote_id_at_its_rates():
    s = open_swarm(1, speedup=SPEEDUP).start()
    try:
        conn = connect(s, 0)
        ack = command(conn, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_OPEN_DRONE_ID_BASIC_ID, 1e6)
        assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
        conn.mav.open_drone_id_operator_id_send(1, 1, [0] * 20, 0, b"FIN87astrdge12k8")
        counts, components, last = _count_over_stream(conn, 6.0)
    finally:
        s.stop()
    for name in ("OPEN_DRONE_ID_LOCATION", "OPEN_DRONE_ID_SYSTEM", "OPEN_DRONE_ID_BASIC_ID",
                 "OPEN_DRONE_ID_ARM_STATUS"):
        assert 5 <= counts[name] <= 7, (name, counts)  # 1 Hz over 6 simulated seconds
    assert 4 <= counts["OPEN_DRONE_ID_OPERATOR_ID"] <= 7  # relayed once the ground sent it
    assert components["OPEN_DRONE_ID_ARM_STATUS"] == mavlink.MAV_COMP_ID_ODID_TXRX_1
    assert components["OPEN_DRONE_ID_LOCATION"] == 1
    assert bytes(last["OPEN_DRONE_ID_BASIC_ID"].uas_id).rstrip(b"\0") == b"SKYR70000000"
    assert last["OPEN_DRONE_ID_ARM_STATUS"].status == mavlink.MAV_ODID_ARM_STATUS_GOOD_TO_ARM
    assert last["OPEN_DRONE_ID_LOCATION"].status == mavlink.MAV_ODID_STATUS_GROUND


def test_pymavlink_counts_ardupilot_remote_id_and_its_relay():
    s = open_swarm(1, speedup=SPEEDUP, autopilot="ardupilot").start()
    try:
        conn = connect(s, 0)
        conn.mav.open_drone_id_system_send(1, 1, [0] * 20, 2, 1, 473_977_420, 85_455_940, 1, 0, -1000, -1000, 2, 0,
                                           488.0, 0)
        counts, _, last = _count_over_stream(conn, 9.0)
    finally:
        s.stop()
    assert 8 <= counts["OPEN_DRONE_ID_LOCATION"] <= 10 and 8 <= counts["OPEN_DRONE_ID_ARM_STATUS"] <= 10
    assert 2 <= counts["OPEN_DRONE_ID_BASIC_ID"] <= 4 and 2 <= counts["OPEN_DRONE_ID_SYSTEM"] <= 4  # every 3 s
    assert 7 <= counts["OPEN_DRONE_ID_SYSTEM_UPDATE"] <= 10
    assert last["OPEN_DRONE_ID_SYSTEM"].operator_latitude == 473_977_420  # the ground's, relayed


def test_mavsdk_sees_remote_id_through_mavlink_direct():
    pytest.importorskip("mavsdk.asyncio")
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync

    s = open_swarm(1, speedup=SPEEDUP).start()

    async def body():
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(config) as m:
            await m.add_any_connection(f"udpin://127.0.0.1:{s.ports(0)['api_remote']}")
            system = await m.first_autopilot(timeout_s=10.0)
            direct = MavlinkDirectAsync(system)
            seen = []
            t0 = s.time_s()
            async for msg in direct.subscribe_message("OPEN_DRONE_ID_LOCATION"):
                seen.append(json.loads(msg.fields_json))
                if len(seen) == 6:
                    return seen, s.time_s() - t0

    try:
        seen, sim_s = asyncio.run(asyncio.wait_for(body(), 60))
    finally:
        s.stop()
    assert 4.0 <= sim_s <= 7.5  # six at 1 Hz of the vehicle's clock
    assert seen[-1]["latitude"] == round(s.config.home[0] * 1e7) and seen[-1]["status"] == 1  # GROUND


def test_px4_refuses_to_arm_with_remote_id_failed():
    s = open_swarm(1, speedup=SPEEDUP).start()
    try:
        conn = connect(s, 0)
        s.set_vehicle_faults(0, remote_id_failure=True)
        status = recv(conn, "OPEN_DRONE_ID_ARM_STATUS", 5.0, where=lambda m: m.status != 0)
        ack, texts = _arm(conn)
        state = s.state(0)
        s.set_vehicle_faults(0, remote_id_failure=False)
        again, _ = _arm(conn)
    finally:
        s.stop()
    assert ack.result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED and not state["armed"]
    assert [(t.text, t.severity) for t in texts] == [("Preflight Fail: Open Drone ID system not ready", 2)]
    assert status.status == mavlink.MAV_ODID_ARM_STATUS_PRE_ARM_FAIL_GENERIC and status.error == FAILURE_TEXT
    assert state["faults"]["remote_id_failure"] is True
    assert again.result == mavlink.MAV_RESULT_ACCEPTED


def test_ardupilot_refuses_to_arm_when_did_options_enforce_it():
    s = open_swarm(1, speedup=SPEEDUP, autopilot="ardupilot", params={"SIM_ODID_OPT": 1}).start()
    try:
        conn = connect(s, 0)
        no_operator, first = _arm(conn)
        s.set_vehicle_faults(0, remote_id_failure=True)
        conn.mav.open_drone_id_system_send(1, 1, [0] * 20, 2, 1, 473_977_420, 85_455_940, 1, 0, -1000, -1000, 2, 0,
                                           488.0, 0)
        failed, second = _arm(conn)
    finally:
        s.stop()
    assert no_operator.result == failed.result == mavlink.MAV_RESULT_FAILED
    assert [t.text for t in first] == ["Arm: OpenDroneID: operator location must be set"]
    assert [t.text for t in second] == [f"Arm: OpenDroneID: {FAILURE_TEXT}"]


def test_remote_id_frames_are_signed_on_every_link_of_a_signing_vehicle():
    from sim.wire import key_from_passphrase

    key = key_from_passphrase("skyrelay test key")
    s = open_swarm(1, speedup=SPEEDUP, signing_key=key).start()
    try:
        got = {}
        for link in ("gcs", "api"):  # the first link packs with pymavlink, the others reuse the payload
            conn = connect(s, 0, link)
            conn.setup_signing(key, sign_outgoing=True)
            conn.mav.heartbeat_send(6, 8, 0, 0, 0)
            got[link] = [recv(conn, name, 5.0) for name in ("OPEN_DRONE_ID_LOCATION", "OPEN_DRONE_ID_ARM_STATUS")]
            conn.close()
    finally:
        s.stop()
    for link, msgs in got.items():
        assert all(m is not None and m._signed for m in msgs), link
        assert msgs[1].get_srcComponent() == mavlink.MAV_COMP_ID_ODID_TXRX_1
