"""`skyrelay world ...`: summaries, validation errors as one line with exit 2, imports and exports."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from skyrelay.cli import main

DATA = Path(__file__).resolve().parents[2] / "data"
GOOD = {"version": 1, "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
        "bounds": [0, 0, 0, 1500, 1500, 100],
        "obstacles": [{"box": [10, 20, 0, 25, 31, 60]},
                      {"polygon": [[100, 100], [140, 100], [120, 150]], "zmin": 0, "zmax": 35, "id": "b17"}],
        "no_fly": []}


def _with(**kw):
    d = json.loads(json.dumps(GOOD))
    d.update(kw)
    return d


BAD = {
    "bad-json": ("{not json", "bad JSON at line 1"),
    "unknown-version": (_with(version=7), "version"),
    "two-points": (_with(obstacles=[{"polygon": [[0, 0], [5, 5]], "zmin": 0, "zmax": 5, "id": "p"}]),
                   "obstacles[0] (id 'p'): polygon has 2 point(s)"),
    "self-intersecting": (_with(obstacles=[{"polygon": [[0, 0], [9, 9], [9, 0], [0, 9]], "zmin": 0, "zmax": 5}]),
                          "obstacles[0]: polygon is not simple"),
    "zmax-below-zmin": (_with(obstacles=[{"box": [0, 0, 9, 5, 5, 3], "id": "low"}]),
                        "obstacles[0] (id 'low'): box zmax 3.0 is not above zmin 9.0"),
    "nan": ('{"version": 1, "origin": {"lat": 47, "lon": 8, "alt": 0}, "bounds": [0, 0, 0, 10, 10, 10],'
            ' "obstacles": [{"box": [0, 0, 0, NaN, 5, 5]}]}', "obstacles[0]: box[3] must be finite"),
    "infinite": ('{"version": 1, "origin": {"lat": 47, "lon": 8, "alt": Infinity}, "bounds": [0, 0, 0, 9, 9, 9]}',
                 "origin.alt must be finite"),
    "outside": (_with(obstacles=[{"box": [5000, 0, 0, 5005, 5, 5], "id": "far"}]),
                "obstacles[0] (id 'far'): lies wholly outside the bounds"),
    "latitude": (_with(origin={"lat": -95, "lon": 8, "alt": 0}), "origin.lat -95.0 is outside [-90, 90]"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_validate_bad_world_exits_2_with_one_line(tmp_path, capsys, name):
    content, expected = BAD[name]
    path = tmp_path / f"{name}.json"
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    assert main(["world", "validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"skyrelay: error: {path}: ")
    assert expected in err[0]


def test_validate_missing_file_exits_2(tmp_path, capsys):
    assert main(["world", "validate", str(tmp_path / "none.json")]) == 2
    assert "none.json" in capsys.readouterr().err


def test_no_traceback_from_the_installed_command(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(_with(version=3)))
    proc = subprocess.run([sys.executable, "-m", "skyrelay.cli", "world", "validate", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "version" in proc.stderr


def test_info_of_helsinki(capsys):
    assert main(["world", "info", str(DATA / "helsinki.json")]) == 0
    out = capsys.readouterr().out
    assert "446 (0 boxes, 446 polygon prisms)" in out
    assert "tallest    70 m" in out
    assert main(["world", "info", "--json", str(DATA / "helsinki.json")]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["obstacles"] == 446 and summary["tallest"]["zmax"] == 70.0


def test_import_osm_then_export_and_reimport_geojson(tmp_path, capsys):
    world = tmp_path / "hel.json"
    assert main(["world", "import-osm", str(DATA / "helsinki.osm.pbf"), "-o", str(world)]) == 0
    assert main(["world", "validate", str(world)]) == 0
    gj = tmp_path / "hel.geojson"
    assert main(["world", "export-geojson", str(world), "-o", str(gj)]) == 0
    fc = json.loads(gj.read_text())
    assert sum(f["properties"]["kind"] == "obstacle" for f in fc["features"]) == 446
    lon, lat = fc["features"][0]["geometry"]["coordinates"][0][0]
    assert 24.9 < lon < 25.0 and 60.1 < lat < 60.2
    again = tmp_path / "again.json"
    assert main(["world", "import-geojson", str(gj), "-o", str(again)]) == 0
    assert main(["world", "info", "--json", str(again)]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["obstacles"] == 446


def test_help_lists_the_world_commands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "world" in capsys.readouterr().out
