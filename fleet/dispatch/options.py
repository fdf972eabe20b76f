"""The inputs of a run that are not the world or the instance: options, vehicles, parcel spots.

:class:`DispatchOptions` (speeds m/s, altitudes and distances metres, times seconds), the schedule
drone -> vehicle mapping (:func:`assign_vehicles`) and where a parcel waits at a station or depot
(:func:`parcel_spot`, deterministic so a resumed run finds the same spots without storing them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from fleet.errors import FleetError
from fleet.instance import Instance
from fleet.telemetry import VehicleSpec
from planner import World

__all__ = ["DispatchOptions", "DispatchError", "RunFinished", "parcel_spot", "assign_vehicles"]


class DispatchError(FleetError):
    """A dispatch that cannot start: vehicles that do not match the stations, a database of another run."""


class RunFinished(DispatchError):
    """``resume`` of a run that has ended: nothing to do (the command line says so and exits 0)."""


@dataclass(frozen=True)
class DispatchOptions:
    """Knobs of a run. Speeds m/s, altitudes and distances metres, times seconds."""

    algorithm: str = "ga-ls"
    seed: int = 0
    cruise_alt_m: float = 40.0
    speed_mps: float = 10.0
    clearance_m: float = 2.0
    # parcel spots (pads) apart: more than the horizontal separation minimum, so that two drones may
    # hover over neighbouring spots at once without their intents meeting
    pad_spacing_m: float = 12.0
    link_timeout_s: float = 6.0
    settle_s: float = 30.0  # longest wait for a failed carrier to come to rest before its parcel is placed
    max_attempts: int = 3
    deadline_wall_s: float = 1800.0
    status_every_s: float = 10.0
    upload_fence: bool = True
    airspace: bool = True  # reserve each leg's 4D intent before its upload (fleet.dispatch.airspace)
    separation_h_m: float = 10.0
    separation_v_m: float = 5.0
    intent_slack_s: float = 10.0  # how early/late a flight may be against its intent at take-off
    max_hold_s: float = 600.0
    # fly by the timetable (fleet.dispatch.departures): every leg reserved ahead in queue order, uploaded
    # while its drone waits on the ground, started at its planned take-off; off: first come, first served
    timetable: bool = True
    warmup_s: float = 600.0  # longest wait for the first legs' uploads before the timetable starts anyway
    # re-time the schedule itself with planned, timed legs (fleet.schedulers.retime); off by default: the
    # prediction (fleet.dispatch.preflight) already times the schedule's legs as built for the flight,
    # and planning every leg twice (station centres, then parcel spots) doubles the set-up time
    retime: bool = False
    # the service (skyrelay serve): keep running when every parcel is done, for orders still to come,
    # until stop(); the wall-clock deadline does not apply
    serve: bool = False
    energy_j_per_m: float = 6.0
    hover_w: float = 150.0
    battery_j: float = 4 * 3.7 * 5000 * 3.6


def parcel_spot(base: Sequence[float], slot: int, spacing_m: float, world: World | None = None
                ) -> tuple[float, float, float]:
    """Where parcel ``slot`` (its job's index) waits at a station or depot, ENU metres: the ``slot``-th
    free point of a square spiral around ``base``, ``spacing_m`` apart, skipping points inside a building
    footprint or a no-fly zone grown by half a spacing. Deterministic, so a resumed run finds the same
    spots without storing them. The grown footprints of a world are built once (an STRtree, kept for
    the last few worlds) and each spiral's points tested in one bulk query, rings added until enough
    are free: 40 parcels at 40 stations took minutes with a shape-by-shape test."""
    x0, y0 = float(base[0]), float(base[1])
    z0 = float(base[2]) if len(base) > 2 else 0.0
    tree = _blockers(world, spacing_m) if world is not None else None
    ring = max(1, math.isqrt(slot + 1))
    while True:
        cells = _SPIRAL[:(2 * ring + 1) ** 2]
        pts = [(round(x0 + i * spacing_m, 3), round(y0 + j * spacing_m, 3)) for i, j in cells]
        blocked = np.zeros(len(pts), dtype=bool)
        if tree is not None:
            hit = tree.query(shapely.points(pts), predicate="within")[0]
            blocked[hit] = True
        free = np.nonzero(~blocked)[0]
        if len(free) > slot:
            p = pts[int(free[slot])]
            return (p[0], p[1], z0)
        if ring >= _SPIRAL_RINGS - 1:
            raise DispatchError(f"no free spot for parcel slot {slot} near ({x0:.0f}, {y0:.0f})")
        ring = min(2 * ring, _SPIRAL_RINGS - 1)


_SPIRAL_RINGS = 50
# the spiral's cells (i, j), ring by ring: ring r holds the cells with max(|i|, |j|) == r
_SPIRAL = [(0, 0)] + [(i, j) for r in range(1, _SPIRAL_RINGS) for i in range(-r, r + 1) for j in range(-r, r + 1)
                      if max(abs(i), abs(j)) == r]
_BLOCKERS: dict[tuple[int, float], tuple[World, shapely.STRtree]] = {}


def _blockers(world: World, spacing_m: float) -> shapely.STRtree:
    """The world's buildings and no-fly zones grown by half a spacing, as an STRtree (cached per world)."""
    key = (id(world), float(spacing_m))
    hit = _BLOCKERS.get(key)
    if hit is None or hit[0] is not world:
        if len(_BLOCKERS) >= 8:
            _BLOCKERS.pop(next(iter(_BLOCKERS)))
        hit = (world, shapely.STRtree([p.shape.buffer(spacing_m / 2) for p in world.prisms]))
        _BLOCKERS[key] = hit
    return hit[1]


def assign_vehicles(instance: Instance, vehicles: Sequence[VehicleSpec]) -> dict[int, VehicleSpec]:
    """Schedule drone index -> vehicle: drones are numbered station by station, vehicles taken in file
    order per station. Every station needs exactly as many vehicles as it has drones. A vehicle is
    (network, sysid) (:attr:`fleet.telemetry.VehicleSpec.network`): the same system id on two networks
    is two vehicles, the same on one network is refused, as is an id given twice."""
    table = instance.table()
    by_station: dict[int, list[VehicleSpec]] = {}
    seen: dict[object, str] = {}
    for v in vehicles:
        for key, what in ((("id", v.id), f"id {v.id!r}"), ((v.network, v.sysid), f"system {v.sysid} on {v.network}")):
            if key in seen:
                raise DispatchError(f"vehicles {seen[key]!r} and {v.id!r} have the same {what}")
            seen[key] = v.id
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
