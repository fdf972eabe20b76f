"""A small city and a relay instance for the end-to-end dispatch tests, and independent checks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from shapely.geometry import Point

from fleet import CellModel, Instance, Job
from fleet.dispatch import fleet_homes
from planner import World

WORLD = {"version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 5.0},
         "bounds": [0, 0, 0, 400, 160, 120],
         "obstacles": [{"box": [150, 60, 0, 180, 100, 50], "id": "tower"},
                       {"box": [250, 110, 0, 270, 150, 70], "id": "hall"},
                       {"polygon": [[90, 110], [120, 110], [105, 140]], "zmin": 0, "zmax": 30, "id": "church"}],
         "no_fly": []}


def small_city(tmp_path: Path):
    """(world, world path, instance, homes, specs without connection): two parcels, 4 and 3 legs."""
    world = World.from_dict(WORLD)
    path = tmp_path / "city.json"
    world.save(path)
    model = CellModel.for_world(world, 50.0, 1, depots=[[60, 80]])
    jobs = (Job("p1", (340.0, 80.0, 0.0), "depot"), Job("p2", (200.0, 135.0, 0.0), "depot"))
    instance = Instance(model, jobs, speed_mps=10.0, capacity_s=30.0)
    homes, specs = fleet_homes(world, instance)
    return world, path, instance, homes, specs


def place_parcels(d, sim) -> None:
    """Each job's parcel on its spot at the depot (``d.depot_spot``), through the simulator's control
    channel: what a depot worker does before the run flies."""
    with sim.control() as c:
        for j, job in enumerate(d.table.jobs):
            c.request("add_parcel", parcel=job.id, enu=list(d.depot_spot(j)))


def write_inputs(tmp_path: Path, instance: Instance, specs, gcs_port: int) -> dict[str, Path]:
    """The instance and vehicles files of ``skyrelay dispatch``."""
    inst = tmp_path / "instance.json"
    instance.save(inst)
    veh = tmp_path / "vehicles.json"
    veh.write_text(json.dumps([{"id": s.id, "connect": f"udpin:127.0.0.1:{gcs_port}", "sysid": s.sysid,
                                "station": s.station} for s in specs]))
    return {"instance": inst, "vehicles": veh}


def custody_by_parcel(records: list[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in records:
        out.setdefault(r["parcel"], []).append(r)
    return out


def track_points_inside_buildings(world: World, tracks: dict[str, list]) -> list[tuple[str, float, float, float]]:
    """Track samples (lat, lon, alt AMSL) that lie inside a building, by shapely, not the planner."""
    bad = []
    for vid, pts in tracks.items():
        arr = np.array([[p[1], p[2], p[3]] for p in pts], dtype=float)
        if len(arr) == 0:
            continue
        enu = world.from_geodetic(arr)
        for x, y, z in enu:
            for p in world.obstacles:
                if p.zmin <= z <= p.zmax and p.shape.contains(Point(x, y)):
                    bad.append((vid, x, y, z))
    return bad
