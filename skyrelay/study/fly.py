"""Fly a study point's schedule in the simulator: ground holds and the flown makespan.

Optional (the study file's ``fly: {points: N, speedup: X, wall_s: S}``): after the table is scheduled,
the first ``N`` points whose schedule succeeded (grid order) are flown one after the other, in this
process (the simulator itself takes the machine's cores, so flights are not Ray tasks). A flight is the
demo's, on the study's instance: ``skyrelay sim`` with one vehicle per drone at its home station
(:func:`fleet.dispatch.fleet_homes`), the stations as charging pads, collisions on; the parcels placed at
the depot; :class:`fleet.dispatch.Dispatcher` (airspace on: each take-off waits for its 4D intent)
flying **the point's own schedule** (the same ``fleet.solve`` call, scheduler, parameters and seed as
its row) at ``X`` times real time, bounded by ``S`` seconds of wall clock (parcels not delivered by
then count as lost). Each flight's record (``run.sqlite``) goes under ``DIR/flights/point-<i>/``.

Figures (:func:`fly_point`): ``ground_holds`` the seconds take-offs were held for the airspace, summed
over operations; ``flown_makespan_s`` first take-off to the last drone home (simulated seconds);
``delivered`` parcels delivered; ``flown`` True. A point with more than 255 drones (one MAVLink
network) is not flown; its ``flown`` stays False and ``fly_note`` says why.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fleet import Instance
from fleet.schedule import Schedule
from planner import World

__all__ = ["fly_point", "world_file", "MAX_VEHICLES"]

MAX_VEHICLES = 255


def world_file(world: World, directory: Path) -> str:
    """A file the simulator can load for ``world``: its own when it was loaded unchanged from one,
    else ``directory/world.json`` written now."""
    src = world.source
    if src and Path(src).is_file():
        try:
            if World.load(src).to_dict() == world.to_dict():
                return str(src)
        except Exception:  # noqa: BLE001 - not a loadable world file: write our own
            pass
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "world.json"
    world.save(path)
    return str(path)


def fly_point(world: World, world_path: str, instance: Instance, schedule: Schedule, out: Path,
              speedup: float, wall_s: float, seed: int = 0) -> dict[str, Any]:
    """Fly ``schedule`` of ``instance`` (module docstring); the figures for the point's row."""
    from fleet.dispatch import Dispatcher, DispatchOptions, charging_pads, fleet_homes
    from fleet.telemetry import VehicleSpec
    from skyrelay.sim_process import SimProcess

    if instance.model.drone_count > MAX_VEHICLES:
        return {"flown": False, "fly_note": f"{instance.model.drone_count} drones: more than one MAVLink "
                                            f"network ({MAX_VEHICLES}) holds"}
    out.mkdir(parents=True, exist_ok=True)
    homes, specs = fleet_homes(world, instance)
    stations = charging_pads(homes)
    with SimProcess.start(homes, speedup=speedup, world_path=world_path, stations=stations, seed=seed) as sim:
        specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
        dispatcher = Dispatcher(world, instance, specs, out / "run.sqlite",
                                DispatchOptions(algorithm=schedule.algorithm, seed=seed, deadline_wall_s=wall_s),
                                force_new=True)
        try:
            dispatcher.schedule = schedule  # the point's own schedule, not a new one
            with sim.control() as control:
                for j, job in enumerate(instance.jobs):
                    control.request("add_parcel", parcel=job.id, enu=list(dispatcher.depot_spot(j)))
            report = dispatcher.run()
        finally:
            dispatcher.close()
    return {"flown": True, "ground_holds": round(float(report.get("holds_s") or 0.0), 3),
            "flown_makespan_s": (None if report.get("makespan_flown_s") is None
                                 else round(float(report["makespan_flown_s"]), 3)),
            "delivered": int(report.get("delivered", 0)), "fly_note": ""}
