"""One MAVLink mission item, and its conversion to and from ``MISSION_ITEM_INT`` / ``MISSION_ITEM``.

A :class:`MissionItem` is the wire item of the MAVLink mission protocol, for all three plan types
(``mission_type`` 0 mission, 1 fence, 2 rally):

* ``x`` / ``y`` are **int32 degE7** (latitude / longitude times 1e7, rounded with ``round`` by
  :func:`planner.geo.to_e7`) in global frames, metres times 1e4 in local frames, and the raw integer
  parameters 5 and 6 in ``MAV_FRAME_MISSION``;
* ``z`` is metres; in the default frame ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT`` (6) it is the altitude
  above home;
* ``param1`` .. ``param4`` are floats; ``NaN`` means "unset / keep current" (for instance the yaw of a
  waypoint), and survives every conversion.

Coordinates are converted only by :mod:`planner.geo`; :func:`enu_item` is the one place in missions
that turns a local ENU point (metres, the world's origin) into an item.

Frames accepted on input: the ``*_INT`` global frames 5, 6, 11, their non-INT twins 0, 3, 10 carrying
degE7 (what MAVSDK and MAVProxy actually send), ``MAV_FRAME_MISSION`` (2) and the local frames. We always
emit 5, 6 or 11 for positions.

Examples
--------
>>> from pymavlink.dialects.v20 import common as mavlink
>>> from missions.items import MissionItem
>>> item = MissionItem.at(0, mavlink.MAV_CMD_NAV_WAYPOINT, 47.3977421, 8.5455944, 20.0)
>>> item.x, item.y, item.z
(473977421, 85455944, 20.0)
>>> msg = item.to_message(target_system=1, target_component=1)
>>> msg.get_type(), MissionItem.from_message(msg) == item
('MISSION_ITEM_INT', True)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields, replace

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from planner.geo import Origin, enu_to_geodetic, from_e7, to_e7

__all__ = [
    "MissionItem",
    "ItemFieldError",
    "enu_item",
    "items_match",
    "renumber",
    "local_xy",
    "MAX_PLAN_ITEMS",
    "GLOBAL_FRAMES",
    "GLOBAL_INT_FRAMES",
    "LOCAL_FRAMES",
    "MISSION_TYPE_NAMES",
]

#: MAV_MISSION_TYPE -> the word messages use for it.
MISSION_TYPE_NAMES = {mavlink.MAV_MISSION_TYPE_MISSION: "mission", mavlink.MAV_MISSION_TYPE_FENCE: "fence",
                      mavlink.MAV_MISSION_TYPE_RALLY: "rally", mavlink.MAV_MISSION_TYPE_ALL: "all"}

#: Global frames with x/y as degE7 on the wire: the ``*_INT`` ones, and their twins whose MISSION_ITEM
#: floats MAVSDK and MAVProxy fill with degE7 too (the de-facto convention).
GLOBAL_INT_FRAMES = frozenset({mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                               mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT})
GLOBAL_FRAMES = GLOBAL_INT_FRAMES | {mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                     mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT}
#: Local frames: x/y hold metres times 1e4 in MISSION_ITEM_INT.
LOCAL_FRAMES = frozenset({mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_LOCAL_ENU, mavlink.MAV_FRAME_LOCAL_OFFSET_NED,
                          mavlink.MAV_FRAME_BODY_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED, mavlink.MAV_FRAME_BODY_FRD,
                          mavlink.MAV_FRAME_LOCAL_FRD, mavlink.MAV_FRAME_LOCAL_FLU})

# pymavlink's values under their own names, kept here only for ``fleet/dispatch/operation.py`` (another
# helper's directory now), which imports them from this module; to go once it takes them from
# ``pymavlink.dialects.v20.common`` itself. Nothing in missions uses them.
MAV_CMD_DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED
MAV_CMD_DO_GRIPPER = mavlink.MAV_CMD_DO_GRIPPER
MAV_CMD_NAV_LAND = mavlink.MAV_CMD_NAV_LAND
MAV_CMD_NAV_TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF
MAV_CMD_NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
MAV_FRAME_MISSION = mavlink.MAV_FRAME_MISSION

_INT32 = (-(2**31), 2**31 - 1)
_FLOAT32_MAX = float(np.finfo(np.float32).max)
#: MISSION_ITEM_INT's integer fields: (lowest, highest, wire type). ``seq`` is checked first, so the
#: messages of the other fields can name it.
_INT_FIELDS = {"seq": (0, 65535, "uint16"), "frame": (0, 255, "uint8"), "command": (0, 65535, "uint16"),
               "x": (*_INT32, "int32"), "y": (*_INT32, "int32"), "autocontinue": (0, 255, "uint8"),
               "current": (0, 255, "uint8"), "mission_type": (0, 255, "uint8")}
#: The most items one plan can have: MISSION_COUNT.count is a uint16.
MAX_PLAN_ITEMS = 65535


class ItemFieldError(ValueError):
    """A field that does not fit its MISSION_ITEM_INT wire type; ``field`` names it ("param1", "x" ...)."""

    def __init__(self, message: str, field: str) -> None:
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class MissionItem:
    """A MAVLink mission item (``MISSION_ITEM_INT`` fields; see the module docstring for units).

    Equality (``==``) is exact and, because ``NaN != NaN``, false for items with NaN params; use
    :meth:`matches` (NaN-aware, compares at the wire's float32 precision) to compare plans.
    """

    seq: int
    frame: int
    command: int
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    autocontinue: int = 1
    current: int = 0
    mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION

    def __post_init__(self) -> None:
        """Every field must fit its MISSION_ITEM_INT wire type (uint8 / uint16 / int32 / float32), so
        that an item can always be packed: a ``ValueError`` names the item and the field otherwise.
        Floats may be NaN ("unset") but not infinite or beyond float32's range."""
        for name, (lo, hi, kind) in _INT_FIELDS.items():
            value = getattr(self, name)
            if isinstance(value, float) and not value.is_integer():
                raise ItemFieldError(f"mission item {self.seq}: {name}={value!r} is not an integer ({kind})", name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
                raise ItemFieldError(f"mission item {self.seq}: {name}={value!r} is not a number ({kind})", name)
            if not lo <= value <= hi:
                raise ItemFieldError(f"mission item {self.seq}: {name}={value!r} does not fit {kind}", name)
            object.__setattr__(self, name, int(value))
        for name in ("param1", "param2", "param3", "param4", "z"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
                raise ItemFieldError(f"mission item {self.seq}: {name}={value!r} is not a number (float32)", name)
            value = float(value)
            if math.isinf(value) or abs(value) > _FLOAT32_MAX:
                raise ItemFieldError(f"mission item {self.seq}: {name}={value!r} does not fit float32", name)
            object.__setattr__(self, name, value)

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def at(
        cls,
        seq: int,
        command: int,
        lat_deg: float,
        lon_deg: float,
        alt_m: float,
        *,
        frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        params: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
        autocontinue: int = 1,
        current: int = 0,
        mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION,
    ) -> MissionItem:
        """An item at a geodetic position: degrees, metres (relative to home in the default frame 6)."""
        p1, p2, p3, p4 = (list(params) + [0.0] * 4)[:4]
        return cls(seq, frame, command, p1, p2, p3, p4, to_e7(lat_deg), to_e7(lon_deg), alt_m,
                   autocontinue, current, mission_type)

    @classmethod
    def from_message(cls, msg, mission_type: int | None = None) -> MissionItem:
        """Build from a pymavlink ``MISSION_ITEM_INT`` or legacy float ``MISSION_ITEM`` message.

        A legacy item's float degrees (global frames) become degE7 with ``round``; local metres become
        metres times 1e4. ``mission_type`` overrides the message's own (MAVLink 1 frames carry none).
        """
        kind = msg.get_type()
        if kind == "MISSION_ITEM_INT":
            x, y = int(msg.x), int(msg.y)
        elif kind == "MISSION_ITEM":
            for name in ("x", "y"):
                value = float(getattr(msg, name))
                if not math.isfinite(value) or abs(value) > 2.2e5:  # beyond any degE7 or local int32
                    raise ItemFieldError(f"mission item {msg.seq}: {name}={value!r} does not fit int32", name)
            if msg.frame in GLOBAL_FRAMES:
                x, y = to_e7(msg.x), to_e7(msg.y)
            elif msg.frame in LOCAL_FRAMES:
                x, y = int(round(msg.x * 1e4)), int(round(msg.y * 1e4))
            else:
                x, y = int(round(msg.x)), int(round(msg.y))
        else:
            raise TypeError(f"not a mission item message: {kind}")
        mtype = getattr(msg, "mission_type", 0) if mission_type is None else mission_type
        return cls(msg.seq, msg.frame, msg.command, msg.param1, msg.param2, msg.param3, msg.param4,
                   x, y, msg.z, msg.autocontinue, msg.current, mtype)

    # -- conversion ---------------------------------------------------------------------------
    def to_message(self, target_system: int, target_component: int):
        """The ``MISSION_ITEM_INT`` message (pymavlink object, not packed) addressed to a target."""
        return mavlink.MAVLink_mission_item_int_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4, self.x, self.y,
            self.z, self.mission_type)

    def to_legacy_message(self, target_system: int, target_component: int):
        """The deprecated float ``MISSION_ITEM`` (degrees in global frames), for legacy requests."""
        if self.frame in GLOBAL_FRAMES:
            x, y = from_e7(self.x), from_e7(self.y)
        elif self.frame in LOCAL_FRAMES:
            x, y = self.x / 1e4, self.y / 1e4
        else:
            x, y = float(self.x), float(self.y)
        return mavlink.MAVLink_mission_item_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4, x, y, self.z,
            self.mission_type)

    @property
    def is_global(self) -> bool:
        """True if x/y hold a latitude/longitude (degE7)."""
        return self.frame in GLOBAL_FRAMES

    @property
    def lat(self) -> float:
        """Latitude in degrees (global frames only)."""
        return from_e7(self.x)

    @property
    def lon(self) -> float:
        """Longitude in degrees (global frames only)."""
        return from_e7(self.y)

    @property
    def params(self) -> tuple[float, float, float, float]:
        return (self.param1, self.param2, self.param3, self.param4)

    def with_seq(self, seq: int, current: int | None = None) -> MissionItem:
        return replace(self, seq=seq, current=self.current if current is None else current)

    def matches(self, other: MissionItem, *, xy_tolerance: int = 0, z_tolerance_m: float = 0.0) -> bool:
        """Same item as on the wire: NaN equals NaN, floats compared at float32 precision.

        ``xy_tolerance`` (degE7 units) and ``z_tolerance_m`` allow for autopilots that round on
        storage (ArduPilot). ``current`` is not compared: autopilots rewrite it.
        """
        for f in fields(self):
            name = f.name
            if name == "current":
                continue
            a, b = getattr(self, name), getattr(other, name)
            if name in ("x", "y"):
                if abs(a - b) > xy_tolerance:
                    return False
            elif isinstance(a, float):
                fa, fb = float(np.float32(a)), float(np.float32(b))
                if math.isnan(fa) or math.isnan(fb):
                    if not (math.isnan(fa) and math.isnan(fb)):
                        return False
                elif abs(fa - fb) > (z_tolerance_m if name == "z" else 0.0):
                    return False
            elif a != b:
                return False
        return True


def local_xy(value_m: float, name: str) -> int:
    """A local-frame x / y in metres as MISSION_ITEM_INT's int32 (metres times 1e4); ``ValueError``
    naming ``name`` if it is NaN, infinite or too large (beyond about 214 km)."""
    if not math.isfinite(value_m) or abs(value_m) > 3e5 or not _INT32[0] <= round(value_m * 1e4) <= _INT32[1]:
        raise ValueError(f"{name}={value_m!r} m does not fit a local-frame int32 (metres x 1e4)")
    return int(round(value_m * 1e4))


def items_match(a: Sequence[MissionItem], b: Sequence[MissionItem], **tolerances) -> bool:
    """Two plans are the same item by item (see :meth:`MissionItem.matches`)."""
    return len(a) == len(b) and all(x.matches(y, **tolerances) for x, y in zip(a, b, strict=True))


def renumber(items: Iterable[MissionItem], mission_type: int | None = None) -> tuple[MissionItem, ...]:
    """Sequence numbers 0..n-1 in order; ``current`` = 1 on item 0 only (what MAVSDK insists on)."""
    out = []
    for i, item in enumerate(items):
        item = replace(item, seq=i, current=1 if i == 0 else 0)
        if mission_type is not None:
            item = replace(item, mission_type=mission_type)
        out.append(item)
    return tuple(out)


def enu_item(
    seq: int,
    command: int,
    point_enu: Sequence[float],
    origin: Origin,
    *,
    home_z_m: float = 0.0,
    frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    params: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION,
) -> MissionItem:
    """An item at a local ENU point (metres, the world's ``origin``).

    The altitude written is ``z - home_z_m`` in the relative frame 6 (home at ENU height
    ``home_z_m``), ``origin.alt + z`` AMSL in frame 5, and ``z`` in the terrain frame 11 (ground at
    z = 0 in our worlds).
    """
    return enu_items(command, [point_enu], origin, home_z_m=home_z_m, frame=frame, params=params,
                     mission_type=mission_type, seq=seq)[0]


def enu_items(
    command: int,
    points_enu,
    origin: Origin,
    *,
    home_z_m: float = 0.0,
    frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    params: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION,
    seq: int = 0,
) -> list[MissionItem]:
    """:func:`enu_item` for each point of an (n, 3) array of ENU metres, converted to geodetic in one
    vectorised call (numbered ``seq``; renumber when assembling)."""
    lat_e7, lon_e7, alts = enu_positions(points_enu, origin, home_z_m=home_z_m, frame=frame)
    p1, p2, p3, p4 = (list(params) + [0.0] * 4)[:4]
    return [MissionItem(seq, frame, command, p1, p2, p3, p4, la, lo, a, 1, 0, mission_type)
            for la, lo, a in zip(lat_e7, lon_e7, alts, strict=True)]


def enu_positions(points_enu, origin: Origin, *, home_z_m: float = 0.0,
                  frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                  ) -> tuple[list[int], list[int], list[float]]:
    """The x (lat degE7), y (lon degE7) and z (metres, in ``frame``: see :func:`enu_item`) of mission items
    at an (n, 3) array of ENU points, in one vectorised conversion (pymap3d costs the same per call for
    one point as for a hundred)."""
    pts = np.asarray(points_enu, dtype=float).reshape(-1, 3)
    if frame not in GLOBAL_INT_FRAMES:
        raise ValueError(f"enu_item: frame {frame} is not one of 5, 6, 11")
    if not len(pts):
        return [], [], []
    lat, lon, alt_amsl = enu_to_geodetic(pts[:, 0], pts[:, 1], pts[:, 2], origin)
    if frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT:
        alts = pts[:, 2] - home_z_m
    elif frame == mavlink.MAV_FRAME_GLOBAL_INT:
        alts = np.asarray(alt_amsl, dtype=float).reshape(-1)
    else:
        alts = pts[:, 2]
    return (to_e7(np.atleast_1d(lat)).tolist(), to_e7(np.atleast_1d(lon)).tolist(),
            [float(a) for a in alts])
