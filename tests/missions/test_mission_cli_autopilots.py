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
from dataclasses import replace

import pytest
from autopilot_targets import TARGETS, open_target
from missions_fixtures import mission_plan
from pymavlink import mavutil

from missions.client import MissionClient
from missions.items import MissionItem, items_match, renumber
from missions.modes import Meaning
from missions.plan_file import MissionPlan, read_plan, write_plan
from skyrelay.cli import main
from tests.waiting import wait_until

MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_LAND = 16, 22, 21


@pytest.fixture(scope="module", params=[pytest.param(t, marks=pytest.mark.sitl) if t.endswith("-sitl") else t
                                        for t in TARGETS])
def target(request):
    t = open_target(request.param)
    yield t
    t.stop()


def wait_landed_and_disarmed(url: str, timeout_s: float) -> bool:
    """A HEARTBEAT from the vehicle's autopilot saying disarmed and STANDBY (on the ground)."""
    link = mavutil.mavlink_connection(url, source_system=254, autoreconnect=False)

    def on_the_ground() -> bool:
        hb = link.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0)
        return bool(hb is not None and hb.get_srcComponent() == 1 and hb.system_status == 3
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
    items = [MissionItem.at(0, MAV_CMD_NAV_TAKEOFF, lat, lon, 10.0, params=(0, 0, 0, math.nan))]
    for i in range(1, n):
        command = MAV_CMD_NAV_LAND if i == n - 1 else MAV_CMD_NAV_WAYPOINT
        items.append(MissionItem.at(i, command, lat, lon + 0.1 * i * metre_lon, 10.0,
                                    params=(0, 0, 0, math.nan)))
    return list(renumber(items, 0))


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
    target.wait_ready()  # as an operator waits for "ready to arm" after the last landing
    max_time = "300" if target.real else "120"
    assert main(["mission", "fly", str(fly), "--connect", target.url, "--max-time", max_time]) == 0, target.console()
    assert "mission finished" in capsys.readouterr().out
    assert not target.crashed()
    if n == 1:  # it holds at 10 m: land it for the next case
        with MissionClient(target.url) as c:
            c.wait_vehicle()
            c.set_mode(Meaning.LAND)
    assert wait_landed_and_disarmed(target.url, timeout_s=120 if target.real else 30)
