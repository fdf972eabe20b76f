"""The last checks before a mission is flown (``planner.free_space``): a whole track against the world
grown by the drone's radius, and the nearest ground point a parcel can be dropped at."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Point

from fleet.dispatch.operation import build_leg
from missions.builder import GRIPPER_RELEASE
from planner import PlanningError, World
from planner.cost import EnergyCost
from planner.free_space import ground_defect, nearest_free_ground, track_defect

WORLD = World.from_dict({
    "version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 5.0}, "bounds": [0, 0, 0, 400, 160, 120],
    "obstacles": [{"box": [150, 60, 0, 180, 100, 50], "id": "tower"},
                  {"polygon": [[90, 110], [120, 110], [105, 140]], "zmin": 0, "zmax": 30, "id": "church"}],
    "no_fly": [{"polygon": [[300, 20], [340, 20], [340, 60], [300, 60]], "zmin": 0, "zmax": 120, "id": "stadium"}]})


def test_a_descent_into_a_building_is_named_and_one_beside_it_is_free():
    down = np.array([[105.0, 120.0, 40.0], [105.0, 120.0, 1.5]])
    defect = track_defect(WORLD, down)
    assert defect is not None and defect.startswith("segment 0") and "church" in defect
    beside = down + [0.0, -10.6, 0.0]  # 0.6 m south of the church's base: more than the 0.5 m radius
    assert track_defect(WORLD, beside) is None
    assert "church" in track_defect(WORLD, down + [0.0, -10.3, 0.0])  # 0.3 m: within the drone's radius
    assert "stadium" in track_defect(WORLD, np.array([[320.0, 10.0, 40.0], [320.0, 30.0, 40.0]]))
    assert "outside the world bounds" in track_defect(WORLD, np.array([[10.0, 10.0, 40.0], [-5.0, 10.0, 40.0]]))


def test_a_covered_drop_point_names_the_prism_and_the_nearest_free_one():
    defect = ground_defect(WORLD, (105.0, 120.0), margin_m=2.5)
    assert "inside obstacles[1] (id 'church')" in defect.reason
    x, y = defect.nearest
    church = WORLD.obstacles[1].shape
    assert church.distance(Point(x, y)) >= 2.5 and ground_defect(WORLD, (x, y), 2.5) is None
    assert church.distance(Point(x, y)) < 4.0  # the nearest, not any free point
    near = ground_defect(WORLD, (105.0, 108.5), margin_m=2.5)  # 1.5 m south of the church: too close
    assert "within 2.5 m of obstacles[1]" in near.reason
    assert "no_fly[0] (id 'stadium')" in ground_defect(WORLD, (320.0, 40.0), 2.5).reason
    assert ground_defect(WORLD, (60.0, 80.0), 2.5) is None
    assert nearest_free_ground(WORLD, (60.0, 80.0), 2.5) == (60.0, 80.0)
    assert ground_defect(WORLD, (-5.0, 80.0), 2.5).nearest is None  # outside the bounds: nothing to offer


def test_build_leg_refuses_a_leg_whose_drop_is_inside_a_building():
    """The planner plans to the point above the stop (above the church: free) and the builder adds the
    descent: only the whole-track check sees the descent into the church."""
    kwargs = dict(airborne=False, cruise_alt_m=40.0, speed_mps=10.0, clearance_m=2.0, cost=EnergyCost())
    home = (60.0, 80.0, 0.0)
    with pytest.raises(PlanningError, match="its track is not free: segment .*church"):
        build_leg(WORLD, home, home, [((105.0, 120.0, 0.0), GRIPPER_RELEASE)], **kwargs)
    leg = build_leg(WORLD, home, home, [((105.0, 105.0, 0.0), GRIPPER_RELEASE)], **kwargs)
    assert leg.release_seq > 0
