"""Stations as vertiports: pads, and one vehicle at a time in each approach volume (the station's one, or
each pad's)."""

from __future__ import annotations

import pytest

from fleet.airspace import Airspace, AirspaceError, Vertiport
from tests.fleet.airspace_legs import leg

STATION = (100.0, 50.0, 0.0)
PADS = [(106.0, 50.0), (100.0, 56.0), (94.0, 50.0)]          # 6 m around the station, as the parcel spots


def test_a_vertiport_sequences_three_take_offs_and_their_landings():
    port = Vertiport("s1", STATION, PADS, approach_radius_m=20.0, approach_top_m=15.0)
    flights = {v: leg(PADS[port.assign_pad(v)], (400.0, 50.0), 40.0) for v in ("d1", "d2", "d3")}
    assert sorted(port.assign_pad(v) for v in flights) == [0, 1, 2]      # one pad each, stable
    with pytest.raises(AirspaceError, match="vertiport s1: all 3 pads are taken"):
        port.assign_pad("d4")

    volume = port.approach_at(STATION)
    assert port.approaches == (volume,)                                  # one for the whole station
    occupy = {v: volume.occupancy_s(t) for v, t in flights.items()}
    # climbing 40 m at 3 m/s leaves the 15 m approach volume at the top of the climb, then 2 s to 20 m out
    assert all(10.0 < o < 20.0 for o in occupy.values())
    starts = {v: volume.slot(v, 0.0, occupy[v]) for v in flights}
    order = sorted(starts, key=starts.get)
    assert starts[order[0]] == 0.0
    for first, second in zip(order, order[1:], strict=False):
        assert starts[second] == pytest.approx(starts[first] + occupy[first])
    booked = port.bookings()
    assert all(a.end_s <= b.start_s for a, b in zip(booked, booked[1:], strict=False))   # one at a time

    # landings back at the station, all due at 100 s: sequenced in turn after each other
    back = leg((400.0, 50.0), PADS[0], 40.0)
    land = volume.occupancy_s(back, landing=True)
    assert land > 0
    landings = [volume.slot(v, 100.0 - land, land) for v in ("d1", "d2", "d3")]
    assert landings == pytest.approx([100.0 - land, 100.0, 100.0 + land])
    assert not volume.is_free(100.0, 100.5)
    port.cancel("d2")
    assert volume.is_free(100.0, 100.0 + land - 0.01)


def test_slot_fits_a_short_occupancy_into_a_gap():
    port = Vertiport("s2", STATION, PADS)
    volume = port.approach_at(PADS[1])
    volume.slot("a", 0.0, 10.0)
    volume.slot("b", 30.0, 10.0)
    assert volume.slot("c", 0.0, 15.0) == 10.0         # the gap 10..30 holds 15 s
    assert volume.slot("d", 0.0, 15.0) == 40.0         # no gap left before b ends
    port.expire(26.0)
    assert [b.vehicle for b in port.bookings()] == ["b", "d"]
    port.release_pad("a")


def test_inside_the_approach_volume():
    port = Vertiport("s3", STATION, PADS, approach_radius_m=20.0, approach_top_m=15.0)
    points = [(100.0, 50.0, 0.0), (119.0, 50.0, 14.0), (121.0, 50.0, 1.0), (100.0, 50.0, 16.0)]
    inside = port.approach_at(STATION).contains(points)
    assert inside.tolist() == [True, True, False, False]


