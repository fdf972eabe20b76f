"""Missions: MAVLink mission items, the mission transfer protocol (both sides), builders from planned
paths, geofence and rally points, the files people exchange, and a pymavlink client.

Coordinates: local ENU metres of a world (see :mod:`planner.geo`) in, degE7 lat/lon and metres of
altitude relative to home out.
"""

from missions.errors import (
    MissionError,
    MissionFileError,
    MissionProtocolError,
    MissionResultError,
    MissionTimeoutError,
    MissionVerifyError,
    error_for_result,
)
from missions.items import MissionItem, enu_item, items_match, renumber
from missions.transfer import (
    MissionClientTransfer,
    MissionTransferServer,
    Step,
    TransferTimeouts,
)

__all__ = [
    "MissionItem",
    "enu_item",
    "items_match",
    "renumber",
    "MissionClientTransfer",
    "MissionTransferServer",
    "Step",
    "TransferTimeouts",
    "MissionError",
    "MissionFileError",
    "MissionProtocolError",
    "MissionResultError",
    "MissionTimeoutError",
    "MissionVerifyError",
    "error_for_result",
]
