"""Flight modes of PX4 and ArduPilot vehicles, decoded and encoded through pymavlink's own tables.

One place for both families, pure and sans-I/O (the simulator may import it). Names are pymavlink's:
``mavutil.mode_string_v10`` decodes a HEARTBEAT (PX4 through ``interpret_px4_mode``, ArduPilot
through ``mode_mapping_bynumber(HEARTBEAT.type)``, i.e. ``mode_mapping_acm`` for copters), and
``mavutil.px4_map`` / ``mode_mapping_byname`` encode. We add only what pymavlink has no table for:
the :class:`Meaning` of each mode, which is what callers should compare (a mission runs in PX4's
``MISSION`` and ArduCopter's ``AUTO``; both mean :attr:`Meaning.MISSION`).

API
---
* :func:`decode_mode(heartbeat) <decode_mode>` -> :class:`FlightMode` (family, pymavlink name,
  meaning, the raw ``custom_mode``); :func:`decode` takes the numbers instead of a message.
* :func:`mode_command(family, name) <mode_command>` -> :class:`ModeCommand`: the HEARTBEAT
  ``custom_mode`` / ``base_mode`` of that mode and the MAV_CMD_DO_SET_MODE parameters that select it.
  ``name`` is a pymavlink name of that family (``"MISSION"``, ``"AUTO"``, ``"GUIDED"``; PX4's log
  names such as ``"AUTO.MISSION"`` are accepted too) or a :class:`Meaning` (its usual mode there).
* :func:`family_of(autopilot) <family_of>`: HEARTBEAT.autopilot (MAV_AUTOPILOT) -> ``"px4"`` or
  ``"ardupilot"``; anything that is not ArduPilot is treated as PX4, the spec's behaviour.
* :func:`is_armed`, and :data:`SYSTEM_STATUS_FAILED` (HEARTBEAT ``system_status`` values that mean
  the vehicle itself reports a failure: CRITICAL 5, EMERGENCY 6, FLIGHT_TERMINATION 8).

>>> from pymavlink.dialects.v20 import common as mavlink
>>> hb = mavlink.MAVLink_heartbeat_message(2, 3, 217, 3, 4, 3)   # ArduCopter, armed, AUTO
>>> m = decode_mode(hb)
>>> (m.family, m.name, m.meaning.value)
('ardupilot', 'AUTO', 'mission')
>>> decode(12, 157, 67371008).name                                 # PX4 AUTO.MISSION
'MISSION'
>>> mode_command("ardupilot", Meaning.MISSION).set_mode_params
(1.0, 3.0, 0.0)
>>> mode_command("px4", "AUTO.LOITER").set_mode_params
(1.0, 4.0, 3.0)

pymavlink's ``mavutil`` is imported on first use, not when this module is imported: ``mavutil`` picks
its wire dialect from the ``MAVLINK20`` environment variable at import time, and importing this module
must not fix that choice for a program (the simulator) that has not made it yet. The constants
(``MAV_MODE_FLAG_*``, ``MAV_AUTOPILOT_*``, ``MAV_STATE_*``) are the ``common`` dialect's
(``pymavlink.dialects.v20.common``), imported with the module: a dialect module fixes nothing.
"""

from __future__ import annotations

import enum
import importlib
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

__all__ = [
    "Meaning",
    "FlightMode",
    "ModeCommand",
    "PX4",
    "ARDUPILOT",
    "FAMILIES",
    "decode_mode",
    "decode",
    "mode_command",
    "family_of",
    "is_armed",
    "SYSTEM_STATUS_FAILED",
]

PX4, ARDUPILOT = "px4", "ardupilot"
FAMILIES = (PX4, ARDUPILOT)
#: MAV_STATE values in which a vehicle reports a failure of its own (common.xml).
SYSTEM_STATUS_FAILED = frozenset({mavlink.MAV_STATE_CRITICAL, mavlink.MAV_STATE_EMERGENCY,
                                  mavlink.MAV_STATE_FLIGHT_TERMINATION})
#: pymavlink's value, kept under this name for ``sim/modes.py`` (another helper's directory now), which
#: imports it from here; to go once that module takes it from pymavlink itself.
MAV_MODE_FLAG_SAFETY_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED


