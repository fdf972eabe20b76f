"""The client over real UDP on 127.0.0.1 against a small in-test vehicle built on our own server side
(``missions.transfer``): what the simulator does not do, a vehicle whose final ACKs never arrive,
refused commands, and a vehicle that disarms in the middle of its mission. (ArduPilot's conventions:
``test_mission_ardupilot.py``.)"""

from __future__ import annotations

import socket
import threading
import time

import pytest
from missions_fixtures import mission_plan
from pymavlink.dialects.v20 import common as mavlink

from missions.client import MissionClient
from missions.errors import MissionCommandError, MissionError
from missions.items import items_match
from missions.modes import Meaning
from missions.protocol import TransferTimeouts
from missions.transfer import MissionTransferServer
from tests.waiting import wait_until


class UdpVehicle:
    """A vehicle on a UDP socket: heartbeats to ``client_port``, mission server, scripted commands."""

    def __init__(self, client_port: int, autopilot: int, drop_accepted_acks: bool = False) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.01)
        self.client = ("127.0.0.1", client_port)
        self.autopilot = autopilot
        self.drop_accepted_acks = drop_accepted_acks
        self.server = MissionTransferServer(1, 1)
        self.mav = mavlink.MAVLink(None, 1, 1)
        self.parser = mavlink.MAVLink(None)
        self.base_mode = 1
        self.commands: list = []
        self.refuse: set[int] = set()
        #: command -> how many more times it is answered TEMPORARILY_REJECTED before it is accepted
        self.not_yet: dict[int, int] = {}
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def send(self, msg) -> None:
        with self.lock:
            buf = msg.pack(self.mav)
            self.mav.seq = (self.mav.seq + 1) % 256
            self.sock.sendto(buf, self.client)

    def _run(self) -> None:
        next_hb = 0.0
        deadline = time.monotonic() + 120  # bounded: no test runs this long
        while not self._stop.is_set() and time.monotonic() < deadline:
            now = time.monotonic()
            if now >= next_hb:
                self.send(mavlink.MAVLink_heartbeat_message(2, self.autopilot, self.base_mode, 0, 4, 3))
                next_hb = now + 0.2
            try:
                data, _ = self.sock.recvfrom(65535)
            except (TimeoutError, OSError):
                data = b""
            for msg in (self.parser.parse_buffer(data) or []) if data else []:
                self._handle(msg, time.monotonic())
            self._emit(self.server.poll(time.monotonic()))

    def _handle(self, msg, now: float) -> None:
        if msg.get_type() == "COMMAND_LONG":
            self.commands.append((msg.command, msg.param1, msg.param2, msg.param3))
            result = 4 if msg.command in self.refuse else 0
            if result == 0 and self.not_yet.get(msg.command, 0) > 0:
                self.not_yet[msg.command] -= 1
                result = 1
                self.send(mavlink.MAVLink_statustext_message(2, b"Switching to Mission is currently not available\t"))
            if msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM and result == mavlink.MAV_RESULT_ACCEPTED:
                self.base_mode = 1 | (128 if msg.param1 == 1 else 0)
            self.send(mavlink.MAVLink_command_ack_message(msg.command, result))
            return
        self._emit(self.server.handle(msg, now))

    def _emit(self, step) -> None:
        for m in step.messages:
            if self.drop_accepted_acks and m.get_type() == "MISSION_ACK" and m.type == mavlink.MAV_MISSION_ACCEPTED:
                continue
            self.send(m)

    def close(self) -> None:
        self._stop.set()
        self.thread.join(timeout=2)
        self.sock.close()


def _heard(heard: list, kind: str, where) -> bool:
    """A message of type ``kind`` satisfying ``where`` is among those the client has handled."""
    return any(m.get_type() == kind and where(m) for m in list(heard))


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def vehicle_and_client(request):
    autopilot, drop = request.param
    port = free_port()
    timeouts = TransferTimeouts(silence_s=1.0)
    client = MissionClient(f"udpin:127.0.0.1:{port}", timeouts=timeouts)
    vehicle = UdpVehicle(port, autopilot, drop_accepted_acks=drop)
    try:
        client.wait_vehicle(1, timeout_s=5)
        yield vehicle, client
    finally:
        client.close()
        vehicle.close()


