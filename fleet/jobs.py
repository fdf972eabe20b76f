"""Jobs, their routes through the station graph, and their operations (thesis 7.2.1).

A :class:`Job` is a parcel from a depot to a destination (ENU m). Its **route** is the chain of station
ids the parcel visits: the shortest (by leg time) path through the station graph from the depot to the
destination, where the depot links to the stations of its cell, two stations link when they share a
cell, and the stations of the destination's cell link to the destination. A destination in the depot's
cell has an empty route. Only links that some candidate drone can fly on one charge are used.

Its **operations** follow the route: depot -> first station, station -> station hand-offs, last station ->
destination (or depot -> destination for an empty route). A drone flies an operation from its home station
(assumption 5): home -> pickup -> drop-off -> home. The candidate homes are (Algorithm 9) the stations of
the depot's cell for the first operation, of the destination's cell for the last, and for a hand-off
``a -> b`` the stations of the cells containing ``a`` that are also stations of the cells containing ``b``;
a candidate whose round trip needs more than a full charge is dropped.

Times are seconds and energies seconds of flight (see :mod:`fleet.legs`); an option's times are the
leg source's :meth:`~fleet.legs.LegSource.trip` (take-off to disarm when its legs are timed).
:func:`retime` answers the same operations with another leg source (the planned, timed one), so a
schedule made on straight lines can be re-decoded to the times that will be flown.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fleet.cells import CellModel
from fleet.errors import InstanceError, LegError
from fleet.legs import LegSource

__all__ = ["Job", "OperationOption", "Operation", "OperationTable", "StationGraph", "build_operations",
           "extend_operations", "operations_for", "route_for", "retime"]


@dataclass(frozen=True)
class Job:
    """A parcel: ``destination`` (ENU m), the depot it starts from, ``priority`` (higher is more urgent;
    0 is normal, express jobs are > 0) and ``release_s``, the earliest time its first leg may start."""

    id: str
    destination: tuple[float, float, float]
    depot: str = "depot"
    priority: int = 0
    release_s: float = 0.0


@dataclass(frozen=True)
class OperationOption:
    """A drone home for an operation: time of the round trip (s), its energy (s of flight), and the time
    from the start until the parcel is put down (s)."""

    station: int
    time_s: float
    energy_s: float
    drop_s: float


@dataclass(frozen=True)
class Operation:
    """Operation ``index`` of job ``job`` (positions of the job in :attr:`OperationTable.jobs`)."""

    job: int
    index: int
    pickup: tuple[float, float, float]
    dropoff: tuple[float, float, float]
    pickup_station: int | None
    dropoff_station: int | None
    options: tuple[OperationOption, ...]


@dataclass
class OperationTable:
    """Every operation of an instance, and the flat arrays the decoder reads.

    ``first[j]`` is the id of job j's first operation; job j's operations are ``first[j]`` ..
    ``first[j] + count[j] - 1`` in order. Option c of operation o is ``opt_*[opt_ptr[o] + c]``.
    Drones are numbered station by station: the drones of station s are ``drone_ptr[s]`` ..
    ``drone_ptr[s + 1] - 1``.
    """

    model: CellModel
    jobs: tuple[Job, ...]
    routes: tuple[tuple[int, ...], ...]
    operations: tuple[Operation, ...]
    capacity_s: float
    charge_rate: float
    first: np.ndarray
    count: np.ndarray
    op_job: np.ndarray
    op_index: np.ndarray
    opt_ptr: np.ndarray
    opt_station: np.ndarray
    opt_time: np.ndarray
    opt_energy: np.ndarray
    opt_drop: np.ndarray
    drone_ptr: np.ndarray
    drone_station: np.ndarray
    priority: np.ndarray
    release: np.ndarray

    @property
    def n_ops(self) -> int:
        return len(self.operations)

    @property
    def n_drones(self) -> int:
        return int(self.drone_ptr[-1])


def _cells_of_points(model: CellModel, stations: Sequence[int]) -> set[int]:
    return {c for s in stations for c in model.stations[s].cells}


def _options(model: CellModel, legs: LegSource, homes: Sequence[int], pickup, dropoff,
             capacity_s: float) -> tuple[OperationOption, ...]:
    out = []
    for x in homes:
        home = model.stations[x].position
        try:
            trip = legs.trip(home, pickup, dropoff)
        except LegError:
            continue
        if trip.energy_s <= capacity_s + 1e-9:
            out.append(OperationOption(x, trip.time_s, trip.energy_s, trip.drop_s))
    # cheapest first: the decoder skips an option that cannot beat the best finish found so far
    return tuple(sorted(out, key=lambda o: (o.time_s, o.station)))


def _handoff_homes(model: CellModel, a: int, b: int) -> tuple[int, ...]:
    xa = set(model.stations_of_cells(model.stations[a].cells))
    xb = set(model.stations_of_cells(model.stations[b].cells))
    return tuple(sorted(xa & xb))


class StationGraph:
    """The station graph of a cell model: links between stations sharing a cell that some candidate
    drone can fly on one charge, weighted by leg time (s); built once, shared by every job's route."""

    def __init__(self, model: CellModel, legs: LegSource, capacity_s: float):
        self.model, self.legs, self.capacity_s = model, legs, capacity_s
        self._handoffs: dict[tuple[int, int], tuple[OperationOption, ...]] = {}
        self.links: list[list[tuple[int, float]]] = []
        for s in model.stations:
            out = []
            for t in model.stations_of_cells(s.cells):
                if t != s.id and self.handoff_options(s.id, t):
                    out.append((t, legs.leg(s.position, model.stations[t].position).time_s))
            self.links.append(out)

    def handoff_options(self, a: int, b: int) -> tuple[OperationOption, ...]:
        hit = self._handoffs.get((a, b))
        if hit is None:
            st = self.model.stations
            hit = self._handoffs[(a, b)] = _options(self.model, self.legs, _handoff_homes(self.model, a, b),
                                                    st[a].position, st[b].position, self.capacity_s)
        return hit


