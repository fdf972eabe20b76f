"""Flying one operation on one vehicle: the mission, its upload, and watching it to the end.

:func:`build_leg` plans the operation's three parts around the buildings (home -> pickup, pickup ->
drop-off, drop-off -> home; ``planner.plan``) and turns them into a delivery mission
(:func:`missions.delivery_mission`): take off, fly to the pickup, hover low and grab (DO_GRIPPER),
fly to the drop-off, hover low and release, fly home and land. The sequence numbers of the grab and
release items are kept, because MISSION_CURRENT passing them is how the dispatcher knows, from the
vehicle's own telemetry, that the parcel changed hands.

:class:`LegWatch` turns telemetry into what happened, one call of :meth:`LegWatch.poll` at a time:
``grabbed``, ``released``, ``done`` (landed home, disarmed) or a failure. Failures, and how each is
recognised (the thesis has none of this; these are our rules):

* ``link-lost``: nothing heard for ``link_timeout_s`` wall seconds;
* ``motor`` / ``battery`` / ``fence-breach`` / ``crash``: the vehicle's STATUSTEXT says so, or it
  switched to RTL or LAND by itself (a failsafe) before the mission's end;
* ``landed-away``: on the ground and disarmed before the last item, away from home;
* ``stalled``: the mission took more than ``stall_factor`` times its planned duration.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from fleet.telemetry import VehicleLinks
from missions import delivery_mission
from missions.builder import GRIPPER_GRAB, GRIPPER_RELEASE, FlightSettings, waypoint_items
from missions.items import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_DO_GRIPPER,
    MAV_CMD_NAV_LAND,
    MAV_FRAME_MISSION,
    MissionItem,
    enu_item,
    renumber,
)
from planner import World, plan
from planner.cost import EnergyCost

__all__ = ["Leg", "build_leg", "rest_of_leg", "LegWatch", "LegEvent", "FAILURE_WORDS"]

MISSION_STATE_ACTIVE, MISSION_STATE_COMPLETE = 3, 5
FAILURE_WORDS = (("motor", "motor"), ("battery", "battery"), ("fence", "fence-breach"), ("crash", "crash"),
                 ("gps", "gps-loss"))


@dataclass(frozen=True)
class Leg:
    """A planned operation: mission items, the grab / release sequence numbers, the planned track
    (ENU metres), its planner cost, and the planned duration (seconds at cruise speed plus hovers)."""

    items: tuple[MissionItem, ...]
    grab_seq: int
    release_seq: int
    track: np.ndarray
    cost: float
    length_m: float
    duration_s: float


def build_leg(world: World, home, pickup, dropoff, *, cruise_alt_m: float, speed_mps: float,
              clearance_m: float, cost: EnergyCost, path_cache: dict | None = None,
              grab_alt_m: float = 1.5, grab_hold_s: float = 2.0) -> Leg:
    """Plan the operation (ENU metres, ground points) and build its mission; see the module docstring."""
    cache = path_cache if path_cache is not None else {}

    def plan_path(a, b) -> np.ndarray:
        key = (tuple(np.round(a, 2)), tuple(np.round(b, 2)))
        if key not in cache:
            cache[key] = plan(world, a, b, cost=cost, clearance=clearance_m).path
        return cache[key]

    settings = FlightSettings(acceptance_radius_m=2.0, speed_mps=speed_mps)
    m = delivery_mission(world.origin, home, pickup, dropoff, plan_path, cruise_alt_m=cruise_alt_m,
                         grab_alt_m=grab_alt_m, grab_hold_s=grab_hold_s, settings=settings)
    grippers = [it.seq for it in m.items if it.command == MAV_CMD_DO_GRIPPER]
    grab = next(it.seq for it in m.items if it.command == MAV_CMD_DO_GRIPPER and it.param2 == GRIPPER_GRAB)
    release = next(it.seq for it in m.items if it.command == MAV_CMD_DO_GRIPPER and it.param2 == GRIPPER_RELEASE)
    assert len(grippers) == 2
    pc = cost.path_cost(m.track)
    vertical = 2 * (cruise_alt_m - grab_alt_m) * 2 + 2 * cruise_alt_m
    duration = pc.length / speed_mps + vertical / 2.0 + 2 * grab_hold_s
    return Leg(m.items, grab, release, m.track, float(pc.cost), float(pc.length), float(duration))


def rest_of_leg(world: World, position, home, pickup, dropoff, *, grabbed: bool, released: bool,
                cruise_alt_m: float, speed_mps: float, clearance_m: float, cost: EnergyCost,
                grab_alt_m: float = 1.5, grab_hold_s: float = 2.0) -> Leg:
    """What is left of a leg, flown from ``position`` (ENU metres, in the air) with no take-off: to the
    pickup and grab unless ``grabbed``, to the drop-off and release unless ``released``, home and land.
    Used when a new no-fly zone crosses a flight under way (every part is planned anew)."""
    origin, home_z = world.origin, float(home[2]) if len(home) > 2 else 0.0
    settings = FlightSettings(acceptance_radius_m=2.0, speed_mps=speed_mps)
    here = np.asarray(position, dtype=float)
    items: list[MissionItem] = [MissionItem(0, MAV_FRAME_MISSION, MAV_CMD_DO_CHANGE_SPEED, 1.0, speed_mps, -1.0)]
    track = [here[None, :]]
    grab = release = -1
    stops = ([(pickup, GRIPPER_GRAB)] if not grabbed else []) + ([(dropoff, GRIPPER_RELEASE)] if not released else [])
    for ground, action in [*stops, (home, None)]:
        g = np.array([ground[0], ground[1], ground[2] if len(ground) > 2 else 0.0], dtype=float)
        above = g + np.array([0.0, 0.0, cruise_alt_m])
        path = plan(world, tuple(here), tuple(above), cost=cost, clearance=clearance_m).path
        items += waypoint_items(path[1:], origin, settings, home_z)
        track.append(path[1:])
        if action is None:
            items.append(enu_item(0, MAV_CMD_NAV_LAND, g, origin, home_z_m=home_z, params=(0.0, 0.0, 0.0, math.nan)))
            break
        low = g + np.array([0.0, 0.0, grab_alt_m])
        items += waypoint_items(low[None, :], origin, replace(settings, hold_s=grab_hold_s), home_z)
        items.append(MissionItem(0, MAV_FRAME_MISSION, MAV_CMD_DO_GRIPPER, 1.0, float(action)))
        if action == GRIPPER_GRAB:
            grab = len(items) - 1
        else:
            release = len(items) - 1
        items += waypoint_items(above[None, :], origin, settings, home_z)
        here = above
    items = list(renumber(items))
    full = np.vstack(track)
    pc = cost.path_cost(full)
    duration = pc.length / speed_mps + len(stops) * (2 * (cruise_alt_m - grab_alt_m) / 2.0 + grab_hold_s)
    return Leg(tuple(items), grab, release, full, float(pc.cost), float(pc.length), float(duration))


@dataclass
class LegEvent:
    kind: str  # grabbed, released, done, or a failure kind
    t_s: float
    position: tuple[float, float, float] | None = None  # ENU metres, for failures and put-downs
    detail: str = ""


@dataclass
class LegWatch:
    """Follows one vehicle's mission; see the module docstring for what it reports."""

    links: VehicleLinks
    vehicle: str
    world: World
    leg: Leg
    home_enu: tuple[float, float, float]
    grabbed: bool = False
    released: bool = False
    missed_grab: bool = False
    attached: bool = False  # True when re-attaching to a flight already under way (resume)
    link_timeout_s: float = 6.0
    stall_factor: float = 6.0
    min_stall_s: float = 120.0
    started_s: float = field(default=0.0)
    _texts_seen: int = 0
    _was_flying: bool = False

    def __post_init__(self) -> None:
        self.started_s = self.links.clock_s()
        self._texts_seen = len(self.links.texts_since(self.vehicle, 0))

    def position_enu(self) -> tuple[float, float, float] | None:
        s = self.links.state(self.vehicle)
        if s.lat is None:
            return None
        p = self.world.from_geodetic([[s.lat, s.lon, s.alt_m]])[0]
        return (float(p[0]), float(p[1]), float(p[2]))

    def poll(self) -> list[LegEvent]:
        """What happened since the last call (possibly several things, in order)."""
        links, v = self.links, self.vehicle
        now = links.clock_s()
        text_failure = self._read_texts()
        progress = links.client(v).mission_progress(links.specs[v].sysid)
        state = links.state(v)
        complete = progress.state == MISSION_STATE_COMPLETE
        passed = progress.current if not complete else len(self.leg.items)
        if state.in_air or state.armed:
            self._was_flying = True
        if not self.attached:
            # Until the vehicle is seen flying *this* mission, MISSION_CURRENT may still describe the
            # previous one (complete, with every item passed): read nothing into it yet.
            if not (progress.state == MISSION_STATE_ACTIVE and state.mode == "AUTO.MISSION" and state.armed):
                failure = text_failure or self._failure(now, state, progress, complete=False, flying=False)
                return [] if failure is None else [LegEvent(failure[0], now, self.position_enu(), failure[1])]
            self.attached = True
        events: list[LegEvent] = []
        # Only MISSION_CURRENT's seq counts: MISSION_ITEM_REACHED may still be the previous mission's.
        if not self.grabbed and not self.missed_grab and passed > self.leg.grab_seq:
            self.grabbed = True
            events.append(LegEvent("grabbed", now, self.position_enu()))
        if self.grabbed and not self.released and passed > self.leg.release_seq:
            self.released = True
            events.append(LegEvent("released", now, self.position_enu()))
        failure = text_failure or self._failure(now, state, progress, complete)
        if failure is not None:
            kind, detail = failure
            events.append(LegEvent(kind, now, self.position_enu(), detail))
        elif (self.released or self.missed_grab) and complete and not state.armed and not state.in_air:
            events.append(LegEvent("done", now, self.position_enu()))
        return events

    def _read_texts(self) -> tuple[str, str] | None:
        texts = self.links.texts_since(self.vehicle, self._texts_seen)
        self._texts_seen += len(texts)
        for _, text in texts:
            low = text.lower()
            if "no parcel in reach" in low:
                self.missed_grab = True  # the vehicle is fine: it flies on, and the leg is flown again
            for word, kind in FAILURE_WORDS:
                if word in low and any(w in low for w in ("fail", "breach", "crash", "lost", "empty")):
                    return kind, text
        return None

    def _failure(self, now: float, state, progress, complete: bool, flying: bool = True) -> tuple[str, str] | None:
        silent = self.links.silent_s(self.vehicle)
        if silent > self.link_timeout_s:
            return "link-lost", f"nothing heard for {silent:.1f} s"
        if complete:
            return None
        if not flying:
            if now - self.started_s > max(self.min_stall_s, self.stall_factor * self.leg.duration_s):
                return "stalled", f"mission not started after {now - self.started_s:.0f} s"
            return None
        if self._was_flying and state.mode in ("AUTO.RTL", "AUTO.LAND"):
            return "failsafe", f"vehicle switched to {state.mode} by itself"
        pos = self.position_enu()
        if self._was_flying and not state.armed and state.on_ground and pos is not None:
            away = math.dist(pos[:2], self.home_enu[:2])
            return "landed-away", f"on the ground {away:.0f} m from home before the mission's end"
        if now - self.started_s > max(self.min_stall_s, self.stall_factor * self.leg.duration_s):
            return "stalled", f"mission not done after {now - self.started_s:.0f} s"
        return None


def wait_until(predicate, timeout_s: float, poll_s: float = 0.05) -> bool:
    """Poll ``predicate`` until it is true or ``timeout_s`` wall seconds pass."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return bool(predicate())
