"""The demo: parcels relayed across Helsinki by simulated drones, one motor failure, and the report.

What :func:`run_demo` does, in order:

1. loads the real Helsinki buildings (``data/helsinki.json``, OpenStreetMap);
2. tiles the city with hexagonal cells of ``cell_side_m`` (stations at the vertices, moved out of
   buildings), puts the depot at the centre and draws ``jobs`` destinations at least ``clear_m`` from
   every building (seeded);
3. starts ``skyrelay sim`` in a child process with one vehicle per drone, each at its home station,
   every station a charging station, crashes against the same buildings;
4. places the parcels at the depot (each on its own spot) through the simulator's control channel;
5. dispatches everything (:class:`fleet.dispatch.Dispatcher`) and, unless ``failures`` is off, stops
   the motors of the drone carrying the second parcel picked up from a station, 20 simulated seconds
   after the grab, to show the recovery;
6. writes the report and its files to ``out`` and prints the summary.

The drones fly at 10 m/s with a 40 m cruise altitude; a cell of 200 m has a 1.2 km perimeter, which
sets the scheduler's battery capacity (2 minutes of flight) as the thesis' model asks; the simulated
battery is a real pack (25 minutes), so the planned schedule is conservative.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from shapely.geometry import Point

from fleet import Instance, Job, world_instance
from fleet.dispatch import Dispatcher, DispatchOptions, charging_pads, fleet_homes
from fleet.dispatch.report import write_outputs
from fleet.telemetry import VehicleSpec
from planner import World
from skyrelay.event_lines import format_event
from skyrelay.sim_process import SimProcess

__all__ = ["run_demo", "HELSINKI", "demo_instance"]

HELSINKI = Path(__file__).resolve().parents[1] / "data" / "helsinki.json"


def demo_instance(world: World, world_path: str, jobs: int, k: int, seed: int, cell_side_m: float,
                  clear_m: float = 10.0, speed_mps: float = 10.0) -> Instance:
    """Cells over the world and ``jobs`` seeded destinations at least ``clear_m`` from every building."""
    base = world_instance(world, world_path, cell_side_m, jobs * 4, k, seed, speed_mps=speed_mps)
    shapes = [p.shape.buffer(clear_m) for p in world.prisms]
    keep = [j for j in base.jobs if not any(s.contains(Point(j.destination[:2])) for s in shapes)][:jobs]
    chosen = tuple(Job(f"p{i + 1}", j.destination, j.depot) for i, j in enumerate(keep))
    return replace(base, jobs=chosen, _table=None)


def run_demo(jobs: int = 12, k: int = 1, seed: int = 1, speedup: float = 16.0, failures: bool = True,
             out: str | Path = "demo-out", cell_side_m: float = 200.0, world_path: str | Path = HELSINKI,
             print_fn: Callable[[str], None] = print, deadline_wall_s: float = 900.0,
             airspace: bool = True, autopilot: str = "px4", start_unix_s: float | None = None) -> dict[str, Any]:
    """Run the demo (module docstring); returns the report. ``airspace`` False flies without 4D
    reservations (``bench/dispatch.py`` measures what deconfliction costs); ``autopilot`` is the
    simulator's personality, "px4" or "ardupilot" (ArduCopter 4.5 on the wire); ``start_unix_s``: the
    UTC time the run starts at, for the world's windowed no-fly zones (default now)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    world = World.load(world_path)
    instance = demo_instance(world, str(world_path), jobs, k, seed, cell_side_m)
    homes, specs = fleet_homes(world, instance)
    stations = charging_pads(homes)
    print_fn(f"demo: {len(instance.jobs)} parcels over {world_path} ({len(world.obstacles)} buildings), "
             f"{len(instance.model.cells)} cells, {len(instance.model.stations)} stations, {len(specs)} drones, "
             f"speed-up {speedup:g}")
    # without the airspace the drones do meet: measure the near misses rather than crash them
    with SimProcess.start(homes, speedup=speedup, world_path=str(world_path), stations=stations, seed=seed,
                          vehicle_radius_m=0.5 if airspace else 0.0, extra=["--autopilot", autopilot]) as sim:
        specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
        injector = _MotorFailure(sim, speedup) if failures else None

        def on_event(kind: str, data: dict[str, Any]) -> None:
            line = format_event(kind, data)
            if line is not None:
                print_fn(line)
            if injector is not None:
                injector.on_event(kind, data)

        dispatcher = Dispatcher(world, instance, specs, out / "run.sqlite",
                                DispatchOptions(seed=seed, deadline_wall_s=deadline_wall_s, airspace=airspace,
                                                start_unix_s=start_unix_s),
                                on_event=on_event,
                                force_new=True)  # the demo's own folder: a re-run replaces its record
        try:
            schedule = dispatcher.plan_schedule()
            pred = dispatcher.prediction or {}
            print_fn(f"schedule: {schedule.algorithm}, {len(schedule.operations)} operations, makespan "
                     f"{schedule.makespan:.0f} s in the schedule's model; predicted {pred.get('makespan_s', 0):.0f} s "
                     f"with the legs as built and {pred.get('holds_s', 0):.0f} s of airspace holds")
            with sim.control() as control:
                for j in range(len(instance.jobs)):
                    control.request("add_parcel", parcel=instance.jobs[j].id, enu=list(dispatcher.depot_spot(j)))
            t0 = time.monotonic()
            report = dispatcher.run()
            report["wall_s"] = time.monotonic() - t0
            report["custody_sim"] = sim.request("custody")
            files = write_outputs(out, report, dispatcher.store, dispatcher.world, instance.model,
                                  dispatcher.planned_schedule, [(j.id, j.destination[0], j.destination[1])
                                                        for j in instance.jobs], dispatcher.intents_geojson())
        finally:
            dispatcher.close()
    _print_summary(report, files, print_fn)
    return report


