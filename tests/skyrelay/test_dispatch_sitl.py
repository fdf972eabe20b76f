"""The dispatcher on real autopilots, end to end (issue 22, item 5): a two-parcel relay over two cells,
each parcel handed off at a shared station, flown on three real PX4 v1.15.4 SITL instances (SIH, real
time) and on three real ArduCopter 4.5.7 SITL instances (speed-up 4); skipped, with the reason, without
``SKYRELAY_PX4_SITL`` / ``SKYRELAY_ARDUPILOT_SITL`` (``make test-sitl`` runs them).

A real vehicle has no control channel of ours: nothing places or moves a parcel. The grips are the
mission's DO_GRIPPER items, which the autopilot executes, and custody is what the autopilot reports:
the dispatcher's ``grabbed`` / ``handed-off`` / ``delivered`` come from MISSION_CURRENT passing the
gripper items of the uploaded mission (:class:`fleet.dispatch.operation.LegWatch`), as against our
simulator. ArduCopter flies with its gripper on and its SITL servo gripper, the parameters of its own
autotest's ``PayloadPlaceMission`` (``Tools/autotest/arducopter.py``: GRIP_ENABLE 1, GRIP_TYPE 1
servo, SIM_GRPS_ENABLE 1, SIM_GRPS_PIN 8, SERVO8_FUNCTION 28). PX4 flies with its payload deliverer's
gripper on (``PD_GRIPPER_EN`` 1, a servo gripper, set before its modules start: ``SitlProcess.start``):
v1.15.4's navigator publishes each DO_GRIPPER item as a vehicle command to the payload deliverer, which
drives the gripper, and holds at the item until the deliverer's acknowledgement or ``MIS_PD_TO`` (5 s)
(``navigator/mission_block.cpp``: ``issue_command``, ``is_mission_item_reached_or_completed``).

Neither SITL carries a Remote ID module (no OPEN_DRONE_ID message on either recording), so the run is
configured as one exempt from it (``require_remote_id=False``); with it on, every leg would wait and be
refused.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from fleet import CellModel, Instance, Job
from fleet.dispatch import Dispatcher, DispatchOptions, fleet_homes
from fleet.telemetry import VehicleSpec
from planner import World
from skyrelay.sitl_process import SitlMissing, SitlProcess, free_instance

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(1800)]

#: where the SITLs fly: the home of the mission suite's real targets (``autopilot_targets.SITL_HOME``)
ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}
#: ArduCopter's servo gripper as its autotest sets it up (module docstring)
ARDUCOPTER_GRIPPER = {"GRIP_ENABLE": 1, "GRIP_TYPE": 1, "SIM_GRPS_ENABLE": 1, "SIM_GRPS_PIN": 8,
                      "SERVO8_FUNCTION": 28}
#: PX4's payload deliverer with its servo gripper (``payload_deliverer/module.yaml``: ``PD_GRIPPER_EN``,
#: reboot required; ``PD_GRIPPER_TYPE`` 0 servo is its default)
PX4_GRIPPER = {"PD_GRIPPER_EN": 1}
ARDUPILOT_SPEEDUP = 4.0


def relay_city() -> tuple[World, Instance]:
    """Two hexagonal cells of side 120 m (the centre cell of a 7-cell tiling and its eastern neighbour)
    and three stations: one of the centre cell only, two shared by both. The depot is the centre; both
    destinations are in the eastern cell, so each parcel is flown to a shared station and on from there
    (legs of 200-280 m at 40 m, a tower beside the first legs)."""
    world = World.from_dict({"version": 1, "origin": ORIGIN, "bounds": [-300, -300, 0, 300, 300, 120],
                             "obstacles": [{"box": [40, -20, 0, 60, 20, 30], "id": "tower"}], "no_fly": []})
    tiling = CellModel.rectangle(-300, -300, 300, 300, 120.0, 1, depots=[[0, 0]], radius=1)
    centre, east = 3, 4
    keep = {8: 0, 9: 1, 11: 2}  # tiling station -> ours: (-104, -60) of the centre, (104, -60), (104, 60) shared
    cells = tuple(replace(c, id=n, stations=tuple(keep[i] for i in c.stations if i in keep))
                  for n, c in enumerate(tiling.cells[centre:east + 1]))
    stations = tuple(replace(tiling.stations[i], id=ours,
                             cells=tuple(c - centre for c in tiling.stations[i].cells if c in (centre, east)))
                     for i, ours in keep.items())
    model = CellModel(120.0, (0.0, 0.0), (-300.0, -300.0, 300.0, 300.0), cells, stations, ()).with_depots([[0, 0]])
    jobs = (Job("p1", (200.0, 0.0, 0.0), "depot"), Job("p2", (190.0, 40.0, 0.0), "depot"))
    return world, Instance(model, jobs, speed_mps=8.0, capacity_s=120.0)


@pytest.mark.parametrize("family", ["px4", "ardupilot"])
def test_a_relay_is_flown_on_three_real_autopilots(tmp_path, family):
    world, instance = relay_city()
    table = instance.table()
    assert table.n_drones == 3 and len(table.operations) == 4  # two legs per parcel: a hand-off each
    homes, specs = fleet_homes(world, instance)
    sitls: list[SitlProcess] = []
    try:
        first = free_instance(family, 3, len(homes))
        for i, home in enumerate(homes):
            try:
                sitls.append(SitlProcess.start(family, first + i, home, speedup=ARDUPILOT_SPEEDUP,
                                               params=ARDUCOPTER_GRIPPER if family == "ardupilot" else PX4_GRIPPER))
            except SitlMissing as missing:
                pytest.skip(f"real {family} SITL: {missing}")
        for s in sitls:
            s.wait_ready()
        specs = [VehicleSpec(spec.id, s.connection, s.sysid, spec.station)
                 for spec, s in zip(specs, sitls, strict=True)]
        d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite",
                       DispatchOptions(algorithm="fjf", require_remote_id=False, deadline_wall_s=1200.0))
        try:
            d.plan_schedule()
            report = d.run()
            handed = d.store.events("handed-off")
            delivered = d.store.events("delivered")
        finally:
            d.close()
    finally:
        consoles = "\n".join(s.console(1500) for s in sitls)  # for a failure's message
        # PX4's payload deliverer warns for each DO_GRIPPER it gets without a valid gripper
        # ("Gripper instance not valid but DO_GRIPPER vehicle command was received. Gripper won't work!")
        gripperless = [s.instance for s in sitls if "Gripper won't work" in s.console(10**7)]
        for s in sitls:
            s.stop()
    print(family, {k: report[k] for k in ("delivered", "lost", "handoffs", "makespan_planned_s", "makespan_flown_s")},
          "min 3D separation", report["separation"]["min_3d_m"], "m")  # shown by make test-sitl (-rA)
    assert report["delivered"] == 2 and report["lost"] == 0 and not report["failures"], (report, consoles)
    assert report["operations_flown"] == 4 and report["handoffs"] == 2
    assert sorted(e.data["at"][0] for e in handed) == ["station", "station"]
    assert sorted(e.data["at"] for e in delivered) == [["destination", "p1"], ["destination", "p2"]]
    assert report["separation"]["losses"] == 0, report["separation"]
    assert all(leg["flown_s"] > 0 for leg in report["legs"])
    assert not gripperless, f"{family} instances {gripperless} flew DO_GRIPPER items without a gripper"
