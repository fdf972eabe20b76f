"""What a vehicle does in each AUTO mode, and how it runs a mission, PX4's way.

The navigator sets the position controller's target (``KinematicArray.target``) and asks the swarm to tell
it when the vehicle arrives (``Swarm.watch``), touches down, or when a timer ends; it never loops over
time itself. Every mode change bumps ``_epoch`` so that stale arrivals and timers are ignored.

Modes:

* AUTO.LOITER (Hold): stay where the vehicle is.
* AUTO.TAKEOFF: climb straight up to the takeoff altitude, then Hold.
* AUTO.LAND: descend where the vehicle is (the land speed in the last ``MPC_LAND_ALT1`` metres),
  touch down, disarm after ``COM_DISARM_LAND`` seconds.
* AUTO.RTL: climb to ``RTL_RETURN_ALT`` above home (if lower), fly to the nearest of home and the
  rally points (PX4's default ``RTL_TYPE`` 0), land there, disarm.
* AUTO.MISSION: the stored mission from its current item. NAV_WAYPOINT (param1 hold s, param2
  acceptance radius m, else ``NAV_ACC_RAD``; within ``NAV_MC_ALT_RAD`` in altitude), NAV_TAKEOFF,
  NAV_LAND (at the item's position, or here when lat/lon are 0), NAV_LOITER_TIME (param1 s),
  NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH; DO_CHANGE_SPEED (param2 m/s; -1 keeps, -2 restores
  MPC_XY_CRUISE), DO_GRIPPER (param2 0 release, 1 grab) and DO_JUMP (param1 target seq, param2 repeat
  count, -1 forever) run at once. Every item done, DO items included, is reported with
  MISSION_ITEM_REACHED and MISSION_CURRENT moves on, as PX4 does; DO_JUMP itself is not reported (it
  is control flow: PX4 moves the current item over it). After the last item the mission is COMPLETE
  (mission_state 5) and the vehicle holds (or has landed and disarms). Unlike PX4, a NAV_LAND in the
  middle of a mission does not end it: the next items (a DO_GRIPPER, a NAV_TAKEOFF) run at once. How a
  NAV_LAND's touchdown and a disarm end a mission is the personality's (ArduCopter's differs).
* POSCTL and OFFBOARD hold position (no stick input exists; OFFBOARD follows position setpoints).
  DO_REPOSITION (MAVSDK ``goto_location``) is a Hold at a new point, as in PX4.

Mission altitudes: frames 3/6 are above home, 0/5 AMSL, 10/11 above the vehicle's (flat) ground.
A mission with no NAV_TAKEOFF started on the ground climbs vertically to its first item's altitude
before moving sideways (the controller's take-off-first rule).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from missions.items import MissionItem
from planner.geo import geodetic_to_enu
from sim.vehicle.gripper import Gripper
from sim.vehicle.host import EventSink, VehicleHost
from sim.vehicle.physics import KinematicArray
from sim.wire import modes
from sim.wire.params import ParameterTable

__all__ = ["NavigatedVehicle", "MissionHooks", "Navigator", "NAV_COMMANDS", "DO_COMMANDS"]

#: the NAV commands the navigator flies, and the DO commands it runs at once
NAV_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM,
                          mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
                          mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_TAKEOFF})
DO_COMMANDS = frozenset({mavlink.MAV_CMD_DO_JUMP, mavlink.MAV_CMD_DO_CHANGE_SPEED, mavlink.MAV_CMD_DO_GRIPPER})
_MAX_DO_ITEMS_PER_STEP = 1000
_ALT_TOLERANCE_M = 0.5


class MissionHooks(Protocol):
    """What the navigator asks of the vehicle's personality (:class:`~sim.vehicle.personality.Px4`)."""

    first_item: int

    def item_started(self, v: NavigatedVehicle, seq: int, command: int) -> None: ...

    def item_done(self, v: NavigatedVehicle, seq: int) -> None: ...

    def land_item_touched_down(self, v: NavigatedVehicle, seq: int) -> bool: ...

    def touchdown_text(self, v: NavigatedVehicle) -> str: ...


class NavigatedVehicle(Protocol):
    """What the navigator reads and changes of its vehicle (:class:`~sim.vehicle.vehicle.Vehicle`)."""

    i: int
    host: VehicleHost
    kin: KinematicArray
    params: ParameterTable
    personality: MissionHooks
    gripper: Gripper
    mode: modes.Mode
    armed: bool
    takeoff_alt: float
    rally: np.ndarray
    home_enu: np.ndarray
    home_geo: tuple[float, float, float]
    ground_amsl: float
    event: EventSink

    @property
    def airborne(self) -> bool: ...

    def set_mode(self, mode: modes.Mode, reason: str = "", commanded: int | None = None) -> None: ...

    def mission_changed(self) -> None: ...

    def item_reached(self, seq: int) -> None: ...

    def heartbeat_now(self) -> None: ...

    def schedule_auto_disarm(self) -> None: ...

    def change_speed(self, speed: float) -> None: ...

