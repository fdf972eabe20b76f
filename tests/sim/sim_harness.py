"""Helpers of the simulator tests: swarms on free ports, pymavlink clients, bounded waits.

Every swarm here binds ports from a random base that was free a moment ago (retried if someone took
it meanwhile), never PX4's defaults, because other test modules run at the same time on this machine.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink's mavutil is imported anywhere

import random  # noqa: E402
import time  # noqa: E402

from pymavlink import mavutil  # noqa: E402

from sim import Swarm, SwarmConfig  # noqa: E402
from sim.errors import SimConfigError
from sim.process import ports_free  # noqa: E402
from tests.waiting import wait_until  # noqa: E402

_rng = random.Random(os.getpid() ^ int(time.time() * 1000))

#: A started swarm serving real clients runs at 20x real time: fast, yet slow enough that a client's
#: socket buffer does not overflow on a loaded machine (at ``max`` one vehicle streams ~3000 msg/s).
NET_SPEEDUP = 20.0




def open_swarm(vehicles: int = 1, **options) -> Swarm:
    """A swarm on free ports: remotes at base..base+10, GCS links from base+20, API links after them."""
    for _ in range(50):
        base = _rng.randrange(21000, 59000 - 2 * vehicles, 10)
        ports = list(range(base, base + 20 + 2 * vehicles))
        if not ports_free(ports):
            continue
        cfg = SwarmConfig(vehicles=vehicles, gcs_remote_port=base, api_remote_base=base + 1,
                          gcs_port_base=base + 20, api_port_base=base + 20 + vehicles,
                          **{"speedup": float("inf"), **options})
        try:
            return Swarm(cfg)
        except SimConfigError:
            continue
    raise RuntimeError("no free UDP port range found")



def connect(swarm: Swarm, i: int = 0, link: str = "gcs", source_system: int = 255, source_component: int = 190):
    """A pymavlink ``udpout`` client of vehicle ``i``'s link; it announces itself with a HEARTBEAT."""
    port = swarm.ports(i)[link]
    conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=source_system,
                                      source_component=source_component)
    conn.mav.heartbeat_send(6, 8, 0, 0, 0)
    return conn


def recv(conn, kind, timeout_s: float = 5.0, where=None):
    """The next message of type(s) ``kind`` satisfying ``where`` within ``timeout_s`` wall seconds."""
    def next_match():
        m = conn.recv_match(type=kind, blocking=True, timeout=0.1)
        return m if m is not None and (where is None or where(m)) else None

    return wait_until(next_match, timeout_s, interval_s=0)


def command(conn, cmd: int, *params, target: int = 1, timeout_s: float = 5.0):
    """Send COMMAND_LONG and return its COMMAND_ACK (or None)."""
    p = (list(params) + [0.0] * 7)[:7]
    conn.mav.command_long_send(target, 1, cmd, 0, *p)
    return recv(conn, "COMMAND_ACK", timeout_s, where=lambda m: m.command == cmd)


def heartbeat(conn, timeout_s: float = 5.0, sysid: int | None = None):
    return recv(conn, "HEARTBEAT", timeout_s, where=lambda m: sysid is None or m.get_srcSystem() == sysid)


def run_until(swarm: Swarm, predicate, max_sim_s: float, step_s: float = 0.1) -> bool:
    """Step a swarm that is not started until ``predicate()`` or ``max_sim_s`` simulated seconds."""
    end = swarm.t + max_sim_s
    while swarm.t < end:
        if predicate():
            return True
        swarm.run_for(step_s)
    return bool(predicate())


def mission(home, rows, frame: int = 6):
    """MissionItems from ``(command, east_m, north_m, alt_m, params)`` rows relative to ``home``."""
    from missions.items import MissionItem
    from planner.geo import Origin, enu_to_geodetic

    o = Origin(*home)
    out = []
    for k, (cmd, e, n, alt, params) in enumerate(rows):
        if e is None:
            out.append(MissionItem(k, 2, cmd, *(list(params) + [0.0] * 4)[:4], current=int(k == 0)))
            continue
        lat, lon, _ = enu_to_geodetic(e, n, 0.0, o)
        out.append(MissionItem.at(k, cmd, float(lat), float(lon), alt, frame=frame, params=params,
                                  current=int(k == 0)))
    return out


def start_mission(swarm: Swarm, i: int = 0) -> None:
    from sim.wire import modes

    v = swarm.vehicle(i)
    assert v.arm() is None
    v.set_mode(modes.AUTO_MISSION)


def upload(conn, items, mission_type=0, target=1, timeout_s=10.0):
    """Upload MISSION_ITEM_INT ``items`` the way a ground station does; returns the final MISSION_ACK."""
    conn.mav.mission_count_send(target, 1, len(items), mission_type)
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        m = recv(conn, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 2.0)
        if m is None:
            return None
        if m.get_type() == "MISSION_ACK":
            return m
        it = items[m.seq]
        conn.mav.mission_item_int_send(target, 1, m.seq, it.frame, it.command, int(m.seq == 0), it.autocontinue,
                                       it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, mission_type)
    return None


def download(conn, mission_type=0, target=1, legacy=False):
    """Download with MISSION_REQUEST_INT (or legacy MISSION_REQUEST); returns the items or None."""
    conn.mav.mission_request_list_send(target, 1, mission_type)
    count = recv(conn, "MISSION_COUNT", 5.0, where=lambda m: m.mission_type == mission_type)
    if count is None:
        return None
    out = []
    for seq in range(count.count):
        kind = "MISSION_ITEM" if legacy else "MISSION_ITEM_INT"
        if legacy:
            conn.mav.mission_request_send(target, 1, seq, mission_type)
        else:
            conn.mav.mission_request_int_send(target, 1, seq, mission_type)
        m = recv(conn, kind, 5.0, where=lambda m, s=seq: m.seq == s)
        if m is None:
            return None
        out.append(m)
    conn.mav.mission_ack_send(target, 1, 0, mission_type)
    return out
