"""A fake clock and a toy fleet for the dispatch core's unit tests.

Each :class:`ToyVehicle` flies the mission the core uploads one item per ``item_s`` seconds of the fake
clock (position: the item's point), lands at home when it ends, and reports MISSION_CURRENT, landed state
and STATUSTEXTs the way the simulator does; faults (motor failure, silence, a missed grab) are switched on
by the tests. :func:`run` drives the core until every parcel is delivered or lost, bounded in steps.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace

from pymavlink.dialects.v20 import common as mavlink

from fleet import CellModel, Instance, Job
from fleet.dispatch import DispatchCore, DispatchOptions, IoDone, Notify, ReadBack, Snapshot, Start, Tick, Upload
from fleet.telemetry import VehicleSpec
from planner import World

WORLD = {"version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 5.0},
         "bounds": [0, 0, 0, 400, 160, 120],
         "obstacles": [{"box": [150, 60, 0, 180, 100, 50], "id": "tower"}], "no_fly": []}


@functools.cache
def _world_and_cells() -> tuple[World, CellModel]:
    """Built once for every test: both are frozen, and building the cells is a third of a core's set-up."""
    world = World.from_dict(WORLD)
    return world, CellModel.for_world(world, 50.0, 1, depots=[[60, 80]])


def city() -> tuple[World, Instance, list[VehicleSpec]]:
    """A 400 x 160 m world with one tower, 50 m cells, a depot at (60, 80) and two parcels."""
    world, model = _world_and_cells()
    jobs = (Job("p1", (340.0, 80.0, 0.0), "depot"), Job("p2", (200.0, 135.0, 0.0), "depot"))
    instance = Instance(model, jobs, speed_mps=10.0, capacity_s=30.0)
    table = instance.table()
    specs = [VehicleSpec(f"drone{i + 1}", "", i + 1, int(table.drone_station[i])) for i in range(table.n_drones)]
    return world, instance, specs


@dataclass
class ToyVehicle:
    id: str
    home: tuple[float, float, float]
    world: World
    item_s: float = 1.0
    items: tuple = ()
    current: int = 0
    state: int = 0  # MISSION_STATE: 0 none, 3 active, 5 complete
    armed: bool = False
    landed: int = 1
    position: tuple[float, float, float] | None = None
    climb: float = 0.0
    status: int = 3
    texts: list[str] = field(default_factory=list)
    heard_s: float = 0.0
    silent: bool = False
    motor_failed_s: float | None = None
    miss_grab: bool = False
    next_item_s: float = 0.0
    last: Snapshot | None = None
    battery_pct: float = 80.0
    charge_w: float = 0.0      # W into the pack while landed and disarmed (0: the pack stays as it is)
    battery_j: float = 1.0
    stepped_s: float | None = None
    remote_id_fault: str | None = None  # what the driver's Remote ID verdict would say (None: healthy)
    remote_id_pending: bool = False     # ... or: not judged yet

    def __post_init__(self) -> None:
        self.position = self.home

    def upload(self, items, restart: bool, now_s: float, start: bool = True) -> None:
        self.items, self.current, self.state = tuple(items), 0, 1  # MISSION_STATE_NOT_STARTED
        if start or restart:
            self.start(now_s)

    def start(self, now_s: float) -> None:
        self.state, self.armed, self.landed, self.next_item_s = 3, True, 2, now_s + self.item_s

    def step(self, now_s: float) -> None:
        if not self.silent:
            self.heard_s = now_s
        if self.charge_w and self.stepped_s is not None and self.landed == 1 and not self.armed:
            gained = self.charge_w * (now_s - self.stepped_s) / self.battery_j * 100.0
            self.battery_pct = min(100.0, self.battery_pct + gained)
        self.stepped_s = now_s
        if self.motor_failed_s is not None:
            falling = now_s - self.motor_failed_s < 2.0
            self.climb = -12.0 if falling else 0.0
            if not falling:
                self.landed, self.armed, self.status = 1, False, 6
                self.position = (self.position[0], self.position[1], 0.0)
            return
        if self.state != 3 or now_s < self.next_item_s:
            return
        it = self.items[self.current]
        if it.command == mavlink.MAV_CMD_DO_GRIPPER and it.param2 == 1 and self.miss_grab:
            self.texts.append("gripper: no parcel in reach")
        if it.x or it.y:
            e = self.world.from_geodetic([[it.x / 1e7, it.y / 1e7, self.world.origin.alt + it.z]])[0]
            self.position = (float(e[0]), float(e[1]), float(e[2]))
        self.current += 1
        self.next_item_s += self.item_s  # not from now: a paced mission lasts its planned time
        if self.current == len(self.items):
            self.state, self.armed, self.landed = 5, False, 1
            if self.items[-1].command == mavlink.MAV_CMD_NAV_LAND:
                self.position = self.home

    def snapshot(self, now_s: float) -> Snapshot:
        if self.silent and self.last is not None:  # nothing new heard: the last report, older and older
            return replace(self.last, silent_s=now_s - self.heard_s, texts=())
        texts, self.texts = tuple(self.texts), []
        self.last = Snapshot(self.id, now_s - self.heard_s, self.position, self.climb, self.armed,
                        "mission" if self.state == 3 else "hold", self.landed, self.status,
                        float(int(self.battery_pct)), 1000.0 * now_s, self.current, len(self.items), self.state, texts,
                        remote_id_fault=self.remote_id_fault, remote_id_pending=self.remote_id_pending)
        return self.last


