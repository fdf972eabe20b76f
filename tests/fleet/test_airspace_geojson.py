"""intents.geojson: the F3548 field names, and lon/lat that convert back through planner.geo (the schema
itself: test_intents_f3548.py)."""

from __future__ import annotations

import json
from datetime import datetime

import numpy as np
import pytest
import shapely

from fleet.airspace import Airspace, AirspaceError, outlines_enu
from planner.geo import Origin, from_geojson_coordinate, geodetic_to_enu
from tests.fleet.airspace_legs import leg

ORIGIN = Origin(47.397742, 8.545594, 488.0)
EPOCH = 1_797_000_000.0       # dispatcher clock 0 as Unix time


@pytest.fixture
def air():
    a = Airspace(origin=ORIGIN)
    a.reserve("d1", lambda alt: leg((0.0, 0.0), (300.0, 0.0), alt), earliest_s=10.0, cruise_alt_m=40.0)
    r = a.reserve("d2", lambda alt: leg((150.0, -150.0), (150.0, 150.0), alt), earliest_s=10.0, cruise_alt_m=40.0)
    a.activate("d1-1", 10.0)
    a.progress("d1-1", 30.0)
    a.end(r.intent_id, 12.0)
    return a


def _time(t):
    assert set(t) == {"value", "format"} and t["format"] == "RFC3339" and t["value"].endswith("Z")
    return datetime.fromisoformat(t["value"]).timestamp()


def _altitude(a):
    assert set(a) == {"value", "reference", "units"} and a["reference"] == "W84" and a["units"] == "M"
    return a["value"]


def test_f3548_shape(air):
    doc = json.loads(json.dumps(air.to_geojson(EPOCH)))          # plain JSON all the way down
    assert doc["type"] == "FeatureCollection" and len(doc["features"]) == 2
    states = {f["properties"]["state"] for f in doc["features"]}
    assert states == {"Activated", "Ended"}
    for f in doc["features"]:
        ref, details = f["properties"]["reference"], f["properties"]["details"]
        assert {"id", "manager", "version", "ovn", "state", "time_start", "time_end", "uss_availability",
                "uss_base_url", "subscription_id"} <= set(ref)
        assert f["properties"]["intent"] == f["id"] and f["properties"]["vehicle"] == f["id"].split("-")[0]
        assert set(details) == {"volumes", "off_nominal_volumes", "priority"}
        assert f["geometry"]["type"] == "MultiPolygon"
        assert len(f["geometry"]["coordinates"]) == len(details["volumes"]) > 0
        starts = []
        for v4 in details["volumes"]:
            assert set(v4) == {"volume", "time_start", "time_end"}
            v3 = v4["volume"]
            assert set(v3) == {"outline_polygon", "altitude_lower", "altitude_upper"}
            vertices = v3["outline_polygon"]["vertices"]
            assert len(vertices) >= 3 and vertices[0] != vertices[-1]        # F3548: not closed
            assert all(set(p) == {"lat", "lng"} for p in vertices)
            assert _altitude(v3["altitude_lower"]) < _altitude(v3["altitude_upper"])
            assert _time(v4["time_start"]) < _time(v4["time_end"])
            starts.append(_time(v4["time_start"]))
        assert _time(ref["time_start"]) == pytest.approx(min(starts), abs=1e-3)


def test_passed_volumes_are_left_out_of_an_active_intent_and_kept_in_an_ended_one(air):
    doc = air.to_geojson(EPOCH)
    active = next(f for f in doc["features"] if f["id"] == "d1-1")
    assert len(active["properties"]["details"]["volumes"]) == len(air.intent("d1-1").remaining)
    assert air.intent("d1-1").passed > 0
    ended = next(f for f in doc["features"] if f["id"] == "d2-2")
    assert len(ended["properties"]["details"]["volumes"]) == len(air.intent("d2-2").volumes)


def test_lon_lat_convert_back_to_the_enu_corridor(air):
    doc = air.to_geojson(EPOCH)
    feature = next(f for f in doc["features"] if f["id"] == "d2-2")
    intent = air.intent("d2-2")
    for v, v4, rings in zip(intent.volumes, feature["properties"]["details"]["volumes"],
                            feature["geometry"]["coordinates"], strict=True):
        vertices = v4["volume"]["outline_polygon"]["vertices"]
        ring = rings[0]
        assert ring[0] == ring[-1] and len(ring) == len(vertices) + 1        # GeoJSON: closed
        lat, lon, _ = zip(*(from_geojson_coordinate(c) for c in ring[:-1]), strict=True)
        assert list(lat) == [p["lat"] for p in vertices] and list(lon) == [p["lng"] for p in vertices]
        x, y, _ = geodetic_to_enu(np.array(lat), np.array(lon), np.full(len(lat), ORIGIN.alt), ORIGIN)
        axis = shapely.LineString([v.a[:2], v.b[:2]]) if v.a[:2] != v.b[:2] else shapely.Point(v.a[:2])
        dist = shapely.distance(axis, shapely.points(np.column_stack([x, y])))
        assert np.allclose(dist, v.half_width_m, atol=0.01)                  # vertices on the stadium
        assert _altitude(v4["volume"]["altitude_lower"]) == pytest.approx(ORIGIN.alt + v.alt_lower_m, abs=0.02)
        assert _time(v4["time_start"]) == pytest.approx(EPOCH + v.time_start_s, abs=1e-3)


def test_geojson_needs_the_origin():
    with pytest.raises(AirspaceError, match="needs the world's origin"):
        Airspace().to_geojson(EPOCH)


def test_the_vectorised_outlines_are_each_volumes_own(air):
    """intents.geojson buffers all of an intent's volumes in one call: the same vertices as each
    volume's own outline, for level pieces and the vertical ones (a == b in plan) alike."""
    volumes = [v for i in air.intents() for v in i.volumes]
    assert any(v.a[:2] == v.b[:2] for v in volumes) and any(v.a[:2] != v.b[:2] for v in volumes)
    for mine, own in zip(outlines_enu(volumes), (v.outline_enu() for v in volumes), strict=True):
        assert np.array_equal(mine, own)
    assert outlines_enu([]) == []
