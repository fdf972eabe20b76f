"""What goes into the dispatch core and what comes out of it: plain, immutable records, no I/O.

Events in (:meth:`fleet.dispatch.core.DispatchCore.handle`): :class:`Snapshot` (one vehicle's telemetry
and mission progress), :class:`IoDone` (an upload / arm / start sequence or a read-back the driver ran
finished), :class:`NewOrder`, :class:`NoFly`, :class:`Tick` (the clock moved; the core checks its
waits). Actions out: :class:`Upload` (fence and rally if asked, the mission, then arm and start, or only
restart a flight under way, or only upload), :class:`Start` (arm and start the mission on board),
:class:`ReadBack` (download a vehicle's mission, on resume), :class:`Notify`
(a line for the display, the demo's fault injector). Holds and re-schedules are store writes plus a
``Notify``: the driver has nothing to do for them.

Units: seconds on the dispatcher's clock (the vehicles' ``time_boot_ms``), ENU metres of the world,
m/s with z up.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from fleet.jobs import Job
from missions.items import MissionItem
from planner import Prism

__all__ = ["Snapshot", "IoDone", "NewOrder", "NewOrders", "NoFly", "CancelOrder", "Tick",
           "Upload", "ReadBack", "Notify", "Event", "Action"]

#: EXTENDED_SYS_STATE landed states of a vehicle off the ground (taking off and landing count as in the air)
_IN_AIR_STATES = frozenset({mavlink.MAV_LANDED_STATE_IN_AIR, mavlink.MAV_LANDED_STATE_TAKEOFF,
                            mavlink.MAV_LANDED_STATE_LANDING})


@dataclass(frozen=True)
class Snapshot:
    """One vehicle as its own telemetry last described it.

    ``silent_s``: seconds since anything was heard (the link layer's clock, wall time: a vehicle that
    stops talking also stops its own clock); ``position``: ENU metres, None before the first fix;
    ``climb_mps``: vertical speed, up positive (GLOBAL_POSITION_INT ``vz`` negated); ``energy_j``:
    BATTERY_STATUS ``energy_consumed`` (hJ) in joules, None if the vehicle does not send it;
    ``mission_current`` / ``mission_total`` / ``mission_state``: MISSION_CURRENT's seq, item count
    (0: not sent) and MISSION_STATE (0: not sent, as PX4 v1.15); ``mission_ended``: the mission client's
    judgement that the mission has ended (:attr:`missions.progress.MissionProgress.finished`: COMPLETE,
    the last item reached, or the last item current and then disarmed); ``texts``: the
    STATUSTEXTs new since the previous snapshot; ``mode``: the meaning of the flight mode
    (:class:`missions.modes.Meaning` value: "mission", "rtl", "land", "hold", ...); ``remote_id_fault``:
    why the vehicle's Remote ID is not healthy (:func:`fleet.remote_id.remote_id_fault`), None if it is;
    ``remote_id_pending``: not judged yet (:func:`fleet.remote_id.remote_id_pending`), a take-off waits."""

    vehicle: str
    silent_s: float
    position: tuple[float, float, float] | None = None
    climb_mps: float = 0.0
    armed: bool = False
    mode: str = ""
    landed_state: int = 0
    system_status: int = 0
    battery_pct: float | None = None
    energy_j: float | None = None
    mission_current: int = 0
    mission_total: int = 0
    mission_state: int = 0
    texts: tuple[str, ...] = ()
    mission_ended: bool = False
    remote_id_fault: str | None = None
    remote_id_pending: bool = False

    @property
    def in_air(self) -> bool:
        return self.landed_state in _IN_AIR_STATES

    @property
    def on_ground(self) -> bool:
        return self.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND


@dataclass(frozen=True)
class IoDone:
    """The driver finished an action for ``vehicle``: ``kind`` "upload", "start" or "readback"; ``error`` the
    failure's text (None: it worked); ``items`` what a read-back found on board."""

    vehicle: str
    kind: str
    error: str | None = None
    items: tuple[MissionItem, ...] = ()


@dataclass(frozen=True)
class NewOrder:
    """A parcel that arrived during the run (its id must be new)."""

    job: Job


@dataclass(frozen=True)
class NewOrders:
    """Several parcels that arrived together, added in one go (their ids must be new)."""

    jobs: tuple[Job, ...]


@dataclass(frozen=True)
class NoFly:
    """A no-fly zone that applies from now on; ``lifted``: the zone of that id applies no more (the end
    of its time window)."""

    zone: Prism
    lifted: bool = False


@dataclass(frozen=True)
class CancelOrder:
    """Withdraw an order that has not left its pickup."""

    job: str


@dataclass(frozen=True)
class Tick:
    """The clock moved; nothing else happened."""


Event = Snapshot | IoDone | NewOrder | NewOrders | NoFly | CancelOrder | Tick


@dataclass(frozen=True)
class Upload:
    """Upload ``items`` to ``vehicle`` (verified by read-back), after ``fence``/``rally`` if given; then arm
    and start the mission, or only start it if ``restart`` (a re-planned flight already in the air), or
    nothing more if not ``start``: the leg waits on board, the vehicle on the ground, for its planned
    take-off (a :class:`Start` then)."""

    vehicle: str
    items: tuple[MissionItem, ...]
    fence: tuple[MissionItem, ...] | None = None
    rally: tuple[MissionItem, ...] | None = None
    restart: bool = False
    start: bool = True


@dataclass(frozen=True)
class Start:
    """Arm ``vehicle`` and start the mission already on board (uploaded by an ``Upload(start=False)``);
    the driver answers with ``IoDone(vehicle, "start")``."""

    vehicle: str


@dataclass(frozen=True)
class ReadBack:
    """Download the mission on board ``vehicle`` (resume: is it still flying the leg we stored?)."""

    vehicle: str


@dataclass(frozen=True)
class Notify:
    """Something for the display: ``kind`` as the old dispatcher's events, ``data`` with ``t_s``."""

    kind: str
    data: dict[str, Any] = field(default_factory=dict)


Action = Upload | Start | ReadBack | Notify
