"""An independent feasibility checker for ``schedule.json``: it reads only the JSON (no fleet code).

It returns the list of violations (empty when the schedule is feasible): each job's operations chain
depot -> route stations -> destination in index order; each starts after its predecessor is done (back
home, or put down, per ``handoff``); each takes at least its straight round trip home -> pickup ->
drop-off -> home at ``speed`` (so the drone ends at home); one operation at a time per drone; the
battery, full at 0 and recharged at ``charge_rate`` while idle (or, with ``charge_while_idle`` false,
only just before a flight that needs it, within the gap), never below zero; the makespan is the
last end; the operations are listed in time order.
"""

from __future__ import annotations

import math
from collections import defaultdict

EPS = 1e-6


def _near(a, b, tol=1e-6) -> bool:
    return math.dist(a, b) <= tol


def violations(s: dict, straight: bool = True) -> list[str]:
    out: list[str] = []
    starts = [op["start"] for op in s["operations"]]
    if starts != sorted(starts):
        out.append("operations are not in time order")
    out += _job_violations(s, straight)
    out += _drone_violations(s)
    last = max((op["end"] for op in s["operations"]), default=0.0)
    if abs(last - s["makespan"]) > EPS:
        out.append(f"makespan {s['makespan']} != last end {last}")
    return out


def _job_violations(s: dict, straight: bool) -> list[str]:
    """Each job's chain of operations: route, straight round trips, a full charge, predecessors done."""
    out: list[str] = []
    stations = {st["id"]: (st["x"], st["y"]) for st in s["stations"]}
    depots = {d["id"]: (d["x"], d["y"]) for d in s.get("depots", [])} or {"depot": tuple(s["depot"])}
    home = {d["id"]: stations[d["station"]] for d in s["drones"]}
    speed, cap = s["speed"], s["capacity"]
    by_job = defaultdict(list)
    for op in s["operations"]:
        by_job[op["job"]].append(op)
    for job in s["jobs"]:
        ops = sorted(by_job.pop(job["id"], []), key=lambda o: o["index"])
        points = [depots[job.get("depot", "depot")]] + [stations[r] for r in job["route"]] + [tuple(job["destination"])]
        if [o["index"] for o in ops] != list(range(len(points) - 1)):
            out.append(f"job {job['id']}: operations {[o['index'] for o in ops]} for {len(points) - 1} legs")
            continue
        for i, op in enumerate(ops):
            if not (_near(op["pickup"], points[i]) and _near(op["dropoff"], points[i + 1])):
                out.append(f"job {job['id']} op {i}: pickup/dropoff off the route")
            h = home[op["drone"]]
            to_drop = (math.dist(h, op["pickup"]) + math.dist(op["pickup"], op["dropoff"])) / speed
            trip = to_drop + math.dist(op["dropoff"], h) / speed
            if op["dropped"] - op["start"] < to_drop - EPS or op["end"] - op["start"] < trip - EPS:
                out.append(f"job {job['id']} op {i}: faster than the straight round trip")
            if straight and abs(op["end"] - op["start"] - trip) > EPS:
                out.append(f"job {job['id']} op {i}: duration {op['end'] - op['start']} != round trip {trip}")
            if op["energy"] > cap + EPS:
                out.append(f"job {job['id']} op {i}: needs more than a full charge")
            if i:
                prev = ops[i - 1]
                ready = prev["end"] if s["handoff"] == "home" else prev["dropped"]
                if op["start"] < ready - EPS:
                    out.append(f"job {job['id']} op {i}: starts at {op['start']} before {ready}")
    if by_job:
        out.append(f"operations of unknown jobs {sorted(by_job)}")
    return out


def _drone_violations(s: dict) -> list[str]:
    """Each drone's operations: one at a time, its battery never below zero."""
    out: list[str] = []
    cap, rate = s["capacity"], s["charge_rate"]
    per_drone = defaultdict(list)
    for op in s["operations"]:
        per_drone[op["drone"]].append(op)
    for d, ops in per_drone.items():
        ops.sort(key=lambda o: o["start"])
        battery, clock = cap, 0.0
        for op in ops:
            if op["start"] < clock - EPS:
                out.append(f"drone {d}: two operations at once at {op['start']}")
            if s.get("charge_while_idle", True):
                battery = min(cap, battery + (op["start"] - clock) * rate) - op["energy"]
            else:  # charging only in the wait before a flight, by what it needs, within the gap
                need = max(0.0, op["energy"] - battery)
                if need / rate > op["start"] - clock + EPS:
                    out.append(f"drone {d}: no time to charge {need:.6f} before {op['start']}")
                battery = battery + need - op["energy"]
            if battery < -EPS:
                out.append(f"drone {d}: battery {battery:.6f} below zero at {op['start']}")
            clock = op["end"]
    return out
