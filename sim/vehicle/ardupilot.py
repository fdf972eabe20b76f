"""The ArduCopter 4.5 personality: what a ground station sees of ArduCopter SITL, on the same vehicle.

Each behaviour copied, with the ArduPilot source it comes from (ArduPilot master around Copter-4.5.7;
the recorded session is ``shared/reference/ardupilot-copter-4.5.7-wire.md``):

* **Transport**: a MAVLink TCP server per vehicle at 5760 + 10 i, one client at a time, silent until
  one connects (SITL's SERIAL0, ``libraries/AP_HAL_SITL/UART_utils`` / ``sim_vehicle.py`` instance
  ports; :mod:`sim.wire.tcp_link`), next to the UDP links ("UDP also where asked").
* **Identity**: HEARTBEAT ``type`` 2, ``autopilot`` 3 (ARDUPILOTMEGA), ``custom_mode`` the ArduCopter
  mode number, named by pymavlink's own table (``mavutil.mode_mapping_acm``); ``base_mode`` CUSTOM (1)
  | STABILIZE (16) | MANUAL_INPUT (64), + GUIDED_ENABLED (8) while the position controller runs
  (GUIDED, AUTO, LOITER, RTL, LAND, POSHOLD, BRAKE), + SAFETY_ARMED (128): 81 / 89 / 217 as recorded
  (``ArduCopter/GCS_Mavlink.cpp`` ``GCS_MAVLINK_Copter::base_mode``). ``system_status`` 3 on the
  ground, 4 flying (``vehicle_system_status``). AUTOPILOT_VERSION 4.5.7 without
  PARAM_ENCODE_BYTEWISE (ArduPilot sends parameters C-cast, ``GCS_Param.cpp``).
* **Modes** (``ArduCopter/mode.h`` numbers): STABILIZE 0 at boot; DO_SET_MODE ``param2`` is the mode
  number (``GCS_MAVLINK::handle_command_do_set_mode``). GUIDED and LOITER hold, AUTO runs the mission,
  RTL 6, LAND 9, BRAKE 17 and POSHOLD 16 hold; STABILIZE / ALT_HOLD hold too (a simulator has no
  sticks). A finished mission stays in AUTO (``ModeAuto::exit_mission`` loiters), a take-off in GUIDED
  stays GUIDED, a disarm keeps the mode. A mode change that succeeds sends no STATUSTEXT
  (``Copter::set_mode`` only announces a refusal), so none of ours goes out either.
* **AUTO refused armed on the ground unless the mission starts with a take-off**: "Auto: Missing
  Takeoff Cmd" (``ArduCopter/mode_auto.cpp`` ``ModeAuto::init``, ``AP_Mission::starts_with_takeoff_cmd``).
* **Arming is refused in AUTO** (and in RTL and LAND): "Arm: AUTO mode not armable"
  (``ArduCopter/AP_Arming_Copter.cpp`` ``mandatory_checks``: ``flightmode->allows_arming``).
  "Arming motors" / "Disarming motors" (``AP_Arming::arm`` / ``disarm``).
* **A mission on the ground needs MAV_CMD_MISSION_START**: AUTO entered armed on the ground waits
  (``ModeAuto`` with ``auto_armed`` false); MISSION_START switches to AUTO and starts
  (``GCS_MAVLINK_Copter::handle_command_mission_start``). NAV_TAKEOFF ``param7`` is metres above
  home (``handle_command_nav_takeoff``; NaN: the default take-off altitude).
* **Mission storage**: seq 0 is the vehicle's home, whatever was sent there, read back in frame 0 with
  its AMSL altitude (``AP_Mission::read_cmd_from_storage`` index 0); flying starts at seq 1 and
  MISSION_CURRENT's ``total`` leaves the home out. Each item is stored as ``mavlink_int_to_mission_cmd``
  packs it (``libraries/AP_Mission/AP_Mission.cpp``): parameters a command does not keep read back
  as 0 (a NaN take-off yaw reads 0.0), frames 0/2/5 as 0, 3/6 as 3, 10/11 as 10, altitudes to the
  centimetre, and a command with no position (RTL, DO_CHANGE_SPEED, DO_GRIPPER, DO_JUMP) in frame 0 at
  0, 0, 0; fence items in frame 0 with z 0, rally points in frame 3 in whole metres
  (``MissionItemProtocol_Fence`` / ``_Rally``). The rules are
  :func:`missions.ardupilot_storage.stored_item`, the same the client's verify step uses (one table,
  cited there), so simulator and client cannot drift apart.
* **Upload**: items are asked for with MISSION_REQUEST (id 40), not MISSION_REQUEST_INT, as 4.5 does
  (``MissionItemProtocol::queued_request_send``); the end is "Flight plan received"
  (``MissionItemProtocol_Waypoints::complete``). **Before its storage is up** (the first
  :data:`BOOT_S` seconds, "ArduPilot Ready" at 2.2 s in the recording) MISSION_COUNT is answered with
  MISSION_ACK NO_SPACE and "Only 0 items are supported" (``MissionItemProtocol::handle_mission_count``).
* **A mission that ends with NAV_LAND** is not reported done: once landed the vehicle disarms
  (:data:`LAND_DISARM_S`), no MISSION_ITEM_REACHED for the LAND item, and the disarm resets the mission,
  which in AUTO starts again at item 1 at once ("Mission: 1 Takeoff", MISSION_CURRENT seq 1 ACTIVE),
  disarmed (``ModeAuto::verify_land``, ``AP_Arming_Copter::disarm``; the recording's part "A mission that
  ends with NAV_LAND"). A touchdown says "SIM Hit ground at %f m/s" (SITL's ``SIM_Aircraft.cpp``).
* **Mission progress**: "Mission: N Takeoff" as an item starts (``AP_Mission::start_command``),
  then MISSION_CURRENT with its seq; as it is done MISSION_ITEM_REACHED, once (``ModeAuto::verify_command``
  calls ``GCS::send_mission_item_reached_message``; PX4 repeats it, ArduPilot does not), then
  "Reached command #N" (``ModeAuto::verify_nav_wp`` and the other verify functions): the order the
  recording shows ("per item MISSION_ITEM_REACHED seq, STATUSTEXT "Reached command #N" and "Mission: N+1
  WP" (or "RTL"), and MISSION_CURRENT with the new seq").
* **Battery failsafe**: "Battery 1 is low 14.80V used 4020 mAh" / "... is critical ..."
  (``libraries/AP_BattMonitor/AP_BattMonitor.cpp`` ``check_failsafes``).
* **Parameters** by ArduPilot's names and units (:data:`PARAMETERS`: WPNAV_SPEED cm/s, RTL_ALT cm,
  BATT_CAPACITY mAh, ...), mapped onto the simulator's; sent as REAL32 (C-cast), as ArduPilot does.
* **Streams**: no EXTENDED_SYS_STATE unless asked for with SET_MESSAGE_INTERVAL (ArduPilot streams
  it only on request); EKF_STATUS_REPORT at 4 Hz with the flags of EKF3 navigating on GPS
  (:meth:`ArduCopter.ekf_status_report`), which ground stations wait for before they arm.
"""

