"""Fuzz: valid MAVLink messages with random field values (NaN, infinities, extremes of every wire
type) sent over loopback to a running simulator; every vehicle must still answer, and no vehicle may
have failed inside (the simulator logs "simulator error" for that). Bounded: a fixed seed, a fixed
count, short waits."""

from __future__ import annotations

import math
import random
import socket
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink
from sim_harness import NET_SPEEDUP, command, connect, recv

from sim.vehicle.ardupilot import PARAMETERS
from sim.wire import DEFAULTS
from tests.waiting import wait_until

_PARAM_IDS = sorted(set(DEFAULTS) | set(PARAMETERS))

_INTS = {"uint8_t": (0, 255), "int8_t": (-128, 127), "uint16_t": (0, 65535), "int16_t": (-32768, 32767),
         "uint32_t": (0, 2**32 - 1), "int32_t": (-2**31, 2**31 - 1), "uint64_t": (0, 2**64 - 1),
         "int64_t": (-2**63, 2**63 - 1)}
_FLOATS = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1.0, -1.0, 3.4e38, -3.4e38, 1e-45, 21196.0, 2.5]
_COMMANDS = [400, 176, 300, 22, 21, 20, 511, 512, 520, 410, 224, 178, 211, 179, 207, 192, 185, 17, 193, 16]
_KINDS = ["COMMAND_LONG", "COMMAND_INT", "PARAM_SET", "PARAM_REQUEST_READ", "MISSION_COUNT", "MISSION_ITEM_INT",
          "MISSION_ITEM", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_REQUEST_LIST", "MISSION_ACK",
          "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT", "SET_POSITION_TARGET_LOCAL_NED",
          "SET_POSITION_TARGET_GLOBAL_INT", "PING", "TIMESYNC", "HEARTBEAT"]
_WEIGHTS = [8, 4, 4, 1, 2, 6, 2, 1, 1, 1, 1, 1, 1, 2, 2, 1, 1, 1]
COUNT_PER_VEHICLE = 1200


def _value(rng: random.Random, name: str, ftype: str, sysid: int):
    if name == "target_system":
        return rng.choice([0, sysid, sysid, rng.randrange(256)])
    if name == "target_component":
        return rng.choice([0, 1, 1, rng.randrange(256)])
    if name == "command":
        return rng.choice(_COMMANDS) if rng.random() < 0.9 else rng.randrange(65536)
    if name == "mission_type":
        return rng.choice([0, 0, 1, 2, 255])
    if name == "param_id":
        return rng.choice(_PARAM_IDS).encode()
    if name in ("seq", "count") and rng.random() < 0.8:
        return rng.randrange(4)
    if ftype in ("float", "double"):
        return rng.choice(_FLOATS) if rng.random() < 0.6 else rng.uniform(-1e7, 1e7)
    lo, hi = _INTS[ftype]
    return rng.choice([lo, hi, 0, 1, rng.randint(lo, hi)])


def _message(rng: random.Random, kind: str, sysid: int):
    cls = getattr(mavlink, f"MAVLink_{kind.lower()}_message")
    values = []
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        length = cls.array_lengths[cls.ordered_fieldnames.index(name)]
        if length and ftype != "char":
            values.append([_value(rng, name, ftype, sysid) for _ in range(length)])
        elif ftype == "char":
            values.append(_value(rng, name, ftype, sysid) if name == "param_id"
                          else bytes(rng.randrange(32, 127) for _ in range(rng.randrange(length + 1))))
        else:
            values.append(_value(rng, name, ftype, sysid))
    return cls(*values)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_random_valid_messages_never_stop_a_vehicle(swarms, autopilot):
    s = swarms(2, speedup=NET_SPEEDUP, autopilot=autopilot)
    s.start()
    rng = random.Random(16)
    encoder = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    sent = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        for k in range(COUNT_PER_VEHICLE * 2):
            i = k % 2
            msg = _message(rng, rng.choices(_KINDS, _WEIGHTS)[0], i + 1)
            try:
                data = msg.pack(encoder)
            except Exception:  # noqa: BLE001 - a value the wire type cannot carry is not a valid message
                continue
            sock.sendto(data, ("127.0.0.1", s.ports(i)["gcs"]))
            sent += 1
            if k % 40 == 39:
                time.sleep(0.02)  # let the loop read: the point is that it handles them, not that UDP drops
    assert sent > COUNT_PER_VEHICLE
    t_sent = s.time_s()  # the loop reads its sockets every step: some steps on, it has read them all
    assert wait_until(lambda: s.time_s() >= t_sent + 10.0, 30.0), "the simulator's clock stopped"
    assert s.error is None
    for i in range(2):
        conn = connect(s, i)
        try:
            ack = command(conn, 512, 148, target=i + 1)
            assert ack is not None and ack.result == 0, f"vehicle {i + 1} does not answer"
            assert recv(conn, "AUTOPILOT_VERSION", 3.0) is not None
            conn.mav.param_request_read_send(i + 1, 1, b"", 0)  # the first parameter, whatever its name
            assert recv(conn, "PARAM_VALUE", 3.0) is not None
        finally:
            conn.close()
    failures = [line for line in s.event_log() if "simulator error" in line]
    assert not failures, failures[:5]