def route_for(graph: StationGraph, job: Job) -> tuple[int, ...]:
    """The station chain of ``job`` (see the module docstring); :class:`InstanceError` when none exists."""
    model, legs, capacity_s = graph.model, graph.legs, graph.capacity_s
    depot = _depot(model, job)
    dest_cell = model.cell_at(job.destination)
    if dest_cell is None:
        raise InstanceError(f"job {job.id}: destination ({job.destination[0]:.1f}, "
                            f"{job.destination[1]:.1f}) lies outside every cell")
    dpos = (depot.x, depot.y, depot.z)
    first_homes = model.cells[depot.cell].stations
    if dest_cell == depot.cell:
        if not _options(model, legs, first_homes, dpos, job.destination, capacity_s):
            raise InstanceError(f"job {job.id}: the leg depot -> destination is longer than a full charge")
        return ()
    last_homes = model.cells[dest_cell].stations
    dist: dict[int, float] = {}
    prev: dict[int, int | None] = {}
    heap: list[tuple[float, int, int]] = []
    for s in first_homes:
        if _options(model, legs, first_homes, dpos, model.stations[s].position, capacity_s):
            heapq.heappush(heap, (legs.leg(dpos, model.stations[s].position).time_s, s, -1))
    best_end, best_cost = None, math.inf
    while heap:
        d, s, p = heapq.heappop(heap)
        if s in dist:
            continue
        if d >= best_cost:
            break
        dist[s], prev[s] = d, (None if p < 0 else p)
        pos = model.stations[s].position
        if s in last_homes and _options(model, legs, last_homes, pos, job.destination, capacity_s):
            total = d + legs.leg(pos, job.destination).time_s
            if total < best_cost:
                best_end, best_cost = s, total
        for t, w in graph.links[s]:
            if t not in dist:
                heapq.heappush(heap, (d + w, t, s))
    if best_end is None:
        raise InstanceError(f"job {job.id}: no chain of legs, each within a full charge, reaches the "
                            f"destination ({job.destination[0]:.1f}, {job.destination[1]:.1f})")
    chain = [best_end]
    while prev[chain[-1]] is not None:
        chain.append(prev[chain[-1]])  # type: ignore[arg-type]
    return tuple(reversed(chain))


def _depot(model: CellModel, job: Job):
    for d in model.depots:
        if d.id == job.depot:
            return d
    raise InstanceError(f"job {job.id}: depot {job.depot!r} does not exist")


def build_operations(model: CellModel, jobs: Sequence[Job], legs: LegSource, capacity_s: float,
                     charge_rate: float, graph: StationGraph | None = None) -> OperationTable:
    """Routes and operations of every job, with the decoder's arrays (see :class:`OperationTable`);
    ``graph``: the model's :class:`StationGraph` if one was built already (same legs and capacity)."""
    if not capacity_s > 0 or not charge_rate > 0:
        raise InstanceError(f"capacity and charge rate must be > 0, got {capacity_s} and {charge_rate}")
    for s in model.stations:
        if s.drones < 1:
            raise InstanceError(f"station {s.id} has no drones")
    graph = graph or StationGraph(model, legs, capacity_s)
    ops, routes, first, count = _job_operations(model, graph, jobs, 0, set(), [])
    return _table(model, tuple(jobs), tuple(routes), tuple(ops), capacity_s, charge_rate, first, count)


def extend_operations(table: OperationTable, jobs: Sequence[Job], graph: StationGraph) -> OperationTable:
    """``table`` with ``jobs`` appended (orders arriving during a run): only the new jobs' routes and
    operations are built; the same table :func:`build_operations` gives for all the jobs. ``graph``: the
    table's station graph (same model, legs and capacity)."""
    ops, routes, first, count = _job_operations(table.model, graph, jobs, len(table.jobs),
                                                {j.id for j in table.jobs}, list(table.operations))
    return _table(table.model, table.jobs + tuple(jobs), table.routes + tuple(routes), tuple(ops),
                  table.capacity_s, table.charge_rate, table.first.tolist() + first, table.count.tolist() + count)


