"""ArduPilot SITL's TCP server (SERIAL0 on 5760 + 10 i): a pymavlink ``tcp:`` ground station gets the
vehicle's streams, commands and missions; frames split across reads are reassembled."""

from __future__ import annotations

import socket

from pymavlink import mavutil
from sim_harness import NET_SPEEDUP, command, download, recv, upload

from missions.items import MissionItem
from sim.vehicle.ardupilot import BOOT_S
from sim.wire.tcp_link import split_frames


def _free_tcp_base(n: int) -> int:
    for base in range(35760, 45760, 100):
        socks = []
        try:
            for i in range(n):
                s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                socks.append(s)
                s.bind(("127.0.0.1", base + 10 * i))
            return base
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
    raise RuntimeError("no free TCP ports")


def test_split_frames_keeps_a_cut_frame_for_the_next_read():
    mav = mavutil.mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    hb = mav.heartbeat_encode(6, 8, 0, 0, 0).pack(mav)
    whole, rest = split_frames(b"junk" + hb + hb[:5])
    assert whole == b"junk" + hb and rest == hb[:5]
    assert split_frames(rest + hb[5:]) == (hb, b"")


def test_a_tcp_ground_station_flies_the_arducopter_personality(swarms):
    base = _free_tcp_base(2)
    s = swarms(2, autopilot="ardupilot", speedup=NET_SPEEDUP, tcp_port_base=base)
    assert s.ports(1)["tcp"] == base + 10
    s.start()
    assert s.wait_for(lambda: s.t > BOOT_S, timeout_s=5)
    conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{base + 10}", source_system=255, source_component=190)
    try:
        hb = recv(conn, "HEARTBEAT", 5)
        assert hb is not None and (hb.get_srcSystem(), hb.autopilot) == (2, 3)
        lat, lon, alt = s.vehicle(1).home_geo
        plan = [MissionItem.at(0, 16, lat, lon, 0.0, current=1), MissionItem.at(1, 22, lat, lon, 5.0)]
        assert upload(conn, plan, target=2).type == 0
        assert len(download(conn, target=2)) == 2
        assert command(conn, 176, 1, 4, target=2).result == 0
        assert command(conn, 400, 1, target=2).result == 0
    finally:
        conn.close()
    assert s.call(lambda: s.vehicle(1).armed) and not s.call(lambda: s.vehicle(0).armed)
