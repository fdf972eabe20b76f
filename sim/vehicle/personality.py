"""Which autopilot a simulated vehicle pretends to be: the PX4 behaviour, and the hooks a different
one (:mod:`sim.vehicle.ardupilot`) overrides.

The vehicle's behaviour (modes as the navigator flies them, missions, failsafes) is one; what an
autopilot family shows on the wire differs: HEARTBEAT identity and mode numbers, how DO_SET_MODE is
read, what an arming refusal, a failsafe or a mission step says, which parameter names it has, how it
stores a mission and asks for its items. :class:`Px4` is PX4 SITL's (the simulator's default); every
hook is a method so that a personality overrides only what differs.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Protocol

from pymavlink.dialects.v20 import common as mavlink

from missions import px4_storage
from sim.vehicle.battery import BatteryArray
from sim.vehicle.host import EventSink, VehicleHost
from sim.vehicle.navigator import Navigator
from sim.vehicle.remote_id import RemoteId
from sim.wire import modes
from sim.wire.faults import VehicleFaults
from sim.wire.params import ParameterTable

__all__ = ["PersonalityVehicle", "Px4", "PX4_VERSION", "PX4_CAPABILITIES"]

#: AUTOPILOT_VERSION's capabilities of PX4 SITL
PX4_CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                    | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
#: AUTOPILOT_VERSION's flight_sw_version: v1.15.0, official
PX4_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL
_UINT16_MAX = 65535
#: HEARTBEAT's mavlink_version field (MAVLink 1.0 and later send 3)
HEARTBEAT_MAVLINK_VERSION = 3
#: ``MissionBlock::item_contains_position``: WAYPOINT, LOITER_UNLIM, LOITER_TIME, LAND, TAKEOFF,
#: LOITER_TO_ALT, VTOL_TAKEOFF, VTOL_LAND
_POSITION_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM,
                                mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_TAKEOFF,
                                mavlink.MAV_CMD_NAV_LOITER_TO_ALT, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF,
                                mavlink.MAV_CMD_NAV_VTOL_LAND})
_EARTH_RADIUS_M = 6_371_000.0  # CONSTANTS_RADIUS_OF_EARTH (PX4 lib/geo)


class PersonalityVehicle(Protocol):
    """What a personality's hooks (:class:`Px4`, ``ArduCopter``) read and change of the vehicle
    (:class:`~sim.vehicle.vehicle.Vehicle`)."""

    i: int
    host: VehicleHost
    params: ParameterTable
    batteries: BatteryArray
    faults: VehicleFaults
    remote_id: RemoteId
    nav: Navigator
    mode: modes.Mode
    wire_mode: int
    armed: bool
    crashed: bool
    home_geo: tuple[float, float, float]
    event: EventSink

    @property
    def airborne(self) -> bool: ...

    def mission_state(self) -> int: ...

    def set_mode(self, mode: modes.Mode, reason: str = "", commanded: int | None = None) -> None: ...

    def arm_denied_reason(self) -> str | None: ...

    def disarm(self, force: bool = False, reason: str = "disarmed") -> bool: ...

class Px4:
    """PX4 SITL on the wire (see :mod:`sim.wire.modes`, :mod:`sim.vehicle.commands`, :mod:`sim.vehicle.telemetry`)."""

    name = "px4"
    autopilot = mavlink.MAV_AUTOPILOT_PX4
    capabilities = PX4_CAPABILITIES
    version = PX4_VERSION
    first_item = 0           # the first mission item flown (ArduPilot: 1, seq 0 is its home)
    legacy_requests = False  # ask for upload items with MISSION_REQUEST instead of MISSION_REQUEST_INT

    def __init__(self) -> None:
        self.mission_valid = False  # the stored mission passed the feasibility check (see mission_stored)
        self._mode_reject_text_s = -math.inf  # when "Switching to ... not available" was last sent (sim s)

    def heartbeat(self, v: PersonalityVehicle):
        """PX4's HEARTBEAT (``mavlink/streams/HEARTBEAT.hpp``): ACTIVE armed; disarmed, STANDBY only while
        its arming checks pass (``pre_flight_checks_pass``), else UNINIT: see :meth:`ready_in_mode`."""
        if v.crashed:
            status = mavlink.MAV_STATE_EMERGENCY
        elif v.armed:
            status = mavlink.MAV_STATE_ACTIVE
        else:
            status = mavlink.MAV_STATE_STANDBY if self.ready_in_mode(v) else mavlink.MAV_STATE_UNINIT
        return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_QUADROTOR, self.autopilot,
                                                 modes.base_mode(v.mode, v.armed), modes.custom_mode(v.mode), status,
                                                 HEARTBEAT_MAVLINK_VERSION)

    def mode_name(self, v: PersonalityVehicle) -> str:
        return v.mode.name

    def wire_parameters(self, table):
        """The parameters as PARAM_* messages name them (PX4: the table itself)."""
        return table

    def arm_refusal_text(self, reason: str) -> str:
        return f"Arming denied: {reason}"

    #: a mode change is announced with a STATUSTEXT "mode NAME (reason)" (this simulator's, kept for
    #: PX4; every mode change is in the event log whatever this says)
    announces_modes = True

    def mode_changed(self, v: PersonalityVehicle, mode: modes.Mode, commanded: int | None = None) -> None:
        """The vehicle entered ``mode`` (``commanded``: the mode number a command asked for)."""

    def arm_denied(self, v: PersonalityVehicle) -> str | None:
        """A refusal this autopilot adds to the simulated checks (None: none)."""
        return None

    def ready_in_mode(self, v: PersonalityVehicle) -> bool:
        """Whether the arming checks pass for the mode the vehicle is in (on the wire: STANDBY and the
        pre-arm bit of SYS_STATUS). PX4 v1.15.4 checks arming for its current mode, and Mission mode needs
        a valid mission (``auto_mission_missing``, ``modeCheck.cpp``), so a PX4 left in Mission mode when
        its mission is cleared reports UNINIT and the pre-arm bit unhealthy until it has a mission again
        or leaves the mode (seen on its SITL after a mission flight, a clear: HEARTBEAT status 0 in
        AUTO.MISSION for minutes, STANDBY at once on a switch to AUTO.LOITER)."""
        return v.arm_denied_reason() is None and (v.mode != modes.AUTO_MISSION or self.mission_valid)

    #: COMMAND_ACK result of an arm the Remote ID check refuses: the Commander answers an arming
    #: transition that is TRANSITION_DENIED with TEMPORARILY_REJECTED (``Commander.cpp``,
    #: ``VEHICLE_CMD_COMPONENT_ARM_DISARM``). (The simulator's older refusals answer DENIED.)
    remote_id_refused_result = mavlink.MAV_RESULT_TEMPORARILY_REJECTED

    def remote_id_check(self, v: PersonalityVehicle) -> tuple[str | None, bool]:
        """``(STATUSTEXT, refuses)`` of the Remote ID arming check (:meth:`sim.vehicle.remote_id.RemoteId.px4_arm_check`
        with ``COM_ARM_ODID``): the text is sent with COM_ARM_ODID 1 too, which arms anyway."""
        return v.remote_id.px4_arm_check(v.params["COM_ARM_ODID"])

    def text(self, what: str) -> str:
        """The STATUSTEXT of a plain event (``armed``, ``disarmed``)."""
        return what

    def touchdown_text(self, v: PersonalityVehicle) -> str:
        """The STATUSTEXT of a touchdown (this simulator's "landed" for PX4)."""
        return "landed"

    def land_item_touched_down(self, v: PersonalityVehicle, seq: int) -> bool:
        """A mission's NAV_LAND ``seq`` touched down; True if this autopilot does not count it done
        (PX4 does: MISSION_ITEM_REACHED, then the next item or the mission's end)."""
        return False

    def disarmed(self, v: PersonalityVehicle) -> None:
        """The vehicle has just disarmed: it holds (the simulator's AUTO.LOITER)."""
        if v.mode != modes.AUTO_LOITER:
            v.set_mode(modes.AUTO_LOITER, reason="disarmed")

    def battery_text(self, v: PersonalityVehicle, level: int, fraction: float) -> str:
        names = {1: "low", 2: "critical", 3: "emergency"}
        return f"battery {names[level]}: {fraction * 100:.0f}% remaining"

    #: telemetry rates (Hz) that differ from :data:`sim.vehicle.telemetry.DEFAULT_RATES_HZ` (PX4's): 0 is off
    stream_rates_hz: dict[str, float] = {}

    def ekf_status_report(self, v: PersonalityVehicle):
        """EKF_STATUS_REPORT (ArduPilot's dialect): PX4 sends none."""
        return None

    def mission_current(self, v: PersonalityVehicle):
        """MISSION_CURRENT as PX4 v1.15 fills it (``mavlink_mission.cpp`` ``send_mission_current``):
        ``seq``, ``total`` the number of items (UINT16_MAX without a mission) and nothing else, so
        ``mission_state`` and ``mission_mode`` are 0, as ``shared/reference/px4-v1.15.4-sitl-wire.md``
        records ("``mission_state`` is 0 (not reported) in v1.15; ``total`` = number of items")."""
        total = len(v.nav.items) or _UINT16_MAX
        return mavlink.MAVLink_mission_current_message(v.nav.current, total, 0, 0)

    def item_started(self, v: PersonalityVehicle, seq: int, command: int) -> None:
        """A mission item begins (PX4 says nothing)."""

    def item_done(self, v: PersonalityVehicle, seq: int) -> None:
        """A mission item was reached (PX4 says nothing beyond MISSION_ITEM_REACHED)."""

    #: MISSION_ITEM_REACHED is sent once when an item is reached and then once a second this many times
    #: more with the same seq (until another item is reached): "send the reached message another 10
    #: times" at the 1 Hz ``_slow_rate_limiter`` of ``MavlinkMissionManager::send``
    #: (``mavlink_mission.cpp``); ``shared/reference/px4-v1.15.4-sitl-wire.md``: "repeated: once when the
    #: item is reached and then about once a second for the next ~10 s with the same seq".
    reached_repeats = 10

    def mission_refusal(self, v: PersonalityVehicle) -> str | None:
        """Why a MISSION_COUNT is refused with NO_SPACE before the server sees it (None: it is not)."""
        return None

    plan_received_text: str | None = None  # STATUSTEXT once a mission upload is stored

    def mission_stored(self, v: PersonalityVehicle, items) -> None:
        """A mission (``items``, possibly none) was stored: PX4's navigator checks its feasibility.

        Of ``FeasibilityChecker``'s checks (``src/modules/navigator/MissionFeasibility``) the one copied
        is ``checkHorizontalDistanceToFirstWaypoint``: the first item with a position
        (``MissionBlock::item_contains_position``) must be less than ``MIS_DIST_1WP`` (900 m; 0 or less
        turns the check off) from the vehicle's current position, else the mission is invalid and
        ``mavlink_log_critical`` sends "First waypoint too far away: %dm, %d max\t" as a STATUSTEXT of
        severity CRITICAL, after the MISSION_ACK that accepted the upload (the navigator checks the
        mission it is told of). An empty mission is invalid too (its ``mission_id`` is 0).
        ``shared/reference/px4-v1.15.4-sitl-wire.md``: "a first waypoint more than MIS_DIST_1WP (900 m)
        from home gives the console warning "First waypoint too far away"". PX4 checks again when its
        home changes (``MissionBase::check_mission_valid``), which this simulator does not model.
        """
        self.mission_valid = bool(items)
        limit_m = v.params["MIS_DIST_1WP"]
        first = next((it for it in items if it.command in _POSITION_COMMANDS and it.is_global), None)
        if first is None or limit_m <= 0 or v.faults.gps_loss:
            return
        lat, lon, _ = v.host.geodetic(v.i)
        distance_m = _distance_m(lat, lon, first.x / 1e7, first.y / 1e7)
        if distance_m >= limit_m:
            self.mission_valid = False
            v.event(f"First waypoint too far away: {int(distance_m)}m, {int(limit_m)} max\t", "critical")

    def mode_unavailable(self, v: PersonalityVehicle, mode: modes.Mode) -> str | None:
        """Why DO_SET_MODE to ``mode`` is answered TEMPORARILY_REJECTED (None: it is not), as PX4 v1.15.4's
        commander answers a mode whose requirements fail: ``Commander::handle_command``
        (``VEHICLE_CMD_DO_SET_MODE``) gets false from ``_user_mode_intention.change`` and acks
        ``VEHICLE_CMD_RESULT_TEMPORARILY_REJECTED``; ``printRejectMode`` sends "Switching to %s is currently
        not available\t" (``mavlink_log_critical``) at most once a second. Mission mode needs a valid
        mission (``auto_mission_missing``, ``modeCheck.cpp``). Seen on its SITL: COMMAND_ACK result 1 and
        "Switching to Mission is currently not available". PX4 sends the text only to a sender of
        component 190 (MAV_COMP_ID_MISSIONPLANNER, what ground stations and our client are); this
        simulator sends it whoever asked. The text is "" within a second of the last one (still refused)."""
        if mode != modes.AUTO_MISSION or self.mission_valid:
            return None
        if v.host.t - self._mode_reject_text_s < 1.0:
            return ""
        self._mode_reject_text_s = v.host.t
        return "Switching to Mission is currently not available\t"

    def mission_start_refusal(self, v: PersonalityVehicle) -> str | None:
        """The STATUSTEXT with which MAV_CMD_MISSION_START is DENIED (None: it is not).

        PX4's commander denies it while ``auto_mission_missing`` (the navigator found no valid mission,
        ``missionCheck.cpp``) with ``mavlink_log_critical`` "Mission start denied! No valid mission\t"
        (``Commander::handle_command``, ``VEHICLE_CMD_MISSION_START``): COMMAND_ACK result 2, as
        ``shared/reference/px4-v1.15.4-sitl-wire.md`` records ("MISSION_START is answered COMMAND_ACK
        result 2 (DENIED: "Mission start denied! No valid mission")")."""
        return None if self.mission_valid else "Mission start denied! No valid mission\t"

    def stored_plan(self, v: PersonalityVehicle, mission_type: int, items) -> tuple | None:
        """The plan as this autopilot stores it, if that differs from what was sent (None: as sent).

        PX4 keeps a ``mission_item_s`` per item and a MISSION_REQUEST_INT download writes back the _INT
        frames (3 reads back as 6, 0 as 5, as ``shared/reference/px4-v1.15.4-sitl-wire.md`` records),
        the fields its command has and a wrapped yaw (``mavlink_mission.cpp``
        ``format_mavlink_mission_item``): the client's own rules (:func:`missions.px4_storage.stored_item`),
        so that simulator and client cannot drift apart."""
        if not items:
            return None
        return tuple(px4_storage.stored_item(replace(it, mission_type=mission_type)) for it in items)


def _distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """``get_distance_to_next_waypoint`` (PX4 lib/geo): the haversine distance on a sphere, metres."""
    phi1, phi2 = math.radians(lat1), math.radians(lat2)
    d_phi, d_lambda = phi2 - phi1, math.radians(lon2) - math.radians(lon1)
    a = math.sin(d_phi / 2) ** 2 + math.sin(d_lambda / 2) ** 2 * math.cos(phi1) * math.cos(phi2)
    return _EARTH_RADIUS_M * 2.0 * math.atan2(math.sqrt(a), math.sqrt(1.0 - a))
