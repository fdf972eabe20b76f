"""End to end on ArduCopter: the dispatcher flies the relay instance of ``test_dispatch_e2e`` on the
simulator's ArduPilot personality (``skyrelay sim --autopilot ardupilot``, its own process, real UDP on
127.0.0.1): each leg started in GUIDED, armed, switched to AUTO and started with MAV_CMD_MISSION_START,
followed by ArduCopter's mode numbers (AUTO, RTL, LAND meanings through ``missions.modes``), and every
parcel delivered, checked against the simulator's own custody record."""

from __future__ import annotations

import pytest
from dispatch_fixtures import custody_by_parcel, place_parcels, small_city
from test_dispatch_e2e import _check_chain

from fleet.dispatch import Dispatcher, DispatchOptions
from fleet.telemetry import VehicleSpec
from skyrelay.sim_process import SimProcess

SPEEDUP = 80.0
pytestmark = pytest.mark.timeout(300)


def test_every_parcel_relayed_and_delivered_on_arducopter(tmp_path):
    world, path, instance, homes, specs = small_city(tmp_path)
    stations = [tuple(world.to_geodetic([s.position])[0][:2]) for s in instance.model.stations]
    sim = SimProcess.start(homes, speedup=SPEEDUP, world_path=str(path), stations=stations,
                           extra=["--autopilot", "ardupilot"])
    specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
    with sim:
        d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite", DispatchOptions(algorithm="fjf"))
        try:
            d.plan_schedule()
            place_parcels(d, sim)
            report = d.run()
            assert {d.links.client(s.id).profile(s.sysid).name for s in specs} == {"ArduPilot"}
        finally:
            d.close()
        custody = custody_by_parcel(sim.request("custody"))
        events = [e["text"] for e in sim.request("events", since=0)]
    assert report["delivered"] == 2 and report["lost"] == 0 and report["failures"] == []
    legs = {p: int(instance.table().count[j]) for j, p in enumerate(("p1", "p2"))}
    for job in instance.jobs:
        _check_chain(custody[job.id], job.destination, legs[job.id])
    assert len(report["legs"]) == sum(legs.values())
    # it spoke ArduCopter: armed in GUIDED (never refused in AUTO), missions started by MISSION_START
    assert any(e == "Arming motors" for e in events) and not any("not armable" in e for e in events)
    assert not any("crash" in e for e in events)
