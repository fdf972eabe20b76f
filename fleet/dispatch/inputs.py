"""The input files of ``skyrelay dispatch``: stations (an instance or its cells), jobs, and vehicles.

* stations: an instance file (``skyrelay fleet generate``) or its ``cells`` object alone;
* jobs: an instance file, or a JSON list of ``{"id", "destination": [x, y(, z)], "depot"}`` (ENU metres);
* vehicles: a JSON list of ``{"id", "connect", "sysid", "station"}``: a pymavlink connection string, the
  MAVLink system id (1..255; 0 is the broadcast address), and the index of the home station. Ids default
  to ``drone1``, ``drone2``, ... and must be unique (the report and the database name vehicles by id).

Every malformed file or field is an :class:`~fleet.errors.InstanceError` (exit code 2) naming the file,
the entry and the field.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from fleet import input_fields as F
from fleet.errors import InstanceError
from fleet.instance import Instance
from fleet.telemetry import VehicleSpec
from planner.json_input import read_json

__all__ = ["read_instance", "read_stations", "read_vehicles"]


def read_stations(stations: str | Path) -> Instance:
    """The instance of a stations file (an instance file or its ``cells`` object), its jobs as given."""
    s = read_json(stations, InstanceError)
    if not isinstance(s, dict):
        raise InstanceError(f"{stations}: expected an instance file or a cells object")
    return Instance.from_dict(s if "cells" in s else {"cells": s}, source=str(stations), base=Path(stations).parent)


def read_instance(stations: str | Path, jobs: str | Path) -> Instance:
    """The instance of a stations file and a jobs file (see the module docstring)."""
    base = read_stations(stations)
    j = read_json(jobs, InstanceError)
    listed = j.get("jobs") if isinstance(j, dict) else j
    if not isinstance(listed, list):
        raise InstanceError(f"{jobs}: expected an instance file or a list of jobs")
    # read through the instance reader, so the jobs meet the same checks (ids unique, depots known);
    # a job of a bare list without an id is p1, p2, ... as the demo names parcels
    if not isinstance(j, dict):
        listed = [{"id": f"p{i + 1}", **job} if isinstance(job, dict) else job for i, job in enumerate(listed)]
    checked = Instance.from_dict({"cells": base.model.to_dict(), "jobs": listed}, source=str(jobs))
    return replace(base, jobs=checked.jobs, _table=None)


def read_vehicles(path: str | Path) -> list[VehicleSpec]:
    """The vehicles file (see the module docstring)."""
    data = read_json(path, InstanceError)
    if not isinstance(data, list) or not data:
        raise InstanceError(f"{path}: expected a non-empty JSON list of vehicles")
    F.items(data, f"{path}: vehicles", F.MAX_DRONES)
    out: list[VehicleSpec] = []
    seen: dict[str, int] = {}
    for i, v in enumerate(data):
        where = f"{path}: vehicles[{i}]"
        v = F.obj(v, where)
        for key in ("connect", "sysid", "station"):
            if key not in v:
                raise InstanceError(f"{where}: missing field {key!r} (needs connect, sysid and station)")
        vid = F.text(v.get("id", f"drone{i + 1}"), f"{where}.id", numbers=True)
        if vid in seen:
            raise InstanceError(f"{where}.id {vid!r} is also vehicles[{seen[vid]}]'s (ids must be unique)")
        seen[vid] = i
        connect = F.text(v["connect"], f"{where}.connect")
        if not connect.strip():
            raise InstanceError(f"{where}.connect is empty")
        out.append(VehicleSpec(vid, connect, F.integer(v["sysid"], f"{where}.sysid", 1, 255),
                               F.integer(v["station"], f"{where}.station", 0, F.MAX_STATIONS)))
    return out
