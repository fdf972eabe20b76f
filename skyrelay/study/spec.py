"""The study file (YAML or JSON): the world, fixed settings, and the grid of parameters to sweep.

::

    world:
      city: {buildings: 50000, seed: 1}     # a generated city (planner.citygen), or: file: city.json
      region: [-800, -800, 800, 800]        # optional crop, ENU metres (xmin, ymin, xmax, ymax)
    legs: planned            # planned through the world (default) or euclidean (straight lines)
    speed: 10                # cruise speed, m/s
    altitude: 30             # cruise altitude of planned legs, m
    capacity: null           # flight time of a full charge, s (default: the cell perimeter at speed)
    scheduler_params: {generations: 40, population: 30}   # for ga / ga-ls / pso
    grid:                    # every combination is one row of results.csv
      k: [1, 2, 4]           # drones per station
      cell_side: [250, 400]  # hexagon side, m
      charge_rate: [1.0]     # flight time regained per second at home
      parcels: [20]          # jobs
      scheduler: [fjf, ga]   # fcfs, fjf, pso, ga, ga-ls
      seed: [0, 1]           # job destinations and the scheduler's search
      deadline: [900]        # s after a parcel's release for it to count as on time
    fly: {points: 2, speedup: 20, wall_s: 600}   # optional: fly the first 2 scheduled points in the
                             # simulator at 20x, each bounded by 600 s of wall clock (skyrelay.study.fly)

An axis may be a single value instead of a list. Paths are relative to the study file. Every problem
is a :class:`StudyError` naming the file and the field (exit 2).
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fleet import ALGORITHMS

__all__ = ["StudyError", "StudySpec", "Point", "load_spec", "parse_spec", "AXES"]

AXES = ("k", "cell_side", "charge_rate", "parcels", "scheduler", "seed", "deadline")
_DEFAULTS: dict[str, list[Any]] = {"k": [1], "cell_side": [300.0], "charge_rate": [1.0], "parcels": [20],
                                   "scheduler": ["fjf"], "seed": [0], "deadline": [900.0]}
_TOP = {"world", "grid", "legs", "speed", "altitude", "capacity", "scheduler_params", "name", "fly"}
_FLY = {"points": 1, "speedup": 20.0, "wall_s": 600.0}


class StudyError(ValueError):
    """A study file that cannot be run as written."""

    exit_code = 2


@dataclass(frozen=True)
class Point:
    """One combination of the grid."""

    k: int
    cell_side: float
    charge_rate: float
    parcels: int
    scheduler: str
    seed: int
    deadline: float

    def as_dict(self) -> dict[str, Any]:
        return {a: getattr(self, a) for a in AXES}


@dataclass(frozen=True)
class StudySpec:
    """A parsed study file; :meth:`points` lists the grid in a fixed order (axes as in :data:`AXES`)."""

    world: dict[str, Any]
    base: Path
    grid: dict[str, tuple[Any, ...]]
    legs: str = "planned"
    speed: float = 10.0
    altitude: float | None = 30.0
    capacity: float | None = None
    scheduler_params: dict[str, Any] = field(default_factory=dict)
    name: str = "study"
    #: None, or {"points": N, "speedup": X, "wall_s": S}: fly the first N scheduled points
    fly: dict[str, Any] | None = None

    def points(self) -> list[Point]:
        return [Point(*combo) for combo in itertools.product(*(self.grid[a] for a in AXES))]


def load_spec(path: str | Path) -> StudySpec:
    """Read a study file (``.yaml``/``.yml`` as YAML, anything else as JSON)."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    if path.suffix.lower() in (".yaml", ".yml"):
        import yaml

        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise StudyError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise StudyError(f"{path}: bad JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    return parse_spec(data, str(path), path.parent)


def parse_spec(data: Any, source: str = "<study>", base: Path | None = None) -> StudySpec:
    if not isinstance(data, dict):
        raise StudyError(f"{source}: a study is an object with world and grid")
    unknown = set(data) - _TOP
    if unknown:
        raise StudyError(f"{source}: unknown field(s) {sorted(unknown)}")
    world = _world(data.get("world"), source)
    grid_in = data.get("grid", {})
    if not isinstance(grid_in, dict):
        raise StudyError(f"{source}: grid must be an object of axes ({', '.join(AXES)})")
    bad = set(grid_in) - set(AXES)
    if bad:
        raise StudyError(f"{source}: grid: unknown axis/axes {sorted(bad)} (known: {', '.join(AXES)})")
    grid = {a: _axis(grid_in.get(a, _DEFAULTS[a]), a, source) for a in AXES}
    legs = data.get("legs", "planned")
    if legs not in ("planned", "euclidean"):
        raise StudyError(f"{source}: legs must be 'planned' or 'euclidean', got {legs!r}")
    params = data.get("scheduler_params", {}) or {}
    if not isinstance(params, dict):
        raise StudyError(f"{source}: scheduler_params must be an object")
    altitude = data.get("altitude", 30.0)
    capacity = data.get("capacity")
    return StudySpec(world, base or Path("."), grid, legs, _positive(data.get("speed", 10.0), "speed", source),
                     None if altitude is None else _positive(altitude, "altitude", source),
                     None if capacity is None else _positive(capacity, "capacity", source), dict(params),
                     str(data.get("name", "study")), _fly(data.get("fly"), source))


def _fly(f: Any, source: str) -> dict[str, Any] | None:
    if f is None or f is False:
        return None
    if not isinstance(f, dict) or set(f) - set(_FLY):
        raise StudyError(f"{source}: fly must be an object with points, speedup, wall_s")
    out = {**_FLY, **f}
    if not isinstance(out["points"], int) or isinstance(out["points"], bool) or out["points"] < 0:
        raise StudyError(f"{source}: fly.points must be a whole number >= 0, got {out['points']!r}")
    out["speedup"] = _positive(out["speedup"], "fly.speedup", source)
    out["wall_s"] = _positive(out["wall_s"], "fly.wall_s", source)
    return out


def _world(w: Any, source: str) -> dict[str, Any]:
    if not isinstance(w, dict) or ("file" in w) == ("city" in w):
        raise StudyError(f"{source}: world needs exactly one of file: PATH or city: {{buildings: N, seed: S}}")
    unknown = set(w) - {"file", "city", "region"}
    if unknown:
        raise StudyError(f"{source}: world: unknown field(s) {sorted(unknown)}")
    if "city" in w:
        c = w["city"]
        if not isinstance(c, dict) or not isinstance(c.get("buildings"), int) or c["buildings"] < 1:
            raise StudyError(f"{source}: world.city needs buildings: N (a whole number >= 1)")
        if not isinstance(c.get("seed", 0), int):
            raise StudyError(f"{source}: world.city.seed must be a whole number")
    if "region" in w:
        r = w["region"]
        if (not isinstance(r, list) or len(r) != 4 or not all(_is_num(v) for v in r)
                or not (r[2] > r[0] and r[3] > r[1])):
            raise StudyError(f"{source}: world.region must be [xmin, ymin, xmax, ymax] in metres with max > min")
    return dict(w)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _positive(v: Any, name: str, source: str) -> float:
    if not _is_num(v) or v <= 0:
        raise StudyError(f"{source}: {name} must be a number > 0, got {v!r}")
    return float(v)


def _axis(values: Any, axis: str, source: str) -> tuple[Any, ...]:
    vals = values if isinstance(values, list) else [values]
    if not vals:
        raise StudyError(f"{source}: grid.{axis} is empty")
    out = []
    for i, v in enumerate(vals):
        where = f"{source}: grid.{axis}[{i}]"
        if axis == "scheduler":
            if v not in ALGORITHMS:
                raise StudyError(f"{where}: scheduler {v!r} is not one of {', '.join(ALGORITHMS)}")
            out.append(str(v))
        elif axis in ("k", "parcels", "seed"):
            if not isinstance(v, int) or isinstance(v, bool) or v < (1 if axis == "k" else 0):
                raise StudyError(f"{where}: {axis} must be a whole number >= {1 if axis == 'k' else 0}, got {v!r}")
            out.append(int(v))
        else:
            out.append(_positive(v, f"grid.{axis}[{i}]", source))
    if len(set(out)) != len(out):
        raise StudyError(f"{source}: grid.{axis} lists a value twice")
    return tuple(out)
