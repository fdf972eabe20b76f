"""What the dispatcher's loop publishes for other threads: one immutable read model per loop turn.

The HTTP service (``skyrelay/service``) answers from request threads while the loop changes the core's
state: orders arriving replace the core's instance, operation table, job index and parcel spots, and a
no-fly zone added or lifted replaces its world. Read attribute by attribute from another thread, one
answer could pair one turn's job index with another turn's table (the service once patched over an
index past the table's end). So the loop publishes a :class:`ReadModel` at the end of each turn, built
here (:class:`Publisher`) from what the core shows (:class:`CoreView`) and swapped in by one reference
assignment (:attr:`fleet.dispatch.Dispatcher.read_model`); a reader takes the reference once per answer and reads
everything of that answer from it. The service reads nothing else of the loop's state (the run's
store, through its own connections, and the links' thread-safe telemetry copies are not the loop's).

Immutable all through: frozen dataclasses, tuples, ``mappingproxy`` over dictionaries of the model's own,
and the operation table as a copy whose arrays are read-only views. The parts are shared with the core
where the core never changes them in place (the world, the cell model, the vehicle specs and options are
frozen; the core replaces its table whole, never writes into it), so publishing a turn that changed
nothing costs one small object: the derived parts (the table's copy, job index, depot spots) are rebuilt
only when the core's table is another object than the one the previous model was built from.

Units: ENU metres of the world, Unix seconds (``epoch_unix_s``). The vehicles' clock is not in it: the
links read it (:meth:`fleet.telemetry.VehicleLinks.clock_s`), thread-safe.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from types import MappingProxyType
from typing import Protocol

import numpy as np

from fleet.cells import CellModel
from fleet.dispatch.options import DispatchOptions
from fleet.instance import Instance
from fleet.jobs import OperationTable, StationGraph
from fleet.legs import EuclideanLegs
from fleet.telemetry import VehicleSpec
from planner import Prism, World
from planner.kinematics import Kinematics

__all__ = ["ReadModel", "CoreView", "StraightLegs", "Publisher"]


class _DepotSpots(Protocol):
    def depot_spot(self, job: int) -> tuple[float, float, float]: ...


class _Zones(Protocol):
    zones: tuple[Prism, ...]


class CoreView(Protocol):
    """What :func:`publish` reads of the dispatch core (:class:`fleet.dispatch.DispatchCore`), in the
    loop's thread: the narrow interface the read model is built from."""

    world: World
    instance: Instance
    table: OperationTable
    job_index: Mapping[str, int]
    spots: _DepotSpots
    specs: list[VehicleSpec]
    vehicles: Mapping[int, VehicleSpec]
    options: DispatchOptions
    zone_windows: _Zones


@dataclass(frozen=True)
class StraightLegs:
    """How the service times a new order's legs before the dispatcher has it: straight lines at
    ``speed_mps`` (m/s), timed take-off to landing with ``kinematics`` (at ``cruise_alt_m``, the gripper
    at ``grab_alt_m``, metres) where the run's legs are (:class:`fleet.legs.EuclideanLegs`' settings);
    ``capacity_s``: a full charge, seconds of flight.

    Chosen so because a planner's legs would take seconds per order; a run whose legs are planned
    around buildings is estimated with plain straight lines at its speed, as before the read model."""

    speed_mps: float
    capacity_s: float
    kinematics: Kinematics | None = None
    cruise_alt_m: float = 40.0
    grab_alt_m: float = 1.5

    @classmethod
    def of(cls, instance: Instance) -> StraightLegs:
        legs = instance.legs
        if isinstance(legs, EuclideanLegs):
            return cls(legs.speed_mps, instance.capacity_s, legs.kinematics, legs.cruise_alt_m, legs.grab_alt_m)
        return cls(instance.speed_mps, instance.capacity_s)

    def station_graph(self, model: CellModel) -> StationGraph:
        """A station graph over ``model`` with a legs source of its own (its caches are nobody else's)."""
        legs = EuclideanLegs(self.speed_mps, self.kinematics, cruise_alt_m=self.cruise_alt_m,
                             grab_alt_m=self.grab_alt_m)
        return StationGraph(model, legs, self.capacity_s)


