import math
from collections import Counter

import numpy as np
import pytest

from fleet import CellModel, InstanceError, hex_side_for_flight
from fleet.cells import SQRT3


def test_thesis_layout_counts():
    m = CellModel.thesis(1)
    assert len(m.cells) == 37
    assert len(m.stations) == 66
    assert m.depots[0].xy == (22.5, 20.0)
    depot_cell = m.cells[m.depots[0].cell]
    assert (depot_cell.q, depot_cell.r) == (0, 0) and len(depot_cell.stations) == 6


def test_stations_are_shared_and_deduplicated():
    m = CellModel.thesis(1)
    positions = {(round(s.x, 6), round(s.y, 6)) for s in m.stations}
    assert len(positions) == len(m.stations)
    sharing = Counter(len(s.cells) for s in m.stations)
    assert sharing[3] > 0 and max(sharing) == 3
    # every station is a vertex of each of its cells, at one side's distance from their centres
    for s in m.stations:
        for c in s.cells:
            cx, cy = m.cells[c].centre
            assert math.hypot(s.x - cx, s.y - cy) == pytest.approx(m.side_m)
            assert s.id in m.cells[c].stations
    # cell membership is symmetric
    for c in m.cells:
        for s in c.stations:
            assert c.id in m.stations[s].cells


def test_perimeter_fits_one_charge_with_reserve():
    side = hex_side_for_flight(1200.0, 12.0, reserve=0.25)
    m = CellModel.rectangle(0, 0, 5000, 4000, side, 2)
    poly = m.cell_polygon(0)
    perimeter = float(np.sum(np.hypot(*(np.roll(poly, -1, axis=0) - poly).T)))
    assert perimeter == pytest.approx(1200.0 * 12.0 * 0.75)
    assert perimeter <= 1200.0 * 12.0
    assert all(s.drones == 2 for s in m.stations)
    assert m.drone_count == 2 * len(m.stations)


def test_cell_lookup_matches_geometry():
    m = CellModel.thesis(1)
    rng = np.random.default_rng(0)
    for x, y in rng.uniform([0, 0], [45, 40], size=(300, 2)):
        c = m.cell_at((x, y))
        if c is None:
            continue
        cx, cy = m.cells[c].centre
        # the point is nearer this cell's centre than any other cell's (hexagons are Voronoi cells)
        d = math.hypot(x - cx, y - cy)
        assert all(d <= math.hypot(x - o.centre[0], y - o.centre[1]) + 1e-9 for o in m.cells)
        assert d <= m.side_m + 1e-9


def test_rectangle_keeps_stations_inside_and_centres_on_depot():
    m = CellModel.rectangle(0, 0, 100, 60, 10, depots=[(30, 30)])
    assert m.depots[0].xy == (30.0, 30.0)
    assert m.cells[m.depots[0].cell].centre == pytest.approx((30.0, 30.0))
    assert all(0 <= s.x <= 100 and 0 <= s.y <= 60 for s in m.stations)
    q, r = m.cells[1].q, m.cells[1].r
    assert m.cells[1].centre == pytest.approx((30 + 10 * SQRT3 * (q + r / 2), 30 + 15 * r))


def test_bad_cell_requests_fail_with_a_message():
    with pytest.raises(InstanceError, match="outside every cell"):
        CellModel.rectangle(0, 0, 10, 10, 2, depots=[(50, 50)])
    with pytest.raises(InstanceError, match="drones per station"):
        CellModel.rectangle(0, 0, 10, 10, 2, 0)
    with pytest.raises(InstanceError, match="reserve"):
        hex_side_for_flight(10, 1, reserve=1.0)


def test_model_round_trips_through_dict():
    m = CellModel.thesis(3)
    back = CellModel.from_dict(m.to_dict())
    assert [s.position for s in back.stations] == [s.position for s in m.stations]
    assert [c.stations for c in back.cells] == [c.stations for c in m.cells]
    assert back.depots == m.depots and back.drone_count == 3 * 66
