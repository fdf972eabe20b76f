"""The PX4 flight modes the simulated vehicle flies in, and their wire form. Encoding and decoding are
:mod:`missions.modes` (the one place for both families, on pymavlink's own tables): a mode's HEARTBEAT
``custom_mode`` and ``base_mode`` are ``missions.modes.mode_command("px4", name)``'s, a received
``custom_mode`` is named by ``missions.modes.decode`` (``mavutil.interpret_px4_mode``), so the simulator
and the client read the same numbers the same way. What stays here is the simulator's own: the modes
it knows (each with the name PX4 logs, ``AUTO.MISSION``, used in its event lines) and the landed states.

``custom_mode = main << 16 | sub << 24`` (PX4 ``px4_custom_mode.h``). AUTO.READY is not in pymavlink's
tables (it decodes as "UNKNOWN"); its numbers are PX4's, and its ``base_mode`` that of the AUTO modes,
``CUSTOM(1) | AUTO(4) | GUIDED(8) | STABILIZE(16)``; ``SAFETY_ARMED(128)`` is added when armed.

>>> custom_mode(AUTO_MISSION), mode_from_custom(67371008) == AUTO_MISSION
(67371008, True)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from missions.modes import PX4, decode, mode_command

__all__ = [
    "Mode", "MANUAL", "ALTCTL", "POSCTL", "AUTO_READY", "AUTO_TAKEOFF", "AUTO_LOITER", "AUTO_MISSION",
    "AUTO_RTL", "AUTO_LAND", "OFFBOARD", "STABILIZED", "MODES", "custom_mode", "mode_from_custom",
    "mode_from_main_sub", "base_mode",
]

_AUTO = mavutil.PX4_CUSTOM_MAIN_MODE_AUTO
#: an AUTO mode pymavlink has no name for (AUTO.READY): the flags PX4 sets for every AUTO mode
_AUTO_BASE_MODE = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_AUTO_ENABLED
                   | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED)


@dataclass(frozen=True)
class Mode:
    """One PX4 mode: ``main`` and ``sub`` mode numbers, the name PX4 logs (``AUTO.MISSION``) and the
    name pymavlink gives it (``MISSION``; empty if pymavlink has none)."""

    name: str
    main: int
    sub: int = 0
    wire: str = ""

    @property
    def is_auto(self) -> bool:
        return self.main in (_AUTO, mavutil.PX4_CUSTOM_MAIN_MODE_OFFBOARD)

    def __str__(self) -> str:
        return self.name


def _mode(log_name: str, pymavlink_name: str) -> Mode:
    wire = mode_command(PX4, pymavlink_name).custom_mode
    return Mode(log_name, (wire >> 16) & 0xFF, (wire >> 24) & 0xFF, pymavlink_name)


MANUAL = _mode("MANUAL", "MANUAL")
ALTCTL = _mode("ALTCTL", "ALTCTL")
POSCTL = _mode("POSCTL", "POSCTL")
AUTO_READY = Mode("AUTO.READY", _AUTO, mavutil.PX4_CUSTOM_SUB_MODE_AUTO_READY)
AUTO_TAKEOFF = _mode("AUTO.TAKEOFF", "TAKEOFF")
AUTO_LOITER = _mode("AUTO.LOITER", "LOITER")
AUTO_MISSION = _mode("AUTO.MISSION", "MISSION")
AUTO_RTL = _mode("AUTO.RTL", "RTL")
AUTO_LAND = _mode("AUTO.LAND", "LAND")
OFFBOARD = _mode("OFFBOARD", "OFFBOARD")
STABILIZED = _mode("STABILIZED", "STABILIZED")

MODES: tuple[Mode, ...] = (MANUAL, ALTCTL, POSCTL, AUTO_READY, AUTO_TAKEOFF, AUTO_LOITER, AUTO_MISSION,
                           AUTO_RTL, AUTO_LAND, OFFBOARD, STABILIZED)
_BY_WIRE = {m.wire: m for m in MODES if m.wire}


@cache
def custom_mode(mode: Mode) -> int:
    """The HEARTBEAT ``custom_mode`` of a mode (``missions.modes.mode_command``)."""
    if mode.wire:
        return mode_command(PX4, mode.wire).custom_mode
    return (mode.main << 16) | (mode.sub << 24)  # AUTO.READY: not in pymavlink's tables


_BY_CUSTOM = {custom_mode(m): m for m in MODES}


def mode_from_main_sub(main: int, sub: int) -> Mode | None:
    """The mode of DO_SET_MODE ``param2``/``param3``; a non-AUTO main mode ignores ``sub`` (as PX4's
    ``Commander`` does)."""
    if int(main) != _AUTO:
        sub = 0
    return mode_from_custom(((int(main) & 0xFF) << 16) | ((int(sub) & 0xFF) << 24))


def mode_from_custom(value: int) -> Mode | None:
    """The mode whose ``custom_mode`` is ``value``, as ``missions.modes.decode`` names it (None if the
    simulator has none)."""
    found = _BY_WIRE.get(decode(mavlink.MAV_AUTOPILOT_PX4, 1, int(value)).name)
    if found is not None and custom_mode(found) == int(value):
        return found
    return _BY_CUSTOM.get(int(value))


@cache
def _base_flags(mode: Mode) -> int:
    return mode_command(PX4, mode.wire).base_mode if mode.wire else _AUTO_BASE_MODE


def base_mode(mode: Mode, armed: bool) -> int:
    """HEARTBEAT ``base_mode`` for a mode and arming state (PX4 ``HEARTBEAT.hpp``, via
    ``missions.modes.mode_command``)."""
    return _base_flags(mode) | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)

