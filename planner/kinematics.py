"""The one table of vehicle kinematics: how fast a multicopter flies, climbs, turns, lands and hovers.

:data:`DEFAULT_KINEMATICS` is the single source of the defaults: the simulator's parameter table
(``sim.wire.params.DEFAULTS``) takes its values for these parameters from here, and the fleet's timing model
(``fleet.timing``) predicts flights with the same numbers, or with a vehicle's own, read over MAVLink
and passed through :meth:`Kinematics.from_params` (PX4 parameter names; a name the vehicle did not
answer keeps its default).

Units: metres, seconds, m/s, m/s^2, deg/s, watts, joules per level-metre. The defaults are PX4's
multicopter defaults where the simulator follows PX4 (MPC_XY_CRUISE 5, MPC_ACC_HOR 3, MPC_Z_VEL_MAX_UP 3,
MPC_LAND_SPEED 0.7, NAV_ACC_RAD 2, ...), with two deliberate differences that the simulator has always
had: MPC_Z_VEL_MAX_DN 1.5 m/s (PX4 1.0) and MIS_TAKEOFF_ALT 2.5 m. The ``SIM_*`` energy constants are the
simulator's battery model (PX4 has no such parameters; a real vehicle does not answer them and the
defaults stay). ``gripper_hold_s`` is no autopilot parameter at all: it is the hover the fleet's
mission asks for at each grab and release (the waypoint's hold time, param1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace

__all__ = ["Kinematics", "PX4_PARAM_NAMES", "DEFAULT_KINEMATICS"]


@dataclass(frozen=True)
class Kinematics:
    """Limits and habits of one vehicle (see the module docstring for units and sources)."""

    cruise_mps: float = 5.0            # MPC_XY_CRUISE: horizontal speed in AUTO modes
    max_hor_mps: float = 12.0          # MPC_XY_VEL_MAX: DO_CHANGE_SPEED is clipped to it
    up_mps: float = 3.0                # MPC_Z_VEL_MAX_UP: climb rate
    down_mps: float = 1.5              # MPC_Z_VEL_MAX_DN: descent rate
    acc_hor_mps2: float = 3.0          # MPC_ACC_HOR: horizontal acceleration limit
    acc_ver_mps2: float = 4.0          # MPC_ACC_UP_MAX: vertical acceleration limit (both ways)
    takeoff_alt_m: float = 2.5         # MIS_TAKEOFF_ALT: take-off altitude without one given
    land_mps: float = 0.7              # MPC_LAND_SPEED: descent in the last land_alt1_m metres
    land_alt1_m: float = 10.0          # MPC_LAND_ALT1: where the land speed starts, m above ground
    acceptance_m: float = 2.0          # NAV_ACC_RAD: horizontal waypoint acceptance radius
    alt_acceptance_m: float = 0.8      # NAV_MC_ALT_RAD: vertical waypoint acceptance
    yaw_rate_dps: float = 45.0         # MPC_YAWRAUTO_MAX
    disarm_land_s: float = 2.0         # COM_DISARM_LAND: on the ground before the auto-disarm
    hover_w: float = 150.0             # SIM_HOVER_W: power drawn while airborne, whatever the motion
    j_per_m: float = 6.0               # SIM_J_PER_M: joules per level-metre of planner.cost.EnergyCost
    gripper_hold_s: float = 2.0        # hover for one grab or one release (mission waypoint hold)

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"kinematics: {f.name} must be a finite number >= 0, got {v!r}")
        for name in ("cruise_mps", "max_hor_mps", "up_mps", "down_mps", "acc_hor_mps2", "acc_ver_mps2",
                     "land_mps"):
            if not getattr(self, name) > 0:
                raise ValueError(f"kinematics: {name} must be > 0, got {getattr(self, name)!r}")

    @classmethod
    def from_params(cls, params: Mapping[str, float], base: Kinematics | None = None) -> Kinematics:
        """The kinematics of a vehicle whose parameters (PX4 names -> values) are ``params``; a name that
        is missing (or not a finite number >= 0) keeps its value from ``base`` (default: the defaults)."""
        base = base or DEFAULT_KINEMATICS
        changes: dict[str, float] = {}
        for field_name, px4 in PX4_PARAM_NAMES.items():
            v = params.get(px4)
            if v is None:
                continue
            try:
                v = float(v)
            except (TypeError, ValueError):
                continue
            if math.isfinite(v) and v >= 0:
                changes[field_name] = v
        try:
            return replace(base, **changes)
        except ValueError:
            # one value out of range (a 0 m/s climb rate): keep what is valid, field by field
            k = base
            for name, v in changes.items():
                try:
                    k = replace(k, **{name: v})
                except ValueError:
                    continue
            return k

    def at_speed(self, speed_mps: float | None) -> Kinematics:
        """The same vehicle flying a mission that sets ``speed_mps`` (DO_CHANGE_SPEED; clipped to
        ``max_hor_mps`` as PX4 clips it); None keeps the cruise speed."""
        if speed_mps is None:
            return self
        return replace(self, cruise_mps=min(float(speed_mps), self.max_hor_mps))

    def to_params(self) -> dict[str, float]:
        """PX4 name -> value for every field that has a parameter."""
        return {px4: float(getattr(self, f)) for f, px4 in PX4_PARAM_NAMES.items()}


#: field of :class:`Kinematics` -> PX4 (or simulator ``SIM_*``) parameter name
PX4_PARAM_NAMES: dict[str, str] = {
    "cruise_mps": "MPC_XY_CRUISE",
    "max_hor_mps": "MPC_XY_VEL_MAX",
    "up_mps": "MPC_Z_VEL_MAX_UP",
    "down_mps": "MPC_Z_VEL_MAX_DN",
    "acc_hor_mps2": "MPC_ACC_HOR",
    "acc_ver_mps2": "MPC_ACC_UP_MAX",
    "takeoff_alt_m": "MIS_TAKEOFF_ALT",
    "land_mps": "MPC_LAND_SPEED",
    "land_alt1_m": "MPC_LAND_ALT1",
    "acceptance_m": "NAV_ACC_RAD",
    "alt_acceptance_m": "NAV_MC_ALT_RAD",
    "yaw_rate_dps": "MPC_YAWRAUTO_MAX",
    "disarm_land_s": "COM_DISARM_LAND",
    "hover_w": "SIM_HOVER_W",
    "j_per_m": "SIM_J_PER_M",
}

#: the one default table (the simulator's parameter defaults read these values)
DEFAULT_KINEMATICS = Kinematics()
