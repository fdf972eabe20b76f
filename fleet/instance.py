"""A delivery instance (cells, stations, drones, jobs, battery and speed) and its JSON file.

Instance file (JSON, version 1)::

    {"version": 1, "kind": "skyrelay-instance",
     "speed": 1.0,            # cruise speed, m/s
     "capacity": 30.0,        # flight time of a full charge, s
     "charge_rate": 1.0,      # flight time regained per second at home
     "handoff": "home",       # when a job's next leg may start: "home" or "dropped" (see fleet.decoder)
     "charge_while_idle": true,   # false: charge only in the wait before a flight that needs it
     "legs": {"source": "euclidean"},   # or {"source": "planner", "world": "city.json", "altitude": 30}
                              # timed (fleet.legs) with "kinematics": {PX4 name: value}, and optionally
                              # "gripper_hold_s", "cruise_alt_m" (40), "grab_alt_m" (1.5)
     "cells": {...},          # fleet.cells.CellModel.to_dict(): side_m, origin, region, cells, stations, depots
     "jobs": [{"id": "j0", "destination": [x, y], "priority": 0, "depot": "depot", "release": 0.0}],
     "world": "city.json"}     # optional: the world the cells were laid over (for maps), as "legs"

Units: metres (ENU), seconds. A ``"planner"`` legs source loads its world relative to the instance file.

The thesis' experiment (:func:`thesis_instance`): :meth:`CellModel.thesis`, speed 1, capacity 30 (the cell
perimeter), charge rate 1 (a full recharge takes as long as a full flight), jobs uniform over the cells
(never on a station or the depot), handoff "home".
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fleet import input_fields as F
from fleet.cells import CellModel
from fleet.errors import InstanceError
from fleet.jobs import Job, OperationTable, build_operations
from fleet.legs import EuclideanLegs, LegSource, PathLegs
from planner.json_input import read_json

__all__ = ["Instance", "thesis_instance", "random_jobs", "world_instance"]


@dataclass
class Instance:
    """Everything a scheduler needs; :meth:`table` builds (once) the routes and operations."""

    model: CellModel
    jobs: tuple[Job, ...]
    speed_mps: float = 1.0
    capacity_s: float = 30.0
    charge_rate: float = 1.0
    handoff: str = "home"
    legs: LegSource | None = None
    world_path: str | None = None
    charge_while_idle: bool = True
    _table: OperationTable | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.handoff not in ("home", "dropped"):
            raise InstanceError(f"handoff must be 'home' or 'dropped', got {self.handoff!r}")
        if self.legs is None:
            self.legs = EuclideanLegs(self.speed_mps)

    def table(self) -> OperationTable:
        if self._table is None:
            self._table = build_operations(self.model, self.jobs, self.legs, self.capacity_s, self.charge_rate)
        return self._table

    # ---- JSON -----------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        describe = getattr(self.legs, "describe", None)
        return {
            "version": 1, "kind": "skyrelay-instance",
            "speed": self.speed_mps, "capacity": self.capacity_s, "charge_rate": self.charge_rate,
            "handoff": self.handoff,
            "charge_while_idle": self.charge_while_idle,
            "legs": describe() if describe else {"source": "euclidean"},
            "cells": self.model.to_dict(),
            "jobs": [{"id": j.id, "destination": list(j.destination), "priority": j.priority, "depot": j.depot,
                      "release": j.release_s} for j in self.jobs],
            **({"world": self.world_path} if self.world_path else {}),
        }

    def load_world(self, base: Path | None = None):
        """The world named by ``world_path`` (relative to ``base``), or None."""
        if not self.world_path:
            return None
        from planner.world import World

        path = Path(self.world_path)
        return World.load(base / path if base is not None and not path.is_absolute() else path)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1) + "\n", encoding="utf-8")

    @classmethod
    def load(cls, path: str | Path) -> Instance:
        """Read an instance file; anything malformed raises :class:`InstanceError` naming the file and field."""
        return cls.from_dict(read_json(path, InstanceError), source=str(path), base=Path(path).parent)

    @classmethod
    def from_dict(cls, data: Any, source: str = "<instance>", base: Path | None = None) -> Instance:
        if not isinstance(data, dict) or data.get("kind", "skyrelay-instance") != "skyrelay-instance":
            raise InstanceError(f"{source}: not a skyrelay instance (expected an object with kind "
                                f"'skyrelay-instance')")
        if data.get("version", 1) != 1:
            raise InstanceError(f"{source}: version {F.show(data.get('version'))} is not supported (expected 1)")
        if "cells" not in data:
            raise InstanceError(f"{source}: missing field 'cells'")
        model = CellModel.from_dict(data["cells"], source)
        speed = _positive(data, "speed", 1.0, source)
        jobs = tuple(_job(j, i, source) for i, j in enumerate(F.items(data.get("jobs", []), f"{source}: jobs",
                                                                       F.MAX_JOBS)))
        seen: dict[str, int] = {}
        for i, j in enumerate(jobs):
            if j.id in seen:
                raise InstanceError(f"{source}: jobs[{i}].id {j.id!r} is also jobs[{seen[j.id]}]'s (ids must be "
                                    "unique: a schedule names operations by job id)")
            seen[j.id] = i
        depots = {d.id for d in model.depots}
        for i, j in enumerate(jobs):
            if j.depot not in depots:
                raise InstanceError(f"{source}: jobs[{i}].depot {j.depot!r} is not a depot of the cells "
                                    f"({', '.join(sorted(depots)) or 'none'})")
        legs_spec = data.get("legs", {"source": "euclidean"})
        _check_legs(legs_spec, source)
        legs = _legs_from(legs_spec, speed, source, base)
        world = data.get("world")
        if world is not None:
            world = F.text(world, f"{source}: world")
        handoff = F.text(data.get("handoff", "home"), f"{source}: handoff")
        idle = data.get("charge_while_idle", True)
        if not isinstance(idle, bool):
            raise InstanceError(f"{source}: charge_while_idle must be true or false, got {F.show(idle)}")
        return cls(model, jobs, speed, _positive(data, "capacity", 30.0, source),
                   _positive(data, "charge_rate", 1.0, source), handoff, legs, world, idle)


def _job(j: Any, i: int, source: str) -> Job:
    where = f"{source}: jobs[{i}]"
    j = F.obj(j, where)
    dest = j.get("destination")
    if not isinstance(dest, list) or len(dest) not in (2, 3):
        raise InstanceError(f"{where}.destination must be [x, y] or [x, y, z] in metres, got {F.show(dest)}")
    xyz = [F.number(v, f"{where}.destination[{k}]") for k, v in enumerate(dest)] + [0.0]
    return Job(F.text(j.get("id", f"j{i}"), f"{where}.id", numbers=True), (xyz[0], xyz[1], xyz[2]),
               F.text(j.get("depot", "depot"), f"{where}.depot"), F.integer(j.get("priority", 0), f"{where}.priority",
                                                                           0, 1_000_000),
               F.number(j.get("release", 0.0), f"{where}.release", 0.0, 1e9))


def _check_legs(spec: Any, source: str) -> None:
    """The fields of a ``legs`` object that :func:`_legs_from` uses as they are: a world name, an altitude,
    and the timed legs' kinematics (PX4 parameters: each a finite number in 0..1e6; a file that says
    ``NaN`` or a 400-digit number is wrong, not a request for the default) and heights and hold."""
    if not isinstance(spec, dict):
        return
    if spec.get("source") == "planner":
        if "world" in spec:
            F.text(spec["world"], f"{source}: legs.world")
        if spec.get("altitude") is not None:
            F.number(spec["altitude"], f"{source}: legs.altitude", 0.0, 1e5)
    if isinstance(spec.get("kinematics"), dict):
        for name, value in spec["kinematics"].items():
            F.number(value, f"{source}: legs.kinematics.{name}", 0.0, 1e6)
    for key, hi in (("gripper_hold_s", 3600.0), ("cruise_alt_m", 1e4), ("grab_alt_m", 1e4)):
        if key in spec:
            F.number(spec[key], f"{source}: legs.{key}", 0.0, hi)


def _positive(data: dict, key: str, default: float, source: str) -> float:
    v = F.number(data.get(key, default), f"{source}: {key}", 0.0, 1e9)
    if not v > 0:
        raise InstanceError(f"{source}: {key} must be > 0, got {v}")
    return v


def _legs_from(spec: Any, speed: float, source: str, base: Path | None) -> LegSource:
    kind = spec.get("source", "euclidean") if isinstance(spec, dict) else None
    timing = _timing_from(spec, source) if isinstance(spec, dict) else {}
    if kind == "euclidean":
        return EuclideanLegs(speed, **timing)
    if kind == "planner":
        from planner.world import World

        if "world" not in spec:
            raise InstanceError(f"{source}: legs: a planner source needs 'world'")
        wpath = Path(spec["world"])
        if base is not None and not wpath.is_absolute():
            wpath = base / wpath
        return PathLegs(World.load(wpath), speed, spec.get("altitude"), world_path=str(spec["world"]), **timing)
    raise InstanceError(f"{source}: legs: source must be 'euclidean' or 'planner', got {kind!r}")


def _timing_from(spec: dict, source: str) -> dict[str, Any]:
    """Timed legs (fleet.legs): ``"kinematics"`` {PX4 name: value}, ``gripper_hold_s``, ``cruise_alt_m``,
    ``grab_alt_m``; none of them: the thesis' untimed legs."""
    if "kinematics" not in spec:
        return {}
    from dataclasses import replace

    from planner.kinematics import Kinematics

    params = spec["kinematics"]
    if not isinstance(params, dict):
        raise InstanceError(f"{source}: legs: 'kinematics' must be an object of PX4 parameters")
    try:
        kin = Kinematics.from_params(params)
        if "gripper_hold_s" in spec:
            kin = replace(kin, gripper_hold_s=float(spec["gripper_hold_s"]))
        return {"kinematics": kin, "cruise_alt_m": float(spec.get("cruise_alt_m", 40.0)),
                "grab_alt_m": float(spec.get("grab_alt_m", 1.5))}
    except (TypeError, ValueError) as exc:
        raise InstanceError(f"{source}: legs: {exc}") from None


