"""One simulated PX4 vehicle: identity, links, arming, modes, failsafes, gripper, mission server.

The vehicle's motion lives in the swarm's arrays (row ``i`` of ``swarm.kin`` and ``swarm.batteries``);
this object holds the autopilot state and answers MAVLink. System id ``i + 1``, component 1.

Arming checks (PX4's, reduced to what is simulated): not crashed, motors working, a GPS fix, battery
above ``BAT_CRIT_THR``. A failed check answers COMMAND_ACK DENIED and a STATUSTEXT "Arming denied: ...".

Failsafes, checked every tick on the swarm's arrays: low battery (warning at ``BAT_LOW_THR``; at
``BAT_CRIT_THR`` RTL when ``COM_LOW_BAT_ACT`` is 3, land when 2; at ``BAT_EMERGEN_THR`` land; at zero
energy the motors stop), GPS loss in the air (land), geofence breach (``GF_ACTION``), crash.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from missions.transfer import MissionTransferServer, PlanAccepted, PlanCleared, SetCurrentRequested
from sim import modes
from sim.commands import handle_command
from sim.faults import VehicleFaults
from sim.fence import Fence
from sim.navigator import MissionState, Navigator
from sim.params import ParameterTable, decode_value, encode_value
from sim.telemetry import build_message

if TYPE_CHECKING:
    from sim.link import Link
    from sim.swarm import Swarm

__all__ = ["Vehicle", "SEVERITY", "system_id", "MAX_UNIQUE_SYSIDS"]

MAX_UNIQUE_SYSIDS = 254


def system_id(i: int) -> int:
    """MAVLink system id of vehicle ``i``: ``i + 1`` (PX4 SITL's ``MAV_SYS_ID``). MAVLink has 254 usable
    ids, so from vehicle 254 on they repeat (``1 + i % 254``); such a vehicle is still alone on its
    ports, but a ground station listening to the shared remote port sees two vehicles as one."""
    return 1 + i % MAX_UNIQUE_SYSIDS

SEVERITY = {"emergency": 0, "alert": 1, "critical": 2, "error": 3, "warning": 4, "notice": 5, "info": 6}
_SUPPORTED_MISSION_COMMANDS = frozenset({16, 17, 19, 20, 21, 22, 177, 178, 211})


class Vehicle:
    """Autopilot state of vehicle ``i`` of ``swarm`` (home: lat, lon deg, alt m AMSL); system id
    :func:`system_id` (``i + 1``)."""

    def __init__(self, swarm: Swarm, i: int, home_geo: tuple[float, float, float], home_enu: np.ndarray,
                 params: dict[str, float] | None = None) -> None:
        self.swarm = swarm
        self.kin = swarm.kin
        self.i = i
        self.sysid = system_id(i)
        self.home_geo = tuple(float(v) for v in home_geo)
        self.ground_amsl = self.home_geo[2]
        self.home_enu = np.asarray(home_enu, dtype=float).copy()
        self.params = ParameterTable({"MAV_SYS_ID": self.sysid, **(params or {})})
        self.links: list[Link] = []
        self.mode = modes.AUTO_LOITER
        self.armed = False
        self.crashed = False
        self.faults = VehicleFaults()
        self.parcel: str | None = None
        self.takeoff_alt = self.params["MIS_TAKEOFF_ALT"]
        self.fence = Fence()
        self.fence_enabled = True
        self.rally: np.ndarray = np.zeros((0, 3))
        self.nav = Navigator(self)
        self.missions = MissionTransferServer(self.sysid, 1, max_items=int(self.params["MIS_MAX_ITEMS"]),
                                              check_item=self._check_item)
        self._peers: dict[tuple[int, int], tuple[Link, tuple[str, int]]] = {}
        self._battery_level = 0  # 0 ok, 1 low, 2 critical, 3 emergency
        self._reached_repeats = 0
        self._disarm_epoch = 0
        self.apply_params()

    # ---- state -------------------------------------------------------------------------------------
    @property
    def airborne(self) -> bool:
        return bool(self.swarm.airborne[self.i])

    @property
    def position_enu(self) -> np.ndarray:
        return self.kin.pos[self.i].copy()

    def landed_state(self) -> int:
        if not self.airborne:
            return modes.LandedState.ON_GROUND
        if self.kin.landing[self.i]:
            return modes.LandedState.LANDING
        if self.mode == modes.AUTO_TAKEOFF:
            return modes.LandedState.TAKEOFF
        return modes.LandedState.IN_AIR

    def apply_params(self) -> None:
        """Copy the parameters the physics and battery use into the swarm's arrays."""
        p, k, b, i = self.params, self.kin, self.swarm.batteries, self.i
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

    # ---- events and messages -----------------------------------------------------------------------
    def event(self, text: str, severity: int | str = "info") -> None:
        """Record a vehicle event: STATUSTEXT on every link and one line to the swarm's listeners."""
        sev = SEVERITY.get(severity, 6) if isinstance(severity, str) else int(severity)
        msg = mavlink.MAVLink_statustext_message(sev, text.encode("ascii", "replace")[:50])
        self.broadcast(msg)
        self.swarm.record_event(self, text, sev)

    def broadcast(self, msg) -> None:
        for link in self.links:
            link.send(msg)

    def reply(self, link: Link, addr, msg) -> None:
        link.send(msg, to=addr)

    def heartbeat_now(self) -> None:
        self.broadcast(build_message("HEARTBEAT", self))

    def mission_changed(self) -> None:
        self.broadcast(build_message("MISSION_CURRENT", self))

    def item_reached(self, seq: int) -> None:
        self._reached_repeats = 10
        self.broadcast(mavlink.MAVLink_mission_item_reached_message(seq))

    def slow_tick(self) -> None:
        """Once a second: PX4 repeats the last MISSION_ITEM_REACHED up to 10 times."""
        if self._reached_repeats > 0 and self.nav.reached >= 0:
            self._reached_repeats -= 1
            self.broadcast(mavlink.MAVLink_mission_item_reached_message(self.nav.reached))

    # ---- receiving ---------------------------------------------------------------------------------
    def handle(self, msg, link: Link, addr) -> None:
        """One decoded message from ``addr`` on ``link``."""
        kind = msg.get_type()
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            if msg.target_system in (0, self.sysid) and msg.target_component in (0, 1):
                handle_command(self, msg, link, addr)
        elif kind.startswith("MISSION_"):
            self._peers[src] = (link, addr)
            self._route(self.missions.handle(msg, self.swarm.wall_s()), link, addr)
        elif kind == "PARAM_REQUEST_LIST":
            if msg.target_system in (0, self.sysid):
                for name in self.params:
                    self.reply(link, addr, self.param_value(name))
        elif kind == "PARAM_REQUEST_READ":
            if msg.target_system in (0, self.sysid):
                name = msg.param_id if msg.param_index < 0 else self.params.by_index(msg.param_index)
                if name in self.params:
                    self.reply(link, addr, self.param_value(name))
        elif kind == "PARAM_SET":
            if msg.target_system in (0, self.sysid) and msg.param_id in self.params:
                self.params.set(msg.param_id, decode_value(msg.param_value, self.params.type_of(msg.param_id)))
                self.apply_params()
                self.broadcast(self.param_value(msg.param_id))
        elif kind == "PING":
            if msg.target_system == 0:
                self.reply(link, addr, mavlink.MAVLink_ping_message(msg.time_usec, msg.seq, src[0], src[1]))
        elif kind == "TIMESYNC":
            if msg.tc1 == 0:
                self.reply(link, addr, mavlink.MAVLink_timesync_message(int(self.swarm.wall_s() * 1e9),
                                                                        msg.ts1))
        elif kind in ("SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT"):
            if msg.target_system in (0, self.sysid):
                self.offboard_setpoint(msg)

    def param_value(self, name: str):
        kind = self.params.type_of(name)
        return mavlink.MAVLink_param_value_message(name.encode(), encode_value(self.params[name], kind), kind,
                                                   len(self.params), self.params.index(name))

    def _route(self, step, link: Link, addr) -> None:
        for m in step.messages:
            self.reply(link, addr, m)
        self._plan_events(step.events)

    def _plan_events(self, events) -> None:
        for e in events:
            if isinstance(e, PlanAccepted):
                self._plan_stored(e.mission_type, e.items)
            elif isinstance(e, PlanCleared):
                self._plan_stored(e.mission_type, ())
            elif isinstance(e, SetCurrentRequested):
                self.nav.set_current(e.seq)

    def poll_missions(self) -> None:
        """Run the mission server's timers (re-requests); replies go to the last peer's link/address."""
        deadline = self.missions.next_deadline()
        now = self.swarm.wall_s()
        if deadline is None or now < deadline:
            return
        step = self.missions.poll(now)
        for m in step.messages:
            peer = (m.target_system, m.target_component) if hasattr(m, "target_system") else None
            route = self._peers.get(peer) if peer else None
            if route is not None:
                self.reply(route[0], route[1], m)
        self._plan_events(step.events)

    def _check_item(self, item) -> int:
        from missions.validation import check_item

        supported = _SUPPORTED_MISSION_COMMANDS if item.mission_type == 0 else None
        return check_item(item, supported_commands=supported)

    def _plan_stored(self, mission_type: int, items) -> None:
        if mission_type == 0:
            self.nav.load(tuple(items))
        elif mission_type == 1:
            self.fence = Fence.from_items(items, self.swarm.origin)
        elif mission_type == 2:
            pts = [(it.x / 1e7, it.y / 1e7, self.home_geo[2] + it.z) for it in items]
            self.rally = self.swarm.to_enu(np.array(pts)) if pts else np.zeros((0, 3))

    def load_plan(self, items, mission_type: int = 0) -> None:
        """Store a plan without the protocol (in-process tests and benchmarks)."""
        self.missions.set_plan(items, mission_type)
        self._plan_stored(mission_type, self.missions.plan(mission_type))

    # ---- arming and modes --------------------------------------------------------------------------
    def arm_denied_reason(self) -> str | None:
        if self.crashed:
            return "vehicle crashed"
        if self.faults.motor_failure:
            return "motor failure"
        if self.faults.gps_loss:
            return "no GPS fix"
        if self.swarm.batteries.fraction[self.i] <= self.params["BAT_CRIT_THR"]:
            return "battery critical"
        return None

    def arm(self) -> str | None:
        """Arm (returns None) or say why not."""
        if self.armed:
            return None
        reason = self.arm_denied_reason()
        if reason:
            self.event(f"Arming denied: {reason}", "critical")
            return reason
        self.armed = True
        self.kin.active[self.i] = True
        self.kin.target[self.i] = self.kin.pos[self.i]
        self.event("armed")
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
        self.event(reason)
        if self.mode != modes.AUTO_LOITER:
            self.set_mode(modes.AUTO_LOITER, reason="disarmed")
        self.heartbeat_now()
        return True

    def schedule_auto_disarm(self) -> None:
        self._disarm_epoch += 1
        epoch = self._disarm_epoch

        def later() -> None:
            if epoch == self._disarm_epoch and self.armed and not self.airborne:
                self.disarm(reason="disarmed (landed)")

        self.swarm.schedule(self.params["COM_DISARM_LAND"], later)

    def set_mode(self, mode: modes.Mode, reason: str = "") -> None:
        previous, self.mode = self.mode, mode
        if mode != previous:
            self.event(f"mode {mode.name}" + (f" ({reason})" if reason else ""))
        self.nav.enter(mode, previous)
        self.heartbeat_now()

    def offboard_setpoint(self, msg) -> None:
        self.swarm.offboard_seen[self.i] = self.swarm.t
        if self.mode != modes.OFFBOARD or not (msg.type_mask & 0b111) == 0:
            return
        h = self.home_enu
        if msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
            target = (h[0] + msg.y, h[1] + msg.x, h[2] - msg.z)
        else:
            target = tuple(self.swarm.to_enu(np.array([[msg.lat_int / 1e7, msg.lon_int / 1e7,
                                                         msg.alt]]))[0])
        self.kin.target[self.i] = target

    def change_speed(self, speed: float) -> None:
        if speed > 0:
            self.kin.cruise[self.i] = min(speed, self.params["MPC_XY_VEL_MAX"])
        elif speed == -2:
            self.kin.cruise[self.i] = self.params["MPC_XY_CRUISE"]

    def gripper(self, action: int) -> bool:
        """DO_GRIPPER: 1 grab the nearest parcel in reach, 0 release the one held. False if nothing to do."""
        ledger, p = self.swarm.custody_ledger, self.kin.pos[self.i]
        if action == 1:
            if self.parcel is not None:
                self.event(f"gripper: already holding {self.parcel}", "warning")
                return False
            agl = p[2] - self.kin.ground[self.i]
            parcel = ledger.grab(self.sysid, p, agl, self.swarm.t, self.params["SIM_GRAB_RAD"],
                                 self.params["SIM_GRAB_ALT"], self.swarm.geodetic_of(p))
            if parcel is None:
                self.event("gripper: no parcel in reach", "warning")
                return False
            self.parcel = parcel
            self.event(f"grabbed parcel {parcel}")
            return True
        if self.parcel is None:
            self.event("gripper: nothing to release", "warning")
            return False
        ground = np.array([p[0], p[1], self.kin.ground[self.i]])
        ledger.release(self.sysid, self.parcel, p, ground, self.swarm.t, self.swarm.geodetic_of(ground))
        self.event(f"released parcel {self.parcel}")
        self.parcel = None
        return True

    # ---- failsafes ---------------------------------------------------------------------------------
    def check_battery(self, fraction: float) -> None:
        level = 0
        p = self.params
        if fraction <= p["BAT_EMERGEN_THR"]:
            level = 3
        elif fraction <= p["BAT_CRIT_THR"]:
            level = 2
        elif fraction <= p["BAT_LOW_THR"]:
            level = 1
        if level <= self._battery_level:
            self._battery_level = min(self._battery_level, level) if level == 0 else self._battery_level
            return
        self._battery_level = level
        names = {1: "low", 2: "critical", 3: "emergency"}
        self.event(f"battery {names[level]}: {fraction * 100:.0f}% remaining", "critical" if level > 1 else "warning")
        if not (self.armed and self.airborne):
            return
        action = int(p["COM_LOW_BAT_ACT"])
        if level == 3 and action in (2, 3) and self.mode != modes.AUTO_LAND:
            self.set_mode(modes.AUTO_LAND, reason="battery emergency")
        elif level == 2 and action == 3 and self.mode not in (modes.AUTO_RTL, modes.AUTO_LAND):
            self.set_mode(modes.AUTO_RTL, reason="battery critical")
        elif level == 2 and action == 2 and self.mode != modes.AUTO_LAND:
            self.set_mode(modes.AUTO_LAND, reason="battery critical")

    def battery_recharged(self) -> None:
        self._battery_level = 0

    def fence_breached(self, what: str) -> None:
        action = int(self.params["GF_ACTION"])
        self.event(f"geofence breached: {what}", "critical")
        if action == 2 and self.mode != modes.AUTO_LOITER:
            self.set_mode(modes.AUTO_LOITER, reason="geofence")
        elif action == 3 and self.mode not in (modes.AUTO_RTL, modes.AUTO_LAND):
            self.set_mode(modes.AUTO_RTL, reason="geofence")
        elif action == 5 and self.mode != modes.AUTO_LAND:
            self.set_mode(modes.AUTO_LAND, reason="geofence")

    def lose_gps(self) -> None:
        self.event("GPS lost: no position fix", "critical")
        if self.armed and self.airborne and self.mode != modes.AUTO_LAND:
            self.set_mode(modes.AUTO_LAND, reason="position lost")

    def motor_failure(self) -> None:
        self.event("motor failure: vehicle coming down", "emergency")
        self.kin.falling[self.i] = True
        self.kin.active[self.i] = False

    def crash(self, what: str) -> None:
        """Stop for good: hit a building, or hit the ground without thrust."""
        if self.crashed:
            return
        self.crashed = True
        i = self.i
        self.swarm.unwatch(i)
        self.kin.frozen[i] = True
        self.kin.falling[i] = False
        self.kin.active[i] = False
        self.kin.vel[i] = 0.0
        self.event(f"crashed: {what}", "emergency")
        self.armed = False
        if self.parcel is not None:
            p = self.kin.pos[i]
            ground = np.array([p[0], p[1], self.kin.ground[i]])
            self.swarm.custody_ledger.release(self.sysid, self.parcel, p, ground, self.swarm.t,
                                       self.swarm.geodetic_of(ground), how="crash")
            self.parcel = None
        self.heartbeat_now()

    def mission_state(self) -> int:
        return self.nav.state if self.nav.items else MissionState.NO_MISSION

