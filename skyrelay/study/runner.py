"""Run a study: for each grid point generate the instance, plan its legs, schedule it, and measure.

Steps, and what runs where (``executor`` is None for here and now, or anything with ``submit`` such as
the Ray executor of :mod:`skyrelay.study.ray_executor`):

1. The world (:mod:`skyrelay.study.world`) and, per (cell side, parcels, seed), one instance
   (:func:`fleet.world_instance`: cells over the world, stations moved out of buildings, jobs). The k
   and charge-rate variants of that instance share its stations and jobs.
2. Legs: one leg source per cell side (straight, or planned through the world), shared by every
   instance of that side; the union of the legs they need is planned as tasks
   (:func:`fleet.plan_legs`), the world shared once. A leg that fails is reported and left out.
3. Scheduling: one task per grid point, each given an instance carrying only its own legs
   (:class:`fleet.MatrixLegs`, no world), running :func:`fleet.solve` with the point's scheduler and seed.
4. Figures per point (:data:`COLUMNS`): makespan (s), on-time fraction (a parcel is on time when it is
   put down at its destination no later than ``deadline`` s after its release), energy (seconds of
   flight drained, summed over operations), drones in the network and drones that fly, and ground
   holds; ``legs`` is how many legs the point's instance needs and ``legs_failed`` how many of them
   the planner could not fly (their drone homes were dropped, as :mod:`fleet.legs` does). The
   figures are the schedule's; ``ground_holds`` is 0 and ``flown`` false unless the point is flown.
5. Optionally (the study's ``fly`` block), the first scheduled points flown in the simulator
   (:mod:`skyrelay.study.fly`), one after the other here: ``ground_holds`` (seconds of take-off holds
   for the airspace), ``flown_makespan_s``, ``delivered``, ``flown`` true. Flown figures depend on the
   simulator's timing, so only the schedule's columns are the same on every executor.

Every random choice is seeded by the point, and a leg depends only on the world and its end points, so
the rows are the same serially and on any number of Ray workers or nodes. (One caveat: the planner's
budget is wall-clock, 60 s a leg by default; a leg that needs that long on a loaded machine could fail
in one run and not in another. Today's legs take well under 5 s.)
"""

from __future__ import annotations

import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from fleet import FleetError, Instance, MatrixLegs, PathLegs, needed_legs, plan_legs, solve, world_instance
from fleet.errors import LegError
from fleet.legs import EuclideanLegs
from planner import World
from skyrelay.study.spec import AXES, Point, StudySpec
from skyrelay.study.world import study_world

__all__ = ["run_study", "schedule_point", "COLUMNS"]

COLUMNS = (*AXES, "stations", "drones", "jobs", "legs", "legs_failed", "makespan_s", "on_time", "energy_s",
           "drones_used", "ground_holds", "flown", "flown_makespan_s", "delivered", "fly_note", "status")

Log = Callable[[str], None]


def _bar(total: int, desc: str, show: bool, unit: str = "task"):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, disable=not show, file=sys.stderr, leave=True)


def run_study(spec: StudySpec, executor: Any = None, show_progress: bool = True,
              log: Log | None = None, fly_dir: Path | None = None) -> list[dict[str, Any]]:
    """The table of a study: one row (a dict of :data:`COLUMNS`) per grid point, in grid order.
    ``fly_dir``: where the flights of the ``fly`` block keep their records (default: a temporary one)."""
    say = log or (lambda m: print(m, file=sys.stderr))
    t0 = time.perf_counter()
    world, label = study_world(spec.world, spec.base)
    say(f"world {label}: {len(world.obstacles)} buildings, {len(world.no_fly)} no-fly zones")
    points = spec.points()
    bases = _instances(spec, world, points)
    # step 2: legs, one shared source per cell side
    sources: dict[float, Any] = {}
    for side in sorted({p.cell_side for p in points}):
        insts = [inst for key, inst in bases.items() if key[0] == side and isinstance(inst, Instance)]
        source = (PathLegs(world, spec.speed, spec.altitude) if spec.legs == "planned"
                  else EuclideanLegs(spec.speed))
        sources[side] = source
        pairs = list(dict.fromkeys(p for inst in insts for p in needed_legs(inst)))
        bar = _bar(0, f"legs, cell side {side:g} m", show_progress, "leg")

        def progress(done: int, total: int, bar=bar) -> None:
            bar.total = total
            bar.n = done
            bar.refresh()

        report = plan_legs(source, pairs, executor if spec.legs == "planned" else None, progress=progress)
        bar.close()
        say(f"cell side {side:g} m: {report.summary()}")
        for f in report.failures[:5]:
            say(f"  leg failed: {f.message}")
    # step 3: one scheduling task per point
    jobs: list[tuple[Point, Any]] = []
    failed: dict[int, int] = {}
    for p in points:
        base = bases[(p.cell_side, p.parcels, p.seed)]
        if not isinstance(base, Instance):
            jobs.append((p, base))
            continue
        inst = replace(base, model=base.model.with_drones(p.k), charge_rate=p.charge_rate)
        pairs = needed_legs(inst)
        inst = replace(inst, legs=MatrixLegs(sources[p.cell_side], pairs))
        failed[len(jobs)] = sum(_fails(inst.legs, a, b) for a, b in pairs)
        jobs.append((p, inst))
    rows: list[dict[str, Any] | None] = [None] * len(jobs)
    bar = _bar(len(jobs), "schedules", show_progress)
    futures = {}
    for i, (p, inst) in enumerate(jobs):
        if not isinstance(inst, Instance):
            rows[i] = _row(p, None, None, str(inst))
            bar.update(1)
        elif executor is None:
            rows[i] = schedule_point(inst, p, spec.scheduler_params)
            bar.update(1)
        else:
            futures[i] = executor.submit(schedule_point, inst, p, spec.scheduler_params)
    for i, f in futures.items():
        try:
            rows[i] = f.result()
        except Exception as exc:  # noqa: BLE001 - a dead task is one bad row, not a lost study
            rows[i] = _row(jobs[i][0], jobs[i][1], None, f"task failed: {type(exc).__name__}: {exc}")
        bar.update(1)
    bar.close()
    for i, row in enumerate(rows):
        row["legs_failed"] = failed.get(i, 0)
    if spec.fly and spec.fly["points"] > 0:
        _fly(spec, world, jobs, rows, fly_dir, say)
    say(f"{len(rows)} points in {time.perf_counter() - t0:.1f} s")
    return [r for r in rows if r is not None]


