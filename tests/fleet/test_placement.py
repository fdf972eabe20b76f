import warnings

import pytest
from shapely.geometry import Point

from fleet import CellModel, FleetWarning
from planner.geo import Origin
from planner.world import Bounds, Prism, World


def _world():
    # a building over the station at the top vertex of the central cell (side 20 around (100, 100))
    return World(Origin(47.0, 8.0, 400.0), Bounds(0, 0, 0, 200, 200, 120),
                 obstacles=(Prism.box(92, 112, 0, 108, 128, 30, id="b1"),),
                 no_fly=(Prism.box(150, 150, 0, 200, 200, 120, id="nf"),))


def test_stations_leave_buildings_and_no_fly_zones():
    w = _world()
    with pytest.warns(FleetWarning, match="station"):
        m = CellModel.for_world(w, 20.0, 1)
    grown = [p.shape.buffer(3.0) for p in w.prisms]
    for s in m.stations:
        assert not any(g.contains(Point(s.x, s.y)) for g in grown), s
        assert 0 <= s.x <= 200 and 0 <= s.y <= 200
    moved = [s for s in m.stations if s.moved_from is not None]
    assert moved
    top = min(moved, key=lambda s: abs(s.moved_from[0] - 100) + abs(s.moved_from[1] - 120))
    assert top.moved_from == pytest.approx((100.0, 120.0))
    # nearest free ground point: on the building grown by 3 m, 11 m from the vertex (the nearest side)
    assert Point(top.x, top.y).distance(Point(100, 120)) == pytest.approx(11.0, abs=0.01)


def test_roof_placement_keeps_position_on_the_roof():
    w = _world()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FleetWarning)
        m = CellModel.for_world(w, 20.0, 1, placement="roof")
    roof = [s for s in m.stations if s.moved_from == pytest.approx((s.x, s.y)) and s.z == 30.0]
    assert len(roof) == 1 and roof[0].xy == pytest.approx((100.0, 120.0))