from __future__ import annotations

from dataclasses import replace

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega
from pymavlink.dialects.v20 import common as mavlink

from missions.ardupilot_storage import stored_item
from missions.items import MissionItem
from sim.vehicle.navigator import NAV_COMMANDS
from sim.vehicle.personality import HEARTBEAT_MAVLINK_VERSION, PX4_CAPABILITIES, PersonalityVehicle, Px4
from sim.wire import modes
from sim.wire.params import REAL32

__all__ = ["ArduCopter", "WireParameters", "PARAMETERS", "BOOT_S", "COPTER_MODES"]

#: ArduCopter's mode numbers and names, from pymavlink (not a copy of our own)
COPTER_MODES: dict[int, str] = mavutil.mode_mapping_acm
STABILIZE = ardupilotmega.COPTER_MODE_STABILIZE
ALT_HOLD = ardupilotmega.COPTER_MODE_ALT_HOLD
AUTO = ardupilotmega.COPTER_MODE_AUTO
GUIDED = ardupilotmega.COPTER_MODE_GUIDED
LOITER = ardupilotmega.COPTER_MODE_LOITER
RTL = ardupilotmega.COPTER_MODE_RTL
LAND = ardupilotmega.COPTER_MODE_LAND
POSHOLD = ardupilotmega.COPTER_MODE_POSHOLD
BRAKE = ardupilotmega.COPTER_MODE_BRAKE
_HOLDING = {STABILIZE, ALT_HOLD, GUIDED, LOITER, POSHOLD, BRAKE}
_POSITION_CONTROL = {AUTO, GUIDED, LOITER, RTL, LAND, POSHOLD, BRAKE}
_NOT_ARMABLE = {AUTO, RTL, LAND}
BOOT_S = 2.2
#: seconds from the touchdown of a mission's last NAV_LAND to the disarm: "Disarming motors ... about
#: 0.5 s later" in the recording (``ModeAuto::verify_land`` waits for the land detector and the motors'
#: spool-down, then disarms)
LAND_DISARM_S = 0.5
_VERSION = (4 << 24) | (5 << 16) | (7 << 8) | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL

