"""Where PX4 and ArduPilot differ for missions, in one place.

:func:`profile_for` picks a :class:`AutopilotProfile` from a HEARTBEAT's ``autopilot`` field
(MAV_AUTOPILOT_PX4 = 12, MAV_AUTOPILOT_ARDUPILOTMEGA = 3; anything else is treated as PX4, the spec's
behaviour). What differs:

* **Home at seq 0** (ArduPilot): the vehicle's mission item 0 is its home. :meth:`to_vehicle` inserts a
  home item before an uploaded mission and :meth:`from_vehicle` removes it from a downloaded one, so
  callers always see the mission as planned. Fence and rally plans have no home item.
* **Atomic uploads** (PX4 keeps the old mission until the new one is accepted; ArduPilot writes items
  as they arrive, so a failed upload can leave "a mix of the original and new mission"): a failed
  ArduPilot upload says so in its error, and the client then clears the mission.
* **What the vehicle stores** is data of each profile: :attr:`AutopilotProfile.frames` (frame sent ->
  frame a MISSION_REQUEST_INT download returns: the frames that are one frame for that storage) and
  :attr:`AutopilotProfile.store` (which parameters are kept, and how), each from the autopilot's own
  source (PX4 v1.15 ``src/modules/mavlink/mavlink_mission.cpp`` ``parse_mavlink_mission_item`` /
  ``format_mavlink_mission_item``; ArduCopter 4.5 ``libraries/AP_Mission/AP_Mission.cpp``
  ``mavlink_int_to_mission_cmd`` / ``mission_cmd_to_mavlink_int``):

  ===========  =====================================  ==========================================
  frames       PX4 v1.15                              ArduCopter 4.5
  ===========  =====================================  ==========================================
  0, 5         5 (GLOBAL_INT)                         0 (GLOBAL)
  3, 6         6 (GLOBAL_RELATIVE_ALT_INT)            3 (GLOBAL_RELATIVE_ALT)
  10, 11       refused (UNSUPPORTED_FRAME)            10 (GLOBAL_TERRAIN_ALT)
  2            2 (MISSION)                            0 (GLOBAL)
  ===========  =====================================  ==========================================

  (ArduPilot: a command whose position it does not store, RTL or a DO_ item, reads back in frame 0
  at 0, 0, 0 whatever its frame; PX4 takes such items only in frame 2.) The PX4 row 3, 6 is what
  ``shared/reference/px4-v1.15.4-sitl-wire.md`` records: an item sent in frame 3 reads back in 6.

  PX4 keeps the fields its ``mission_item_s`` has per command (a yaw wrapped to [0, 360), LOITER_TIME's
  flags as 0 / 1, the rest 0; :mod:`missions.px4_storage`); ArduPilot keeps only the parameters a
  command uses, reads unused ones back as 0 so that a NaN yaw becomes 0.0, drops the position of RTL
  and DO_* items and keeps altitudes in centimetres (:mod:`missions.ardupilot_storage`).
  :meth:`AutopilotProfile.as_stored` turns the planned items into what a download returns through
  them, and the verify step compares that, within :attr:`verify_xy_tolerance` /
  :attr:`verify_z_tolerance_m` (float32 arithmetic on the vehicle): there is no per-family case in the
  comparison. Fence and rally stores keep less still (PX4: fence items in frame 5; ArduPilot: fence
  items in frame 0 with z = 0, rally points in frame 3 with whole metres).
* **Modes**: :attr:`AutopilotProfile.family` names the family for :mod:`missions.modes`, which decodes
  and encodes both through pymavlink's tables (PX4 main/sub modes, ArduCopter mode numbers).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

from pymavlink.dialects.v20 import common as mavlink

from missions import ardupilot_storage, modes, px4_storage
from missions.items import MissionItem, renumber

__all__ = ["AutopilotProfile", "PX4", "ARDUPILOT", "profile_for"]



@dataclass(frozen=True)
class AutopilotProfile:
    """Mission-related behaviour of one autopilot family (``family``: :data:`missions.modes.PX4` or
    :data:`missions.modes.ARDUPILOT`)."""

    name: str
    family: str
    home_at_seq0: bool
    atomic_upload: bool
    verify_xy_tolerance: int
    verify_z_tolerance_m: float
    #: frame sent -> frame a download returns (absent: refused); see the module docstring
    frames: Mapping[int, int]
    #: one planned item (its ``mission_type`` set) -> the item as the vehicle stores and returns it
    store: Callable[[MissionItem], MissionItem]

    def set_mode_params(self, meaning: modes.Meaning) -> tuple[float, float, float]:
        """MAV_CMD_DO_SET_MODE param1..3 for the family's mode of that meaning (see :mod:`missions.modes`)."""
        return modes.mode_command(self.family, meaning).set_mode_params

    def to_vehicle(self, items: Sequence[MissionItem], mission_type: int,
                   home: tuple[float, float, float] | None = None) -> tuple[MissionItem, ...]:
        """The items as this autopilot wants them uploaded (ArduPilot: a home item at seq 0;
        ``home`` is (lat deg, lon deg, alt m AMSL), the first item's position at 0 m if None)."""
        if not (self.home_at_seq0 and mission_type == mavlink.MAV_MISSION_TYPE_MISSION and items):
            return tuple(items)
        if home is None:
            first = next((i for i in items if i.is_global), items[0])
            home = (first.lat, first.lon, 0.0)
        home_item = MissionItem.at(0, mavlink.MAV_CMD_NAV_WAYPOINT, home[0], home[1], home[2],
                                   frame=mavlink.MAV_FRAME_GLOBAL)
        return renumber([home_item, *items], mission_type)

    def as_stored(self, items: Sequence[MissionItem], mission_type: int) -> tuple[MissionItem, ...]:
        """The planned items (no home item) as this autopilot stores them, i.e. as a download returns them."""
        return tuple(self.store(replace(i, mission_type=mission_type)) for i in items)

    def from_vehicle(self, items: Sequence[MissionItem], mission_type: int) -> tuple[MissionItem, ...]:
        """The downloaded items as planned (ArduPilot: item 0, the home, removed)."""
        if self.home_at_seq0 and mission_type == mavlink.MAV_MISSION_TYPE_MISSION and items:
            return renumber(items[1:], mission_type)
        return tuple(items)

    def mission_seq(self, vehicle_seq: int) -> int:
        """A vehicle's seq (MISSION_CURRENT, MISSION_ITEM_REACHED) as an index into the planned items."""
        return vehicle_seq - 1 if self.home_at_seq0 else vehicle_seq

    def vehicle_seq(self, mission_seq: int) -> int:
        return mission_seq + 1 if self.home_at_seq0 else mission_seq


PX4 = AutopilotProfile("PX4", modes.PX4, home_at_seq0=False, atomic_upload=True, verify_xy_tolerance=0,
                       verify_z_tolerance_m=0.0, frames=px4_storage.FRAME_READ_BACK,
                       store=px4_storage.stored_item)
ARDUPILOT = AutopilotProfile("ArduPilot", modes.ARDUPILOT, home_at_seq0=True, atomic_upload=False,
                             verify_xy_tolerance=1, verify_z_tolerance_m=0.01,
                             frames=ardupilot_storage.FRAME_READ_BACK, store=ardupilot_storage.stored_item)


def profile_for(autopilot: int) -> AutopilotProfile:
    """Profile from HEARTBEAT.autopilot (MAV_AUTOPILOT)."""
    return ARDUPILOT if modes.family_of(autopilot) == modes.ARDUPILOT else PX4
