"""The report of a dispatch run, built from its SQLite store alone, and the files of ``--out DIR``.

``report.json``:

* ``parcels``: ``[{id, status ("delivered" | "lost"), handoffs, delivered_at_s, position (ENU metres
  [x, y, z], where it was lost, else null)}]``;
* ``failures``: ``[{vehicle, kind, t_s, detail, handled_by, position}]``, ``position`` ENU metres where
  the vehicle last reported itself (at rest, for a carrier that came down);
* ``makespan_planned_s``: the timetable the run was flown by (:mod:`fleet.dispatch.departures`: the
  schedule flown on paper through the live airspace once the first legs' uploads were measured, holds
  and turn-rounds included; ``timetable`` event ``epoch``), first planned take-off to the last drone
  home; ``holds_planned_s`` its holds; ``link_s`` ``{upload, start}`` the measured turn-round it counts;
  ``makespan_replanned_s``: the timetable in force after the last re-plan (a failure, an order), from the
  same first take-off, and ``replanned_at_s`` when it was made (null when nothing was re-planned): a
  failure is not in any plan, so the flight is compared with the plan in force, and the first stays
  beside it; ``makespan_predicted_s`` / ``holds_predicted_s``: the prediction before the run
  (:mod:`fleet.dispatch.preflight`, no upload timed yet); ``makespan_schedule_s`` the schedule's own;
  ``makespan_flown_s``: first take-off (the mission seen flying) to the last drone home, on the
  vehicles' clock;
* ``energy_planned_j``: for every operation flown to its end, the energy of its timeline
  (:func:`fleet.timing.flight_energy_j`, the simulator's battery model with its default parameters);
  ``energy_used_j``: what each vehicle's own BATTERY_STATUS ``energy_consumed`` (hJ) rose by over each
  operation, start to end (the percentage times ``battery_j`` only for a vehicle that does not send it:
  1 % of the pack is 2.7 kJ, a tenth of a short leg); ``energy_source`` says which;
* ``separation``: ``{min_3d_m, losses, pairs, horizontal_m, vertical_m, closest}`` from the vehicles'
  own tracks, time-aligned and interpolated, airborne only (:mod:`fleet.dispatch.separation`);
* ``holds_s``: the ground holds (take-off delayed for the airspace), seconds in all; ``intents``: the
  operational intents reserved (0 without an airspace model);
* ``legs``: ``[{job, index, vehicle, planned_s, flown_s, upload_s, start_s, takeoff_planned_s, takeoff_s,
  late_s}]`` for every operation flown to its end: planned (the timeline, take-off to disarm) against
  flown (the mission seen active to the disarm); the upload (done ahead, while the drone waited on the
  ground, for a leg of the timetable) and the arm-and-start before the take-off; the planned and the
  flown take-off and how late it was (all on the vehicles' clock);
* ``drones``: ``[{id, station, operations, flight_s, idle_s, flights}]``, idle being the run's flown
  makespan less the drone's flight time, ``flights`` ``[[start_s, end_s, "job.index"]]``; ``handoffs``:
  total; ``operations_flown``;
* ``throughput`` ``{parcels_per_hour, window_s, delivery_s_p50, delivery_s_p95, drones, drones_flown,
  drone_busy, holds_s}`` and ``eta`` ``{orders, error_p50, error_p95, late_s_p50, late_s_p95}`` (None
  without orders through the service): :mod:`fleet.dispatch.delivery_figures`.

Other files: ``intents.geojson`` (the operational intents the run reserved, each Feature's properties
an ASTM F3548-21 ``OperationalIntent``: Volume4D extents with outline polygons in lat/lng, altitudes in
metres WGS84, RFC 3339 times; and our lifecycle state Accepted / Activated / Ended, see
:mod:`fleet.airspace.geojson`), ``tracks.geojson`` (one LineString per vehicle of
``[lon, lat, alt m AMSL]`` from its own telemetry), ``world.json`` (the world flown in, with any no-fly
zone added on the way), ``gantt.png`` (the schedule, planned and flown side by side), ``map.png`` and
``map.html`` (buildings, cells, stations, tracks, failures and lost parcels; the page opens offline).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from fleet.dispatch.delivery_figures import arrivals, eta_figures, throughput_figures
from fleet.dispatch.run_timetable import Reason
from fleet.dispatch.separation import separation
from fleet.dispatch.store import DispatchStore
from fleet.flight_map import marks_from_report, write_map_html, write_map_png
from planner.geo import geojson_coordinate

__all__ = ["build_report", "write_outputs", "tracks_geojson"]


def build_report(store: DispatchStore, world, table, vehicles: dict, options) -> dict[str, Any]:
    """The report dict (see the module docstring)."""
    meta = store.meta()
    jobs = store.jobs()
    events = store.events()
    parcels = []
    for jid, j in jobs.items():
        lost_at = None if j.status == "delivered" or j.lost_at is None else list(j.lost_at)
        parcels.append({"id": jid, "status": "delivered" if j.status == "delivered" else "lost",
                        "handoffs": j.handoffs, "delivered_at_s": j.delivered_at_s, "position": lost_at})
    handled = {e.vehicle: e for e in events if e.kind == "failure-handled"}
    failures = [{"vehicle": e.vehicle, "kind": e.data["failure"], "t_s": e.t_s, "detail": e.data.get("detail", ""),
                 "handled_by": handled.get(e.vehicle, e).data["handled_by"],
                 "position": (handled[e.vehicle].data.get("position") if e.vehicle in handled else None)
                 or e.data.get("position")}
                for e in events if e.kind == "failure"]
    started = {}
    took_off: dict[tuple, float] = {}
    flights: dict[str, list[tuple[float, float, str]]] = {}
    planned_j = used_pct = used_j = 0.0
    pct_only = False
    legs = []
    for e in events:
        key = (e.job, e.data.get("index"), e.vehicle)
        if e.kind == "operation-started":
            started[key] = e
            took_off.pop(key, None)
        elif e.kind == "took-off":
            took_off[key] = e.t_s
        elif e.kind in ("operation-done", "failure") and e.vehicle is not None:
            s = started.pop(key, None) if e.kind == "operation-done" else _pop_vehicle(started, e.vehicle)
            if s is None:
                continue
            up = took_off.get((s.job, s.data.get("index"), s.vehicle), s.t_s)  # the take-off, else the start
            flights.setdefault(e.vehicle, []).append((up, e.t_s, f"{s.job}.{s.data.get('index')}"))
            if e.kind == "operation-done":
                ahead = s.data.get("planned_takeoff_s") is not None  # uploaded ahead, started by the timetable
                legs.append({"job": e.job, "index": e.data.get("index"), "vehicle": e.vehicle,
                             "planned_s": s.data.get("planned_s"), "flown_s": e.data.get("flown_s", e.t_s - s.t_s),
                             "upload_s": s.data.get("upload_s") if ahead else up - s.t_s,
                             "start_s": up - s.t_s,
                             "takeoff_planned_s": s.data.get("planned_takeoff_s"), "takeoff_s": up,
                             "late_s": (up - s.data["planned_takeoff_s"]) if ahead else None})
            b0, b1 = s.data.get("battery_pct"), e.data.get("battery_pct")
            if e.kind == "operation-done":  # planned and used over the same legs: those flown to the end
                planned_j += e.data.get("planned_j") or s.data.get("planned_j") or 0.0
            if e.data.get("energy_used_j") is not None:
                used_j += e.data["energy_used_j"]
            elif b0 is not None and b1 is not None and b0 > b1:
                used_pct += b0 - b1
                pct_only = True
    all_flights = [f for fs in flights.values() for f in fs]
    flown = (max(f[1] for f in all_flights) - min(f[0] for f in all_flights)) if all_flights else None
    drones = []
    for _, spec in sorted(vehicles.items()):
        fs = flights.get(spec.id, [])
        flight_s = sum(b - a for a, b, _ in fs)
        drones.append({"id": spec.id, "station": spec.station, "operations": len(fs), "flight_s": flight_s,
                       "idle_s": (flown - flight_s) if flown is not None else None,
                       "flights": [[a, b, label] for a, b, label in fs]})
    holds_s = sum(e.data.get("hold_s") or 0.0 for e in events if e.kind == "operation-started")
    arrived = arrivals(jobs, events, min((f[0] for f in all_flights), default=None))
    schedule = meta.get("schedule", {})
    prediction = (meta.get("prediction") or {}).get("makespan_s", schedule.get("makespan"))
    tables = [e for e in events if e.kind == "timetable"]
    epoch = next((e for e in tables if e.data["reason"] == Reason.EPOCH.value), None)
    last = tables[-1] if tables and tables[-1] is not epoch else None
    return {
        "parcels": parcels,
        "delivered": sum(p["status"] == "delivered" for p in parcels),
        "lost": sum(p["status"] == "lost" for p in parcels),
        "handoffs": sum(p["handoffs"] for p in parcels),
        "operations_flown": len(all_flights),
        "failures": failures,
        "makespan_planned_s": (epoch.data["end_s"] - epoch.data["epoch_s"]) if epoch else prediction,
        "makespan_predicted_s": prediction,
        "makespan_replanned_s": (last.data["end_s"] - epoch.data["epoch_s"]) if last and epoch else None,
        "replanned_at_s": last.t_s if last and epoch else None,
        "makespan_schedule_s": schedule.get("makespan"),
        "holds_planned_s": epoch.data["holds_s"] if epoch else (meta.get("prediction") or {}).get("holds_s"),
        "holds_predicted_s": (meta.get("prediction") or {}).get("holds_s"),
        "link_s": {"upload": epoch.data["upload_s"], "start": epoch.data["start_s"]} if epoch else None,
        "makespan_flown_s": flown,
        "energy_planned_j": planned_j,
        "energy_used_j": used_j + used_pct / 100.0 * options.battery_j,
        "energy_source": "battery percentage" if pct_only else "energy_consumed",
        "separation": separation(world, store.tracks()),
        "holds_s": holds_s,
        "intents": sum(1 for e in events if e.kind == "intent-reserved"),
        "legs": legs,
        "drones": drones,
        "throughput": throughput_figures(jobs, arrived, flights, len(vehicles), flown, holds_s),
        "eta": eta_figures(jobs, events),
        "algorithm": schedule.get("algorithm"),
        "database": store.path,
    }


def _pop_vehicle(started: dict, vehicle: str):
    for key in list(started):
        if key[2] == vehicle:
            return started.pop(key)
    return None


def tracks_geojson(store: DispatchStore) -> dict[str, Any]:
    """Every vehicle's flown track as a GeoJSON LineString of [lon, lat, alt m AMSL]."""
    features = []
    for vid, points in sorted(store.tracks().items()):
        coords = [geojson_coordinate(lat, lon, alt) for _, lat, lon, alt in points if lat is not None]
        if len(coords) >= 2:
            features.append({"type": "Feature", "properties": {"vehicle": vid, "t_start_s": points[0][0],
                                                               "t_end_s": points[-1][0]},
                             "geometry": {"type": "LineString", "coordinates": coords}})
    return {"type": "FeatureCollection", "features": features}


