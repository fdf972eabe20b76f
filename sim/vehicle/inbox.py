"""What a vehicle does with each message it receives (the inbox of :class:`~sim.vehicle.vehicle.Vehicle`).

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

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from missions.transfer import PlanAccepted, PlanCleared, SetCurrentRequested
from sim.vehicle.commands import handle_command
from sim.vehicle.fence import Fence
from sim.wire import modes
from sim.wire.params import decode_value, encode_value

__all__ = ["Inbox", "SUPPORTED_MISSION_COMMANDS"]

SUPPORTED_MISSION_COMMANDS = frozenset({16, 17, 19, 20, 21, 22, 177, 178, 211})
#: a setpoint farther than this from home (metres, any axis) is ignored, as is a NaN or an infinity
MAX_REACH_M = 100_000.0
MAV_MISSION_INVALID = 5
MAV_MISSION_NO_SPACE = 4


class Inbox:
    """Mixin of :class:`~sim.vehicle.vehicle.Vehicle`: message dispatch, parameters, mission storage."""

    def handle(self, msg, link, addr) -> None:
        """One decoded message from ``addr`` on ``link``."""
        kind = msg.get_type()
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            if msg.target_system in (0, self.sysid) and msg.target_component in (0, 1):
                handle_command(self, msg, link, addr)
        elif kind.startswith("MISSION_"):
            self._mission_message(kind, msg, src, link, addr)
        elif kind.startswith("OPEN_DRONE_ID_"):  # the ground's SYSTEM / OPERATOR_ID for the Remote ID
            if getattr(msg, "target_system", 0) in (0, self.sysid):
                self.remote_id.handle(msg, self.host.t)
        elif kind in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"):
            self._param_message(kind, msg, link, addr)
        elif kind == "PING":
            if msg.target_system == 0:
                self.reply(link, addr, mavlink.MAVLink_ping_message(msg.time_usec, msg.seq, src[0], src[1]))
        elif kind == "TIMESYNC":
            if msg.tc1 == 0:
                self.reply(link, addr, mavlink.MAVLink_timesync_message(int(self.host.wall_s() * 1e9),
                                                                        msg.ts1))
        elif kind in ("SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT"):
            if msg.target_system in (0, self.sysid):
                self.offboard_setpoint(msg)

    def _mission_message(self, kind: str, msg, src: tuple[int, int], link, addr) -> None:
        """A MISSION_* message: to the mission server, unless the personality refuses the upload first."""
        self._peers[src] = (link, addr)
        refusal = self.personality.mission_refusal(self) if kind == "MISSION_COUNT" else None
        if refusal is not None:  # not ready yet (ArduPilot while its storage boots)
            self.reply(link, addr, mavlink.MAVLink_mission_ack_message(src[0], src[1], MAV_MISSION_NO_SPACE,
                                                                       msg.mission_type))
            self.event(refusal, "warning")
            return
        try:
            step = self.missions.handle(msg, self.host.wall_s())
        except (ValueError, OverflowError):  # an item whose x/y (a NaN, an infinity) is no position
            self.reply(link, addr, mavlink.MAVLink_mission_ack_message(
                src[0], src[1], MAV_MISSION_INVALID, getattr(msg, "mission_type", 0)))
            return
        self._route(step, link, addr)

    def _param_message(self, kind: str, msg, link, addr) -> None:
        """PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET addressed to this vehicle (or to all)."""
        if msg.target_system not in (0, self.sysid):
            return
        if kind == "PARAM_REQUEST_LIST":
            for name in self.wire_params:
                self.reply(link, addr, self.param_value(name))
        elif kind == "PARAM_REQUEST_READ":
            name = msg.param_id if msg.param_index < 0 else self.wire_params.by_index(msg.param_index)
            if name in self.wire_params:
                self.reply(link, addr, self.param_value(name))
        elif kind == "PARAM_SET":
            if msg.param_id in self.wire_params:
                self._param_set(msg.param_id, msg.param_value)

    def _param_set(self, name: str, field: float) -> None:
        """PARAM_SET: store the value if it is in range, and answer PARAM_VALUE with what is stored
        now (the old value when rejected, as PX4 does for a value it refuses)."""
        try:
            self.wire_params.set(name, decode_value(field, self.wire_params.type_of(name)))
        except ValueError as exc:
            self.event(f"param rejected: {exc}"[:50], "warning")
        else:
            self.apply_params()
        self.broadcast(self.param_value(name))

    def param_value(self, name: str):
        table = self.wire_params
        kind = table.type_of(name)
        return mavlink.MAVLink_param_value_message(name.encode(), encode_value(table[name], kind), kind,
                                                   len(table), table.index(name))

    # ---- missions ----------------------------------------------------------------------------------
    def _route(self, step, link, addr) -> None:
        for m in step.messages:
            self.reply(link, addr, self._wire(m))
        self._plan_events(step.events)

    def _wire(self, m):
        """ArduPilot 4.5 asks for upload items with MISSION_REQUEST, not MISSION_REQUEST_INT."""
        if self.personality.legacy_requests and m.get_type() == "MISSION_REQUEST_INT":
            return mavlink.MAVLink_mission_request_message(m.target_system, m.target_component, m.seq,
                                                           m.mission_type)
        return m

    def _plan_events(self, events) -> None:
        for e in events:
            if isinstance(e, PlanAccepted):
                self._plan_stored(e.mission_type, self._as_stored(e.mission_type, e.items))
                if e.mission_type == 0 and self.personality.plan_received_text:
                    self.event(self.personality.plan_received_text)
            elif isinstance(e, PlanCleared):
                self._plan_stored(e.mission_type, ())
            elif isinstance(e, SetCurrentRequested):
                self.nav.set_current(e.seq)

    def poll_missions(self) -> None:
        """Run the mission server's timers (re-requests); replies go to the last peer's link/address."""
        deadline = self.missions.next_deadline()
        now = self.host.wall_s()
        if deadline is None or now < deadline:
            return
        step = self.missions.poll(now)
        for m in step.messages:
            peer = (m.target_system, m.target_component) if hasattr(m, "target_system") else None
            route = self._peers.get(peer) if peer else None
            if route is not None:
                self.reply(route[0], route[1], self._wire(m))
        self._plan_events(step.events)

    def _check_item(self, item) -> int:
        from missions.validation import check_item

        supported = SUPPORTED_MISSION_COMMANDS if item.mission_type == 0 else None
        return check_item(item, supported_commands=supported)

    def _plan_stored(self, mission_type: int, items) -> None:
        if mission_type == 0:
            self.nav.load(tuple(items))
            self.personality.mission_stored(self, self.nav.items)
        elif mission_type == 1:
            self.fence = Fence.from_items(items, self.host.origin)
        elif mission_type == 2:
            pts = [(it.x / 1e7, it.y / 1e7, self.home_geo[2] + it.z) for it in items]
            self.rally = self.host.to_enu(np.array(pts)) if pts else np.zeros((0, 3))

    def _as_stored(self, mission_type: int, items):
        """The plan as this autopilot keeps it (ArduPilot: its home at seq 0, unused parameters 0)."""
        stored = self.personality.stored_plan(self, mission_type, tuple(items))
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
        self.offboard_seen_s = self.host.t
        if self.mode != modes.OFFBOARD or not (msg.type_mask & 0b111) == 0:
            return
        h = self.home_enu
        if msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
            target = np.array([h[0] + msg.y, h[1] + msg.x, h[2] - msg.z])
        else:
            if not (abs(msg.lat_int) <= 900_000_000 and abs(msg.lon_int) <= 1_800_000_000):
                return
            target = self.host.to_enu(np.array([[msg.lat_int / 1e7, msg.lon_int / 1e7, msg.alt]]))[0]
        if np.isfinite(target).all() and np.abs(target - h).max() <= MAX_REACH_M:
            self.kin.target[self.i] = target
