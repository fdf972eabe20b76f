import math
import warnings

import numpy as np
import pytest
from feasibility import violations
from fleet_budgets import SMALL_GA

from fleet import EuclideanLegs, FleetWarning, LegSource, PathLegs, solve, world_instance
from planner.geo import Origin
from planner.world import Bounds, Prism, World


def _world():
    return World(Origin(47.0, 8.0, 400.0), Bounds(0, 0, 0, 120, 120, 60),
                 obstacles=(Prism.box(50, 70, 0, 62, 82, 25, id="b1"), Prism.box(20, 20, 0, 35, 40, 40, id="b2")))


def test_euclidean_legs_are_cached_and_symmetric():
    legs = EuclideanLegs(2.0)
    assert isinstance(legs, LegSource)
    a, b = (0.0, 0.0, 0.0), (30.0, 40.0, 0.0)
    assert legs.leg(a, b).time_s == 25.0 == legs.leg(b, a).energy_s
    legs.leg(a, b)
    assert legs.computed == 2


def test_planned_leg_goes_around_a_building_and_costs_at_least_its_time():
    legs = PathLegs(_world(), 5.0, altitude_m=10.0)
    a, b = (40.0, 76.0, 0.0), (72.0, 76.0, 0.0)  # straight line through b1
    leg = legs.leg(a, b)
    assert leg.time_s > math.dist(a, b) / 5.0 + 1e-6
    assert leg.energy_s >= leg.time_s - 1e-9
    assert legs.leg(a, b) is leg and legs.computed == 1


def test_world_instance_with_planned_legs_is_feasible():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FleetWarning)
        inst = world_instance(_world(), None, 15.0, 10, 1, seed=0, speed_mps=5.0, planned=True, altitude_m=10.0)
    s = solve(inst, "ga", seed=0, **SMALL_GA)
    d = s.to_dict()
    assert violations(d, straight=False) == []
    home = {dr["id"]: (d["stations"][dr["station"]]["x"], d["stations"][dr["station"]]["y"]) for dr in d["drones"]}
    straight = sum(math.dist(home[o["drone"]], o["pickup"]) + math.dist(o["pickup"], o["dropoff"])
                   + math.dist(o["dropoff"], home[o["drone"]]) for o in d["operations"]) / 5.0
    flown = sum(o["end"] - o["start"] for o in d["operations"])
    assert flown > straight + 1e-3  # some legs go around buildings


# ---- timed legs (fleet.timing) -----------------------------------------------------------------------
def _timed_world_instance(planned: bool):
    from planner.kinematics import DEFAULT_KINEMATICS

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FleetWarning)
        return world_instance(_world(), None, 15.0, 6, 1, seed=0, speed_mps=5.0, capacity_s=2000.0,
                              planned=planned, kinematics=DEFAULT_KINEMATICS, cruise_alt_m=45.0)


def test_timed_trip_is_the_delivery_timeline_of_the_same_paths():
    from fleet.timing import delivery_timeline, flight_energy_j
    from planner.kinematics import DEFAULT_KINEMATICS

    k = DEFAULT_KINEMATICS
    legs = PathLegs(_world(), 5.0, kinematics=k, cruise_alt_m=45.0)
    home, pickup, dropoff = (10.0, 10.0, 0.0), (40.0, 76.0, 0.0), (100.0, 76.0, 0.0)
    trip = legs.trip(home, pickup, dropoff)
    up = np.array([0, 0, 45.0])
    parts = [legs.air_path(tuple(np.add(a, up)), tuple(np.add(b, up)))
             for a, b in ((home, pickup), (pickup, dropoff), (dropoff, home))]
    tl, (_grab, release) = delivery_timeline(home, pickup, dropoff, parts, k.at_speed(5.0), cost=legs.cost)
    assert trip.time_s == pytest.approx(tl.duration_s, rel=0.005)
    assert trip.drop_s == pytest.approx(tl.time_at(release), rel=0.005)
    joules = flight_energy_j(tl, k.at_speed(5.0))
    assert trip.energy_s == pytest.approx(joules / (k.j_per_m * 5.0 + k.hover_w), rel=0.01)
    # take-off, four low hovers and a landing: far more than the path at cruise speed
    assert trip.time_s > sum(legs.cost.path_cost(p).length for p in parts) / 5.0 + 60.0


def test_untimed_trip_is_the_sum_of_the_thesis_legs():
    legs = EuclideanLegs(2.0)
    a, b, c = (0.0, 0.0, 0.0), (30.0, 40.0, 0.0), (30.0, 0.0, 0.0)
    trip = legs.trip(a, b, c)
    assert (trip.time_s, trip.drop_s) == (25.0 + 20.0 + 15.0, 45.0) and trip.energy_s == trip.time_s


def test_timed_legs_survive_the_instance_file(tmp_path):
    from fleet import Instance

    inst = _timed_world_instance(planned=False)
    inst.save(tmp_path / "i.json")
    again = Instance.load(tmp_path / "i.json")
    assert again.legs.kinematics == inst.legs.kinematics and again.legs.cruise_alt_m == 45.0
    a, b, c = (s.position for s in inst.model.stations[:3])
    assert again.legs.trip(a, b, c) == inst.legs.trip(a, b, c)


def test_a_schedule_retimed_with_planned_timed_legs_is_feasible_and_as_long_as_the_flight():
    from fleet import retime_schedule
    from planner.kinematics import DEFAULT_KINEMATICS

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FleetWarning)
        straight = world_instance(_world(), None, 15.0, 6, 1, seed=0, speed_mps=5.0, capacity_s=2000.0)
    s = solve(straight, "ga", seed=0, **SMALL_GA)
    timed = PathLegs(_world(), 5.0, kinematics=DEFAULT_KINEMATICS, cruise_alt_m=45.0)
    r = retime_schedule(s, timed)
    d = r.to_dict()
    assert violations(d, straight=False) == []
    assert [o.station for o in r.operations] == [o.station for o in s.operations]
    for o in r.operations:
        op = r.table.operations[o.op]
        home = r.table.model.stations[o.station].position
        assert o.end_s - o.start_s == pytest.approx(timed.trip(home, op.pickup, op.dropoff).time_s)
    assert r.makespan > s.makespan + 60.0