def write_outputs(out_dir: str | Path, report: dict[str, Any], store: DispatchStore, world, model,
                  schedule=None, destinations=(), intents: dict[str, Any] | None = None) -> list[Path]:
    """Write report.json, tracks.geojson, world.json, gantt.png, map.png and map.html into ``out_dir``,
    and intents.geojson when ``intents`` (:meth:`fleet.dispatch.Dispatcher.intents_geojson`) is given."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    if intents is not None:
        p = out / "intents.geojson"
        p.write_text(json.dumps(intents) + "\n", encoding="utf-8")
        written.append(p)
    p = out / "report.json"
    p.write_text(json.dumps(_finite(report), indent=1) + "\n", encoding="utf-8")
    written.append(p)
    gj = tracks_geojson(store)
    p = out / "tracks.geojson"
    p.write_text(json.dumps(gj) + "\n", encoding="utf-8")
    written.append(p)
    p = out / "world.json"
    world.save(p)
    written.append(p)
    if schedule is not None:
        from fleet.plots import flown_from_report, gantt

        starts = [f[0] for d in report.get("drones", []) for f in d.get("flights", [])]
        t0 = min(starts) if starts else 0.0  # the schedule's t = 0 is the first take-off
        written.append(Path(gantt(schedule, out / "gantt.png", title="schedule (planned) and flight (flown)",
                                  flown=flown_from_report(report, t0))))
    tracks = {}
    for f in gj["features"]:
        c = np.asarray(f["geometry"]["coordinates"], dtype=float)
        tracks[f["properties"]["vehicle"]] = world.from_geodetic(c[:, [1, 0, 2]])
    marks = marks_from_report(report, tracks)
    write_map_png(out / "map.png", world, model, tracks, destinations, title="flown tracks", **marks)
    write_map_html(out / "map.html", world, model, tracks, destinations, title="skyrelay: flown tracks", **marks)
    written += [out / "map.png", out / "map.html"]
    return written


def _finite(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value