def operations_for(graph: StationGraph, job: Job) -> tuple[Operation, ...]:
    """The operations of one job (numbered as the only job of a table) without building a table: what
    a new order would be; :class:`InstanceError` as :func:`build_operations` for it."""
    return tuple(_job_operations(graph.model, graph, [job], 0, set(), [])[0])


def _job_operations(model: CellModel, graph: StationGraph, jobs: Sequence[Job], j0: int, seen: set[str],
                    ops: list[Operation]) -> tuple[list[Operation], list[tuple[int, ...]], list[int], list[int]]:
    """(operations after ``ops``, routes, first, count) of ``jobs``, numbered from job ``j0``."""
    legs, capacity_s = graph.legs, graph.capacity_s
    routes: list[tuple[int, ...]] = []
    first: list[int] = []
    count: list[int] = []
    for j, job in enumerate(jobs, start=j0):
        if job.id in seen:
            raise InstanceError(f"job {job.id}: the id is used twice")
        seen.add(job.id)
        route = route_for(graph, job)
        routes.append(route)
        depot = _depot(model, job)
        points = [(depot.x, depot.y, depot.z)] + [model.stations[s].position for s in route] + [job.destination]
        names: list[int | None] = [None, *route, None]
        first.append(len(ops))
        count.append(len(points) - 1)
        dest_cell = model.cell_at(job.destination)
        for a in range(len(points) - 1):
            if a == 0:
                homes = model.cells[depot.cell].stations
            elif a == len(points) - 2:
                homes = model.cells[dest_cell].stations
            else:
                homes = ()
            options = (graph.handoff_options(names[a], names[a + 1]) if not homes  # type: ignore[arg-type]
                       else _options(model, legs, homes, points[a], points[a + 1], capacity_s))
            if not options:
                raise InstanceError(f"job {job.id}: leg {a} is longer than a full charge for every drone")
            ops.append(Operation(j, a, points[a], points[a + 1], names[a], names[a + 1], options))
    return ops, routes, first, count


def _table(model, jobs, routes, ops, capacity_s, charge_rate, first, count) -> OperationTable:
    opt_ptr = np.zeros(len(ops) + 1, dtype=np.int64)
    opt_ptr[1:] = np.cumsum([len(o.options) for o in ops])
    flat = [opt for o in ops for opt in o.options]
    drones = np.array([s.drones for s in model.stations], dtype=np.int64)
    drone_ptr = np.zeros(len(model.stations) + 1, dtype=np.int64)
    drone_ptr[1:] = np.cumsum(drones)
    return OperationTable(
        model=model, jobs=jobs, routes=routes, operations=ops, capacity_s=float(capacity_s),
        charge_rate=float(charge_rate),
        first=np.array(first, dtype=np.int64), count=np.array(count, dtype=np.int64),
        op_job=np.array([o.job for o in ops], dtype=np.int64),
        op_index=np.array([o.index for o in ops], dtype=np.int64),
        opt_ptr=opt_ptr,
        opt_station=np.array([o.station for o in flat], dtype=np.int64),
        opt_time=np.array([o.time_s for o in flat], dtype=np.float64),
        opt_energy=np.array([o.energy_s for o in flat], dtype=np.float64),
        opt_drop=np.array([o.drop_s for o in flat], dtype=np.float64),
        drone_ptr=drone_ptr,
        drone_station=np.repeat(np.arange(len(model.stations), dtype=np.int64), drones),
        priority=np.array([j.priority for j in jobs], dtype=np.int64),
        release=np.array([j.release_s for j in jobs], dtype=np.float64),
    )


def retime(table: OperationTable, legs: LegSource, capacity_s: float | None = None,
           stations: Sequence[int | None] | None = None) -> OperationTable:
    """The same jobs, routes and operations answered by ``legs`` (e.g. the planned, timed legs after a
    schedule was made on straight lines): every option's time, energy and drop time again, cheapest
    first; an option over ``capacity_s`` (default the table's) or that ``legs`` cannot fly is dropped.
    ``stations`` (one per operation, None = all) keeps only that home, as a schedule assigned it.
    Raises :class:`InstanceError` when an operation is left without an option."""
    capacity = table.capacity_s if capacity_s is None else float(capacity_s)
    model = table.model
    ops = []
    for o, op in enumerate(table.operations):
        homes = [opt.station for opt in op.options]
        if stations is not None and stations[o] is not None:
            homes = [s for s in homes if s == stations[o]]
        options = _options(model, legs, homes, op.pickup, op.dropoff, capacity)
        if not options:
            job = table.jobs[op.job]
            raise InstanceError(f"job {job.id}: operation {op.index} cannot be flown on one charge with these legs")
        ops.append(Operation(op.job, op.index, op.pickup, op.dropoff, op.pickup_station, op.dropoff_station,
                             options))
    return _table(model, table.jobs, table.routes, tuple(ops), capacity, table.charge_rate,
                  list(table.first), list(table.count))
