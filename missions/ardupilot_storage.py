"""What ArduCopter stores of an uploaded mission item, and so what it reads back (pure, sans-I/O).

ArduPilot does not keep MISSION_ITEM_INT as sent: ``AP_Mission::mavlink_int_to_mission_cmd`` packs each
item into a 15-byte ``Mission_Command`` and ``AP_Mission::mission_cmd_to_mavlink_int`` unpacks it on a
download (``libraries/AP_Mission/AP_Mission.cpp``; the ``MissionItemProtocol_Waypoints`` ``append_item``
/ ``get_item`` in ``libraries/GCS_MAVLink/MissionItemProtocol_Waypoints.cpp`` call exactly these two).
:func:`stored_item` applies the same packing to a :class:`~missions.items.MissionItem`, so a verify step
can compare what was sent *as the vehicle stores it* with what it returns. The rules, each from those
two functions:

* **Parameters a command does not keep read back as 0** (``mission_cmd_to_mavlink_int`` starts every
  packet with ``param1..4 = 0``): a NaN take-off yaw reads back 0.0, a waypoint's acceptance radius
  (param2, ArduPlane only) reads back 0.0 on a copter. The parameters kept, per command, are
  :data:`KEPT_PARAMS`, each with the type it is stored in: ``uint16_t p1`` (truncated toward zero,
  so a 2.7 s waypoint delay reads back 2.0), ``uint8_t`` fields, ``float`` fields, or a sign / flag bit
  (``loiter_ccw``: LOITER_UNLIM's radius reads back with its sign; NAV_LAND's param4 reads back -1 or 1,
  1 for NaN because the upload skips the flag for NaN).
* **Frames are rewritten** (``Location::relative_alt`` / ``terrain_alt`` are all that is stored): frames
  0, 2 and 5 read back as 0 (GLOBAL), 3 and 6 as 3 (GLOBAL_RELATIVE_ALT), 10 and 11 as 10
  (GLOBAL_TERRAIN_ALT). A command whose position is not stored (``stored_in_location`` false:
  RTL, DO_CHANGE_SPEED, DO_GRIPPER ...) reads back with frame 0 and x = y = z = 0 (the recording: an RTL
  item sent in frame 6 comes back in frame 0).
* **Altitude in centimetres**: ``location.alt = packet.z * 100.0f`` into an int32 (truncated toward
  zero, in float32), read back as ``alt * 0.01f``. Latitude and longitude are kept to the degE7.
* ``autocontinue`` reads back 1 (``get_item`` sets it); ``current`` is the vehicle's, never compared.
* **Seq 0 is the vehicle's home** (``AP_Mission::read_cmd_from_storage`` answers index 0 from
  ``AP::ahrs().get_home()``, frame 0, AMSL): :class:`~missions.autopilot.AutopilotProfile` removes it
  before any comparison, so it is not modelled here.

**Fences and rally points** are kept in stores of their own and read back zero-initialised but for what
those keep (``MissionItemProtocol::handle_mission_request_int`` starts from ``ret_packet{}``):

* a fence item (``MissionItemProtocol_Fence::get_item_as_mission_item``, from an ``AC_PolyFenceItem``)
  reads back in frame 0 (GLOBAL) with z = 0, param1 the vertex count (uint8) of a polygon vertex or the
  radius (float) of a circle, 0 for the return point, param2..4 = 0, autocontinue 0;
* a rally point (``MissionItemProtocol_Rally::get_item``, from a ``RallyLocation`` whose ``alt`` is an
  int16 of metres, ``convert_MISSION_ITEM_INT_to_RallyLocation``) reads back in frame 3
  (GLOBAL_RELATIVE_ALT, sent in 3 or 6) with z truncated to whole metres, parameters 0, autocontinue 0.

Mission commands not in :data:`KEPT_PARAMS` are returned unchanged: ArduCopter answers most of them
MAV_MISSION_UNSUPPORTED, and a verify against an unknown packing would be a guess.
The simulator's ArduPilot personality can store items through :func:`stored_item` too
(``MissionTransferServer(store_item=...)``).

>>> from missions.items import MissionItem
>>> sent = MissionItem.at(1, 22, 47.3977421, 8.5455944, 20.004, params=(0, 0, 0, float("nan")))
>>> got = stored_item(sent)
>>> got.frame, got.params, round(got.z, 2)
(3, (0.0, 0.0, 0.0, 0.0), 20.0)
>>> stored_item(MissionItem(2, 6, 20, x=473977421, y=85455944, z=30.0)).frame   # RTL keeps no position
0
>>> rally = stored_item(MissionItem(0, 6, 5100, x=473977421, y=85455944, z=30.7, mission_type=2))
>>> rally.frame, rally.z
(3, 30.0)
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from missions.items import MissionItem

__all__ = ["stored_item", "KEPT_PARAMS", "LOCATION_COMMANDS", "FENCE_PARAM1", "FRAME_READ_BACK"]

#: Commands whose x / y / z are stored (``AP_Mission::stored_in_location``).
LOCATION_COMMANDS = frozenset({
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM, mavlink.MAV_CMD_NAV_LOITER_TURNS,
    mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_TAKEOFF,
    mavlink.MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT, mavlink.MAV_CMD_NAV_LOITER_TO_ALT,
    mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT, mavlink.MAV_CMD_NAV_GUIDED_ENABLE, mavlink.MAV_CMD_DO_SET_HOME,
    mavlink.MAV_CMD_DO_LAND_START, mavlink.MAV_CMD_DO_GO_AROUND, mavlink.MAV_CMD_DO_SET_ROI,
    mavlink.MAV_CMD_NAV_VTOL_TAKEOFF, mavlink.MAV_CMD_NAV_VTOL_LAND, mavlink.MAV_CMD_NAV_PAYLOAD_PLACE,
})

#: Per command: (param index 0..3, storage kind) for each parameter ArduCopter keeps
#: (``mavlink_int_to_mission_cmd`` / ``mission_cmd_to_mavlink_int``). Kinds: "u16" / "u8" / "i16"
#: (C conversion, truncated toward zero and clamped), "float", "abs_u16_signed" (|v| as uint16, sign
#: kept as loiter_ccw), "sign1" (-1 if negative else 1), "sign1_nan1" (as sign1, NaN gives 1),
#: "flag_pos" (1 if > 0 else 0).
KEPT_PARAMS: dict[int, tuple[tuple[int, str], ...]] = {
    mavlink.MAV_CMD_NAV_WAYPOINT: ((0, "u16"),),                                   # copter delay s (plane: radius)
    mavlink.MAV_CMD_NAV_LOITER_UNLIM: ((2, "abs_u16_signed"),),                    # radius, ccw if negative
    mavlink.MAV_CMD_NAV_LOITER_TIME: ((0, "u16"), (2, "sign1"), (3, "flag_pos")),  # s, direction, xtrack
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: (),
    mavlink.MAV_CMD_NAV_LAND: ((0, "u16"), (3, "sign1_nan1")),                     # abort alt, yaw direction
    mavlink.MAV_CMD_NAV_TAKEOFF: ((0, "u16"),),                                    # minimum pitch (plane)
    mavlink.MAV_CMD_NAV_LOITER_TO_ALT: ((1, "abs_u16_signed"), (3, "flag_pos")),   # radius, xtrack
    mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT: ((0, "u16"),),                            # delay s
    mavlink.MAV_CMD_CONDITION_DELAY: ((0, "float"),),
    mavlink.MAV_CMD_DO_JUMP: ((0, "u16"), (1, "i16")),                             # target, repeat count
    mavlink.MAV_CMD_DO_CHANGE_SPEED: ((0, "u8"), (1, "float"), (2, "float")),      # type, m/s, throttle %
    mavlink.MAV_CMD_DO_SET_SERVO: ((0, "u8"), (1, "u16")),                         # channel, PWM
    mavlink.MAV_CMD_DO_LAND_START: (),
    mavlink.MAV_CMD_DO_GRIPPER: ((0, "u8"), (1, "u8")),                            # number, action
}

#: Fence command -> how param1 is kept ("u8": polygon vertex count, "float": circle radius); the return
#: point (5000) keeps none (``AC_PolyFenceItem`` holds ``vertex_count`` or ``radius``).
FENCE_PARAM1: dict[int, str | None] = {
    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION: "u8", mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION: "u8",
    mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION: "float", mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION: "float",
    mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT: None,
}

_RANGES = {"u16": (0, 65535), "u8": (0, 255), "i16": (-32768, 32767)}
#: Frame sent -> frame read back (``Location`` keeps only ``relative_alt`` and ``terrain_alt``).
FRAME_READ_BACK: dict[int, int] = {
    mavlink.MAV_FRAME_GLOBAL: mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_MISSION: mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_GLOBAL_INT: mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT: mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}


def _c_int(v: float, kind: str) -> float:
    """A C float -> integer conversion (truncation toward zero), clamped to the type; NaN -> 0."""
    if not math.isfinite(v):
        return 0.0
    lo, hi = _RANGES[kind]
    return float(min(hi, max(lo, math.trunc(float(np.float32(v))))))


def _kept(v: float, kind: str) -> float:
    if kind == "float":
        return float(np.float32(v))
    if kind == "abs_u16_signed":
        magnitude = _c_int(abs(v), "u16") if not math.isnan(v) else 0.0
        return -magnitude if v < 0 else magnitude
    if kind == "sign1":
        return -1.0 if v < 0 else 1.0
    if kind == "sign1_nan1":
        return -1.0 if (not math.isnan(v) and v < 0) else 1.0
    if kind == "flag_pos":
        return 1.0 if v > 0 else 0.0
    return _c_int(v, kind)


def _centimetres(z: float) -> float:
    """``(int32)(z * 100.0f)`` read back as ``alt * 0.01f``."""
    if not math.isfinite(z):
        return z  # ArduPilot refuses it (MAV_MISSION_INVALID_PARAM7); nothing is stored
    cm = math.trunc(float(np.float32(z) * np.float32(100.0)))
    return float(np.float32(cm) * np.float32(0.01))


def _stored_fence_item(item: MissionItem) -> MissionItem:
    if item.command not in FENCE_PARAM1:
        return item  # refused with MAV_MISSION_UNSUPPORTED: nothing is stored
    kind = FENCE_PARAM1[item.command]
    param1 = 0.0 if kind is None else _kept(item.param1, kind)
    return replace(item, frame=mavlink.MAV_FRAME_GLOBAL, param1=param1, param2=0.0, param3=0.0, param4=0.0, z=0.0,
                   autocontinue=0)


def _stored_rally_item(item: MissionItem) -> MissionItem:
    if item.command != mavlink.MAV_CMD_NAV_RALLY_POINT or not math.isfinite(item.z):
        return item  # refused (UNSUPPORTED / INVALID_PARAM7): nothing is stored
    z = float(min(32767, max(-32768, math.trunc(float(np.float32(item.z))))))
    return replace(item, frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, param1=0.0, param2=0.0, param3=0.0, param4=0.0,
                   z=z, autocontinue=0)


def stored_item(item: MissionItem) -> MissionItem:
    """The item as ArduCopter stores it and reads it back (see the module docstring for each rule);
    fence and rally items by their ``mission_type``."""
    if item.mission_type == mavlink.MAV_MISSION_TYPE_FENCE:
        return _stored_fence_item(item)
    if item.mission_type == mavlink.MAV_MISSION_TYPE_RALLY:
        return _stored_rally_item(item)
    kept = KEPT_PARAMS.get(item.command)
    if kept is None:
        return item
    params = [0.0, 0.0, 0.0, 0.0]
    for index, kind in kept:
        params[index] = _kept(item.params[index], kind)
    if item.command in LOCATION_COMMANDS:
        frame = FRAME_READ_BACK.get(item.frame, item.frame)
        x, y, z = item.x, item.y, _centimetres(item.z)
    else:
        frame, x, y, z = 0, 0, 0, 0.0
    return replace(item, frame=frame, param1=params[0], param2=params[1], param3=params[2],
                   param4=params[3], x=x, y=y, z=z, autocontinue=1)
