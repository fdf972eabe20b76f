"""The vehicle's mission server against a raw pymavlink client and pymavlink's ``mavwp`` loader."""

from __future__ import annotations

from pymavlink import mavwp
from pymavlink.dialects.v20 import common as mavlink
from sim_harness import NET_SPEEDUP, connect, download, recv, upload

from missions.autopilot import PX4

WPL = """QGC WPL 110
0\t1\t3\t22\t0\t0\t0\t0\t{lat0:.7f}\t{lon0:.7f}\t10.000000\t1
1\t0\t3\t16\t0\t2\t0\t0\t{lat1:.7f}\t{lon0:.7f}\t15.000000\t1
2\t0\t3\t16\t3\t0\t0\t0\t{lat2:.7f}\t{lon0:.7f}\t15.000000\t1
3\t0\t3\t21\t0\t0\t0\t0\t{lat2:.7f}\t{lon0:.7f}\t0.000000\t1
"""


def wpl_items(tmp_path, home):
    lat0, lon0, _ = home
    path = tmp_path / "mission.txt"
    path.write_text(WPL.format(lat0=lat0, lon0=lon0, lat1=lat0 + 1e-4, lat2=lat0 + 2e-4))
    loader = mavwp.MAVWPLoader(target_system=1, target_component=1)
    assert loader.load(str(path)) == 4
    return [mavlink.MAVLink_mission_item_int_message(1, 1, w.seq, w.frame, w.command, w.current, w.autocontinue,
                                                     w.param1, w.param2, w.param3, w.param4, round(w.x * 1e7),
                                                     round(w.y * 1e7), w.z, 0) for w in loader.wpoints]


def test_wpl_upload_download_round_trip_int_and_legacy(swarms, tmp_path):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s)
    items = wpl_items(tmp_path, s.config.home)
    ack = upload(conn, items)
    assert ack is not None and ack.type == 0 and ack.mission_type == 0
    assert (ack.target_system, ack.target_component) == (255, 190)
    back = download(conn)
    # PX4 reads the frame-3 items back in frame 6 (px4-v1.15.4-sitl-wire.md; missions.px4_storage)
    assert [(m.seq, m.frame, m.command, m.x, m.y, m.z, m.param1, m.param2) for m in back] == \
        [(m.seq, PX4.frames[m.frame], m.command, m.x, m.y, m.z, m.param1, m.param2) for m in items]
    legacy = download(conn, legacy=True)
    assert all(abs(round(a.x * 1e7) - b.x) <= 40 for a, b in zip(legacy, items, strict=True))  # float32 degrees
    current = recv(conn, "MISSION_CURRENT", 5.0)
    assert current.total == 4 and current.mission_state == 0  # PX4 v1.15 does not report a state
    conn.close()


def test_bad_items_get_their_mission_result_and_keep_the_old_plan(swarms, tmp_path):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s)
    good = wpl_items(tmp_path, s.config.home)
    assert upload(conn, good).type == 0

    def variant(**change):
        first = good[0]
        fields = {k: getattr(first, k) for k in first.get_fieldnames()}
        fields.update(change)
        return [mavlink.MAVLink_mission_item_int_message(**fields)] + good[1:]

    assert upload(conn, variant(frame=1)).type == 2  # LOCAL_NED: UNSUPPORTED_FRAME
    assert upload(conn, variant(command=183)).type == 3  # DO_SET_SERVO: UNSUPPORTED
    assert upload(conn, variant(x=95 * 10**7)).type == 10  # latitude 95: INVALID_PARAM5_X
    conn.mav.mission_count_send(1, 1, 65535, 0)  # MIS_MAX_ITEMS is 65534, as PX4 SITL
    assert recv(conn, "MISSION_ACK", 5.0).type == 4  # NO_SPACE
    back = download(conn)
    assert [m.command for m in back] == [22, 16, 16, 21]
    conn.close()


def test_fence_and_rally_plans_are_stored_apart_and_cleared(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s)
    lat0, lon0, _ = s.config.home
    d = 5e-4
    corners = [(lat0 - d, lon0 - d), (lat0 - d, lon0 + d), (lat0 + d, lon0 + d), (lat0 + d, lon0 - d)]
    fence = [mavlink.MAVLink_mission_item_int_message(1, 1, k, 5, 5001, 0, 1, 4, 0, 0, 0, round(a * 1e7),
                                                      round(b * 1e7), 0, 1) for k, (a, b) in enumerate(corners)]
    rally = [mavlink.MAVLink_mission_item_int_message(1, 1, 0, 6, 5100, 0, 1, 0, 0, 0, 0, round(lat0 * 1e7),
                                                      round((lon0 + d) * 1e7), 30, 2)]
    assert upload(conn, fence, mission_type=1).type == 0
    assert upload(conn, rally, mission_type=2).type == 0
    assert len(download(conn, 1)) == 4 and len(download(conn, 2)) == 1
    assert download(conn, 0) == []
    assert s.state(0)["fence_zones"] == 1
    conn.mav.mission_clear_all_send(1, 1, 1)
    assert recv(conn, "MISSION_ACK", 5.0, where=lambda m: m.mission_type == 1).type == 0
    assert download(conn, 1) == [] and len(download(conn, 2)) == 1
    assert s.state(0)["fence_zones"] == 0
    conn.close()


def test_a_transfer_for_another_system_is_ignored(swarms, tmp_path):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s)
    conn.mav.mission_count_send(2, 1, 3, 0)
    assert recv(conn, ["MISSION_REQUEST_INT", "MISSION_ACK"], 1.5) is None
    conn.mav.mission_request_list_send(2, 1, 0)
    assert recv(conn, "MISSION_COUNT", 1.0) is None
    conn.close()


def test_ten_vehicles_each_on_its_own_ports_none_sees_another_mission(swarms, tmp_path):
    s = swarms(10, speedup=NET_SPEEDUP).start()
    home = s.config.home
    conns = [connect(s, i) for i in range(10)]
    ports = {p for i in range(10) for k, p in s.ports(i).items() if k in ("gcs", "api")}
    assert len(ports) == 20
    base = wpl_items(tmp_path, home)
    for i, conn in enumerate(conns):
        items = base[: 1 + i % 4]
        assert upload(conn, [mavlink.MAVLink_mission_item_int_message(i + 1, 1, m.seq, m.frame, m.command, m.current,
                                                                      m.autocontinue, m.param1, m.param2, m.param3,
                                                                      m.param4, m.x, m.y, m.z + i, 0) for m in items],
                      target=i + 1).type == 0
    for i, conn in enumerate(conns):
        back = download(conn, target=i + 1)
        assert len(back) == 1 + i % 4
        assert all(abs(m.z - (base[m.seq].z + i)) < 1e-4 for m in back)
        assert {m.get_srcSystem() for m in back} == {i + 1}
        conn.close()