def _fly(spec: StudySpec, world: World, jobs: list, rows: list, fly_dir: Path | None, say: Log) -> None:
    """Step 5: fly the first ``spec.fly["points"]`` scheduled points (module docstring)."""
    from skyrelay.study.fly import fly_point, world_file

    chosen = [i for i, r in enumerate(rows) if r is not None and r["status"] == "ok"][:spec.fly["points"]]
    with tempfile.TemporaryDirectory(prefix="skyrelay-study-") as tmp:
        base = Path(fly_dir) if fly_dir is not None else Path(tmp)
        wpath = world_file(world, base)
        for n, i in enumerate(chosen):
            p, inst = jobs[i]
            s = solve(inst, p.scheduler, seed=p.seed, **({} if p.scheduler in ("fcfs", "fjf")
                                                         else dict(spec.scheduler_params)))
            say(f"flying point {i} ({n + 1}/{len(chosen)}): {inst.model.drone_count} drones, "
                f"{len(inst.jobs)} parcels, speed-up {spec.fly['speedup']:g}")
            try:
                rows[i].update(fly_point(world, wpath, inst, s, base / f"point-{i}", spec.fly["speedup"],
                                         spec.fly["wall_s"], p.seed))
            except Exception as exc:  # noqa: BLE001 - a flight that breaks is one note, not a lost study
                rows[i]["fly_note"] = f"flight failed: {type(exc).__name__}: {exc}"
            say(f"  flown: {rows[i].get('delivered')} delivered, holds {rows[i].get('ground_holds')} s, "
                f"makespan {rows[i].get('flown_makespan_s')} s {rows[i].get('fly_note') or ''}")


def _fails(legs: MatrixLegs, a, b) -> bool:
    try:
        legs.leg(a, b)
    except LegError:
        return True
    return False


def _instances(spec: StudySpec, world: World, points: list[Point]) -> dict[tuple, Any]:
    """One instance (k = 1) per (cell side, parcels, seed), or the error message that stopped it."""
    out: dict[tuple, Any] = {}
    for key in dict.fromkeys((p.cell_side, p.parcels, p.seed) for p in points):
        side, parcels, seed = key
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # one "station moved out of a building" per station
                out[key] = world_instance(world, None, side, parcels, 1, seed, spec.speed, spec.capacity,
                                          altitude_m=spec.altitude)
        except FleetError as exc:
            out[key] = f"instance: {exc}"
    return out


def schedule_point(instance: Instance, point: Point, params: dict[str, Any]) -> dict[str, Any]:
    """Schedule one grid point and measure it (module docstring); a task body, so plain data out."""
    try:
        s = solve(instance, point.scheduler, seed=point.seed,
                  **({} if point.scheduler in ("fcfs", "fjf") else dict(params)))
    except FleetError as exc:
        return _row(point, instance, None, str(exc))
    return _row(point, instance, s, "ok")


def _row(point: Point, instance: Instance | None, s: Any, status: str) -> dict[str, Any]:
    row: dict[str, Any] = {**point.as_dict(), **dict.fromkeys(COLUMNS[len(AXES):])}
    row.update(status=status, ground_holds=0, flown=False, legs_failed=0, fly_note="")
    if instance is not None:
        row.update(stations=len(instance.model.stations), drones=instance.model.drone_count,
                   jobs=len(instance.jobs), legs=len(needed_legs(instance)))
    if s is None:
        return row
    t = s.table
    on_time = 0
    for j, job in enumerate(t.jobs):
        last = s.operations[int(t.first[j] + t.count[j] - 1)]
        on_time += last.dropped_s <= job.release_s + point.deadline + 1e-9
    row.update(makespan_s=round(float(s.makespan), 6), on_time=round(on_time / max(len(t.jobs), 1), 6),
               energy_s=round(float(sum(o.energy_s for o in s.operations)), 6),
               drones_used=len({o.drone for o in s.operations}))
    return row
