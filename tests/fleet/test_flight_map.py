"""The flown-dispatch map: a PNG and an offline HTML page with buildings, cells, stations and tracks."""

from __future__ import annotations

import numpy as np

from fleet.cells import CellModel
from fleet.flight_map import write_map_html, write_map_png
from planner import World

WORLD = World.from_dict({"version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 0.0},
                         "bounds": [0, 0, 0, 45, 40, 60],
                         "obstacles": [{"box": [10, 10, 0, 14, 13, 20], "id": "house"}],
                         "no_fly": [{"polygon": [[30, 30], [35, 30], [35, 35]], "zmin": 0, "zmax": 60, "id": "nf"}]})
TRACKS = {"drone-1": np.array([[22.5, 20, 0], [22.5, 20, 10], [30, 25, 10], [30, 25, 0]]),
          "drone-2": np.array([[5, 5, 0], [8, 30, 10]])}


def test_png_map_is_written(tmp_path):
    path = tmp_path / "map.png"
    write_map_png(path, WORLD, CellModel.thesis(), TRACKS, destinations=[("p1", 30, 25)], title="t")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_html_map_is_self_contained_and_has_every_layer(tmp_path):
    path = tmp_path / "map.html"
    model = CellModel.thesis()
    write_map_html(path, WORLD, model, TRACKS, destinations=[("p1", 30, 25)])
    page = path.read_text()
    assert "<svg" in page and "http" not in page.replace('xmlns="http://www.w3.org/2000/svg"', "")
    assert page.count('class="c"') == len(model.cells) == 37
    assert page.count('class="s"') == len(model.stations)
    assert page.count('class="t"') == 2 and "drone-1" in page
    assert "house" in page and "no-fly nf" in page and "destination of p1" in page
