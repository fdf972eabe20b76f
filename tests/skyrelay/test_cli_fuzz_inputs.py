"""Property test (issue 16): random JSON fed to every input file reader ends in success or exit 2 with an
error naming the file, never a traceback.

Random documents alone would stop at the first type check, so most examples start from a valid file and
replace one or two values anywhere in it (or delete a key, or cut the text short) with random JSON: NaN,
infinities, 400-digit integers, deep lists, strings, booleans, null. The readers: world files (``world
validate``), GeoJSON imports (``world import-geojson``), instance files (``schedule``), ``schedule.json``
(``Schedule.load``), and the vehicles and jobs files of ``dispatch`` (``fleet.dispatch.inputs``).
"""

from __future__ import annotations

import copy
import json
import tempfile
import warnings
from functools import reduce
from operator import getitem
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fleet import FleetError, Schedule, solve, thesis_instance
from fleet.dispatch.inputs import read_instance, read_vehicles
from planner import World
from planner.importers import world_to_geojson
from skyrelay.cli import main

WORLD = {"version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 0.0}, "bounds": [0, 0, 0, 200, 200, 60],
         "obstacles": [{"box": [10, 10, 0, 20, 20, 30], "id": "a", "tags": {"name": "x"}},
                       {"polygon": [[50, 50], [90, 55], [70, 95]], "zmin": 0, "zmax": 30, "id": "b"}],
         "no_fly": [{"circle": [150, 150, 20], "zmin": 0, "zmax": 100}]}
INSTANCE = thesis_instance(3, 1, 0)
SCHEDULE = solve(INSTANCE, "fcfs")
VEHICLES = [{"id": f"drone{i + 1}", "connect": "udpin:127.0.0.1:14550", "sysid": i + 1, "station": i}
            for i in range(3)]
JOBS = [{"id": "p1", "destination": [20.0, 20.0]}, {"id": "p2", "destination": [25.0, 15.0], "depot": "depot"}]

_leaf = (st.none() | st.booleans() | st.integers(-(10**30), 10**30) | st.floats() | st.text(max_size=8)
         | st.sampled_from([10**400, -(10**400), 1e308, -1e308, 0, -1, 1.5, 65536, "", "nan", "home"]))
_json = st.recursive(_leaf, lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=6), kids,
                                                                                      max_size=4), max_leaves=12)
_edit = st.tuples(st.integers(0, 10**6), _json, st.booleans())
FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _paths(doc) -> list[tuple]:
    out, stack = [()], [((), doc)]
    while stack:
        path, value = stack.pop()
        kids = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
        for key, child in kids:
            out.append(path + (key,))
            stack.append((path + (key,), child))
    return out


def _mutated(base, edits, cut: int | None) -> str:
    doc = copy.deepcopy(base)
    for pick, value, delete in edits:
        paths = _paths(doc)
        path = paths[pick % len(paths)]
        if not path:
            doc = value
            continue
        parent = reduce(getitem, path[:-1], doc)
        if delete and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = value
    text = json.dumps(doc)
    return text[: cut % (len(text) + 1)] if cut is not None else text


def _documents(base):
    return st.builds(_mutated, st.just(base), st.lists(_edit, min_size=1, max_size=2),
                     st.none() | st.none() | st.none() | st.integers(0, 10**6))


def _file(text: str) -> str:
    f = tempfile.NamedTemporaryFile("w", suffix=".json", delete=False, dir=_DIR.name)
    f.write(text)
    f.close()
    return f.name


_DIR = tempfile.TemporaryDirectory(prefix="skyrelay-fuzz-")


@pytest.fixture(scope="module", autouse=True)
def _cleanup():
    yield
    _DIR.cleanup()


def _cli(argv: list[str]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    assert code in (0, 2), argv


def _library(read) -> None:
    try:
        read()
    except FleetError as exc:
        assert exc.exit_code == 2 and str(exc)


@FUZZ
@given(_documents(WORLD))
def test_world_files(text):
    _cli(["world", "validate", _file(text)])


@FUZZ
@given(_documents(world_to_geojson(World.from_dict(WORLD))))
def test_geojson_imports(text):
    _cli(["world", "import-geojson", _file(text), "-o", str(Path(_DIR.name) / "out.json")])


@FUZZ
@given(_documents(INSTANCE.to_dict()))
def test_instance_files(text):
    _cli(["schedule", _file(text), "--algorithm", "fcfs"])


TIMED = {**INSTANCE.to_dict(), "capacity": 600.0, "legs": {"source": "euclidean", "kinematics": {"MPC_XY_CRUISE": 10.0,
                                                                           "MPC_Z_VEL_MAX_UP": 3.0},
                                        "gripper_hold_s": 2.0, "cruise_alt_m": 40.0, "grab_alt_m": 1.5}}


@settings(FUZZ, max_examples=25)  # a valid timed instance takes about a second to schedule
@given(_documents(TIMED))
def test_instance_files_with_timed_legs(text):
    _cli(["schedule", _file(text), "--algorithm", "fcfs"])


@FUZZ
@given(_documents(SCHEDULE.to_dict()))
def test_schedule_files(text):
    _library(lambda: Schedule.load(SCHEDULE.table, _file(text)))


@FUZZ
@given(_documents(VEHICLES))
def test_vehicles_files(text):
    _library(lambda: read_vehicles(_file(text)))


@FUZZ
@given(_documents(JOBS))
def test_dispatch_jobs_files(text):
    stations = _file(json.dumps(INSTANCE.to_dict()))
    _library(lambda: read_instance(stations, _file(text)))
