"""The dispatch core: sans-I/O decisions over one run, its state in the SQLite store.

:meth:`DispatchCore.handle` takes one event (:mod:`fleet.dispatch.events`: a vehicle's snapshot, the end
of an upload or read-back, a new order, a no-fly zone, a tick) at ``now_s`` on the dispatcher's clock,
writes what changed to the store (one transaction per change) and returns the actions for the driver
(upload and start, read back, notify). It never sleeps, never reads a clock, never talks to a vehicle:
the tests drive it with a fake clock and hand-made snapshots.

The store is the one source of truth: which drone flies which operation in what order (``operations``
rows and their ranks), where each parcel is (``custody``), which vehicles are out, the leg each flight
flies. What the core holds in memory is derived: the world and operation table (from ``meta``), the
latest snapshot of each vehicle, and a :class:`~fleet.dispatch.operation.LegWatch` per flight under way
(rebuilt from the stored leg on resume). How it decides:

* **By the timetable** (:mod:`fleet.dispatch.departures`, :mod:`fleet.dispatch.timetable`): each drone
  flies its queue in order, each leg reserved ahead at its planned take-off (a later start is a ground
  hold), uploaded while the drone waits on the ground and started at that time; with
  ``timetable=False`` a drone takes its next leg when it is ready (first come, first served).
* **Remote ID**: a leg does not take off on a vehicle whose Remote ID is not healthy, where the
  operation requires it (``options.require_remote_id``;
  :meth:`~fleet.dispatch.departures.Departures.remote_id_refusal`).
* **Hand-offs at stations**, hovering low; each parcel has its own spot (:mod:`fleet.dispatch.parcels`).
* **Failures** (:mod:`fleet.dispatch.operation` says how each is recognised) mark the vehicle out at
  once; a parcel on board is placed where the vehicle last reported itself once it has come to rest
  (lost if that is inside a building or no-fly zone, or if the link was lost); the failed drone's
  operations are re-planned onto the drones left (:mod:`fleet.dispatch.assignment`).
* **A missed grab** is flown again by the same drone, up to ``max_attempts`` times.
* **New orders** are inserted into the running plan (frozen flights, insertion, local search).
* **New no-fly zones**: every flight whose remaining track crosses the zone is re-planned from where the
  vehicle is and restarted; every later leg plans around it and uploads the new fence. The world's zones
  with time windows (:mod:`fleet.dispatch.zone_windows`) are such zones, added and lifted by the ticks.
* **Resume**: a store reopened after a kill: each flight that was under way is read back from its
  vehicle; if it still holds the stored leg and flew it, the core follows it on, else flies it anew.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, replace
from typing import Any

from fleet.dispatch.airspace import AirspaceError, flight_slots
from fleet.dispatch.assignment import queue_heads
from fleet.dispatch.departures import Departures
from fleet.dispatch.events import (
    Action,
    CancelOrder,
    Event,
    IoDone,
    NewOrder,
    NewOrders,
    NoFly,
    Notify,
    ReadBack,
    Snapshot,
    Tick,
    Upload,
)
from fleet.dispatch.operation import Flight, Leg, LegEvent, LegWatch
from fleet.dispatch.options import DispatchOptions, assign_vehicles
from fleet.dispatch.parcels import Spots
from fleet.dispatch.recovery import Recovery
from fleet.dispatch.store import ENDED, DispatchStore, OperationRow
from fleet.dispatch.timetable import queue_ranks
from fleet.dispatch.zone_windows import ZoneWindows
from fleet.instance import Instance
from fleet.schedule import Schedule
from fleet.telemetry import VehicleSpec
from missions import fence_from_world, rally_items
from missions.builder import GRIPPER_GRAB, GRIPPER_RELEASE
from planner import PlanningError, Prism, World
from planner.cost import EnergyCost

__all__ = ["DispatchCore", "Flight"]


class DispatchCore(Recovery, Departures):
    """See the module docstring. Build with :meth:`create` (a new run) or :meth:`open` (resume)."""

    def __init__(self, store: DispatchStore, world: World, instance: Instance, vehicles: Sequence[VehicleSpec],
                 options: DispatchOptions, schedule: Schedule | None = None,
                 timed_zones: Sequence[Prism] = ()) -> None:
        """``world``: the run's world without its windowed zones (those in force, on a resume);
        ``timed_zones``: the windowed zones, applied in their windows (:attr:`zone_windows`)."""
        self.store, self.world, self.options = store, world, options
        self.zone_windows = ZoneWindows(timed_zones, options.zone_lead_s,
                                        store.meta().get("zones_epoch_unix_s") if timed_zones else None)
        self.specs = list(vehicles)
        self.vehicles = assign_vehicles(instance, vehicles)
        self.drone_of = {spec.id: d for d, spec in self.vehicles.items()}
        self.schedule = schedule
        self.cost = EnergyCost()
        self.snaps: dict[str, Snapshot] = {}
        self.flights: dict[str, Flight] = {}
        self.settling: dict[str, tuple[Flight, float, str]] = {}  # vehicle -> (flight, since_s, failure kind)
        self.awaiting_readback: set[str] = set()
        self.fence_sent: set[str] = set()
        self.held: dict[str, tuple[float, float]] = {}  # vehicle -> (hold began, start it waits for), s
        self.paths: dict = {}
        self.reserved: dict[str, tuple[tuple[str, int], Leg, float]] = {}  # vehicle -> (op, leg, take-off s)
        self.done = False
        self.init_departures("new" if options.timetable else "off")
        self._set_instance(instance)
        self.slots = flight_slots(world, instance, self.spots, options)

    def _set_instance(self, instance: Instance) -> None:
        self.instance = instance
        self.table = instance.table()
        self.job_index = {j.id: i for i, j in enumerate(self.table.jobs)}
        self.spots = Spots(self.world, instance, self.table, self.options.pad_spacing_m) if not hasattr(
            self, "spots") else self.spots.grown(self.world, instance, self.table)

    # ---- construction --------------------------------------------------------------------------------
    @classmethod
    def create(cls, path, world: World, instance: Instance, vehicles: Sequence[VehicleSpec],
               options: DispatchOptions, schedule: Schedule, *, force_new: bool = False, paths: dict | None = None,
               prediction: dict | None = None) -> DispatchCore:
        """A new run recorded in ``path`` (refused if the file exists, unless ``force_new``); ``paths``: a
        planner cache to start from, ``prediction``: :func:`fleet.dispatch.preflight.predict`'s figures."""
        table = instance.table()
        drones = assign_vehicles(instance, vehicles)
        figures = {k: v for k, v in (prediction or {}).items() if k not in ("starts", "ops")}  # per op: not kept
        timed = tuple(z for z in world.no_fly if z.windows)  # applied in their windows (zone_windows)
        if timed:
            world = replace(world, no_fly=tuple(z for z in world.no_fly if not z.windows))
        meta = {"world": world.to_dict(), "instance": instance.to_dict(), "vehicles": [asdict(v) for v in vehicles],
                "options": asdict(options), "schedule": schedule.to_dict(),
                **({"prediction": figures} if prediction else {}),
                **({"timed_zones": [z.to_dict() for z in timed]} if timed else {})}
        ranks = queue_ranks(schedule)
        ops = [(table.jobs[so.job].id, so.index, drones[so.drone].id, ranks[so.op]) for so in schedule.operations]
        store = DispatchStore.create(path, meta, [j.id for j in table.jobs], ops, [v.id for v in vehicles],
                                     force_new=force_new)
        core = cls(store, world, instance, vehicles, options, schedule, timed)
        if paths is not None:
            core.paths = paths
        return core

    @classmethod
    def open(cls, store: DispatchStore) -> DispatchCore:
        """The run recorded in ``store``, to resume it: flights under way are read back first."""
        core = cls.from_store(store)
        core.tt_phase = "running" if core.tt_phase != "off" else "off"  # flights under way: no warm-up
        for row in store.operations():
            if row.status == "active" and row.leg is not None and row.drone in core.drone_of:
                op = core.op_id(row.job, row.index)
                leg = Leg.from_json(row.leg)
                home = core.spots.home(core.drone_of[row.drone])
                core.flights[row.drone] = Flight(op, row.job, row.index, core._watch(leg, home,
                                                    row.started_at_s or 0.0), uploading=True)
                core.awaiting_readback.add(row.drone)
                if core.slots is not None:
                    core.slots.restore(row.drone, leg, row.started_at_s or 0.0)
        return core

    def start(self, now_s: float) -> list[Action]:
        """The first actions of a run: read back the flights a resumed run was following."""
        resumed = bool(self.store.events("resumed")) or bool(self.awaiting_readback) or bool(self.store.events(
            "operation-started"))
        if resumed:
            self.store.log("resumed", now_s, reattach=sorted(self.awaiting_readback))
        return [ReadBack(v) for v in sorted(self.awaiting_readback)]

    def _watch(self, leg: Leg, home, started_s: float) -> LegWatch:
        return LegWatch(leg, home, started_s, link_timeout_s=self.options.link_timeout_s)

    def op_id(self, job: str, index: int) -> int:
        return int(self.table.first[self.job_index[job]]) + int(index)

    # ---- events ---------------------------------------------------------------------------------------
    def handle(self, event: Event, now_s: float) -> list[Action]:
        """Apply one event (module docstring); returns the actions it calls for."""
        self.clock_s = now_s
        if isinstance(event, Snapshot):
            return self._snapshot(event, now_s)
        if isinstance(event, IoDone):
            return self._io_done(event, now_s)
        if isinstance(event, NewOrder):
            return self.add_orders((event.job,), now_s)
        if isinstance(event, NewOrders):
            return self.add_orders(event.jobs, now_s)
        if isinstance(event, NoFly):
            return self.lift_no_fly(event.zone.id, now_s) if event.lifted else self.add_no_fly(event.zone, now_s)
        if isinstance(event, CancelOrder):
            return self.cancel_order(event.job, now_s)
        if isinstance(event, Tick):
            return self._tick(now_s)
        raise TypeError(f"not a dispatch event: {event!r}")

    def _snapshot(self, s: Snapshot, now_s: float) -> list[Action]:
        self.snaps[s.vehicle] = s
        if s.vehicle in self.settling:
            return self.settle(s, now_s)
        f = self.flights.get(s.vehicle)
        if f is None or s.vehicle in self.awaiting_readback:
            return []
        if f.uploading:  # not started yet: only a link loss counts
            return self._failed(s.vehicle, LegEvent("link-lost", s.position, f"nothing heard for {s.silent_s:.1f} s"),
                                now_s) if s.silent_s > self.options.link_timeout_s else []
        out: list[Action] = []
        attached = f.watch.attached
        events = f.watch.observe(s, now_s)
        if f.watch.attached and not attached and f.mission_start_s is None:
            f.mission_start_s = now_s
            if f.planned_takeoff_s is not None:  # started by a Start: the arm-and-start, measured
                self.link.starts_s.append(now_s - f.watch.started_s)
            self.store.log("took-off", now_s, s.vehicle, f.job, index=f.index, planned_s=f.planned_takeoff_s)
            if self.slots is not None:
                self.slots.started(s.vehicle, f.watch.leg, now_s)
        for ev in events:
            out += self._leg_event(s.vehicle, f, ev, now_s)
            if s.vehicle not in self.flights:
                break
        return out

    def _leg_event(self, v: str, f: Flight, ev: LegEvent, now_s: float) -> list[Action]:
        o = self.table.operations[f.op]
        if ev.kind == "grabbed":
            self.store.record_custody(f.job, "drone", v, ev.position, now_s, "grabbed")
            return [self._note("grabbed", v, f.job, index=f.index)]
        if ev.kind == "released":
            final = o.dropoff_station is None
            at = ("destination", f.job) if final else (
                "station", f"s{self.instance.model.stations[o.dropoff_station].id}")
            self.store.finish_operation(f.job, f.index, v, now_s, at, self.spots.dropoff(f.op), final)
            return [self._note("delivered" if final else "handed-off", v, f.job, index=f.index, at=at[1])]
        if ev.kind == "done":
            return self._operation_done(v, f, now_s)
        return self._failed(v, ev, now_s)

    def _operation_done(self, v: str, f: Flight, now_s: float) -> list[Action]:
        del self.flights[v]
        self.tt_dirty = True  # its parcel is down, its drone home: what waited on them can be planned
        if self.slots is not None:
            self.slots.end(v, now_s)
        s = self.snaps.get(v)
        missed = f.watch.missed_grab
        energy = None if s is None or s.energy_j is None or f.energy0_j is None else s.energy_j - f.energy0_j
        flown_from = f.mission_start_s if f.mission_start_s is not None else f.watch.started_s
        self.store.log("operation-done", now_s, v, f.job, index=f.index, start_s=f.watch.started_s,
                       battery_pct=s.battery_pct if s else None, energy_used_j=energy, missed_grab=missed,
                       planned_s=f.watch.leg.duration_s, planned_j=f.watch.leg.energy_j,
                       mission_start_s=f.mission_start_s, flown_s=now_s - flown_from)
        out = [self._note("operation-done", v, f.job, index=f.index, missed_grab=missed)]
        if missed:
            self.store.fail_operation(f.job, f.index, v, now_s, "grab missed: no parcel in reach", keep_drone=True)
            attempts = sum(1 for e in self.store.events("operation-failed") if e.job == f.job
                           and e.data["index"] == f.index)
            if attempts >= self.options.max_attempts:
                out += self.lose(f.job, f"grab missed {attempts} times", now_s)
        return out

    def _failed(self, v: str, ev: LegEvent, now_s: float) -> list[Action]:
        return self.vehicle_failed(v, ev.kind, ev.detail, ev.position, now_s)

    def _io_done(self, e: IoDone, now_s: float) -> list[Action]:
        if e.kind == "upload" and e.vehicle in self.uploading:
            return self.upload_answered(e.vehicle, e.error, now_s)
        f = self.flights.get(e.vehicle)
        if f is None:
            return []
        if e.kind == "readback":
            return self.reattach(e, f, now_s)
        if e.error is not None:
            return self._failed(e.vehicle, LegEvent("upload-failed", self._position(e.vehicle), e.error), now_s)
        f.uploading = False
        return []

    # ---- dispatching ----------------------------------------------------------------------------------
    def _tick(self, now_s: float) -> list[Action]:
        if self.done:
            return []
        out: list[Action] = []
        out += self.apply_zone_windows(now_s)
        out += self.settle_timeouts(now_s)
        if self.slots is not None:
            for v, f in self.flights.items():
                if f.mission_start_s is not None:
                    self.slots.progress(v, now_s, now_s - f.mission_start_s)
        vehicles = self.store.vehicles()
        rows = self.store.operations(legs=False)
        jobs = self.store.jobs()
        if self.tt_phase != "off":
            out += self.departures_tick(now_s, vehicles, rows, jobs)
            rows, jobs = self.store.operations(legs=False), self.store.jobs()
        heads = queue_heads(rows, jobs)
        planned = 0  # legs planned (and reserved) this tick: at most one, so the loop keeps turning
        for v, d in sorted(self.drone_of.items(), key=lambda kv: kv[1]):
            if vehicles[v].status == "out" or v in self.flights or v in self.settling:
                continue
            s = self.snaps.get(v)
            if s is None:
                continue
            if s.silent_s > self.options.link_timeout_s:
                out += self.vehicle_failed(v, "link-lost", f"nothing heard for {s.silent_s:.1f} s",
                                               s.position, now_s)
                rows, jobs = self.store.operations(legs=False), self.store.jobs()
                heads = queue_heads(rows, jobs)
                continue
            if not (s.on_ground and not s.armed):
                continue
            head = heads.get(v)
            if self.tt_phase != "off" and (head is None or (head.job, head.index) not in self.unplannable):
                continue  # the timetable flies it (departures_tick)
            if head is not None and self._ready(head, rows) and (planned < 1 or v in self.reserved):
                planned += v not in self.reserved
                actions = self._launch(v, d, head, now_s)
                out += actions
                if any(isinstance(a, Notify) and a.kind == "failure" for a in actions):  # a leg refused
                    rows, jobs = self.store.operations(legs=False), self.store.jobs()
                    heads = queue_heads(rows, jobs)
        if not self.options.serve and not self.flights and not self.settling and all(
                j.status in ENDED for j in self.store.jobs().values()):
            self.store.finish(now_s)
            self.done = True
        return out

    def _ready(self, row: OperationRow, rows: list[OperationRow]) -> bool:
        done = sum(1 for r in rows if r.job == row.job and r.status == "done")
        c = self.store.custody(row.job)
        return done == row.index and (c is None or c.kind != "drone")

    def _launch(self, v: str, d: int, row: OperationRow, now_s: float) -> list[Action]:
        key = (row.job, int(row.index))
        booked = self.reserved.get(v)
        if booked is None and v in self.held and now_s < self.held[v][1]:
            return []  # the airspace was full: wait before asking again
        if booked is None or booked[0] != key:
            if booked is not None and self.slots is not None:  # its queue changed while it was held
                self.slots.end(v, now_s)
            try:
                leg, start_s, note = self._plan_flight(v, d, row, now_s)
            except PlanningError as exc:  # no one can fly it: the parcel stays where it is
                return self.lose(row.job, f"leg {row.index} cannot be planned: {exc}", now_s)
            except AirspaceError as exc:  # nothing free within the longest hold: try again later
                self.held[v] = (self.held.get(v, (now_s, 0.0))[0], now_s + 10.0)
                return [self._note("airspace-full", v, row.job, index=row.index, reason=str(exc))]
            self.reserved[v] = (key, leg, start_s)
            if note is not None:
                self.store.log("intent-reserved", now_s, v, row.job, index=row.index, **note)
        _, leg, start_s = self.reserved[v]
        charge = self._charge_wait_s(v, leg)
        if charge > 0:  # the pack is short of the leg and its reserve: charge, then reserve again
            del self.reserved[v]
            if self.slots is not None:
                self.slots.end(v, now_s)
            self.held[v] = (self.held.get(v, (now_s, 0.0))[0], now_s + charge)
            return []
        if start_s > now_s + 1e-6:
            if v not in self.held:
                self.held[v] = (now_s, start_s)
                self.store.log("hold", now_s, v, row.job, index=row.index, until_s=start_s)
                return [self._note("hold", v, row.job, index=row.index, until_s=start_s)]
            return []
        refused = self.remote_id_refusal(v, row.job, int(row.index), now_s)
        if refused is not None:
            return refused
        del self.reserved[v]
        hold = self.held.pop(v, None)
        s = self.snaps[v]
        op = self.op_id(row.job, row.index)
        home = self.spots.home(d)
        self.store.start_operation(row.job, row.index, v, now_s, leg.to_json(), battery_pct=s.battery_pct,
                                   energy_j=s.energy_j, planned_j=leg.energy_j, planned_s=leg.duration_s,
                                   length_m=leg.length_m, hold_s=0.0 if hold is None else now_s - hold[0])
        self.flights[v] = Flight(op, row.job, row.index, self._watch(leg, home, now_s), energy0_j=s.energy_j)
        fence = rally = None
        if self.options.upload_fence and v not in self.fence_sent:
            fence = fence_from_world(self.world)
            rally = rally_items([st.position for st in self.instance.model.stations], self.world.origin)
            self.fence_sent.add(v)
        self.loaded.pop(v, None)  # another mission on board
        return [self._note("operation-started", v, row.job, index=row.index, planned_duration_s=leg.duration_s),
                Upload(v, leg.items, fence, rally)]

    def _plan_flight(self, v: str, d: int, row: OperationRow, now_s: float) -> tuple[Leg, float, dict | None]:
        """(leg, take-off time, what was reserved): planned, and reserved in the airspace when there is one."""
        op = self.op_id(row.job, row.index)
        home = self.spots.home(d)
        stops = [(self.spots.pickup(op, self.store.custody(row.job)), GRIPPER_GRAB),
                 (self.spots.dropoff(op), GRIPPER_RELEASE)]

        build = self.leg_builder(home, stops)
        if self.slots is None:
            leg = build(self.options.cruise_alt_m)
            return leg, self.reserve(v, leg, now_s), None
        leg, r = self.slots.reserve(v, f"s{self.instance.model.stations[self.vehicles[d].station].id}", build,
                                    self.options.cruise_alt_m, now_s)
        return leg, r.start_s, {"intent": r.intent_id, "start_s": r.start_s, "cruise_alt_m": r.cruise_alt_m,
                                "resolution": r.resolution, "hold_s": r.hold_s}

    def reserve(self, vehicle: str, leg: Leg, now_s: float) -> float:
        """Without an airspace model (``options.airspace`` off): when ``vehicle`` may take off with
        ``leg``, seconds; ``now_s``, at once."""
        return now_s

    # ---- reading --------------------------------------------------------------------------------------
    def _position(self, v: str) -> tuple[float, float, float] | None:
        s = self.snaps.get(v)
        return None if s is None else s.position

    def _note(self, kind: str, v: str | None, job: str | None, **data: Any) -> Notify:
        t = data.pop("t_s", None)
        return Notify(kind, {"t_s": t if t is not None else self.clock_s, "vehicle": v, "job": job, **data})

    clock_s: float = 0.0

    def status(self) -> dict[str, int]:
        """Counts for a live display: parcels delivered, lost, in a gripper, waiting; drones flying, held, out."""
        jobs = self.store.jobs()
        carried = sum(1 for j in jobs if (c := self.store.custody(j)) is not None and c.kind == "drone"
                      and jobs[j].status == "in_transit")
        active = [j for j in jobs.values() if j.status in ("pending", "in_transit")]
        return {"delivered": sum(j.status == "delivered" for j in jobs.values()),
                "lost": sum(j.status == "lost" for j in jobs.values()), "carried": carried,
                "waiting": len(active) - carried, "parcels": len(jobs), "flying": len(self.flights),
                "held": len(self.held), "out": sum(v.status == "out" for v in self.store.vehicles().values())}
