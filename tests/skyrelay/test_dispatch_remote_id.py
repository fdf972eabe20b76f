"""End to end: a vehicle whose Remote ID module has failed (the simulator's fault ``remote_id_failure``,
its own process, real UDP) is refused its leg by the dispatcher, with the reason, and never armed; the
others fly, and every vehicle heard the operation's OPEN_DRONE_ID_SYSTEM and OPERATOR_ID."""

from __future__ import annotations

import pytest
from dispatch_fixtures import place_parcels, small_city

from fleet.dispatch import Dispatcher, DispatchOptions
from fleet.dispatch.options import assign_vehicles
from fleet.telemetry import VehicleSpec
from skyrelay.sim_process import SimProcess

SPEEDUP = 60.0
pytestmark = pytest.mark.timeout(300)


def test_a_vehicle_with_remote_id_failed_is_refused_its_leg(tmp_path):
    world, path, instance, homes, specs = small_city(tmp_path)
    stations = [tuple(world.to_geodetic([s.position])[0][:2]) for s in instance.model.stations]
    sim = SimProcess.start(homes, speedup=SPEEDUP, world_path=str(path), stations=stations)
    specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
    with sim:
        d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite",
                       DispatchOptions(algorithm="fjf", operator_id="FIN87astrdge12k8"))
        try:
            d.plan_schedule()
            first = next(so for so in d.schedule.operations if d.table.jobs[so.job].id == "p1" and so.index == 0)
            failed = assign_vehicles(instance, specs)[first.drone]
            sim.request("faults", vehicle=failed.sysid - 1, remote_id_failure=True)
            place_parcels(d, sim)
            report = d.run()
        finally:
            d.close()
        events = sim.request("events", since=0)
        heard = [sim.request("state", vehicle=s.sysid - 1)["remote_id"] for s in specs]
    refused = [f for f in report["failures"] if f["kind"] == "remote-id"]
    assert [(f["vehicle"], f["detail"]) for f in refused] == [
        (failed.id, "leg p1.0 refused: Remote ID module not ready: transmitter failure")]
    assert not any(e["sysid"] == failed.sysid and e["text"] == "armed" for e in events)  # never armed
    assert any(e["text"] == "armed" for e in events)  # the others flew
    assert next(p for p in report["parcels"] if p["id"] == "p2")["status"] == "delivered"
    depot = world.to_geodetic([[60.0, 80.0, 0.0]])[0]
    for rid in heard:  # the ground's Remote ID, as each vehicle got it
        assert rid["operator_id"] == "FIN87astrdge12k8"
        assert rid["operator"] is not None and abs(rid["operator"][0] - depot[0]) < 1e-6
    assert [rid["healthy"] for rid in heard].count(False) == 1
