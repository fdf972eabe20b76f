"""Remote ID on the ground side: what the fleet hears of each vehicle's Remote ID, whether that is healthy,
and the OPEN_DRONE_ID messages the operation sends as a ground station does. Sans-I/O: every call gets
the time from its caller (the vehicles' clock, seconds, as the dispatcher's).

**Health** (:func:`remote_id_fault`, our rule, from what the autopilots and QGroundControl check): a
vehicle's Remote ID is healthy when its OPEN_DRONE_ID_LOCATION arrives (the last one at most
:data:`MAX_AGE_S` old: PX4 and ArduPilot send it at 1 Hz, and ArduPilot's ``pre_arm_check`` allows its
inputs 3 s, ``max_age_ms``), its OPEN_DRONE_ID_BASIC_ID has been heard (the serial number a receiver
shows; PX4 sends it only when asked, so the driver asks), and, where the vehicle reports its broadcast
module's OPEN_DRONE_ID_ARM_STATUS (ArduPilot and PX4 with forwarding; QGroundControl reads it from
component 236, ``src/Vehicle/RemoteIDManager.cc`` ``_handleArmStatus``), the last one is at most
:data:`MAX_AGE_S` old and says GOOD_TO_ARM (QGroundControl's ``RID_TIMEOUT`` is 2.5 s). A vehicle that
never sent an ARM_STATUS is judged on the first two alone. What has never been heard in the first
:data:`LISTEN_S` seconds of listening is not judged yet (:func:`remote_id_pending`): the leg waits.

**What a ground station sends** (:class:`OperatorBroadcast`, as QGroundControl's ``RemoteIDManager``:
``_sendMessages`` every ``SENDING_RATE_MSEC`` 1000 ms): OPEN_DRONE_ID_SYSTEM with the operator's
position (``_sendSystem``: area count 1, radius 0, ceiling and floor -1000 unless known, the timestamp in
seconds since 2019-01-01), and OPEN_DRONE_ID_OPERATOR_ID (``_sendOperatorID``, sent "if the region we
have set is europe"). Ours: the operator is the depot (location type FIXED, as QGC's fixed position), the
area is the operation's (every vehicle, the radius that holds every station, the world's floor and
ceiling in metres AMSL), classification EU, category SPECIFIC (a delivery operation is not in the
"open" category), class UNDECLARED; one message to every vehicle of a network (target 0, broadcast)
rather than one per vehicle as QGC's, since the operator is the same for all of them. The rate is 1 Hz of
the vehicles' clock, not of the wall: at a simulator's speed-up a wall-clock second would leave
ArduPilot's 3 s window of vehicle time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

__all__ = ["RemoteIdSeen", "remote_id_fault", "remote_id_pending", "LISTEN_S", "OperatorInfo", "OperatorBroadcast",
           "MAX_AGE_S", "DEFAULT_OPERATOR_ID", "REMOTE_ID_MESSAGES"]

#: seconds (vehicles' clock) after which a LOCATION or ARM_STATUS is too old
MAX_AGE_S = 3.0
#: wall seconds the ground listens before a Remote ID never heard is a fault (BASIC_ID: ArduPilot's every
#: 3 s, PX4's when asked, again every 5 s)
LISTEN_S = 10.0
#: the operator id sent when the options give none: a placeholder that no authority issued (an EU
#: operator registration number goes here, e.g. "FIN87astrdge12k8")
DEFAULT_OPERATOR_ID = "SKYRELAY-OPERATOR"
#: the messages the telemetry links pass to :meth:`RemoteIdSeen.update`, from any component
REMOTE_ID_MESSAGES = frozenset({"OPEN_DRONE_ID_LOCATION", "OPEN_DRONE_ID_BASIC_ID", "OPEN_DRONE_ID_ARM_STATUS"})
_UTC_2019_S = 1_546_300_800
_NO_MAC = [0] * 20


@dataclass
class RemoteIdSeen:
    """What was last heard of one vehicle's Remote ID: times are the vehicles' clock (seconds),
    ``basic_id`` the UAS id of the last BASIC_ID, ``arm_status`` MAV_ODID_ARM_STATUS with its error."""

    location_s: float | None = None
    location_status: int | None = None
    basic_id: str | None = None
    arm_status: int | None = None
    arm_error: str = ""
    arm_status_s: float | None = None

    def copy(self) -> RemoteIdSeen:
        return RemoteIdSeen(self.location_s, self.location_status, self.basic_id, self.arm_status, self.arm_error,
                            self.arm_status_s)

    def update(self, msg, now_s: float | None) -> None:
        """One OPEN_DRONE_ID message of the vehicle, heard at ``now_s`` (None: no clock yet, not stamped)."""
        kind = msg.get_type()
        if kind == "OPEN_DRONE_ID_LOCATION":
            self.location_s, self.location_status = now_s, int(msg.status)
        elif kind == "OPEN_DRONE_ID_BASIC_ID":
            raw = bytes(msg.uas_id).split(b"\0", 1)[0]
            self.basic_id = raw.decode("ascii", "replace")
        elif kind == "OPEN_DRONE_ID_ARM_STATUS":
            error = msg.error if isinstance(msg.error, str) else msg.error.decode("ascii", "replace")
            self.arm_status, self.arm_error, self.arm_status_s = int(msg.status), error.rstrip("\0"), now_s


def remote_id_pending(seen: RemoteIdSeen, listening_s: float) -> bool:
    """Not judged yet: a LOCATION or a BASIC_ID has never been heard and the ground has listened for less
    than :data:`LISTEN_S` (wall seconds since the links opened: a resumed run's first turns come before
    the vehicles' next BASIC_ID). A leg waits rather than being refused."""
    return listening_s < LISTEN_S and (seen.location_s is None or seen.basic_id is None)


def remote_id_fault(seen: RemoteIdSeen, now_s: float, max_age_s: float = MAX_AGE_S) -> str | None:
    """Why the vehicle's Remote ID is not healthy now (the module docstring's rule), or None.

    >>> remote_id_fault(RemoteIdSeen(location_s=10.0, basic_id="SKYR70000000"), 11.0) is None
    True
    >>> remote_id_fault(RemoteIdSeen(location_s=10.0, basic_id="SKYR70000000"), 14.5)
    'no OPEN_DRONE_ID_LOCATION for 4.5 s'
    """
    if seen.location_s is None:
        return "no OPEN_DRONE_ID_LOCATION received"
    if now_s - seen.location_s > max_age_s:
        return f"no OPEN_DRONE_ID_LOCATION for {now_s - seen.location_s:.1f} s"
    if seen.basic_id is None:
        return "no OPEN_DRONE_ID_BASIC_ID received"
    if seen.arm_status is not None:
        if seen.arm_status_s is None or now_s - seen.arm_status_s > max_age_s:
            age = "" if seen.arm_status_s is None else f" for {now_s - seen.arm_status_s:.1f} s"
            return f"no OPEN_DRONE_ID_ARM_STATUS{age}"
        if seen.arm_status != mavlink.MAV_ODID_ARM_STATUS_GOOD_TO_ARM:
            return f"Remote ID module not ready: {seen.arm_error or 'PRE_ARM_FAIL_GENERIC'}"
    return None


@dataclass(frozen=True)
class OperatorInfo:
    """The operation as its OPEN_DRONE_ID_SYSTEM describes it: the operator's position (degrees, metres
    AMSL), the area (vehicles, radius metres, ceiling and floor metres AMSL) and the operator id."""

    lat: float
    lon: float
    alt_m: float
    area_count: int
    area_radius_m: float
    area_ceiling_m: float
    area_floor_m: float
    operator_id: str = DEFAULT_OPERATOR_ID


class OperatorBroadcast:
    """The ground station's Remote ID messages, once a second of the vehicles' clock (module docstring)."""

    def __init__(self, info: OperatorInfo, period_s: float = 1.0) -> None:
        self.info = info
        self.period_s = period_s
        self._next_s = -math.inf

    def due(self, now_s: float, utc_s: float) -> list:
        """The messages to send at ``now_s`` (vehicles' clock), none if it is not time; ``utc_s`` Unix seconds."""
        if now_s < self._next_s:
            return []
        self._next_s = now_s + self.period_s
        return [self.system(utc_s), self.operator_id()]

    def system(self, utc_s: float):
        i = self.info
        return mavlink.MAVLink_open_drone_id_system_message(
            0, 0, _NO_MAC, mavlink.MAV_ODID_OPERATOR_LOCATION_TYPE_FIXED, mavlink.MAV_ODID_CLASSIFICATION_TYPE_EU,
            int(round(i.lat * 1e7)), int(round(i.lon * 1e7)), max(1, min(int(i.area_count), 65535)),
            max(0, min(int(round(i.area_radius_m)), 65535)), float(i.area_ceiling_m), float(i.area_floor_m),
            mavlink.MAV_ODID_CATEGORY_EU_SPECIFIC, mavlink.MAV_ODID_CLASS_EU_UNDECLARED, float(i.alt_m),
            max(0, int(utc_s) - _UTC_2019_S))

    def operator_id(self):
        text = self.info.operator_id.encode("ascii", "replace")[:20]
        return mavlink.MAVLink_open_drone_id_operator_id_message(0, 0, _NO_MAC, mavlink.MAV_ODID_OPERATOR_ID_TYPE_CAA,
                                                                 text)
