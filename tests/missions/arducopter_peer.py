"""An ArduCopter 4.5.7 stand-in on real UDP for the missions tests, made with pymavlink and our own server
side, following the SITL recording in /work/shared/reference/ardupilot-copter-4.5.7-wire.md:

* HEARTBEAT type 2 / autopilot 3, ArduCopter mode numbers and base_mode (81 STABILIZE, 89 GUIDED, +128
  armed; :func:`missions.modes.mode_command`), system_status 3 on the ground, 4 flying;
* for ``boot_s`` after start, MISSION_COUNT is answered MISSION_ACK NO_SPACE + STATUSTEXT "Only 0 items
  are supported";
* items asked for with MISSION_REQUEST (id 40); stored as ArduPilot stores them
  (:func:`missions.ardupilot_storage.stored_item`, fence and rally too), seq 0 replaced by its own home (frame 0, AMSL);
  "Flight plan received" after an upload;
* DO_SET_MODE, arming refused in AUTO ("Arm: Mode not armable"), MAV_CMD_MISSION_START needed in AUTO on
  the ground; then one item every ``step_s``: "Mission: N ...", MISSION_ITEM_REACHED, MISSION_CURRENT
  (total = stored items - 1, state 3 ACTIVE, 5 COMPLETE), landing, "Disarming motors";
* EXTENDED_SYS_STATE only after MAV_CMD_SET_MESSAGE_INTERVAL for message 245;
* faults: ``fence_breach_at`` (FENCE_STATUS breach and RTL, as FENCE_ACTION 1) and ``rtl_at`` (a switch to
  RTL by itself) at a planned item index.

The simulator's ArduCopter personality (``skyrelay sim --autopilot ardupilot``) covers the same behaviours
in ``test_mission_ardupilot.py`` (the ``ap_sim`` tests); this stand-in stays for faults on cue.
"""

from __future__ import annotations

import socket
import threading
import time

from pymavlink.dialects.v20 import common as mavlink

from missions.ardupilot_storage import stored_item
from missions.items import MissionItem
from missions.modes import ARDUPILOT, mode_command
from missions.transfer import MissionTransferServer
from planner.geo import to_e7

HOME = (-35.3632621, 149.1652374, 584.09)  # the SITL's CMAC home, AMSL
_BY_NUMBER = {mode_command(ARDUPILOT, n).custom_mode: n for n in ("STABILIZE", "AUTO", "GUIDED", "LOITER",
                                                                   "RTL", "LAND", "BRAKE")}