class Navigator:
    """Mode behaviour and mission progress of one vehicle."""

    def __init__(self, vehicle: NavigatedVehicle) -> None:
        self.v = vehicle
        self.items: tuple[MissionItem, ...] = ()
        self.points = np.zeros((0, 3))
        self.current = 0
        self.reached = -1
        self.state = mavlink.MISSION_STATE_NO_MISSION
        self.jumps: dict[int, int] = {}
        self._epoch = 0
        self._phase = ""

    # ---- mission storage ---------------------------------------------------------------------------
    def load(self, items: tuple[MissionItem, ...]) -> None:
        """A new mission was accepted: progress starts again (current 0, nothing reached).

        Flying the mission, the vehicle holds (this simulator's choice: it does not fly on into a plan it
        was not started on). Disarmed it stays in its mode, as PX4 v1.15.4 does: after a mission flight
        that ended landed in AUTO.MISSION, a 1,000-item upload and then a clear left its HEARTBEAT in
        AUTO.MISSION (custom mode 0x04040000), reporting UNINIT for want of a mission
        (``sim.vehicle.personality.Px4.ready_in_mode``)."""
        self.items = tuple(items)
        self.points = self._enu_points(self.items)
        self.current, self.reached, self.jumps = self._first(), -1, {}
        self.state = mavlink.MISSION_STATE_NOT_STARTED if self.items else mavlink.MISSION_STATE_NO_MISSION
        if self.v.mode == modes.AUTO_MISSION and self.v.armed:
            self.v.set_mode(modes.AUTO_LOITER, reason="mission replaced")
        self.v.mission_changed()

    def _enu_points(self, items) -> np.ndarray:
        pts = np.full((len(items), 3), np.nan)
        if not items:
            return pts
        v = self.v
        lat = np.array([it.x / 1e7 for it in items])
        lon = np.array([it.y / 1e7 for it in items])
        alt = np.array([_amsl(it, v.home_geo[2], v.ground_amsl) for it in items])
        x, y, z = geodetic_to_enu(lat, lon, alt, v.host.origin)
        pts[:, 0], pts[:, 1], pts[:, 2] = x, y, z
        here = np.array([(it.x == 0 and it.y == 0) or not it.is_global for it in items])
        pts[here, :2] = np.nan
        return pts

    @property
    def taking_off(self) -> bool:
        """The mission's current item is a NAV_TAKEOFF being flown."""
        return (self.state == mavlink.MISSION_STATE_ACTIVE and 0 <= self.current < len(self.items)
                and self.items[self.current].command == mavlink.MAV_CMD_NAV_TAKEOFF)

    def set_current(self, seq: int) -> bool:
        """DO_SET_MISSION_CURRENT / MISSION_SET_CURRENT: jump to ``seq`` (runs it now in AUTO.MISSION)."""
        if not 0 <= seq < len(self.items):
            return False
        self.current = seq
        if self.state == mavlink.MISSION_STATE_COMPLETE:
            self.state = mavlink.MISSION_STATE_NOT_STARTED
        if self.v.mode == modes.AUTO_MISSION and self.v.armed:
            self._start_item()
        self.v.mission_changed()
        return True

    # ---- mode entry ----------------------------------------------------------------------------------
    def enter(self, mode: modes.Mode, previous: modes.Mode) -> None:
        """Called by the vehicle after every mode change (and on arming, with ``mode == previous``)."""
        self._epoch += 1
        self.v.kin.landing[self.v.i] = False
        if previous == modes.AUTO_MISSION and mode != modes.AUTO_MISSION \
                and self.state == mavlink.MISSION_STATE_ACTIVE:
            self.state = mavlink.MISSION_STATE_PAUSED
            self.v.mission_changed()
        if mode == modes.AUTO_TAKEOFF:
            self._takeoff()
        elif mode == modes.AUTO_LAND:
            self._land_here()
        elif mode == modes.AUTO_RTL:
            self._rtl_climb()
        elif mode == modes.AUTO_MISSION:
            self._mission_start()
        else:
            self._hold()

    def _hold(self) -> None:
        """Stay here; a target less than a metre away is kept (the vehicle was settling on it)."""
        v = self.v
        if np.linalg.norm(v.kin.target[v.i] - v.kin.pos[v.i]) > 1.0 or not v.airborne:
            v.kin.target[v.i] = v.kin.pos[v.i]
        v.kin.cruise[v.i] = v.params["MPC_XY_CRUISE"]

    def _takeoff(self, alt_rel: float | None = None) -> None:
        v = self.v
        if not v.armed:
            return
        alt = v.takeoff_alt if alt_rel is None else alt_rel
        p = v.kin.pos[v.i]
        v.kin.target[v.i] = (p[0], p[1], v.home_enu[2] + alt)
        v.host.watch(v.i, radius_m=1e9, dz_m=_ALT_TOLERANCE_M, then=self._arrival(self._takeoff_done))

    def _takeoff_done(self) -> None:
        self.v.event("takeoff complete")
        if self.v.mode == modes.AUTO_TAKEOFF:
            self.v.set_mode(modes.AUTO_LOITER, reason="takeoff complete")

    def _land_here(self, xy=None, then=None) -> None:
        v = self.v
        p = v.kin.pos[v.i]
        x, y = (p[0], p[1]) if xy is None or np.isnan(xy[0]) else xy
        if math.hypot(x - p[0], y - p[1]) > v.params["NAV_ACC_RAD"] and v.airborne:
            v.kin.target[v.i] = (x, y, p[2])
            v.host.watch(v.i, radius_m=v.params["NAV_ACC_RAD"], dz_m=1e9,
                          then=self._arrival(lambda: self._land_here((x, y), then)))
            return
        v.kin.target[v.i] = (x, y, v.kin.ground[v.i])
        v.kin.landing[v.i] = True
        v.host.watch_touchdown(v.i, then=self._arrival(lambda: self._touched_down(then)))

    def _touched_down(self, then=None) -> None:
        v = self.v
        v.kin.landing[v.i] = False
        v.event(v.personality.touchdown_text(v))
        v.heartbeat_now()  # the landing shows (system_status) before the disarm that follows it
        v.schedule_auto_disarm()
        if then is not None:
            then()

    def _rtl_climb(self) -> None:
        v = self.v
        if not v.airborne:
            self._hold()
            return
        p = v.kin.pos[v.i]
        z = max(p[2], v.home_enu[2] + v.params["RTL_RETURN_ALT"])
        v.kin.target[v.i] = (p[0], p[1], z)
        v.kin.cruise[v.i] = v.params["MPC_XY_CRUISE"]
        v.host.watch(v.i, radius_m=1e9, dz_m=_ALT_TOLERANCE_M, then=self._arrival(self._rtl_return))

    def _rtl_return(self, then=None) -> None:
        v = self.v
        h = self._safe_point()
        v.kin.target[v.i] = (h[0], h[1], v.kin.pos[v.i][2])
        v.host.watch(v.i, radius_m=v.params["NAV_ACC_RAD"], dz_m=1e9,
                      then=self._arrival(lambda: self._land_here((h[0], h[1]), then)))

    def _safe_point(self) -> np.ndarray:
        """Where RTL goes: the nearest of home and the rally points (PX4's RTL_TYPE 0), ENU metres."""
        v = self.v
        candidates = np.vstack([v.home_enu[None, :], v.rally]) if len(v.rally) else v.home_enu[None, :]
        d = np.hypot(candidates[:, 0] - v.kin.pos[v.i, 0], candidates[:, 1] - v.kin.pos[v.i, 1])
        return candidates[int(np.argmin(d))]

    # ---- mission execution ---------------------------------------------------------------------------
    def _mission_start(self) -> None:
        if not self.items:
            self._hold()
            return
        if self.state == mavlink.MISSION_STATE_COMPLETE or self.current >= len(self.items):
            self.current, self.reached, self.jumps = self._first(), -1, {}
        if self.current == self._first():
            self.v.kin.cruise[self.v.i] = self.v.params["MPC_XY_CRUISE"]
        if not self.v.armed:
            self._hold()
            return
        self.state = mavlink.MISSION_STATE_ACTIVE
        self._start_item()
        self.v.mission_changed()

    def _start_item(self) -> None:
        """Run DO items at once, then set up the NAV item at ``current`` (or finish the mission)."""
        self._epoch += 1
        v = self.v
        for _ in range(_MAX_DO_ITEMS_PER_STEP):
            if self.current >= len(self.items):
                self._finish()
                return
            item = self.items[self.current]
            if item.command in NAV_COMMANDS:
                break
            self._run_do_item(item)
        else:
            v.event("mission stopped: DO_JUMP loop without a NAV item", severity=3)
            v.set_mode(modes.AUTO_LOITER, reason="mission loop")
            return
        item, point = self.items[self.current], self.points[self.current]
        v.personality.item_started(v, self.current, item.command)  # before MISSION_CURRENT, as recorded
        v.mission_changed()
        done = self._arrival(self._item_done)
        c = item.command
        if c in (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LOITER_UNLIM):
            radius = item.param2 if c == mavlink.MAV_CMD_NAV_WAYPOINT and item.param2 > 0 else v.params["NAV_ACC_RAD"]
            v.kin.target[v.i] = self._fill(point)
            hold = item.param1 if c in (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_TIME) else math.inf
            then = done if hold <= 0 else self._arrival(lambda: self._hold_for(hold))
            v.host.watch(v.i, radius_m=radius, dz_m=v.params["NAV_MC_ALT_RAD"], then=then)
        elif c == mavlink.MAV_CMD_NAV_TAKEOFF:
            alt = point[2] - v.home_enu[2] if not np.isnan(point[2]) else v.takeoff_alt
            p = v.kin.pos[v.i]
            v.kin.target[v.i] = (p[0], p[1], v.home_enu[2] + alt)
            v.host.watch(v.i, radius_m=1e9, dz_m=_ALT_TOLERANCE_M, then=done)
        elif c == mavlink.MAV_CMD_NAV_LAND:
            self._land_here(point[:2], then=self._land_item_touched_down)
        elif c == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self._rtl_climb_then(done)

    def _rtl_climb_then(self, done) -> None:
        v = self.v
        p = v.kin.pos[v.i]
        z = max(p[2], v.home_enu[2] + v.params["RTL_RETURN_ALT"])
        v.kin.target[v.i] = (p[0], p[1], z)
        v.host.watch(v.i, radius_m=1e9, dz_m=_ALT_TOLERANCE_M,
                      then=self._arrival(lambda: self._rtl_return(then=done)))

    def _fill(self, point: np.ndarray) -> tuple[float, float, float]:
        p = self.v.kin.pos[self.v.i]
        return tuple(float(a if not np.isnan(a) else b) for a, b in zip(point, p, strict=True))

    def _hold_for(self, seconds: float) -> None:
        if math.isfinite(seconds):
            self.v.host.schedule(seconds, self._arrival(self._item_done), self.v.i)

    def _run_do_item(self, item: MissionItem) -> None:
        v, seq = self.v, self.current
        if item.command == mavlink.MAV_CMD_DO_JUMP:
            target, repeat = int(item.param1), int(item.param2)
            done = self.jumps.get(seq, 0)
            if 0 <= target < len(self.items) and (repeat < 0 or done < repeat):
                self.jumps[seq] = done + 1
                self.current = target
                return
            self.current += 1
            return
        if item.command == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            v.change_speed(item.param2)
        elif item.command == mavlink.MAV_CMD_DO_GRIPPER:
            v.gripper.do_gripper(int(item.param2))
        self._reached(seq)
        self.current += 1

    def _item_done(self) -> None:
        self._reached(self.current)
        self.v.personality.item_done(self.v, self.current)  # after MISSION_ITEM_REACHED, as recorded
        self.current += 1
        self._start_item()

    def _land_item_touched_down(self) -> None:
        """A NAV_LAND item touched down: it is done, unless the personality ends the mission there
        (ArduCopter disarms without reporting it, :meth:`sim.vehicle.ardupilot.ArduCopter.land_item_touched_down`)."""
        if not self.v.personality.land_item_touched_down(self.v, self.current):
            self._item_done()

    def restart(self) -> None:
        """Back to the first item, nothing reached, jump counters cleared, the mission still running
        (ArduCopter's after a disarm in AUTO, :meth:`sim.vehicle.ardupilot.ArduCopter.disarmed`); nothing flies,
        the first item is only announced."""
        self._epoch += 1
        self.current, self.reached, self.jumps = self._first(), -1, {}
        self.state = mavlink.MISSION_STATE_ACTIVE
        self.v.personality.item_started(self.v, self.current, self.items[self.current].command)
        self.v.mission_changed()

    def _reached(self, seq: int) -> None:
        self.reached = seq
        self.v.item_reached(seq)

    def _finish(self) -> None:
        v = self.v
        self.current = len(self.items) - 1
        self.state = mavlink.MISSION_STATE_COMPLETE
        v.mission_changed()
        v.event("mission finished")
        if v.airborne:
            v.set_mode(modes.AUTO_LOITER, reason="mission finished")

    def _first(self) -> int:
        """The first item flown: 0 (PX4), 1 where seq 0 is the home (ArduPilot)."""
        return min(self.v.personality.first_item, max(0, len(self.items) - 1))

    # ---- plumbing ----------------------------------------------------------------------------------
    def _arrival(self, fn):
        """Wrap a callback so it runs only if no mode change or new item happened since."""
        epoch = self._epoch

        def run() -> None:
            if epoch == self._epoch:
                fn()

        return run


def _amsl(item: MissionItem, home_alt: float, ground_amsl: float) -> float:
    if item.frame in (0, 5):
        return item.z
    if item.frame in (10, 11):
        return ground_amsl + item.z
    return home_alt + item.z
