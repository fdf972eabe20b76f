"""Fences on the whole track, crashes into buildings, the low-battery failsafe, recharging, and the
battery drained by the planner's EnergyCost so that planned and flown energy agree."""

from __future__ import annotations

import numpy as np
import pytest
from sim_harness import mission, run_until, start_mission

from missions.items import MissionItem
from planner.cost import EnergyCost
from planner.geo import Origin, enu_to_geodetic
from planner.world import World
from sim.wire import modes


def _fence_square(home, x0, x1, y0, y1, command=5002):
    o = Origin(*home)
    items = []
    for k, (e, n) in enumerate([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]):
        lat, lon, _ = enu_to_geodetic(e, n, 0.0, o)
        items.append(MissionItem.at(k, command, float(lat), float(lon), 0.0, frame=5, params=(4, 0, 0, 0),
                                    mission_type=1))
    return items


@pytest.mark.parametrize("action, mode", [(2, modes.AUTO_LOITER), (3, modes.AUTO_RTL)])
def test_exclusion_zone_between_waypoints_is_a_breach(swarms, action, mode):
    s = swarms(1, params={"GF_ACTION": action})
    v = s.vehicle(0)
    v.inbox.load_plan(_fence_square(s.config.home, 40, 60, -10, 10), mission_type=1)
    v.inbox.load_plan(mission(s.config.home, [(16, 0, 0, 10, ()), (16, 100, 0, 10, ())]))  # both waypoints outside
    start_mission(s)
    assert run_until(s, lambda: v.mode == mode, 60)
    x_at_breach = v.kin.pos[0, 0]
    assert 39.0 <= x_at_breach <= 42.0
    assert any("geofence breached: entered an exclusion zone" in e for e in s.event_log())
    run_until(s, lambda: False, 15)
    assert v.kin.pos[0, 0] < 60.0  # never flew through


def test_leaving_the_inclusion_circle_is_a_breach(swarms):
    s = swarms(1)
    v = s.vehicle(0)
    lat, lon, _ = s.config.home
    v.inbox.load_plan([MissionItem.at(0, 5003, lat, lon, 0.0, frame=5, params=(30, 0, 0, 0), mission_type=1)], 1)
    v.inbox.load_plan(mission(s.config.home, [(16, 0, 0, 10, ()), (16, 0, 80, 10, ())]))
    start_mission(s)
    assert run_until(s, lambda: v.mode == modes.AUTO_LOITER, 60)
    assert 29.0 <= v.kin.pos[0, 1] <= 32.0
    assert any("left the inclusion zone" in e for e in s.event_log())


def test_crash_into_a_building_of_the_world(swarms):
    lat, lon, alt = 47.397742, 8.545594, 488.0
    world = World.from_dict({"version": 1, "origin": {"lat": lat, "lon": lon, "alt": alt},
                             "bounds": [-50, -50, 0, 200, 200, 100],
                             "obstacles": [{"box": [40, -10, 0, 50, 10, 30], "id": "tower"}]})
    s = swarms(1, world=world, home=(lat, lon, alt))
    v = s.vehicle(0)
    v.inbox.load_plan(mission(s.config.home, [(16, 0, 0, 10, ()), (16, 100, 0, 10, ())]))
    start_mission(s)
    assert run_until(s, lambda: v.crashed, 60)
    x = float(v.kin.pos[0, 0])
    assert 40.0 <= x <= 40.5
    run_until(s, lambda: False, 3)
    assert float(v.kin.pos[0, 0]) == x  # a crashed vehicle stops
    assert any("crashed: hit building" in e and "tower" in e for e in s.event_log())