def test_reserve_sequences_take_offs_through_the_departure_vertiport():
    port = Vertiport("s1", STATION, PADS, approach_radius_m=20.0, approach_top_m=15.0)
    air = Airspace()
    goals = {"d1": (400.0, 50.0), "d2": (100.0, 400.0), "d3": (-300.0, 50.0)}    # east, north, west
    granted = {}
    for v, goal in goals.items():
        pad = PADS[port.assign_pad(v)]
        granted[v] = air.reserve(v, lambda alt, p=pad, g=goal: leg(p, g, alt), earliest_s=0.0,
                                 cruise_alt_m=40.0, departure=port)
    booked = port.bookings()
    assert [b.vehicle for b in booked] == ["d1", "d2", "d3"]
    assert all(a.end_s <= b.start_s for a, b in zip(booked, booked[1:], strict=False))     # one at a time
    assert granted["d1"].hold_s == 0.0 and granted["d2"].hold_s > 0.0 and granted["d3"].hold_s > 0.0
    assert {r.resolution for r in granted.values()} <= {"none", "hold"}
    assert granted["d2"].start_s == pytest.approx(booked[0].end_s, abs=0.01)    # the first free slot

    # cancelled before take-off: its slot is given back; a delayed one is re-booked at its new time
    air.end(granted["d3"].intent_id, 1.0)
    assert [b.vehicle for b in port.bookings()] == ["d1", "d2"]
    r = air.reissue(granted["d2"].intent_id, granted["d2"].timeline, 100.0)
    assert [(b.vehicle, b.start_s) for b in port.bookings()] == [("d1", 0.0), ("d2", 100.0)]
    assert r.conflicts == ()


def test_reserve_sequences_landings_at_the_arrival_vertiport():
    port = Vertiport("s9", STATION, PADS)
    air = Airspace()
    starts = []
    for i, origin in enumerate([(400.0, 50.0), (100.0, 350.0), (-200.0, 50.0)]):    # 300 m out each
        r = air.reserve(f"d{i}", lambda alt, o=origin, p=PADS[i]: leg(o, p, alt), earliest_s=0.0,
                        cruise_alt_m=40.0, arrival=port)
        starts.append(r.start_s)
    booked = port.bookings()
    assert len(booked) == 3 and all(a.end_s <= b.start_s for a, b in zip(booked, booked[1:], strict=False))
    assert starts[0] == 0.0 and 0.0 < starts[1] < starts[2]          # all due at once: held in turn


def test_a_vertical_take_off_and_landing_take_the_approach_volume_only_below_its_top():
    """A timeline's knots put the whole climb to a 40 m cruise in one piece; with the vertical times of
    the timing model the occupancy is the time below the 15 m top: shorter, and still no shorter than
    a vehicle at full climb (descent, land) speed could do it."""
    from fleet.timing import flight_timeline, vertical_pass_s
    from planner.kinematics import DEFAULT_KINEMATICS as K

    pad = PADS[0]
    path = [(*pad, 0.0), (*pad, 40.0), (400.0, 50.0, 40.0), (400.0, 50.0, 0.0), ]
    out = flight_timeline(path)
    back = flight_timeline(path[::-1])
    by_knots = Vertiport("k", STATION, PADS, approach_top_m=15.0).approach_at(pad)
    timed = Vertiport("t", STATION, PADS, approach_top_m=15.0, vertical_s=vertical_pass_s(15.0)).approach_at(pad)
    up, down = timed.occupancy_s(out), timed.occupancy_s(back, landing=True)
    assert up < by_knots.occupancy_s(out) and down < by_knots.occupancy_s(back, landing=True)
    assert up >= 15.0 / K.up_mps
    assert down >= (15.0 - K.land_alt1_m) / K.down_mps + K.land_alt1_m / K.land_mps
    # the climb's knot is still used where it is the shorter one: a cruise below the top
    low = flight_timeline([(*pad, 0.0), (*pad, 10.0), (400.0, 50.0, 10.0), (400.0, 50.0, 0.0)])
    assert timed.occupancy_s(low) == by_knots.occupancy_s(low)


