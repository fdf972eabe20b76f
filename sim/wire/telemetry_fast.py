"""The high-rate streams (ATTITUDE 15 Hz, GLOBAL_POSITION_INT 5 Hz, VFR_HUD 4 Hz), built for many
vehicles at once: fields as numpy columns, packed straight into MAVLink payloads.

Each builder takes a :class:`StreamFrame` (the swarm's arrays at this tick, one row per vehicle) and
the rows due, and returns the pymavlink message class and one payload (bytes, trailing zeros trimmed
as MAVLink 2 does) per row, or None for a row that sends nothing (no GPS fix). The fields are exactly
those of the one-vehicle builders in :mod:`sim.vehicle.telemetry` (the tests compare the bytes), which remain
the reference and serve REQUEST_MESSAGE.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

__all__ = ["FAST_BUILDERS", "StreamFrame", "pack_rows"]


@dataclass(frozen=True)
class StreamFrame:
    """The arrays the fast builders read, one row per vehicle: ``t_s`` simulated seconds; ``pos``,
    ``vel`` ENU metres and m/s; ``heading`` NED radians; ``wind`` (3,) m/s ENU; ``geo()`` lat, lon (deg),
    alt (m AMSL), converted on first use (ATTITUDE needs none); ``home_z`` the home's ENU height (m);
    ``gps_lost``, ``airborne``, ``active`` flags."""

    t_s: float
    pos: np.ndarray
    vel: np.ndarray
    heading: np.ndarray
    wind: np.ndarray
    geo: Callable[[], np.ndarray]
    home_z: np.ndarray
    gps_lost: np.ndarray
    airborne: np.ndarray
    active: np.ndarray


def pack_rows(cls, columns: dict[str, list]) -> list[bytes]:
    """Payloads of ``cls`` from per-field lists (wire order is taken from the class)."""
    pack = cls.unpacker.pack
    cols = [columns[f] for f in cls.ordered_fieldnames]
    return [pack(*row).rstrip(b"\0") or b"\0" for row in zip(*cols, strict=True)]


def _rint(a: np.ndarray) -> list[int]:
    return np.rint(a).astype(np.int64).tolist()


def _time_ms(f: StreamFrame, n: int) -> list[int]:
    return [int(f.t_s * 1000) & 0xFFFFFFFF] * n


def _heading_cdeg(h: np.ndarray) -> list[int]:
    return (np.rint(np.degrees(h) * 100).astype(np.int64) % 36000).tolist()


def _attitude(f: StreamFrame, idx: np.ndarray):
    yaw = (f.heading[idx] + np.pi) % (2 * np.pi) - np.pi
    n = len(idx)
    zeros = [0.0] * n
    cols = {"time_boot_ms": _time_ms(f, n), "roll": zeros, "pitch": zeros, "yaw": yaw.tolist(),
            "rollspeed": zeros, "pitchspeed": zeros, "yawspeed": zeros}
    return mavlink.MAVLink_attitude_message, pack_rows(mavlink.MAVLink_attitude_message, cols)


def _global_position_int(f: StreamFrame, idx: np.ndarray):
    geo = f.geo()[idx]
    vel = f.vel[idx]
    cls = mavlink.MAVLink_global_position_int_message
    cols = {"time_boot_ms": _time_ms(f, len(idx)), "lat": _rint(geo[:, 0] * 1e7), "lon": _rint(geo[:, 1] * 1e7),
            "alt": _rint(geo[:, 2] * 1000), "relative_alt": _rint((f.pos[idx, 2] - f.home_z[idx]) * 1000),
            "vx": _rint(vel[:, 1] * 100), "vy": _rint(vel[:, 0] * 100), "vz": _rint(-vel[:, 2] * 100),
            "hdg": _heading_cdeg(f.heading[idx])}
    payloads = pack_rows(cls, cols)
    lost = f.gps_lost[idx].tolist()
    return cls, [None if gone else p for gone, p in zip(lost, payloads, strict=True)]


def _vfr_hud(f: StreamFrame, idx: np.ndarray):
    vel = f.vel[idx]
    air = vel - f.wind
    throttle = np.where(f.airborne[idx] & f.active[idx], 50, 0)
    cls = mavlink.MAVLink_vfr_hud_message
    cols = {"airspeed": np.hypot(air[:, 0], air[:, 1]).tolist(), "groundspeed": np.hypot(vel[:, 0], vel[:, 1]).tolist(),
            "heading": (np.rint(np.degrees(f.heading[idx])).astype(np.int64) % 360).tolist(),
            "throttle": throttle.tolist(), "alt": f.geo()[idx, 2].tolist(), "climb": vel[:, 2].tolist()}
    return cls, pack_rows(cls, cols)


FAST_BUILDERS = {"ATTITUDE": _attitude, "GLOBAL_POSITION_INT": _global_position_int, "VFR_HUD": _vfr_hud}
