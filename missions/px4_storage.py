"""What PX4 v1.15 stores of an uploaded mission item, and so what a download returns (pure, sans-I/O).

PX4 does not keep MISSION_ITEM_INT as sent: ``MavlinkMissionManager::parse_mavlink_mission_item``
turns each item into a ``mission_item_s`` (dataman storage) and ``format_mavlink_mission_item`` turns it
back on a download (``src/modules/mavlink/mavlink_mission.cpp``). :func:`stored_item` applies the same
round trip to a :class:`~missions.items.MissionItem`, so that a verify step compares what was sent
*as PX4 stores it* with what it returns. The rules, each from those two functions:

* **One frame per altitude reference**: of a global item only ``altitude_is_relative`` is kept, and a
  download asked for with MISSION_REQUEST_INT (``_int_mode``, how our client asks) writes the _INT
  frame back: frames 3 and 6 read back as 6 (GLOBAL_RELATIVE_ALT_INT), 0 and 5 as 5 (GLOBAL_INT)
  (:data:`FRAME_READ_BACK`; the recording: an item sent in frame 3 reads back in frame 6). Frame 2
  (MISSION, items without a position) reads back as 2. Terrain frames (10, 11) and every other frame are
  refused with MAV_MISSION_UNSUPPORTED_FRAME, so nothing is stored.
* **Parameters of a positioned item**: ``format_mavlink_mission_item`` starts from param1..4 = 0 and
  writes back only the fields the command has (:data:`KEPT_PARAMS`, each with the type of its
  ``mission_item_s`` field, ``src/modules/navigator/navigation.h``): a waypoint's hold time and
  acceptance radius, a yaw (param4, stored as ``wrap_2pi(radians(yaw))`` in float32 and read back in
  degrees, so -90 reads back as 270 and NaN stays NaN), LOITER_TIME's
  heading and exit flags as 0 / 1 (bit fields), NAV_LAND's precision-land mode as ``uint16_t``
  (``land_precision``).
* **Items in frame 2** keep param1..4 and x / y / z (``params[0..6]``, float32: x and y are rounded to
  float32's precision), DO_JUMP's target as ``int16_t`` and its repeat count as ``uint16_t``.
* ``autocontinue`` is kept; ``current`` is the vehicle's, never compared. Latitude and longitude go
  through a double (``x * 1e-7``, back with ``round(lat * 1e7)``): exact to the degE7.

**Fences and rally points**: a fence vertex or circle (``mission_fence_point_s``, written by
``handle_mission_item_both`` and read by ``send_mission_item``) keeps its position, altitude and the
vertex count (``(uint16_t)(param1 + 0.5f)``) or radius; it reads back with ``altitude_is_relative``
false, i.e. in frame 5 (GLOBAL_INT), whatever frame it was sent in, param2..4 0. A rally point is a
``mission_item_s``: frame by its altitude reference as above, parameters 0.

Commands PX4 answers MAV_MISSION_UNSUPPORTED are returned unchanged: nothing is stored, and a verify
of them would be a guess (so are the few PX4 takes in a global frame that we never send: ROI, gate).

>>> from pymavlink.dialects.v20 import common as mavlink
>>> from missions.items import MissionItem
>>> sent = MissionItem(0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, 2.0, 0.0,
...                    float("nan"), 473977420, 85455940, 10.0)
>>> got = stored_item(sent)
>>> got.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, got.param2, got.z
(True, 2.0, 10.0)
>>> stored_item(MissionItem(1, 6, 22, 0.0, 0.0, 0.0, -90.0, 473977420, 85455940, 20.0)).param4
270.0
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from missions.items import MissionItem

__all__ = ["stored_item", "FRAME_READ_BACK", "KEPT_PARAMS"]

#: Frame sent -> frame a MISSION_REQUEST_INT download returns (``format_mavlink_mission_item``).
#: Frames absent here are refused (MAV_MISSION_UNSUPPORTED_FRAME).
FRAME_READ_BACK: dict[int, int] = {
    mavlink.MAV_FRAME_GLOBAL: mavlink.MAV_FRAME_GLOBAL_INT,
    mavlink.MAV_FRAME_GLOBAL_INT: mavlink.MAV_FRAME_GLOBAL_INT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink.MAV_FRAME_MISSION: mavlink.MAV_FRAME_MISSION,
}

#: Per command in a global frame: (param index 0..3, kind) of each parameter written back, the rest
#: read 0 (``parse_mavlink_mission_item`` / ``format_mavlink_mission_item``). Kinds: "float" (kept),
#: "flag" (``> 0`` stored as a bit), "u16" (a C float -> ``uint16_t``), "yaw" (degrees, wrapped to
#: [0, 360) through float32 radians).
KEPT_PARAMS: dict[int, tuple[tuple[int, str], ...]] = {
    mavlink.MAV_CMD_NAV_WAYPOINT: ((0, "float"), (1, "float"), (3, "yaw")),        # hold s, radius m, yaw
    mavlink.MAV_CMD_NAV_LOITER_UNLIM: ((2, "float"), (3, "yaw")),                   # radius m, yaw
    mavlink.MAV_CMD_NAV_LOITER_TIME: ((0, "float"), (1, "flag"), (2, "float"), (3, "flag")),
    mavlink.MAV_CMD_NAV_LAND: ((1, "u16"), (3, "yaw")),                             # precision land, yaw
    mavlink.MAV_CMD_NAV_TAKEOFF: ((3, "yaw"),),
    mavlink.MAV_CMD_NAV_LOITER_TO_ALT: ((0, "flag"), (1, "float"), (3, "flag")),
    mavlink.MAV_CMD_NAV_VTOL_TAKEOFF: ((3, "yaw"),),
    mavlink.MAV_CMD_NAV_VTOL_LAND: ((3, "yaw"),),
    mavlink.MAV_CMD_NAV_RALLY_POINT: (),
}

#: Commands PX4 takes in frame 2 (MISSION) (``parse_mavlink_mission_item``'s second switch, those we use).
MISSION_FRAME_COMMANDS = frozenset({
    mavlink.MAV_CMD_DO_JUMP, mavlink.MAV_CMD_DO_GRIPPER, mavlink.MAV_CMD_DO_WINCH, mavlink.MAV_CMD_DO_CHANGE_SPEED,
    mavlink.MAV_CMD_DO_SET_HOME, mavlink.MAV_CMD_DO_LAND_START, mavlink.MAV_CMD_NAV_DELAY,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_CONDITION_DELAY, mavlink.MAV_CMD_CONDITION_DISTANCE,
    mavlink.MAV_CMD_DO_SET_ACTUATOR, mavlink.MAV_CMD_DO_VTOL_TRANSITION,
})

_FENCE_VERTICES = frozenset({mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                             mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION})
_FENCE_CIRCLES = frozenset({mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION})
_F32 = np.float32
_TWO_PI = _F32(2.0 * math.pi)


def _yaw(degrees: float) -> float:
    """``math::degrees(wrap_2pi(math::radians(yaw)))`` in float32 (``mathlib/math/Limits.hpp``,
    ``matrix/helper_functions.hpp`` ``wrap_floating``); NaN stays NaN."""
    if math.isnan(degrees):
        return degrees
    rad = _F32(degrees) * (_F32(math.pi) / _F32(180.0))
    if not (_F32(0.0) <= rad < _TWO_PI):
        rad = rad - _TWO_PI * np.floor(rad * (_F32(1.0) / _TWO_PI))
    return float(rad * (_F32(180.0) / _F32(math.pi)))


def _c_int(value: float, low: int, high: int) -> float:
    """A C float -> integer conversion (truncated toward zero); NaN as 0 and clamped, where C leaves
    it undefined."""
    if not math.isfinite(value):
        return 0.0
    return float(min(high, max(low, math.trunc(float(_F32(value))))))


def _kept(value: float, kind: str) -> float:
    if kind == "flag":
        return 1.0 if value > 0 else 0.0
    if kind == "yaw":
        return _yaw(value)
    if kind == "u16":
        return _c_int(value, 0, 65535)
    return float(_F32(value))


def _stored_fence_item(item: MissionItem) -> MissionItem:
    if item.frame not in FRAME_READ_BACK or item.frame == mavlink.MAV_FRAME_MISSION:
        return item  # refused: nothing is stored
    if item.command in _FENCE_VERTICES:
        param1 = _c_int(float(_F32(item.param1) + _F32(0.5)), 0, 65535)
    elif item.command in _FENCE_CIRCLES:
        param1 = float(_F32(item.param1))
    elif item.command == mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT:
        param1 = 0.0
    else:
        return item  # refused (MAV_MISSION_UNSUPPORTED)
    return replace(item, frame=mavlink.MAV_FRAME_GLOBAL_INT, param1=param1, param2=0.0, param3=0.0, param4=0.0)


def _stored_mission_frame_item(item: MissionItem) -> MissionItem:
    if item.command not in MISSION_FRAME_COMMANDS:
        return item  # refused (MAV_MISSION_UNSUPPORTED)
    params = [float(_F32(p)) for p in item.params]
    if item.command == mavlink.MAV_CMD_DO_JUMP:
        params[0], params[1] = _c_int(item.param1, -32768, 32767), _c_int(item.param2, 0, 65535)
    x, y = (int(round(float(_F32(v)))) for v in (item.x, item.y))  # params[4..5] are float
    return replace(item, param1=params[0], param2=params[1], param3=params[2], param4=params[3], x=x, y=y)


def stored_item(item: MissionItem) -> MissionItem:
    """The item as PX4 stores it and a MISSION_REQUEST_INT download returns it (see the module
    docstring for each rule); fence and rally items by their ``mission_type``."""
    if item.frame not in FRAME_READ_BACK:
        return item  # refused with MAV_MISSION_UNSUPPORTED_FRAME: nothing is stored
    if item.mission_type == mavlink.MAV_MISSION_TYPE_FENCE:
        return _stored_fence_item(item)
    if item.frame == mavlink.MAV_FRAME_MISSION:
        return _stored_mission_frame_item(item)
    kept = KEPT_PARAMS.get(item.command)
    if kept is None:
        return item  # refused (MAV_MISSION_UNSUPPORTED)
    params = [0.0, 0.0, 0.0, 0.0]
    for index, kind in kept:
        params[index] = _kept(item.params[index], kind)
    return replace(item, frame=FRAME_READ_BACK[item.frame], param1=params[0], param2=params[1],
                   param3=params[2], param4=params[3])
