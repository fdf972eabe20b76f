"""The dispatcher's vertiports: each home pad its own approach volume, sized by the station's pads."""

from __future__ import annotations

import pytest

from fleet.dispatch.flight_slots import FlightSlots
from planner import Bounds, Origin, World

WORLD = World(Origin(60.17, 24.94, 0.0), Bounds(-300.0, -250.0, 0.0, 300.0, 250.0, 120.0))


def _slots(pads: dict) -> FlightSlots:
    return FlightSlots(WORLD, [("s1", (0.0, 0.0, 0.0)), ("s2", (100.0, 0.0, 0.0))], pads=pads, horizontal_m=10.0,
                       vertical_m=5.0, slack_s=4.0, max_hold_s=600.0, pad_radius_m=6.0)


def test_pads_on_the_spiral_get_a_volume_each_of_half_the_smallest_gap():
    slots = _slots({"s1": [(0.0, 0.0), (12.0, 0.0), (12.0, 12.0)], "s2": [(100.0, 0.0), (108.0, 0.0)]})
    s1, s2 = slots.ports["s1"], slots.ports["s2"]
    assert [a.radius_m for a in s1.approaches] == [6.0, 6.0, 6.0]       # half the 12 m spacing
    assert [a.radius_m for a in s2.approaches] == [4.0, 4.0]            # half the 8 m between its two pads
    assert s1.approach_at((11.0, 1.0)) is s1.approaches[1]


def test_pads_on_top_of_each_other_share_the_station_volume():
    slots = _slots({"s1": [(0.0, 0.0), (0.5, 0.0)], "s2": [(100.0, 0.0)]})
    s1, s2 = slots.ports["s1"], slots.ports["s2"]
    assert len(s1.approaches) == 1 and s1.approaches[0].radius_m == pytest.approx(20.0)
    assert [a.radius_m for a in s2.approaches] == [6.0]                 # one pad: at most half the spacing
