"""World model: the JSON format, validation with named errors, lossless round trips, inflation."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import Prism, World, WorldError, WorldWarning

DESIGN_EXAMPLE = {
    "version": 1,
    "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
    "bounds": [0, 0, 0, 1500, 1500, 100],
    "obstacles": [{"box": [10, 20, 0, 25, 31, 60]},
                  {"polygon": [[100, 100], [140, 100], [120, 150]], "zmin": 0, "zmax": 35, "id": "b17"}],
    "no_fly": [{"polygon": [[600, 600], [700, 600], [700, 700]], "zmin": 0, "zmax": 1000}],
}


def test_design_example_loads_with_the_right_shapes():
    w = World.from_dict(DESIGN_EXAMPLE)
    assert [p.kind for p in w.obstacles] == ["box", "polygon"]
    assert w.obstacles[0].bbox == (10, 20, 0, 25, 31, 60)
    assert w.obstacles[1].id == "b17"
    assert w.no_fly[0].zmax == 1000
    assert w.bounds.as_tuple() == (0, 0, 0, 1500, 1500, 100)


def test_save_then_load_gives_the_same_json(tmp_path):
    w = World.from_dict(DESIGN_EXAMPLE)
    path = tmp_path / "w.json"
    w.save(path)
    again = World.load(path)
    assert again == w
    assert again.to_dict() == json.loads(json.dumps(DESIGN_EXAMPLE)) | {
        "bounds": [0.0, 0.0, 0.0, 1500.0, 1500.0, 100.0],
        "obstacles": [{"box": [10.0, 20.0, 0.0, 25.0, 31.0, 60.0]},
                      {"polygon": [[100.0, 100.0], [140.0, 100.0], [120.0, 150.0]], "zmin": 0.0, "zmax": 35.0,
                       "id": "b17"}],
        "no_fly": [{"polygon": [[600.0, 600.0], [700.0, 600.0], [700.0, 700.0]], "zmin": 0.0, "zmax": 1000.0}]}


coord = st.floats(min_value=0, max_value=900, allow_nan=False, allow_infinity=False)


@st.composite
def worlds(draw):
    obstacles = []
    for _ in range(draw(st.integers(0, 6))):
        x, y = draw(coord), draw(coord)
        w, h = draw(st.floats(1, 99)), draw(st.floats(1, 99))
        z0 = draw(st.floats(0, 40))
        z1 = z0 + draw(st.floats(0.5, 59))
        pid = draw(st.one_of(st.none(), st.text("abcxyz0123", min_size=1, max_size=5)))
        kind = draw(st.sampled_from(["box", "polygon", "circle"]))
        if kind == "box":
            obstacles.append({"box": [x, y, z0, x + w, y + h, z1]} | ({"id": pid} if pid else {}))
        elif kind == "polygon":
            obstacles.append({"polygon": [[x, y], [x + w, y], [x + w / 2, y + h]], "zmin": z0, "zmax": z1}
                             | ({"id": pid} if pid else {}))
        else:
            obstacles.append({"circle": [x + 50, y + 50, w / 3], "zmin": z0, "zmax": z1,
                              "tags": {"name": "zone"}})
    return {"version": 1,
            "origin": {"lat": draw(st.floats(-89, 89)), "lon": draw(st.floats(-179, 179)),
                       "alt": draw(st.floats(-100, 3000))},
            "bounds": [0.0, 0.0, 0.0, 1000.0, 1000.0, 100.0],
            "obstacles": obstacles,
            "no_fly": []}


@settings(max_examples=60, deadline=None)
@given(worlds())
def test_world_json_round_trip_is_lossless(data):
    w = World.from_dict(data)
    text = w.dumps()
    again = World.loads(text)
    assert again.dumps() == text
    assert json.loads(text) == json.loads(json.dumps(data, allow_nan=False)) | {
        "obstacles": [_floats(o) for o in data["obstacles"]]} | {"bounds": data["bounds"]}


def _floats(o):
    return json.loads(json.dumps(o), parse_int=float)


def _bad(**changes):
    d = json.loads(json.dumps(DESIGN_EXAMPLE))
    for key, value in changes.items():
        if key == "obstacle1":
            d["obstacles"][1] = value
        else:
            d[key] = value
    return d


@pytest.mark.parametrize("data, words", [
    (_bad(version=2), ["version", "2"]),
    (_bad(obstacle1={"polygon": [[0, 0], [1, 1]], "zmin": 0, "zmax": 5, "id": "b17"}),
     ["obstacles[1]", "'b17'", "polygon", "at least 3"]),
    (_bad(obstacle1={"polygon": [[0, 0], [10, 10], [10, 0], [0, 10]], "zmin": 0, "zmax": 5, "id": "b17"}),
     ["obstacles[1]", "'b17'", "polygon", "not simple"]),
    (_bad(obstacle1={"polygon": [[0, 0], [10, 0], [5, 9]], "zmin": 5, "zmax": 5, "id": "b17"}),
     ["obstacles[1]", "zmax", "zmin"]),
    (_bad(obstacle1={"box": [0, 0, 0, 5, 5, float("nan")], "id": "b17"}), ["obstacles[1]", "box[5]", "finite"]),
    (_bad(obstacle1={"box": [0, 0, 0, 5, 5, float("inf")]}), ["obstacles[1]", "box[5]", "finite"]),
    (_bad(obstacle1={"box": [2000, 2000, 0, 2100, 2100, 5], "id": "far"}),
     ["obstacles[1]", "'far'", "wholly outside"]),
    (_bad(origin={"lat": 91.0, "lon": 8.0, "alt": 0}), ["origin.lat", "91"]),
    (_bad(bounds=[0, 0, 0, 10, 10]), ["bounds"]),
    (_bad(obstacle1={"polygon": [[0, 0], [10, 0], [5, 9]], "zmin": 0, "zmax": 5, "colour": "red"}),
     ["obstacles[1]", "colour"]),
])
def test_bad_worlds_raise_world_error_naming_the_problem(tmp_path, data, words):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(WorldError) as info:
        World.load(path)
    message = str(info.value)
    assert message.startswith(str(path))
    for word in words:
        assert word in message


def test_bad_json_names_line_and_column(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"version": 1,\n "origin": {"lat": 1,, }}')
    with pytest.raises(WorldError, match=r"broken.json: bad JSON at line 2 column"):
        World.load(path)


def test_straddling_obstacle_is_clipped_with_a_warning():
    d = _bad(obstacle1={"polygon": [[1400, 100], [1600, 100], [1600, 200], [1400, 200]], "zmin": 0,
                        "zmax": 20, "id": "edge"})
    with pytest.warns(WorldWarning, match=r"obstacles\[1\] \(id 'edge'\): straddles"):
        w = World.from_dict(d)
    x0, y0, _, x1, y1, _ = w.obstacles[1].bbox
    assert (x0, x1) == (1400, 1500)
    assert w.obstacles[1].area == pytest.approx(100 * 100)


def test_inflation_returns_a_new_world_and_contains_the_minkowski_sum():
    w = World.from_dict(DESIGN_EXAMPLE)
    before = w.to_dict()
    grown = w.inflated(3.0)
    assert w.to_dict() == before
    box = grown.obstacles[0]
    assert box.is_box and box.bbox == (7, 17, 0, 28, 34, 63)  # on the floor: stays closed at z = 0
    tri = grown.obstacles[1]
    disc_sum = w.obstacles[1].shape.buffer(3.0, quad_segs=64)
    assert tri.shape.buffer(1e-6).contains(disc_sum)
    assert len(tri.footprint) == 3  # mitred: corners stay corners
    assert tri.zmax == 38


def test_inflated_elevated_prism_sinks_its_bottom():
    w = World.from_dict(_bad(obstacle1={"box": [0, 0, 20, 5, 5, 30]}))
    assert w.inflated(2.0).obstacles[1].bbox[2] == 18


def test_circle_footprint_contains_the_circle():
    p = Prism.circular(50, 50, 10, 0, 30)
    from shapely.geometry import Point
    assert p.shape.buffer(1e-9).contains(Point(50, 50).buffer(10, quad_segs=64))
    assert math.isclose(p.shape.area, math.pi * 100, rel_tol=0.01)


def test_ccw_orients_clockwise_footprints():
    p = Prism.polygon([[0, 0], [0, 10], [10, 10], [10, 0]], 0, 5)
    ccw = p.ccw()
    x, y = ccw[:, 0], ccw[:, 1]
    assert np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0


def test_warnings_are_not_raised_for_valid_worlds():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        World.from_dict(DESIGN_EXAMPLE)
