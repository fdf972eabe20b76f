"""The cell model of thesis 7.1: hexagonal cells, a shared charging station (SCS) at every vertex, depots.

Frame: local ENU metres (x east, y north), the same as :class:`planner.World`. Cells are regular
**pointy-top** hexagons of side ``side_m`` in axial coordinates ``(q, r)``; cell ``(0, 0)`` is centred on
``origin`` and cell ``(q, r)`` on ``origin + side * (sqrt(3) * (q + r / 2), 1.5 * r)``. A cell's vertices
are at 30 + 60 i degrees from its centre. A vertex shared by two or three cells is one station
(deduplicated), so a station belongs to up to three cells; two stations are linked in the station graph
when they share a cell.

Choices (the thesis does not say):

* **Size.** A cell is sized so a drone can fly its perimeter (six sides) on one charge with a reserve:
  ``side = flight_time_s * speed_mps * (1 - reserve) / 6`` (:func:`hex_side_for_flight`). Any operation
  inside one cell (home -> pickup -> drop-off -> home, three points of one hexagon) is then at most
  ``3 * sqrt(3) * side`` < the perimeter, so it fits one charge.
* **Which cells.** For a rectangle, every cell whose hexagon overlaps the rectangle (positive area) and
  keeps at least one station; stations only at vertices inside the rectangle (a drone cannot be based
  outside the region). The grid is centred on the first depot, so the depot sits at a cell centre.
* **The thesis layout** (45 x 40 region, 37 cells, 65 stations): no symmetric 37-cell layout gives 65.
  The rectangle rule above with side 5 centred on the region gives exactly the radius-3 hexagon of
  hexagons (1 + 6 + 12 + 18 = 37 cells) with 66 stations, the depot at the centre (its cell's six stations
  serve every first leg), C = 30 (the perimeter) and a full recharge as long as a full flight
  (charge rate 1). :meth:`CellModel.thesis` builds it; the tests check the counts.
* **Stations in a world.** A vertex inside a building footprint or a no-fly zone (grown by
  ``clearance_m``) moves to the nearest free ground point (``placement="ground"``) or, with
  ``placement="roof"``, onto that building's roof when the roof is under the ceiling and outside no-fly
  zones (else to the ground). Every move is reported with a :class:`~fleet.errors.FleetWarning` naming the
  station and the distance, and kept in ``Station.moved_from``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from fleet import input_fields as F
from fleet.errors import InstanceError
from fleet.placement import place_stations
from fleet.station import Station

if TYPE_CHECKING:
    from planner.world import World

__all__ = ["Station", "Cell", "Depot", "CellModel", "hex_side_for_flight", "THESIS_REGION", "THESIS_SIDE"]

SQRT3 = math.sqrt(3.0)
THESIS_REGION = (0.0, 0.0, 45.0, 40.0)
THESIS_SIDE = 5.0
_KEY_DIGITS = 6


def hex_side_for_flight(flight_time_s: float, speed_mps: float, reserve: float = 0.0) -> float:
    """Side (metres) of a hexagon whose perimeter a drone flies on one charge, keeping ``reserve``.

    >>> hex_side_for_flight(30.0, 1.0)
    5.0
    >>> round(hex_side_for_flight(1200.0, 10.0, reserve=0.2), 3)
    1600.0
    """
    if not (flight_time_s > 0 and speed_mps > 0 and 0 <= reserve < 1):
        raise InstanceError(f"cell size needs flight time > 0, speed > 0 and 0 <= reserve < 1, got "
                            f"{flight_time_s}, {speed_mps}, {reserve}")
    return flight_time_s * speed_mps * (1.0 - reserve) / 6.0


@dataclass(frozen=True)
class Cell:
    """One hexagon: axial coordinates, centre (ENU m) and the ids of the stations at its vertices."""

    id: int
    q: int
    r: int
    centre: tuple[float, float]
    stations: tuple[int, ...]


@dataclass(frozen=True)
class Depot:
    """Where parcels start (ENU m) and the cell whose stations fly its first legs."""

    id: str
    x: float
    y: float
    z: float = 0.0
    cell: int = 0

    @property
    def xy(self) -> tuple[float, float]:
        return (self.x, self.y)


@dataclass(frozen=True)
class CellModel:
    """Cells, stations and depots over a region; see the module docstring for the geometry."""

    side_m: float
    origin: tuple[float, float]
    region: tuple[float, float, float, float]
    cells: tuple[Cell, ...]
    stations: tuple[Station, ...]
    depots: tuple[Depot, ...]
    _by_axial: dict[tuple[int, int], int] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._by_axial.update({(c.q, c.r): c.id for c in self.cells})

    # ---- construction ---------------------------------------------------------------------------
    @classmethod
    def rectangle(cls, xmin: float, ymin: float, xmax: float, ymax: float, side_m: float,
                  drones_per_station: int = 1, depots: Sequence[Sequence[float]] | None = None,
                  radius: int | None = None) -> CellModel:
        """Cells over the rectangle (ENU m), the grid centred on the first depot (default: the centre).

        ``radius``, when given, keeps only the cells within that many steps of the depot's cell (a
        hexagon of hexagons, as in the thesis).
        """
        if not (xmax > xmin and ymax > ymin and side_m > 0):
            raise InstanceError(f"region [{xmin}, {ymin}, {xmax}, {ymax}] or cell side {side_m} is empty")
        if drones_per_station < 1:
            raise InstanceError(f"drones per station must be >= 1, got {drones_per_station}")
        estimate = (xmax - xmin + 2 * side_m) * (ymax - ymin + 2 * side_m) / (1.5 * SQRT3 * side_m * side_m)
        if not estimate <= F.MAX_CELLS:
            raise InstanceError(f"cells of side {side_m:g} m over a {xmax - xmin:g} x {ymax - ymin:g} m region would "
                                f"be about {estimate:.0f}; an instance may hold at most {F.MAX_CELLS} cells")
        depot_xy = [(float(d[0]), float(d[1])) for d in (depots or [((xmin + xmax) / 2, (ymin + ymax) / 2)])]
        origin = depot_xy[0]
        cells, stations = _tile(origin, (xmin, ymin, xmax, ymax), side_m, drones_per_station, radius)
        if len(stations) * drones_per_station > F.MAX_DRONES:
            raise InstanceError(f"{len(stations)} stations x {drones_per_station} drones is more than the "
                                f"{F.MAX_DRONES} drones an instance may hold")
        model = cls(side_m, origin, (xmin, ymin, xmax, ymax), tuple(cells), tuple(stations), ())
        return model.with_depots(depot_xy)

    @classmethod
    def thesis(cls, drones_per_station: int = 1) -> CellModel:
        """The thesis' experiment: 45 x 40 region, side 5, 37 cells, 66 stations, depot at the centre.

        The 37 cells (radius 3) leave 2.7 % of the box (eight corner slivers) outside every cell; the
        job generator draws destinations inside the cells.
        """
        return cls.rectangle(*THESIS_REGION, THESIS_SIDE, drones_per_station, radius=3)

    @classmethod
    def for_world(cls, world: World, side_m: float, drones_per_station: int = 1,
                  depots: Sequence[Sequence[float]] | None = None, placement: str = "ground",
                  clearance_m: float = 3.0) -> CellModel:
        """Cells over a world's bounds, stations moved out of buildings and no-fly zones (see module)."""
        b = world.bounds
        model = cls.rectangle(b.xmin, b.ymin, b.xmax, b.ymax, side_m, drones_per_station, depots)
        return replace(model, stations=place_stations(model.stations, world, placement, clearance_m))

    def with_depots(self, depots: Sequence[Sequence[float]]) -> CellModel:
        """A copy with these depots (ENU m); each must lie in a cell."""
        out = []
        for i, d in enumerate(depots):
            cell = self.cell_at(d[:2])
            if cell is None:
                raise InstanceError(f"depot {i} at ({d[0]:.1f}, {d[1]:.1f}) lies outside every cell")
            z = float(d[2]) if len(d) > 2 else 0.0
            out.append(Depot(f"depot{i}" if i else "depot", float(d[0]), float(d[1]), z, cell))
        return replace(self, depots=tuple(out), _by_axial={})

    def with_drones(self, drones: Sequence[int] | int) -> CellModel:
        """A copy with ``drones`` per station (one number, or one per station)."""
        counts = [int(drones)] * len(self.stations) if isinstance(drones, int) else [int(n) for n in drones]
        if len(counts) != len(self.stations):
            raise InstanceError(f"{len(counts)} drone counts for {len(self.stations)} stations")
        return replace(self, stations=tuple(replace(s, drones=n) for s, n in zip(self.stations, counts,
                                                                                    strict=True)),
                       _by_axial={})

    # ---- queries --------------------------------------------------------------------------------
    def cell_at(self, point: Sequence[float]) -> int | None:
        """The id of the cell containing ``point`` (ENU m), or None when no cell of the model does."""
        q, r = _axial_round((point[0] - self.origin[0]) / self.side_m, (point[1] - self.origin[1]) / self.side_m)
        return self._by_axial.get((q, r))

    def cell_polygon(self, cell: int) -> np.ndarray:
        """(6, 2) vertices (ENU m) of a cell, counter-clockwise from 30 degrees."""
        cx, cy = self.cells[cell].centre
        return _hex_vertices(cx, cy, self.side_m)

    def stations_of_cells(self, cells: Sequence[int]) -> tuple[int, ...]:
        """Sorted ids of the stations at the vertices of any of these cells."""
        return tuple(sorted({s for c in cells for s in self.cells[c].stations}))

    def linked(self, a: int, b: int) -> bool:
        """Whether two stations share a cell (an edge of the station graph)."""
        return bool(set(self.stations[a].cells) & set(self.stations[b].cells))

    @property
    def drone_count(self) -> int:
        return sum(s.drones for s in self.stations)

    def to_dict(self) -> dict[str, Any]:
        return {
            "side_m": self.side_m, "origin": list(self.origin), "region": list(self.region),
            "cells": [{"id": c.id, "q": c.q, "r": c.r, "stations": list(c.stations)} for c in self.cells],
            "stations": [_station_dict(s) for s in self.stations],
            "depots": [{"id": d.id, "x": d.x, "y": d.y, "z": d.z} for d in self.depots],
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "<instance>") -> CellModel:
        """The model of an instance file's ``cells`` object; every field is checked (:mod:`fleet.input_fields`).

        Station ids, when written, must be the station's index: cells name their stations by index, so a
        duplicate or shuffled id would silently attach drones to the wrong place.
        """
        at = f"{source}: cells"
        data = F.obj(data, at)
        for key in ("side_m", "origin", "region", "cells", "stations"):
            if key not in data:
                raise InstanceError(f"{at}: missing field {key!r}")
        side = F.number(data["side_m"], f"{at}.side_m", 1e-3, F.MAX_COORDINATE_M)
        origin = _xy(data["origin"], f"{at}.origin")
        region = _rect(data["region"], f"{at}.region")
        if not (region[2] > region[0] and region[3] > region[1]):
            raise InstanceError(f"{at}.region {list(region)} is empty (xmax <= xmin or ymax <= ymin)")
        cells_in = F.items(data["cells"], f"{at}.cells", F.MAX_CELLS)
        stations_in = F.items(data["stations"], f"{at}.stations", F.MAX_STATIONS)
        member: dict[int, list[int]] = {}
        cells = []
        seen: dict[tuple[int, int], int] = {}
        for i, c in enumerate(cells_in):
            where = f"{at}.cells[{i}]"
            c = F.obj(c, where)
            q = F.integer(c.get("q"), f"{where}.q", -F.MAX_AXIAL, F.MAX_AXIAL)
            r = F.integer(c.get("r"), f"{where}.r", -F.MAX_AXIAL, F.MAX_AXIAL)
            if (q, r) in seen:
                raise InstanceError(f"{where}: q {q}, r {r} is the same hexagon as cells[{seen[q, r]}]")
            seen[q, r] = i
            cx, cy = _centre(origin, side, q, r)
            ids = tuple(F.integer(v, f"{where}.stations[{k}]", 0, len(stations_in) - 1)
                        for k, v in enumerate(F.items(c.get("stations"), f"{where}.stations", 6)))
            for station_id in ids:
                member.setdefault(station_id, []).append(i)
            cells.append(Cell(i, q, r, (cx, cy), ids))
        stations = []
        drones = 0
        for i, s in enumerate(stations_in):
            where = f"{at}.stations[{i}]"
            s = F.obj(s, where)
            sid = s.get("id", i)
            if type(sid) is not int or sid != i:
                taken = type(sid) is int and 0 <= sid < i
                again = f" (and ids must be unique: {sid} is stations[{sid}]'s)" if taken else ""
                raise InstanceError(f"{where}.id {F.show(sid)} must be the station's index {i}: cells name their "
                                    f"stations by index{again}")
            x = F.number(s.get("x"), f"{where}.x")
            y = F.number(s.get("y"), f"{where}.y")
            z = F.number(s.get("z", 0.0), f"{where}.z")
            n = F.integer(s.get("drones", 1), f"{where}.drones", 0, F.MAX_DRONES)
            if n < 1:
                raise InstanceError(f"{where}: station {i} has no drones (drones {n}; every station needs >= 1)")
            drones += n
            if drones > F.MAX_DRONES:
                raise InstanceError(f"{where}.drones: more than {F.MAX_DRONES} drones in all; an instance may "
                                    f"hold at most {F.MAX_DRONES}")
            moved = s.get("moved_from")
            moved = None if moved is None else _xy(moved, f"{where}.moved_from")
            if i not in member:
                raise InstanceError(f"{where} is in no cell")
            stations.append(Station(i, x, y, z, n, tuple(member[i]), moved))
        model = cls(side, origin, region, tuple(cells), tuple(stations), ())
        depots = []
        for i, d in enumerate(F.items(data.get("depots", []), f"{at}.depots", F.MAX_STATIONS)):
            where = f"{at}.depots[{i}]"
            d = F.obj(d, where)
            depots.append([F.number(d.get(k, 0.0 if k == "z" else None), f"{where}.{k}") for k in ("x", "y", "z")])
        return model.with_depots(depots) if depots else model