#: EKF_STATUS_REPORT flags of EKF3 navigating on GPS (``NavEKF3_core::updateFilterStatus`` into
#: ``send_status_report``): ATTITUDE | VELOCITY_HORIZ | VELOCITY_VERT | POS_HORIZ_REL | POS_HORIZ_ABS |
#: POS_VERT_ABS | PRED_POS_HORIZ_REL | PRED_POS_HORIZ_ABS = 831. POS_VERT_AGL (64) needs a terrain height
#: estimate (``gndOffsetValid``: a range finder or optical flow), which SITL's default copter has not.
EKF_FLAGS_GPS = (ardupilotmega.EKF_ATTITUDE | ardupilotmega.EKF_VELOCITY_HORIZ | ardupilotmega.EKF_VELOCITY_VERT
                 | ardupilotmega.EKF_POS_HORIZ_REL | ardupilotmega.EKF_POS_HORIZ_ABS | ardupilotmega.EKF_POS_VERT_ABS
                 | ardupilotmega.EKF_PRED_POS_HORIZ_REL | ardupilotmega.EKF_PRED_POS_HORIZ_ABS)
#: ... and without GPS (``AID_NONE``, as before "EKF3 IMU0 is using GPS" at boot): attitude, velocities
#: (from the constant position it fuses and the barometer), POS_VERT_ABS and CONST_POS_MODE (128) = 167
EKF_FLAGS_NO_GPS = (ardupilotmega.EKF_ATTITUDE | ardupilotmega.EKF_VELOCITY_HORIZ | ardupilotmega.EKF_VELOCITY_VERT
                    | ardupilotmega.EKF_POS_VERT_ABS | ardupilotmega.EKF_CONST_POS_MODE)

#: ArduPilot name -> (the simulator's parameter, ArduPilot units per simulator unit)
PARAMETERS: dict[str, tuple[str, float]] = {
    "SYSID_THISMAV": ("MAV_SYS_ID", 1.0),
    "WPNAV_SPEED": ("MPC_XY_CRUISE", 100.0),      # cm/s
    "WPNAV_SPEED_UP": ("MPC_Z_VEL_MAX_UP", 100.0),  # cm/s
    "WPNAV_SPEED_DN": ("MPC_Z_VEL_MAX_DN", 100.0),  # cm/s
    "WPNAV_ACCEL": ("MPC_ACC_HOR", 100.0),        # cm/s/s
    "WPNAV_RADIUS": ("NAV_ACC_RAD", 100.0),       # cm
    "LAND_SPEED": ("MPC_LAND_SPEED", 100.0),      # cm/s
    "RTL_ALT": ("RTL_RETURN_ALT", 100.0),         # cm
    "PILOT_TKOFF_ALT": ("MIS_TAKEOFF_ALT", 100.0),  # cm
    "DISARM_DELAY": ("COM_DISARM_LAND", 1.0),     # s
    "BATT_CAPACITY": ("BAT1_CAPACITY", 1.0),      # mAh
    "DID_ENABLE": ("SIM_ODID_EN", 1.0),           # AP_OpenDroneID: send OPEN_DRONE_ID (ours: 1, ArduPilot's 0)
    "DID_OPTIONS": ("SIM_ODID_OPT", 1.0),         # bit 0 EnforcePreArmChecks (ArduPilot's default 0)
    "MIS_TOTAL_MAX": ("MIS_MAX_ITEMS", 1.0),      # this simulator's storage (not an ArduPilot name)
    "SIM_HOVER_W": ("SIM_HOVER_W", 1.0),
    "SIM_J_PER_M": ("SIM_J_PER_M", 1.0),
    "SIM_GRAB_RAD": ("SIM_GRAB_RAD", 1.0),
    "SIM_GRAB_ALT": ("SIM_GRAB_ALT", 1.0),
}

