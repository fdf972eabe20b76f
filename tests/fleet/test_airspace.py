"""fleet.airspace: conflicts, their resolution (altitude, hold, re-plan), passing, ending and reissuing."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from fleet.airspace import (
    Airspace,
    AirspaceError,
    IntentState,
    SeparationMinima,
    VolumeTable,
    corridor,
    first_free_shift,
    layers_for_heading,
)
from tests.fleet.airspace_legs import leg, level, polyline

EAST = ((-200.0, 0.0), (200.0, 0.0))
NORTH = ((0.0, -200.0), (0.0, 200.0))


def east(alt):
    return level(*EAST, alt)


def north(alt):
    return level(*NORTH, alt)


@pytest.fixture
def air():
    a = Airspace(SeparationMinima(10.0, 5.0))
    a.reserve("a", east, earliest_s=0.0, cruise_alt_m=40.0)
    return a


def test_crossing_intents_conflict(air):
    found = air.conflicts(north(40.0), 0.0)
    assert [c.intent_id for c in found] == ["a-1"]
    assert found[0].vehicle == "a"
    # both pass (0, 0) at 20 s: the overlap of the time windows holds that moment
    assert found[0].time_start_s < 20.0 < found[0].time_end_s
    assert air.conflicts(north(40.0), 0.0, exclude_vehicle="a") == []


def test_resolved_by_altitude_layer_of_its_heading(air):
    r = air.reserve("b", north, earliest_s=0.0, cruise_alt_m=40.0)
    assert r.resolution == "altitude"
    assert r.start_s == 0.0 and r.hold_s == 0.0
    assert r.cruise_alt_m in layers_for_heading((30, 35, 40, 45, 50, 55, 60, 65), 0.0)
    assert abs(r.cruise_alt_m - 40.0) == 10.0        # the nearest northbound layer
    assert air.conflicts(r.timeline, r.start_s, exclude_vehicle="b") == []


def test_resolved_by_the_first_free_ground_hold(air):
    r = air.reserve("b", north, earliest_s=0.0, cruise_alt_m=40.0, layers_m=(40.0,))
    assert r.resolution == "hold" and r.cruise_alt_m == 40.0
    assert 0.0 < r.hold_s < 60.0
    assert air.conflicts(r.timeline, r.start_s, exclude_vehicle="b") == []
    # the first free slot: 0.1 s earlier still conflicts
    assert air.conflicts(north(40.0), r.start_s - 0.1, exclude_vehicle="b") != []


def test_hold_longer_than_allowed_and_no_replan_is_refused(air):
    with pytest.raises(AirspaceError, match="vehicle b: no altitude layer, hold within 5 s"):
        air.reserve("b", north, earliest_s=0.0, cruise_alt_m=40.0, layers_m=(40.0,), max_hold_s=5.0)


def test_resolved_by_replan_around_the_others_volumes(air):
    given = []

    def replan(volumes):
        given.extend(volumes)
        obstacles = shapely.union_all([shapely.Polygon(v.outline_enu()) for v in volumes])
        for x in range(50, 401, 50):       # the first detour east that keeps clear of every obstacle
            path = [(0, -200), (x, -200), (x, 200), (0, 200)]
            if not shapely.LineString(path).buffer(5.0).intersects(obstacles):
                return polyline([(px, py, 40.0) for px, py in path])
        return None

    r = air.reserve("b", north, earliest_s=0.0, cruise_alt_m=40.0, layers_m=(40.0,), max_hold_s=0.0,
                    replan=replan)
    assert r.resolution == "replan" and r.hold_s == 0.0
    assert given and all(v.time_start_s < v.time_end_s for v in given)
    assert np.max(r.timeline.points[:, 0]) > 200.0      # around the end of a's corridor
    assert air.conflicts(r.timeline, r.start_s, exclude_vehicle="b") == []


@pytest.mark.parametrize("offset, conflict", [((0.0, 10.0, 0.0), False), ((0.0, 9.9, 0.0), True),
                                              ((0.0, 0.0, 5.0), False), ((0.0, 0.0, 4.9), True),
                                              ((0.0, 9.9, 5.0), False)])
def test_parallel_intents_at_separation_do_not_conflict(air, offset, conflict):
    dx, dy, dz = offset
    other = level((-200.0 + dx, dy), (200.0 + dx, dy), 40.0 + dz)
    assert bool(air.conflicts(other, 0.0)) is conflict


def test_same_path_later_is_free_and_own_intents_never_block(air):
    later = air.reserve("b", east, earliest_s=0.0, cruise_alt_m=40.0, layers_m=(40.0,))
    assert later.resolution == "hold"                      # in trail: waits until a is clear of it
    again = air.reserve("a", east, earliest_s=0.0, cruise_alt_m=40.0)
    assert again.resolution == "none"                      # a's own first intent does not block a


def test_passed_volumes_end_and_ended_intents_reserve_nothing(air):
    hover_at_start = level((-200.0, 0.0), (-200.0, 0.5), 40.0, speed_mps=0.05)   # 10 s at a's start point
    assert air.conflicts(hover_at_start, 0.0) != []
    air.activate("a-1", 0.0)
    before = air.intent("a-1")
    air.progress("a-1", 20.0)
    after = air.intent("a-1")
    assert after.state is IntentState.ACTIVATED and after.version == before.version + 1
    assert 0 < after.passed < len(after.volumes)
    assert all(v.nominal_end_s <= 20.0 for v in after.volumes[:after.passed])
    assert air.conflicts(hover_at_start, 0.0) == []       # a has left that place
    assert air.conflicts(north(40.0), 0.0) != []          # ... but not yet the crossing
    air.end("a-1", 45.0)
    assert air.intent("a-1").state is IntentState.ENDED and air.intent("a-1").remaining == ()
    assert air.conflicts(north(40.0), 0.0) == []
    with pytest.raises(AirspaceError, match="intent a-1: cannot activate an intent that is Ended"):
        air.activate("a-1", 50.0)


def test_progress_by_the_mission_item_reached(air):
    air.activate("a-1", 0.0)
    air.progress("a-1", 30.0, flown_s=5.0)                 # 25 s late: only what it really passed ends
    assert all(v.nominal_end_s <= 5.0 for v in air.intent("a-1").volumes[:air.intent("a-1").passed])
    assert air.conflicts(north(40.0), 0.0) != []


def test_reissue_after_a_delay(air):
    held = air.reserve("b", north, earliest_s=0.0, cruise_alt_m=40.0, layers_m=(40.0,))
    assert held.resolution == "hold"
    air.activate("a-1", 0.0)
    old = air.intent("a-1")
    r = air.reissue("a-1", east(40.0), held.start_s)       # a took off late, right into b's slot
    new = air.intent("a-1")
    assert r.intent_id == "a-1" and r.resolution == "reissue" and r.start_s == held.start_s
    assert new.state is IntentState.ACTIVATED and new.version == old.version + 1 and new.passed == 0
    assert new.volumes[0].time_start_s == pytest.approx(old.volumes[0].time_start_s + held.start_s)
    assert [c.intent_id for c in r.conflicts] == [held.intent_id]
    assert air.conflicts(north(40.0), 0.0, exclude_vehicle="b") == []   # a's old slot is free again
    with pytest.raises(AirspaceError, match="unknown intent 'zz'"):
        air.reissue("zz", east(40.0), 0.0)


def test_uncertainty_grows_along_the_leg():
    volumes = corridor(leg((0.0, 0.0), (600.0, 0.0), 40.0), 100.0)
    widths = [(v.time_end_s - v.time_start_s) - (v.nominal_end_s - (v.time_start_s)) for v in volumes]
    margins = [v.time_end_s - v.nominal_end_s for v in volumes]
    assert margins == sorted(margins) and margins[-1] > margins[0]
    assert all(w > 0 for w in widths)
    assert volumes[0].time_start_s < 100.0 and all(v.alt_lower_m < v.alt_upper_m for v in volumes)
    # long cruise pieces are cut, so that each volume covers at most 5 s of nominal flight
    cruise = [v for v in volumes if v.a[2] == v.b[2] == 40.0]
    assert len(cruise) == 12


def test_first_free_shift_matches_a_scan():
    rng = np.random.default_rng(5)

    for _ in range(20):
        n = 6
        q = VolumeTable(np.zeros((n, 4)), np.zeros((n, 2)), np.sort(rng.uniform(0, 30, (n, 2)), axis=1))
        s = VolumeTable(np.zeros((n, 4)), np.zeros((n, 2)), np.sort(rng.uniform(0, 60, (n, 2)), axis=1))
        qi, si = np.repeat(np.arange(n), n), np.tile(np.arange(n), n)
        d = first_free_shift(q, s, qi, si)

        lo, hi = s.t[si, 0] - q.t[qi, 1], s.t[si, 1] - q.t[qi, 0]    # pair overlaps for shifts in (lo, hi)
        assert not np.any((lo < d) & (d < hi))
        scan = np.arange(0.0, d - 0.01, 0.01)
        assert np.all(np.any((lo[None, :] < scan[:, None]) & (scan[:, None] < hi[None, :]), axis=1))


def test_a_hover_holds_its_place_in_time():
    # FlightTimeline's shape: the hover at point 1 (20 s, a grab) is in the next point's time, not in the
    # points; the vehicle is at (0, 0) from 20 s to 40 s, not half-way to the next point
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Held:
        points: np.ndarray
        times_s: np.ndarray
        holds: tuple = ((1, 20.0),)

    hover = Held(np.array([[-200.0, 0, 40], [0.0, 0, 40], [200.0, 0, 40]]), np.array([0.0, 20.0, 60.0]))
    air = Airspace()
    air.reserve("a", lambda alt: hover, earliest_s=0.0, cruise_alt_m=40.0)
    # a northbound flight reaching (0, 0) at 35 s meets the hovering vehicle
    assert air.conflicts(north(40.0), 15.0) != []
    volumes = air.intent("a-1").volumes
    at_hover = [v for v in volumes if v.a[:2] == v.b[:2] == (0.0, 0.0)]
    assert at_hover and min(v.time_start_s for v in at_hover) < 20.0 and max(v.nominal_end_s for v in at_hover) == 40.0


def test_replan_with_the_planner_around_the_other_intents_as_no_fly_prisms(air):
    from fleet.airspace import as_no_fly
    from planner import plan
    from planner.geo import Origin
    from planner.world import Bounds, World

    world = World(Origin(60.17, 24.94, 0.0), Bounds(-300.0, -250.0, 0.0, 300.0, 250.0, 120.0))

    def replan(volumes):
        blocked = as_no_fly(world, volumes, air.minima)
        assert len(blocked.no_fly) == len(volumes)
        result = plan(blocked, (0.0, -200.0, 40.0), (0.0, 200.0, 40.0), algorithm="layered")
        return polyline(result.path)

    r = air.reserve("b", north, earliest_s=0.0, cruise_alt_m=40.0, layers_m=(40.0,), max_hold_s=0.0,
                    replan=replan)
    assert r.resolution == "replan" and r.start_s == 0.0
    assert air.conflicts(r.timeline, r.start_s, exclude_vehicle="b") == []


def test_the_layer_that_lands_first_wins_not_the_first_free_one():
    """A higher layer free at once costs its extra climb and descent; a short hold at the asked
    altitude lands earlier, so the hold is taken (the old rule took the first free layer)."""
    air = Airspace(SeparationMinima(10.0, 5.0), n_directions=1)
    air.reserve("a", east, earliest_s=0.0, cruise_alt_m=40.0)

    def north_leg(alt):
        return leg((0.0, -50.0), (0.0, 50.0), alt)

    assert air.conflicts(north_leg(40.0), 0.0) != []
    assert air.conflicts(north_leg(100.0), 0.0) == []          # free at once, 40 s more flight
    r = air.reserve("b", north_leg, earliest_s=0.0, cruise_alt_m=40.0, layers_m=(40.0, 100.0))
    assert (r.resolution, r.cruise_alt_m) == ("hold", 40.0)
    flight = lambda tl: float(tl.times_s[-1])  # noqa: E731
    assert r.hold_s + flight(north_leg(40.0)) < flight(north_leg(100.0))
    assert air.conflicts(r.timeline, r.start_s, exclude_vehicle="b") == []