class ToyFleet:
    """The toys of a core. ``paced``: each mission is flown in its leg's planned duration (items evenly
    spaced) rather than one item a second; ``upload_s``: fake-clock seconds an upload takes to be
    answered, per vehicle (default 0: answered at the next step)."""

    def __init__(self, core: DispatchCore, paced: bool = False, upload_s: dict[str, float] | None = None) -> None:
        self.core = core
        self.paced = paced
        self.upload_s = upload_s or {}
        self.later: list[tuple[float, IoDone]] = []
        self.vehicles = {s.id: ToyVehicle(s.id, core.spots.home(core.drone_of[s.id]), core.world) for s in core.specs}
        self.notes: list[Notify] = []
        self.uploads: list[Upload] = []
        self.upload_times: list[float] = []  # when each of ``uploads`` was issued, s
        self.starts: list[Start] = []

    def apply(self, actions, now_s: float) -> list:
        follow = []
        for a in actions:
            if isinstance(a, Notify):
                self.notes.append(a)
            elif isinstance(a, Upload):
                self.uploads.append(a)
                self.upload_times.append(now_s)
                toy = self.vehicles[a.vehicle]
                if self.paced:
                    toy.item_s = self._planned_s(a) / len(a.items)
                toy.upload(a.items, a.restart, now_s, a.start)
                if self.upload_s.get(a.vehicle):
                    self.later.append((now_s + self.upload_s[a.vehicle], IoDone(a.vehicle, "upload")))
                else:
                    follow.append(IoDone(a.vehicle, "upload"))
            elif isinstance(a, Start):
                self.starts.append(a)
                self.vehicles[a.vehicle].start(now_s)
                follow.append(IoDone(a.vehicle, "start"))
            elif isinstance(a, ReadBack):
                follow.append(IoDone(a.vehicle, "readback", items=self.vehicles[a.vehicle].items))
        return follow

    def _planned_s(self, a: Upload) -> float:
        legs = [e.leg for e in self.core.timetable.entries.values()] + [f.watch.leg for f in self.core.flights.values()]
        return next((leg.duration_s for leg in legs if leg.items == a.items), len(a.items))

    def due(self, now_s: float) -> list[IoDone]:
        ready = [e for t, e in self.later if t <= now_s]
        self.later = [(t, e) for t, e in self.later if t > now_s]
        return ready

    def kinds(self) -> list[str]:
        return [n.kind for n in self.notes]


def new_core(tmp_path, paced: bool = False, upload_s: dict[str, float] | None = None,
             **options) -> tuple[DispatchCore, ToyFleet]:
    from fleet.schedulers import solve

    world, instance, specs = city()
    schedule = solve(instance, "fjf", seed=0)
    core = DispatchCore.create(tmp_path / "run.sqlite", world, instance, specs,
                               DispatchOptions(upload_fence=False, **options), schedule)
    return core, ToyFleet(core, paced, upload_s)


def run(core: DispatchCore, fleet: ToyFleet, t0: float = 0.0, until_s: float = 3000.0, step_s: float = 0.5,
        hook=None) -> float:
    """Drive the core until it is done (or ``until_s``); ``hook(now_s)`` runs every step. Returns the time."""
    now = t0
    pending = fleet.apply(core.start(now), now)
    for _ in range(int(math.ceil((until_s - t0) / step_s))):
        if core.done:
            break
        queued, pending = pending + fleet.due(now), []
        for v in fleet.vehicles.values():
            v.step(now)
            pending += fleet.apply(core.handle(v.snapshot(now), now), now)
        for e in queued:
            pending += fleet.apply(core.handle(e, now), now)
        pending += fleet.apply(core.handle(Tick(), now), now)
        if hook is not None:
            hook(now)
        now += step_s
    return now
