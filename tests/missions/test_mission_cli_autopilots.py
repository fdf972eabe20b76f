"""The ``skyrelay mission`` commands against every target (``autopilot_targets``: our simulator as PX4
and as ArduCopter, real PX4 v1.15.4 SITL and real ArduCopter 4.5.7 SITL, the real ones skipped without
their binaries), at 1, 100 and 1,000 items of each plan type: ``upload --verify`` of a plan with a
mission, a fence and rally points, then ``download`` (equal to what the vehicle keeps), ``clear`` (all
three gone, as a download then shows), and ``fly`` of a mission of that many items to its end. A test
reads a target only through MAVLink, so the same assertions hold for ours and for the real ones. The
1,000-item case does not run on our PX4 personality (its transfers at that size are in
``test_mission_client_sim.py``)."""

from __future__ import annotations

import math
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import pytest
from autopilot_targets import TARGETS, open_target
from missions_fixtures import mission_plan
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from missions.client import MissionClient
from missions.fence import circle_items
from missions.items import MissionItem, items_match, renumber
from missions.modes import Meaning
from missions.plan_file import MissionPlan, read_plan, write_plan
from planner.geo import to_e7
from skyrelay.cli import main
from tests.waiting import wait_until


@pytest.fixture(scope="module", params=[pytest.param(t, marks=pytest.mark.sitl) if t.endswith("-sitl") else t
                                        for t in TARGETS])
def target(request):
    t = open_target(request.param)
    yield t
    t.stop()


