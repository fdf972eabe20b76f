"""What the driver sends to the vehicles besides missions: the telemetry it asks for, how a leg is
started on each autopilot family, its MAVLink steps chained without blocking (one :class:`IoChain`
per vehicle, advanced by the driver's loop), and the operation's Remote ID as a ground station sends it
(:func:`operator_broadcast`, :mod:`fleet.remote_id`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Future

from pymavlink.dialects.v20 import common as mavlink

from fleet.instance import Instance
from fleet.remote_id import OperatorBroadcast, OperatorInfo
from missions.client_flight import MISSION_MODE_PATIENCE_S
from missions.errors import MissionError
from missions.modes import ARDUPILOT, Meaning
from planner import World

__all__ = ["IoChain", "TELEMETRY_RATES_HZ", "start_steps", "mode_step", "operator_broadcast",
           "BASIC_ID_RATE_HZ"]

#: message id -> Hz (0: off) asked of every vehicle with SET_MESSAGE_INTERVAL; in the vehicle's time.
#: Positions, battery, landed state and mission progress are what the core reads; the rest is turned off
#: (SYS_STATUS and HOME_POSITION too: BATTERY_STATUS carries the battery; 126 vehicles at speed-up 16
#: were 14,000 datagrams a wall second, the simulator's largest cost).
TELEMETRY_RATES_HZ = {
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 0.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 2.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 0.0,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 0.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 0.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 0.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
}
#: OPEN_DRONE_ID_BASIC_ID asked of every vehicle: PX4 streams LOCATION and SYSTEM at 1 Hz but BASIC_ID
#: only when asked (its docs, "Implementation"), and the health needs it (fleet.remote_id); asked again
#: every 5 s until one is heard. The Remote ID's other messages keep the vehicle's rates: in the
#: simulator a SET_MESSAGE_INTERVAL of them changes the broadcast itself (sim.vehicle.remote_id)
BASIC_ID_RATE_HZ = 0.2


class IoChain:
    """A vehicle's MAVLink steps in order; each step starts a future when the one before is done."""

    def __init__(self, kind: str, steps: list[Callable[[], Future]]) -> None:
        self.kind, self.steps, self.future, self.result = kind, list(steps), None, None

    def poll(self) -> tuple[bool, str | None]:
        """(finished, error)."""
        try:
            if self.future is not None:
                if not self.future.done():
                    return False, None
                self.result = self.future.result()
            if not self.steps:
                return True, None
            self.future = self.steps.pop(0)()
        except (MissionError, OSError) as exc:
            return True, str(exc)
        return False, None


def start_steps(client, sysid: int, *, arm: bool) -> list[Callable[[], Future]]:
    """Arm (unless already flying) and start the uploaded mission as the vehicle's family wants it, as
    :meth:`missions.client.MissionClient.start_flight` does: PX4 arms, then AUTO.MISSION; ArduCopter
    refuses to arm in AUTO (where its previous leg left it) and waits on the ground in AUTO for
    MAV_CMD_MISSION_START, so: GUIDED, arm, AUTO, MISSION_START. A restart (``arm`` False: a mission
    replaced in flight, the vehicle holding) on ArduCopter first sets the current item to the new
    mission's first: ArduPilot keeps the old item number when its mission is replaced."""
    arming = [lambda: client.command_async(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1,), system=sysid)] if arm else []
    if client.profile(sysid).family != ARDUPILOT:
        return [*arming, mode_step(client, sysid, Meaning.MISSION, patience_s=MISSION_MODE_PATIENCE_S)]
    first = [mode_step(client, sysid, Meaning.GUIDED)] if arm else [lambda: client.set_current_async(0, system=sysid)]
    return [*first, *arming, mode_step(client, sysid, Meaning.MISSION),
            lambda: client.command_async(mavlink.MAV_CMD_MISSION_START, (0, 0), system=sysid)]


def mode_step(client, sysid: int, meaning: Meaning, *, patience_s: float = 0.0) -> Callable[[], Future]:
    """A step: DO_SET_MODE to the vehicle family's mode of ``meaning`` (``patience_s``: as
    :meth:`missions.client.MissionClient.command_async`; PX4's mission mode needs it after an upload)."""
    return lambda: client.command_async(mavlink.MAV_CMD_DO_SET_MODE, client.profile(sysid).set_mode_params(meaning),
                                        system=sysid, patience_s=patience_s)


def operator_broadcast(world: World, instance: Instance, vehicles: int, operator_id: str) -> OperatorBroadcast:
    """The operation's OPEN_DRONE_ID_SYSTEM and OPERATOR_ID (:class:`fleet.remote_id.OperatorBroadcast`):
    the operator at the first depot (at ground level, metres AMSL), the area every vehicle flies in (the
    radius from the depot that holds every station and depot, the world's floor and ceiling AMSL)."""
    model = instance.model
    depot = model.depots[0]
    points = [(st.position[0], st.position[1]) for st in model.stations] + [(d.x, d.y) for d in model.depots]
    radius = max((math.hypot(x - depot.x, y - depot.y) for x, y in points), default=0.0)
    lat, lon, alt = (float(v) for v in world.to_geodetic([[depot.x, depot.y, depot.z]])[0])
    ground = world.origin.alt
    info = OperatorInfo(lat, lon, alt, vehicles, radius, ground + world.bounds.zmax, ground + world.bounds.zmin,
                        operator_id)
    return OperatorBroadcast(info)
