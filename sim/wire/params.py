"""The vehicle's parameter server: PX4 names, PX4 defaults, PARAM_VALUE encoding.

Values travel as PX4 sends them: REAL32 as floats, INT32 **byte-wise** (the int's four bytes in the
float field, AUTOPILOT_VERSION advertises ``PARAM_ENCODE_BYTEWISE``), which is what MAVSDK expects
from a PX4 autopilot. A PARAM_SET of an INT32 parameter is decoded byte-wise too; a value that only
makes sense as a C-cast float (a small whole number, as older tools send) is taken as such.
Units are PX4's: metres, m/s, m/s^2, deg/s, seconds, fractions of the battery (0..1). The ``SIM_*``
parameters belong to this simulator, not to PX4.

Choices: ``COM_LOW_BAT_ACT`` defaults to 3 (return at the critical level, land at the emergency level)
rather than PX4's 0 (warn only) because a delivery drone that only warns is lost; ``GF_ACTION`` to 2
(hold). ``COM_ARM_ODID`` defaults to 2 (refuse to arm with the Remote ID unhealthy) rather than PX4's
0, because the rules a delivery operation flies under require Remote ID; the simulated module is
healthy, so nothing changes until the fault ``remote_id_failure`` (:mod:`sim.vehicle.remote_id`).
``SIM_ODID_EN`` (1: the module is fitted, ArduPilot's ``DID_ENABLE``, whose default 0 would send nothing)
and ``SIM_ODID_OPT`` (ArduPilot's ``DID_OPTIONS``, default 0 as ArduPilot's: its check also wants the
ground's OPEN_DRONE_ID_SYSTEM, which MAVSDK, pymavlink and ``skyrelay mission`` do not send, so bit 0
on by default would refuse every ground station but the dispatcher). The battery model's constants
(capacity, hover power, energy per level-metre of the planner's cost) are parameters so that a test
can shorten a flight's endurance without code.

Mission storage: ``MIS_MAX_ITEMS`` (this simulator's, read live) defaults to what PX4 SITL on POSIX
holds (``NUM_MISSIONS_SUPPORTED`` = UINT16_MAX - 1 items per plan type, storage allocated as needed);
a smaller value is the fault "vehicle with little storage" (a MISSION_COUNT above it gets
MAV_MISSION_NO_SPACE), set at start (``skyrelay sim --param MIS_MAX_ITEMS=500``) or by PARAM_SET.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterator

from pymavlink.dialects.v20 import common as mavlink

from planner.kinematics import DEFAULT_KINEMATICS, PX4_PARAM_NAMES

__all__ = ["ParameterTable", "DEFAULTS", "RANGES", "REAL32", "INT32", "encode_value", "decode_value"]

REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT32 = mavlink.MAV_PARAM_TYPE_INT32

#: name -> (default, MAV_PARAM_TYPE)
DEFAULTS: dict[str, tuple[float, int]] = {
    "MAV_SYS_ID": (1, INT32),
    "MAV_TYPE": (2, INT32),
    "MIS_TAKEOFF_ALT": (2.5, REAL32),   # m above home for NAV_TAKEOFF without altitude / action.takeoff
    "MIS_MAX_ITEMS": (65534, INT32),    # mission storage per plan type: PX4 SITL's UINT16_MAX - 1; lower = a fault
    "MIS_DIST_1WP": (900.0, REAL32),    # m: a first waypoint this far from the vehicle makes a mission invalid
    "NAV_ACC_RAD": (2.0, REAL32),       # m, default waypoint acceptance radius (horizontal)
    "NAV_MC_ALT_RAD": (0.8, REAL32),    # m, waypoint acceptance in altitude (multicopter)
    "MPC_XY_CRUISE": (5.0, REAL32),     # m/s, horizontal speed in AUTO modes
    "MPC_XY_VEL_MAX": (12.0, REAL32),   # m/s, hard horizontal limit (DO_CHANGE_SPEED is clipped to it)
    "MPC_ACC_HOR": (3.0, REAL32),       # m/s^2
    "MPC_ACC_UP_MAX": (4.0, REAL32),    # m/s^2, vertical acceleration limit (both ways)
    "MPC_Z_VEL_MAX_UP": (3.0, REAL32),  # m/s climb
    "MPC_Z_VEL_MAX_DN": (1.5, REAL32),  # m/s descent
    "MPC_LAND_SPEED": (0.7, REAL32),    # m/s descent in the last MPC_LAND_ALT1 metres
    "MPC_LAND_ALT1": (10.0, REAL32),    # m
    "MPC_YAWRAUTO_MAX": (45.0, REAL32),  # deg/s
    "RTL_RETURN_ALT": (60.0, REAL32),   # m above home: RTL climbs to this first
    "COM_DISARM_LAND": (2.0, REAL32),   # s on the ground after landing before auto-disarm
    "COM_LOW_BAT_ACT": (3, INT32),      # 0 warn, 2 land, 3 RTL at critical then land at emergency
    "BAT_LOW_THR": (0.15, REAL32),      # fraction: warning
    "BAT_CRIT_THR": (0.07, REAL32),     # fraction: failsafe
    "BAT_EMERGEN_THR": (0.05, REAL32),  # fraction: land now
    "BAT_N_CELLS": (4, INT32),
    "BAT1_CAPACITY": (5000.0, REAL32),  # mAh at 3.7 V per cell
    "GF_ACTION": (2, INT32),            # 0 none, 1 warn, 2 hold, 3 RTL, 5 land
    "COM_ARM_ODID": (2, INT32),         # Remote ID arming check: 0 off, 1 warn, 2 refuse (PX4's default 0)
    "SIM_ODID_EN": (1, INT32),          # a Remote ID module is fitted and OPEN_DRONE_ID is sent (ArduPilot DID_ENABLE)
    "SIM_ODID_OPT": (0, INT32),         # ArduPilot DID_OPTIONS: bit 0 enforces its Remote ID pre-arm check
    "SIM_HOVER_W": (150.0, REAL32),     # W drawn while airborne, whatever the motion
    "SIM_J_PER_M": (6.0, REAL32),       # J per level-metre of the planner's EnergyCost
    "SIM_CHARGE_W": (500.0, REAL32),    # W into the battery while landed disarmed on a station
    "SIM_GRAB_RAD": (5.0, REAL32),      # m, how near a parcel must be (horizontally) for a grab
    "SIM_GRAB_ALT": (3.0, REAL32),      # m above the ground at most, for a grab
}
# The kinematics and energy defaults are the one shared table's (planner.kinematics), which the fleet's
# timing model predicts flights with: the values above only say the type and the unit.
for _field, _name in PX4_PARAM_NAMES.items():
    DEFAULTS[_name] = (getattr(DEFAULT_KINEMATICS, _field), DEFAULTS[_name][1])


#: name -> (min, max): what a PARAM_SET (or a configuration override) may set. Wider than PX4's
#: recommended ranges where a test needs it (a tiny battery, a high cruise speed), but never a value
#: the simulation cannot fly with: a NaN, an infinity, a negative speed or a 2^31 altitude.
RANGES: dict[str, tuple[float, float]] = {
    "MAV_SYS_ID": (1, 254), "MAV_TYPE": (0, 50), "MIS_TAKEOFF_ALT": (0.0, 10_000.0),
    "MIS_MAX_ITEMS": (0, 65_535), "MIS_DIST_1WP": (-1.0, 10_000.0), "NAV_ACC_RAD": (0.05, 1000.0),
    "NAV_MC_ALT_RAD": (0.05, 1000.0),
    "MPC_XY_CRUISE": (0.1, 50.0), "MPC_XY_VEL_MAX": (0.1, 50.0), "MPC_ACC_HOR": (0.1, 50.0),
    "MPC_ACC_UP_MAX": (0.1, 50.0), "MPC_Z_VEL_MAX_UP": (0.1, 50.0), "MPC_Z_VEL_MAX_DN": (0.1, 50.0),
    "MPC_LAND_SPEED": (0.1, 50.0), "MPC_LAND_ALT1": (0.0, 1000.0), "MPC_YAWRAUTO_MAX": (1.0, 3600.0),
    "RTL_RETURN_ALT": (0.0, 10_000.0), "COM_DISARM_LAND": (-1.0, 3600.0), "COM_LOW_BAT_ACT": (0, 3),
    "BAT_LOW_THR": (0.0, 1.0), "BAT_CRIT_THR": (0.0, 1.0), "BAT_EMERGEN_THR": (0.0, 1.0),
    "BAT_N_CELLS": (1, 16), "BAT1_CAPACITY": (1.0, 1e6), "GF_ACTION": (0, 5),
    "COM_ARM_ODID": (0, 2), "SIM_ODID_EN": (0, 1), "SIM_ODID_OPT": (0, 7),
    "SIM_HOVER_W": (0.0, 1e5), "SIM_J_PER_M": (0.0, 1e5), "SIM_CHARGE_W": (0.0, 1e7),
    "SIM_GRAB_RAD": (0.0, 1000.0), "SIM_GRAB_ALT": (0.0, 1000.0),
}


class ParameterTable:
    """Ordered PX4-style parameters of one vehicle (name up to 16 characters, float value)."""

    def __init__(self, overrides: dict[str, float] | None = None) -> None:
        self._values: dict[str, float] = {k: float(v) for k, (v, _t) in DEFAULTS.items()}
        self._types: dict[str, int] = {k: t for k, (_v, t) in DEFAULTS.items()}
        for k, v in (overrides or {}).items():
            self.set(k, v)

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __contains__(self, name: str) -> bool:
        return name in self._values

    def __len__(self) -> int:
        return len(self._values)

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def get(self, name: str, default: float | None = None) -> float | None:
        return self._values.get(name, default)

    def set(self, name: str, value: float) -> float:
        """Set a known parameter; INT32 values are rounded. Unknown names raise KeyError; a value that
        is not finite or outside :data:`RANGES` raises ValueError and leaves the old value."""
        if name not in self._values:
            raise KeyError(name)
        v = float(value)
        lo, hi = RANGES.get(name, (-math.inf, math.inf))
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"{name} must be in [{lo:g}, {hi:g}], got {v!r}")
        if self._types[name] == INT32:
            v = float(round(v))
        self._values[name] = v
        return v

    def index(self, name: str) -> int:
        return list(self._values).index(name)

    def by_index(self, i: int) -> str | None:
        names = list(self._values)
        return names[i] if 0 <= i < len(names) else None

    def type_of(self, name: str) -> int:
        return self._types[name]


def encode_value(value: float, param_type: int) -> float:
    """The PARAM_VALUE float field of a parameter: INT32 byte-wise, REAL32 as is."""
    if param_type == INT32:
        return struct.unpack("<f", struct.pack("<i", int(value)))[0]
    return float(value)


def decode_value(field: float, param_type: int) -> float:
    """A PARAM_SET float field back to the value (see the module docstring for INT32)."""
    if param_type != INT32:
        return float(field)
    as_int = struct.unpack("<i", struct.pack("<f", field))[0]
    if math.isfinite(field) and field == int(field) and abs(field) < 1e6 and abs(as_int) >= 1 << 23:
        return float(field)  # a C-cast whole number
    return float(as_int)