class Meaning(enum.Enum):
    """What a mode does, the same for both families (what callers compare)."""

    MISSION = "mission"    # flying the uploaded mission (PX4 MISSION, ArduCopter AUTO)
    RTL = "rtl"            # returning home (RTL, SMART_RTL, AUTO_RTL, PX4 RTGS)
    LAND = "land"          # landing where it is
    HOLD = "hold"          # holding position (PX4 LOITER, ArduCopter LOITER / BRAKE)
    TAKEOFF = "takeoff"    # PX4 AUTO.TAKEOFF
    GUIDED = "guided"      # commanded by a ground station or companion (GUIDED, OFFBOARD, FOLLOW)
    MANUAL = "manual"      # a pilot's sticks (MANUAL, STABILIZE, ALTCTL, POSCTL, POSHOLD, ...)
    OTHER = "other"        # a known mode of none of the kinds above (CIRCLE, THROW, ...)
    UNKNOWN = "unknown"    # pymavlink does not know the number


#: pymavlink's mode names -> meaning. Names not listed are OTHER (known to pymavlink) or UNKNOWN.
_PX4_MEANINGS = {
    "MISSION": Meaning.MISSION, "RTL": Meaning.RTL, "RTGS": Meaning.RTL, "LAND": Meaning.LAND,
    "LOITER": Meaning.HOLD, "TAKEOFF": Meaning.TAKEOFF, "OFFBOARD": Meaning.GUIDED,
    "FOLLOWME": Meaning.GUIDED, "MANUAL": Meaning.MANUAL, "STABILIZED": Meaning.MANUAL,
    "ACRO": Meaning.MANUAL, "RATTITUDE": Meaning.MANUAL, "ALTCTL": Meaning.MANUAL, "POSCTL": Meaning.MANUAL,
}
_ARDUPILOT_MEANINGS = {
    "AUTO": Meaning.MISSION, "RTL": Meaning.RTL, "SMART_RTL": Meaning.RTL, "AUTO_RTL": Meaning.RTL,
    "LAND": Meaning.LAND, "LOITER": Meaning.HOLD, "BRAKE": Meaning.HOLD, "GUIDED": Meaning.GUIDED,
    "GUIDED_NOGPS": Meaning.GUIDED, "FOLLOW": Meaning.GUIDED, "STABILIZE": Meaning.MANUAL,
    "ACRO": Meaning.MANUAL, "RATE_ACRO": Meaning.MANUAL, "ALT_HOLD": Meaning.MANUAL, "SPORT": Meaning.MANUAL,
    "DRIFT": Meaning.MANUAL, "POSHOLD": Meaning.MANUAL, "FLOWHOLD": Meaning.MANUAL,
    # ArduPlane's names for the same ideas (mode_mapping_apm), should a plane turn up:
    "QLAND": Meaning.LAND, "QRTL": Meaning.RTL, "MANUAL": Meaning.MANUAL, "FLY_BY_WIRE_A": Meaning.MANUAL,
    "FLY_BY_WIRE_B": Meaning.MANUAL, "QLOITER": Meaning.HOLD,
}
#: The mode each family uses for a meaning (what :func:`mode_command` picks for a Meaning).
_USUAL = {
    PX4: {Meaning.MISSION: "MISSION", Meaning.RTL: "RTL", Meaning.LAND: "LAND", Meaning.HOLD: "LOITER",
          Meaning.TAKEOFF: "TAKEOFF", Meaning.GUIDED: "OFFBOARD", Meaning.MANUAL: "POSCTL"},
    ARDUPILOT: {Meaning.MISSION: "AUTO", Meaning.RTL: "RTL", Meaning.LAND: "LAND", Meaning.HOLD: "LOITER",
                Meaning.GUIDED: "GUIDED", Meaning.MANUAL: "STABILIZE"},
}
#: ArduCopter modes whose HEARTBEAT sets MAV_MODE_FLAG_GUIDED_ENABLED: the switch in
#: ``GCS_MAVLINK_Copter::base_mode()`` (ArduCopter/GCS_Mavlink.cpp; newer versions test
#: ``pos_control->NE_is_active()`` instead, which holds in the same modes). The recording shows 81 in
#: STABILIZE and 89 in GUIDED.
_ARDUCOPTER_POSITION_MODES = frozenset({"AUTO", "RTL", "LOITER", "AVOID_ADSB", "FOLLOW", "GUIDED", "CIRCLE",
                                        "POSHOLD", "BRAKE", "SMART_RTL"})


