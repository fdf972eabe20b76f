"""From paths to missions: takeoff, waypoints, speed, endings, the delivery leg, thinning, fences, rally."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from missions.builder import FlightSettings, delivery_mission, path_to_mission
from missions.errors import MissionBuildError
from missions.fence import Fence, fence_from_world, rally_items
from missions.thinning import max_deviation, thin_path
from missions.validation import check_item, check_plan
from planner import World
from planner.geo import Origin, geodetic_to_enu

ORIGIN = Origin(47.397742, 8.545594, 488.0)
WORLD = World.from_dict({
    "version": 1, "origin": ORIGIN.to_dict(), "bounds": [0, 0, 0, 400, 300, 100],
    "obstacles": [{"box": [100, 100, 0, 150, 150, 40], "id": "b1"}],
    "no_fly": [{"polygon": [[300, 50], [350, 50], [350, 100]], "zmin": 0, "zmax": 100, "id": "nfz"},
               {"circle": [200, 250, 20], "zmin": 0, "zmax": 100, "id": "round"}]})


def enu_of(item):
    x, y, _ = geodetic_to_enu(item.lat, item.lon, ORIGIN.alt, ORIGIN)
    return float(x), float(y), item.z


def test_path_to_mission_takeoff_waypoints_speed_and_land():
    path = np.array([[0, 0, 0], [0, 0, 20], [50, 0, 20], [50, 80, 30]], dtype=float)
    items = path_to_mission(path, ORIGIN, settings=FlightSettings(acceptance_radius_m=3, speed_mps=8))
    assert [i.command for i in items] == [22, 178, 16, 16, 16, 21]
    assert [i.seq for i in items] == list(range(6)) and items[0].current == 1
    assert items[0].z == 20.0 and enu_of(items[0])[:2] == pytest.approx((0, 0), abs=0.01)
    assert items[1].param2 == 8 and items[1].frame == 2
    assert all(i.param2 == 3 and math.isnan(i.param4) and i.frame == 6 for i in items[2:5])
    assert enu_of(items[4]) == pytest.approx((50, 80, 30), abs=0.02)
    assert enu_of(items[5]) == pytest.approx((50, 80, 0), abs=0.02)
    assert all(check_item(i) == 0 for i in items)


@pytest.mark.parametrize(("ending", "last"), [("land", 21), ("loiter", 17), ("rtl", 20), ("none", 16)])
def test_endings(ending, last):
    items = path_to_mission([[0, 0, 10], [10, 0, 10]], ORIGIN, ending=ending)
    assert items[0].command == mavlink.MAV_CMD_NAV_TAKEOFF and items[0].z == 10 and items[-1].command == last


def test_bad_paths_and_options_are_named():
    with pytest.raises(MissionBuildError, match="ending must be one of"):
        path_to_mission([[0, 0, 10]], ORIGIN, ending="crash")
    with pytest.raises(MissionBuildError, match="take-off altitude"):
        path_to_mission([[0, 0, 0], [5, 0, 1]], ORIGIN)
    with pytest.raises(MissionBuildError, match=r"\(n, 3\)"):
        path_to_mission([[0, 0]], ORIGIN)


def test_home_height_makes_altitudes_relative():
    items = path_to_mission([[0, 0, 15], [10, 0, 25]], ORIGIN, home_z_m=5.0, ending="none")
    assert [i.z for i in items] == [10.0, 10.0, 20.0]


def straight_planner(a, b):
    """A stand-in planner: three collinear points per leg (thinning removes the middle one)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.array([a, (a + b) / 2, b])


@pytest.mark.parametrize("grab", ["hover", "land"])
def test_delivery_leg_grabs_at_pickup_and_releases_at_dropoff(grab):
    leg = delivery_mission(ORIGIN, (0, 0), (200, 0), (200, 200), straight_planner, cruise_alt_m=30, grab=grab)
    cmds = [i.command for i in leg.items]
    grips = [i for i in leg.items if i.command == mavlink.MAV_CMD_DO_GRIPPER]
    assert [g.param2 for g in grips] == [1, 0] and cmds[0] == 22 and cmds[-1] == 21
    assert all(len(p) == 2 for p in leg.paths)  # collinear midpoints thinned
    before_grab = leg.items[cmds.index(211) - 1]
    assert enu_of(before_grab)[:2] == pytest.approx((200, 0), abs=0.02)
    if grab == "hover":
        assert before_grab.command == mavlink.MAV_CMD_NAV_WAYPOINT
        assert before_grab.z == 1.5 and before_grab.param1 == 2.0
    else:
        assert before_grab.command == mavlink.MAV_CMD_NAV_LAND
        assert leg.items[cmds.index(mavlink.MAV_CMD_DO_GRIPPER) + 1].command == mavlink.MAV_CMD_NAV_TAKEOFF
    assert enu_of(leg.items[-1]) == pytest.approx((0, 0, 0), abs=0.02)
    assert all(check_item(i) == 0 for i in leg.items)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-100, 100), st.floats(-100, 100), st.floats(0, 50)), min_size=2, max_size=40),
       st.floats(0.01, 5.0))
def test_thinning_never_leaves_the_corridor(points, tol):
    path = np.array(points)
    thin = thin_path(path, tol)
    assert len(thin) <= len(path)
    assert np.allclose(thin[0], path[0]) and np.allclose(thin[-1], path[-1])
    assert max_deviation(path, thin) <= tol + 1e-9
    assert max_deviation(thin, path) <= tol + 1e-9


def test_thinning_respects_a_segment_check():
    path = np.array([[0, 0, 10], [5, 0.1, 10], [10, 0, 10]])
    assert len(thin_path(path, 1.0)) == 2
    assert len(thin_path(path, 1.0, segment_free=lambda a, b: np.linalg.norm(b - a) < 6)) == 3


def test_fence_from_world_bounds_zones_and_buildings():
    items = fence_from_world(WORLD)
    fence = Fence.from_items(items)
    assert [p.inclusion for p in fence.polygons] == [True, False]
    assert len(fence.polygons[0].vertices) == 4 and len(fence.polygons[1].vertices) == 3
    assert len(fence.circles) == 1 and fence.circles[0].radius_m == 20 and not fence.circles[0].inclusion
    assert all(i.mission_type == 1 and check_item(i) == 0 for i in items) and check_plan(items) == 0
    assert items[0].current == 1 and [i.seq for i in items] == list(range(len(items)))
    with_buildings = Fence.from_items(fence_from_world(WORLD, include_buildings=True, inclusion=False))
    assert [p.inclusion for p in with_buildings.polygons] == [False, False]
    corners = [enu_of(type(items[0])(0, 5, 5001, x=v[0], y=v[1]))[:2] for v in with_buildings.polygons[1].vertices]
    assert sorted(np.round(corners).tolist()) == [[100, 100], [100, 150], [150, 100], [150, 150]]


def test_rally_points_over_stations():
    items = rally_items([(10, 20), (30, 40, 5)], ORIGIN, alt_m=25)
    assert [i.command for i in items] == [5100, 5100] and [i.z for i in items] == [25, 30]
    assert enu_of(items[1])[:2] == pytest.approx((30, 40), abs=0.02)
    assert all(i.mission_type == 2 and check_item(i) == 0 for i in items)
