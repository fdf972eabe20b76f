"""COMMAND_LONG / COMMAND_INT: every command gets a COMMAND_ACK addressed to its sender, never silence.

Handlers return a MAV_RESULT: 0 ACCEPTED, 1 TEMPORARILY_REJECTED, 2 DENIED, 3 UNSUPPORTED, 4 FAILED.
COMMAND_INT carries param5/6 as ``x``/``y`` (degE7) and param7 as ``z``; both arrive here as
``p[0..6]`` with x/y scaled back to degrees, and ``p[7]`` the frame (0 for COMMAND_LONG).

PX4 details kept: NAV_TAKEOFF's param7 is an AMSL altitude (NaN: ``MIS_TAKEOFF_ALT`` above home);
disarming in the air needs the force magic ``param2 = 21196`` (the vehicle then falls);
DO_SET_MODE answers AUTO.MISSION without a valid mission TEMPORARILY_REJECTED (PX4's "Switching to Mission
is currently not available") and refuses the manual modes (no RC in a simulator);
REQUEST_MESSAGE answers the ACK first, then the message.

Any valid message is survivable: NaN means "use the default" where MAVLink says so (NAV_TAKEOFF's
altitude, DO_REPOSITION's coordinates); NaN or infinity where a number is an index or a flag, a
position off the globe, or an altitude more than ``MAX_ALTITUDE_M`` from home is DENIED.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from sim.vehicle.gripper import Gripper
from sim.vehicle.host import EventSink, VehicleHost
from sim.vehicle.navigator import Navigator
from sim.vehicle.personality import Px4
from sim.vehicle.physics import KinematicArray
from sim.vehicle.remote_id import MESSAGE_IDS as REMOTE_ID_MESSAGES
from sim.vehicle.remote_id import RemoteId
from sim.vehicle.telemetry import PRODUCIBLE, build_message
from sim.wire import modes
from sim.wire.link import Address, Link
from sim.wire.params import ParameterTable

__all__ = ["CommandedVehicle", "handle_command"]

_FORCE_DISARM = 21196
#: an altitude (metres from home) beyond this is refused: it could only be a typo or a fuzzer
MAX_ALTITUDE_M = 10_000.0


class CommandedVehicle(Protocol):
    """What the command handlers read and change of a vehicle (:class:`~sim.vehicle.vehicle.Vehicle`)."""

    i: int
    host: VehicleHost
    kin: KinematicArray
    params: ParameterTable
    links: list[Link]
    nav: Navigator
    personality: Px4
    remote_id: RemoteId
    gripper: Gripper
    armed: bool
    crashed: bool
    fence_enabled: bool
    home_enu: np.ndarray
    home_geo: tuple[float, float, float]
    takeoff_alt: float
    offboard_seen_s: float
    wire_mode: int
    event: EventSink

    def arm(self) -> str | None: ...

    def disarm(self, force: bool = False, reason: str = "disarmed") -> bool: ...

    def set_mode(self, mode: modes.Mode, reason: str = "", commanded: int | None = None) -> None: ...

    def change_speed(self, speed: float) -> None: ...

    def broadcast(self, msg) -> None: ...

    def reply(self, link: Link, addr: Address, msg) -> None: ...

def handle_command(v: CommandedVehicle, msg, link, addr) -> None:
    """Run one command message and answer it with COMMAND_ACK (plus whatever it asked for)."""
    if msg.get_type() == "COMMAND_INT":
        p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.x / 1e7, msg.y / 1e7, msg.z, msg.frame]
    else:  # positions in COMMAND_LONG are AMSL (MAV_FRAME_GLOBAL), as PX4 takes them
        p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7, 0]
    handler = _HANDLERS.get(msg.command)
    after: list = []
    try:
        result = mavlink.MAV_RESULT_UNSUPPORTED if handler is None else handler(v, p, link, addr, after)
    except (ValueError, OverflowError):  # int() of a NaN or an infinity where a number is an index or flag
        result, after = mavlink.MAV_RESULT_DENIED, []
    ack = mavlink.MAVLink_command_ack_message(msg.command, result, 0, 0, msg.get_srcSystem(),
                                              msg.get_srcComponent())
    v.reply(link, addr, ack)
    for m in after:
        v.reply(link, addr, m)


def _arm(v: CommandedVehicle, p, link, addr, after) -> int:
    if p[0] >= 0.5:
        if not v.armed:  # the Remote ID check first, answered as the autopilot answers it
            text, refuses = v.personality.remote_id_check(v)
            if text:
                v.event(text, "critical")
            if refuses:
                return v.personality.remote_id_refused_result
        return mavlink.MAV_RESULT_ACCEPTED if v.arm() is None else mavlink.MAV_RESULT_DENIED
    return mavlink.MAV_RESULT_ACCEPTED if v.disarm(force=int(p[1]) == _FORCE_DISARM) else mavlink.MAV_RESULT_DENIED


def _set_mode(v: CommandedVehicle, p, link, addr, after) -> int:
    if not int(p[0]) & 1:
        return mavlink.MAV_RESULT_DENIED
    if v.personality.name == "ardupilot":  # custom mode = the ArduCopter mode number
        return mavlink.MAV_RESULT_ACCEPTED if v.personality.set_mode(v, int(p[1])) else mavlink.MAV_RESULT_DENIED
    mode = modes.mode_from_main_sub(int(p[1]), int(p[2]))
    unavailable = None if mode is None else v.personality.mode_unavailable(v, mode)  # PX4: no valid mission
    if unavailable is not None:
        if unavailable:
            v.event(unavailable, "critical")
        return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    return _switch(v, mode)


def _switch(v: CommandedVehicle, mode: modes.Mode | None) -> int:
    if mode is None or mode in (modes.MANUAL, modes.ALTCTL, modes.STABILIZED, modes.AUTO_READY):
        return mavlink.MAV_RESULT_DENIED
    if v.crashed:
        return mavlink.MAV_RESULT_DENIED
    if mode == modes.AUTO_MISSION and not v.nav.items:
        v.event("mission rejected: no mission", "error")
        return mavlink.MAV_RESULT_DENIED
    if mode == modes.OFFBOARD and v.host.t - v.offboard_seen_s > 1.0:
        v.event("offboard rejected: no setpoints", "error")
        return mavlink.MAV_RESULT_DENIED
    if mode == modes.AUTO_TAKEOFF and not v.armed:
        return mavlink.MAV_RESULT_DENIED
    v.set_mode(mode)
    return mavlink.MAV_RESULT_ACCEPTED


def _mission_start(v: CommandedVehicle, p, link, addr, after) -> int:
    first = int(p[0]) if math.isfinite(p[0]) else 0
    refusal = v.personality.mission_start_refusal(v)  # PX4: no valid mission
    if refusal is not None:
        v.event(refusal, "critical")
        return mavlink.MAV_RESULT_DENIED
    if not v.nav.items:
        return mavlink.MAV_RESULT_DENIED
    if 0 < first < len(v.nav.items):
        v.nav.current = first
    return _switch(v, modes.AUTO_MISSION)


def _takeoff(v: CommandedVehicle, p, link, addr, after) -> int:
    if not v.armed:
        v.event("takeoff denied: disarmed", "error")
        return mavlink.MAV_RESULT_DENIED
    alt = v.params["MIS_TAKEOFF_ALT"]
    if v.personality.name == "ardupilot":  # param7 is metres above home, and only GUIDED-like modes take off
        if v.wire_mode in (3, 6, 9):
            return mavlink.MAV_RESULT_DENIED
        if math.isfinite(p[6]):
            alt = max(p[6], 0.5)
            if alt > MAX_ALTITUDE_M:
                return mavlink.MAV_RESULT_DENIED
    elif math.isfinite(p[6]):
        alt = max(p[6] - v.home_geo[2], 0.5)
        if alt > MAX_ALTITUDE_M:
            return mavlink.MAV_RESULT_DENIED
    v.takeoff_alt = alt
    return _switch(v, modes.AUTO_TAKEOFF)


def _land(v: CommandedVehicle, p, link, addr, after) -> int:
    return _switch(v, modes.AUTO_LAND)


def _rtl(v: CommandedVehicle, p, link, addr, after) -> int:
    return _switch(v, modes.AUTO_RTL)


def _set_interval(v: CommandedVehicle, p, link, addr, after) -> int:
    msg_id, interval_us = int(p[0]), p[1]
    if msg_id in REMOTE_ID_MESSAGES:  # the Remote ID's own schedule (sim.vehicle.remote_id), every link at once
        if math.isnan(interval_us):
            return mavlink.MAV_RESULT_DENIED
        interval = None if interval_us == 0 else (0.0 if interval_us < 0 else interval_us / 1e6)
        if v.remote_id.set_interval(REMOTE_ID_MESSAGES[msg_id], interval, v.host.t):
            return mavlink.MAV_RESULT_ACCEPTED
        return mavlink.MAV_RESULT_UNSUPPORTED
    name = PRODUCIBLE.get(msg_id)
    if name is None:
        return mavlink.MAV_RESULT_UNSUPPORTED
    if math.isnan(interval_us):
        return mavlink.MAV_RESULT_DENIED
    interval = None if interval_us == 0 else (0.0 if interval_us < 0 else interval_us / 1e6)
    v.host.set_stream_interval(v.i, v.links.index(link), name, interval)
    return mavlink.MAV_RESULT_ACCEPTED


def _request_message(v: CommandedVehicle, p, link, addr, after) -> int:
    name = PRODUCIBLE.get(int(p[0]))
    if name is None:
        return mavlink.MAV_RESULT_UNSUPPORTED
    after.append(build_message(name, v))
    return mavlink.MAV_RESULT_ACCEPTED


def _autopilot_capabilities(v: CommandedVehicle, p, link, addr, after) -> int:
    after.append(build_message("AUTOPILOT_VERSION", v))
    return mavlink.MAV_RESULT_ACCEPTED


def _home_position(v: CommandedVehicle, p, link, addr, after) -> int:
    after.append(build_message("HOME_POSITION", v))
    return mavlink.MAV_RESULT_ACCEPTED


def _set_mission_current(v: CommandedVehicle, p, link, addr, after) -> int:
    seq = int(p[0]) if math.isfinite(p[0]) else -1
    if int(p[1]) == 1:
        v.nav.jumps.clear()
    if seq < 0:
        return mavlink.MAV_RESULT_ACCEPTED
    if v.nav.set_current(seq):
        return mavlink.MAV_RESULT_ACCEPTED
    v.event(f"mission: no item {seq}", "error")
    return mavlink.MAV_RESULT_DENIED


def _change_speed(v: CommandedVehicle, p, link, addr, after) -> int:
    v.change_speed(p[1])
    return mavlink.MAV_RESULT_ACCEPTED


def _gripper(v: CommandedVehicle, p, link, addr, after) -> int:
    return mavlink.MAV_RESULT_ACCEPTED if v.gripper.do_gripper(int(p[1])) else mavlink.MAV_RESULT_FAILED


def _set_home(v: CommandedVehicle, p, link, addr, after) -> int:
    if int(p[0]) == 1:
        pos = v.kin.pos[v.i]
        v.home_enu = pos.copy()
        v.home_geo = tuple(float(x) for x in v.host.geodetic_of(pos))
    else:
        if not (math.isfinite(p[4]) and math.isfinite(p[5]) and abs(p[4]) <= 90 and abs(p[5]) <= 180
                and math.isfinite(p[6]) and abs(p[6]) <= MAX_ALTITUDE_M):
            return mavlink.MAV_RESULT_DENIED
        v.home_geo = (p[4], p[5], p[6])
        v.home_enu = v.host.to_enu([[p[4], p[5], p[6]]])[0]
    v.broadcast(build_message("HOME_POSITION", v))
    return mavlink.MAV_RESULT_ACCEPTED


def _reposition(v: CommandedVehicle, p, link, addr, after) -> int:
    """DO_REPOSITION (MAVSDK ``goto_location``): Hold at a new point; param1 ground speed (m/s, -1 keeps),
    param5/6 lat/lon, param7 altitude (AMSL, or above home in frames 3/6). NaN keeps that coordinate."""
    if not v.armed or v.crashed:
        return mavlink.MAV_RESULT_DENIED
    here = v.host.geodetic_of(v.kin.pos[v.i])
    lat = p[4] if math.isfinite(p[4]) else here[0]
    lon = p[5] if math.isfinite(p[5]) else here[1]
    if not (abs(lat) <= 90 and abs(lon) <= 180):
        return mavlink.MAV_RESULT_DENIED
    if not math.isfinite(p[6]):
        alt = here[2]
    else:
        alt = v.home_geo[2] + p[6] if int(p[7]) in (3, 6) else p[6]
        if abs(alt - v.home_geo[2]) > MAX_ALTITUDE_M:
            return mavlink.MAV_RESULT_DENIED
    target = v.host.to_enu([[lat, lon, alt]])[0]
    v.set_mode(modes.AUTO_LOITER, reason="reposition")
    if p[0] > 0:
        v.change_speed(p[0])
    v.kin.target[v.i] = target
    return mavlink.MAV_RESULT_ACCEPTED


def _loiter(v: CommandedVehicle, p, link, addr, after) -> int:
    """NAV_LOITER_UNLIM as a command (pymavlink ``set_mode_loiter``): Hold."""
    return _switch(v, modes.AUTO_LOITER)


def _pause_continue(v: CommandedVehicle, p, link, addr, after) -> int:
    """DO_PAUSE_CONTINUE: param1 0 holds, 1 resumes the mission."""
    if int(p[0]) == 0:
        return _switch(v, modes.AUTO_LOITER)
    return _switch(v, modes.AUTO_MISSION)


def _terminate(v: CommandedVehicle, p, link, addr, after) -> int:
    """DO_FLIGHTTERMINATION: param1 > 0.5 stops the motors at once (the vehicle falls)."""
    if p[0] <= 0.5:
        return mavlink.MAV_RESULT_ACCEPTED
    v.disarm(force=True, reason="flight termination")
    return mavlink.MAV_RESULT_ACCEPTED


def _fence_enable(v: CommandedVehicle, p, link, addr, after) -> int:
    v.fence_enabled = int(p[0]) == 1
    return mavlink.MAV_RESULT_ACCEPTED


_HANDLERS = {
    mavlink.MAV_CMD_COMPONENT_ARM_DISARM: _arm,
    mavlink.MAV_CMD_DO_SET_MODE: _set_mode,
    mavlink.MAV_CMD_MISSION_START: _mission_start,
    mavlink.MAV_CMD_NAV_TAKEOFF: _takeoff,
    mavlink.MAV_CMD_NAV_LAND: _land,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: _rtl,
    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: _set_interval,
    mavlink.MAV_CMD_REQUEST_MESSAGE: _request_message,
    mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _autopilot_capabilities,
    mavlink.MAV_CMD_GET_HOME_POSITION: _home_position,
    mavlink.MAV_CMD_DO_SET_MISSION_CURRENT: _set_mission_current,
    mavlink.MAV_CMD_DO_CHANGE_SPEED: _change_speed,
    mavlink.MAV_CMD_DO_GRIPPER: _gripper,
    mavlink.MAV_CMD_DO_SET_HOME: _set_home,
    mavlink.MAV_CMD_DO_FENCE_ENABLE: _fence_enable,
    mavlink.MAV_CMD_DO_REPOSITION: _reposition,
    mavlink.MAV_CMD_DO_FLIGHTTERMINATION: _terminate,
    mavlink.MAV_CMD_NAV_LOITER_UNLIM: _loiter,
    mavlink.MAV_CMD_DO_PAUSE_CONTINUE: _pause_continue,
}