_ITEM_NAMES = {16: "WP", 17: "LoitUnlim", 19: "LoitTime", 20: "RTL", 21: "Land", 22: "Takeoff",
               177: "Jump", 178: "ChangeSpeed", 211: "Gripper"}


def _starts_with_takeoff(items) -> bool:
    """``AP_Mission::starts_with_takeoff_cmd``: the first navigation command after the home (DO_ and
    CONDITION_ commands, ids >= 95, and NAV_DELAY skipped; at most 16 looked at) is a take-off."""
    for item in items[1:17]:
        if item.command >= mavlink.MAV_CMD_NAV_LAST or item.command == mavlink.MAV_CMD_NAV_DELAY:
            continue
        return item.command in (mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_TAKEOFF_LOCAL)
    return False


class WireParameters:
    """The vehicle's parameters under ArduPilot's names and units (the interface of
    :class:`~sim.wire.params.ParameterTable` that the inbox uses)."""

    def __init__(self, table) -> None:
        self.table = table
        self._names = list(PARAMETERS)

    def __iter__(self):
        return iter(self._names)

    def __contains__(self, name: str) -> bool:
        return name in PARAMETERS

    def __len__(self) -> int:
        return len(self._names)

    def __getitem__(self, name: str) -> float:
        inner, scale = PARAMETERS[name]
        return self.table[inner] * scale

    def index(self, name: str) -> int:
        return self._names.index(name)

    def by_index(self, i: int) -> str | None:
        return self._names[i] if 0 <= i < len(self._names) else None

    def type_of(self, name: str) -> int:
        return REAL32

    def set(self, name: str, value: float) -> float:
        inner, scale = PARAMETERS[name]
        return self.table.set(inner, float(value) / scale) * scale