class _MotorFailure:
    """Stops the motors of the drone carrying the second parcel picked up from a station."""

    def __init__(self, sim: SimProcess, speedup: float, after_sim_s: float = 20.0) -> None:
        self.sim, self.delay = sim, after_sim_s / speedup
        self.grabs = 0
        self.done = False
        self.lock = threading.Lock()

    def on_event(self, kind: str, data: dict[str, Any]) -> None:
        if kind != "grabbed" or data.get("index", 0) < 1:
            return
        with self.lock:
            self.grabs += 1
            if self.done or self.grabs != 2:
                return
            self.done = True
        sysid = int(str(data["vehicle"]).removeprefix("drone"))
        threading.Timer(self.delay, self._fail, args=(sysid - 1,)).start()

    def _fail(self, vehicle: int) -> None:
        try:
            self.sim.request("faults", vehicle=vehicle, motor_failure=True)
        except Exception:  # noqa: BLE001 - the simulator may be gone at the very end
            pass


def _print_summary(report: dict[str, Any], files, print_fn) -> None:
    n = len(report["parcels"])
    print_fn("")
    print_fn(f"parcels delivered   {report['delivered']}/{n}" + (f", lost {report['lost']}" if report["lost"] else ""))
    print_fn(f"hand-offs           {report['handoffs']}")
    mp, mf = report["makespan_planned_s"], report["makespan_flown_s"]
    ratio_m = f" ({mf / mp:.2f} x planned)" if mp and mf else ""
    print_fn(f"makespan            planned {mp or 0:.0f} s (the timetable at the first take-off), flown "
             f"{mf or 0:.0f} s{ratio_m}")
    mr, pre = report.get("makespan_replanned_s"), report.get("makespan_predicted_s")
    if mr and mf:
        print_fn(f"                    re-planned {mr:.0f} s (the timetable in force from "
                 f"t={report['replanned_at_s']:.0f}s), flown {mf / mr:.2f} x that")
    link = report.get("link_s") or {}
    if pre:
        print_fn(f"                    predicted {pre:.0f} s before the run (no upload timed yet); uploads measured "
                 f"{link.get('upload', 0):.1f} s, start {link.get('start', 0):.1f} s")
    ep, eu = report["energy_planned_j"], report["energy_used_j"]
    ratio = f" ({eu / ep:.2f} x planned)" if ep else ""
    print_fn(f"energy              planned {ep / 1000:.0f} kJ, used {eu / 1000:.0f} kJ{ratio}")
    legs = [leg for leg in report.get("legs", []) if leg["planned_s"]]
    if legs:
        worst = max(abs(leg["flown_s"] / leg["planned_s"] - 1) for leg in legs)
        ratio = sum(leg["flown_s"] for leg in legs) / sum(leg["planned_s"] for leg in legs)
        print_fn(f"legs                {len(legs)} flown, flown/planned {ratio:.3f} (worst leg {worst:.1%} off)")
    sep = report.get("separation") or {}
    if sep:
        print_fn(f"separation          {sep['losses']} losses ({sep['pairs']} pairs) under {sep['horizontal_m']:g} m "
                 f"/ {sep['vertical_m']:g} m; closest {sep['min_3d_m']} m; holds {report.get('holds_s', 0):.0f} s, "
                 f"{report.get('intents', 0)} intents")
    flying = [d for d in report["drones"] if d["operations"]]
    print_fn(f"drones              {len(flying)} of {len(report['drones'])} flew; flight time "
             f"{sum(d['flight_s'] for d in flying):.0f} s in all")
    rate = report.get("throughput") or {}
    if rate.get("parcels_per_hour"):
        print_fn(f"throughput          {rate['parcels_per_hour']:.0f} parcels an hour; delivery p50 "
                 f"{rate['delivery_s_p50']:.0f} s, p95 {rate['delivery_s_p95']:.0f} s; drones busy "
                 f"{rate['drone_busy'] or 0:.0%}")
    eta = report.get("eta")
    if eta and eta["error_p50"] is not None:
        print_fn(f"ETAs                {eta['orders']} orders: error p50 {eta['error_p50']:.2f}, p95 "
                 f"{eta['error_p95']:.2f}; late p95 {eta['late_s_p95']:.0f} s")
    for f in report["failures"]:
        print_fn(f"failure             {f['vehicle']} {f['kind']} at t={f['t_s']:.0f}s: {f['handled_by']}")
    for p in report["parcels"]:
        if p["status"] == "lost":
            pos = p["position"] or [math.nan] * 3
            print_fn(f"lost                {p['id']} at ({pos[0]:.0f}, {pos[1]:.0f})")
    print_fn(f"wall time           {report.get('wall_s', 0):.0f} s")
    print_fn("files               " + ", ".join(str(f) for f in files))