def random_jobs(model: CellModel, n: int, rng: np.random.Generator, prefix: str = "j",
                express: float = 0.0) -> tuple[Job, ...]:
    """``n`` jobs with destinations uniform over the model's region, inside its cells and never on a
    station or the depot (the thesis' rule); a share ``express`` of them get priority 1."""
    xmin, ymin, xmax, ymax = model.region
    taken = [s.xy for s in model.stations] + [d.xy for d in model.depots]
    jobs: list[Job] = []
    for _ in range(1000 * max(n, 1)):
        if len(jobs) == n:
            break
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if model.cell_at((x, y)) is None or any(math.hypot(x - a, y - b) < 1e-6 for a, b in taken):
            continue
        pri = 1 if express > 0 and rng.random() < express else 0
        jobs.append(Job(f"{prefix}{len(jobs)}", (float(x), float(y), 0.0), model.depots[0].id, pri))
    if len(jobs) < n:
        raise InstanceError(f"could only place {len(jobs)} of {n} job destinations inside the cells")
    return tuple(jobs)


def thesis_instance(n_jobs: int, k: int, seed: int = 0, handoff: str = "home",
                    charge_while_idle: bool = True) -> Instance:
    """The thesis' experiment (module docstring) with ``n_jobs`` random jobs and ``k`` drones a station."""
    model = CellModel.thesis(k)
    jobs = random_jobs(model, n_jobs, np.random.default_rng(seed))
    return Instance(model, jobs, 1.0, 30.0, 1.0, handoff, charge_while_idle=charge_while_idle)


