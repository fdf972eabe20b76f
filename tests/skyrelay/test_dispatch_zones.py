"""Published zones flown around: ``skyrelay world import-zones`` turns ``data/uas-zones-helsinki.json``
(ED-269) into no-fly entries with time windows, and a dispatch over a small city at the Helsinki world's
origin, started on a Saturday morning, keeps the vehicles' own tracks out of every zone in force: the
weekend zone (a weekly schedule) and the permanent circle; the zone of a past week is never applied."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from dispatch_fixtures import WORLD, place_parcels
from shapely.geometry import LineString, Point

from fleet import CellModel, Instance, Job
from fleet.dispatch import Dispatcher, DispatchOptions, fleet_homes
from fleet.telemetry import VehicleSpec
from planner import World
from planner.time_windows import in_force, parse_rfc3339
from skyrelay.cli import main
from skyrelay.sim_process import SimProcess

DATA = Path(__file__).resolve().parents[2] / "data"
SPEEDUP = 60.0
START = "2027-06-05T10:00:00Z"  # a Saturday: the weekend zone HEL-WKD is in force 08:00-20:00Z
pytestmark = pytest.mark.timeout(300)


def _zoned_city(tmp_path: Path, capsys) -> World:
    """The fixtures' small city moved to the Helsinki world's origin, with the test zones imported."""
    helsinki = json.loads((DATA / "helsinki.json").read_text())
    base = tmp_path / "base.json"
    base.write_text(json.dumps({**WORLD, "origin": helsinki["origin"]}))
    out = tmp_path / "zoned.json"
    assert main(["world", "import-zones", str(base), str(DATA / "uas-zones-helsinki.json"), "-o", str(out),
                 "--from", "2027-06-05T00:00:00Z"]) == 0
    err = capsys.readouterr().err
    assert "skipped  features[2] HEL-CND: CONDITIONAL" in err and "skipped  features[5] HEL-FRE: NO_RESTRICTION" in err
    assert "HEL-PRO: wholly outside the world's bounds" in err  # over Helsinki, not over this small part of it
    return World.load(out)


def test_dispatch_flies_around_the_imported_zones_in_force(tmp_path, capsys):
    world = _zoned_city(tmp_path, capsys)
    zones = {z.id: z for z in world.no_fly}
    assert set(zones) == {"HEL-AUT", "HEL-WKD", "HEL-OLD"}
    start = parse_rfc3339(START, "start")
    assert in_force(zones["HEL-WKD"].windows, start) and not in_force(zones["HEL-OLD"].windows, start)
    assert not zones["HEL-AUT"].windows  # permanent
    model = CellModel.for_world(world, 100.0, 1, depots=[[60, 80]])
    jobs = (Job("p1", (340.0, 80.0, 0.0), "depot"), Job("p2", (200.0, 135.0, 0.0), "depot"))
    instance = Instance(model, jobs, speed_mps=10.0, capacity_s=60.0)
    table = instance.table()
    weekend = zones["HEL-WKD"].shape
    straight = [LineString([o.pickup[:2], o.dropoff[:2]]) for o in table.operations]
    assert any(s.intersects(weekend) for s in straight)  # the zone is in the way of a leg: it must be avoided
    homes, specs = fleet_homes(world, instance)
    stations = [tuple(world.to_geodetic([s.position])[0][:2]) for s in instance.model.stations]
    path = tmp_path / "city.json"
    world.save(path)
    with SimProcess.start(homes, speedup=SPEEDUP, world_path=str(path), stations=stations) as sim:
        specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
        d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite",
                       DispatchOptions(algorithm="fjf", start_unix_s=start))
        try:
            d.plan_schedule()
            place_parcels(d, sim)
            report = d.run()
            tracks = d.store.tracks()
            added = d.store.events("no-fly-added")
            lifted = d.store.events("no-fly-lifted")
            epoch = d.store.meta()["zones_epoch_unix_s"]
        finally:
            d.close()
    assert report["delivered"] == 2
    assert [e.data["zone"]["id"] for e in added] == ["HEL-WKD"] and not lifted  # HEL-OLD's week is over
    flown = 0
    for vid, samples in tracks.items():
        if not samples:
            continue
        enu = world.from_geodetic(np.array([[p[1], p[2], p[3]] for p in samples]))
        for (t_s, *_), (x, y, z) in zip(samples, enu, strict=True):
            for zone in (zones["HEL-WKD"], zones["HEL-AUT"]):
                assert in_force(zone.windows, epoch + t_s)  # the whole run lies in the weekend window
                inside = zone.zmin <= z <= zone.zmax and zone.shape.contains(Point(x, y))
                assert not inside, f"{vid} at t {t_s:.1f} s in {zone.id} at ({x:.1f}, {y:.1f}, {z:.1f})"
        flown += len(samples)
    assert flown > 50