def wait_landed_and_disarmed(url: str, timeout_s: float, standby: bool = True) -> bool:
    """A HEARTBEAT from the vehicle's autopilot saying disarmed and (``standby``) STANDBY: on the ground
    and ready to arm again. Without ``standby``, disarmed alone (PX4 disarms only on the ground)."""
    link = mavutil.mavlink_connection(url, source_system=254, autoreconnect=False)

    def on_the_ground() -> bool:
        hb = link.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0)
        return bool(hb is not None and hb.get_srcComponent() == 1 and (hb.system_status == 3 or not standby)
                    and not hb.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    try:
        return wait_until(on_the_ground, timeout_s, interval_s=0)
    finally:
        link.close()


def flyable(home: tuple[float, float, float], n: int) -> list[MissionItem]:
    """``n`` items near ``home``: a take-off to 10 m, waypoints 0.1 m apart eastwards (inside the
    acceptance radius), a landing last (``n`` = 1: the take-off alone, after which it holds in the air)."""
    lat, lon, _ = home
    metre_lon = 1.0 / (111_320.0 * math.cos(math.radians(lat)))
    items = [MissionItem.at(0, mavlink.MAV_CMD_NAV_TAKEOFF, lat, lon, 10.0, params=(0, 0, 0, math.nan))]
    for i in range(1, n):
        command = mavlink.MAV_CMD_NAV_LAND if i == n - 1 else mavlink.MAV_CMD_NAV_WAYPOINT
        items.append(MissionItem.at(i, command, lat, lon + 0.1 * i * metre_lon, 10.0,
                                    params=(0, 0, 0, math.nan)))
    return list(renumber(items, 0))


def eastwards(lat: float, lon: float, easts_m: list[float]) -> list[MissionItem]:
    """A take-off to 10 m at (lat, lon), waypoints at 10 m ``easts_m`` metres east of it, and a landing
    at the last one."""
    metre_lon = 1.0 / (111_320.0 * math.cos(math.radians(lat)))
    no_yaw = (0, 0, 0, math.nan)
    items = [MissionItem.at(0, mavlink.MAV_CMD_NAV_TAKEOFF, lat, lon, 10.0, params=no_yaw)]
    items += [MissionItem.at(0, mavlink.MAV_CMD_NAV_WAYPOINT, lat, lon + east * metre_lon, 10.0, params=no_yaw)
              for east in easts_m]
    items.append(MissionItem.at(0, mavlink.MAV_CMD_NAV_LAND, lat, lon + easts_m[-1] * metre_lon, 0.0, params=no_yaw))
    return items


@pytest.mark.parametrize("n", [1, 100, 1000])
def test_upload_verify_download_clear_fly(target, tmp_path, capsys, n):
    if n == 1000 and target.name == "sim-px4":
        pytest.skip("our PX4 personality's 1,000-item transfers: test_mission_client_sim.py")
    if target.mission_cap is not None and n > target.mission_cap:
        too_many = tmp_path / "too-many.plan"
        write_plan(MissionPlan(mission=tuple(mission_plan(n))), too_many)
        assert main(["mission", "upload", str(too_many), "--connect", target.url]) == 4
        assert f"Only {target.mission_cap} items are supported" in capsys.readouterr().err
        return
    # as an operator waits for "ready to arm" after the last case's landing (a real PX4 refuses for a few
    # seconds after one: "Preflight Fail: vertical velocity unstable"). Here, not after the clear below:
    # PX4 v1.15.4 checks arming for the mode it is in, and a PX4 that landed in Mission mode and then had
    # its mission cleared reports system_status UNINIT and the pre-arm bit unhealthy until it has a mission
    # again (``pre_flight_checks_pass`` in ``mavlink/streams/HEARTBEAT.hpp``; seen on its SITL after the
    # 100-item flight: custom mode AUTO.MISSION, status 0 for minutes, STANDBY again on a switch to Hold).
    # ``mission fly`` uploads its mission first, so that state does not stop it.
    target.wait_ready()
    full = tmp_path / "full.plan"
    fences, rallies = min(n, target.fence_cap or n), min(n, target.rally_cap or n)  # what the target stores
    # the exclusion circles 1.1 km north of home: one around home makes a real PX4 call its geofence
    # invalid ("Geofence invalid, doesn't contain Home position") and refuse missions even after a clear
    fence = [replace(i, x=i.x + 100_000) for i in mission_plan(fences, 1)]
    write_plan(MissionPlan(mission=tuple(mission_plan(n)), fence=tuple(fence),
                           rally=tuple(mission_plan(rallies, 2))), full)
    assert main(["mission", "upload", str(full), "--connect", target.url, "--verify"]) == 0
    assert f"uploaded {n} mission items" in capsys.readouterr().out
    back = tmp_path / "back.plan"
    assert main(["mission", "download", "--connect", target.url, "-o", str(back)]) == 0
    sent, got = read_plan(full), read_plan(back)
    assert items_match(got.mission, target.profile.as_stored(sent.mission, 0), xy_tolerance=1, z_tolerance_m=0.01)
    # a .plan file keeps a fence as polygons and circles and rally points as positions: the file's own
    # frames come back, so they are compared as written
    assert items_match(got.fence, sent.fence, xy_tolerance=1) and items_match(got.rally, sent.rally, xy_tolerance=1)
    assert main(["mission", "clear", "--connect", target.url]) == 0
    empty = tmp_path / "empty.plan"
    assert main(["mission", "download", "--connect", target.url, "-o", str(empty)]) == 0
    cleared = read_plan(empty)
    assert (cleared.mission, cleared.fence, cleared.rally) == ((), (), ())
    fly = tmp_path / "fly.plan"
    write_plan(MissionPlan(mission=tuple(flyable(target.home, n))), fly)
    max_time = "300" if target.real else "120"
    assert main(["mission", "fly", str(fly), "--connect", target.url, "--max-time", max_time]) == 0, target.console()
    assert "mission finished" in capsys.readouterr().out
    assert not target.crashed()
    if n == 1:  # it holds at 10 m: land it for the next case
        with MissionClient(target.url) as c:
            c.wait_vehicle()
            c.set_mode(Meaning.LAND)
    assert wait_landed_and_disarmed(target.url, timeout_s=120 if target.real else 30)


def test_a_low_battery_failsafe_ends_mission_fly_with_exit_4(target, tmp_path, capsys):
    """A mission out and back 100 m east, twice (about 80 s at 5 m/s), with the battery made to run low
    in flight by what each target offers (``autopilot_targets.LowBattery``): the autopilot takes the
    vehicle out of the mission by itself (PX4: Hold for ``COM_FAIL_ACT_T``, then Land; ArduCopter: RTL;
    ours: Land) and ``mission fly`` ends at once with exit 4 saying so. Before the breach case: a real
    PX4 landed at its breach has stayed unready for minutes ("Preflight Fail: Yaw estimate error",
    once in three runs), and that case is the module's last."""
    target.wait_ready()
    lat, lon = target.position()
    items = eastwards(lat, lon, [100.0, 2.0, 100.0, 2.0])
    path = tmp_path / "long.plan"
    write_plan(MissionPlan(mission=renumber(items, 0)), path)
    argv = ["mission", "fly", str(path), "--connect", target.url, "--max-time", "240" if target.real else "60"]
    target.low_battery.arrange()
    try:
        with ThreadPoolExecutor(1) as pool:
            flown = pool.submit(main, argv)
            target.low_battery.in_flight()
            assert flown.result(timeout=300) == 4, target.console()
        err = capsys.readouterr().err
        # the first sign each gives: a mode of its own choosing, or PX4's failsafe flag (system_status
        # CRITICAL while armed: ``mavlink/streams/HEARTBEAT.hpp``) before its Hold
        assert re.search(r"switched to \w+ by itself|reports MAV_STATE_CRITICAL", err), err
        assert not target.crashed()
    finally:
        target.low_battery.restore()
        with MissionClient(target.url) as c:
            c.wait_vehicle()
            c.set_mode(Meaning.LAND)
        # disarmed is enough here: ArduCopter reports CRITICAL until its failsafe ends (``restore``)
        assert wait_landed_and_disarmed(target.url, timeout_s=180 if target.real else 30, standby=False)


def test_a_fence_breach_on_the_way_ends_mission_fly_with_exit_4(target, tmp_path, capsys):
    """A mission east from home crosses an exclusion circle lying between its two waypoints (neither
    waypoint inside: PX4 refuses a mission with one, "Geofence violation for waypoint"); each autopilot
    acts on the breach as it is configured (PX4 v1.15.4: ``GF_ACTION`` 2, Hold, its default in
    ``geofence_params.c``; ArduCopter 4.5.7: ``FENCE_ACTION`` 1, RTL, with ``FENCE_ENABLE`` 1 for this
    flight, ``autopilot_targets.ARDUCOPTER_FENCE``; our simulator as its personality's parameters say)
    and ``mission fly`` ends at once with exit 4 naming the breach, not at ``--max-time``. The vehicle
    is then landed where it is and, once disarmed, the fence cleared for the next test (PX4 reports
    itself not ready, status UNINIT, while the breach it stopped at stands)."""
    target.wait_ready()
    lat, lon = target.position()  # the last case landed it away from home: start where it is
    metre_lon = 1.0 / (111_320.0 * math.cos(math.radians(lat)))
    items = eastwards(lat, lon, [5.0, 110.0])
    fence = circle_items((to_e7(lat), to_e7(lon + 55.0 * metre_lon)), 12.0, inclusion=False)
    path = tmp_path / "breach.plan"
    write_plan(MissionPlan(mission=renumber(items, 0), fence=renumber(fence, 1)), path)
    max_time = "240" if target.real else "60"
    target.enable_fence(True)
    try:
        assert main(["mission", "fly", str(path), "--connect", target.url, "--max-time", max_time]) == 4, \
            target.console()
        err = capsys.readouterr().err
        # ArduCopter switches to RTL in the loop that finds the breach, and its HEARTBEAT may say so
        # before its FENCE_STATUS does: then the report is the failsafe's, and its own count the proof
        assert ("breached its geofence" in err
                or "switched to RTL by itself (a failsafe" in err and (target.fence_breaches() or 0) > 0), err
        assert not target.crashed()
    finally:
        with MissionClient(target.url) as c:
            c.wait_vehicle()
            c.set_mode(Meaning.LAND)
        assert wait_landed_and_disarmed(target.url, timeout_s=180 if target.real else 30, standby=False)
        assert main(["mission", "clear", "--connect", target.url]) == 0
        target.enable_fence(False)
