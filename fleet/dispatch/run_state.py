"""What the dispatch core knows of one run in memory, shared by its collaborators: :class:`RunState`.

The store (SQLite) is the one source of truth; this is what the core derives from it and what the
vehicles said: the run's inputs (world, instance and its operation table, vehicles, options), the
latest snapshot of each vehicle, the flights under way, the failed carriers coming to rest, the
vehicles held on the ground and the first-come path's bookings. The timetable's own state is
:class:`fleet.dispatch.run_timetable.Timetable`; the order intake's station graph is
:class:`fleet.dispatch.recovery.Recovery`'s.

Who writes what: the core (snapshots, the clock, the run's end), :func:`fleet.dispatch.take_off.take_off`
(``flights``, ``held``), the first-come path and the timetable (``held``, ``reserved``), recovery
(``flights``, ``settling``, ``awaiting_readback``, the world and the instance). Times are seconds on the
dispatcher's clock, positions ENU metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

from fleet.dispatch.events import Notify, Snapshot
from fleet.dispatch.flight_slots import FlightSlots, flight_slots
from fleet.dispatch.operation import Flight, LegBuilder, LegWatch, PlannedLeg
from fleet.dispatch.options import DispatchOptions, assign_vehicles
from fleet.dispatch.parcels import Spots
from fleet.dispatch.store import DispatchStore
from fleet.dispatch.timetable import Key, PackForecast
from fleet.dispatch.zone_windows import ZoneWindows
from fleet.instance import Instance
from fleet.jobs import OperationTable
from fleet.schedule import Schedule
from fleet.telemetry import VehicleSpec
from missions import fence_from_world, rally_items
from planner import Prism, World
from planner.cost import EnergyCost

__all__ = ["RunState", "Hold", "Booking", "Settling"]


class Hold(NamedTuple):
    """A vehicle waiting on the ground: since ``began_s``, for the take-off (or the next try) at ``until_s``."""

    began_s: float
    until_s: float


class Booking(NamedTuple):
    """The first-come path's reservation for a vehicle: operation ``key`` flown with ``leg``, taking off
    at ``takeoff_s``."""

    key: Key
    leg: PlannedLeg
    takeoff_s: float


@dataclass
class Settling:
    """A failed carrier coming to rest: its ``flight``, failed at ``since_s`` (``failure``: the kind)."""

    flight: Flight
    since_s: float
    failure: str


@dataclass(eq=False)
class RunState:
    """See the module docstring. Build with :meth:`new`."""

    store: DispatchStore
    world: World  # without the windowed zones not in force
    instance: Instance
    table: OperationTable  # the instance's, grown as orders come in
    job_index: dict[str, int]  # job id -> its index in ``table.jobs``
    options: DispatchOptions
    specs: list[VehicleSpec]
    vehicles: dict[int, VehicleSpec]  # drone index -> its vehicle
    drone_of: dict[str, int]  # vehicle id -> its drone index
    schedule: Schedule | None
    spots: Spots
    slots: FlightSlots | None  # the airspace (None with options.airspace off)
    zone_windows: ZoneWindows
    cost: EnergyCost = field(default_factory=EnergyCost)
    paths: dict = field(default_factory=dict)  # the planner cache of the run's legs
    snaps: dict[str, Snapshot] = field(default_factory=dict)  # vehicle -> its latest snapshot
    flights: dict[str, Flight] = field(default_factory=dict)  # vehicle -> the flight under way
    settling: dict[str, Settling] = field(default_factory=dict)  # vehicle -> the failed carrier
    awaiting_readback: set[str] = field(default_factory=set)  # flights of a resume, read back first
    fence_sent: set[str] = field(default_factory=set)  # vehicles given the fence of the world in force
    held: dict[str, Hold] = field(default_factory=dict)
    reserved: dict[str, Booking] = field(default_factory=dict)
    done: bool = False
    clock_s: float = 0.0  # the time of the event being handled

    @classmethod
    def new(cls, store: DispatchStore, world: World, instance: Instance, vehicles: list[VehicleSpec],
            options: DispatchOptions, schedule: Schedule | None, timed_zones: tuple[Prism, ...]) -> RunState:
        """The state of a run over ``store`` before anything happened (or was read back, on a resume)."""
        zone_windows = ZoneWindows(timed_zones, options.zone_lead_s,
                                   store.meta().get("zones_epoch_unix_s") if timed_zones else None)
        drones = assign_vehicles(instance, vehicles)
        table = instance.table()
        spots = Spots(world, instance, table, options.pad_spacing_m)
        return cls(store=store, world=world, instance=instance, table=table,
                   job_index={j.id: i for i, j in enumerate(table.jobs)}, options=options, specs=list(vehicles),
                   vehicles=drones, drone_of={spec.id: d for d, spec in drones.items()}, schedule=schedule,
                   spots=spots, slots=flight_slots(world, instance, spots, options), zone_windows=zone_windows)

    # ---- the inputs as they change ---------------------------------------------------------------------
    def set_instance(self, instance: Instance) -> None:
        """Orders were added: the instance, its table and the parcel spots grown with them."""
        self.instance = instance
        self.table = instance.table()
        self.job_index = {j.id: i for i, j in enumerate(self.table.jobs)}
        self.spots = self.spots.grown(self.world, instance, self.table)

    def set_world(self, world: World) -> None:
        """A no-fly zone added or lifted: the legs planned from now on (and their fences) use ``world``,
        and a resumed run does too (``meta.world``)."""
        self.world = world
        self.spots.world = self.world
        self.paths.clear()
        self.fence_sent.clear()
        self.store.set_meta("world", self.world.to_dict())

    # ---- reading ---------------------------------------------------------------------------------------
    def op_id(self, job: str, index: int) -> int:
        """The table's operation id of leg ``index`` of job ``job``."""
        return int(self.table.first[self.job_index[job]]) + int(index)

    def position(self, vehicle: str) -> tuple[float, float, float] | None:
        """Where ``vehicle`` last reported itself (ENU metres), None before its first fix."""
        snap = self.snaps.get(vehicle)
        return None if snap is None else snap.position

    def home_station(self, vehicle: str) -> str:
        """The vertiport name (``s<id>``) of ``vehicle``'s home station, where it takes off and lands."""
        station = self.vehicles[self.drone_of[vehicle]].station
        return f"s{self.instance.model.stations[station].id}"

    def next_index(self, job: str) -> int:
        """The index of job ``job``'s next leg to fly: the count of its legs done."""
        return sum(1 for r in self.store.operations() if r.job == job and r.status == "done")

    def ready(self, row: dict[str, Any], rows: list[dict[str, Any]]) -> bool:
        """Whether operation ``row`` may fly now: its job's earlier legs are done and its parcel is not
        in a gripper."""
        done = sum(1 for r in rows if r.job == row.job and r.status == "done")
        custody = self.store.custody(row.job)
        return done == row.index and (custody is None or custody.kind != "drone")

    def charge_wait_s(self, vehicle: str, leg: PlannedLeg) -> float:
        """Seconds of charging before ``vehicle``'s pack holds ``leg``'s energy and the reserve (0: it does)."""
        snap = self.snaps.get(vehicle)
        if snap is None or snap.battery_pct is None:
            return 0.0
        pack = PackForecast.of(self.options)
        pack.set(vehicle, snap.battery_pct / 100.0 * self.options.battery_j, 0.0)
        return pack.ready_s(vehicle, 0.0, leg.energy_j)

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

    # ---- what the collaborators build from it -----------------------------------------------------------
    def watch(self, leg: PlannedLeg, home: tuple[float, float, float], started_s: float) -> LegWatch:
        """A watch over ``leg`` flown from ``home``, started at ``started_s``."""
        return LegWatch(leg, home, started_s, link_timeout_s=self.options.link_timeout_s)

    def leg_builder(self, home: tuple[float, float, float], stops: list[tuple[tuple[float, float, float], int]]
                    ) -> LegBuilder:
        """The leg from ``home`` through ``stops`` and back in the world in force, with the run's options
        and planner cache (:class:`~fleet.dispatch.operation.LegBuilder`)."""
        return LegBuilder(self.world, home, stops, speed_mps=self.options.speed_mps,
                          clearance_m=self.options.clearance_m, cost=self.cost, path_cache=self.paths)

    def first_fence(self, vehicle: str) -> tuple[list | None, list | None]:
        """(fence, rally points) to upload with ``vehicle``'s next mission: the world's fence and the
        stations as rally points the first time (and again after the world changed), else (None, None);
        with ``options.upload_fence`` off never."""
        if not self.options.upload_fence or vehicle in self.fence_sent:
            return None, None
        fence = fence_from_world(self.world)
        rally = rally_items([st.position for st in self.instance.model.stations], self.world.origin)
        self.fence_sent.add(vehicle)
        return fence, rally

    def note(self, kind: str, vehicle: str | None, job: str | None, **data: Any) -> Notify:
        """A notification for the driver, at ``data["t_s"]`` if given, else at the event's time."""
        t_s = data.pop("t_s", None)
        return Notify(kind, {"t_s": t_s if t_s is not None else self.clock_s, "vehicle": vehicle, "job": job, **data})

    def note_at(self, kind: str, vehicle: str | None, job: str | None, now_s: float, **data: Any) -> Notify:
        """A notification for the driver at ``now_s``."""
        return Notify(kind, {"t_s": now_s, "vehicle": vehicle, "job": job, **data})

    # ---- the first-come path's bookings ----------------------------------------------------------------
    def release_bookings(self, now_s: float, job: str | None = None) -> None:
        """Give up the first-come bookings (of ``job``'s legs only, if given): their vehicles are no longer
        held for them and their intents end."""
        for vehicle, booking in list(self.reserved.items()):
            if job is None or booking.key[0] == job:
                del self.reserved[vehicle]
                self.held.pop(vehicle, None)
                if self.slots is not None:
                    self.slots.end(vehicle, now_s)