def test_low_battery_returns_home_then_recharges_on_a_station(swarms):
    s = swarms(1, stations=[(47.397742, 8.545594, 5.0)],
               params={"BAT1_CAPACITY": 300.0, "BAT_CRIT_THR": 0.6, "BAT_LOW_THR": 0.7, "BAT_EMERGEN_THR": 0.05,
                       "RTL_RETURN_ALT": 20.0})
    assert s.config.home[:2] == (47.397742, 8.545594)  # the station is at home
    v = s.vehicle(0)
    v.inbox.load_plan(mission(s.config.home, [(16, 0, 0, 20, ()), (16, 2000, 0, 20, ())]))
    start_mission(s)
    assert run_until(s, lambda: v.mode == modes.AUTO_RTL, 300)
    assert any("battery critical" in e for e in s.event_log())
    assert run_until(s, lambda: not v.armed, 300)
    assert not v.crashed and np.hypot(*v.kin.pos[0, :2]) < 3.0
    low = float(s.batteries.fraction[0])
    assert 0.05 < low < 0.6
    run_until(s, lambda: False, 20)
    assert float(s.batteries.fraction[0]) > low + 0.2
    assert s.energy(0)["charged_j"] > 0


def test_flown_energy_matches_the_planner_cost(swarms):
    s = swarms(1)
    v = s.vehicle(0)
    path = np.array([[0, 0, 0], [0, 0, 20], [200, 0, 20], [200, 150, 20], [200, 150, 0]], dtype=float)
    v.inbox.load_plan(mission(s.config.home, [(22, 0, 0, 20, ()), (16, 200, 0, 20, ()), (16, 200, 150, 20, ()),
                                        (21, 200, 150, 0, ())]))
    start_mission(s)
    t0 = s.t
    assert run_until(s, lambda: v.nav.state == 5 and not v.airborne, 400)
    e = s.energy(0)
    cost = EnergyCost()
    planned = cost.path_cost(path)
    j_per_m = v.params["SIM_J_PER_M"]
    flown_move = e["move_j"] + e["turn_j"]
    assert abs(flown_move - planned.cost * j_per_m) / (planned.cost * j_per_m) < 0.05
    assert abs(e["air_distance_m"] - planned.length) / planned.length < 0.03
    assert abs(e["hover_j"] - v.params["SIM_HOVER_W"] * (s.t - t0)) < v.params["SIM_HOVER_W"] * 3.0
    assert e["turn_j"] > 0


def test_rtl_goes_to_the_nearest_rally_point(swarms):
    s = swarms(1, params={"RTL_RETURN_ALT": 15.0})
    v = s.vehicle(0)
    o = Origin(*s.config.home)
    lat, lon, _ = enu_to_geodetic(120.0, 0.0, 0.0, o)
    far_lat, far_lon, _ = enu_to_geodetic(-300.0, 0.0, 0.0, o)
    v.inbox.load_plan([MissionItem.at(0, 5100, float(lat), float(lon), 15.0, mission_type=2),
                 MissionItem.at(1, 5100, float(far_lat), float(far_lon), 15.0, mission_type=2)], 2)
    v.inbox.load_plan(mission(s.config.home, [(16, 0, 0, 15, ()), (16, 100, 0, 15, ())]))
    start_mission(s)
    assert run_until(s, lambda: v.nav.state == 5, 120)
    v.set_mode(modes.AUTO_RTL)
    assert run_until(s, lambda: not v.armed, 120)
    assert abs(v.kin.pos[0, 0] - 120.0) < 2.5 and abs(v.kin.pos[0, 1]) < 2.5


@pytest.mark.parametrize("zone", ["exclusion circle", "inclusion polygon"])
def test_the_other_zone_kinds_are_enforced_too(swarms, zone):
    s = swarms(1)
    v = s.vehicle(0)
    if zone == "exclusion circle":
        lat, lon, _ = enu_to_geodetic(50.0, 0.0, 0.0, Origin(*s.config.home))
        fence = [MissionItem.at(0, 5004, float(lat), float(lon), 0.0, frame=5, params=(10, 0, 0, 0), mission_type=1)]
        expect_x, text = 40.0, "entered an exclusion zone"
    else:
        fence = _fence_square(s.config.home, -30, 30, -30, 30, command=5001)
        expect_x, text = 30.0, "left the inclusion zone"
    v.inbox.load_plan(fence, mission_type=1)
    v.inbox.load_plan(mission(s.config.home, [(16, 0, 0, 10, ()), (16, 100, 0, 10, ())]))
    start_mission(s)
    assert run_until(s, lambda: v.mode == modes.AUTO_LOITER, 60)
    assert expect_x - 1.0 <= v.kin.pos[0, 0] <= expect_x + 2.0
    assert any(text in e for e in s.event_log())
