"""A simulated vehicle's Remote ID: the OPEN_DRONE_ID messages its autopilot and broadcast module send.

:class:`RemoteId` is one vehicle's Remote ID, composed into :class:`~sim.vehicle.vehicle.Vehicle` (it owns its
state: the serial number, the module's health, the last OPEN_DRONE_ID_SYSTEM / OPERATOR_ID received
from the ground, when each message is due). It is sans-I/O: :meth:`RemoteId.due` is given the
simulated time and a :class:`RemoteIdState` of the vehicle and returns the messages due, as
``(component id, pymavlink message)``; the vehicle puts them on its links. Units: degrees, metres
(AMSL or above take-off as the field says), m/s with ENU axes, simulated seconds.

What each autopilot sends, copied from its source:

* **PX4** (v1.14/v1.15, ``docs/en/peripherals/remote_id.md`` "Implementation": "PX4 v1.14 streams these
  messages by default ... OPEN_DRONE_ID_LOCATION (1 Hz) ... OPEN_DRONE_ID_SYSTEM (1 Hz)", BASIC_ID "can
  be streamed on request (using MAV_CMD_SET_MESSAGE_INTERVAL)"). LOCATION is
  ``src/modules/mavlink/streams/OPEN_DRONE_ID_LOCATION.hpp`` ``send()``: status GROUND / AIRBORNE from the
  land detector, EMERGENCY when armed in a failsafe (here: crashed, or airborne without a GPS fix);
  direction from the GPS velocity (36100 unknown), horizontal speed clamped to 25425 cm/s, vertical
  (up) to +-6200 cm/s; latitude/longitude with a 2D fix, ``altitude_geodetic`` rounded to the metre
  with a 3D fix; ``altitude_barometric`` the barometer's altitude (here the AMSL altitude) with
  ``barometer_accuracy`` UNKNOWN ("We just don't without calibration"); ``height`` above home with
  ``height_reference`` OVER_TAKEOFF; ``timestamp`` the UTC seconds into the hour. SYSTEM is
  ``OPEN_DRONE_ID_SYSTEM.hpp``: the operator at the vehicle's home (``operator_location_type`` TAKEOFF;
  the docs: "Implementation assumes operator is located at vehicle home position (does not yet support
  getting operator position from GCS)"), area count 1, radius 0, ceiling and floor -1000,
  classification, category and class UNDECLARED, the timestamp in seconds since 2019-01-01. BASIC_ID
  is ``OPEN_DRONE_ID_BASIC_ID.hpp``: id type SERIAL_NUMBER, ``ua_type`` HELICOPTER_OR_MULTIROTOR for a
  quadrotor (``odidTypeForMavType``); PX4 fills the board's GUID, "TODO ... needs to be ANSI/CTA-2063
  format" - ours is in that format (:func:`serial_number`). OPERATOR_ID is ``OPEN_DRONE_ID_OPERATOR_ID.hpp``
  (PX4 main): the operator id the ground sent (uORB ``open_drone_id_operator_id``), relayed; the rate
  is not in the stream, 1 Hz is ours. PX4 does not relay the ground's SYSTEM (the docs, above).
* **ArduPilot** (``libraries/AP_OpenDroneID/AP_OpenDroneID.cpp``): ``send_dynamic_out`` sends LOCATION
  and SYSTEM_UPDATE every ``_mavlink_dynamic_period_ms`` (1000, ``AP_OpenDroneID.h``);
  ``send_static_out`` sends BASIC_ID, SYSTEM, SELF_ID and OPERATOR_ID in turn, one every
  ``_mavlink_static_period_ms / 4`` (3000 / 4 = 750 ms), so each every 3 s. ``send_location_message``:
  status AIRBORNE when armed else GROUND, EMERGENCY when crashed or armed without a 3D fix; direction
  from the ground-speed vector; ``height`` above the take-off location while armed, else 0; the
  timestamp accuracy 1.0 s; ``barometer_accuracy`` UNKNOWN (``DID_BARO_ACC`` -1). BASIC_ID, SYSTEM and
  OPERATOR_ID are "filled in by the GCS" (``handle_msg``); the BASIC_ID here is the vehicle's own
  serial number, as ArduPilot's ``DID_UAS_ID`` persistent parameter gives it
  (``load_UAS_ID_from_persistent_memory``). Our choice: SYSTEM, SYSTEM_UPDATE and OPERATOR_ID are sent
  only once the ground has sent them (ArduPilot would send them zero-filled; a SYSTEM of zeros puts the
  operator at 0 N 0 E on a display). SELF_ID is not simulated (its slot stays empty).
* **Accuracies** (both): the ASTM F3411 bounds of ArduPilot's ``create_enum_horizontal_accuracy`` /
  ``_vertical_`` / ``_speed_``: the simulated GPS's eph 0.8 m and epv 1.2 m (``GPS_RAW_INT``) give
  HOR_ACC_1_METER and VER_ACC_3_METER; the simulator has no speed variance, 0.5 m/s is ours
  (SPEED_ACC_1_METERS_PER_SECOND); the timestamp accuracy is PX4's ``odidTimeForElapsed`` of a sample
  of this tick (TIME_ACC_0_1_SECOND) and ArduPilot's 1.0 s (TIME_ACC_1_0_SECOND).
* **The broadcast module** (component ``MAV_COMP_ID_ODID_TXRX_1``, 236) sends OPEN_DRONE_ID_ARM_STATUS
  at 1 Hz: GOOD_TO_ARM while healthy, PRE_ARM_FAIL_GENERIC with :data:`FAILURE_TEXT` once the fault
  ``remote_id_failure`` is on. PX4 forwards it to the ground when its port has ``MAV_1_FORWARD`` (the
  PX4 docs' set-up), ArduPilot's ``handle_msg`` takes it from the module's channel, and QGroundControl
  reads it from component 236 (``src/Vehicle/RemoteIDManager.cc`` ``_handleArmStatus``). The module's
  own HEARTBEAT (MAV_TYPE_ODID) is not put on the wire: clients that take the first HEARTBEAT of a
  system for the autopilot's would read it as the vehicle's; its health is :attr:`RemoteId.healthy`.

Every message goes out on every link of the vehicle (ArduPilot sends its messages to ``DID_MAVPORT``
only: SITL with ``DID_MAVPORT`` 0 sends them on the link ground stations use, as here). A
SET_MESSAGE_INTERVAL for an OPEN_DRONE_ID message changes it for all links (PX4 only; ArduPilot's are
not streams).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

__all__ = ["RemoteId", "RemoteIdState", "serial_number", "FAILURE_TEXT", "MESSAGE_IDS", "ARM_STATUS_MAX_AGE_S",
           "MODULE_COMPONENT"]

#: the broadcast module's component id
MODULE_COMPONENT = mavlink.MAV_COMP_ID_ODID_TXRX_1
AUTOPILOT_COMPONENT = mavlink.MAV_COMP_ID_AUTOPILOT1
#: the ARM_STATUS error text of a failed module (ours: a real module names its own fault)
FAILURE_TEXT = "transmitter failure"
#: ArduPilot's ``pre_arm_check``: ARM_STATUS and SYSTEM older than this (``max_age_ms`` 3000) fail it
ARM_STATUS_MAX_AGE_S = 3.0
#: the manufacturer code of our serial numbers (ANSI/CTA-2063-A: four characters of 0-9 and A-Z
#: without I and O; a real one is assigned by ICAO, this one is ours and assigned to nobody)
MANUFACTURER_CODE = "SKYR"
#: message id -> name of the OPEN_DRONE_ID messages a vehicle sends
MESSAGE_IDS: dict[int, str] = {
    mavlink.MAVLINK_MSG_ID_OPEN_DRONE_ID_BASIC_ID: "OPEN_DRONE_ID_BASIC_ID",
    mavlink.MAVLINK_MSG_ID_OPEN_DRONE_ID_LOCATION: "OPEN_DRONE_ID_LOCATION",
    mavlink.MAVLINK_MSG_ID_OPEN_DRONE_ID_SYSTEM: "OPEN_DRONE_ID_SYSTEM",
    mavlink.MAVLINK_MSG_ID_OPEN_DRONE_ID_OPERATOR_ID: "OPEN_DRONE_ID_OPERATOR_ID",
    mavlink.MAVLINK_MSG_ID_OPEN_DRONE_ID_SYSTEM_UPDATE: "OPEN_DRONE_ID_SYSTEM_UPDATE",
    mavlink.MAVLINK_MSG_ID_OPEN_DRONE_ID_ARM_STATUS: "OPEN_DRONE_ID_ARM_STATUS",
}
_NO_MAC = [0] * 20
_UTC_2019_S = 1_546_300_800  # 2019-01-01T00:00:00Z, the SYSTEM timestamp's epoch
_GPS_EPH_M, _GPS_EPV_M, _SPEED_ACC_MPS = 0.8, 1.2, 0.5  # the simulated GPS (sim.vehicle.telemetry GPS_RAW_INT)

#: seconds between messages, and the first one's offset from the start, per autopilot (0: only on request)
_SCHEDULES: dict[str, dict[str, tuple[float, float]]] = {
    "px4": {"OPEN_DRONE_ID_LOCATION": (1.0, 0.0), "OPEN_DRONE_ID_SYSTEM": (1.0, 0.0),
            "OPEN_DRONE_ID_BASIC_ID": (0.0, 0.0), "OPEN_DRONE_ID_OPERATOR_ID": (1.0, 0.0),
            "OPEN_DRONE_ID_ARM_STATUS": (1.0, 0.0)},
    "ardupilot": {"OPEN_DRONE_ID_LOCATION": (1.0, 0.0), "OPEN_DRONE_ID_SYSTEM_UPDATE": (1.0, 0.0),
                  "OPEN_DRONE_ID_BASIC_ID": (3.0, 0.0), "OPEN_DRONE_ID_SYSTEM": (3.0, 0.75),
                  "OPEN_DRONE_ID_OPERATOR_ID": (3.0, 2.25), "OPEN_DRONE_ID_ARM_STATUS": (1.0, 0.0)},
}


def serial_number(index: int) -> str:
    """The ANSI/CTA-2063-A serial number of global vehicle ``index`` (0-based): the manufacturer code,
    one hexadecimal character giving the length of the rest, and the rest (seven digits).

    >>> serial_number(41)
    'SKYR70000041'
    """
    rest = f"{int(index):07d}"
    return f"{MANUFACTURER_CODE}{len(rest):X}{rest}"


@dataclass(frozen=True)
class RemoteIdState:
    """What the Remote ID reads of its vehicle now: ``utc_s`` Unix seconds; ``lat``/``lon`` degrees,
    ``alt_m`` metres AMSL, ``home_alt_m`` the home's (take-off) altitude AMSL; ``vel_enu`` m/s east,
    north, up; ``gps_fix`` a 3D fix; ``emergency`` crashed (or in a failsafe)."""

    utc_s: float
    lat: float
    lon: float
    alt_m: float
    home_lat: float
    home_lon: float
    home_alt_m: float
    vel_enu: tuple[float, float, float]
    airborne: bool
    armed: bool
    gps_fix: bool
    emergency: bool


class RemoteId:
    """One vehicle's Remote ID (module docstring). ``family`` "px4" or "ardupilot"; ``serial`` its
    serial number (:func:`serial_number`); ``ua_type`` MAV_ODID_UA_TYPE; ``enabled`` False: no
    OPEN_DRONE_ID message at all (ArduPilot ``DID_ENABLE`` 0, or no module fitted)."""

    def __init__(self, family: str, serial: str, *, ua_type: int = mavlink.MAV_ODID_UA_TYPE_HELICOPTER_OR_MULTIROTOR,
                 enabled: bool = True, start_s: float = 0.0) -> None:
        if family not in _SCHEDULES:
            raise ValueError(f"no Remote ID behaviour for autopilot {family!r}")
        self.family = family
        self.serial = serial
        self.ua_type = int(ua_type)
        self.enabled = enabled
        self.healthy = True
        self.system_rx = None       # the last OPEN_DRONE_ID_SYSTEM from the ground
        self.system_rx_s = -math.inf
        self.operator_id_rx = None  # the last OPEN_DRONE_ID_OPERATOR_ID from the ground
        self._interval = {name: period for name, (period, _) in _SCHEDULES[family].items()}
        self._next = {name: (start_s + offset if period > 0 else math.inf)
                      for name, (period, offset) in _SCHEDULES[family].items()}

    # ---- configuration and input --------------------------------------------------------------------
    @property
    def takes_intervals(self) -> bool:
        """PX4 streams its OPEN_DRONE_ID messages (SET_MESSAGE_INTERVAL works); ArduPilot's are not streams."""
        return self.family == "px4"

    def set_interval(self, name: str, interval_s: float | None, now_s: float) -> bool:
        """``name`` every ``interval_s`` seconds (0 off, None the default), the first now; False if this
        vehicle does not stream ``name``."""
        if not self.takes_intervals or name not in self._interval or name == "OPEN_DRONE_ID_ARM_STATUS":
            return False
        period = _SCHEDULES[self.family][name][0] if interval_s is None else max(0.0, float(interval_s))
        self._interval[name] = period
        self._next[name] = now_s if period > 0 else math.inf
        return True

    def delay(self, seconds: float) -> None:
        """Every message's next time ``seconds`` later: the swarm puts them on its streams' phase, so that
        they go out in the datagrams of the 1 Hz telemetry rather than in datagrams of their own."""
        self._next = {name: when + seconds for name, when in self._next.items()}

    def set_failed(self, failed: bool) -> None:
        """The fault ``remote_id_failure``: the module reports PRE_ARM_FAIL_GENERIC (or recovers)."""
        self.healthy = not failed

    def handle(self, msg, now_s: float) -> None:
        """An OPEN_DRONE_ID message from the ground (SYSTEM, SYSTEM_UPDATE, OPERATOR_ID); others ignored."""
        kind = msg.get_type()
        if kind == "OPEN_DRONE_ID_SYSTEM":
            self.system_rx, self.system_rx_s = msg, now_s
        elif kind == "OPEN_DRONE_ID_SYSTEM_UPDATE" and self.system_rx is not None:
            s = self.system_rx  # ArduPilot's handle_msg: the update's position and time into the SYSTEM kept
            self.system_rx = mavlink.MAVLink_open_drone_id_system_message(
                s.target_system, s.target_component, list(s.id_or_mac), s.operator_location_type,
                s.classification_type, msg.operator_latitude, msg.operator_longitude, s.area_count, s.area_radius,
                s.area_ceiling, s.area_floor, s.category_eu, s.class_eu, msg.operator_altitude_geo, msg.timestamp)
            self.system_rx_s = now_s
        elif kind == "OPEN_DRONE_ID_OPERATOR_ID":
            self.operator_id_rx = msg

    # ---- output -------------------------------------------------------------------------------------
    @property
    def next_due_s(self) -> float:
        """When the next message is due (simulated seconds; inf: none)."""
        return min(self._next.values()) if self.enabled else math.inf

    def due(self, now_s: float, state: RemoteIdState) -> list[tuple[int, object]]:
        """The messages due at ``now_s``, as ``(component id, message)`` (module docstring)."""
        if not self.enabled:
            return []
        out: list[tuple[int, object]] = []
        for name, when in self._next.items():
            if when > now_s:
                continue
            period = self._interval[name]
            self._next[name] = max(when + period, now_s) if period > 0 else math.inf
            msg = self._build(name, state)
            if msg is not None:
                out.append((MODULE_COMPONENT if name == "OPEN_DRONE_ID_ARM_STATUS" else AUTOPILOT_COMPONENT, msg))
        return out

    def _build(self, name: str, state: RemoteIdState):
        if name == "OPEN_DRONE_ID_LOCATION":
            return self.location(state)
        if name == "OPEN_DRONE_ID_BASIC_ID":
            return self.basic_id()
        if name == "OPEN_DRONE_ID_SYSTEM":
            return self._system_px4(state) if self.family == "px4" else self.system_rx
        if name == "OPEN_DRONE_ID_SYSTEM_UPDATE":
            s = self.system_rx
            return None if s is None else mavlink.MAVLink_open_drone_id_system_update_message(
                0, 0, s.operator_latitude, s.operator_longitude, s.operator_altitude_geo, s.timestamp)
        if name == "OPEN_DRONE_ID_OPERATOR_ID":
            return self.operator_id_rx
        return self.arm_status()

    def basic_id(self):
        uas_id = self.serial.encode("ascii")[:20]
        return mavlink.MAVLink_open_drone_id_basic_id_message(
            0, 0, _NO_MAC, mavlink.MAV_ODID_ID_TYPE_SERIAL_NUMBER, self.ua_type, list(uas_id.ljust(20, b"\0")))

    def arm_status(self):
        if self.healthy:
            return mavlink.MAVLink_open_drone_id_arm_status_message(mavlink.MAV_ODID_ARM_STATUS_GOOD_TO_ARM, b"")
        return mavlink.MAVLink_open_drone_id_arm_status_message(mavlink.MAV_ODID_ARM_STATUS_PRE_ARM_FAIL_GENERIC,
                                                                FAILURE_TEXT.encode())

    def location(self, state: RemoteIdState):
        px4 = self.family == "px4"
        if px4:
            status = mavlink.MAV_ODID_STATUS_AIRBORNE if state.airborne else mavlink.MAV_ODID_STATUS_GROUND
            emergency = state.emergency or (state.armed and state.airborne and not state.gps_fix)
        else:
            status = mavlink.MAV_ODID_STATUS_AIRBORNE if state.armed else mavlink.MAV_ODID_STATUS_GROUND
            emergency = state.emergency or (state.armed and not state.gps_fix)
        if emergency:
            status = mavlink.MAV_ODID_STATUS_EMERGENCY
        east, north, up = state.vel_enu
        direction, speed_h, speed_v, speed_acc = 36100, 25500, 6300, mavlink.MAV_ODID_SPEED_ACC_UNKNOWN
        lat = lon = 0
        alt_geo, h_acc, v_acc = -1000.0, mavlink.MAV_ODID_HOR_ACC_UNKNOWN, mavlink.MAV_ODID_VER_ACC_UNKNOWN
        timestamp, t_acc = 0xFFFF, mavlink.MAV_ODID_TIME_ACC_UNKNOWN
        if state.gps_fix:
            direction = min(35999, 100 * (round(math.degrees(math.atan2(east, north))) % 360))
            speed_h = min(int(math.hypot(east, north) * 100), 25425)
            speed_v = max(-6200, min(6200, round(up * 100)))
            speed_acc = _accuracy_class(_SPEED_ACC_MPS, _SPEED_CLASSES)
            lat, lon = int(round(state.lat * 1e7)), int(round(state.lon * 1e7))
            alt_geo = float(round(state.alt_m)) if px4 else float(state.alt_m)
            h_acc = _accuracy_class(_GPS_EPH_M, _HORIZONTAL_CLASSES)
            v_acc = _accuracy_class(_GPS_EPV_M, _VERTICAL_CLASSES)
            timestamp = (state.utc_s * 1000 % 3_600_000) / 1000.0
            t_acc = mavlink.MAV_ODID_TIME_ACC_0_1_SECOND if px4 else mavlink.MAV_ODID_TIME_ACC_1_0_SECOND
        height = state.alt_m - state.home_alt_m if (px4 or state.armed) else 0.0
        return mavlink.MAVLink_open_drone_id_location_message(
            0, 0, _NO_MAC, status, direction, speed_h, speed_v, lat, lon, float(state.alt_m), alt_geo,
            mavlink.MAV_ODID_HEIGHT_REF_OVER_TAKEOFF, float(height), h_acc, v_acc, mavlink.MAV_ODID_VER_ACC_UNKNOWN,
            speed_acc, float(timestamp), t_acc)

    def _system_px4(self, state: RemoteIdState):
        """``OPEN_DRONE_ID_SYSTEM.hpp``: needs a 3D fix; the operator at home (the GPS's geoid separation
        is 0 in the simulator, so the altitude is home's AMSL)."""
        if not state.gps_fix:
            return None
        timestamp = max(0, int(state.utc_s) - _UTC_2019_S)
        return mavlink.MAVLink_open_drone_id_system_message(
            0, 0, _NO_MAC, mavlink.MAV_ODID_OPERATOR_LOCATION_TYPE_TAKEOFF,
            mavlink.MAV_ODID_CLASSIFICATION_TYPE_UNDECLARED,
            int(state.home_lat * 1e7), int(state.home_lon * 1e7), 1, 0, -1000.0, -1000.0,
            mavlink.MAV_ODID_CATEGORY_EU_UNDECLARED, mavlink.MAV_ODID_CLASS_EU_UNDECLARED, float(state.home_alt_m),
            timestamp)

    # ---- arming -------------------------------------------------------------------------------------
    def px4_arm_check(self, com_arm_odid: float) -> tuple[str | None, bool]:
        """PX4's ``OpenDroneIDChecks::checkAndReport`` (``HealthAndArmingChecks/checks/openDroneIDCheck.cpp``):
        ``(text, refuses)``: no text with ``COM_ARM_ODID`` 0; "Preflight Fail: Open Drone ID system
        missing" without a module, "... not ready" with an unhealthy one (``mavlink_log_critical``);
        only ``COM_ARM_ODID`` 2 refuses (``NavModes::All``), 1 warns and arms."""
        if int(com_arm_odid) <= 0:
            return None, False
        if not self.enabled:
            text = "Preflight Fail: Open Drone ID system missing"
        elif not self.healthy:
            text = "Preflight Fail: Open Drone ID system not ready"
        else:
            return None, False
        return text, int(com_arm_odid) >= 2

    def ardupilot_arm_check(self, options: float, now_s: float) -> str | None:
        """ArduPilot's ``AP_OpenDroneID::pre_arm_check`` (``AP_OpenDroneID.cpp``), which
        ``AP_Arming::opendroneid_checks`` reports as "OpenDroneID: <reason>": nothing unless ``DID_OPTIONS``
        bit 0 (EnforcePreArmChecks); then "DID_ENABLE must be 1", "UA_TYPE required in BasicID",
        "operator location must be set" (no SYSTEM with a position from the ground), "SYSTEM not
        available" (none for :data:`ARM_STATUS_MAX_AGE_S`) and the module's ARM_STATUS error text.
        "ARM_STATUS not available" cannot happen here: the simulated module, when fitted, always sends."""
        if not int(options) & 1:
            return None
        if not self.enabled:
            return "DID_ENABLE must be 1"
        if not self.serial:
            return "UA_TYPE required in BasicID"
        s = self.system_rx
        if s is None or (s.operator_latitude == 0 and s.operator_longitude == 0):
            return "operator location must be set"
        if now_s - self.system_rx_s > ARM_STATUS_MAX_AGE_S:
            return "SYSTEM not available"
        if not self.healthy:
            return FAILURE_TEXT
        return None


