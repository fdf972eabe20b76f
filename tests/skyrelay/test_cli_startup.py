"""Issue 25 item 3: every ``skyrelay`` command imports only what it uses.

``skyrelay --version`` once took 1.4 s, all of it importing the fleet, the planner's compiled kernels
and scipy before the version was printed. These tests run the command line in a fresh interpreter and
read ``sys.modules`` afterwards, so an eager import coming back fails here (what the imports cost is
``bench/startup.py``'s business; no test here times anything).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from skyrelay.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
HEAVY = {"numpy", "scipy", "numba", "shapely", "pymavlink", "matplotlib", "planner", "missions", "fleet", "sim"}

_PROBE = """
import contextlib, io, json, sys
from skyrelay.cli import main
out = io.StringIO()
with contextlib.redirect_stdout(out):
    try:
        code = main(sys.argv[1:])
    except SystemExit as exc:
        code = exc.code
roots = sorted({name.split(".")[0] for name in sys.modules})
scipy = sorted(name for name in sys.modules if name.startswith("scipy.") and name.count(".") == 1)
print(json.dumps({"code": code, "stdout": out.getvalue(), "roots": roots, "scipy": scipy}))
"""


def _walled_world(path: Path) -> Path:
    """A world whose goal (800, 800) four walls from the floor to above the ceiling enclose."""
    walls = [[700, 700, 0, 900, 710, 120], [700, 890, 0, 900, 900, 120], [700, 700, 0, 710, 900, 120],
             [890, 700, 0, 900, 900, 120]]
    world = {"version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 0.0}, "bounds": [0, 0, 0, 1000, 1000, 100],
             "obstacles": [{"box": box, "id": f"wall{i}"} for i, box in enumerate(walls)]
             + [{"box": [100, 100, 0, 120, 130, 40], "id": "b0"}]}
    path.write_text(json.dumps(world))
    return path


def _run_cli(*argv: str) -> dict:
    """``skyrelay ARGV`` in a fresh interpreter of this checkout: its exit code, its stdout and the root
    names of every module it imported."""
    done = subprocess.run([sys.executable, "-c", _PROBE, *argv], cwd=ROOT, env={"PYTHONPATH": str(ROOT)},
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_version_imports_nothing_heavy():
    r = _run_cli("--version")
    assert r["code"] == 0
    assert r["stdout"].startswith("skyrelay ")
    assert not HEAVY & set(r["roots"]), sorted(HEAVY & set(r["roots"]))


@pytest.mark.parametrize("argv", [["--help"], []])
def test_the_command_list_imports_nothing_heavy(argv):
    r = _run_cli(*argv)
    assert r["code"] == (0 if argv else 2)
    for command in ("plan", "world", "mission", "fleet", "schedule", "sim", "dispatch", "serve", "demo", "study"):
        assert f"    {command} " in r["stdout"], command
    assert not HEAVY & set(r["roots"]), sorted(HEAVY & set(r["roots"]))


def test_plan_imports_the_planner_but_not_the_fleet_missions_or_simulator():
    r = _run_cli("plan", "--help")
    assert r["code"] == 0 and "--drone-radius" in r["stdout"]
    roots = set(r["roots"])
    assert "planner" in roots  # its defaults are the planner's own
    assert not {"fleet", "missions", "sim", "pymavlink", "matplotlib"} & roots


def test_sim_help_imports_nothing_heavy():
    r = _run_cli("sim", "--help")
    assert r["code"] == 0 and "--vehicles" in r["stdout"]
    assert not HEAVY & set(r["roots"]), sorted(HEAVY & set(r["roots"]))


def test_the_listing_says_what_each_command_parser_says():
    """The short listing (``SUMMARY``) and each command's full parser give the same one-line help."""
    def lines(parser):
        action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
        return {c.dest: c.help for c in action._choices_actions}

    listed, full = lines(build_parser(full=())), lines(build_parser())
    assert listed == full
    assert len(listed) >= 10


def test_a_proof_of_no_path_imports_neither_numba_nor_scipy(tmp_path):
    """The walled goal is answered by the enclosure proof before any search: exit 3 with the compiled
    kernels (numba) and scipy's trees never imported."""
    world = _walled_world(tmp_path / "walled.json")
    r = _run_cli("plan", str(world), "--start=20,980,20", "--goal=800,800,20", "--json")
    assert r["code"] == 3
    assert json.loads(r["stdout"])["status"] == "no_path"
    assert not {"numba", "scipy", "fleet", "missions", "sim"} & set(r["roots"]), r["roots"]


def test_plan_on_a_cached_roadmap_imports_neither_scipy_sparse_nor_spatial(tmp_path):
    """The second ``plan`` on a world answers from the roadmap cached beside it: the components' labels
    come from the file (no scipy.sparse graph pass) and the query's nearest vertices from a scan of each
    plane (no scipy.spatial k-d tree). numba itself imports scipy and scipy.linalg (its BLAS check)."""
    world = tmp_path / "blocks.json"
    world.write_text(json.dumps({
        "version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 0.0}, "bounds": [0, 0, 0, 400, 400, 60],
        "obstacles": [{"box": [60 * i + 30, 60 * j + 30, 0, 60 * i + 60, 60 * j + 60, 20 + 5 * ((i + j) % 4)]}
                      for i in range(6) for j in range(6)]}))
    argv = ("plan", str(world), "--start=5,5,10", "--goal=395,390,12", "--json")
    first = _run_cli(*argv)
    assert first["code"] == 0 and "scipy.sparse" in first["scipy"]      # the build labels the components
    assert len(list(tmp_path.glob("blocks.json.roadmap-*.npz"))) == 1
    second = _run_cli(*argv)
    assert second["code"] == 0
    assert json.loads(second["stdout"])["path"] == json.loads(first["stdout"])["path"]
    assert not {"scipy.sparse", "scipy.spatial"} & set(second["scipy"]), second["scipy"]
    assert not {"fleet", "missions", "sim"} & set(second["roots"])


def test_world_validate_imports_the_world_model_only(tmp_path):
    world = _walled_world(tmp_path / "walled.json")
    r = _run_cli("world", "validate", str(world))
    assert r["code"] == 0 and "ok (5 obstacles" in r["stdout"]
    assert "planner" in r["roots"]
    assert not {"numba", "scipy", "fleet", "missions", "sim", "pymavlink"} & set(r["roots"]), r["roots"]
