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
  :meth:`~fleet.dispatch.recovery.Recovery.remote_id_refusal`).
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

The core is composed of collaborators that own their state, each with a narrow interface:

* :class:`~fleet.dispatch.run_state.RunState` - the run's inputs, snapshots, flights, holds and bookings;
* :class:`~fleet.dispatch.run_timetable.Timetable` - the timetable's entries, phase and link times;
* :class:`~fleet.dispatch.leg_planning.LegPlanning` - a leg built and reserved its take-off;
* :class:`~fleet.dispatch.recovery.Recovery` - failures, lost parcels, re-scheduling, resume, orders,
  no-fly zones (and the station graph new orders are routed on);
* :class:`~fleet.dispatch.departures.Departures` (with :class:`~fleet.dispatch.late_legs.LateLegs`) -
  the take-offs by the timetable; :class:`~fleet.dispatch.first_come.FirstCome` - the first-come path;
  both take off through :func:`fleet.dispatch.take_off.take_off`.

The core itself routes each event to them and runs the tick; its read-only properties (``store``,
``world``, ``table``, ...) are what the driver, the service and the tests read of the run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, replace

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
)
from fleet.dispatch.first_come import FirstCome
from fleet.dispatch.flight_slots import FlightSlots
from fleet.dispatch.late_legs import LateLegs
from fleet.dispatch.leg_planning import LegPlanning
from fleet.dispatch.operation import Flight, LegEvent, PlannedLeg
from fleet.dispatch.options import DispatchOptions, assign_vehicles
from fleet.dispatch.parcels import Spots
from fleet.dispatch.recovery import Recovery
from fleet.dispatch.run_state import RunState
from fleet.dispatch.run_timetable import Phase, Timetable
from fleet.dispatch.store import ENDED, DispatchStore, JobRow, OperationRow, StoreError, VehicleRow
from fleet.dispatch.timetable import queue_ranks
from fleet.dispatch.zone_windows import ZoneWindows
from fleet.errors import FleetError
from fleet.instance import Instance
from fleet.jobs import OperationTable
from fleet.schedule import Schedule
from fleet.telemetry import VehicleSpec
from planner import Prism, World

__all__ = ["DispatchCore", "Flight"]


