"""Network Remote ID without I/O (skyrelay.service.remote_id): the ENU -> WGS84 conversion, which flights
and positions a view shows, the refusals, and every answer against the vendored ASTM F3411-22a schema."""

from __future__ import annotations

from datetime import datetime

import numpy as np
import pytest

from planner.geo import Origin, enu_to_geodetic, geodetic_to_enu
from skyrelay.service.remote_id import (
    FlightState,
    RemoteIdRefusal,
    Snapshot,
    View,
    flight_details,
    flight_id,
    parse_recent_positions_duration,
    parse_view,
    search_flights,
)
from tests.openapi_schemas import F3411, errors

HELSINKI = Origin(60.1699, 24.9384, 12.0)
EPOCH = 1_797_000_000.0
NOW = 500.0


def _view_around(origin: Origin, half_m: float) -> View:
    """A view of +- ``half_m`` metres east and north of ``origin``."""
    lat, lon, _ = enu_to_geodetic(np.array([-half_m, half_m]), np.array([-half_m, half_m]), np.zeros(2), origin)
    return View(float(lat[0]), float(lon[0]), float(lat[1]), float(lon[1]))


def _flight(vehicle="d1", at=(100.0, 200.0, 30.0), velocity=(3.0, 4.0, 0.5), recent=(), **kw):
    return FlightState(vehicle, "o7", 1, NOW - 0.2, at, velocity, True, recent=tuple(recent), **kw)


def _snapshot(*flights, origin=HELSINKI, area=(-400.0, -400.0, 400.0, 400.0)):
    return Snapshot(NOW, EPOCH, origin, "run-1", tuple(flights), simulated=True, area_m=area)


def _valid(schema, answer):
    assert errors(F3411, schema, answer) == [], answer
    return answer


def test_the_position_is_the_enu_point_in_wgs84_with_the_worlds_origin():
    answer = _valid("GetFlightsResponse", search_flights(_snapshot(_flight()), _view_around(HELSINKI, 1000.0)))
    (flight,) = answer["flights"]
    p = flight["current_state"]["position"]
    x, y, z = geodetic_to_enu(p["lat"], p["lng"], p["alt"], HELSINKI)
    assert (x, y, z) == pytest.approx((100.0, 200.0, 30.0), abs=0.06)  # 1e-7 degrees and 0.1 m of rounding
    assert p["height"] == {"distance": 30.0, "reference": "GroundLevel"}
    assert p["alt"] == pytest.approx(HELSINKI.alt + 30.0, abs=0.1)   # the origin's height plus z (+ curvature)


def test_the_conversion_against_the_ellipsoids_degree_lengths():
    """At the equator one degree of latitude is 110,574.3 m and one of longitude 111,319.5 m (WGS84)."""
    equator = Origin(0.0, 0.0, 0.0)
    f = _flight(at=(111.3195, 110.5743, 0.0))
    (flight,) = search_flights(_snapshot(f, origin=equator, area=None), _view_around(equator, 500.0))["flights"]
    p = flight["current_state"]["position"]
    assert p["lat"] == pytest.approx(0.001, abs=2e-7) and p["lng"] == pytest.approx(0.001, abs=2e-7)


def test_speed_track_status_and_times():
    moving = _flight("d1", velocity=(3.0, 4.0, 70.0))
    still = _flight("d2", at=(0.0, 0.0, 0.0), velocity=(0.1, -0.2, 0.0), emergency=True)
    grounded = FlightState("d3", "o8", 0, NOW, (10.0, 10.0, 0.0), (0.0, 0.0, 0.0), False)
    answer = _valid("GetFlightsResponse", search_flights(_snapshot(moving, still, grounded),
                                                         _view_around(HELSINKI, 1000.0)))
    state = {f["id"]: f["current_state"] for f in answer["flights"]}
    assert state["d1.o7.1"]["speed"] == 5.0 and state["d1.o7.1"]["track"] == pytest.approx(36.9)
    assert state["d1.o7.1"]["vertical_speed"] == 62.0                      # F3411's cap
    assert state["d2.o7.1"]["track"] == 361.0 and state["d2.o7.1"]["operational_status"] == "Emergency"
    assert state["d1.o7.1"]["operational_status"] == "Airborne"
    assert state["d3.o8.0"]["operational_status"] == "Ground"
    stamp = datetime.fromisoformat(state["d1.o7.1"]["timestamp"]["value"]).timestamp()
    assert stamp == pytest.approx(EPOCH + NOW - 0.2, abs=1e-3)
    assert datetime.fromisoformat(answer["timestamp"]["value"]).timestamp() == pytest.approx(EPOCH + NOW, abs=1e-3)
    assert all(f["simulated"] is True and f["aircraft_type"] == "Helicopter" for f in answer["flights"])


