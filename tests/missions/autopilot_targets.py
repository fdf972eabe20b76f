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
from autopilot_params import battery_consumed_mah, fence_breach_count, position, read_params, reset_battery, set_params
from sim_fixtures import api_url, open_swarm

from missions.autopilot import ARDUPILOT, PX4, AutopilotProfile
from skyrelay.sitl_process import SitlMissing, SitlProcess, free_instance

__all__ = ["Target", "TARGETS", "open_target", "SITL_HOME", "LowBattery"]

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
#: ArduCopter acts on the fence it stores only with the fence on (``FENCE_ENABLE``, 0 in its defaults);
#: ``FENCE_TYPE`` 4 is the polygon type, which covers inclusion and exclusion polygons and circles
#: (``AC_Fence.h``: ``AC_FENCE_TYPE_POLYGON``), without the 300 m circle and 100 m ceiling of the default 7;
#: ``FENCE_ACTION`` 1 is RTL (or land where RTL cannot be flown). It is turned on only around a flight
#: with a fence: on at boot with none stored, it refuses to arm ("PreArm: Fences enabled, but none
#: selected", seen on its SITL; ``AC_Fence::pre_arm_check``, a polygon fence counts once one is uploaded).
#: PX4 acts on its stored fence by default (``GF_ACTION`` 2).
ARDUCOPTER_FENCE = {"FENCE_TYPE": 4, "FENCE_ACTION": 1}


def _nothing() -> None:
    return None


@dataclass
class LowBattery:
    """How the suite makes a target's battery run low on its next flight, by what each offers: ``arrange``
    before the flight, ``in_flight`` once it has begun (from the test's thread), ``restore`` after it."""

    arrange: Callable[[], None] = _nothing
    in_flight: Callable[[], None] = _nothing
    restore: Callable[[], None] = _nothing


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
    low_battery: LowBattery = field(default_factory=LowBattery)
    #: turns the autopilot's action on a stored fence on (True) or off (ArduCopter's FENCE_ENABLE);
    #: nothing to do on the others
    enable_fence: Callable[[bool], None] = field(default=lambda on: None)
    #: the breaches the autopilot itself counted (ArduCopter's FENCE_STATUS); None where it sends none
    fence_breaches: Callable[[], int | None] = field(default=lambda: None)
    #: where the vehicle is now (lat, lon degrees): a flight leaves it where it landed
    position: Callable[[], tuple[float, float]] = field(default=lambda: (0.0, 0.0))


def open_target(name: str) -> Target:
    """Start target ``name`` (one of :data:`TARGETS`); a missing SITL skips the calling test."""
    if name.startswith("sim-"):
        family = name[4:]
        swarm = open_swarm(1, autopilot=family)
        profile = ARDUPILOT if family == "ardupilot" else PX4
        url = api_url(swarm)
        return Target(name, url, tuple(swarm.vehicle(0).home_geo), profile, False, swarm.stop,
                      lambda: bool(swarm.state(0)["crashed"]), low_battery=_sim_low_battery(swarm),
                      position=lambda: position(url, 1))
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
                      wait_ready=sitl.wait_ready, mission_cap=650, fence_cap=FENCE_CAP, rally_cap=RALLY_CAP,
                      low_battery=_arducopter_low_battery(sitl),
                      enable_fence=lambda on: set_params(sitl.connection, sitl.sysid,
                                                         {**ARDUCOPTER_FENCE, "FENCE_ENABLE": int(on)}),
                      fence_breaches=lambda: fence_breach_count(sitl.connection, sitl.sysid),
                      position=lambda: position(sitl.connection, sitl.sysid))
    # PX4 v1.15.4 SITL answers a fence of 100 circles MAV_MISSION_NO_SPACE: the suite sends it FENCE_CAP
    return Target(name, sitl.connection, SITL_HOME, PX4, True, sitl.stop, console=sitl.console,
                  wait_ready=sitl.wait_ready, fence_cap=FENCE_CAP, rally_cap=RALLY_CAP,
                  low_battery=_px4_low_battery(sitl), position=lambda: position(sitl.connection, sitl.sysid))


def _sim_low_battery(swarm) -> LowBattery:
    """Our simulator: its own ``battery_failure`` fault once airborne (the energy drops to the emergency
    level; the personality lands, as ``COM_LOW_BAT_ACT`` 3 / ArduCopter's FS_BATT_ACTION say)."""

    def in_flight() -> None:
        assert swarm.wait_for(lambda: swarm.vehicle(0).airborne, timeout_s=30)
        swarm.set_vehicle_faults(0, battery_failure=True)

    def restore() -> None:  # the fault off and a fresh pack, as after a battery swap
        swarm.set_vehicle_faults(0, battery_failure=False)

        def fresh_pack() -> None:
            swarm.batteries.energy[0] = swarm.batteries.capacity[0]
            swarm.vehicle(0).battery_recharged()

        swarm.call(fresh_pack)

    return LowBattery(in_flight=in_flight, restore=restore)


def _px4_low_battery(sitl: SitlProcess) -> LowBattery:
    """PX4 v1.15.4 SITL: its battery simulator drains only while armed, from full to ``SIM_BAT_MIN_PCT`` in
    ``SIM_BAT_DRAIN`` seconds, and is full again once disarmed (``simulation/battery_simulator/
    BatterySimulator.cpp``; defaults 60 s, 50 %: it never runs low). With 20 s and 2 % it is critical
    about 19 s after arming, and the SITL's ``COM_LOW_BAT_ACT`` 2 (``init.d-posix/rcS``) lands it, after
    ``COM_FAIL_ACT_T`` in Hold."""
    def arrange() -> None:
        set_params(sitl.connection, sitl.sysid, {"SIM_BAT_DRAIN": 20.0, "SIM_BAT_MIN_PCT": 2.0})

    def restore() -> None:
        set_params(sitl.connection, sitl.sysid, {"SIM_BAT_DRAIN": 60.0, "SIM_BAT_MIN_PCT": 50.0})

    return LowBattery(arrange=arrange, restore=restore)


def _arducopter_low_battery(sitl: SitlProcess) -> LowBattery:
    """ArduCopter 4.5.7 SITL: its battery monitor counts the simulated current's mAh; the low failsafe
    fires when the remaining capacity (``BATT_CAPACITY`` less what was used) falls under ``BATT_LOW_MAH``
    and acts by ``BATT_FS_LOW_ACT`` (2: RTL; ``AP_BattMonitor_Params.cpp``; both 0, off, in its
    defaults). The threshold is put 30 mAh under what remains now: crossed in the first seconds of the
    flight. Its failsafe stays latched (``AP_BattMonitor::check_failsafes`` only escalates it, and the
    vehicle reports CRITICAL), until a reboot or MAV_CMD_BATTERY_RESET, which ``restore`` sends: a fresh
    pack, as after a battery swap."""
    def arrange() -> None:
        capacity = read_params(sitl.connection, sitl.sysid, ["BATT_CAPACITY"])["BATT_CAPACITY"]
        used = battery_consumed_mah(sitl.connection, sitl.sysid)
        set_params(sitl.connection, sitl.sysid, {"BATT_FS_LOW_ACT": 2, "BATT_LOW_MAH": capacity - used - 30.0})

    def restore() -> None:
        set_params(sitl.connection, sitl.sysid, {"BATT_FS_LOW_ACT": 0, "BATT_LOW_MAH": 0})
        reset_battery(sitl.connection, sitl.sysid)

    return LowBattery(arrange=arrange, restore=restore)
