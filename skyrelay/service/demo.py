"""``skyrelay demo --serve``: the demo's city, simulator and parcels, flown by the service, watched live.

As :func:`skyrelay.demo.run_demo` up to the dispatch (the Helsinki buildings, the cells, the simulator
with one vehicle per drone, the parcels at the depot), then the dispatcher runs as a service
(:class:`skyrelay.service.Service`) that keeps taking orders after the demo's parcels are delivered,
until interrupted. No fault is injected: the page is for watching and adding parcels.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from fleet.dispatch import Dispatcher, DispatchOptions, charging_pads, fleet_homes
from fleet.telemetry import VehicleSpec
from planner import World
from skyrelay.demo import HELSINKI, demo_instance
from skyrelay.service.runner import Service, load_token, serve_until_interrupted
from skyrelay.sim_process import SimProcess

__all__ = ["serve_demo"]


def serve_demo(jobs: int = 12, k: int = 1, seed: int = 1, speedup: float = 16.0, cell_side_m: float = 200.0,
               out: str | Path = "demo-out", host: str = "127.0.0.1", port: int = 8080, token_file: str | None = None,
               world_path: str | Path = HELSINKI, print_fn: Callable[[str], None] = print,
               start_unix_s: float | None = None) -> None:
    """Run the demo as a service until Ctrl-C (module docstring); the run is ``out/run.sqlite``;
    ``start_unix_s``: the UTC time the run starts at, for the world's windowed no-fly zones (default now)."""
    token, generated = load_token(token_file)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    world = World.load(world_path)
    instance = demo_instance(world, str(world_path), jobs, k, seed, cell_side_m)
    homes, specs = fleet_homes(world, instance)
    stations = charging_pads(homes)
    print_fn(f"demo: {len(instance.jobs)} parcels, {len(specs)} drones, speed-up {speedup:g}; starting the simulator")
    with SimProcess.start(homes, speedup=speedup, world_path=str(world_path), stations=stations, seed=seed) as sim:
        specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
        d = Dispatcher(world, instance, specs, out / "run.sqlite",
                       DispatchOptions(seed=seed, serve=True, start_unix_s=start_unix_s),
                       force_new=True)  # the demo's own folder: a re-run replaces its record
        d.plan_schedule()
        with sim.control() as control:
            for j in range(len(instance.jobs)):
                control.request("add_parcel", parcel=instance.jobs[j].id, enu=list(d.depot_spot(j)))
        service = Service(d, token, host, port, lambda oid, enu: sim.request("add_parcel", parcel=oid, enu=enu),
                          simulated=True)
        serve_until_interrupted(service, token, generated, token_file, print_fn)