def test_a_view_returns_the_flights_in_it_now_or_in_the_last_minute():
    view = _view_around(HELSINKI, 100.0)
    inside = _flight("in", at=(50.0, 50.0, 30.0))
    outside = _flight("out", at=(300.0, 300.0, 30.0))
    left = _flight("left", at=(300.0, 0.0, 30.0), recent=[(NOW - 30.0, 90.0, 0.0, 30.0)])
    long_gone = _flight("gone", at=(300.0, 0.0, 30.0), recent=[(NOW - 90.0, 0.0, 0.0, 30.0)])
    answer = _valid("GetFlightsResponse", search_flights(_snapshot(inside, outside, left, long_gone), view))
    assert sorted(f["id"] for f in answer["flights"]) == ["in.o7.1", "left.o7.1"]
    assert all("recent_positions" not in f for f in answer["flights"])  # only when asked for


def test_recent_positions_are_the_views_samples_at_1_hz_with_the_crossing():
    view = _view_around(HELSINKI, 100.0)
    # flying east along y = 0 at 10 m/s, a sample every 0.5 s: inside the view until x = 100
    samples = [(NOW - 20.0 + 0.5 * k, -50.0 + 5.0 * k, 0.0, 30.0) for k in range(40)]
    f = _flight(at=(150.0, 0.0, 30.0), recent=samples)
    (flight,) = _valid("GetFlightsResponse", search_flights(_snapshot(f), view, 15.0))["flights"]
    recent = flight["recent_positions"]
    times = [datetime.fromisoformat(r["time"]["value"]).timestamp() - EPOCH for r in recent]
    assert times[0] >= NOW - 15.0 and all(b - a >= 1.0 - 1e-6 for a, b in zip(times, times[1:], strict=False))
    xs = [geodetic_to_enu(r["position"]["lat"], r["position"]["lng"], r["position"]["alt"], HELSINKI)[0]
          for r in recent]
    assert sum(x > 100.0 for x in xs) == 1 and xs[-1] > 100.0   # the first sample past the edge, no more
    assert min(xs) >= -50.0 + 5.0 * 10 - 1e-6                  # none older than 15 s


def test_no_isas_present_outside_the_world():
    far = _view_around(Origin(60.3, 25.2, 0.0), 100.0)
    answer = _valid("GetFlightsResponse", search_flights(_snapshot(_flight()), far))
    assert answer["flights"] == [] and answer["no_isas_present"] is True
    assert "no_isas_present" not in search_flights(_snapshot(_flight()), _view_around(HELSINKI, 100.0))


def test_details_and_an_unknown_flight():
    answer = _valid("GetFlightDetailsResponse", flight_details(_snapshot(_flight()), "d1.o7.1"))
    details = answer["details"]
    assert details["id"] == "d1.o7.1" and "order o7, leg 1" in details["operation_description"]
    assert details["uas_id"]["utm_id"] == flight_details(_snapshot(_flight()), "d1.o7.1")["details"]["uas_id"]["utm_id"]
    with pytest.raises(RemoteIdRefusal) as refused:
        flight_details(_snapshot(_flight()), "d9.o1.0")
    assert refused.value.status == 404
    _valid("ErrorResponse", refused.value.body())


@pytest.mark.parametrize("text,status,words", [
    (None, 400, "missing"),
    ("60.1,24.9,60.11", 400, "3 values"),
    ("60.1,24.9,60.11,north", 400, "not four numbers"),
    ("60.1,24.9,95,24.91", 400, "lat2 95.0 is outside"),
    ("60.1,nan,60.11,24.91", 400, "lng1 nan"),
    ("60.1,24.9,60.1,200", 400, "lng2 200.0"),
    ("60.10,24.90,60.16,24.96", 413, "exceeds NetMaxDisplayAreaDiagonal (7 km)"),
])
def test_views_refused(text, status, words):
    with pytest.raises(RemoteIdRefusal) as refused:
        parse_view(text)
    assert refused.value.status == status and words in refused.value.message, refused.value.message
    _valid("ErrorResponse", refused.value.body())


def test_the_7_km_limit_is_the_geodesic_diagonal():
    near = parse_view("60.14,24.90,60.17,24.98")        # about 5.5 km corner to corner
    assert 5000.0 < near.diagonal_m < 7000.0
    assert (near.lat_lo, near.lng_lo, near.lat_hi, near.lng_hi) == (60.14, 24.90, 60.17, 24.98)
    assert parse_view("60.17,24.98,60.14,24.90") == near   # any two opposite corners


@pytest.mark.parametrize("text,value", [(None, 0.0), ("0", 0.0), ("60", 60.0), ("12.5", 12.5)])
def test_recent_positions_duration(text, value):
    assert parse_recent_positions_duration(text) == value


@pytest.mark.parametrize("text", ["-1", "60.5", "soon", "inf"])
def test_recent_positions_duration_refused(text):
    with pytest.raises(RemoteIdRefusal) as refused:
        parse_recent_positions_duration(text)
    assert refused.value.status == 400 and "recent_positions_duration" in refused.value.message


def test_flight_ids_leave_out_what_f3411_forbids():
    assert flight_id("d1", "o1", 0) == "d1.o1.0"
    assert flight_id("d1", "a/b#c%d:e?f@g[h]i\\j", 2) == "d1.a_b_c_d_e_f_g_h_i_j.2"
    assert len(flight_id("d" * 300, "o", 1)) == 255