@dataclass(frozen=True)
class ReadModel:
    """The loop's state as of the end of one turn (module docstring).

    ``turn``: how many models the run has published before this one (increasing by one per turn);
    ``epoch_unix_s``: the Unix time at which the vehicles' clock read 0; ``world``: the world in force
    (the windowed zones due included); ``timed_zones``: the run's own windowed zones
    (:mod:`fleet.dispatch.zone_windows`), in force or not; ``model``: cells, stations and depots;
    ``table``: the operation table (its jobs in the order of ``job_index``, arrays read-only);
    ``depot_spots[j]``: where job ``j``'s parcel waits at its depot (ENU m); ``specs``: the vehicles in
    the run's order; ``vehicles``: schedule drone index -> vehicle; ``order_legs``: how a new order is
    timed before it is scheduled."""

    turn: int
    epoch_unix_s: float
    world: World
    timed_zones: tuple[Prism, ...]
    model: CellModel
    table: OperationTable
    job_index: Mapping[str, int]
    depot_spots: tuple[tuple[float, float, float], ...]
    specs: tuple[VehicleSpec, ...]
    vehicles: Mapping[int, VehicleSpec]
    options: DispatchOptions
    order_legs: StraightLegs

    def job(self, job_id: str) -> int | None:
        """Job ``job_id``'s position in :attr:`table` (its ``jobs``, ``first``, ``count``), or None when
        this turn's table does not hold it (not added yet)."""
        return self.job_index.get(job_id)

    def depot_spot(self, job_id: str) -> tuple[float, float, float] | None:
        """Where order ``job_id``'s parcel waits at its depot (ENU metres), or None when not in the table."""
        j = self.job_index.get(job_id)
        return None if j is None else self.depot_spots[j]


def _read_only(table: OperationTable) -> OperationTable:
    """A copy of ``table`` whose arrays are read-only views (the core's own arrays are untouched)."""
    views = {}
    for f in fields(table):
        value = getattr(table, f.name)
        if isinstance(value, np.ndarray):
            view = value.view()
            view.flags.writeable = False
            views[f.name] = view
    return replace(table, **views)


class Publisher:
    """Builds each turn's :class:`ReadModel` in the loop's thread (:meth:`publish`); it remembers which
    core table the last model was copied from (by identity: the core replaces its table whole), so
    that a turn that added no order reuses the copies."""

    def __init__(self) -> None:
        self.last: ReadModel | None = None
        self._source_table: OperationTable | None = None  # the core's, never handed to a reader

    def publish(self, core: CoreView, epoch_unix_s: float) -> ReadModel:
        """The read model of ``core`` as it is now. A new table's depot spots are
        the previous model's plus those of the jobs added (the core's spots keep the ones handed out:
        parcels lie on them)."""
        previous, table = self.last, core.table
        if previous is not None and self._source_table is table:
            frozen, index, spots = previous.table, previous.job_index, previous.depot_spots
        else:
            frozen = _read_only(table)
            index = MappingProxyType(dict(core.job_index))
            known = previous.depot_spots if previous is not None else ()
            if known and table.jobs[:len(known)] != previous.table.jobs:
                known = ()  # not the previous jobs with some added: every spot asked again
            spots = known + tuple(core.spots.depot_spot(j) for j in range(len(known), len(table.jobs)))
        model = ReadModel(
            turn=0 if previous is None else previous.turn + 1,
            epoch_unix_s=float(epoch_unix_s),
            world=core.world,
            timed_zones=tuple(core.zone_windows.zones),
            model=core.instance.model,
            table=frozen,
            job_index=index,
            depot_spots=spots,
            specs=tuple(core.specs) if previous is None else previous.specs,
            vehicles=MappingProxyType(dict(core.vehicles)) if previous is None else previous.vehicles,
            options=core.options,
            order_legs=StraightLegs.of(core.instance) if previous is None else previous.order_legs,
        )
        self.last, self._source_table = model, table
        return model
