"""The dispatcher: fly a schedule on MAVLink vehicles, hand parcels over at stations, survive failures.

:class:`Dispatcher` takes a world, a delivery :class:`~fleet.instance.Instance` (cells, stations, jobs),
the vehicles (:class:`~fleet.telemetry.VehicleSpec`: connection string, system id, home station) and a
:class:`~fleet.store.DispatchStore`; :meth:`Dispatcher.run` schedules (GA with local search by default),
then flies every operation and returns when every parcel is delivered or lost.

How it executes, and why:

* **Event-driven, in schedule order.** Each drone flies its operations in the order the schedule gives
  it, one worker thread per drone; an operation starts only when its parcel is at the pickup (put down
  by the job's previous operation, or at the depot) and the drone is home, so the order is the
  schedule's and the times are whatever the flights take. "The next operation of a job never starts
  before its parcel is at the pickup" holds by construction.
* **Hand-offs at stations only**, hovering low (the drone does not land: a PX4 mission that lands
  disarms and would need a new start): the carrying drone releases at the station, the next drone comes
  from its own home station, grabs, and flies on. Each parcel has its own spot at a station and at the
  depot, ``pad_spacing_m`` apart (see :func:`parcel_spot`), so that a gripper takes the right parcel when
  several wait at one station.
* **Failures** (:mod:`fleet.leg_flight` says how each is recognised): the drone is marked out, the
  parcel located (still at the pickup, or where the drone came down), and the remaining operations are
  re-scheduled with the drones left (:func:`fleet.schedulers.reschedule`; when that cannot place every
  operation, each orphaned operation goes to the least-loaded drone of its candidate stations). A parcel
  that came down inside a building footprint or a no-fly zone, or whose operation no drone left can fly,
  is reported lost with its position. An upload that fails after the client's retries is a failure too.
* **A grab that misses** (the vehicle says "no parcel in reach") is flown again by the same drone once
  it is home, up to ``max_attempts`` times.
* **New no-fly zones** (:meth:`Dispatcher.add_no_fly`): every flight whose remaining track crosses the
  zone is re-planned from the vehicle's position (:func:`fleet.leg_flight.rest_of_leg`) and its
  mission re-uploaded and restarted; every later leg plans around the zone and uploads the new fence.
  The fence of a vehicle already flying is not changed (it could be inside the new zone already).
* **Durable**: every state change goes to SQLite first (:mod:`fleet.store`), so ``resume`` after a kill
  re-attaches to the vehicles still flying and finishes the run without losing or repeating a delivery.

Times are the vehicles' clock, seconds (:meth:`fleet.telemetry.VehicleLinks.clock_s`); positions are
ENU metres of the world.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink
from shapely.geometry import LineString, Point

from fleet.errors import FleetError, ScheduleError
from fleet.instance import Instance
from fleet.leg_flight import Leg, LegWatch, build_leg, rest_of_leg, wait_until
from fleet.schedule import Schedule
from fleet.schedulers import reschedule, solve
from fleet.store import DispatchStore
from fleet.telemetry import VehicleLinks, VehicleSpec
from missions import fence_from_world, rally_items
from missions.errors import MissionError
from missions.items import items_match
from planner import PlanningError, Prism, World
from planner.cost import EnergyCost

__all__ = ["Dispatcher", "DispatchOptions", "DispatchError", "parcel_spot", "assign_vehicles"]


MAV_CMD_SET_MESSAGE_INTERVAL = 511
#: message id -> Hz (0: off) asked of every vehicle; in the vehicle's time.
TELEMETRY_RATES_HZ = {33: 2.0, 30: 0.0, 74: 0.0, 32: 0.0, 24: 0.0, 147: 0.5, 245: 1.0, 42: 1.0}


class DispatchError(FleetError):
    """A dispatch that cannot start: vehicles that do not match the stations, a database of another run."""


@dataclass(frozen=True)
class DispatchOptions:
    """Knobs of a run. Speeds m/s, altitudes and distances metres, times seconds."""

    algorithm: str = "ga-ls"
    seed: int = 0
    cruise_alt_m: float = 40.0
    speed_mps: float = 10.0
    clearance_m: float = 2.0
    pad_spacing_m: float = 6.0
    link_timeout_s: float = 6.0
    max_attempts: int = 3
    deadline_wall_s: float = 1800.0
    status_every_s: float = 10.0
    upload_fence: bool = True
    energy_j_per_m: float = 6.0
    hover_w: float = 150.0
    battery_j: float = 4 * 3.7 * 5000 * 3.6


def parcel_spot(base: Sequence[float], slot: int, spacing_m: float, world: World | None = None
                ) -> tuple[float, float, float]:
    """Where parcel ``slot`` (its job's index) waits at a station or depot, ENU metres: the ``slot``-th
    free point of a square spiral around ``base``, ``spacing_m`` apart, skipping points inside a building
    footprint or a no-fly zone grown by half a spacing. Deterministic, so a resumed run finds the same
    spots without storing them."""
    x0, y0 = float(base[0]), float(base[1])
    z0 = float(base[2]) if len(base) > 2 else 0.0
    shapes = [p.shape.buffer(spacing_m / 2) for p in world.prisms] if world is not None else []
    n = 0
    for ring in range(0, 50):
        cells = [(0, 0)] if ring == 0 else [(i, j) for i in range(-ring, ring + 1) for j in range(-ring, ring + 1)
                                            if max(abs(i), abs(j)) == ring]
        for i, j in cells:
            p = (round(x0 + i * spacing_m, 3), round(y0 + j * spacing_m, 3))
            if any(s.contains(Point(p)) for s in shapes):
                continue
            if n == slot:
                return (p[0], p[1], z0)
            n += 1
    raise DispatchError(f"no free spot for parcel slot {slot} near ({x0:.0f}, {y0:.0f})")


def assign_vehicles(instance: Instance, vehicles: Sequence[VehicleSpec]) -> dict[int, VehicleSpec]:
    """Schedule drone index -> vehicle: drones are numbered station by station, vehicles taken in file
    order per station. Every station needs exactly as many vehicles as it has drones."""
    table = instance.table()
    by_station: dict[int, list[VehicleSpec]] = {}
    for v in vehicles:
        if not 0 <= v.station < len(instance.model.stations):
            raise DispatchError(f"vehicle {v.id}: station {v.station} does not exist")
        by_station.setdefault(v.station, []).append(v)
    out: dict[int, VehicleSpec] = {}
    for s in range(len(instance.model.stations)):
        lo, hi = int(table.drone_ptr[s]), int(table.drone_ptr[s + 1])
        have = by_station.get(s, [])
        if len(have) != hi - lo:
            raise DispatchError(f"station {s} has {hi - lo} drone(s) in the instance but {len(have)} vehicle(s)")
        for d, v in zip(range(lo, hi), have, strict=True):
            out[d] = v
    return out


def _precedence_safe(queue: list[int], table) -> list[int]:
    """``queue`` reordered so that no operation stands before an earlier operation of its own job (a
    re-flown leg must come before the legs that follow it), otherwise in the given order."""
    out = list(queue)
    for i in range(len(out)):
        for k in range(i + 1, len(out)):
            a, b = out[i], out[k]
            if table.op_job[a] == table.op_job[b] and table.op_index[b] < table.op_index[a]:
                out[i], out[k] = b, a
    return out


@dataclass
class _Job:
    id: str
    index: int
    n_ops: int
    next_op: int = 0  # index within the job of the next operation to fly
    at: tuple[str, str | None] = ("depot", None)  # where the parcel is: depot, station, point, drone, ...
    position: tuple[float, float, float] | None = None
    status: str = "pending"


@dataclass
class _Drone:
    index: int
    spec: VehicleSpec
    queue: list[int] = field(default_factory=list)  # operation ids in schedule order
    out: bool = False
    busy: bool = False  # flying an operation
    fence_sent: bool = False
    flights: list[tuple[float, float]] = field(default_factory=list)  # (start_s, end_s) per operation


class Dispatcher:
    """See the module docstring. ``on_event(kind, data)`` is called for every event (progress display,
    the demo's fault injection); it runs in worker threads: keep it short.

    A new run: ``Dispatcher(world, instance, vehicles, db_path, options).run()``; after a crash:
    ``Dispatcher.resume(db_path).run()``.
    """

    def __init__(self, world: World, instance: Instance, vehicles: Sequence[VehicleSpec], db_path: str | Path,
                 options: DispatchOptions = DispatchOptions(),
                 on_event: Callable[[str, dict[str, Any]], None] | None = None,
                 links: VehicleLinks | None = None) -> None:
        self.world = world
        self.instance = instance
        self.table = instance.table()
        self.options = options
        self.db_path = str(db_path)
        self.store: DispatchStore | None = None
        self.on_event = on_event or (lambda kind, data: None)
        self.cost = EnergyCost()
        self.specs = list(vehicles)
        self.vehicles = assign_vehicles(instance, vehicles)
        self.links = links or VehicleLinks(vehicles)
        self._own_links = links is None
        self._cv = threading.Condition()
        self._store_lock = threading.Lock()
        self._paths: dict = {}
        self._stop = False
        self.schedule: Schedule | None = None
        self.jobs = {j: _Job(job.id, j, int(self.table.count[j])) for j, job in enumerate(self.table.jobs)}
        self.drones = {d: _Drone(d, spec) for d, spec in self.vehicles.items()}
        self.pickup_override: dict[int, tuple[float, float, float]] = {}
        self.spots: dict[tuple[str, int], tuple[float, float, float]] = {}
        self.legs: dict[int, Leg] = {}
        self._reattach: dict[int, int] = {}
        self._replan: dict[int, bool] = {}
        self._track_saved: dict[str, int] = {}

    # ---- set-up ---------------------------------------------------------------------------------
    def close(self) -> None:
        if self._own_links:
            self.links.close()
        if self.store is not None:
            self.store.close()

    def plan_schedule(self) -> Schedule:
        """Schedule the instance with :data:`DispatchOptions.algorithm`."""
        self.schedule = solve(self.instance, self.options.algorithm, seed=self.options.seed)
        self._queues_from(self.schedule)
        return self.schedule

    def _create_store(self) -> None:
        meta = {"world": self.world.to_dict(), "instance": self.instance.to_dict(),
                "vehicles": [asdict(v) for v in self.specs], "options": asdict(self.options),
                "schedule": self.schedule.to_dict()}
        ops = [(self.table.jobs[so.job].id, so.index, self.vehicles[so.drone].id) for so in self.schedule.operations]
        self.store = DispatchStore.create(self.db_path, meta, [j.id for j in self.table.jobs], ops,
                                          [v.id for v in self.specs])

    @classmethod
    def resume(cls, db_path: str | Path, on_event: Callable[[str, dict[str, Any]], None] | None = None,
               links: VehicleLinks | None = None) -> Dispatcher:
        """The run recorded in ``db_path``, ready to :meth:`run` on from where it was."""
        store = DispatchStore.open(db_path)
        meta = store.meta()
        try:
            world = World.from_dict(meta["world"], source=f"{db_path}: world")
            instance = Instance.from_dict(meta["instance"], source=f"{db_path}: instance")
            vehicles = [VehicleSpec(**v) for v in meta["vehicles"]]
            options = DispatchOptions(**meta["options"])
        except (KeyError, TypeError) as exc:
            raise DispatchError(f"{db_path}: not a complete dispatch run ({exc})") from None
        d = cls(world, instance, vehicles, db_path, options, on_event, links)
        d.store = store
        d.schedule = Schedule.from_dict(d.table, meta["schedule"], source=f"{db_path}: schedule")
        d._restore()
        return d

    def _restore(self) -> None:
        ops = self.store.operations()
        jobs = self.store.jobs()
        by_id = {j.id: j for j in self.jobs.values()}
        for jid, row in jobs.items():
            job = by_id[jid]
            job.status = row["status"]
            job.next_op = sum(1 for o in ops if o["job"] == jid and o["status"] == "done")
            c = self.store.custody(jid)
            if c is not None:
                job.at, job.position = (c.kind, c.holder), c.position
                if c.kind == "point" and job.status != "lost":
                    self.pickup_override[job.index] = c.position
        for vid, row in self.store.vehicles().items():
            for d in self.drones.values():
                if d.spec.id == vid and row["status"] == "out":
                    d.out = True
        drone_of = {d.spec.id: d.index for d in self.drones.values()}
        op_id = {(self.table.jobs[int(self.table.op_job[o])].id, int(self.table.op_index[o])): o
                 for o in range(self.table.n_ops)}
        start = {so.op: (so.start_s, so.op) for so in self.schedule.operations}
        planned = {so.op: so.drone for so in self.schedule.operations}
        for d in self.drones.values():
            d.queue = []
        for row in sorted(ops, key=lambda r: start.get(op_id[(r["job"], r["index"])], (math.inf, 0))):
            o = op_id[(row["job"], row["index"])]
            job = self.jobs[int(self.table.op_job[o])]
            if row["status"] in ("done", "failed") or job.status in ("delivered", "lost"):
                continue
            d = drone_of.get(row["drone"]) if row["drone"] else planned.get(o)
            if d is None or self.drones[d].out:
                continue
            if row["status"] == "active":
                self.drones[d].queue.insert(0, o)
                self._reattach[d] = o
            else:
                self.drones[d].queue.append(o)
        self.store.log("resumed", self.links.clock_s(), reattach=[self.drones[d].spec.id for d in self._reattach])

    def _queues_from(self, schedule: Schedule) -> None:
        for d in self.drones.values():
            d.queue = []
        for so in sorted(schedule.operations, key=lambda o: (o.start_s, o.op)):
            if so.index >= self.jobs[so.job].next_op and not self.drones[so.drone].out:
                self.drones[so.drone].queue.append(so.op)

    def spot(self, key: str, base, job: int) -> tuple[float, float, float]:
        """The parcel spot of ``job`` at a station or depot ``key`` (see :func:`parcel_spot`)."""
        if (key, job) not in self.spots:
            self.spots[(key, job)] = parcel_spot(base, job, self.options.pad_spacing_m, self.world)
        return self.spots[(key, job)]

    def depot_spot(self, job: int) -> tuple[float, float, float]:
        """Where job ``job``'s parcel waits at its depot (ENU metres): place it there."""
        jb = self.table.jobs[job]
        depot = next(d for d in self.instance.model.depots if d.id == jb.depot)
        return self.spot(depot.id, (depot.x, depot.y, depot.z), job)

    def _pickup(self, op: int) -> tuple[float, float, float]:
        o = self.table.operations[op]
        if o.job in self.pickup_override:
            return self.pickup_override[o.job]
        if o.index == 0:
            return self.depot_spot(o.job)
        s = self.instance.model.stations[o.pickup_station]
        return self.spot(f"s{s.id}", s.position, o.job)

    def _dropoff(self, op: int) -> tuple[float, float, float]:
        o = self.table.operations[op]
        if o.dropoff_station is None:
            return tuple(float(v) for v in o.dropoff)
        s = self.instance.model.stations[o.dropoff_station]
        return self.spot(f"s{s.id}", s.position, o.job)

    # ---- running --------------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Fly every operation until each parcel is delivered or lost; returns :meth:`summary`."""
        if self.store is None:
            if self.schedule is None:
                self.plan_schedule()
            self._create_store()
        self._event("schedule", None, None, makespan_s=self.schedule.makespan, algorithm=self.schedule.algorithm,
                    operations=len(self.schedule.operations), resumed=bool(self._reattach))
        self._wait_vehicles()
        workers = [threading.Thread(target=self._worker, args=(d,), name=f"drone {d.spec.id}", daemon=True)
                   for d in self.drones.values()]
        for w in workers:
            w.start()
        deadline = time.monotonic() + self.options.deadline_wall_s
        next_save = next_status = 0.0
        with self._cv:
            while not self._finished() and time.monotonic() < deadline:
                self._cv.wait(timeout=0.5)
                if time.monotonic() >= next_save:
                    self._save_tracks()
                    next_save = time.monotonic() + 2.0
                if time.monotonic() >= next_status:
                    self._event("status", None, None, **self.status())
                    next_status = time.monotonic() + self.options.status_every_s
            self._stop = True
            self._cv.notify_all()
        for w in workers:
            w.join(timeout=30)
        with self._cv:
            for j in self.jobs.values():
                if j.status not in ("delivered", "lost"):
                    self._lose(j, "the run ended before it was delivered")
            self._save_tracks()
        return self.summary()

    def status(self) -> dict[str, int]:
        """Counts for a live display: parcels delivered, lost, in a gripper, waiting; drones flying, out."""
        jobs = list(self.jobs.values())
        return {"delivered": sum(j.status == "delivered" for j in jobs), "lost": sum(j.status == "lost" for j in jobs),
                "carried": sum(j.at[0] == "drone" and j.status == "in_transit" for j in jobs),
                "waiting": sum(j.at[0] != "drone" and j.status in ("pending", "in_transit") for j in jobs),
                "parcels": len(jobs), "flying": sum(d.busy for d in self.drones.values()),
                "out": sum(d.out for d in self.drones.values())}

    def _save_tracks(self) -> None:
        for d in self.drones.values():
            track = self.links.track(d.spec.id)
            done = self._track_saved.get(d.spec.id, 0)
            if len(track) > done:
                with self._store_lock:
                    self.store.add_track(d.spec.id, track[done:])
                self._track_saved[d.spec.id] = len(track)

    def _wait_vehicles(self) -> None:
        """Wait for every vehicle's heartbeat and turn its telemetry down to what the dispatcher reads
        (a swarm at a high speed-up would otherwise send more than one Python process can parse)."""
        for d in self.drones.values():
            client = self.links.client(d.spec.id)
            try:
                client.wait_vehicle(d.spec.sysid, timeout_s=20.0)
            except MissionError as exc:
                self._drone_failed(d, None, "link-lost", str(exc), self.links.clock_s())
                continue
            for msg_id, hz in TELEMETRY_RATES_HZ.items():  # fire and forget: a lost one costs only CPU
                client.conn.send(mavlink.MAVLink_command_long_message(
                    d.spec.sysid, 1, MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / hz if hz > 0 else -1,
                    0, 0, 0, 0, 0), system=d.spec.sysid)

    def _finished(self) -> bool:
        """Every parcel delivered or lost, and every drone that flew is back (or out)."""
        return (all(j.status in ("delivered", "lost") for j in self.jobs.values())
                and not any(d.busy for d in self.drones.values()))

    def _worker(self, d: _Drone) -> None:
        if d.index in self._reattach:
            d.busy = True
            try:
                self._reattach_flight(d, self._reattach.pop(d.index))
            except Exception as exc:  # noqa: BLE001 - a worker must never die silently
                self._drone_failed(d, d.queue[0] if d.queue else None, "dispatcher-error",
                                   f"{type(exc).__name__}: {exc}", self.links.clock_s())
                return
            finally:
                with self._cv:
                    d.busy = False
                    self._cv.notify_all()
        while True:
            with self._cv:
                while not self._stop and not d.out and not self._ready(d):
                    self._cv.wait(timeout=0.5)
                if self._stop or d.out:
                    return
                op = d.queue[0]
            d.busy = True
            try:
                self._fly(d, op)
            except Exception as exc:  # noqa: BLE001 - a worker must never die silently
                self._drone_failed(d, op, "dispatcher-error", f"{type(exc).__name__}: {exc}", self.links.clock_s())
                return
            finally:
                with self._cv:
                    d.busy = False
                    self._cv.notify_all()

    def _ready(self, d: _Drone) -> bool:
        if not d.queue:
            return False
        o = self.table.operations[d.queue[0]]
        job = self.jobs[o.job]
        return job.status in ("pending", "in_transit") and job.next_op == o.index and job.at[0] != "drone"

    # ---- one operation --------------------------------------------------------------------------
    def _build_leg(self, d: _Drone, op: int) -> Leg:
        home = self.instance.model.stations[d.spec.station].position
        leg = build_leg(self.world, home, self._pickup(op), self._dropoff(op),
                        cruise_alt_m=self.options.cruise_alt_m, speed_mps=self.options.speed_mps,
                        clearance_m=self.options.clearance_m, cost=self.cost, path_cache=self._paths)
        self.legs[op] = leg
        return leg

    def _fly(self, d: _Drone, op: int) -> None:
        o = self.table.operations[op]
        job = self.jobs[o.job]
        try:
            leg = self._build_leg(d, op)
        except PlanningError as exc:  # the leg cannot be flown by anyone: the parcel stays where it is
            with self._cv:
                d.queue.pop(0)
                self._lose(job, f"leg {o.index} cannot be planned: {exc}")
                self._cv.notify_all()
            return
        client, sysid = self.links.client(d.spec.id), d.spec.sysid
        # a drone leaves only from home, on the ground (after a resume it may still be flying back)
        wait_until(lambda: (s := self.links.state(d.spec.id)).on_ground and not s.armed, 600.0, 0.1)
        now = self.links.clock_s()
        planned_j = self.options.energy_j_per_m * leg.cost + self.options.hover_w * leg.duration_s
        with self._store_lock:
            self.store.start_operation(job.id, o.index, d.spec.id, now, battery_pct=self.links.state(d.spec.id)
                                       .battery_pct, planned_j=planned_j, planned_s=leg.duration_s,
                                       length_m=leg.length_m)
        self._event("operation-started", d, job, index=o.index, planned_duration_s=leg.duration_s)
        try:
            if self.options.upload_fence and not d.fence_sent:
                client.upload(fence_from_world(self.world), system=sysid)
                stations = [s.position for s in self.instance.model.stations]
                client.upload(rally_items(stations, self.world.origin), system=sysid)
                d.fence_sent = True
            client.upload(leg.items, system=sysid, verify=True)
            client.arm(system=sysid)
            client.start_mission(system=sysid)
        except MissionError as exc:
            self._drone_failed(d, op, "upload-failed", str(exc), self.links.clock_s())
            return
        self._follow(d, op, leg, start_s=now)

    def _reattach_flight(self, d: _Drone, op: int) -> None:
        """Resume: the operation was under way when the dispatcher stopped. If the vehicle holds this
        leg's mission (read back and compared) and flew it, follow it on; otherwise fly it anew."""
        leg = self._build_leg(d, op)
        client, sysid = self.links.client(d.spec.id), d.spec.sysid
        try:
            on_board = client.download(system=sysid)
        except MissionError:
            on_board = ()
        state = self.links.state(d.spec.id)
        progress = client.mission_progress(sysid)
        same = items_match(on_board, leg.items)
        flown = state.in_air or state.armed or progress.state == 5 or progress.current > 1
        job = self.jobs[self.table.operations[op].job]
        if not (same and flown):
            self._event("reattach", d, job, flying=False)
            return
        with self._store_lock:
            start = self.store.events("operation-started")
        start_s = next((e["t_s"] for e in reversed(start) if e["job"] == job.id and e["vehicle"] == d.spec.id),
                       self.links.clock_s())
        self._event("reattach", d, job, flying=True)
        self._follow(d, op, leg, start_s=start_s, attached=True,
                     grabbed=job.at == ("drone", d.spec.id))

    def _follow(self, d: _Drone, op: int, leg: Leg, start_s: float, grabbed: bool = False,
                attached: bool = False) -> None:
        o = self.table.operations[op]
        job = self.jobs[o.job]
        home = self.instance.model.stations[d.spec.station].position
        watch = LegWatch(self.links, d.spec.id, self.world, leg, home, grabbed=grabbed, attached=attached,
                         link_timeout_s=self.options.link_timeout_s)
        final = o.dropoff_station is None
        while not self._stop:
            if self._replan.pop(d.index, False):
                replanned = self._replan_flight(d, op, watch, home)
                if replanned is not None:
                    leg, watch = replanned
            for ev in watch.poll():
                if ev.kind == "grabbed":
                    with self._cv:
                        job.at, job.position = ("drone", d.spec.id), ev.position
                        with self._store_lock:
                            self.store.record_custody(job.id, "drone", d.spec.id, ev.position, ev.t_s, "grabbed")
                    self._event("grabbed", d, job, index=o.index)
                elif ev.kind == "released":
                    self._put_down(d, op, ev.t_s, final)
                elif ev.kind == "done":
                    self._operation_done(d, op, start_s, ev.t_s, watch.missed_grab)
                    return
                else:
                    position = ev.position
                    if job.at == ("drone", d.spec.id) and ev.kind != "link-lost":
                        position = self._where_it_came_down(d, watch) or position
                    self._drone_failed(d, op, ev.kind, ev.detail, ev.t_s, position)
                    return
            time.sleep(0.05)

    def _replan_flight(self, d: _Drone, op: int, watch: LegWatch, home):
        """Re-plan the rest of a flight from where the vehicle is (a no-fly zone appeared on its way),
        upload it and start it; returns the new (leg, watch), or None when it could not be done (the
        vehicle then flies on with its old mission and the failure checks still apply)."""
        here = watch.position_enu()
        if here is None:
            return None
        try:
            leg = rest_of_leg(self.world, here, home, self._pickup(op), self._dropoff(op), grabbed=watch.grabbed,
                              released=watch.released, cruise_alt_m=self.options.cruise_alt_m,
                              speed_mps=self.options.speed_mps, clearance_m=self.options.clearance_m, cost=self.cost)
            client, sysid = self.links.client(d.spec.id), d.spec.sysid
            client.upload(leg.items, system=sysid, verify=True)
            client.start_mission(system=sysid)
        except (PlanningError, MissionError) as exc:
            self._event("replan-failed", d, self.jobs[self.table.operations[op].job], reason=str(exc))
            return None
        self.legs[op] = leg
        o = self.table.operations[op]
        with self._store_lock:
            self.store.log("replanned", self.links.clock_s(), d.spec.id, self.jobs[o.job].id, index=o.index,
                           from_enu=list(here), items=len(leg.items))
        self._event("replanned", d, self.jobs[o.job], index=o.index, items=len(leg.items))
        new = LegWatch(self.links, d.spec.id, self.world, leg, home, grabbed=watch.grabbed, released=watch.released,
                       missed_grab=watch.missed_grab, link_timeout_s=self.options.link_timeout_s)
        new.started_s = watch.started_s
        return leg, new

    def add_no_fly(self, zone: Prism) -> list[str]:
        """A new no-fly zone, now: every later leg plans around it (and uploads the new fence), and every
        flight whose remaining track crosses it is re-planned from where the vehicle is and re-uploaded.
        Returns the vehicles asked to re-plan."""
        with self._cv:
            self.world = replace(self.world, no_fly=self.world.no_fly + (zone,))
            self._paths.clear()
            for d in self.drones.values():
                d.fence_sent = False
            shape = zone.shape
            hit = []
            for d in self.drones.values():
                leg = self.legs.get(d.queue[0]) if d.busy and d.queue else None
                if leg is None:
                    continue
                low = leg.track[:, 2] <= zone.zmax
                if low.any() and LineString(leg.track[:, :2]).intersects(shape):
                    self._replan[d.index] = True
                    hit.append(d.spec.id)
        with self._store_lock:
            self.store.set_meta("world", self.world.to_dict())  # a resumed run plans around it too
            self.store.log("no-fly-added", self.links.clock_s(), zone=zone.to_dict(), replanned=hit)
        self._event("no-fly-added", None, None, zone=zone.id, replanning=hit)
        return hit

    def _where_it_came_down(self, d: _Drone, watch: LegWatch, timeout_s: float = 60.0):
        """The failed vehicle's position once it is on the ground (the parcel falls with it), ENU metres;
        None if it goes silent first. A falling drone keeps moving for a while after it says so."""
        ok = wait_until(lambda: self.links.state(d.spec.id).on_ground
                        or self.links.silent_s(d.spec.id) > self.options.link_timeout_s, timeout_s, 0.05)
        if not ok or self.links.silent_s(d.spec.id) > self.options.link_timeout_s:
            return None
        time.sleep(0.3)  # one more position report after touching down
        return watch.position_enu()

    def _put_down(self, d: _Drone, op: int, t_s: float, final: bool) -> None:
        o = self.table.operations[op]
        job = self.jobs[o.job]
        where = self._dropoff(op)
        at = ("destination", job.id) if final else ("station", f"s{o.dropoff_station}")
        with self._cv:
            with self._store_lock:
                self.store.finish_operation(job.id, o.index, d.spec.id, t_s, at, where, final)
            job.at, job.position = at, where
            job.next_op = o.index + 1
            job.status = "delivered" if final else "in_transit"
            self.pickup_override.pop(o.job, None)
            self._cv.notify_all()
        self._event("delivered" if final else "handed-off", d, job, index=o.index, at=at[1])

    def _operation_done(self, d: _Drone, op: int, start_s: float, t_s: float, missed: bool) -> None:
        o = self.table.operations[op]
        job = self.jobs[o.job]
        with self._cv:
            d.flights.append((start_s, t_s))
            with self._store_lock:
                self.store.log("operation-done", t_s, d.spec.id, job.id, index=o.index, start_s=start_s,
                               battery_pct=self.links.state(d.spec.id).battery_pct, missed_grab=missed)
            if missed:
                with self._store_lock:
                    self.store.fail_operation(job.id, o.index, d.spec.id, t_s, "grab missed: no parcel in reach")
                    failed = self.store.events("operation-failed")
                attempts = sum(1 for e in failed if e["job"] == job.id and e["index"] == o.index)
                if attempts >= self.options.max_attempts:
                    d.queue.pop(0)
                    self._lose(job, f"grab missed {attempts} times")
            else:
                d.queue.pop(0)
            self._cv.notify_all()
        self._event("operation-done", d, job, index=o.index, missed_grab=missed)

    # ---- failures ---------------------------------------------------------------------------------
    def _drone_failed(self, d: _Drone, op: int | None, kind: str, detail: str, t_s: float,
                      position: tuple[float, float, float] | None = None) -> None:
        handled = "rescheduled"
        with self._cv:
            d.out = True
            if op is not None:
                o = self.table.operations[op]
                job = self.jobs[o.job]
                if job.at[0] == "drone" and job.at[1] == d.spec.id:
                    handled = self._parcel_came_down(job, position, t_s, kind, d.spec.id)
                if job.status not in ("delivered", "lost") and job.next_op == o.index:
                    with self._store_lock:
                        self.store.fail_operation(job.id, o.index, d.spec.id, t_s, f"{kind}: {detail}")
            with self._store_lock:
                self.store.vehicle_out(d.spec.id, t_s, kind, handled, detail)
            self._reschedule(d, op)
            self._cv.notify_all()
        self._event("failure", d, None, failure=kind, detail=detail, handled_by=handled)

    def _parcel_came_down(self, job: _Job, position, t_s: float, kind: str, vehicle: str) -> str:
        """Where a parcel is after its carrier failed. A silent carrier may still be flying with it: the
        parcel is lost at its last known position; otherwise it lies under the vehicle."""
        if position is None:
            s = self.links.state(vehicle)
            if s.lat is not None:
                p = self.world.from_geodetic([[s.lat, s.lon, s.alt_m]])[0]
                position = (float(p[0]), float(p[1]), float(p[2]))
        if position is None or kind == "link-lost":
            self._lose(job, f"its carrier {vehicle} failed ({kind}) with it on board", position)
            return "parcel lost with its carrier" + ("" if position else " (position unknown)")
        ground = (position[0], position[1], 0.0)
        inside = [p for p in self.world.prisms if p.shape.contains(Point(ground[:2]))]
        if inside:
            self._lose(job, f"came down inside {inside[0].id or 'an obstacle'}", ground)
            return f"parcel lost in {inside[0].id or 'an obstacle'}"
        job.at, job.position = ("point", None), ground
        self.pickup_override[job.index] = ground
        with self._store_lock:
            self.store.record_custody(job.id, "point", None, ground, t_s, "dropped")
        return "rescheduled; parcel recovered from where it came down"

    def _lose(self, job: _Job, reason: str, position=None) -> None:
        if job.status in ("delivered", "lost"):
            return
        where = position or job.position or (math.nan, math.nan, math.nan)
        job.status, job.position = "lost", where
        with self._store_lock:
            self.store.parcel_lost(job.id, self.links.clock_s(), where, reason)
        for dr in self.drones.values():
            dr.queue = [o for o in dr.queue if self.table.operations[o].job != job.index]
        self._event("parcel-lost", None, job, reason=reason)

    def _reschedule(self, failed: _Drone, op: int | None) -> None:
        """Called with the condition held: give the failed drone's operations to the drones left."""
        removed = sorted(d.index for d in self.drones.values() if d.out)
        orphans = [o for o in failed.queue if self.jobs[self.table.operations[o].job].status not in
                   ("delivered", "lost")]
        failed.queue = []
        if not orphans:
            return
        base = self.schedule.operations[op] if op is not None else None
        now_s = (base.start_s + 1e-6) if base is not None else 0.0
        assigned: dict[int, int] = {}
        try:
            new = reschedule(self.schedule, now_s, removed, algorithm="fjf", seed=self.options.seed)
            assigned = {so.op: so.drone for so in new.operations}
            self.schedule = new
        except ScheduleError:
            pass
        moves = []
        for o in orphans:
            d = assigned.get(o)
            if d is None or self.drones[d].out:
                d = self._least_loaded(o)
            if d is None:
                self._lose(self.jobs[self.table.operations[o].job], "no drone left can fly its next leg")
                continue
            self.drones[d].queue.append(o)
            moves.append((o, d))
        order = {so.op: (so.start_s, so.op) for so in self.schedule.operations}
        for dr in self.drones.values():
            head = dr.queue[:1] if dr.busy else []  # the operation it is flying stays first
            rest = sorted(dr.queue[len(head):], key=lambda o: order.get(o, (math.inf, o)))
            dr.queue = head + _precedence_safe(rest, self.table)
        with self._store_lock:
            self.store.assign([(self.jobs[self.table.operations[o].job].id, self.table.operations[o].index,
                                self.drones[d].spec.id) for o, d in moves], self.links.clock_s(),
                              f"{failed.spec.id} out")

    def _least_loaded(self, op: int) -> int | None:
        stations = {int(self.table.opt_station[k]) for k in range(self.table.opt_ptr[op], self.table.opt_ptr[op + 1])}
        candidates = [d for d in self.drones.values() if not d.out and d.spec.station in stations]
        return min(candidates, key=lambda d: (len(d.queue), d.index)).index if candidates else None

    # ---- reporting ------------------------------------------------------------------------------
    def _event(self, kind: str, d: _Drone | None, job: _Job | None, **data: Any) -> None:
        data = {"t_s": self.links.clock_s(), "vehicle": d.spec.id if d else None, "job": job.id if job else None,
                **data}
        try:
            self.on_event(kind, data)
        except Exception:  # noqa: BLE001 - a display must not stop the fleet
            pass

    def summary(self) -> dict[str, Any]:
        """The run's report (:func:`fleet.dispatch_report.build_report`), from the store alone."""
        from fleet.dispatch_report import build_report

        return build_report(self.store, self.world, self.table, self.vehicles, self.options)