class ArduCopter(Px4):
    """ArduCopter 4.5 on the wire (see the module docstring for every behaviour and its source)."""

    name = "ardupilot"
    autopilot = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    capabilities = PX4_CAPABILITIES & ~16  # no PARAM_ENCODE_BYTEWISE: ArduPilot casts
    version = _VERSION
    first_item = 1
    legacy_requests = True
    plan_received_text = "Flight plan received"
    #: EXTENDED_SYS_STATE only when asked for (SET_MESSAGE_INTERVAL); EKF_STATUS_REPORT at about 4 Hz,
    #: as the recording lists it (with REQUEST_DATA_STREAM all at 4 Hz, which we do not read: this is our
    #: default)
    stream_rates_hz = {"EXTENDED_SYS_STATE": 0.0, "EKF_STATUS_REPORT": 4.0}

    #: ArduCopter sends no STATUSTEXT when a mode change succeeds (``Copter::set_mode`` speaks only of a
    #: refusal; the GCS reads HEARTBEAT's custom_mode), as the recording shows: "Set GUIDED: ... ACK 0,
    #: HEARTBEAT custom_mode 4", and AUTO followed by "Mission: 1 Takeoff" only.
    announces_modes = False

    def wire_parameters(self, table) -> WireParameters:
        return WireParameters(table)

    def arm_refusal_text(self, reason: str) -> str:
        return f"Arm: {reason}"

    def heartbeat(self, v: PersonalityVehicle):
        wire = v.wire_mode
        base = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
                | mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
                | (mavlink.MAV_MODE_FLAG_GUIDED_ENABLED if wire in _POSITION_CONTROL else 0)
                | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if v.armed else 0))
        status = mavlink.MAV_STATE_EMERGENCY if v.crashed else (
            mavlink.MAV_STATE_ACTIVE if v.armed and v.airborne else mavlink.MAV_STATE_STANDBY)
        return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_QUADROTOR, self.autopilot, base, wire, status,
                                                 HEARTBEAT_MAVLINK_VERSION)

    def mode_name(self, v: PersonalityVehicle) -> str:
        return COPTER_MODES.get(v.wire_mode, f"Mode({v.wire_mode})")

    def mode_changed(self, v: PersonalityVehicle, mode: modes.Mode, commanded: int | None = None) -> None:
        if commanded is not None:
            v.wire_mode = commanded
        elif mode == modes.AUTO_RTL:
            v.wire_mode = RTL
        elif mode == modes.AUTO_LAND:
            v.wire_mode = LAND
        elif mode == modes.AUTO_MISSION:
            v.wire_mode = AUTO
        # a hold (take-off done, mission finished, disarmed) keeps the mode ArduCopter was in

    def set_mode(self, v: PersonalityVehicle, number: int) -> bool:
        """DO_SET_MODE with an ArduCopter mode number; False if refused."""
        if v.crashed or number not in COPTER_MODES:
            return False
        if number == AUTO:
            if not v.nav.items or len(v.nav.items) <= self.first_item:
                v.event("Mode change to AUTO failed: no mission", "warning")
                return False
            if v.armed and not v.airborne and not _starts_with_takeoff(v.nav.items):
                v.event("Auto: Missing Takeoff Cmd", "critical")
                return False
            if v.armed and v.airborne:
                v.set_mode(modes.AUTO_MISSION, commanded=AUTO)
            else:  # on the ground AUTO waits for MISSION_START (ArduCopter's auto_armed)
                v.set_mode(modes.AUTO_LOITER, commanded=AUTO)
            return True
        if number == RTL:
            v.set_mode(modes.AUTO_RTL, commanded=RTL)
        elif number == LAND:
            v.set_mode(modes.AUTO_LAND, commanded=LAND)
        elif number in _HOLDING:
            v.set_mode(modes.AUTO_LOITER, commanded=number)
        else:
            return False
        return True

    def arm_denied(self, v: PersonalityVehicle) -> str | None:
        if v.wire_mode in _NOT_ARMABLE:
            return f"{self.mode_name(v)} mode not armable"
        return None

    #: ``GCS_MAVLINK::handle_command_component_arm_disarm`` answers an arm that ``AP_Arming::arm`` refuses
    #: with MAV_RESULT_FAILED
    remote_id_refused_result = mavlink.MAV_RESULT_FAILED

    def remote_id_check(self, v: PersonalityVehicle) -> tuple[str | None, bool]:
        """``AP_Arming::opendroneid_checks``: "Arm: OpenDroneID: <reason>" when
        :meth:`sim.vehicle.remote_id.RemoteId.ardupilot_arm_check` (``DID_OPTIONS`` bit 0) fails."""
        reason = v.remote_id.ardupilot_arm_check(v.params["SIM_ODID_OPT"], v.host.t)
        return (None, False) if reason is None else (self.arm_refusal_text(f"OpenDroneID: {reason}"), True)

    def text(self, what: str) -> str:
        return {"armed": "Arming motors", "disarmed": "Disarming motors",
                "disarmed (landed)": "Disarming motors"}.get(what, what)

    def touchdown_text(self, v: PersonalityVehicle) -> str:
        """SITL's physics says "SIM Hit ground at %f m/s" with the descent speed (``SIM_Aircraft.cpp``;
        "SIM Hit ground at 0.478990 m/s" in issue 22's run): ours is the land speed."""
        return f"SIM Hit ground at {v.params['MPC_LAND_SPEED']:f} m/s"

    def land_item_touched_down(self, v: PersonalityVehicle, seq: int) -> bool:
        """A mission that ends with NAV_LAND: ``ModeAuto::verify_land`` disarms once landed and returns
        false, "This leaves mission state machine in the current NAV_LAND mission item. After disarming
        the mission will reset" (``mode_auto.cpp``): no MISSION_ITEM_REACHED and no "Reached command" for
        the LAND item, "Disarming motors" :data:`LAND_DISARM_S` after the touchdown, then the reset of
        :meth:`disarmed`, as the recording's "A mission that ends with NAV_LAND (21)" shows.

        A NAV_LAND with navigation items after it is counted done and the mission goes on, which
        ArduCopter does only with ``MIS_OPTIONS`` "continue after land" and a take-off next
        (``AP_Mission::continue_after_land_check_for_takeoff``); by default it stops there as well.
        """
        if any(it.command in NAV_COMMANDS for it in v.nav.items[seq + 1:]):
            return False

        def disarm() -> None:
            if v.armed and not v.airborne:
                v.disarm(reason="disarmed (landed)")

        v.host.schedule(LAND_DISARM_S, disarm, v.i)
        return True

    def disarmed(self, v: PersonalityVehicle) -> None:
        """``AP_Arming_Copter::disarm`` resets the mission (``AP_Mission::reset``: no command loaded,
        jump counters cleared). In AUTO with the mission running, ``ModeAuto::run``'s ``mission.update``
        starts it again at once from its first command, disarmed on the ground: "Mission: 1 Takeoff" and
        MISSION_CURRENT seq 1 with mission_state 3 (ACTIVE), as recorded; the mode stays AUTO. After a
        disarm in another mode the mission is left as it was (ArduCopter's MISSION_CURRENT would then
        say seq 0, ``get_current_nav_index`` of no command: not modelled)."""
        if v.mode == modes.AUTO_MISSION and v.nav.state == mavlink.MISSION_STATE_ACTIVE and v.nav.items:
            v.nav.restart()
        else:
            super().disarmed(v)

    def battery_text(self, v: PersonalityVehicle, level: int, fraction: float) -> str:
        b = v.batteries
        used_mah = (b.capacity[v.i] - b.energy[v.i]) / (b.n_cells[v.i] * 3.7 * 3.6)
        kind = "low" if level == 1 else "critical"
        return f"Battery 1 is {kind} {b.voltage()[v.i]:.2f}V used {used_mah:.0f} mAh"

    def ekf_status_report(self, v: PersonalityVehicle):
        """EKF_STATUS_REPORT, which ground stations read before arming an ArduPilot (a GCS's "EKF" check:
        an absolute horizontal position and no constant-position mode): :data:`EKF_FLAGS_GPS` with a GPS
        fix, :data:`EKF_FLAGS_NO_GPS` without. The variances are the EKF's innovation test ratios; a
        simulator's sensors never disagree with its state, so they are 0. The recording lists the
        message among ArduCopter's telemetry at about 4 Hz but not its fields: the flags are the source's."""
        flags = EKF_FLAGS_NO_GPS if v.faults.gps_loss else EKF_FLAGS_GPS
        return ardupilotmega.MAVLink_ekf_status_report_message(flags, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def mission_current(self, v: PersonalityVehicle):
        """MISSION_CURRENT with ``total`` the items but the home and ``mission_state`` ACTIVE while
        flying, COMPLETE after the last item, as recorded (``GCS_MAVLINK::send_mission_current``)."""
        mission_mode = 1 if v.mode == modes.AUTO_MISSION else 2
        return mavlink.MAVLink_mission_current_message(v.nav.current, max(0, len(v.nav.items) - 1),
                                                       v.mission_state(), mission_mode)

    def item_started(self, v: PersonalityVehicle, seq: int, command: int) -> None:
        v.event(f"Mission: {seq} {_ITEM_NAMES.get(command, command)}")

    def item_done(self, v: PersonalityVehicle, seq: int) -> None:
        v.event(f"Reached command #{seq}")

    #: MISSION_ITEM_REACHED once per item: ``GCS::send_mission_item_reached_message`` queues it once on
    #: each channel (``GCS_Common.cpp``), and the recording shows one per item.
    reached_repeats = 0

    def mission_refusal(self, v: PersonalityVehicle) -> str | None:
        return "Only 0 items are supported" if v.host.t < BOOT_S else None

    def mission_stored(self, v: PersonalityVehicle, items) -> None:
        """ArduCopter checks no distance to the first waypoint (PX4's MIS_DIST_1WP has no counterpart)."""

    def mission_start_refusal(self, v: PersonalityVehicle) -> str | None:
        return None

    def stored_plan(self, v: PersonalityVehicle, mission_type: int, items) -> tuple | None:
        if not items:
            return None
        if mission_type != 0:  # fence and rally stores (see missions.ardupilot_storage)
            return tuple(stored_item(replace(it, mission_type=mission_type)) for it in items)
        lat, lon, alt = v.home_geo
        home = MissionItem(0, 0, 16, x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=float(alt),
                           current=0, autocontinue=1)
        return (home, *(stored_item(it) for it in items[1:]))