class ArduCopterPeer:
    """See the module docstring. ``commands`` records (command, param1, param2) of every COMMAND_LONG."""

    def __init__(self, client_port: int, *, boot_s: float = 0.0, step_s: float = 0.05,
                 fence_breach_at: int | None = None, rtl_at: int | None = None) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.005)
        self.client = ("127.0.0.1", client_port)
        self.boot_until = time.monotonic() + boot_s
        self.step_s = step_s
        self.fence_breach_at, self.rtl_at = fence_breach_at, rtl_at
        home = MissionItem(0, mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_CMD_NAV_WAYPOINT,
                           x=to_e7(HOME[0]), y=to_e7(HOME[1]), z=HOME[2])
        self.server = MissionTransferServer(
            1, 1, legacy_requests=True,
            store_item=lambda it: home if it.mission_type == 0 and it.seq == 0 else stored_item(it))
        self.mav = mavlink.MAVLink(None, 1, 1)
        self.parser = mavlink.MAVLink(None)
        self.mode, self.armed, self.status = 0, False, 3
        self.commands: list[tuple[int, float, float]] = []
        self.requests: list[str] = []
        self.extended_sys_state = False
        self.flight: dict | None = None
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    # -- wire ---------------------------------------------------------------------------------
    def send(self, msg) -> None:
        with self.lock:
            buf = msg.pack(self.mav)
            self.mav.seq = (self.mav.seq + 1) % 256
            self.sock.sendto(buf, self.client)

    def text(self, text: str, severity: int = 6) -> None:
        self.send(mavlink.MAVLink_statustext_message(severity, text.encode()))

    def heartbeat(self) -> None:
        base = mode_command(ARDUPILOT, _BY_NUMBER[self.mode]).base_mode | (128 if self.armed else 0)
        self.send(mavlink.MAVLink_heartbeat_message(2, 3, base, self.mode, self.status, 3))

    def _run(self) -> None:
        next_hb = next_ext = 0.0
        deadline = time.monotonic() + 60  # bounded: no test runs this long
        while not self._stop.is_set() and time.monotonic() < deadline:
            now = time.monotonic()
            if now >= next_hb:
                self.heartbeat()
                next_hb = now + 0.1
            if self.extended_sys_state and now >= next_ext:
                self.send(mavlink.MAVLink_extended_sys_state_message(0, 2 if self.status == 4 else 1))
                next_ext = now + 0.1
            try:
                data, _ = self.sock.recvfrom(65535)
            except (TimeoutError, OSError):
                data = b""
            for msg in (self.parser.parse_buffer(data) or []) if data else []:
                self._handle(msg, time.monotonic())
            self._emit(self.server.poll(time.monotonic()))
            self._fly(time.monotonic())

    def _emit(self, step) -> None:
        for m in step.messages:
            if m.get_type() in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
                self.requests.append(m.get_type())
            self.send(m)
        for ev in step.events:
            if type(ev).__name__ == "PlanAccepted" and ev.mission_type == 0:
                self.text("Flight plan received")

    # -- behaviour ----------------------------------------------------------------------------
    def _handle(self, msg, now: float) -> None:
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and msg.mission_type == 0 and now < self.boot_until:
            self.send(mavlink.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(), 4, 0))
            self.text("Only 0 items are supported", 4)
            return
        if kind == "COMMAND_LONG":
            self.commands.append((msg.command, msg.param1, msg.param2))
            self.send(mavlink.MAVLink_command_ack_message(msg.command, self._command(msg)))
            return
        self._emit(self.server.handle(msg, now))

    def _command(self, msg) -> int:
        if msg.command == mavlink.MAV_CMD_DO_SET_MODE:  # param2 = mode number
            self.mode = int(msg.param2)
            return 0
        if msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            if msg.param1 == 1 and self.mode == 3:
                self.text("Arm: Mode not armable", 3)
                return 4
            self.armed = msg.param1 == 1
            self.text("Arming motors" if self.armed else "Disarming motors")
            return 0
        if msg.command == mavlink.MAV_CMD_MISSION_START:
            if not (self.armed and self.mode == 3):
                return 4
            self.flight = {"index": 0, "next_s": time.monotonic() + self.step_s}
            self.status = 4
            return 0
        if (msg.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL
                and msg.param1 == mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE):
            self.extended_sys_state = True
        return 0

    def _fly(self, now: float) -> None:
        f = self.flight
        if f is None or now < f["next_s"] or self.mode != 3:
            return
        plan = self.server.plan(0)
        planned = len(plan) - 1
        i = f["index"]
        f["next_s"] = now + self.step_s
        if i == self.fence_breach_at:
            self.send(mavlink.MAVLink_fence_status_message(1, 1, 1, 0))
            self.text("Fence Breached", 2)
            self.mode, self.flight = 6, None  # FENCE_ACTION 1: RTL
            return
        if i == self.rtl_at:
            self.mode, self.flight = 6, None
            return
        seq = i + 1  # the vehicle's seq: home at 0
        self.text(f"Mission: {seq} {'Takeoff' if plan[seq].command == mavlink.MAV_CMD_NAV_TAKEOFF else 'WP'}")
        self.send(mavlink.MAVLink_mission_current_message(seq, planned, 3, 1))
        self.send(mavlink.MAVLink_mission_item_reached_message(seq))
        self.text(f"Reached command #{seq}")
        f["index"] = i + 1
        if f["index"] >= planned:
            self.status = 3
            self.send(mavlink.MAVLink_mission_current_message(seq, planned, 5, 1))
            self.flight = None

    def close(self) -> None:
        self._stop.set()
        self.thread.join(timeout=2)
        self.sock.close()
