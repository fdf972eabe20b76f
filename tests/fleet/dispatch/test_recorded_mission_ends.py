"""The recorded ends of a mission on real autopilots, replayed (sans-I/O) through the mission client's
progress tracker and failure watch and the dispatcher's leg watch, as ``Dispatcher._snapshot`` joins
them (issue 22, item 3).

The recordings: ``../shared/reference/ardupilot-copter-4.5.7-wire.md`` ("A mission that ends with
NAV_LAND": no MISSION_ITEM_REACHED for the LAND item, then right after the disarm MISSION_CURRENT seq 1,
state ACTIVE, "Mission: 1 Takeoff") and ``../shared/reference/px4-v1.15.4-sitl-wire.md`` (mission_state
0 throughout, each MISSION_ITEM_REACHED repeated about once a second for ~10 s). Each replay is a list of
events in the recorded order; time is the event's index (the watch's stall bound is never near).
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest
from core_harness import WORLD
from pymavlink.dialects.v20 import common as mavlink

from fleet.dispatch.events import Snapshot
from fleet.dispatch.operation import LegWatch, build_leg
from missions.builder import GRIPPER_GRAB, GRIPPER_RELEASE
from missions.flight_watch import FlightWatch
from missions.modes import ARDUPILOT, mode_command
from missions.progress import ProgressTracker
from planner import World
from planner.cost import EnergyCost

HOME, PICKUP, DROP = (40.0, 40.0, 0.0), (360.0, 120.0, 0.0), (200.0, 20.0, 0.0)
ACTIVE = mavlink.MISSION_STATE_ACTIVE
ON_GROUND, IN_AIR = mavlink.MAV_LANDED_STATE_ON_GROUND, mavlink.MAV_LANDED_STATE_IN_AIR


@pytest.fixture(scope="module")
def leg():
    world = World.from_dict(WORLD)
    built = build_leg(world, HOME, HOME, [(PICKUP, GRIPPER_GRAB), (DROP, GRIPPER_RELEASE)], airborne=False,
                      cruise_alt_m=30.0, speed_mps=10.0, clearance_m=3.0, cost=EnergyCost())
    assert built.items[-1].command == mavlink.MAV_CMD_NAV_LAND  # every leg ends with a landing at home
    return built


@dataclass
class Replay:
    """One vehicle's recorded telemetry, fed as the client and the dispatcher read it. ``home_at_seq0``:
    ArduPilot numbers the planned items from 1 (its home is seq 0)."""

    n_items: int
    home_at_seq0: bool
    armed: bool = False
    mode: str = "hold"
    landed_state: int = ON_GROUND
    system_status: int = 3

    def __post_init__(self) -> None:
        self.tracker = ProgressTracker(1)
        self.watch: FlightWatch | None = None
        self.texts: list[str] = []

    def planned(self, vehicle_seq: int) -> int:
        return vehicle_seq - 1 if self.home_at_seq0 else vehicle_seq

    def feed(self, event: tuple) -> None:
        kind, *args = event
        if kind == "heartbeat":
            self.mode, self.armed, self.system_status = args
            self.tracker.on_heartbeat(self.armed)
        elif kind == "current":
            seq, state = args
            self.tracker.on_mission_current(self.planned(seq), self.n_items, state)
            if self.watch is not None:
                self.watch.on_current(self.planned(seq))
        elif kind == "reached":
            self.tracker.on_item_reached(self.planned(args[0]))
        elif kind == "text":
            self.tracker.on_text(args[0])
            self.texts.append(args[0])
        elif kind == "landed":
            self.landed_state = args[0]

    def snapshot(self) -> Snapshot:
        p = self.tracker.snapshot()
        texts, self.texts = tuple(self.texts), []
        return Snapshot("drone1", 0.1, HOME, 0.0, self.armed, self.mode, self.landed_state, self.system_status,
                        80.0, None, p.current, p.total, p.state, texts, mission_ended=p.finished)


def arducopter_nav_land(n: int, standby_seen_armed: bool) -> list[tuple]:
    """ArduCopter 4.5.7 flying ``n`` planned items (seq 1..n) to a NAV_LAND end, as recorded: per item
    "Reached command #N", MISSION_ITEM_REACHED, then the next MISSION_CURRENT (state ACTIVE); no
    MISSION_ITEM_REACHED for the LAND item; "SIM Hit ground", system_status 4 -> 3, "Disarming motors",
    and at once MISSION_CURRENT seq 1 (state ACTIVE) and "Mission: 1 Takeoff". The HEARTBEAT (1 Hz) may
    show STANDBY while still armed or only after the disarm: ``standby_seen_armed`` picks which."""
    events: list[tuple] = [("heartbeat", "guided", True, 3), ("landed", IN_AIR), ("heartbeat", "mission", True, 4),
                           ("current", 1, ACTIVE), ("text", "Mission: 1 Takeoff")]
    for seq in range(2, n + 1):
        events += [("text", f"Reached command #{seq - 1}"), ("reached", seq - 1), ("current", seq, ACTIVE)]
    events += [("text", "SIM Hit ground at 0.478990 m/s"), ("landed", ON_GROUND)]
    if standby_seen_armed:
        events.append(("heartbeat", "mission", True, 3))
    events += [("text", "Disarming motors"), ("current", 1, ACTIVE), ("text", "Mission: 1 Takeoff"),
               ("heartbeat", "mission", False, 3)]
    return events


def px4_v1_15(n: int, repeats: int = 10) -> list[tuple]:
    """PX4 v1.15.4 flying ``n`` items (seq 0..n-1): mission_state 0 throughout, each MISSION_ITEM_REACHED
    sent ``repeats`` times (once, then about once a second), the landing at the end, auto-disarm."""
    events: list[tuple] = [("heartbeat", "mission", True, 4), ("landed", IN_AIR), ("current", 0, 0)]
    for seq in range(n):
        events.append(("reached", seq))
        if seq + 1 < n:
            events.append(("current", seq + 1, 0))
        events += [("reached", seq)] * (repeats - 1)
    events += [("landed", ON_GROUND), ("heartbeat", "mission", False, 3)]
    events += [("reached", n - 1)] * repeats  # still repeating after the disarm
    return events


@pytest.mark.parametrize("standby_seen_armed", [True, False], ids=["standby-armed", "standby-after-disarm"])
def test_arducopter_nav_land_end_is_the_end_for_the_client(leg, standby_seen_armed):
    n = len(leg.items)
    r = Replay(n, home_at_seq0=True)
    commands = tuple(it.command for it in leg.items)
    r.watch = FlightWatch(1, commands)
    done = r.tracker.follow()
    problems = []
    for event in arducopter_nav_land(n, standby_seen_armed):
        r.feed(event)
        if event[0] in ("heartbeat", "text", "current"):
            problems.append(r.watch.on_message(_message(event)))
    assert [p for p in problems if p] == []
    progress = done.result(timeout=0)
    assert progress.finished and progress.landed and progress.current == 0  # the reset shows, the end holds


def test_arducopter_landing_before_the_last_item_still_fails(leg):
    n = len(leg.items)
    r = Replay(n, home_at_seq0=True)
    done = r.tracker.follow()
    for event in arducopter_nav_land(4, standby_seen_armed=False):  # lands after item 4 of n
        r.feed(event)
    with pytest.raises(Exception, match=r"disarmed at mission item 3 before the end"):
        done.result(timeout=0)


@pytest.mark.parametrize("standby_seen_armed", [True, False], ids=["standby-armed", "standby-after-disarm"])
def test_arducopter_nav_land_leg_is_done_for_the_dispatcher(leg, standby_seen_armed):
    r = Replay(len(leg.items), home_at_seq0=True)
    watch = LegWatch(leg, HOME, started_s=0.0)
    kinds = []
    for t, event in enumerate(arducopter_nav_land(len(leg.items), standby_seen_armed)):
        r.feed(event)
        kinds += [e.kind for e in watch.observe(r.snapshot(), float(t))]
    assert kinds == ["grabbed", "released", "done"], kinds


def test_px4_repeated_reached_is_one_event_each_and_the_end_is_the_last_item(leg):
    n = len(leg.items)
    r = Replay(n, home_at_seq0=False)
    seen = []
    done = r.tracker.follow(seen.append)
    for event in px4_v1_15(n):
        r.feed(event)
    progress = done.result(timeout=0)
    assert progress.finished and progress.reached == n - 1
    changes = [b.reached for a, b in zip([None, *seen], seen, strict=False) if a is None or a.reached != b.reached]
    assert [c for c in changes if c >= 0] == list(range(n))  # each item reached once, in order


def test_px4_repeats_of_the_last_mission_do_not_end_the_next(leg):
    n = len(leg.items)
    r = Replay(n, home_at_seq0=False)
    r.tracker.follow()
    for event in px4_v1_15(n):
        r.feed(event)
    # the next mission, 3 items, armed and started within the ~10 s the last item is still repeated
    r.n_items = 3
    r.feed(("current", 0, 0))
    nxt = r.tracker.follow()
    for event in [("heartbeat", "mission", True, 4), ("reached", n - 1), ("reached", n - 1)]:
        r.feed(event)
    assert not nxt.done()
    for event in [("reached", 0), ("current", 1, 0), ("reached", 1), ("current", 2, 0), ("reached", 2)]:
        r.feed(event)
    assert nxt.result(timeout=0).reached == 2


def test_px4_state_0_leg_attaches_and_is_done_for_the_dispatcher(leg):
    r = Replay(len(leg.items), home_at_seq0=False)
    watch = LegWatch(leg, HOME, started_s=0.0)
    kinds = []
    for t, event in enumerate(px4_v1_15(len(leg.items), repeats=3)):
        r.feed(event)
        kinds += [e.kind for e in watch.observe(r.snapshot(), float(t))]
        if "done" in kinds:
            break  # the core ends the flight there
    assert kinds == ["grabbed", "released", "done"], kinds


def _message(event: tuple):
    """The pymavlink message FlightWatch reads for a replayed heartbeat, text or MISSION_CURRENT, as an
    ArduCopter (sysid 1, compid 1) sends it: packed and parsed again."""
    kind, *args = event
    if kind == "heartbeat":
        mode, armed, status = args
        cmd = mode_command(ARDUPILOT, {"mission": "AUTO", "guided": "GUIDED"}[mode])
        msg = mavlink.MAVLink_heartbeat_message(2, 3, cmd.base_mode | (128 if armed else 0), cmd.custom_mode,
                                                status, 3)
    elif kind == "text":
        msg = mavlink.MAVLink_statustext_message(6, args[0].encode())
    else:
        msg = mavlink.MAVLink_mission_current_message(args[0])
    return mavlink.MAVLink(None).parse_buffer(msg.pack(mavlink.MAVLink(None, 1, 1)))[0]
