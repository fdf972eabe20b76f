"""Our PX4 personality reports its readiness for the mode it is in, as PX4 v1.15.4 does: left in Mission
mode once its mission is cleared, a real PX4 SITL sent HEARTBEAT system_status UNINIT (0) and SYS_STATUS
without the pre-arm bit for minutes, and STANDBY with the bit at once after a switch to AUTO.LOITER
(``sim.vehicle.personality.Px4.ready_in_mode``; PX4's ``mavlink/streams/HEARTBEAT.hpp``). A ground
station reading only STANDBY would wait for ever: the mission suite waits for readiness before a
case's first upload (``test_mission_cli_autopilots.py``). ArduCopter's readiness does not depend on
its mode."""

from __future__ import annotations

import pytest
from missions_fixtures import mission_plan
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink
from sim_fixtures import open_swarm

from missions.client import MissionClient
from missions.modes import Meaning
from tests.waiting import wait_until


class ReadinessListener:
    """The vehicle's last HEARTBEAT status and pre-arm health bit, on its ground-station link."""

    def __init__(self, port: int) -> None:
        self.link = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=254)
        self.status: int | None = None
        self.prearm: bool | None = None

    def reads(self, status: int, prearm: bool) -> bool:
        msg = self.link.recv_match(type=["HEARTBEAT", "SYS_STATUS"], blocking=True, timeout=0.5)
        if msg is not None and msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
            self.status = msg.system_status
        elif msg is not None and msg.get_type() == "SYS_STATUS":
            self.prearm = bool(msg.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK)
        return self.status == status and self.prearm == prearm


@pytest.mark.parametrize("autopilot,cleared_status,cleared_prearm", [
    ("px4", mavlink.MAV_STATE_UNINIT, False),
    ("ardupilot", mavlink.MAV_STATE_STANDBY, True),
])
def test_mission_mode_without_a_mission_is_not_ready_on_px4_until_it_leaves_the_mode(
        autopilot, cleared_status, cleared_prearm):
    swarm = open_swarm(1, autopilot=autopilot)
    listener = ReadinessListener(swarm.ports(0)["gcs_remote"])
    try:
        with MissionClient(f"udpin:127.0.0.1:{swarm.ports(0)['api_remote']}") as c:
            c.wait_vehicle()
            c.upload(mission_plan(3))
            c.set_mode(Meaning.MISSION)  # disarmed, as a PX4 that landed at its mission's end
            assert wait_until(lambda: listener.reads(mavlink.MAV_STATE_STANDBY, True), 10.0, interval_s=0)
            c.clear()
            assert wait_until(lambda: listener.reads(cleared_status, cleared_prearm), 10.0, interval_s=0), \
                (listener.status, listener.prearm)
            c.set_mode(Meaning.HOLD)
            assert wait_until(lambda: listener.reads(mavlink.MAV_STATE_STANDBY, True), 10.0, interval_s=0)
    finally:
        listener.link.close()
        swarm.stop()
