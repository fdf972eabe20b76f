"""Watching a vehicle fly its mission for the failures it reports itself (pure, sans-I/O).

:class:`FlightWatch` is fed every message of one vehicle while a mission is followed and returns a
sentence the first time it sees the vehicle give up on the mission, None otherwise. It works the same
for PX4 and ArduPilot because modes go through :mod:`missions.modes` (meanings, not names). What counts,
in the order checked:

* **A fence breach**: FENCE_STATUS ``breach_status`` != 0 (ArduPilot), SYS_STATUS with the geofence
  sensor (MAV_SYS_STATUS_GEOFENCE, 0x100000) enabled and not healthy (both families, our simulator), or
  a STATUSTEXT that says "fence" and "breach" / "violat" (PX4 and ArduPilot word it so). Choice: the
  text rule is a heuristic, kept because the text usually arrives before the next SYS_STATUS.
* **A failsafe mode**: a switch by itself to RTL or LAND while the vehicle was armed (in any mode: an
  ArduCopter's battery failsafe may strike during the GUIDED take-off that starts its mission) and the
  current item is not an RTL / LAND item of the plan (an RTL item makes PX4 switch to RTL, which is
  no failure); after the vehicle was seen flying the mission (mission mode, armed), a switch to any
  other mode than the mission's (HOLD after a PX4 fence breach, a pilot's manual mode) is reported too.
* **A failure the vehicle reports**: HEARTBEAT ``system_status`` CRITICAL, EMERGENCY or
  FLIGHT_TERMINATION (:data:`missions.modes.SYSTEM_STATUS_FAILED`).
* **Landed away**: EXTENDED_SYS_STATE ``landed_state`` ON_GROUND (1) after IN_AIR (2), or HEARTBEAT
  ``system_status`` STANDBY (3) after ACTIVE (4) (ArduCopter sends no EXTENDED_SYS_STATE unless asked),
  while the furthest item current so far is not a LAND / RTL item. The furthest, not the last:
  ArduCopter 4.5.7 resets its mission to item 1 right after the disarm that ends a NAV_LAND mission, and
  that MISSION_CURRENT arrives before the HEARTBEAT saying STANDBY (``ardupilot-copter-4.5.7-wire.md``,
  "A mission that ends with NAV_LAND"), which read as "landed at mission item 0, before the end".

The vehicle's last STATUSTEXT is appended to every sentence. Mode switches the ground station itself
asked for are not failures: call :meth:`expect_mode` before sending one.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from pymavlink.dialects.v20 import common as mavlink

from missions.modes import SYSTEM_STATUS_FAILED, FlightMode, Meaning, decode_mode, is_armed

__all__ = ["FlightWatch"]

_LANDING_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_NAV_LAND})
_FENCE_TEXT = re.compile(r"fence.*(breach|violat)", re.IGNORECASE)


class FlightWatch:
    """Failures one vehicle reports while it flies ``commands`` (the planned items' MAV_CMDs).

    Call :meth:`on_message` with every message of the vehicle and :meth:`on_current` with the planned
    index of the item being flown; each returns the failure sentence once (then None forever).
    """

    def __init__(self, system: int, commands: Sequence[int] = ()) -> None:
        self.system = system
        self.commands = tuple(commands)
        self.current = 0
        self.furthest = 0  # the furthest planned index current so far (see "Landed away")
        self.flying_mission = False
        self.mode: FlightMode | None = None
        self.last_text = ""
        self._expected: set[Meaning] = {Meaning.MISSION}
        self._in_air = False
        self._armed = False  # in the last HEARTBEAT
        self._active = False
        self._reported = False

    def expect_mode(self, meaning: Meaning) -> None:
        """The ground station is about to switch the vehicle to this mode: no failure."""
        self._expected.add(meaning)

    def on_current(self, planned_index: int) -> None:
        self.current = planned_index
        self.furthest = max(self.furthest, planned_index)

    def on_message(self, msg) -> str | None:
        if self._reported:
            return None
        problem = self._check(msg)
        if problem is not None:
            self._reported = True
            why = f" (last message: {self.last_text})" if self.last_text and self.last_text not in problem else ""
            return f"system {self.system} {problem}{why}"
        return None

    # -- rules --------------------------------------------------------------------------------
    def _check(self, msg) -> str | None:
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            text = msg.text.rstrip("\x00") if isinstance(msg.text, str) else str(msg.text)
            self.last_text = text
            if _FENCE_TEXT.search(text):
                return f"breached its geofence: {text}"
        elif kind == "FENCE_STATUS" and int(msg.breach_status) != 0:
            return f"breached its geofence (FENCE_STATUS breach type {int(msg.breach_type)})"
        elif kind == "SYS_STATUS":
            enabled = int(msg.onboard_control_sensors_enabled) & int(msg.onboard_control_sensors_present)
            healthy = int(msg.onboard_control_sensors_health)
            if enabled & mavlink.MAV_SYS_STATUS_GEOFENCE and not healthy & mavlink.MAV_SYS_STATUS_GEOFENCE:
                return "breached its geofence (SYS_STATUS geofence unhealthy)"
        elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
            return self._heartbeat(msg)
        elif kind == "EXTENDED_SYS_STATE":
            state = int(msg.landed_state)
            if state == mavlink.MAV_LANDED_STATE_IN_AIR:
                self._in_air = True
            elif state == mavlink.MAV_LANDED_STATE_ON_GROUND and self._in_air:
                self._in_air = False
                return self._landed()
        return None

    def _heartbeat(self, msg) -> str | None:
        mode, status = decode_mode(msg), int(msg.system_status)
        previous, self.mode = self.mode, mode
        was_armed, self._armed = self._armed, is_armed(msg)
        if status in SYSTEM_STATUS_FAILED:
            return f"reports {mavlink.enums['MAV_STATE'][status].name} in {mode.name}"
        if mode.is_mission and is_armed(msg):
            self.flying_mission = True
            self._expected = {Meaning.MISSION}
        if status == mavlink.MAV_STATE_ACTIVE:
            self._active = True
        elif status == mavlink.MAV_STATE_STANDBY and self._active:
            self._active = False
            problem = self._landed()
            if problem is not None:
                return problem
        if previous is None or mode.meaning is previous.meaning or mode.meaning in self._expected:
            return None
        if mode.is_return_or_land:
            if not (self.flying_mission or was_armed) or self._current_command() in _LANDING_COMMANDS:
                return None  # not flying yet, or the plan's own RTL / LAND item
            return f"switched to {mode.name} by itself (a failsafe, at mission item {self.current})"
        if not self.flying_mission:
            return None
        return f"switched to {mode.name} by itself (the mission, at mission item {self.current})"

    def _landed(self) -> str | None:
        if not self.flying_mission or self._command(self.furthest) in _LANDING_COMMANDS:
            return None
        return f"landed at mission item {self.furthest}, before the end"

    def _current_command(self) -> int | None:
        return self._command(self.current)

    def _command(self, index: int) -> int | None:
        return self.commands[index] if 0 <= index < len(self.commands) else None
