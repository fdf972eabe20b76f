"""Parameters of a real autopilot read and set over MAVLink with pymavlink, as a ground station does
(PARAM_REQUEST_READ / PARAM_SET, each answered by the PARAM_VALUE the vehicle then holds), for the
mission suite's failsafe cases. A test helper: the project itself sets no autopilot parameter."""

from __future__ import annotations

import time
from collections.abc import Mapping

from pymavlink import mavutil

__all__ = ["read_params", "set_params", "battery_consumed_mah", "position", "fence_breach_count", "reset_battery"]

#: pymavlink sends a parameter's value as a float; the vehicle reads it by the type it declares
_PARAM_TYPE = mavutil.mavlink.MAV_PARAM_TYPE_REAL32


def _link(url: str, sysid: int, timeout_s: float):
    link = mavutil.mavlink_connection(url, source_system=254, source_component=190, autoreconnect=False)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        link.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = link.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0)
        if hb is not None and hb.get_srcSystem() == sysid and hb.get_srcComponent() == 1:
            return link
    link.close()
    raise TimeoutError(f"no HEARTBEAT from system {sysid} on {url} in {timeout_s:g} s")


def _value(link, sysid: int, name: str, deadline: float) -> float | None:
    while time.monotonic() < deadline:
        msg = link.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if msg is not None and msg.get_srcSystem() == sysid and msg.param_id == name:
            return float(msg.param_value)
    return None


def read_params(url: str, sysid: int, names: list[str], timeout_s: float = 10.0) -> dict[str, float]:
    """The values the vehicle holds (ArduPilot sends every value as a float; PX4 an INT32's bits
    as a float's, so read only REAL32 parameters of a PX4 here). Raises TimeoutError naming a missing one."""
    link = _link(url, sysid, timeout_s)
    try:
        values = {}
        for name in names:
            link.mav.param_request_read_send(sysid, 1, name.encode(), -1)
            value = _value(link, sysid, name, time.monotonic() + timeout_s)
            if value is None:
                raise TimeoutError(f"system {sysid} did not answer PARAM_REQUEST_READ {name}")
            values[name] = value
        return values
    finally:
        link.close()


def set_params(url: str, sysid: int, params: Mapping[str, float], timeout_s: float = 10.0) -> None:
    """PARAM_SET each, and wait for the PARAM_VALUE that echoes it (ArduPilot: a float parameter's or an
    integer's value as a float). For ArduPilot and REAL32 parameters of PX4 (an INT32 of PX4 wants its
    bits, which pymavlink's float does not carry)."""
    link = _link(url, sysid, timeout_s)
    try:
        for name, value in params.items():
            link.mav.param_set_send(sysid, 1, name.encode(), float(value), _PARAM_TYPE)
            got = _value(link, sysid, name, time.monotonic() + timeout_s)
            if got is None or abs(got - float(value)) > 1e-3 * max(1.0, abs(float(value))):
                raise RuntimeError(f"system {sysid}: PARAM_SET {name} {value:g} answered {got}")
    finally:
        link.close()


def battery_consumed_mah(url: str, sysid: int, timeout_s: float = 10.0) -> float:
    """BATTERY_STATUS ``current_consumed`` (mAh) of battery 0, asked for with MAV_CMD_REQUEST_MESSAGE."""
    link = _link(url, sysid, timeout_s)
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            link.mav.command_long_send(sysid, 1, mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                       mavutil.mavlink.MAVLINK_MSG_ID_BATTERY_STATUS, 0, 0, 0, 0, 0, 0)
            msg = link.recv_match(type="BATTERY_STATUS", blocking=True, timeout=1.0)
            if msg is not None and msg.get_srcSystem() == sysid and msg.id == 0 and msg.current_consumed >= 0:
                return float(msg.current_consumed)
        raise TimeoutError(f"system {sysid} sent no BATTERY_STATUS in {timeout_s:g} s")
    finally:
        link.close()


def position(url: str, sysid: int, timeout_s: float = 10.0) -> tuple[float, float]:
    """Where the vehicle is (GLOBAL_POSITION_INT: lat, lon in degrees)."""
    link = _link(url, sysid, timeout_s)
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = link.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=1.0)
            if msg is not None and msg.get_srcSystem() == sysid and (msg.lat or msg.lon):
                return msg.lat / 1e7, msg.lon / 1e7
        raise TimeoutError(f"system {sysid} sent no GLOBAL_POSITION_INT in {timeout_s:g} s")
    finally:
        link.close()


def fence_breach_count(url: str, sysid: int, timeout_s: float = 10.0) -> int:
    """FENCE_STATUS ``breach_count`` (ArduPilot sends FENCE_STATUS while a fence is on), asked for with
    MAV_CMD_REQUEST_MESSAGE."""
    link = _link(url, sysid, timeout_s)
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            link.mav.command_long_send(sysid, 1, mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                       mavutil.mavlink.MAVLINK_MSG_ID_FENCE_STATUS, 0, 0, 0, 0, 0, 0)
            msg = link.recv_match(type="FENCE_STATUS", blocking=True, timeout=1.0)
            if msg is not None and msg.get_srcSystem() == sysid:
                return int(msg.breach_count)
        raise TimeoutError(f"system {sysid} sent no FENCE_STATUS in {timeout_s:g} s")
    finally:
        link.close()


def reset_battery(url: str, sysid: int, percentage: float = 100.0, timeout_s: float = 10.0) -> None:
    """MAV_CMD_BATTERY_RESET of battery 0 to ``percentage`` remaining (a fresh pack), which on ArduPilot
    also ends a latched battery failsafe (``AP_BattMonitor::reset_remaining_mask``); raises unless
    ACCEPTED."""
    link = _link(url, sysid, timeout_s)
    try:
        link.mav.command_long_send(sysid, 1, mavutil.mavlink.MAV_CMD_BATTERY_RESET, 0, 1, percentage, 0, 0, 0, 0, 0)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            ack = link.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
            if ack is not None and ack.command == mavutil.mavlink.MAV_CMD_BATTERY_RESET:
                if ack.result != mavutil.mavlink.MAV_RESULT_ACCEPTED:
                    raise RuntimeError(f"system {sysid} answered MAV_CMD_BATTERY_RESET with result {ack.result}")
                return
        raise TimeoutError(f"system {sysid} did not answer MAV_CMD_BATTERY_RESET in {timeout_s:g} s")
    finally:
        link.close()
