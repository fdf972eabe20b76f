"""Coordinate conversions: ENU <-> WGS84 within 1 mm over 50 km, degE7 rounding, file coordinate orders."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import geo
from planner.geo import Origin


@settings(max_examples=200, deadline=None)
@given(lat=st.floats(-85, 85), lon=st.floats(-180, 180), alt=st.floats(-400, 5000),
       x=st.floats(-50_000, 50_000), y=st.floats(-50_000, 50_000), z=st.floats(-100, 2000))
def test_enu_round_trip_within_a_millimetre_over_50_km(lat, lon, alt, x, y, z):
    o = Origin(lat, lon, alt)
    back = geo.geodetic_to_enu(*geo.enu_to_geodetic(x, y, z, o), o)
    assert np.allclose(back, (x, y, z), atol=1e-3, rtol=0)


def test_vectorised_conversion_matches_scalar():
    o = Origin(60.17, 24.94, 10.0)
    xs, ys, zs = np.array([0.0, 100.0, -2500.0]), np.array([0.0, 50.0, 40_000.0]), np.array([0.0, 5.0, 120.0])
    lat, lon, alt = geo.enu_to_geodetic(xs, ys, zs, o)
    for i in range(3):
        s = geo.enu_to_geodetic(xs[i], ys[i], zs[i], o)
        assert (lat[i], lon[i], alt[i]) == pytest.approx(s, abs=1e-12)
    assert (lat[0], lon[0], alt[0]) == pytest.approx((60.17, 24.94, 10.0))


def test_one_degree_of_latitude_is_about_111_km():
    o = Origin(0.0, 0.0, 0.0)
    _, y, _ = geo.geodetic_to_enu(1.0, 0.0, 0.0, o)
    assert y == pytest.approx(110_574, rel=1e-3)


def test_degE7_rounds_instead_of_truncating():
    assert geo.to_e7(47.39774219) == 473977422
    assert geo.to_e7(-8.54559449) == -85455945
    assert list(geo.to_e7(np.array([1.00000009, -1.00000009]))) == [10000001, -10000001]
    assert geo.from_e7(473977422) == pytest.approx(47.3977422)


def test_plan_and_geojson_orders_differ():
    assert geo.plan_coordinate(47.1, 8.5, 20.0) == [47.1, 8.5, 20.0]
    assert geo.geojson_coordinate(47.1, 8.5, 20.0) == [8.5, 47.1, 20.0]
    assert geo.from_plan_coordinate([47.1, 8.5]) == (47.1, 8.5, None)
    assert geo.from_geojson_coordinate([8.5, 47.1, 3]) == (47.1, 8.5, 3.0)
