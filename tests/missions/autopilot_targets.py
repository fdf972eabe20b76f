"""The four targets the mission suite runs against (issue 22): our simulator as PX4 and as ArduCopter, and
real PX4 v1.15.4 SITL and real ArduCopter 4.5.7 SITL (``skyrelay.sitl_process``; skipped, with the
reason, where ``SKYRELAY_PX4_SITL`` / ``SKYRELAY_ARDUPILOT_SITL`` are not set).

A test sees a target only through MAVLink: ``url`` for the ``skyrelay mission`` commands and
``MissionClient``, ``home`` (lat, lon degrees, alt m AMSL) to place a mission near, ``profile`` for what
the autopilot stores. ``crashed()`` is our simulator's own record; a real SITL has none (False).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import pytest
from sim_fixtures import api_url, open_swarm

from missions.autopilot import ARDUPILOT, PX4, AutopilotProfile
from skyrelay.sitl_process import SitlMissing, SitlProcess, free_instance

__all__ = ["Target", "TARGETS", "open_target", "SITL_HOME"]

#: where the real SITLs are put: our simulator's default home, which the suite's plans
#: (``missions_fixtures.mission_plan``) are near. PX4 checks a mission's feasibility at upload: a first
#: waypoint 1,772 km away gave "First waypoint too far away: 1772063m, 900 max" and "mission check
#: failed", and after that PX4 v1.15.4 refused "Switching to Mission" even for the next mission
#: uploaded, near home (seen on its SITL). PX4's SIH keeps its own ground height.
SITL_HOME = (47.397742, 8.545594, 488.0)
#: ArduCopter SITL's speed-up in these tests (PX4's SIH runs in real time only)
ARDUPILOT_SPEEDUP = 4.0
FENCE_CAP, RALLY_CAP = 20, 20
TARGETS = ["sim-px4", "sim-ardupilot", "px4-sitl", "ardupilot-sitl"]


@dataclass
class Target:
    name: str
    url: str
    home: tuple[float, float, float]
    profile: AutopilotProfile
    real: bool
    stop: Callable[[], None]
    crashed: Callable[[], bool] = field(default=lambda: False)
    #: waits until a ground station would arm it again (a real PX4 refuses for a few seconds after a
    #: landing: "Preflight Fail: vertical velocity unstable"); nothing to wait for on ours
    wait_ready: Callable[[], object] = field(default=lambda: None)
    #: the end of what the autopilot printed (a real SITL's console; empty for ours), for a failure's message
    console: Callable[[], str] = field(default=lambda: "")
    #: the most mission, fence and rally items the target stores (None: no limit below the test's sizes)
    mission_cap: int | None = None
    fence_cap: int | None = None
    rally_cap: int | None = None


def open_target(name: str) -> Target:
    """Start target ``name`` (one of :data:`TARGETS`); a missing SITL skips the calling test."""
    if name.startswith("sim-"):
        family = name[4:]
        swarm = open_swarm(1, autopilot=family)
        profile = ARDUPILOT if family == "ardupilot" else PX4
        return Target(name, api_url(swarm), tuple(swarm.vehicle(0).home_geo), profile, False, swarm.stop,
                      lambda: bool(swarm.state(0)["crashed"]))
    family = name.removesuffix("-sitl")
    try:
        sitl = SitlProcess.start(family, free_instance(family, 1), SITL_HOME, speedup=ARDUPILOT_SPEEDUP)
    except SitlMissing as missing:
        pytest.skip(f"real {family} SITL: {missing}")
    try:
        sitl.wait_ready()
    except Exception:
        sitl.stop()
        raise
    if family == "ardupilot":
        # ArduCopter 4.5.7 SITL with copter.parm stores a small fence: a MISSION_COUNT of 100 is answered
        # NO_SPACE "Only 70 items are supported", 70 exclusion circles MAV_MISSION_ERROR (a circle takes
        # more of its fence storage than a vertex); the suite sends it FENCE_CAP of them. Its mission
        # store holds 650 items ("Only 650 items are supported" to a MISSION_COUNT of 1,000)
        return Target(name, sitl.connection, SITL_HOME, ARDUPILOT, True, sitl.stop, console=sitl.console,
                      wait_ready=sitl.wait_ready, mission_cap=650, fence_cap=FENCE_CAP, rally_cap=RALLY_CAP)
    # PX4 v1.15.4 SITL answers a fence of 100 circles MAV_MISSION_NO_SPACE: the suite sends it FENCE_CAP
    return Target(name, sitl.connection, SITL_HOME, PX4, True, sitl.stop, console=sitl.console,
                  wait_ready=sitl.wait_ready, fence_cap=FENCE_CAP, rally_cap=RALLY_CAP)