def _numbers(value: Any, n: int, where: str) -> list[float]:
    if not isinstance(value, list) or len(value) != n:
        raise InstanceError(f"{where} must be a list of {n} numbers, got {F.show(value)}")
    return [F.number(v, f"{where}[{k}]") for k, v in enumerate(value)]


def _xy(value: Any, where: str) -> tuple[float, float]:
    """An ``[x, y]`` point, ENU metres."""
    x, y = _numbers(value, 2, where)
    return (x, y)


def _rect(value: Any, where: str) -> tuple[float, float, float, float]:
    """An ``[xmin, ymin, xmax, ymax]`` region, ENU metres."""
    xmin, ymin, xmax, ymax = _numbers(value, 4, where)
    return (xmin, ymin, xmax, ymax)


def _station_dict(s: Station) -> dict[str, Any]:
    d: dict[str, Any] = {"id": s.id, "x": s.x, "y": s.y, "z": s.z, "drones": s.drones}
    if s.moved_from is not None:
        d["moved_from"] = list(s.moved_from)
    return d


def _centre(origin: tuple[float, float], side: float, q: int, r: int) -> tuple[float, float]:
    return (origin[0] + side * SQRT3 * (q + r / 2.0), origin[1] + side * 1.5 * r)


def _hex_vertices(cx: float, cy: float, side: float) -> np.ndarray:
    a = np.radians(30.0 + 60.0 * np.arange(6))
    return np.column_stack([cx + side * np.cos(a), cy + side * np.sin(a)])


