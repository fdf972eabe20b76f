import math
import warnings

from feasibility import violations
from fleet_budgets import SMALL_GA

from fleet import EuclideanLegs, FleetWarning, LegSource, PlannedLegs, solve, world_instance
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
    legs = PlannedLegs(_world(), 5.0, altitude_m=10.0)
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
