"""Importers: the real Helsinki OSM extract, GeoJSON footprints, and world -> GeoJSON -> world."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from planner import Origin, World, WorldError
from planner.importers import parse_height, world_from_geojson, world_from_osm, world_to_geojson

DATA = Path(__file__).resolve().parents[2] / "data"


@pytest.fixture(scope="module")
def helsinki() -> World:
    return world_from_osm(DATA / "helsinki.osm.pbf", default_height=10.0)


def test_helsinki_has_its_446_buildings_inside_the_bounds(helsinki):
    assert len(helsinki.obstacles) == 446
    bounds = helsinki.bounds.footprint
    assert all(bounds.contains(p.shape) for p in helsinki.obstacles)
    assert all(p.kind == "polygon" and p.shape.is_valid for p in helsinki.obstacles)


def test_helsinki_heights_come_from_tags(helsinki):
    heights = np.array([p.zmax for p in helsinki.obstacles])
    assert heights.max() == 70.0  # the tallest tagged building
    assert 10.0 in heights  # the default where OSM has no height
    assert any(h % 3 == 0 and h not in (10.0,) for h in heights)  # building:levels x 3 m
    assert helsinki.bounds.zmax >= 120.0
    assert np.all(heights <= helsinki.bounds.zmax)


def test_helsinki_origin_is_in_helsinki(helsinki):
    assert helsinki.origin.lat == pytest.approx(60.17, abs=0.01)
    assert helsinki.origin.lon == pytest.approx(24.944, abs=0.01)


def test_shipped_helsinki_world_matches_a_fresh_import(helsinki):
    shipped = World.load(DATA / "helsinki.json")
    assert shipped.to_dict() == json.loads(helsinki.dumps())


@pytest.mark.parametrize("text, metres", [("12", 12.0), ("12.5 m", 12.5), ("40 ft", 12.192), ("40'", 12.192),
                                          ("7,5", 7.5), ("tall", None), (None, None)])
def test_parse_height(text, metres):
    assert parse_height(text) == (pytest.approx(metres) if metres is not None else None)


def _fc(*features):
    return {"type": "FeatureCollection", "features": list(features)}


def _square(lon, lat, d=0.001, **props):
    ring = [[lon, lat], [lon + d, lat], [lon + d, lat + d], [lon, lat + d], [lon, lat]]
    return {"type": "Feature", "properties": props, "geometry": {"type": "Polygon", "coordinates": [ring]}}


def test_geojson_polygons_and_multipolygons_with_heights():
    multi = {"type": "Feature", "properties": {"height": 30, "min_height": 5, "id": "m"},
             "geometry": {"type": "MultiPolygon", "coordinates": [
                 _square(8.54, 47.39)["geometry"]["coordinates"],
                 _square(8.55, 47.39)["geometry"]["coordinates"]]}}
    w = world_from_geojson(_fc(_square(8.545, 47.395, height="25 m", id="a"), multi,
                               _square(8.56, 47.40, kind="no_fly", height=500)))
    assert [p.id for p in w.obstacles] == ["a", "m-0", "m-1"]
    assert w.obstacles[0].zmax == 25 and w.obstacles[1].zmin == 5
    assert len(w.no_fly) == 1
    east_m, north_m = 0.001 * 111_320 * np.cos(np.radians(47.3955)), 0.001 * 111_132
    assert w.obstacles[0].area == pytest.approx(east_m * north_m, rel=0.01)


def test_geojson_bad_height_names_the_feature():
    with pytest.raises(WorldError, match=r"features\[0\] \(id 'x'\): property height 'tall'"):
        world_from_geojson(_fc(_square(8.5, 47.3, height="tall", id="x")))


def test_geojson_export_then_import_gives_the_world_back(tmp_path):
    world = World.from_dict({
        "version": 1, "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "bounds": [0, 0, 0, 1500, 1500, 100],
        "obstacles": [{"polygon": [[100, 100], [140, 100], [120, 150]], "zmin": 0, "zmax": 35, "id": "b17"}],
        "no_fly": [{"polygon": [[600, 600], [700, 600], [700, 700]], "zmin": 0, "zmax": 1000, "id": "nf"}]})
    path = tmp_path / "w.geojson"
    path.write_text(json.dumps(world_to_geojson(world)))
    again = world_from_geojson(path)
    assert again.origin == world.origin
    assert again.bounds.as_tuple() == pytest.approx(world.bounds.as_tuple(), abs=1e-3)
    for a, b in zip(again.prisms, world.prisms, strict=True):
        assert a.id == b.id and (a.zmin, a.zmax) == (b.zmin, b.zmax)
        assert a.shape.hausdorff_distance(b.shape) < 2e-3  # millimetres, from the 1 mm import rounding


def test_osm_import_of_a_missing_file_is_a_world_error(tmp_path):
    with pytest.raises(WorldError, match="no such file"):
        world_from_osm(tmp_path / "nope.osm.pbf")


def test_osm_xml_with_levels_and_explicit_origin(tmp_path):
    osm = tmp_path / "tiny.osm"
    nodes = [(1, 60.0, 25.0), (2, 60.0, 25.001), (3, 60.0005, 25.001), (4, 60.0005, 25.0)]
    xml = ['<?xml version="1.0"?><osm version="0.6">']
    xml += [f'<node id="{i}" lat="{la}" lon="{lo}" version="1"/>' for i, la, lo in nodes]
    xml += ['<way id="10" version="1">', *[f'<nd ref="{i}"/>' for i in (1, 2, 3, 4, 1)],
            '<tag k="building" v="yes"/><tag k="building:levels" v="4"/></way></osm>']
    osm.write_text("".join(xml))
    w = world_from_osm(osm, origin=Origin(60.0, 25.0, 0.0))
    assert len(w.obstacles) == 1 and w.obstacles[0].zmax == 12.0 and w.obstacles[0].id == "w10"
    x0, y0, _, x1, y1, _ = w.obstacles[0].bbox
    assert (x0, y0) == pytest.approx((0, 0), abs=0.01)
    assert x1 == pytest.approx(55.8, rel=0.01) and y1 == pytest.approx(55.7, rel=0.01)
