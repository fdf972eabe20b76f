"""What a vehicle does with each message it receives: an object the vehicle holds, owning the mission
server and the peers it answers.

COMMAND_LONG / COMMAND_INT go to :mod:`sim.vehicle.commands`; MISSION_* to the mission server
(``missions.transfer.MissionTransferServer``, one implementation for both ends), whose replies go to
the sender and whose timers (re-requests) run on the wall clock; PARAM_* to the parameter table;
PING and TIMESYNC are echoed; position setpoints feed OFFBOARD; OPEN_DRONE_ID_* from the ground go to
the vehicle's Remote ID (:mod:`sim.vehicle.remote_id`). Messages addressed to another
system are ignored. Any valid message is survivable: a PARAM_SET that is NaN or out of range is
refused (PARAM_VALUE with the old value), a setpoint that is not finite or more than
``MAX_REACH_M`` from home is ignored, a mission item the mission server cannot even decode (a
MISSION_ITEM whose float x is NaN) is answered with MISSION_ACK ``MAV_MISSION_INVALID``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Protocol

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from missions.transfer import MissionTransferServer, PlanAccepted, PlanCleared, SetCurrentRequested
from sim.vehicle.ardupilot import WireParameters
from sim.vehicle.fence import FenceMonitor
from sim.vehicle.host import EventSink, VehicleHost
from sim.vehicle.navigator import DO_COMMANDS, NAV_COMMANDS, Navigator
from sim.vehicle.personality import Px4
from sim.vehicle.physics import KinematicArray
from sim.vehicle.remote_id import RemoteId
from sim.wire import modes
from sim.wire.link import Address, Link
from sim.wire.params import ParameterTable, decode_value, encode_value

__all__ = ["VehicleInbox", "InboxVehicle", "SUPPORTED_MISSION_COMMANDS"]

#: the mission items the navigator flies: its NAV and DO commands
SUPPORTED_MISSION_COMMANDS = NAV_COMMANDS | DO_COMMANDS
#: a setpoint farther than this from home (metres, any axis) is ignored, as is a NaN or an infinity
MAX_REACH_M = 100_000.0


class InboxVehicle(Protocol):
    """What the inbox reads and changes of its vehicle (:class:`~sim.vehicle.vehicle.Vehicle`)."""

    i: int
    sysid: int
    host: VehicleHost
    kin: KinematicArray
    params: ParameterTable
    wire_params: ParameterTable | WireParameters
    personality: Px4
    remote_id: RemoteId
    nav: Navigator
    mode: modes.Mode
    home_geo: tuple[float, float, float]
    home_enu: np.ndarray
    fence: FenceMonitor
    rally: np.ndarray
    offboard_seen_s: float
    event: EventSink

    def apply_params(self) -> None: ...

    def broadcast(self, msg) -> None: ...

    def reply(self, link: Link, addr: Address, msg) -> None: ...


#: what the inbox does with a COMMAND_LONG / COMMAND_INT addressed to its vehicle
CommandHandler = Callable[[object, Link, Address], None]


class _Capacity(Mapping):
    """The mission server's storage per plan type, read live from ``MIS_MAX_ITEMS``."""

    def __init__(self, params: ParameterTable) -> None:
        self._params = params

    def __getitem__(self, mission_type: int) -> int:
        if mission_type not in (0, 1, 2):
            raise KeyError(mission_type)
        return int(self._params["MIS_MAX_ITEMS"])

    def __iter__(self) -> Iterator[int]:
        return iter((0, 1, 2))

    def __len__(self) -> int:
        return 3


