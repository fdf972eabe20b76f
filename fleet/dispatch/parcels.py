"""Where drones live and parcels wait: home pads, pickup and drop-off points, and a fallen parcel.

A station is a vertiport (issue 11 item 3): each of its drones has its own **home pad**, where it takes
off, lands and waits landed, and each parcel its own spot, all on one square spiral around the station
(:func:`fleet.dispatch.options.parcel_spot`, ``pad_spacing_m`` apart, more than the horizontal
separation minimum plus its buffer): the station's drones take the first slots (drone rank at its
station: slot 0, the station's centre unless a building is too close, for its first drone), the parcels
the slots after the most drones any station has (slot ``max drones per station + job index``), so no
parcel waits on a pad and no two of a station's drones share a take-off and landing column. Before pads,
every drone of a station took off from and landed on its centre: the columns of a station's drones met,
and 42 % of the conflicts the airspace resolved by a ground hold were those. Depots have no drones: a
parcel's spot there is slot ``job index``. A parcel that came down with a failed carrier is picked up
from where it lies (custody ``point``), unless it lies inside a building footprint or a no-fly zone:
then it is lost there.
"""

from __future__ import annotations

import numpy as np
from shapely.geometry import Point

from fleet.dispatch.options import parcel_spot
from fleet.dispatch.store import Custody
from fleet.instance import Instance
from fleet.jobs import OperationTable
from planner import World

__all__ = ["Spots", "home_pads", "where_it_fell"]


def home_pads(world: World, instance: Instance, spacing_m: float) -> list[tuple[float, float, float]]:
    """Each drone's home pad (ENU metres, z its station's ground), by the schedule's drone index: the
    drone's rank among its station's drones as a slot of the station's spiral (module docstring)."""
    stations = instance.model.stations
    rank: dict[int, int] = {}
    pads = []
    for st in instance.table().drone_station.tolist():
        r = rank[st] = rank.get(st, -1) + 1
        pads.append(parcel_spot(stations[st].position, r, spacing_m, world))
    return pads


class Spots:
    """Pickup and drop-off points (ENU metres) of the operations of ``table``; spots are cached, the
    world (and its no-fly zones) given at construction."""

    def __init__(self, world: World, instance: Instance, table: OperationTable, spacing_m: float) -> None:
        self.world, self.instance, self.table, self.spacing_m = world, instance, table, spacing_m
        self._cache: dict[tuple[str, int], tuple[float, float, float]] = {}
        counts = np.bincount(table.drone_station) if len(table.drone_station) else np.zeros(1, dtype=np.int64)
        self.pad_slots = int(counts.max())  # station slots below this are home pads
        self._pads: list[tuple[float, float, float]] | None = None

    def spot(self, key: str, base, job: int, first_slot: int = 0) -> tuple[float, float, float]:
        if (key, job) not in self._cache:
            self._cache[(key, job)] = parcel_spot(base, first_slot + job, self.spacing_m, self.world)
        return self._cache[(key, job)]

    def grown(self, world: World, instance: Instance, table: OperationTable) -> Spots:
        """Spots for a grown instance (new orders), keeping the ones already handed out (parcels lie
        on them)."""
        new = Spots(world, instance, table, self.spacing_m)
        new._cache = dict(self._cache)
        new._pads = self._pads  # the same drones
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
        return self.spot(f"s{s.id}", s.position, o.job, self.pad_slots)

    def dropoff(self, op: int) -> tuple[float, float, float]:
        o = self.table.operations[op]
        if o.dropoff_station is None:
            return tuple(float(v) for v in o.dropoff)
        s = self.instance.model.stations[o.dropoff_station]
        return self.spot(f"s{s.id}", s.position, o.job, self.pad_slots)

    def home(self, drone: int) -> tuple[float, float, float]:
        """Drone ``drone``'s home pad (schedule drone index; :func:`home_pads`), ENU metres."""
        if self._pads is None:
            self._pads = home_pads(self.world, self.instance, self.spacing_m)
        return self._pads[drone]


def where_it_fell(world: World, position: tuple[float, float, float]) -> tuple[tuple[float, float, float], str | None]:
    """(ground point under ``position``, the obstacle or no-fly zone it lies in, or None). The parcel
    lies on the ground below the vehicle's last reported position; inside a building footprint it is on
    the roof, out of reach of a gripper that hovers 1.5 m above street level: lost."""
    ground = (float(position[0]), float(position[1]), 0.0)
    for p in world.prisms:
        if p.shape.contains(Point(ground[:2])):
            return ground, p.id or "an obstacle"
    return ground, None
