"""The inputs of a run that are not the world or the instance: options, vehicles, parcel spots.

:class:`DispatchOptions` (speeds m/s, altitudes and distances metres, times seconds), the schedule
drone -> vehicle mapping (:func:`assign_vehicles`) and where a parcel waits at a station or depot
(:func:`parcel_spot`, deterministic so a resumed run finds the same spots without storing them).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import shapely

from fleet.errors import FleetError
from fleet.instance import Instance
from fleet.remote_id import DEFAULT_OPERATOR_ID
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
    airspace: bool = True  # reserve each leg's 4D intent before its upload (fleet.dispatch.flight_slots)
    separation_h_m: float = 10.0
    separation_v_m: float = 5.0
    # how early/late a flight may be against its intent at take-off, s; a leg later than half of it is
    # reserved again. 4 s: at speed-up 16 the demo's take-offs were -1.8..+3.3 s of their slots (10th to
    # 90th percentile; started at the slot less the measured start time), and every second of it widens
    # every volume of every intent: on paper the 40-parcel run's deconfliction cost +25 % at 10 s, +10 % at 4 s
    intent_slack_s: float = 4.0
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
    # a leg takes off only with its planned energy plus this fraction of the pack left over (above PX4's
    # BAT_LOW_THR 0.15, so that the low-battery warning and the RTL at BAT_CRIT_THR are never reached),
    # else its drone charges on its pad first, at charge_w (the simulator's SIM_CHARGE_W; a real
    # charger's figure goes here); the timetable counts that charging (fleet.dispatch.timetable.PackForecast)
    battery_reserve: float = 0.2
    charge_w: float = 500.0
    # the world's no-fly zones with time windows (fleet.dispatch.zone_windows): the UTC instant (Unix s)
    # the run starts at, against which their windows are read (None: the wall time when run() begins),
    # and how long before a window opens (vehicles' seconds) its zone is added, so flights are re-planned
    # around it before it is in force
    start_unix_s: float | None = None
    zone_lead_s: float = 30.0
    # Remote ID (fleet.remote_id): a leg takes off only on a vehicle whose Remote ID is healthy, else the
    # vehicle is taken out ("remote-id") and its legs go to the others. On by default: EU (2019/945,
    # 2019/947) and US (14 CFR 89) rules require Remote ID; off only where the operation is exempt
    require_remote_id: bool = True
    # the OPEN_DRONE_ID_OPERATOR_ID the dispatcher sends (the operator registration number an authority
    # issued; the default is a placeholder no authority issued)
    operator_id: str = DEFAULT_OPERATOR_ID


def parcel_spot(base: Sequence[float], slot: int, spacing_m: float, world: World | None = None
                ) -> tuple[float, float, float]:
    """Where parcel ``slot`` (its job's index) waits at a station or depot, ENU metres: the ``slot``-th
    free point of a square spiral around ``base``, ``spacing_m`` apart, skipping points inside a building
    footprint or a no-fly zone grown by half a spacing, and those within half a spacing of the world's
    edge or beyond it (a station near the edge with many parcels: a spot outside lost its parcel).
    Deterministic, so a resumed run finds the same spots without storing them. The free points found
    are kept per world and base (a run with hundreds of parcels asks for each slot, and each ring is
    tested at once)."""
    x0, y0 = float(base[0]), float(base[1])
    z0 = float(base[2]) if len(base) > 2 else 0.0
    key = (id(world), x0, y0, float(spacing_m))
    hit = _SPIRALS.get(key)
    if hit is None or hit[0] is not world:
        if len(_SPIRALS) > 512:
            _SPIRALS.clear()
        shapes = [p.shape.buffer(spacing_m / 2) for p in world.prisms] if world is not None else []
        hit = _SPIRALS[key] = [world, shapely.STRtree(shapes) if shapes else None, [], 0]
    _, tree, free, _ = hit
    while len(free) <= slot and hit[3] < 50:
        ring = hit[3]
        cells = [(0, 0)] if ring == 0 else [(i, j) for i in range(-ring, ring + 1) for j in range(-ring, ring + 1)
                                            if max(abs(i), abs(j)) == ring]
        points = [(round(x0 + i * spacing_m, 3), round(y0 + j * spacing_m, 3)) for i, j in cells]
        inside = set() if tree is None else set(tree.query(shapely.points(points), predicate="within")[0].tolist())
        if world is not None:  # and not outside the world: no leg could be planned to it
            b, m = world.bounds, spacing_m / 2
            inside.update(k for k, (x, y) in enumerate(points)
                          if not (b.xmin + m <= x <= b.xmax - m and b.ymin + m <= y <= b.ymax - m))
        free.extend(p for k, p in enumerate(points) if k not in inside)
        hit[3] = ring + 1
    if slot < len(free):
        return (free[slot][0], free[slot][1], z0)
    raise DispatchError(f"no free spot for parcel slot {slot} near ({x0:.0f}, {y0:.0f})")


#: (world id, base x, base y, spacing) -> [world, tree of the grown prisms, free points so far, rings done]
_SPIRALS: dict[tuple[int, float, float, float], list] = {}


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