#: ArduPilot's ``create_enum_horizontal_accuracy`` / ``_vertical_accuracy`` / ``_speed_accuracy``: the
#: ASTM F3411 classes, each (the bound it is below, metres or m/s; its enum), and the class for beyond
_HORIZONTAL_CLASSES = (((1.0, mavlink.MAV_ODID_HOR_ACC_1_METER), (3.0, mavlink.MAV_ODID_HOR_ACC_3_METER),
                        (10.0, mavlink.MAV_ODID_HOR_ACC_10_METER), (30.0, mavlink.MAV_ODID_HOR_ACC_30_METER)),
                       mavlink.MAV_ODID_HOR_ACC_UNKNOWN)
_VERTICAL_CLASSES = (((1.0, mavlink.MAV_ODID_VER_ACC_1_METER), (3.0, mavlink.MAV_ODID_VER_ACC_3_METER),
                      (10.0, mavlink.MAV_ODID_VER_ACC_10_METER), (25.0, mavlink.MAV_ODID_VER_ACC_25_METER)),
                     mavlink.MAV_ODID_VER_ACC_UNKNOWN)
_SPEED_CLASSES = (((0.3, mavlink.MAV_ODID_SPEED_ACC_0_3_METERS_PER_SECOND),
                   (1.0, mavlink.MAV_ODID_SPEED_ACC_1_METERS_PER_SECOND),
                   (3.0, mavlink.MAV_ODID_SPEED_ACC_3_METERS_PER_SECOND),
                   (10.0, mavlink.MAV_ODID_SPEED_ACC_10_METERS_PER_SECOND)),
                  mavlink.MAV_ODID_SPEED_ACC_UNKNOWN)


def _accuracy_class(value: float, classes: tuple) -> int:
    """The enum of the first class whose bound is above ``value`` (>= 0), else the one for beyond."""
    bounds, beyond = classes
    for bound, enum in bounds:
        if 0 <= value < bound:
            return enum
    return beyond
