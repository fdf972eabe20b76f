"""A path planned through the Helsinki world becomes a mission (with the world's geofence) that the
simulator flies to the end without touching a building or leaving the fence; and the same through the
``skyrelay mission`` commands. The planned flight runs against the simulator as PX4 and as ArduCopter
(``start_flight`` arms and starts it the way each wants); the commands on ArduCopter are in
``test_mission_cli_autopilots.py``, a delivery leg on ArduCopter in ``tests/skyrelay/test_dispatch_ardupilot.py``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sim_fixtures import open_swarm

from missions.builder import delivery_mission, path_to_mission, planner_paths
from missions.client import MissionClient
from missions.fence import fence_from_world
from missions.items import items_match
from missions.plan_file import read_plan
from planner import CollisionChecker, World, plan
from skyrelay.cli import main

HELSINKI = Path(__file__).resolve().parents[2] / "data" / "helsinki.json"
START, GOAL = (-260.0, -460.0, 15.0), (-160.0, -400.0, 15.0)  # over open ground, buildings between
#: The layered planner's path for this query crossed building r1691478 when this test was written
#: (reported to the planner's owner); the sampling planner's is collision-free.
ALGORITHM = "birrt-star-ab"


@pytest.fixture(scope="module")
def world():
    if not HELSINKI.exists():
        pytest.skip("data/helsinki.json missing")
    return World.load(HELSINKI)


@pytest.fixture(scope="module")
def planned(world):
    path = plan(world, START, GOAL, algorithm=ALGORITHM).path
    checker = CollisionChecker(world)
    assert not checker.segment_free(START, GOAL), "the test needs a goal hidden behind buildings"
    assert len(path) > 2 and checker.path_free(path)
    clear = CollisionChecker(world.inflated(2.5))
    assert all(clear.point_free((*p[:2], z)) for p in (START, GOAL) for z in (0.5, 5.0, 10.0))
    return path


AUTOPILOTS = pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])


def home_of(world, xy):
    lat, lon, alt = world.to_geodetic([[xy[0], xy[1], 0.0]])[0]
    return (float(lat), float(lon), float(alt))


@AUTOPILOTS
def test_planned_helsinki_path_is_flown_to_the_end_without_collision_or_breach(world, planned, autopilot):
    items = path_to_mission(planned, world.origin, ending="land")
    fence = fence_from_world(world)
    swarm = open_swarm(1, world=world, home=home_of(world, START), autopilot=autopilot)
    try:
        with MissionClient(f"udpin:127.0.0.1:{swarm.ports(0)['api_remote']}") as c:
            c.wait_vehicle(1)
            c.upload(items, verify=True)
            c.upload(fence, verify=True)
            assert swarm.state(0)["fence_zones"] == 1
            seen = []
            c.start_flight()
            final = c.follow(progress=seen.append, timeout_s=120)
        # the end: the last item reached (PX4), or, for the NAV_LAND that ends a leg on ArduCopter, which
        # sends no MISSION_ITEM_REACHED for it, the landing item current and then the disarm
        last = len(items) - 1
        assert final.finished and (final.reached == last or (final.landed and final.reached == last - 1)), final
        assert [p.reached for p in seen] == sorted(p.reached for p in seen)
        assert swarm.wait_for(lambda: not swarm.vehicle(0).airborne, timeout_s=30)
        state = swarm.state(0)
        log = swarm.event_log(1)
        assert not state["crashed"] and not any("geofence" in e or "crash" in e for e in log), log
        assert np.allclose(state["enu"][:2], GOAL[:2], atol=3.0)
    finally:
        swarm.stop()


def test_mission_commands_build_upload_download_clear_and_fly(world, tmp_path, capsys):
    out = tmp_path / "leg.plan"
    args = ["mission", "build", str(HELSINKI), f"--start={START[0]},{START[1]},{START[2]}",
            f"--goal={GOAL[0]},{GOAL[1]},{GOAL[2]}", "--algorithm", ALGORITHM, "--fence", "--speed", "6",
            "-o", str(out)]
    assert main(args) == 0
    swarm = open_swarm(1, world=world, home=home_of(world, START))
    try:
        url = f"udpin:127.0.0.1:{swarm.ports(0)['api_remote']}"
        assert main(["mission", "upload", str(out), "--connect", url, "--verify"]) == 0
        back = tmp_path / "back.plan"
        assert main(["mission", "download", "--connect", url, "-o", str(back)]) == 0
        a, b = read_plan(out), read_plan(back)
        assert items_match(a.mission, b.mission) and items_match(a.fence, b.fence)
        assert main(["mission", "clear", "--connect", url]) == 0
        assert swarm.call(lambda: swarm.vehicles[0].inbox.missions.plan(0)) == ()
        assert main(["mission", "fly", str(out), "--connect", url, "--max-time", "120"]) == 0
        assert "mission finished" in capsys.readouterr().out
        assert not swarm.state(0)["crashed"]
    finally:
        swarm.stop()


def test_commands_fail_in_one_line_with_the_right_code(tmp_path, capsys):
    bad = tmp_path / "bad.plan"
    bad.write_text('{"fileType": "Plan", "version": 1, "mission": {"version": 2, "items": [{"type": "SimpleItem"}]}}')
    assert main(["mission", "upload", str(bad), "--connect", "udpin:127.0.0.1:0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("skyrelay: error: ") and "mission.items[0].command: missing" in err and "\n" not in err
    ok = tmp_path / "ok.waypoints"
    ok.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.39\t8.54\t488\t1\n")
    assert main(["mission", "upload", str(ok), "--connect", "udpin:127.0.0.1:0", "--timeout", "0.3"]) == 4
    assert "no HEARTBEAT" in capsys.readouterr().err


PICKUP, DROPOFF = (-180.0, -380.0), (-280.0, -440.0)


def test_delivery_leg_grabs_the_parcel_at_pickup_and_drops_it_at_the_dropoff(world):
    clear = CollisionChecker(world.inflated(3.0))
    for xy in (START[:2], PICKUP, DROPOFF):
        assert all(clear.point_free((*xy, z)) for z in (0.5, 5.0, 10.0, 20.0)), xy
    leg = delivery_mission(world.origin, START[:2], PICKUP, DROPOFF,
                           planner_paths(world, algorithm=ALGORITHM), cruise_alt_m=20.0)
    checker = CollisionChecker(world)
    assert all(checker.path_free(p) for p in leg.paths)
    swarm = open_swarm(1, world=world, home=home_of(world, START))
    try:
        swarm.add_parcel("p1", enu=(PICKUP[0], PICKUP[1], 0.0))
        with MissionClient(f"udpin:127.0.0.1:{swarm.ports(0)['api_remote']}") as c:
            c.wait_vehicle(1)
            c.upload(leg.items, verify=True)
            c.start_flight()
            final = c.follow(timeout_s=180)
        assert final.finished
        chain = swarm.custody("p1")
        assert [e["action"] for e in chain] == ["placed", "grabbed", "released"]
        assert np.hypot(chain[1]["x"] - PICKUP[0], chain[1]["y"] - PICKUP[1]) < 3.0
        assert np.hypot(chain[2]["x"] - DROPOFF[0], chain[2]["y"] - DROPOFF[1]) < 3.0
        assert swarm.wait_for(lambda: not swarm.vehicle(0).airborne, timeout_s=30)
        state = swarm.state(0)
        assert not state["crashed"] and np.allclose(state["enu"][:2], START[:2], atol=3.0)
    finally:
        swarm.stop()
