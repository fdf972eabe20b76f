"""``skyrelay plan``: JSON output, files, and the exit code of every error."""

import json

import pytest
from planner_fixtures import city_world, walled_goal_world

from skyrelay.cli import main


@pytest.fixture
def city_file(tmp_path):
    p = tmp_path / "city.json"
    city_world().save(p)
    return p


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_result(capsys, city_file):
    code, out, _ = run(capsys, "plan", city_file, "--start", "5,100,10", "--goal", "190,160,10", "--json",
                       "--w-turn", "0")
    assert code == 0
    d = json.loads(out)
    assert set(d) == {"status", "algorithm", "path", "length", "cost", "turns", "time_s", "expanded",
                      "peak_mem_mb"}
    assert d["status"] == "ok" and d["algorithm"] == "roadmap"
    assert d["path"][0] == [5, 100, 10] and d["path"][-1] == [190, 160, 10]
    assert d["length"] > 0 and d["cost"] >= d["length"] and d["expanded"] > 0


def test_auto_algorithm_and_text_output(capsys, city_file):
    code, out, _ = run(capsys, "plan", city_file, "--start", "5,100,10", "--goal", "190,160,10",
                       "--algorithm", "auto")
    assert code == 0 and "waypoints, length" in out


def test_geojson_and_json_files(capsys, city_file, tmp_path):
    gj = tmp_path / "p.geojson"
    code, _, _ = run(capsys, "plan", city_file, "--start", "5,100,10", "--goal", "190,160,10", "--out", gj)
    assert code == 0
    f = json.loads(gj.read_text())["features"][0]
    lon, lat, alt = f["geometry"]["coordinates"][0]
    w = city_world()
    assert lat == pytest.approx(w.origin.lat, abs=0.01) and lon == pytest.approx(w.origin.lon, abs=0.01)
    assert alt == pytest.approx(w.origin.alt + 10, abs=0.01)
    js = tmp_path / "p.json"
    assert run(capsys, "plan", city_file, "--start", "5,100,10", "--goal", "190,160,10", "--out", js)[0] == 0
    d = json.loads(js.read_text())
    assert len(d["path"]) == len(d["path_geodetic"]) and d["status"] == "ok"


@pytest.mark.parametrize("args,code,message", [
    (["--start", "-5,100,10"], 2, None),                              # argparse: looks like an option
    (["--start=-5,100,10"], 2, "start (-5, 100, 10) is out of the world bounds"),
    (["--start", "50,50,10"], 3, "inside obstacle obstacles[0] (id 'tower')"),
    (["--start", "20,180,10"], 3, "inside no-fly zone no_fly[0] (id 'nfz')"),
    (["--start", "5,100,70"], 3, "above the ceiling"),
    (["--start", "1,2"], 2, None),
    (["--algorithm", "nope"], 2, "unknown algorithm 'nope'"),
    (["--clearance", "-3"], 2, "clearance must be"),
    (["--w-climb", "-1"], 2, "w_climb"),
])
def test_bad_input_exit_2_and_proven_no_path_exit_3(capsys, city_file, args, code, message):
    argv = ["plan", city_file, "--goal", "190,160,10"]
    if not any(a.startswith("--start") for a in args):
        argv += ["--start", "5,100,10"]
    try:
        got, _, err = run(capsys, *argv, *args)
    except SystemExit as e:                   # argparse rejects malformed options itself, with code 2
        got, err = e.code, capsys.readouterr().err
    assert got == code
    if message:
        assert message in err and err.startswith("skyrelay: error:")
    assert "Traceback" not in err


def test_missing_and_malformed_world_exit_2(capsys, tmp_path):
    code, _, err = run(capsys, "plan", tmp_path / "nope.json", "--start", "1,1,1", "--goal", "2,2,2")
    assert code == 2 and "nope.json" in err
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    code, _, err = run(capsys, "plan", bad, "--start", "1,1,1", "--goal", "2,2,2")
    assert code == 2 and "bad.json" in err


def test_no_path_exit_3(capsys, tmp_path):
    p = tmp_path / "walled.json"
    walled_goal_world(size=3000.0).save(p)
    code, out, err = run(capsys, "plan", p, "--start", "10,10,10", "--goal", "150,150,10", "--json",
                         "--clearance", "1", "--drone-radius", "0")
    assert code == 3
    d = json.loads(out)
    assert d["status"] == "no_path" and "goal (150, 150, 10) is enclosed by obstacles[0] (id 's')" in d["message"]
    code, _, err = run(capsys, "plan", p, "--start", "10,10,10", "--goal", "150,150,10")
    assert code == 3 and "enclosed by" in err


def test_world_roadmap_builds_ahead_and_plan_reuses_it(capsys, city_file):
    from planner.roadmap import clear

    clear()
    code, out, _ = run(capsys, "world", "roadmap", city_file, "--json")
    assert code == 0
    d = json.loads(out)
    assert d["vertices"] > 0 and d["edges"] > 0 and d["loaded_from"] is None and d["cache"].endswith(".npz")
    clear()
    code, out, _ = run(capsys, "world", "roadmap", city_file)
    assert code == 0 and f"loaded from {d['cache']}" in out and f"{d['vertices']} vertices" in out
    clear()
    code, out, _ = run(capsys, "plan", city_file, "--start", "5,100,10", "--goal", "190,160,10", "--json")
    assert code == 0 and json.loads(out)["algorithm"] == "roadmap"
    code, _, err = run(capsys, "world", "roadmap", city_file, "--clearance", "-1")
    assert code == 2 and "--clearance must be" in err