@dataclass(frozen=True)
class FlightMode:
    """A decoded mode: ``family`` ("px4" / "ardupilot"), pymavlink's ``name`` (``"MISSION"``,
    ``"AUTO"``; ``"UNKNOWN"`` / ``"Mode(N)"`` when pymavlink does not know it), its :class:`Meaning`,
    and the HEARTBEAT's raw ``custom_mode``."""

    family: str
    name: str
    meaning: Meaning
    custom_mode: int

    @property
    def is_mission(self) -> bool:
        return self.meaning is Meaning.MISSION

    @property
    def is_return_or_land(self) -> bool:
        """RTL or LAND: what a failsafe switches a vehicle to by itself."""
        return self.meaning in (Meaning.RTL, Meaning.LAND)

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class ModeCommand:
    """How to be in (or put a vehicle into) one mode.

    ``custom_mode`` and ``base_mode`` are the HEARTBEAT fields of a disarmed vehicle in that mode
    (add :data:`MAV_MODE_FLAG_SAFETY_ARMED` when armed); ``set_mode_params`` are MAV_CMD_DO_SET_MODE's
    param1..3 (base mode CUSTOM_MODE_ENABLED, then PX4 main / sub mode or the ArduPilot mode number).
    """

    family: str
    name: str
    custom_mode: int
    base_mode: int
    set_mode_params: tuple[float, float, float]


def _mavutil():
    return importlib.import_module("pymavlink.mavutil")


def family_of(autopilot: int) -> str:
    """``"ardupilot"`` for MAV_AUTOPILOT_ARDUPILOTMEGA (3), else ``"px4"``."""
    return ARDUPILOT if int(autopilot) == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA else PX4


def is_armed(heartbeat) -> bool:
    """HEARTBEAT base_mode has MAV_MODE_FLAG_SAFETY_ARMED."""
    return bool(int(heartbeat.base_mode) & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def decode_mode(heartbeat) -> FlightMode:
    """The mode of a pymavlink HEARTBEAT message (``mavutil.mode_string_v10`` names it)."""
    family = family_of(heartbeat.autopilot)
    name = _mavutil().mode_string_v10(heartbeat)
    table = _PX4_MEANINGS if family == PX4 else _ARDUPILOT_MEANINGS
    if name in table:
        meaning = table[name]
    elif name == "UNKNOWN" or name.startswith("Mode("):
        meaning = Meaning.UNKNOWN
    else:
        meaning = Meaning.OTHER
    return FlightMode(family, name, meaning, int(heartbeat.custom_mode))


def decode(autopilot: int, base_mode: int, custom_mode: int,
           mav_type: int = mavlink.MAV_TYPE_QUADROTOR) -> FlightMode:
    """:func:`decode_mode` from the HEARTBEAT's numbers (MAV_AUTOPILOT, base_mode, custom_mode, MAV_TYPE)."""
    hb = mavlink.MAVLink_heartbeat_message(int(mav_type), int(autopilot), int(base_mode) & 0xFF,
                                           int(custom_mode) & 0xFFFFFFFF, 0, 3)
    return decode_mode(hb)


def mode_command(family: str, mode: str | Meaning, mav_type: int = mavlink.MAV_TYPE_QUADROTOR) -> ModeCommand:
    """The :class:`ModeCommand` of a mode (a pymavlink name of ``family``, or a :class:`Meaning`).

    Raises ``ValueError`` naming the family's known modes if there is no such mode there (ArduCopter
    has no take-off mode: it takes off in GUIDED with MAV_CMD_NAV_TAKEOFF).
    """
    if family not in FAMILIES:
        raise ValueError(f"unknown autopilot family {family!r} (expected one of {', '.join(FAMILIES)})")
    if isinstance(mode, Meaning):
        name = _USUAL[family].get(mode)
        if name is None:
            raise ValueError(f"{family} has no mode for {mode.value}")
    else:
        name = str(mode).upper()
    mavutil = _mavutil()
    if family == PX4:
        table = mavutil.px4_map
        name = name.removeprefix("AUTO.")
        if name not in table:
            raise ValueError(f"px4 has no mode {mode!r} (pymavlink knows {', '.join(sorted(table))})")
        base, main, sub = table[name]
        return ModeCommand(PX4, name, (main << 16) | (sub << 24), base,
                           (float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(main), float(sub)))
    by_name = (mavutil.mode_mapping_byname(int(mav_type))
               or mavutil.mode_mapping_byname(mavlink.MAV_TYPE_QUADROTOR))
    if name not in by_name:
        raise ValueError(f"ardupilot has no mode {mode!r} (pymavlink knows {', '.join(sorted(by_name))})")
    number = by_name[name]
    base = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
            | mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)
    if name in _ARDUCOPTER_POSITION_MODES:
        base |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
    return ModeCommand(ARDUPILOT, name, number, base,
                       (float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(number), 0.0))
