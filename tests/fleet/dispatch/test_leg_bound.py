"""``leg_lower_bound_s``: no leg the timing model times beats it, at any layer (the airspace skips the
layers whose bound lands after the best found, so a bound above a leg's duration would change choices),
and a layer skipped by it is one that could not have won."""

from __future__ import annotations

import itertools

from core_harness import WORLD

from fleet.airspace import Airspace
from fleet.dispatch.operation import build_leg, leg_lower_bound_s
from missions.builder import GRIPPER_GRAB, GRIPPER_RELEASE
from planner import World
from planner.cost import EnergyCost

SPOTS = [(40.0, 40.0, 0.0), (360.0, 120.0, 0.0), (200.0, 20.0, 0.0), (120.0, 140.0, 0.0)]  # around the tower


def _legs():
    world = World.from_dict(WORLD)
    for home, a, b in itertools.permutations(SPOTS, 3):
        stops = [(a, GRIPPER_GRAB), (b, GRIPPER_RELEASE)]
        for alt in (30.0, 42.0, 60.0, 72.0):
            leg = build_leg(world, home, home, stops, airborne=False, cruise_alt_m=alt, speed_mps=10.0,
                            clearance_m=3.0, cost=EnergyCost())
            yield home, stops, alt, leg


def test_no_leg_beats_its_lower_bound():
    n = 0
    for home, stops, alt, leg in _legs():
        bound = leg_lower_bound_s(home, stops, alt)
        assert 0.0 < bound <= leg.duration_s, (home, stops, alt, bound, leg.duration_s)
        n += 1
    assert n == 24 * 4


def test_the_bound_prunes_layers_without_changing_the_choice():
    home, a, b = SPOTS[0], SPOTS[1], SPOTS[2]
    stops = [(a, GRIPPER_GRAB), (b, GRIPPER_RELEASE)]
    world = World.from_dict(WORLD)
    built: list[float] = []

    def candidates(alt):
        built.append(alt)
        return build_leg(world, home, home, stops, airborne=False, cruise_alt_m=alt, speed_mps=10.0,
                         clearance_m=3.0, cost=EnergyCost()).timeline

    got = {}
    for bounded in (False, True):
        air = Airspace()
        air.reserve("x", candidates, earliest_s=0.0, cruise_alt_m=40.0)  # another flight in the way
        built.clear()
        r = air.reserve("y", candidates, earliest_s=0.0, cruise_alt_m=40.0,
                        lower_bound_s=(lambda alt: leg_lower_bound_s(home, stops, alt)) if bounded else None)
        got[bounded] = (r.cruise_alt_m, r.start_s, len(built))
    assert got[True][:2] == got[False][:2]           # the same layer and take-off
    assert got[True][2] < got[False][2]              # fewer legs built
