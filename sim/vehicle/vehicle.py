"""One simulated PX4 vehicle: identity, links, state, arming and modes, composed of its components.

The vehicle's motion lives in the swarm's arrays (row ``i`` of ``kin``, ``batteries`` and
``airborne``, given at construction); everything else it needs from the swarm goes through the narrow
:class:`~sim.vehicle.host.VehicleHost` protocol. This object holds the autopilot state (mode, armed,
crashed, parameters, fence, rally points, home) and the components, each an object owning its own
state: ``inbox`` (:mod:`sim.vehicle.inbox`: what it does with messages; the mission server and its
peers), ``failsafes`` (:mod:`sim.vehicle.failsafes`: the battery level acted on), ``gripper``
(:mod:`sim.vehicle.gripper`: the parcel held), ``nav`` (:mod:`sim.vehicle.navigator`: modes and
mission progress) and ``remote_id`` (:mod:`sim.vehicle.remote_id`). Each component sees the vehicle
through a protocol of only what it uses, or is given the state objects it needs.
System id ``i + 1``, component 1.

Arming checks (PX4's, reduced to what is simulated): not crashed, motors working, a GPS fix, battery
above ``BAT_CRIT_THR``. A failed check answers COMMAND_ACK DENIED and a STATUSTEXT "Arming denied: ...".
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from sim.vehicle.battery import BatteryArray
from sim.vehicle.commands import handle_command
from sim.vehicle.failsafes import Failsafes
from sim.vehicle.fence import FenceMonitor
from sim.vehicle.gripper import Gripper
from sim.vehicle.host import VehicleHost
from sim.vehicle.inbox import VehicleInbox
from sim.vehicle.navigator import Navigator
from sim.vehicle.personality import Px4
from sim.vehicle.physics import KinematicArray
from sim.vehicle.remote_id import RemoteId, RemoteIdState, serial_number
from sim.vehicle.telemetry import build_message
from sim.wire import modes
from sim.wire.faults import VehicleFaults
from sim.wire.link import Address, Link
from sim.wire.params import ParameterTable

__all__ = ["Vehicle", "SEVERITY", "system_id", "MAX_UNIQUE_SYSIDS"]

MAX_UNIQUE_SYSIDS = 254


def system_id(i: int, first: int = 1) -> int:
    """MAVLink system id of vehicle ``i``: ``i + first`` (PX4 SITL's ``MAV_SYS_ID``, ``first`` 1). MAVLink
    has 254 usable ids, so after 254 vehicles they repeat (``1 + (first - 1 + i) % 254``); such a vehicle
    is still alone on its ports, but a ground station listening to the shared remote port sees two
    vehicles as one."""
    return 1 + (first - 1 + i) % MAX_UNIQUE_SYSIDS


SEVERITY = {"emergency": 0, "alert": 1, "critical": 2, "error": 3, "warning": 4, "notice": 5, "info": 6}


class Vehicle:
    """Autopilot state of row ``i`` of the host's arrays (home: lat, lon deg, alt m AMSL); system id
    :func:`system_id` (``i + first_sysid``). ``homes`` is the host's (n, 3) ENU array of homes (metres), of
    which this vehicle owns row ``i``."""

    def __init__(self, host: VehicleHost, i: int, home_geo: tuple[float, float, float], *, kin: KinematicArray,
                 batteries: BatteryArray, airborne: np.ndarray, homes: np.ndarray,
                 params: dict[str, float] | None = None, first_sysid: int = 1, personality: Px4 | None = None,
                 global_index: int | None = None) -> None:
        self.host = host
        self.personality = personality or Px4()
        self.wire_mode = 0  # the mode number a custom-mode autopilot shows (ArduCopter: STABILIZE at boot)
        self.kin = kin
        self.batteries = batteries
        self._airborne = airborne
        self._homes = homes
        self.i = i
        self.sysid = system_id(i, first_sysid)
        self.home_geo = tuple(float(v) for v in home_geo)
        self.ground_amsl = self.home_geo[2]
        self.params = ParameterTable({"MAV_SYS_ID": self.sysid, **(params or {})})
        self.wire_params = self.personality.wire_parameters(self.params)
        self.links: list[Link] = []
        self.mode = modes.AUTO_LOITER
        self.armed = False
        self.crashed = False
        self.faults = VehicleFaults()
        self.takeoff_alt = self.params["MIS_TAKEOFF_ALT"]
        self.fence = FenceMonitor()
        self.fence_enabled = True
        self.rally: np.ndarray = np.zeros((0, 3))
        self.offboard_seen_s = -math.inf
        self.nav = Navigator(self)
        #: what it does with each message; owns the mission server (``inbox.missions``)
        self.inbox = VehicleInbox(self, command=partial(handle_command, self))
        self.failsafes = Failsafes(self)
        #: the parcel gripper; owns the parcel held (``gripper.parcel``)
        self.gripper = Gripper(host, kin, i, self.sysid, self.params, self.event)
        self._reached_repeats = 0
        self._reached_t = -1.0  # when the last item was reached (simulated s)
        self._disarm_epoch = 0
        #: the Remote ID (its own object: serial number from the global index, health, what the ground sent)
        self.remote_id = RemoteId(self.personality.name, serial_number(i if global_index is None else global_index),
                                  start_s=host.t)
        self.apply_params()

    # ---- state -------------------------------------------------------------------------------------
    @property
    def airborne(self) -> bool:
        return bool(self._airborne[self.i])

    @property
    def home_enu(self) -> np.ndarray:
        """Home in ENU metres of the swarm frame (a view of the host's row)."""
        return self._homes[self.i]

    @home_enu.setter
    def home_enu(self, value) -> None:
        self._homes[self.i] = value

    @property
    def position_enu(self) -> np.ndarray:
        return self.kin.pos[self.i].copy()

    def landed_state(self) -> int:
        """EXTENDED_SYS_STATE's landed_state: in the air, TAKEOFF while a take-off is flown (the mode, or a
        mission's NAV_TAKEOFF item) and LANDING while descending to land, as PX4's stream reads its
        setpoint type (``EXTENDED_SYS_STATE.hpp``: SETPOINT_TYPE_TAKEOFF / _LAND); the PX4 recording
        shows 1 (ON_GROUND) armed on the ground, 3 (TAKEOFF), then 2 (IN_AIR) in a mission."""
        if not self.airborne:
            return mavlink.MAV_LANDED_STATE_ON_GROUND
        if self.kin.landing[self.i]:
            return mavlink.MAV_LANDED_STATE_LANDING
        if self.mode == modes.AUTO_TAKEOFF or (self.mode == modes.AUTO_MISSION and self.nav.taking_off):
            return mavlink.MAV_LANDED_STATE_TAKEOFF
        return mavlink.MAV_LANDED_STATE_IN_AIR

    def mission_state(self) -> int:
        return self.nav.state if self.nav.items else mavlink.MISSION_STATE_NO_MISSION

    def apply_params(self) -> None:
        """Copy the parameters the physics and battery use into the host's arrays."""
        p, k, b, i = self.params, self.kin, self.batteries, self.i
        k.vmax_h[i] = p["MPC_XY_VEL_MAX"]
        k.acc_h[i] = p["MPC_ACC_HOR"]
        k.acc_z[i] = p["MPC_ACC_UP_MAX"]
        k.v_up[i] = p["MPC_Z_VEL_MAX_UP"]
        k.v_down[i] = p["MPC_Z_VEL_MAX_DN"]
        k.v_land[i] = p["MPC_LAND_SPEED"]
        k.land_alt[i] = p["MPC_LAND_ALT1"]
        k.yaw_rate[i] = math.radians(p["MPC_YAWRAUTO_MAX"])
        b.hover_w[i] = p["SIM_HOVER_W"]
        b.j_per_m[i] = p["SIM_J_PER_M"]
        b.charge_w[i] = p["SIM_CHARGE_W"]
        b.n_cells[i] = p["BAT_N_CELLS"]
        b.low_thr[i], b.crit_thr[i], b.emergency_thr[i] = p["BAT_LOW_THR"], p["BAT_CRIT_THR"], p["BAT_EMERGEN_THR"]
        self.takeoff_alt = p["MIS_TAKEOFF_ALT"]
        self.remote_id.enabled = bool(p["SIM_ODID_EN"])

    # ---- Remote ID ---------------------------------------------------------------------------------
    def remote_id_state(self) -> RemoteIdState:
        """What the Remote ID reads of the vehicle now (degrees, metres AMSL, m/s ENU, Unix seconds)."""
        lat, lon, alt = (float(x) for x in self.host.geodetic(self.i))
        vel = self.kin.vel[self.i]
        home_lat, home_lon, home_alt = self.home_geo
        return RemoteIdState(self.host.utc_epoch_s + self.host.t, lat, lon, alt, home_lat, home_lon, home_alt,
                             (float(vel[0]), float(vel[1]), float(vel[2])), self.airborne, self.armed,
                             not self.faults.gps_loss, self.crashed)

    def send_remote_id(self) -> None:
        """Put the Remote ID's messages now due on every link (the module's from its own component)."""
        for component, msg in self.remote_id.due(self.host.t, self.remote_id_state()):
            for link in self.links:  # packed once, framed per link (sim.wire.framing.FrameEncoder.encode_as)
                link.send(msg, component=component)

    # ---- events and messages -----------------------------------------------------------------------
    def event(self, text: str, severity: int | str = "info", wire: bool = True) -> None:
        """Record a vehicle event: one line to the host's event sink and, if ``wire``, STATUSTEXT on
        every link (an event the autopilot does not announce is only logged)."""
        sev = SEVERITY.get(severity, 6) if isinstance(severity, str) else int(severity)
        if wire:
            self.broadcast(mavlink.MAVLink_statustext_message(sev, text.encode("ascii", "replace")[:50]))
        self.host.record_event(self.sysid, text, sev)

    def broadcast(self, msg) -> None:
        for link in self.links:
            link.send(msg)

    def reply(self, link: Link, addr: Address, msg) -> None:
        link.send(msg, to=addr)

    def heartbeat_now(self) -> None:
        self.broadcast(build_message("HEARTBEAT", self))

    def mission_changed(self) -> None:
        self.broadcast(build_message("MISSION_CURRENT", self))

    def item_reached(self, seq: int) -> None:
        self._reached_repeats = self.personality.reached_repeats
        self._reached_t = self.host.t
        self.broadcast(mavlink.MAVLink_mission_item_reached_message(seq))

    def slow_tick(self) -> None:
        """Once a second: the last MISSION_ITEM_REACHED again, as many times as the personality repeats it,
        never in the tick that sent it first: PX4's ``MavlinkMissionManager::send`` repeats it in the
        ``else if`` of its 1 Hz ``_slow_rate_limiter``, after the branch that sends a new one
        (``mavlink_mission.cpp``, v1.15.4), so the first repeat comes 0-1 s after the reach."""
        if self._reached_repeats > 0 and self.nav.reached >= 0 and self.host.t > self._reached_t:
            self._reached_repeats -= 1
            self.broadcast(mavlink.MAVLink_mission_item_reached_message(self.nav.reached))

    # ---- arming and modes --------------------------------------------------------------------------
    def arm_denied_reason(self) -> str | None:
        if self.crashed:
            return "vehicle crashed"
        if self.faults.motor_failure:
            return "motor failure"
        if self.faults.gps_loss:
            return "no GPS fix"
        if self.batteries.fraction[self.i] <= self.params["BAT_CRIT_THR"]:
            return "battery critical"
        return None

    def arm(self) -> str | None:
        """Arm (returns None) or say why not."""
        if self.armed:
            return None
        reason = self.arm_denied_reason() or self.personality.arm_denied(self)
        if reason:
            self.event(self.personality.arm_refusal_text(reason), "critical")
            return reason
        self.armed = True
        self.kin.active[self.i] = True
        self.kin.target[self.i] = self.kin.pos[self.i]
        self.event(self.personality.text("armed"))
        self.nav.enter(self.mode, self.mode)
        self.heartbeat_now()
        return None

    def disarm(self, force: bool = False, reason: str = "disarmed") -> bool:
        if not self.armed:
            return True
        if self.airborne and not force:
            return False
        self.armed = False
        self.kin.active[self.i] = False
        if self.airborne:
            self.kin.falling[self.i] = True
        self.event(self.personality.text(reason))
        self.heartbeat_now()  # the armed bit cleared, then what the autopilot does after a disarm
        self.personality.disarmed(self)
        return True

    def schedule_auto_disarm(self) -> None:
        self._disarm_epoch += 1
        epoch = self._disarm_epoch

        def later() -> None:
            if epoch == self._disarm_epoch and self.armed and not self.airborne:
                self.disarm(reason="disarmed (landed)")

        self.host.schedule(self.params["COM_DISARM_LAND"], later, self.i)

    def set_mode(self, mode: modes.Mode, reason: str = "", commanded: int | None = None) -> None:
        """Enter ``mode`` (``commanded``: the autopilot's own mode number, when a command named one)."""
        previous, self.mode = self.mode, mode
        shown = self.personality.mode_name(self)
        self.personality.mode_changed(self, mode, commanded)
        if mode != previous or self.personality.mode_name(self) != shown:
            self.event(f"mode {self.personality.mode_name(self)}" + (f" ({reason})" if reason else ""),
                       wire=self.personality.announces_modes)
        self.nav.enter(mode, previous)
        self.heartbeat_now()

    def change_speed(self, speed: float) -> None:
        if speed > 0:
            self.kin.cruise[self.i] = min(speed, self.params["MPC_XY_VEL_MAX"])
        elif speed == -2:
            self.kin.cruise[self.i] = self.params["MPC_XY_CRUISE"]
