"""PX4 SITL's wire behaviour: identity, ports, heartbeat, replies to the sender, robustness."""

from __future__ import annotations

import os
import random
import socket

from pymavlink import mavutil
from sim_harness import NET_SPEEDUP, command, connect, heartbeat, recv

from sim import SwarmConfig
from sim.wire.modes import AUTO_LOITER, custom_mode
from tests.waiting import wait_until


def test_px4_sitl_port_layout_and_api_remote_clamp():
    cfg = SwarmConfig(vehicles=12)
    assert [cfg.gcs_port(i) for i in (0, 1, 11)] == [18570, 18571, 18581]
    assert [cfg.api_port(i) for i in (0, 1, 11)] == [14580, 14581, 14591]
    assert [cfg.api_remote_port(i) for i in (0, 9, 10, 11)] == [14540, 14549, 14549, 14549]
    assert cfg.gcs_remote_port == 14550


def test_streams_to_fixed_remote_from_boot_with_px4_identity(swarms):
    s = swarms(2)
    ports = [s.ports(i) for i in range(2)]
    listener = mavutil.mavlink_connection(f"udpin:127.0.0.1:{ports[0]['gcs_remote']}")
    s.start()
    seen = {}

    def both() -> bool:
        m = recv(listener, "HEARTBEAT", 1.0)
        if m is not None:
            seen[m.get_srcSystem()] = m
        return len(seen) >= 2

    wait_until(both, 5.0, interval_s=0)
    listener.close()
    assert sorted(seen) == [1, 2]
    for hb in seen.values():
        assert hb.get_srcComponent() == 1
        assert (hb.type, hb.autopilot, hb.mavlink_version) == (2, 12, 3)
        assert hb.custom_mode == custom_mode(AUTO_LOITER) == 50593792
        assert hb.base_mode & 1 and not hb.base_mode & 128
        assert hb.system_status == 3


def test_api_link_streams_to_its_own_remote(swarms):
    s = swarms(2)
    remote = s.ports(1)["api_remote"]
    assert remote == s.config.api_remote_base + 1
    listener = mavutil.mavlink_connection(f"udpin:127.0.0.1:{remote}")
    s.start()
    hb = recv(listener, "HEARTBEAT", 5.0)
    listener.close()
    assert hb is not None and hb.get_srcSystem() == 2


def test_replies_go_to_the_sender_addressed_to_its_ids(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s, 0, source_system=245, source_component=190)
    assert heartbeat(conn) is not None  # a udpout client gets streams once it has written
    ack = command(conn, 12345)  # unknown command: UNSUPPORTED, never silence
    assert ack is not None and ack.result == 3
    assert (ack.target_system, ack.target_component) == (245, 190)
    conn.mav.ping_send(123456, 7, 0, 0)
    ping = recv(conn, "PING", where=lambda m: m.seq == 7)
    assert ping is not None and (ping.target_system, ping.target_component) == (245, 190)
    conn.mav.timesync_send(0, 42)
    ts = recv(conn, "TIMESYNC", where=lambda m: m.ts1 == 42)
    assert ts is not None and ts.tc1 > 0
    conn.close()


def test_commands_for_another_system_are_ignored(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s, 0)
    assert command(conn, 400, 1, target=7, timeout_s=1.0) is None
    assert not s.state(0)["armed"]
    conn.close()


def test_autopilot_version_home_and_request_message(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s, 0)
    assert command(conn, 512, 148).result == 0
    av = recv(conn, "AUTOPILOT_VERSION")
    assert av is not None and av.capabilities & 4 and av.capabilities & 8192  # MISSION_INT, MAVLINK2
    assert command(conn, 410).result == 0
    home = recv(conn, "HOME_POSITION")
    lat, lon, alt = s.config.home
    assert abs(home.latitude - round(lat * 1e7)) <= 1 and abs(home.longitude - round(lon * 1e7)) <= 1
    assert home.altitude == round(alt * 1000)
    assert command(conn, 512, 9999).result == 3
    conn.close()


def test_garbage_and_truncated_frames_on_every_port_never_crash_it(swarms):
    s = swarms(2, speedup=NET_SPEEDUP).start()
    rng = random.Random(5)
    good = connect(s, 0).mav.heartbeat_encode(6, 8, 0, 0, 0).pack(mavutil.mavlink.MAVLink(None, 255, 190))
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    ports = [p for i in range(2) for k, p in s.ports(i).items() if k in ("gcs", "api")]
    for port in ports:
        for _ in range(60):
            kind = rng.randrange(4)
            if kind == 0:
                data = os.urandom(rng.randrange(1, 300))
            elif kind == 1:
                data = good[: rng.randrange(1, len(good))]
            elif kind == 2:
                data = b"\xfd" + os.urandom(rng.randrange(0, 280))
            else:
                data = bytearray(good)
                data[rng.randrange(len(data))] ^= 0xFF
                data = bytes(data) + good[:5]
            sock.sendto(data, ("127.0.0.1", port))
    sock.close()
    for i in range(2):
        conn = connect(s, i)
        ack = command(conn, 12345, target=i + 1)
        assert ack is not None and ack.result == 3
        conn.close()
    assert s.call(lambda: s.loop.running)
