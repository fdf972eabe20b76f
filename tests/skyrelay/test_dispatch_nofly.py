"""A no-fly zone that appears across a flight under way: the flight is re-planned from where the
vehicle is, re-uploaded, flown around the zone (by its own telemetry), and the parcel still arrives; on
PX4 and on ArduCopter vehicles (which hold while the new mission is written, then restart it)."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from dispatch_fixtures import place_parcels, small_city
from shapely.geometry import LineString, Point

from fleet.dispatch import Dispatcher, DispatchOptions
from fleet.telemetry import VehicleSpec
from planner import Prism
from skyrelay.sim_process import SimProcess

SPEEDUP = 60.0
pytestmark = pytest.mark.timeout(300)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_new_no_fly_zone_replans_the_flight_under_way(tmp_path, autopilot):
    world, path, instance, homes, specs = small_city(tmp_path)
    stations = [tuple(world.to_geodetic([s.position])[0][:2]) for s in instance.model.stations]
    added: dict = {}
    table = instance.table()
    op = int(table.first[0]) + 1  # p1's second leg: from its first station to the next one

    with SimProcess.start(homes, speedup=SPEEDUP, world_path=str(path), stations=stations,
                          extra=["--autopilot", autopilot]) as sim:
        specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
        holder: dict = {}

        def on_event(kind, data):
            if kind == "grabbed" and data["job"] == "p1" and data["index"] == 1 and not added:
                d = holder["d"]
                a, b = np.array(d.pickup(op)[:2]), np.array(d.dropoff(op)[:2])
                mid, along = (a + b) / 2, (b - a) / np.linalg.norm(b - a)
                side = np.array([-along[1], along[0]])
                corners = [mid - 6 * along - 15 * side, mid + 6 * along - 15 * side,
                           mid + 6 * along + 15 * side, mid - 6 * along + 15 * side]
                zone = Prism.polygon([tuple(c) for c in corners], 0.0, 120.0, id="pop-up")
                added.update(zone=zone, vehicle=data["vehicle"], t_s=data["t_s"])
                threading.Thread(target=lambda: added.update(hit=d.add_no_fly(zone))).start()

        d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite", DispatchOptions(algorithm="fjf"),
                       on_event=on_event)
        holder["d"] = d
        try:
            d.plan_schedule()
            place_parcels(d, sim)
            report = d.run()
            tracks = d.store.tracks()
            replans = d.store.events("replanned")
        finally:
            d.close()
    assert added and added["hit"] == [added["vehicle"]]
    assert [e.vehicle for e in replans] == [added["vehicle"]]
    assert report["delivered"] == 2
    # the vehicle's own track, from the re-plan on, stays out of the zone's footprint
    zone = added["zone"].shape
    after = [p for p in tracks[added["vehicle"]] if p[0] >= replans[0].t_s + 1.0]
    enu = world.from_geodetic(np.array([[p[1], p[2], p[3]] for p in after]))
    assert len(enu) > 10
    assert not any(zone.contains(Point(x, y)) for x, y, _ in enu)
    assert not LineString(enu[:, :2]).crosses(zone)
