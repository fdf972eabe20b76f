"""The ArduCopter 4.5 personality against a raw pymavlink ground station, checked against what the
recorded ArduCopter 4.5.7 SITL session shows (``shared/reference/ardupilot-copter-4.5.7-wire.md``)."""

from __future__ import annotations

import math

from pymavlink import mavutil
from sim_harness import NET_SPEEDUP, command, connect, download, heartbeat, recv, upload

from missions.items import MissionItem
from sim.vehicle.ardupilot import BOOT_S


def _texts(conn, timeout_s: float = 0.5) -> list[str]:
    out = []
    while (m := recv(conn, "STATUSTEXT", timeout_s)) is not None:
        out.append(m.text)
    return out


def _mission(home) -> list[MissionItem]:
    lat, lon, alt = home
    return [MissionItem.at(0, 16, lat, lon, 0.0, frame=5, current=1),            # replaced by the home
            MissionItem.at(1, 22, lat, lon, 10.0, params=(0, 0, 0, math.nan)),  # a NaN yaw: stored as 0
            MissionItem.at(2, 16, lat + 2e-4, lon, 10.0, params=(0, 2.0, 0, 0)),
            MissionItem(3, 6, 20, x=int(lat * 1e7), y=int(lon * 1e7), z=10.0)]  # RTL: no position kept


def test_identity_modes_and_parameters_are_arducopters(swarms):
    s = swarms(1, autopilot="ardupilot", speedup=NET_SPEEDUP).start()
    conn = connect(s)
    try:
        hb = heartbeat(conn)
        assert (hb.type, hb.autopilot, hb.custom_mode, hb.base_mode) == (2, 3, 0, 81)
        assert mavutil.mode_string_v10(hb) == "STABILIZE"  # pymavlink's own table decodes it
        assert command(conn, 176, 1, 4).result == 0
        hb = recv(conn, "HEARTBEAT", 3, where=lambda m: m.custom_mode == 4)
        assert hb.base_mode == 89 and mavutil.mode_string_v10(hb) == "GUIDED"
        conn.mav.param_request_read_send(1, 1, b"WPNAV_SPEED", -1)
        p = recv(conn, "PARAM_VALUE", 3, where=lambda m: m.param_id == "WPNAV_SPEED")
        assert p.param_value == 500.0 and p.param_type == 9  # cm/s, sent C-cast as ArduPilot does
        conn.mav.param_set_send(1, 1, b"WPNAV_SPEED", 800.0, 9)
        assert recv(conn, "PARAM_VALUE", 3, where=lambda m: m.param_id == "WPNAV_SPEED").param_value == 800.0
        assert s.call(lambda: s.vehicle(0).params["MPC_XY_CRUISE"]) == 8.0
        assert recv(conn, "EXTENDED_SYS_STATE", 1.5) is None  # only streamed when asked for
    finally:
        conn.close()


def test_boot_refusal_then_storage_as_arducopter_keeps_it(swarms):
    s = swarms(1, autopilot="ardupilot", speedup=2.0).start()  # the boot window lasts 1.1 s of wall time
    conn = connect(s)
    try:
        plan = _mission(s.vehicle(0).home_geo)
        conn.mav.mission_count_send(1, 1, len(plan), 0)
        ack = recv(conn, "MISSION_ACK", 2)
        assert ack.type == 4 and "Only 0 items are supported" in _texts(conn)
        assert s.wait_for(lambda: s.t > BOOT_S, timeout_s=5)
        conn.mav.mission_count_send(1, 1, len(plan), 0)
        assert recv(conn, ["MISSION_REQUEST", "MISSION_REQUEST_INT"], 2).get_type() == "MISSION_REQUEST"
        assert upload(conn, plan).type == 0
        assert "Flight plan received" in _texts(conn)
        back = download(conn)
    finally:
        conn.close()
    lat, lon, alt = s.vehicle(0).home_geo
    home = back[0]
    assert (home.frame, home.command, home.x, home.y) == (0, 16, round(lat * 1e7), round(lon * 1e7))
    assert abs(home.z - alt) < 1e-3
    assert back[1].frame == 3 and back[1].param4 == 0.0  # frame 6 reads back 3; the NaN yaw reads 0
    assert back[2].param2 == 0.0  # a copter keeps no acceptance radius
    assert (back[3].frame, back[3].x, back[3].y, back[3].z) == (0, 0, 0, 0.0)


def test_arducopter_flies_its_way_guided_arm_auto_mission_start(swarms):
    s = swarms(1, autopilot="ardupilot", speedup=NET_SPEEDUP).start()
    assert s.wait_for(lambda: s.t > BOOT_S, timeout_s=5)
    conn = connect(s)
    try:
        assert upload(conn, _mission(s.vehicle(0).home_geo)).type == 0
        assert command(conn, 176, 1, 3).result == 0  # AUTO, disarmed
        assert command(conn, 400, 1).result == 2  # refused in AUTO
        assert any("Arm: AUTO mode not armable" in line for line in s.event_log())
        assert command(conn, 176, 1, 4).result == 0  # GUIDED
        assert command(conn, 400, 1).result == 0
        assert any("Arming motors" in line for line in s.event_log())
        assert recv(conn, "HEARTBEAT", 3, where=lambda m: m.base_mode == 217) is not None
        assert command(conn, 176, 1, 3).result == 0  # AUTO on the ground: waits for MISSION_START
        assert s.call(lambda: s.vehicle(0).airborne) is False
        assert command(conn, 300, 0, 0).result == 0
        current = recv(conn, "MISSION_CURRENT", 3, where=lambda m: m.seq >= 1)
        assert current.total == 3  # four stored, the home not counted
        reached = recv(conn, "MISSION_ITEM_REACHED", 60, where=lambda m: m.seq == 3)
        assert reached is not None
    finally:
        conn.close()
    assert s.wait_for(lambda: not s.vehicle(0).armed, timeout_s=30)  # RTL landed and disarmed
    log = "\n".join(s.event_log())
    for text in ("Mission: 1 Takeoff", "Reached command #1", "Mission: 2 WP", "Mission: 3 RTL", "Disarming motors"):
        assert text in log, text
