"""The high-rate streams (ATTITUDE 15 Hz, GLOBAL_POSITION_INT 5 Hz, VFR_HUD 4 Hz), built for many
vehicles at once: fields as numpy columns, packed straight into MAVLink payloads.

Each builder takes the swarm and the rows due and returns the pymavlink message class and one payload
(bytes, trailing zeros trimmed as MAVLink 2 does) per row, or None for a row that sends nothing (no GPS
fix). The fields are exactly those of the one-vehicle builders in :mod:`sim.telemetry` (the tests
compare the bytes), which remain the reference and serve REQUEST_MESSAGE.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

if TYPE_CHECKING:
    from sim.swarm import Swarm

__all__ = ["FAST_BUILDERS", "pack_rows"]


def pack_rows(cls, columns: dict[str, list]) -> list[bytes]:
    """Payloads of ``cls`` from per-field lists (wire order is taken from the class)."""
    pack = cls.unpacker.pack
    cols = [columns[f] for f in cls.ordered_fieldnames]
    return [pack(*row).rstrip(b"\0") or b"\0" for row in zip(*cols, strict=True)]


def _rint(a: np.ndarray) -> list[int]:
    return np.rint(a).astype(np.int64).tolist()


def _time_ms(s: Swarm, n: int) -> list[int]:
    return [int(s.t * 1000) & 0xFFFFFFFF] * n


def _heading_cdeg(h: np.ndarray) -> list[int]:
    return (np.rint(np.degrees(h) * 100).astype(np.int64) % 36000).tolist()


def _attitude(s: Swarm, idx: np.ndarray):
    yaw = (s.kin.heading[idx] + np.pi) % (2 * np.pi) - np.pi
    n = len(idx)
    zeros = [0.0] * n
    cols = {"time_boot_ms": _time_ms(s, n), "roll": zeros, "pitch": zeros, "yaw": yaw.tolist(),
            "rollspeed": zeros, "pitchspeed": zeros, "yawspeed": zeros}
    return mavlink.MAVLink_attitude_message, pack_rows(mavlink.MAVLink_attitude_message, cols)


def _global_position_int(s: Swarm, idx: np.ndarray):
    s.geodetic(0)  # refresh the per-tick conversion
    geo = s._geo[idx]
    vel = s.kin.vel[idx]
    home_z = np.array([s.vehicles[i].home_enu[2] for i in idx.tolist()])
    cls = mavlink.MAVLink_global_position_int_message
    cols = {"time_boot_ms": _time_ms(s, len(idx)), "lat": _rint(geo[:, 0] * 1e7), "lon": _rint(geo[:, 1] * 1e7),
            "alt": _rint(geo[:, 2] * 1000), "relative_alt": _rint((s.kin.pos[idx, 2] - home_z) * 1000),
            "vx": _rint(vel[:, 1] * 100), "vy": _rint(vel[:, 0] * 100), "vz": _rint(-vel[:, 2] * 100),
            "hdg": _heading_cdeg(s.kin.heading[idx])}
    payloads = pack_rows(cls, cols)
    return cls, [None if s.vehicles[i].faults.gps_loss else p for i, p in zip(idx.tolist(), payloads, strict=True)]


def _vfr_hud(s: Swarm, idx: np.ndarray):
    s.geodetic(0)
    vel = s.kin.vel[idx]
    air = vel - s.kin.wind
    throttle = np.where(s.airborne[idx] & s.kin.active[idx], 50, 0)
    cls = mavlink.MAVLink_vfr_hud_message
    cols = {"airspeed": np.hypot(air[:, 0], air[:, 1]).tolist(), "groundspeed": np.hypot(vel[:, 0], vel[:, 1]).tolist(),
            "heading": (np.rint(np.degrees(s.kin.heading[idx])).astype(np.int64) % 360).tolist(),
            "throttle": throttle.tolist(), "alt": s._geo[idx, 2].tolist(), "climb": vel[:, 2].tolist()}
    return cls, pack_rows(cls, cols)


FAST_BUILDERS = {"ATTITUDE": _attitude, "GLOBAL_POSITION_INT": _global_position_int, "VFR_HUD": _vfr_hud}
