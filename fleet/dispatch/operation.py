"""One operation (a leg) on one vehicle: its mission, built once, and what its telemetry says happened.

:func:`build_leg` plans the parts of a leg around the buildings (``planner.plan``; home -> pickup ->
drop-off -> home at the cruise altitude) and assembles the mission in one pass, so the sequence numbers
of the grab and release items are known as they are appended (MISSION_CURRENT passing them is how the
dispatcher learns, from the vehicle's own telemetry, that the parcel changed hands). The same function
builds the rest of a leg from a point in the air (a re-plan: ``airborne=True``, no take-off, only the
stops not yet done), so there is one builder and one duration formula: :func:`fleet.timing.flight_timeline`
of the very waypoints uploaded (take-off from the ground, climb, cruise with the turns' slow-down, the
low hovers and their holds, descent and landing to the disarm), with the vehicles' kinematics
(:data:`planner.kinematics.DEFAULT_KINEMATICS`, cruise at the mission's DO_CHANGE_SPEED); the same
timeline gives the planned energy (:func:`fleet.timing.flight_energy_j`) and is what the airspace
reserves.

:class:`LegWatch` (pure) turns :class:`~fleet.dispatch.events.Snapshot` s into what happened:
``grabbed``, ``released``, ``done`` (landed home, disarmed) or a failure. Failures, and how each is
recognised (the thesis has none of this; these are our rules):

* ``link-lost``: nothing heard for ``link_timeout_s`` seconds;
* ``motor`` / ``battery`` / ``fence-breach`` / ``crash`` / ``gps-loss``: a STATUSTEXT says so;
* ``falling``: descending faster than ``fall_mps`` (3 m/s: twice PX4's fastest commanded descent,
  ``MPC_Z_VEL_MAX_DN``), or the heartbeat's system status EMERGENCY, in flight - a vehicle whose
  STATUSTEXT was lost is still seen coming down within a second or two;
* ``failsafe``: it switched to RTL or LAND by itself before the mission's end;
* ``landed-away``: on the ground and disarmed before the last item, away from home;
* ``stalled``: the mission took more than ``stall_factor`` times its planned duration.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from fleet.dispatch.events import Snapshot
from fleet.timing import FlightTimeline, flight_energy_j, flight_timeline
from missions.items import MissionItem, enu_positions, renumber
from missions.thinning import thin_path
from planner import PlanningError, World, plan
from planner.cost import EnergyCost
from planner.free_space import track_defect
from planner.kinematics import DEFAULT_KINEMATICS, Kinematics

__all__ = ["PlannedLeg", "build_leg", "LegBuilder", "LegWatch", "LegEvent", "Flight", "FAILURE_WORDS"]

FAILURE_WORDS = (("motor", "motor"), ("battery", "battery"), ("fence", "fence-breach"), ("crash", "crash"),
                 ("gps", "gps-loss"))
GRAB_ALT_M = 1.5


@dataclass(frozen=True)
class PlannedLeg:
    """A planned operation: mission items, grab / release seqs (-1: not in this leg), the planned track
    (ENU metres, cruise part), its planner cost, length (m), planned duration (s, the timeline's) and
    energy (J), its cruise altitude (ENU z above the home ground, m) and the timeline itself (stored with
    the leg, so a resumed run reserves the same flight)."""

    items: tuple[MissionItem, ...]
    grab_seq: int
    release_seq: int
    track: np.ndarray
    cost: float
    length_m: float
    duration_s: float
    energy_j: float = 0.0
    cruise_alt_m: float = 0.0
    timeline: FlightTimeline | None = None

    def to_json(self) -> dict[str, Any]:
        tl = self.timeline
        return {"items": [list(_item_tuple(it)) for it in self.items], "grab_seq": self.grab_seq,
                "release_seq": self.release_seq, "track": np.round(self.track, 3).tolist(), "cost": self.cost,
                "length_m": self.length_m, "duration_s": self.duration_s, "energy_j": self.energy_j,
                "cruise_alt_m": self.cruise_alt_m,
                "timeline": None if tl is None else {
                    "points": np.round(tl.points, 3).tolist(), "times_s": np.round(tl.times_s, 3).tolist(),
                    "holds": [list(h) for h in tl.holds], "ground_s": tl.ground_s, "airborne_s": tl.airborne_s,
                    "cost_m": tl.cost_m}}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> PlannedLeg:
        items = tuple(MissionItem(*[_nan(v) for v in it]) for it in d["items"])
        t = d.get("timeline")
        tl = None if t is None else FlightTimeline(np.asarray(t["points"], dtype=float), np.asarray(t["times_s"]),
                                                   tuple((int(i), float(h)) for i, h in t["holds"]),
                                                   float(t["ground_s"]), float(t["airborne_s"]), float(t["cost_m"]))
        return cls(items, int(d["grab_seq"]), int(d["release_seq"]), np.asarray(d["track"], dtype=float),
                   float(d["cost"]), float(d["length_m"]), float(d["duration_s"]), float(d.get("energy_j", 0.0)),
                   float(d.get("cruise_alt_m", 0.0)), tl)


def _item_tuple(it: MissionItem) -> tuple:
    return (it.seq, it.frame, it.command, *(None if isinstance(v, float) and math.isnan(v) else v
                                           for v in (it.param1, it.param2, it.param3, it.param4)),
            it.x, it.y, it.z, it.autocontinue, it.current, it.mission_type)


def _nan(v):
    return math.nan if v is None else v


def build_leg(world: World, start: Sequence[float], home: Sequence[float],
              stops: Sequence[tuple[Sequence[float], int]], *, airborne: bool, cruise_alt_m: float,
              speed_mps: float, clearance_m: float, cost: EnergyCost, path_cache: dict | None = None,
              kinematics: Kinematics = DEFAULT_KINEMATICS) -> PlannedLeg:
    """The mission of a leg, ENU metres: from ``start`` (a ground point, or a point in the air when
    ``airborne``) through ``stops`` ((ground point, GRIPPER_ACTION_GRAB or GRIPPER_ACTION_RELEASE)) to
    ``home``, land, and its timeline. Raises :class:`planner.PlanningError` when a part cannot be planned, or when the
    whole track as flown (take-off, the planned paths, each descent to a stop and climb back, the
    landing) is not free of the world: :func:`planner.free_space.track_defect`, the last check before
    any mission is uploaded.

    ``path_cache`` (the planner cache of a run, emptied when its world changes) keeps the paths planned
    and the whole legs built: the airspace tries a leg at every layer, and the timetable flies the same
    legs on paper again and again; a leg is a frozen value, so the same arguments give the same one."""
    cache = path_cache if path_cache is not None else {}
    memo = ("leg", _key(start), _key(home), tuple((_key(g), a) for g, a in stops), airborne,
            round(float(cruise_alt_m), 3), float(speed_mps), float(clearance_m), kinematics)
    if memo in cache:
        return cache[memo]
    home_g = _ground(home)
    home_z = float(home_g[2])
    wp = (0.0, 2.0, 0.0, math.nan)  # NAV_WAYPOINT: no hold, 2 m acceptance, yaw free (FlightSettings')
    up = np.array([0.0, 0.0, cruise_alt_m])
    here = np.asarray(start, dtype=float) if airborne else _ground(start) + up
    # items: a MissionItem, or (command, ENU point, params) placed in one conversion at the end
    items: list[MissionItem | tuple[int, np.ndarray, tuple]] = []
    flown = [here] if airborne else [_ground(start), here]  # the waypoints as the timeline flies them
    holds: list[tuple[int, float]] = []
    hold_s = kinematics.gripper_hold_s
    if not airborne:
        items.append((mavlink.MAV_CMD_NAV_TAKEOFF, here, (0.0, 0.0, 0.0, math.nan)))
    items.append(MissionItem(0, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_CHANGE_SPEED, 1.0, speed_mps, -1.0))
    track = [here[None, :]]
    seqs = {mavlink.GRIPPER_ACTION_GRAB: -1, mavlink.GRIPPER_ACTION_RELEASE: -1}
    for ground, action in [*[(_ground(g), a) for g, a in stops], (home_g, None)]:
        above = ground + up
        key = (tuple(np.round(here, 2)), tuple(np.round(above, 2)))
        if key not in cache:
            cache[key] = thin_path(plan(world, tuple(here), tuple(above), cost=cost, clearance=clearance_m).path, 0.25)
        path = cache[key]
        items += [(mavlink.MAV_CMD_NAV_WAYPOINT, p, wp) for p in path[1:]]
        track.append(path[1:])
        flown += list(path[1:])
        if action is None:
            items.append((mavlink.MAV_CMD_NAV_LAND, ground, (0.0, 0.0, 0.0, math.nan)))
            flown.append(ground)
            break
        low = ground + np.array([0.0, 0.0, GRAB_ALT_M])
        items.append((mavlink.MAV_CMD_NAV_WAYPOINT, low, (hold_s, *wp[1:])))
        holds.append((len(flown), hold_s))
        flown += [low, above]
        seqs[action] = len(items)  # the seq this item gets: items are numbered in list order
        items.append(MissionItem(0, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_GRIPPER, 1.0, float(action)))
        items.append((mavlink.MAV_CMD_NAV_WAYPOINT, above, wp))
        here = above
    defect = track_defect(world, np.array(flown))
    if defect is not None:  # a descent into a building, a take-off inside a new zone: never uploaded
        raise PlanningError(f"its track is not free: {defect}")
    full = np.vstack(track)
    pc = cost.path_cost(full)
    kin = replace(kinematics, cruise_mps=min(speed_mps, kinematics.max_hor_mps))  # DO_CHANGE_SPEED, clipped
    tl = flight_timeline(np.array(flown), kin, holds=holds, ground_start=not airborne, ground_end=True, cost=cost)
    leg = PlannedLeg(renumber(_placed(items, world.origin, home_z)), seqs[mavlink.GRIPPER_ACTION_GRAB],
                     seqs[mavlink.GRIPPER_ACTION_RELEASE], full, float(pc.cost), float(pc.length),
                     tl.duration_s, flight_energy_j(tl, kin), float(cruise_alt_m), tl)
    cache[memo] = leg
    return leg


@dataclass(frozen=True, eq=False)
class LegBuilder:
    """The leg from the ground at ``home`` through ``stops`` ((ground point, gripper action)) and back
    to ``home``, as a function of its cruise altitude (ENU metres): what the airspace tries layer by
    layer (:meth:`fleet.dispatch.flight_slots.FlightSlots.reserve` calls it and reads :meth:`lower_bound_s`).
    The other fields are :func:`build_leg`'s; ``path_cache`` the run's planner cache."""

    world: World
    home: Sequence[float]
    stops: Sequence[tuple[Sequence[float], int]]
    speed_mps: float
    clearance_m: float
    cost: EnergyCost
    path_cache: dict | None = None

    def __call__(self, cruise_alt_m: float) -> PlannedLeg:
        return build_leg(self.world, self.home, self.home, self.stops, airborne=False, cruise_alt_m=cruise_alt_m,
                         speed_mps=self.speed_mps, clearance_m=self.clearance_m, cost=self.cost,
                         path_cache=self.path_cache)

    def lower_bound_s(self, cruise_alt_m: float) -> float:
        """Seconds the leg at ``cruise_alt_m`` cannot beat (:func:`leg_lower_bound_s`)."""
        return leg_lower_bound_s(self.home, self.stops, cruise_alt_m)


def leg_lower_bound_s(home: Sequence[float], stops: Sequence[tuple[Sequence[float], int]], cruise_alt_m: float,
                      kinematics: Kinematics = DEFAULT_KINEMATICS) -> float:
    """Seconds that :func:`build_leg`'s leg from the ground at ``home`` through ``stops`` and back cannot
    beat at ``cruise_alt_m``, without planning it: its climbs and descents (to the cruise, down to the
    grab height and up at each stop, down to home, its last ``land_alt1_m`` at the land speed) at the
    vertical speed limits, the straight lines between the stops at the horizontal limit, the gripper
    holds and the disarm; no acceleration, no detour, no turn. The airspace skips the layers whose
    bound already lands after the best found (each layer tried is a leg planned); the test of the
    timing model checks that no leg it times beats it."""
    k = kinematics
    pts = [_ground(home), *(_ground(g) for g, _ in stops), _ground(home)]
    horizontal = sum(math.dist(a[:2], b[:2]) for a, b in zip(pts, pts[1:], strict=False))
    dz = max(0.0, cruise_alt_m - GRAB_ALT_M)
    slow = min(cruise_alt_m, k.land_alt1_m)
    landing = slow / k.land_mps + (cruise_alt_m - slow) / k.down_mps + k.disarm_land_s
    vertical = cruise_alt_m / k.up_mps + landing + len(stops) * (dz / k.down_mps + dz / k.up_mps)
    return horizontal / k.max_hor_mps + vertical + len(stops) * k.gripper_hold_s


def _placed(items: list, origin, home_z_m: float) -> list[MissionItem]:
    """``build_leg``'s items with their (command, ENU point, params) placeholders made MissionItems at
    the points, relative to home at ENU height ``home_z_m``."""
    spots = [it for it in items if isinstance(it, tuple)]
    lat, lon, alt = enu_positions([p for _, p, _ in spots], origin, home_z_m=home_z_m)
    where = iter(range(len(spots)))
    out = []
    for it in items:
        if isinstance(it, tuple):
            i = next(where)
            cmd, _, (p1, p2, p3, p4) = it
            it = MissionItem(0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, cmd, p1, p2, p3, p4, lat[i], lon[i], alt[i])
        out.append(it)
    return out


def _key(p: Sequence[float]) -> tuple[float, ...]:
    return tuple(round(float(v), 2) for v in p)


def _ground(p: Sequence[float]) -> np.ndarray:
    return np.array([float(p[0]), float(p[1]), float(p[2]) if len(p) > 2 else 0.0])


@dataclass
class LegEvent:
    kind: str  # grabbed, released, done, or a failure kind
    position: tuple[float, float, float] | None = None  # ENU metres, the vehicle's last reported
    detail: str = ""


@dataclass
class LegWatch:
    """Follows one vehicle's mission from its snapshots; see the module docstring for what it reports.
    ``started_s`` is when the leg was started (the dispatcher's clock)."""

    leg: PlannedLeg
    home: tuple[float, float, float]
    started_s: float
    grabbed: bool = False
    released: bool = False
    missed_grab: bool = False
    attached: bool = False  # seen flying this mission (True at once when re-attaching after a resume)
    link_timeout_s: float = 6.0
    stall_factor: float = 6.0
    min_stall_s: float = 120.0
    fall_mps: float = 3.0
    was_flying: bool = False
    last_position: tuple[float, float, float] | None = field(default=None)

    def observe(self, s: Snapshot, now_s: float) -> list[LegEvent]:
        """What the snapshot adds (possibly several things, in order)."""
        if s.position is not None:
            self.last_position = s.position
        text_failure = self._read_texts(s.texts)
        if s.in_air or s.armed:
            self.was_flying = True
        complete = s.mission_state == mavlink.MISSION_STATE_COMPLETE or s.mission_ended
        if not self.attached:
            # Until the vehicle is seen flying *this* mission (active, and as many items as ours),
            # MISSION_CURRENT may still describe the previous one: read nothing into it yet. PX4 v1.15
            # sends mission_state 0 (not reported) throughout (px4-v1.15.4-sitl-wire.md): then the mode,
            # the arming and the item count alone say it.
            ours = s.mission_total in (0, len(self.leg.items))
            running = s.mission_state in (mavlink.MISSION_STATE_ACTIVE, mavlink.MISSION_STATE_UNKNOWN)
            if not (running and s.mode == "mission" and s.armed and ours):
                failure = text_failure or self._failure(now_s, s, complete=False, flying=False)
                return [] if failure is None else [LegEvent(failure[0], self.last_position, failure[1])]
            self.attached = True
        passed = len(self.leg.items) if complete else s.mission_current
        events: list[LegEvent] = []
        # Only MISSION_CURRENT's seq counts: MISSION_ITEM_REACHED may still be the previous mission's.
        if not self.grabbed and not self.missed_grab and self.leg.grab_seq >= 0 and passed > self.leg.grab_seq:
            self.grabbed = True
            events.append(LegEvent("grabbed", self.last_position))
        if self.grabbed and not self.released and passed > self.leg.release_seq >= 0:
            self.released = True
            events.append(LegEvent("released", self.last_position))
        failure = text_failure or self._failure(now_s, s, complete)
        if failure is not None:
            events.append(LegEvent(failure[0], self.last_position, failure[1]))
        elif (self.released or self.missed_grab) and complete and not s.armed and not s.in_air:
            events.append(LegEvent("done", self.last_position))
        return events

    def _read_texts(self, texts: Sequence[str]) -> tuple[str, str] | None:
        for text in texts:
            low = text.lower()
            if "no parcel in reach" in low:
                self.missed_grab = True  # the vehicle is fine: it flies on, and the leg is flown again
            for word, kind in FAILURE_WORDS:
                if word in low and any(w in low for w in ("fail", "breach", "crash", "lost", "empty")):
                    return kind, text
        return None

    def _failure(self, now: float, s: Snapshot, complete: bool, flying: bool = True) -> tuple[str, str] | None:
        if s.silent_s > self.link_timeout_s:
            return "link-lost", f"nothing heard for {s.silent_s:.1f} s"
        if self.was_flying and (s.system_status == mavlink.MAV_STATE_EMERGENCY or -s.climb_mps > self.fall_mps):
            return "falling", f"coming down at {-s.climb_mps:.1f} m/s (system status {s.system_status})"
        stall = max(self.min_stall_s, self.stall_factor * self.leg.duration_s)
        if complete:
            return None
        if not flying:
            if now - self.started_s > stall:
                return "stalled", f"mission not started after {now - self.started_s:.0f} s"
            return None
        if self.was_flying and s.mode in ("rtl", "land"):
            return "failsafe", f"vehicle switched to {s.mode} by itself"
        if self.was_flying and not s.armed and s.on_ground and self.last_position is not None:
            away = math.dist(self.last_position[:2], self.home[:2])
            return "landed-away", f"on the ground {away:.0f} m from home before the mission's end"
        if now - self.started_s > stall:
            return "stalled", f"mission not done after {now - self.started_s:.0f} s"
        return None


@dataclass
class Flight:
    """A leg under way: operation ``op`` (table index) of job ``job`` (id), its watch; ``uploading`` until
    the driver says the mission is on board and started."""

    op: int
    job: str
    index: int
    watch: LegWatch
    uploading: bool = True
    energy0_j: float | None = None
    mission_start_s: float | None = None  # when the vehicle was first seen flying this mission
    planned_takeoff_s: float | None = None  # its slot in the timetable (started by a Start: upload done ahead)

    def began_s(self, otherwise_s: float) -> float:
        """When this flight began, seconds on the dispatcher's clock: the moment its vehicle was first
        seen flying the mission (:attr:`mission_start_s`, 0.0 included); ``otherwise_s`` while it has
        not been seen flying yet (uploading, or started and not yet off the ground).

        A method and not a property because what a flight not yet flying stands for depends on the
        question: the timetable plans with its take-off one measured arm-and-start from now, a pack
        forecast and the timetable's end count it from now, and a leg that ends without ever having been
        seen flying is counted from its start (``watch.started_s``). Each caller names its own."""
        return self.mission_start_s if self.mission_start_s is not None else otherwise_s
