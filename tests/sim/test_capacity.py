"""Issue 13 item 5: the PX4 personality stores missions as PX4 SITL does (UINT16_MAX - 1 items per
plan type); a smaller storage stays available as a fault (MIS_MAX_ITEMS, at start or by PARAM_SET)."""

from __future__ import annotations

import pytest
from sim_harness import NET_SPEEDUP, connect

from missions.client import MissionClient
from missions.errors import MissionNoSpaceError
from missions.items import MissionItem, items_match
from planner.geo import Origin, enu_to_geodetic


def _plan(n: int, home) -> list[MissionItem]:
    o = Origin(*home)
    out = []
    for k in range(n):
        lat, lon, _ = enu_to_geodetic(float(k % 100), float(k // 100), 0.0, o)
        out.append(MissionItem.at(k, 16, float(lat), float(lon), 20.0 + k % 7, current=int(k == 0)))
    return out


def test_px4_personality_takes_a_502_item_mission_from_our_client(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    plan = _plan(502, s.vehicle(0).home_geo)  # main refused it: MIS_MAX_ITEMS was 500
    with MissionClient(f"udpin:127.0.0.1:{s.ports(0)['api_remote']}") as c:
        c.wait_vehicle(1, timeout_s=10)
        c.upload(plan, verify=True)
    assert items_match(s.call(lambda: s.vehicle(0).inbox.missions.plan(0)), plan)
    assert s.call(lambda: s.vehicle(0).inbox.missions.max_items(0)) == 65534


def _next(s, conn, kinds, max_ticks: int = 500):
    """Step the (not started) swarm in this thread until the client has a message of ``kinds``: one
    thread, so neither side waits on the other for the GIL or a socket timeout."""
    for _ in range(max_ticks):
        s.step()
        m = conn.recv_match(type=kinds, blocking=False)
        if m is not None:
            return m
    return None


def test_px4_personality_takes_and_returns_a_5000_item_mission(swarms):
    s = swarms(1)  # stepped by this test: one item per tick, no telemetry, so the client reads only the
    for name in list(s.stream_clock.names):  # transfer (a raw pymavlink ground station: our client's
        for link in (0, 1):  # 2 ms per item would dominate the test)
            s.stream_clock.set_interval(0, link, name, 0.0, 0.0)
    plan = _plan(5000, s.vehicle(0).home_geo)
    conn = connect(s)
    try:
        conn.mav.mission_count_send(1, 1, len(plan), 0)
        ack = None
        for _ in range(len(plan) + 10):  # bounded: one request per item, then the ACK
            m = _next(s, conn, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"])
            assert m is not None, "the vehicle went silent during the upload"
            if m.get_type() == "MISSION_ACK":
                ack = m
                break
            it = plan[m.seq]
            conn.mav.mission_item_int_send(1, 1, m.seq, it.frame, it.command, int(m.seq == 0), it.autocontinue,
                                           it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, 0)
        assert ack is not None and ack.type == 0
        conn.mav.mission_request_list_send(1, 1, 0)
        count = _next(s, conn, "MISSION_COUNT")
        assert count is not None and count.count == 5000
        back = []
        for seq in range(count.count):
            conn.mav.mission_request_int_send(1, 1, seq, 0)
            m = _next(s, conn, "MISSION_ITEM_INT")
            assert m is not None and m.seq == seq
            back.append(m)
        conn.mav.mission_ack_send(1, 1, 0, 0)
    finally:
        conn.close()
    assert [(m.x, m.y, m.z) for m in back] == [(it.x, it.y, it.z) for it in plan]


def test_small_storage_is_a_fault_set_by_parameter(swarms):
    s = swarms(1, speedup=NET_SPEEDUP, params={"MIS_MAX_ITEMS": 100}).start()
    plan = _plan(101, s.vehicle(0).home_geo)
    with MissionClient(f"udpin:127.0.0.1:{s.ports(0)['api_remote']}") as c:
        c.wait_vehicle(1, timeout_s=10)
        with pytest.raises(MissionNoSpaceError):
            c.upload(plan)
        s.call(lambda: s.vehicle(0).params.set("MIS_MAX_ITEMS", 200))  # read live, as after a PARAM_SET
        c.upload(plan, verify=True)