def world_instance(world, world_path: str | None, side_m: float, n_jobs: int, k: int, seed: int = 0,
                   speed_mps: float = 10.0, capacity_s: float | None = None, charge_rate: float = 1.0,
                   planned: bool = False, altitude_m: float | None = None,
                   placement: str = "ground", kinematics=None, cruise_alt_m: float = 40.0) -> Instance:
    """An instance over a world's bounds: cells of ``side_m``, ``capacity`` defaulting to the perimeter
    at ``speed`` (s), jobs uniform over the cells outside buildings; legs straight or ``planned``, timed
    take-off to disarm at ``cruise_alt_m`` when ``kinematics`` (:class:`planner.kinematics.Kinematics`)
    is given (:mod:`fleet.legs`)."""
    from shapely.geometry import Point

    model = CellModel.for_world(world, side_m, k, placement=placement)
    capacity = capacity_s if capacity_s is not None else 6.0 * side_m / speed_mps
    rng = np.random.default_rng(seed)
    shapes = [p.shape for p in world.prisms]
    jobs: list[Job] = []
    for _ in range(100):
        for j in random_jobs(model, n_jobs, rng, prefix="c"):
            pt = Point(j.destination[0], j.destination[1])
            if not any(s.contains(pt) for s in shapes):
                jobs.append(Job(f"j{len(jobs)}", j.destination, j.depot))
            if len(jobs) == n_jobs:
                break
        if len(jobs) == n_jobs:
            break
    timing: dict[str, Any] = {} if kinematics is None else {"kinematics": kinematics, "cruise_alt_m": cruise_alt_m}
    legs = (PathLegs(world, speed_mps, altitude_m, world_path=world_path, **timing) if planned
            else EuclideanLegs(speed_mps, **timing) if timing else None)
    return Instance(model, tuple(jobs), speed_mps, capacity, charge_rate, "home", legs, world_path)