class DispatchCore:
    """See the module docstring. Build with :meth:`create` (a new run) or :meth:`open` (resume)."""

    def __init__(self, store: DispatchStore, world: World, instance: Instance, vehicles: Sequence[VehicleSpec],
                 options: DispatchOptions, schedule: Schedule | None = None,
                 timed_zones: Sequence[Prism] = ()) -> None:
        """``world``: the run's world without its windowed zones (those in force, on a resume);
        ``timed_zones``: the windowed zones, applied in their windows (:attr:`zone_windows`)."""
        self.run = RunState.new(store, world, instance, list(vehicles), options, schedule, tuple(timed_zones))
        self.timetable = Timetable(self.run, Phase.NEW if options.timetable else Phase.OFF)
        self.legs = LegPlanning(self.run)
        self.recovery = Recovery(self.run, self.timetable)
        late = LateLegs(self.run, self.timetable, self.legs)
        self.departures = Departures(self.run, self.timetable, self.legs, late, self.recovery)
        self.first_come = FirstCome(self.run, self.timetable, self.legs, self.recovery)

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
            core.run.paths = paths
        return core

    @classmethod
    def from_store(cls, store: DispatchStore) -> DispatchCore:
        """A core over the run recorded in ``store`` (its inputs from ``meta``), nothing read back yet."""
        meta = store.meta()
        try:
            world = World.from_dict(meta["world"], source=f"{store.path}: world")
            instance = Instance.from_dict(meta["instance"], source=f"{store.path}: instance")
            vehicles = [VehicleSpec(**v) for v in meta["vehicles"]]
            options = DispatchOptions(**meta["options"])
            timed = World.from_dict({**meta["world"], "obstacles": [], "no_fly": meta.get("timed_zones", [])},
                                    source=f"{store.path}: timed_zones").no_fly
        except (KeyError, TypeError, AttributeError) as exc:
            raise StoreError(f"{store.path}: not a complete dispatch run ({exc})") from None
        try:  # the plan as made (its times may be re-timed ones; orders added later are not in it)
            schedule = Schedule.from_dict(instance.table(), meta["schedule"], source=f"{store.path}: schedule")
        except (FleetError, KeyError, TypeError, ValueError):
            schedule = None
        return cls(store, world, instance, vehicles, options, schedule, timed)

    @classmethod
    def open(cls, store: DispatchStore) -> DispatchCore:
        """The run recorded in ``store``, to resume it: flights under way are read back first."""
        core = cls.from_store(store)
        run = core.run
        if core.timetable.on:  # flights under way: no warm-up
            core.timetable.phase = Phase.RUNNING
        for row in store.operations():
            if row.status == "active" and row.leg is not None and row.drone in run.drone_of:
                op = run.op_id(row.job, row.index)
                leg = PlannedLeg.from_json(row.leg)
                home = run.spots.home(run.drone_of[row.drone])
                started_s = row.started_at_s or 0.0
                run.flights[row.drone] = Flight(op, row.job, row.index, run.watch(leg, home, started_s),
                                                   uploading=True)
                run.awaiting_readback.add(row.drone)
                if run.slots is not None:
                    run.slots.restore(row.drone, leg, started_s)
        return core

    def start(self, now_s: float) -> list[Action]:
        """The first actions of a run: read back the flights a resumed run was following."""
        store = self.run.store
        waiting = self.run.awaiting_readback
        resumed = bool(store.events("resumed")) or bool(waiting) or bool(store.events("operation-started"))
        if resumed:
            store.log("resumed", now_s, reattach=sorted(waiting))
        return [ReadBack(v) for v in sorted(waiting)]

    # ---- what the driver, the service and the tests read ------------------------------------------------
    @property
    def store(self) -> DispatchStore:
        return self.run.store

    @property
    def world(self) -> World:
        """The world in force (no-fly zones added and lifted as the run goes)."""
        return self.run.world

    @property
    def instance(self) -> Instance:
        return self.run.instance

    @property
    def table(self) -> OperationTable:
        return self.run.table

    @property
    def job_index(self) -> dict[str, int]:
        return self.run.job_index

    @property
    def options(self) -> DispatchOptions:
        return self.run.options

    @property
    def specs(self) -> list[VehicleSpec]:
        return self.run.specs

    @property
    def vehicles(self) -> dict[int, VehicleSpec]:
        """Drone index -> its vehicle."""
        return self.run.vehicles

    @property
    def drone_of(self) -> dict[str, int]:
        """Vehicle id -> its drone index."""
        return self.run.drone_of

    @property
    def schedule(self) -> Schedule | None:
        return self.run.schedule

    @property
    def spots(self) -> Spots:
        return self.run.spots

    @property
    def slots(self) -> FlightSlots | None:
        return self.run.slots

    @property
    def zone_windows(self) -> ZoneWindows:
        return self.run.zone_windows

    @property
    def flights(self) -> dict[str, Flight]:
        """Vehicle id -> its flight under way."""
        return self.run.flights

    @property
    def done(self) -> bool:
        """Whether the run has ended (every parcel delivered or lost, nothing flying; never when serving)."""
        return self.run.done

    def op_id(self, job: str, index: int) -> int:
        return self.run.op_id(job, index)

    def status(self) -> dict[str, int]:
        """Counts for a live display (:meth:`~fleet.dispatch.run_state.RunState.status`)."""
        return self.run.status()

    def lose(self, job: str, reason: str, now_s: float) -> list[Action]:
        """The parcel of ``job`` is lost (the driver's deadline passed before it was delivered)."""
        return self.recovery.lose(job, reason, now_s)

    def begin_zone_windows(self, epoch_unix_s: float, now_s: float) -> list[Action]:
        """The windowed zones' clock fixed and the zones due now added
        (:meth:`~fleet.dispatch.recovery.Recovery.begin_zone_windows`)."""
        return self.recovery.begin_zone_windows(epoch_unix_s, now_s)

    def apply_zone_windows(self, now_s: float) -> list[Action]:
        """The windowed zones due added and those ended lifted
        (:meth:`~fleet.dispatch.recovery.Recovery.apply_zone_windows`)."""
        return self.recovery.apply_zone_windows(now_s)

    # ---- events ---------------------------------------------------------------------------------------
    def handle(self, event: Event, now_s: float) -> list[Action]:
        """Apply one event (module docstring); returns the actions it calls for."""
        self.run.clock_s = now_s
        if isinstance(event, Snapshot):
            return self._snapshot(event, now_s)
        if isinstance(event, IoDone):
            return self._io_done(event, now_s)
        if isinstance(event, NewOrder):
            return self.recovery.add_orders((event.job,), now_s)
        if isinstance(event, NewOrders):
            return self.recovery.add_orders(event.jobs, now_s)
        if isinstance(event, NoFly):
            if event.lifted:
                return self.recovery.lift_no_fly(event.zone.id, now_s)
            return self.recovery.add_no_fly(event.zone, now_s)
        if isinstance(event, CancelOrder):
            return self.recovery.cancel_order(event.job, now_s)
        if isinstance(event, Tick):
            return self._tick(now_s)
        raise TypeError(f"not a dispatch event: {event!r}")

    def _snapshot(self, snap: Snapshot, now_s: float) -> list[Action]:
        run = self.run
        run.snaps[snap.vehicle] = snap
        if snap.vehicle in run.settling:
            return self.recovery.settle(snap, now_s)
        flight = run.flights.get(snap.vehicle)
        if flight is None or snap.vehicle in run.awaiting_readback:
            return []
        if flight.uploading:  # not started yet: only a link loss counts
            if snap.silent_s > run.options.link_timeout_s:
                lost = LegEvent("link-lost", snap.position, f"nothing heard for {snap.silent_s:.1f} s")
                return self._failed(snap.vehicle, lost, now_s)
            return []
        out: list[Action] = []
        attached = flight.watch.attached
        events = flight.watch.observe(snap, now_s)
        if flight.watch.attached and not attached and flight.mission_start_s is None:
            self._took_off(snap.vehicle, flight, now_s)
        for leg_event in events:
            out += self._leg_event(snap.vehicle, flight, leg_event, now_s)
            if snap.vehicle not in run.flights:
                break
        return out

    def _took_off(self, vehicle: str, flight: Flight, now_s: float) -> None:
        """``vehicle`` is first seen flying ``flight``'s mission at ``now_s``."""
        run = self.run
        flight.mission_start_s = now_s
        if flight.planned_takeoff_s is not None:  # started by a Start: the arm-and-start, measured
            self.timetable.link.starts_s.append(now_s - flight.watch.started_s)
        run.store.log("took-off", now_s, vehicle, flight.job, index=flight.index, planned_s=flight.planned_takeoff_s)
        if run.slots is not None:
            run.slots.started(vehicle, flight.watch.leg, now_s)

    def _leg_event(self, vehicle: str, flight: Flight, leg_event: LegEvent, now_s: float) -> list[Action]:
        run = self.run
        operation = run.table.operations[flight.op]
        if leg_event.kind == "grabbed":
            run.store.record_custody(flight.job, "drone", vehicle, leg_event.position, now_s, "grabbed")
            return [run.note("grabbed", vehicle, flight.job, index=flight.index)]
        if leg_event.kind == "released":
            final = operation.dropoff_station is None
            if final:
                at = ("destination", flight.job)
            else:
                at = ("station", f"s{run.instance.model.stations[operation.dropoff_station].id}")
            run.store.finish_operation(flight.job, flight.index, vehicle, now_s, at, run.spots.dropoff(flight.op),
                                       final)
            return [run.note("delivered" if final else "handed-off", vehicle, flight.job, index=flight.index,
                             at=at[1])]
        if leg_event.kind == "done":
            return self._operation_done(vehicle, flight, now_s)
        return self._failed(vehicle, leg_event, now_s)

    def _operation_done(self, vehicle: str, flight: Flight, now_s: float) -> list[Action]:
        run = self.run
        del run.flights[vehicle]
        self.timetable.dirty = True  # its parcel is down, its drone home: what waited on them can be planned
        if run.slots is not None:
            run.slots.end(vehicle, now_s)
        snap = run.snaps.get(vehicle)
        missed = flight.watch.missed_grab
        if snap is None or snap.energy_j is None or flight.energy0_j is None:
            energy_j = None
        else:
            energy_j = snap.energy_j - flight.energy0_j
        began_s = flight.began_s(otherwise_s=flight.watch.started_s)
        run.store.log("operation-done", now_s, vehicle, flight.job, index=flight.index, start_s=flight.watch.started_s,
                      battery_pct=snap.battery_pct if snap else None, energy_used_j=energy_j, missed_grab=missed,
                      planned_s=flight.watch.leg.duration_s, planned_j=flight.watch.leg.energy_j,
                      mission_start_s=flight.mission_start_s, flown_s=now_s - began_s)
        out = [run.note("operation-done", vehicle, flight.job, index=flight.index, missed_grab=missed)]
        if missed:
            run.store.fail_operation(flight.job, flight.index, vehicle, now_s, "grab missed: no parcel in reach",
                                     keep_drone=True)
            attempts = sum(1 for e in run.store.events("operation-failed")
                           if e.job == flight.job and e.data["index"] == flight.index)
            if attempts >= run.options.max_attempts:
                out += self.recovery.lose(flight.job, f"grab missed {attempts} times", now_s)
        return out

    def _failed(self, vehicle: str, leg_event: LegEvent, now_s: float) -> list[Action]:
        return self.recovery.vehicle_failed(vehicle, leg_event.kind, leg_event.detail, leg_event.position, now_s)

    def _io_done(self, done: IoDone, now_s: float) -> list[Action]:
        run = self.run
        if done.kind == "upload" and done.vehicle in self.timetable.uploading:
            return self.departures.upload_answered(done.vehicle, done.error, now_s)
        flight = run.flights.get(done.vehicle)
        if flight is None:
            return []
        if done.kind == "readback":
            return self.recovery.reattach(done, flight, now_s)
        if done.error is not None:
            failed = LegEvent("upload-failed", run.position(done.vehicle), done.error)
            return self._failed(done.vehicle, failed, now_s)
        flight.uploading = False
        return []

    # ---- dispatching ----------------------------------------------------------------------------------
    def _tick(self, now_s: float) -> list[Action]:
        """Zone windows, carriers at rest, the airspace's progress, the timetable's take-offs, then the
        vehicles on the ground: a lost link takes one out, the first-come path flies what is left; the
        run ends when every parcel is delivered or lost and nothing flies (never when serving)."""
        run = self.run
        if run.done:
            return []
        out: list[Action] = []
        out += self.recovery.apply_zone_windows(now_s)
        out += self.recovery.settle_timeouts(now_s)
        if run.slots is not None:
            for vehicle, flight in run.flights.items():
                if flight.mission_start_s is not None:
                    run.slots.progress(vehicle, now_s, now_s - flight.mission_start_s)
        vehicles = run.store.vehicles()
        rows = run.store.operations(legs=False)
        jobs = run.store.jobs()
        if self.timetable.on:
            out += self.departures.tick(now_s, vehicles, rows, jobs)
            rows = run.store.operations(legs=False)
            jobs = run.store.jobs()
        out += self._on_the_ground(now_s, vehicles, rows, jobs)
        if not run.options.serve and not run.flights and not run.settling and all(
                j.status in ENDED for j in run.store.jobs().values()):
            run.store.finish(now_s)
            run.done = True
        return out

    def _on_the_ground(self, now_s: float, vehicles: dict[str, VehicleRow], rows: list[OperationRow],
                       jobs: dict[str, JobRow]) -> list[Action]:
        """Each vehicle idle on the ground, in drone order: out if its link is lost, else its next leg by
        the first-come path (unless the timetable flies it); at most one leg newly planned a tick, so
        the loop keeps turning."""
        run = self.run
        out: list[Action] = []
        heads = queue_heads(rows, jobs)
        planned = 0
        for vehicle in sorted(run.drone_of, key=run.drone_of.get):
            if vehicles[vehicle].status == "out" or vehicle in run.flights or vehicle in run.settling:
                continue
            snap = run.snaps.get(vehicle)
            if snap is None:
                continue
            if snap.silent_s > run.options.link_timeout_s:
                out += self.recovery.vehicle_failed(vehicle, "link-lost", f"nothing heard for {snap.silent_s:.1f} s",
                                                    snap.position, now_s)
                rows = run.store.operations(legs=False)
                heads = queue_heads(rows, run.store.jobs())
                continue
            if not (snap.on_ground and not snap.armed):
                continue
            head = heads.get(vehicle)
            if self.timetable.on and (head is None or (head.job, head.index) not in self.timetable.unplannable):
                continue  # the timetable flies it (Departures.tick)
            if head is not None and run.ready(head, rows) and (planned < 1 or vehicle in run.reserved):
                planned += vehicle not in run.reserved
                actions = self.first_come.launch(vehicle, head, now_s)
                out += actions
                if any(isinstance(a, Notify) and a.kind == "failure" for a in actions):  # a leg refused
                    rows = run.store.operations(legs=False)
                    heads = queue_heads(rows, run.store.jobs())
        return out