def _axial_round(fx: float, fy: float) -> tuple[int, int]:
    """Axial cell of a point given in units of the side, relative to cell (0, 0) (cube rounding)."""
    q = SQRT3 / 3.0 * fx - fy / 3.0
    r = 2.0 / 3.0 * fy
    x, z = q, r
    y = -x - z
    rx, ry, rz = round(x), round(y), round(z)
    dx, dy, dz = abs(rx - x), abs(ry - y), abs(rz - z)
    if dx > dy and dx > dz:
        rx = -ry - rz
    elif dy <= dz:
        rz = -rx - ry
    return int(rx), int(rz)


def _tile(origin: tuple[float, float], rect: tuple[float, float, float, float], side: float,
          k: int, radius: int | None) -> tuple[list[Cell], list[Station]]:
    from shapely.geometry import Polygon, box

    xmin, ymin, xmax, ymax = rect
    region = box(xmin, ymin, xmax, ymax)
    tol = 1e-9 * max(1.0, side)
    rmax = int(math.ceil(max(abs(ymin - origin[1]), abs(ymax - origin[1])) / (1.5 * side))) + 1
    qspan = int(math.ceil(max(abs(xmin - origin[0]), abs(xmax - origin[0])) / (SQRT3 * side))) + rmax + 2
    keys: dict[tuple[float, float], int] = {}
    points: list[tuple[float, float]] = []
    raw: list[tuple[int, int, tuple[float, float], list[int]]] = []
    for r in range(-rmax, rmax + 1):
        for q in range(-qspan, qspan + 1):
            if radius is not None and max(abs(q), abs(r), abs(q + r)) > radius:
                continue
            cx, cy = _centre(origin, side, q, r)
            verts = _hex_vertices(cx, cy, side)
            if Polygon(verts).intersection(region).area <= 1e-9 * side * side:
                continue
            ids = []
            for vx, vy in verts:
                if not (xmin - tol <= vx <= xmax + tol and ymin - tol <= vy <= ymax + tol):
                    continue
                key = (round(vx, _KEY_DIGITS), round(vy, _KEY_DIGITS))
                if key not in keys:
                    keys[key] = len(points)
                    points.append((min(max(float(vx), xmin), xmax), min(max(float(vy), ymin), ymax)))
                ids.append(keys[key])
            if ids:
                raw.append((q, r, (cx, cy), ids))
    # number stations by position (south to north, west to east) so ids read naturally on a map
    order = sorted(range(len(points)), key=lambda i: (round(points[i][1], 3), round(points[i][0], 3)))
    renum = {old: new for new, old in enumerate(order)}
    raw.sort(key=lambda c: (c[1], c[0]))
    cells = [Cell(i, q, r, centre, tuple(sorted(renum[s] for s in ids))) for i, (q, r, centre, ids) in
             enumerate(raw)]
    member: dict[int, list[int]] = {}
    for c in cells:
        for s in c.stations:
            member.setdefault(s, []).append(c.id)
    stations = [Station(new, *points[old], 0.0, k, tuple(member[new])) for new, old in enumerate(order)]
    return cells, stations
