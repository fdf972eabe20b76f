"""What a vehicle accepts: item and plan checks for the server side of the mission transfer.

Each check returns a ``MAV_MISSION_RESULT``: ``MAV_MISSION_ACCEPTED`` (0) or the error code the vehicle
answers in its MISSION_ACK. :func:`check_item` is the server's default; a vehicle with fewer abilities
passes ``supported_commands`` (``functools.partial(check_item, supported_commands=...)``).

>>> from pymavlink.dialects.v20 import common as mavlink
>>> from missions.items import MissionItem
>>> check_item(MissionItem.at(0, mavlink.MAV_CMD_NAV_WAYPOINT, 47.4, 8.5, 20))
0
>>> check_item(MissionItem(0, mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_CMD_NAV_WAYPOINT))  # UNSUPPORTED_FRAME
2
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence

from pymavlink.dialects.v20 import common as mavlink

from missions.items import GLOBAL_FRAMES, MissionItem

__all__ = ["check_item", "check_plan", "FENCE_COMMANDS", "RALLY_COMMANDS", "POSITIONAL_MISSION_COMMANDS"]

#: The fence vertex commands: param1 is the vertex count of the polygon the item belongs to.
_VERTEX_COMMANDS = (mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
#: The fence items that are a shape (a polygon's vertex or a circle), not the return point.
_SHAPE_COMMANDS = (*_VERTEX_COMMANDS, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                   mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
FENCE_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT, *_SHAPE_COMMANDS})
#: NAV_LOITER_TO_ALT in rally plans is a PX4 extension; we accept it as PX4 does.
RALLY_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_RALLY_POINT, mavlink.MAV_CMD_NAV_LOITER_TO_ALT})
#: Mission commands (NAV_*) whose x/y/z are a position and must be in a global frame.
POSITIONAL_MISSION_COMMANDS = frozenset({
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM, mavlink.MAV_CMD_NAV_LOITER_TURNS,
    mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_TAKEOFF,
    mavlink.MAV_CMD_NAV_LOITER_TO_ALT, mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF,
    mavlink.MAV_CMD_NAV_VTOL_LAND})


def check_item(item: MissionItem, supported_commands: Collection[int] | None = None) -> int:
    """Check one item of its ``mission_type``: frame, command, coordinate ranges.

    * mission: frames global (0, 3, 5, 6, 10, 11) or MISSION (2, only for commands without a
      position); fence and rally commands are UNSUPPORTED there; ``supported_commands`` (if given)
      lists the mission commands the vehicle runs;
    * fence: only commands 5000..5004 in a global frame; rally: 5100 (and PX4's 31);
    * latitude outside [-90, 90] deg is INVALID_PARAM5_X, longitude outside [-180, 180] INVALID_PARAM6_Y,
      a non-finite altitude on a positional item INVALID_PARAM7.
    """
    mtype = item.mission_type
    if mtype == mavlink.MAV_MISSION_TYPE_MISSION:
        if item.command in FENCE_COMMANDS or item.command in RALLY_COMMANDS - {mavlink.MAV_CMD_NAV_LOITER_TO_ALT}:
            return mavlink.MAV_MISSION_UNSUPPORTED
        if supported_commands is not None and item.command not in supported_commands:
            return mavlink.MAV_MISSION_UNSUPPORTED
        positional = item.command in POSITIONAL_MISSION_COMMANDS
        if item.frame == mavlink.MAV_FRAME_MISSION:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME if positional else mavlink.MAV_MISSION_ACCEPTED
        if item.frame not in GLOBAL_FRAMES:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        if not positional:
            return mavlink.MAV_MISSION_ACCEPTED
    elif mtype == mavlink.MAV_MISSION_TYPE_FENCE:
        if item.command not in FENCE_COMMANDS:
            return mavlink.MAV_MISSION_UNSUPPORTED
        if item.frame not in GLOBAL_FRAMES:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        if item.command in (mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION):
            if not (item.param1 > 0 and math.isfinite(item.param1)):
                return mavlink.MAV_MISSION_INVALID_PARAM1
    elif mtype == mavlink.MAV_MISSION_TYPE_RALLY:
        if item.command not in RALLY_COMMANDS:
            return mavlink.MAV_MISSION_UNSUPPORTED
        if item.frame not in GLOBAL_FRAMES:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    else:
        return mavlink.MAV_MISSION_UNSUPPORTED
    return _check_position(item)


def _check_position(item: MissionItem) -> int:
    if not -900_000_000 <= item.x <= 900_000_000:
        return mavlink.MAV_MISSION_INVALID_PARAM5_X
    if not -1_800_000_000 <= item.y <= 1_800_000_000:
        return mavlink.MAV_MISSION_INVALID_PARAM6_Y
    if item.command not in _SHAPE_COMMANDS:
        if not math.isfinite(item.z):
            return mavlink.MAV_MISSION_INVALID_PARAM7
    return mavlink.MAV_MISSION_ACCEPTED


def check_plan(items: Sequence[MissionItem]) -> int:
    """Whole-plan check: fence polygons are runs of consecutive vertices, each vertex's param1 equal
    to the run's length, at least 3 (otherwise INVALID_PARAM1 / INVALID). Missions and rally pass."""
    if not items or items[0].mission_type != mavlink.MAV_MISSION_TYPE_FENCE:
        return mavlink.MAV_MISSION_ACCEPTED
    i = 0
    while i < len(items):
        item = items[i]
        if item.command not in _VERTEX_COMMANDS:
            i += 1
            continue
        count = _vertex_count(item)
        if count < 3 or i + count > len(items):
            return mavlink.MAV_MISSION_INVALID_PARAM1
        run = items[i:i + count]
        if any(v.command != item.command or _vertex_count(v) != count for v in run):
            return mavlink.MAV_MISSION_INVALID
        i += count
    return mavlink.MAV_MISSION_ACCEPTED


def _vertex_count(item: MissionItem) -> int:
    """param1 of a polygon vertex, rounded as PX4 does (``(uint16)(param1 + 0.5)``); 0 if unusable."""
    return int(item.param1 + 0.5) if math.isfinite(item.param1) and item.param1 >= 0 else 0