def test_reserve_ignoring_intents_takes_their_slots_and_names_those_it_meets():
    # what a late leg asks before the later legs give their slots up (fleet.dispatch.late_legs)
    port = Vertiport("s1", STATION, PADS, approach_radius_m=20.0, approach_top_m=15.0)
    air = Airspace()
    east = air.reserve("d1", lambda alt: leg(PADS[0], (400.0, 50.0), alt), earliest_s=10.0, cruise_alt_m=40.0,
                       departure=port)
    north = air.reserve("d2", lambda alt: leg(PADS[1], (100.0, 400.0), alt), earliest_s=0.0, cruise_alt_m=40.0,
                        departure=port, layers_m=(40.0,))
    assert north.hold_s > 20.0          # behind d1's take-off through the approach volume
    # d3 from the third pad, westbound, from 25 s: d2 has the approach volume then (behind d1's 10 s to
    # 23.3 s), and d3 would be held behind it; ignoring d2 it leaves at once, after d1
    held = air.reserve("d3", lambda alt: leg(PADS[2], (-300.0, 50.0), alt), earliest_s=25.0, cruise_alt_m=40.0,
                       departure=port, layers_m=(40.0,))
    assert held.hold_s > 10.0
    air.end(held.intent_id, 0.0)
    west = air.reserve("d3", lambda alt: leg(PADS[2], (-300.0, 50.0), alt), earliest_s=25.0, cruise_alt_m=40.0,
                       departure=port, layers_m=(40.0,), ignore=[north.intent_id])
    booked = {b.vehicle: b for b in port.bookings()}
    assert west.start_s == pytest.approx(25.0) and booked["d3"].start_s >= booked["d1"].end_s
    assert air.in_the_way(west.intent_id, [north.intent_id, east.intent_id]) == [north.intent_id]
    assert air.in_the_way(east.intent_id, [west.intent_id]) == []


APART = [(112.0, 50.0), (100.0, 62.0), (88.0, 50.0)]       # 17-24 m apart: more than the minima


def test_pads_with_their_own_approach_volumes_take_off_at_once():
    """Issue 23 item 2: a station whose pads each have an approach volume lets take-offs from different
    pads proceed in parallel; what keeps them apart is the airspace's separation, as anywhere."""
    port = Vertiport("s1", STATION, APART, approach_top_m=15.0, pad_radius_m=6.0)
    assert [a.name for a in port.approaches] == ["s1 pad 0", "s1 pad 1", "s1 pad 2"]
    assert port.approach_at((111.0, 51.0)) is port.approaches[0]
    air = Airspace()
    goals = {"d1": (400.0, 50.0), "d2": (100.0, 400.0), "d3": (-300.0, 50.0)}    # east, north, west
    granted = {}
    for (v, goal), pad in zip(goals.items(), APART, strict=True):
        granted[v] = air.reserve(v, lambda alt, p=pad, g=goal: leg(p, g, alt), earliest_s=0.0,
                                 cruise_alt_m=40.0, layers_m=(40.0,), departure=port)
    assert {v: r.start_s for v, r in granted.items()} == {"d1": 0.0, "d2": 0.0, "d3": 0.0}
    assert [[b.vehicle for b in a.bookings()] for a in port.approaches] == [["d1"], ["d2"], ["d3"]]

    # the same three from one station-wide volume: one at a time
    shared = Vertiport("s2", STATION, APART, approach_top_m=15.0)
    air = Airspace()
    starts = [air.reserve(v, lambda alt, p=pad, g=goal: leg(p, g, alt), earliest_s=0.0, cruise_alt_m=40.0,
                          layers_m=(40.0,), departure=shared).start_s
              for (v, goal), pad in zip(goals.items(), APART, strict=True)]
    assert starts[0] == 0.0 and 0.0 < starts[1] < starts[2]


def test_pads_closer_than_the_minimum_are_kept_apart_by_the_intents():
    # PADS are 8.5-12 m apart: each its own 4 m volume, but d1 east from pad 0 and d2 north from pad 1
    # climb 8.5 m apart, inside the 10 m horizontal minimum: d2 waits for d1 to leave
    port = Vertiport("s1", STATION, PADS, approach_top_m=15.0, pad_radius_m=4.0)
    air = Airspace()
    east = air.reserve("d1", lambda alt: leg(PADS[0], (400.0, 50.0), alt), earliest_s=0.0, cruise_alt_m=40.0,
                       layers_m=(40.0,), departure=port)
    north = air.reserve("d2", lambda alt: leg(PADS[1], (100.0, 400.0), alt), earliest_s=0.0, cruise_alt_m=40.0,
                        layers_m=(40.0,), departure=port)
    assert east.start_s == 0.0 and north.start_s > 0.0
    assert [b.vehicle for b in port.approaches[1].bookings()] == ["d2"]     # its own pad's volume


def test_pad_volumes_that_would_overlap_are_refused_naming_the_pads():
    with pytest.raises(AirspaceError, match=r"vertiport s4: pads 0 and 1 are 8\.5 m apart, less than the 12 m"):
        Vertiport("s4", STATION, PADS, pad_radius_m=6.0)
