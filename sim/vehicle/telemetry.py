"""Telemetry: the messages a vehicle streams, their default rates, and how each one is filled.

Default rates (Hz) are PX4's for a *normal* (GCS) link (``mavlink_main.cpp``
``configure_streams_to_default``), used on both links: PX4's onboard link streams up to 250 Hz, which
a swarm of hundreds cannot afford and which no client here needs; SET_MESSAGE_INTERVAL raises any of
them per link. Rates are in simulated time.

Field conventions: lat/lon degE7, altitudes mm (AMSL, or relative to home), speeds cm/s NED in
GLOBAL_POSITION_INT, metres and m/s NED relative to home in LOCAL_POSITION_NED, heading centidegrees.
Without a GPS fix (fault ``gps_loss``) GLOBAL_POSITION_INT is not sent and GPS_RAW_INT reports fix 0.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from sim.vehicle.battery import BatteryArray
from sim.vehicle.fence import FenceMonitor
from sim.vehicle.host import VehicleHost
from sim.vehicle.personality import Px4
from sim.vehicle.physics import KinematicArray
from sim.wire.faults import VehicleFaults

__all__ = ["ReportedVehicle", "DEFAULT_RATES_HZ", "PRODUCIBLE", "build_message"]

DEFAULT_RATES_HZ: dict[str, float] = {
    "HEARTBEAT": 1.0,
    "SYS_STATUS": 1.0,
    "BATTERY_STATUS": 0.5,
    "EXTENDED_SYS_STATE": 1.0,
    "GLOBAL_POSITION_INT": 5.0,
    "GPS_RAW_INT": 1.0,
    "HOME_POSITION": 0.5,
    "LOCAL_POSITION_NED": 1.0,
    "VFR_HUD": 4.0,
    "ATTITUDE": 15.0,
    "MISSION_CURRENT": 1.0,
}

#: message id -> name, for every message SET_MESSAGE_INTERVAL / REQUEST_MESSAGE can ask for.
PRODUCIBLE: dict[int, str] = {
    0: "HEARTBEAT", 1: "SYS_STATUS", 147: "BATTERY_STATUS", 245: "EXTENDED_SYS_STATE",
    33: "GLOBAL_POSITION_INT", 24: "GPS_RAW_INT", 242: "HOME_POSITION", 32: "LOCAL_POSITION_NED",
    74: "VFR_HUD", 30: "ATTITUDE", 42: "MISSION_CURRENT", 148: "AUTOPILOT_VERSION",
}

#: the sensors and controllers SYS_STATUS reports present, enabled and healthy
_SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
            | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
            | mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
            | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION
            | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
            | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mavlink.MAV_SYS_STATUS_AHRS
            | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY)
_GPS_BIT = mavlink.MAV_SYS_STATUS_SENSOR_GPS
_GEOFENCE_BIT = mavlink.MAV_SYS_STATUS_GEOFENCE
_PREARM_BIT = mavlink.MAV_SYS_STATUS_PREARM_CHECK
_UINT16_MAX = 65535


class ReportedVehicle(Protocol):
    """What the telemetry builders read of a vehicle (:class:`~sim.vehicle.vehicle.Vehicle`)."""

    i: int
    sysid: int
    host: VehicleHost
    kin: KinematicArray
    batteries: BatteryArray
    faults: VehicleFaults
    fence: FenceMonitor
    fence_enabled: bool
    home_enu: np.ndarray
    home_geo: tuple[float, float, float]
    personality: Px4

    @property
    def airborne(self) -> bool: ...

    def landed_state(self) -> int: ...

    def arm_denied_reason(self) -> str | None: ...

def build_message(name: str, v: ReportedVehicle):
    """The current ``name`` message of vehicle ``v`` (pymavlink object), or None if it has none now."""
    return _BUILDERS[name](v)


def _time_ms(v: ReportedVehicle) -> int:
    return int(v.host.t * 1000) & 0xFFFFFFFF


def _heartbeat(v: ReportedVehicle):
    return v.personality.heartbeat(v)


def _sys_status(v: ReportedVehicle):
    b = v.batteries
    health = _SENSORS & ~(_GPS_BIT if v.faults.gps_loss else 0)
    if v.personality.ready_in_mode(v):
        health |= _PREARM_BIT
    if not v.fence.breached:
        health |= _GEOFENCE_BIT
    present = _SENSORS | _PREARM_BIT | (_GEOFENCE_BIT if not v.fence.empty and v.fence_enabled else 0)
    return mavlink.MAVLink_sys_status_message(present, present, health, 100, int(b.voltage()[v.i] * 1000), -1,
                                              int(round(b.fraction[v.i] * 100)), 0, 0, 0, 0, 0, 0)


def _battery_status(v: ReportedVehicle):
    b, i = v.batteries, v.i
    cells = [min(int(b.voltage()[i] * 1000), _UINT16_MAX - 1)] + [_UINT16_MAX] * 9
    used_j = b.capacity[i] - b.energy[i]
    consumed_mah = int(used_j / (b.n_cells[i] * 3.7 * 3.6))
    return mavlink.MAVLink_battery_status_message(0, 0, 3, 32767, cells, -1, consumed_mah, int(used_j / 100),
                                                  int(round(b.fraction[i] * 100)))


def _extended_sys_state(v: ReportedVehicle):
    return mavlink.MAVLink_extended_sys_state_message(0, v.landed_state())


def _global_position_int(v: ReportedVehicle):
    if v.faults.gps_loss:
        return None
    lat, lon, alt = v.host.geodetic(v.i)
    vel = v.kin.vel[v.i]
    rel = v.kin.pos[v.i][2] - v.home_enu[2]
    hdg = int(round(math.degrees(v.kin.heading[v.i]) * 100)) % 36000
    return mavlink.MAVLink_global_position_int_message(
        _time_ms(v), int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000)), int(round(rel * 1000)),
        int(round(vel[1] * 100)), int(round(vel[0] * 100)), int(round(-vel[2] * 100)), hdg)


def _gps_raw_int(v: ReportedVehicle):
    lat, lon, alt = v.host.geodetic(v.i)
    vel = v.kin.vel[v.i]
    speed = math.hypot(vel[0], vel[1])
    cog = int(round(math.degrees(math.atan2(vel[0], vel[1])) * 100)) % 36000 if speed > 0.2 else _UINT16_MAX
    if v.faults.gps_loss:
        return mavlink.MAVLink_gps_raw_int_message(int(v.host.t * 1e6), 0, 0, 0, 0, _UINT16_MAX, _UINT16_MAX,
                                                   _UINT16_MAX, _UINT16_MAX, 0)
    return mavlink.MAVLink_gps_raw_int_message(int(v.host.t * 1e6), 3, int(round(lat * 1e7)), int(round(lon * 1e7)),
                                               int(round(alt * 1000)), 80, 120, int(speed * 100), cog, 12)


def _local_position_ned(v: ReportedVehicle):
    p, h, vel = v.kin.pos[v.i], v.home_enu, v.kin.vel[v.i]
    return mavlink.MAVLink_local_position_ned_message(_time_ms(v), p[1] - h[1], p[0] - h[0], h[2] - p[2],
                                                      vel[1], vel[0], -vel[2])


def _vfr_hud(v: ReportedVehicle):
    vel = v.kin.vel[v.i]
    air = vel - v.kin.wind
    _, _, alt = v.host.geodetic(v.i)
    throttle = 50 if v.airborne and v.kin.active[v.i] else 0
    return mavlink.MAVLink_vfr_hud_message(math.hypot(air[0], air[1]), math.hypot(vel[0], vel[1]),
                                           int(round(math.degrees(v.kin.heading[v.i]))) % 360, throttle,
                                           alt, vel[2])


def _attitude(v: ReportedVehicle):
    yaw = (v.kin.heading[v.i] + math.pi) % (2 * math.pi) - math.pi
    return mavlink.MAVLink_attitude_message(_time_ms(v), 0.0, 0.0, yaw, 0.0, 0.0, 0.0)


def _home_position(v: ReportedVehicle):
    lat, lon, alt = v.home_geo
    return mavlink.MAVLink_home_position_message(int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000)),
                                                 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)


def _mission_current(v: ReportedVehicle):
    return v.personality.mission_current(v)  # the autopilots fill it differently


def _ekf_status_report(v: ReportedVehicle):
    return v.personality.ekf_status_report(v)  # ArduPilot's own message; PX4 has none


def _autopilot_version(v: ReportedVehicle):
    p = v.personality
    return mavlink.MAVLink_autopilot_version_message(p.capabilities, p.version, 0, 0, 0, [0] * 8, [0] * 8,
                                                     [0] * 8, 0x26AC, 0x0011, 0x5EED0000 + v.sysid)


_BUILDERS = {
    "HEARTBEAT": _heartbeat, "SYS_STATUS": _sys_status, "BATTERY_STATUS": _battery_status,
    "EXTENDED_SYS_STATE": _extended_sys_state, "GLOBAL_POSITION_INT": _global_position_int,
    "GPS_RAW_INT": _gps_raw_int, "LOCAL_POSITION_NED": _local_position_ned, "VFR_HUD": _vfr_hud,
    "ATTITUDE": _attitude, "HOME_POSITION": _home_position, "MISSION_CURRENT": _mission_current,
    "AUTOPILOT_VERSION": _autopilot_version, "EKF_STATUS_REPORT": _ekf_status_report,
}