@pytest.mark.parametrize("vehicle_and_client", [(mavlink.MAV_AUTOPILOT_PX4, True)], indirect=True)
def test_lost_final_acks_are_resolved_by_reading_the_plan_back(vehicle_and_client):
    vehicle, client = vehicle_and_client
    plan = mission_plan(30)
    client.upload(plan)  # every ACK ACCEPTED is dropped: success comes from the read-back
    assert items_match(vehicle.server.plan(0), plan)
    vehicle.server.set_plan(mission_plan(2))  # the vehicle now holds something else
    vehicle.server._check_plan = lambda items: 5  # and rejects every upload (MAV_MISSION_INVALID)
    with pytest.raises(MissionError, match="INVALID"):
        client.upload(plan)


@pytest.mark.parametrize("vehicle_and_client", [(mavlink.MAV_AUTOPILOT_PX4, False)], indirect=True)
def test_refused_commands_and_disarm_mid_mission_are_errors(vehicle_and_client):
    vehicle, client = vehicle_and_client
    client.upload(mission_plan(4))
    vehicle.refuse.add(176)
    with pytest.raises(MissionCommandError, match="refused command 176"):
        client.start_mission()
    client.arm()
    heard: list = []  # what the client's reader has handled: its own subscriber was called first
    client.conn.subscribe(lambda msg, now_s: heard.append(msg))
    fut = client.follow_async()
    vehicle.send(mavlink.MAVLink_mission_current_message(1, 4, 3))
    vehicle.send(mavlink.MAVLink_mission_item_reached_message(0))
    # the client follows a flight: it has heard the vehicle armed and at item 1 before the disarm
    assert wait_until(lambda: _heard(heard, "HEARTBEAT", lambda m: m.base_mode & 128)
                      and _heard(heard, "MISSION_ITEM_REACHED", lambda m: m.seq == 0), 5.0)
    vehicle.send(mavlink.MAVLink_statustext_message(2, b"crashed: hit building"))
    assert wait_until(lambda: _heard(heard, "STATUSTEXT", lambda m: "crashed" in m.text), 5.0)
    vehicle.base_mode = 1
    with pytest.raises(MissionError, match="disarmed at mission item 1 .*crashed: hit building"):
        fut.result(timeout=5)
    ok = client.follow_async()
    vehicle.base_mode = 129
    vehicle.send(mavlink.MAVLink_mission_current_message(3, 4, 3))
    vehicle.send(mavlink.MAVLink_mission_item_reached_message(3))
    vehicle.send(mavlink.MAVLink_mission_current_message(3, 4, 5))
    assert ok.result(timeout=5).reached == 3


@pytest.mark.parametrize("vehicle_and_client", [(mavlink.MAV_AUTOPILOT_PX4, False)], indirect=True)
def test_temporarily_rejected_mission_mode_is_tried_again_while_patience_lasts(vehicle_and_client):
    """MAV_RESULT_TEMPORARILY_REJECTED "Retrying later should work" (MAVLink): PX4 v1.15.4 answers the
    mission-mode switch so until it has checked the mission just uploaded. ``start_flight`` waits it
    out for MISSION_MODE_PATIENCE_S; a plain command, or one whose patience is over, is refused with
    the result's name and the vehicle's words, each text once."""
    vehicle, client = vehicle_and_client
    client.upload(mission_plan(4))
    vehicle.not_yet[mavlink.MAV_CMD_DO_SET_MODE] = 1
    with pytest.raises(MissionCommandError, match="MAV_RESULT_TEMPORARILY_REJECTED.*currently not available"):
        client.start_mission()  # no patience: the first answer is the answer
    vehicle.not_yet[mavlink.MAV_CMD_DO_SET_MODE] = 2
    client.start_flight()  # arms, then DO_SET_MODE three times: rejected, rejected, accepted
    set_modes = [c for c in vehicle.commands if c[0] == mavlink.MAV_CMD_DO_SET_MODE]
    assert len(set_modes) == 4 and vehicle.not_yet[mavlink.MAV_CMD_DO_SET_MODE] == 0
    vehicle.not_yet[mavlink.MAV_CMD_DO_SET_MODE] = 10
    with pytest.raises(MissionCommandError) as refused:
        client.set_mode(Meaning.MISSION, patience_s=1.5)
    assert refused.value.result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    assert str(refused.value).count("currently not available") == 1
    assert 1 <= 10 - vehicle.not_yet[mavlink.MAV_CMD_DO_SET_MODE] <= 3  # tried again within its patience, not forever
