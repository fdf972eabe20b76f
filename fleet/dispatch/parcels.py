"""Where parcels are and where they go: pickup and drop-off points of operations, and a fallen parcel.

Each parcel has its own spot at a station and at the depot (:func:`fleet.dispatch.options.parcel_spot`,
``pad_spacing_m`` apart), so that a gripper takes the right parcel when several wait at one station. A
parcel that came down with a failed carrier is picked up from where it lies (custody ``point``), unless
it lies inside a building footprint or a no-fly zone: then it is lost there.
"""

from __future__ import annotations

from shapely.geometry import Point

from fleet.dispatch.options import parcel_spot
from fleet.dispatch.store import Custody
from fleet.instance import Instance
from fleet.jobs import OperationTable
from planner import World

__all__ = ["Spots", "where_it_fell"]


class Spots:
    """Pickup and drop-off points (ENU metres) of the operations of ``table``; spots are cached, the
    world (and its no-fly zones) given at construction."""

    def __init__(self, world: World, instance: Instance, table: OperationTable, spacing_m: float) -> None:
        self.world, self.instance, self.table, self.spacing_m = world, instance, table, spacing_m
        self._cache: dict[tuple[str, int], tuple[float, float, float]] = {}

    def spot(self, key: str, base, job: int) -> tuple[float, float, float]:
        if (key, job) not in self._cache:
            self._cache[(key, job)] = parcel_spot(base, job, self.spacing_m, self.world)
        return self._cache[(key, job)]

    def grown(self, world: World, instance: Instance, table: OperationTable) -> Spots:
        """Spots for a grown instance (new orders), keeping the ones already handed out (parcels lie
        on them)."""
        new = Spots(world, instance, table, self.spacing_m)
        new._cache = dict(self._cache)
        return new

    def depot_spot(self, job: int) -> tuple[float, float, float]:
        """Where job ``job``'s parcel waits at its depot: place it there."""
        jb = self.table.jobs[job]
        depot = next(d for d in self.instance.model.depots if d.id == jb.depot)
        return self.spot(depot.id, (depot.x, depot.y, depot.z), job)

    def pickup(self, op: int, custody: Custody | None = None) -> tuple[float, float, float]:
        """Where operation ``op`` picks its parcel up: where it fell (custody ``point``), else its spot."""
        if custody is not None and custody.kind == "point" and custody.position is not None:
            return tuple(float(v) for v in custody.position)
        o = self.table.operations[op]
        if o.index == 0:
            return self.depot_spot(o.job)
        s = self.instance.model.stations[o.pickup_station]
        return self.spot(f"s{s.id}", s.position, o.job)

    def dropoff(self, op: int) -> tuple[float, float, float]:
        o = self.table.operations[op]
        if o.dropoff_station is None:
            return tuple(float(v) for v in o.dropoff)
        s = self.instance.model.stations[o.dropoff_station]
        return self.spot(f"s{s.id}", s.position, o.job)

    def home(self, station: int) -> tuple[float, float, float]:
        return tuple(float(v) for v in self.instance.model.stations[station].position)


def where_it_fell(world: World, position: tuple[float, float, float]) -> tuple[tuple[float, float, float], str | None]:
    """(ground point under ``position``, the obstacle or no-fly zone it lies in, or None). The parcel
    lies on the ground below the vehicle's last reported position; inside a building footprint it is on
    the roof, out of reach of a gripper that hovers 1.5 m above street level: lost."""
    ground = (float(position[0]), float(position[1]), 0.0)
    for p in world.prisms:
        if p.shape.contains(Point(ground[:2])):
            return ground, p.id or "an obstacle"
    return ground, None
