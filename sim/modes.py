"""PX4's flight modes, landed states and HEARTBEAT flags as they appear on the wire.

``custom_mode = main << 16 | sub << 24`` (PX4 ``px4_custom_mode.h``). AUTO modes set
``base_mode = CUSTOM(1) | AUTO(4) | GUIDED(8) | STABILIZE(16)``, the manual ones
``CUSTOM | MANUAL_INPUT(64) | STABILIZE``; ``SAFETY_ARMED(128)`` is added when armed.

>>> custom_mode(AUTO_MISSION), mode_from_custom(67371008) == AUTO_MISSION
(67371008, True)
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "Mode", "MANUAL", "ALTCTL", "POSCTL", "AUTO_READY", "AUTO_TAKEOFF", "AUTO_LOITER", "AUTO_MISSION",
    "AUTO_RTL", "AUTO_LAND", "OFFBOARD", "STABILIZED", "MODES", "custom_mode", "mode_from_custom",
    "mode_from_main_sub", "base_mode", "LandedState",
]


@dataclass(frozen=True)
class Mode:
    """One PX4 mode: ``main`` and ``sub`` mode numbers and the name PX4 logs (``AUTO.MISSION``)."""

    name: str
    main: int
    sub: int = 0

    @property
    def is_auto(self) -> bool:
        return self.main == 4 or self.main == 6

    def __str__(self) -> str:
        return self.name


MANUAL = Mode("MANUAL", 1)
ALTCTL = Mode("ALTCTL", 2)
POSCTL = Mode("POSCTL", 3)
AUTO_READY = Mode("AUTO.READY", 4, 1)
AUTO_TAKEOFF = Mode("AUTO.TAKEOFF", 4, 2)
AUTO_LOITER = Mode("AUTO.LOITER", 4, 3)
AUTO_MISSION = Mode("AUTO.MISSION", 4, 4)
AUTO_RTL = Mode("AUTO.RTL", 4, 5)
AUTO_LAND = Mode("AUTO.LAND", 4, 6)
OFFBOARD = Mode("OFFBOARD", 6)
STABILIZED = Mode("STABILIZED", 7)

MODES: tuple[Mode, ...] = (MANUAL, ALTCTL, POSCTL, AUTO_READY, AUTO_TAKEOFF, AUTO_LOITER, AUTO_MISSION,
                           AUTO_RTL, AUTO_LAND, OFFBOARD, STABILIZED)
_BY_MAIN_SUB = {(m.main, m.sub): m for m in MODES}


def custom_mode(mode: Mode) -> int:
    """The HEARTBEAT ``custom_mode`` of a mode."""
    return (mode.main << 16) | (mode.sub << 24)


def mode_from_main_sub(main: int, sub: int) -> Mode | None:
    """The mode of DO_SET_MODE ``param2``/``param3``; a non-AUTO main mode ignores ``sub``."""
    if main != 4:
        sub = 0
    return _BY_MAIN_SUB.get((int(main), int(sub)))


def mode_from_custom(value: int) -> Mode | None:
    """The mode whose ``custom_mode`` is ``value`` (None if PX4 has no such mode)."""
    return mode_from_main_sub((value >> 16) & 0xFF, (value >> 24) & 0xFF)


def base_mode(mode: Mode, armed: bool) -> int:
    """HEARTBEAT ``base_mode`` for a mode and arming state (PX4 ``HEARTBEAT.hpp``)."""
    flags = 1 | (4 | 8 | 16 if mode.is_auto else 64 | 16)
    return flags | (128 if armed else 0)


class LandedState:
    """MAV_LANDED_STATE values of EXTENDED_SYS_STATE."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4