class VehicleInbox:
    """Message dispatch, parameters and mission storage of one vehicle. ``command`` handles the
    vehicle's commands (:func:`sim.vehicle.commands.handle_command` bound to the vehicle)."""

    def __init__(self, vehicle: InboxVehicle, command: CommandHandler) -> None:
        self._v = vehicle
        self._command = command
        #: the mission server (``missions.transfer``, one implementation for both ends)
        self.missions = MissionTransferServer(vehicle.sysid, 1, max_items=_Capacity(vehicle.params),
                                              check_item=_check_item)
        #: where each peer (system, component) last spoke from: the mission timers' replies go there
        self._peers: dict[tuple[int, int], tuple[Link, Address]] = {}

    def handle(self, msg, link: Link, addr: Address) -> None:
        """One decoded message from ``addr`` on ``link``."""
        v = self._v
        kind = msg.get_type()
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            if msg.target_system in (0, v.sysid) and msg.target_component in (0, 1):
                self._command(msg, link, addr)
        elif kind.startswith("MISSION_"):
            self._mission_message(kind, msg, src, link, addr)
        elif kind.startswith("OPEN_DRONE_ID_"):  # the ground's SYSTEM / OPERATOR_ID for the Remote ID
            if getattr(msg, "target_system", 0) in (0, v.sysid):
                v.remote_id.handle(msg, v.host.t)
        elif kind in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"):
            self._param_message(kind, msg, link, addr)
        elif kind == "PING":
            if msg.target_system == 0:
                v.reply(link, addr, mavlink.MAVLink_ping_message(msg.time_usec, msg.seq, src[0], src[1]))
        elif kind == "TIMESYNC":
            if msg.tc1 == 0:
                v.reply(link, addr, mavlink.MAVLink_timesync_message(int(v.host.wall_s() * 1e9), msg.ts1))
        elif kind in ("SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT"):
            if msg.target_system in (0, v.sysid):
                self.offboard_setpoint(msg)

    def _mission_message(self, kind: str, msg, src: tuple[int, int], link, addr) -> None:
        """A MISSION_* message: to the mission server, unless the personality refuses the upload first."""
        v = self._v
        self._peers[src] = (link, addr)
        refusal = v.personality.mission_refusal(v) if kind == "MISSION_COUNT" else None
        if refusal is not None:  # not ready yet (ArduPilot while its storage boots)
            v.reply(link, addr, mavlink.MAVLink_mission_ack_message(src[0], src[1], mavlink.MAV_MISSION_NO_SPACE,
                                                                    msg.mission_type))
            v.event(refusal, "warning")
            return
        try:
            step = self.missions.handle(msg, v.host.wall_s())
        except (ValueError, OverflowError):  # an item whose x/y (a NaN, an infinity) is no position
            v.reply(link, addr, mavlink.MAVLink_mission_ack_message(
                src[0], src[1], mavlink.MAV_MISSION_INVALID, getattr(msg, "mission_type", 0)))
            return
        self._route(step, link, addr)

    def _param_message(self, kind: str, msg, link, addr) -> None:
        """PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET addressed to this vehicle (or to all)."""
        v = self._v
        if msg.target_system not in (0, v.sysid):
            return
        if kind == "PARAM_REQUEST_LIST":
            for name in v.wire_params:
                v.reply(link, addr, self.param_value(name))
        elif kind == "PARAM_REQUEST_READ":
            name = msg.param_id if msg.param_index < 0 else v.wire_params.by_index(msg.param_index)
            if name in v.wire_params:
                v.reply(link, addr, self.param_value(name))
        elif kind == "PARAM_SET":
            if msg.param_id in v.wire_params:
                self._param_set(msg.param_id, msg.param_value)

    def _param_set(self, name: str, field: float) -> None:
        """PARAM_SET: store the value if it is in range, and answer PARAM_VALUE with what is stored
        now (the old value when rejected, as PX4 does for a value it refuses)."""
        v = self._v
        try:
            v.wire_params.set(name, decode_value(field, v.wire_params.type_of(name)))
        except ValueError as exc:
            v.event(f"param rejected: {exc}"[:50], "warning")
        else:
            v.apply_params()
        v.broadcast(self.param_value(name))

    def param_value(self, name: str):
        v = self._v
        table = v.wire_params
        kind = table.type_of(name)
        return mavlink.MAVLink_param_value_message(name.encode(), encode_value(table[name], kind), kind,
                                                   len(table), table.index(name))

    # ---- missions ----------------------------------------------------------------------------------
    def _route(self, step, link, addr) -> None:
        v = self._v
        for m in step.messages:
            v.reply(link, addr, self._wire(m))
        self._plan_events(step.events)

    def _wire(self, m):
        """ArduPilot 4.5 asks for upload items with MISSION_REQUEST, not MISSION_REQUEST_INT."""
        v = self._v
        if v.personality.legacy_requests and m.get_type() == "MISSION_REQUEST_INT":
            return mavlink.MAVLink_mission_request_message(m.target_system, m.target_component, m.seq,
                                                           m.mission_type)
        return m

    def _plan_events(self, events) -> None:
        v = self._v
        for e in events:
            if isinstance(e, PlanAccepted):
                self._plan_stored(e.mission_type, self._as_stored(e.mission_type, e.items))
                if e.mission_type == 0 and v.personality.plan_received_text:
                    v.event(v.personality.plan_received_text)
            elif isinstance(e, PlanCleared):
                self._plan_stored(e.mission_type, ())
            elif isinstance(e, SetCurrentRequested):
                v.nav.set_current(e.seq)

    def poll_missions(self) -> None:
        """Run the mission server's timers (re-requests); replies go to the last peer's link/address."""
        v = self._v
        deadline = self.missions.next_deadline()
        now = v.host.wall_s()
        if deadline is None or now < deadline:
            return
        step = self.missions.poll(now)
        for m in step.messages:
            peer = (m.target_system, m.target_component) if hasattr(m, "target_system") else None
            route = self._peers.get(peer) if peer else None
            if route is not None:
                v.reply(route[0], route[1], self._wire(m))
        self._plan_events(step.events)

    def _plan_stored(self, mission_type: int, items) -> None:
        v = self._v
        if mission_type == 0:
            v.nav.load(tuple(items))
            v.personality.mission_stored(v, v.nav.items)
        elif mission_type == 1:
            v.fence = FenceMonitor.from_items(items, v.host.origin)
        elif mission_type == 2:
            pts = [(it.x / 1e7, it.y / 1e7, v.home_geo[2] + it.z) for it in items]
            v.rally = v.host.to_enu(np.array(pts)) if pts else np.zeros((0, 3))

    def _as_stored(self, mission_type: int, items):
        """The plan as this autopilot keeps it (ArduPilot: its home at seq 0, unused parameters 0)."""
        v = self._v
        stored = v.personality.stored_plan(v, mission_type, tuple(items))
        if stored is None:
            return items
        self.missions.set_plan(stored, mission_type)
        return self.missions.plan(mission_type)

    def load_plan(self, items, mission_type: int = 0) -> None:
        """Store a plan without the protocol (in-process tests and benchmarks)."""
        self.missions.set_plan(items, mission_type)
        self._plan_stored(mission_type, self._as_stored(mission_type, self.missions.plan(mission_type)))

    # ---- offboard ----------------------------------------------------------------------------------
    def offboard_setpoint(self, msg) -> None:
        """A position setpoint: remembered (OFFBOARD needs a recent one) and followed in OFFBOARD."""
        v = self._v
        v.offboard_seen_s = v.host.t
        if v.mode != modes.OFFBOARD or not (msg.type_mask & 0b111) == 0:
            return
        h = v.home_enu
        if msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
            target = np.array([h[0] + msg.y, h[1] + msg.x, h[2] - msg.z])
        else:
            if not (abs(msg.lat_int) <= 900_000_000 and abs(msg.lon_int) <= 1_800_000_000):
                return
            target = v.host.to_enu(np.array([[msg.lat_int / 1e7, msg.lon_int / 1e7, msg.alt]]))[0]
        if np.isfinite(target).all() and np.abs(target - h).max() <= MAX_REACH_M:
            v.kin.target[v.i] = target


def _check_item(item) -> int:
    """The mission server's item check: MAV_MISSION_ACCEPTED or the MAV_MISSION_RESULT refusing it."""
    from missions.validation import check_item

    supported = SUPPORTED_MISSION_COMMANDS if item.mission_type == 0 else None
    return check_item(item, supported_commands=supported)
