"""Orders while running (issue 11 item 6): five parcels submitted to a dispatcher that is already flying
the simulator (its own process, real UDP, a real SQLite file) are inserted into the running plan and
all delivered, each exactly once by the simulator's own custody record."""

from __future__ import annotations

import math
import threading
from dataclasses import replace

import pytest
from dispatch_fixtures import custody_by_parcel, small_city

from fleet import Job
from fleet.dispatch import Dispatcher, DispatchOptions, parcel_spot
from fleet.telemetry import VehicleSpec
from skyrelay.sim_process import SimProcess

SPEEDUP = 30.0
pytestmark = pytest.mark.timeout(300)
#: in the depot's cell (depot at (60, 80)): one leg each, which any of the cell's six drones can fly
NEW = [(85.0, 95.0), (35.0, 65.0), (80.0, 60.0), (40.0, 100.0), (60.0, 108.0)]


def test_five_orders_submitted_mid_run_are_all_delivered(tmp_path):
    world, path, instance, homes, specs = small_city(tmp_path)
    # one parcel flying when the orders come; every parcel one leg, so the test is about the orders
    # (destinations away from the depot's parcel spots, 12 m apart around (60, 80))
    instance = replace(instance, jobs=(Job("p0", (54.0, 99.0, 0.0), "depot"),), _table=None)
    stations = [tuple(world.to_geodetic([s.position])[0][:2]) for s in instance.model.stations]
    first_grab = threading.Event()

    def on_event(kind, data):
        if kind == "grabbed":
            first_grab.set()

    with SimProcess.start(homes, speedup=SPEEDUP, world_path=str(path), stations=stations) as sim:
        specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
        d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite", DispatchOptions(algorithm="fjf"),
                       on_event=on_event)
        result: dict = {}
        try:
            d.plan_schedule()
            depot = instance.model.depots[0]
            with sim.control() as c:
                for j, job in enumerate(instance.jobs):
                    c.request("add_parcel", parcel=job.id, enu=list(d.depot_spot(j)))
            runner = threading.Thread(target=lambda: result.update(report=d.run()), daemon=True)
            runner.start()
            assert first_grab.wait(120), "no grab in time"
            ids = []
            with sim.control() as c:
                for k, (x, y) in enumerate(NEW):
                    j = len(instance.jobs) + k  # the job's index once added: its spot at the depot
                    spot = parcel_spot((depot.x, depot.y, depot.z), j, DispatchOptions().pad_spacing_m, world)
                    c.request("add_parcel", parcel=f"n{k + 1}", enu=list(spot))
                    ids.append(d.submit(Job(f"n{k + 1}", (x, y, 0.0), "depot")))
            runner.join(240)
            assert not runner.is_alive()
            added = d.store.events("order-added")
        finally:
            d.stop()
            d.close()
        custody = custody_by_parcel(sim.request("custody"))
    report = result["report"]
    assert ids == [f"n{k + 1}" for k in range(5)] and [e.job for e in added] == ids
    assert report["delivered"] == 6 and report["lost"] == 0
    assert max(p["delivered_at_s"] for p in report["parcels"]) > min(e.t_s for e in added)
    for k, (x, y) in enumerate(NEW):
        finals = [c for c in custody[f"n{k + 1}"]
                  if c["action"] == "released" and math.dist((c["x"], c["y"]), (x, y)) < 3.0]
        assert len(finals) == 1
