"""Prisms and bounds: the shapes a world is made of (ENU metres, x east, y north, z up).

A leaf of :mod:`planner.world`: the world file's parser (:mod:`planner.world_io`) builds these, and
:class:`~planner.world.World` holds them, so neither needs the other's module (no import circle).
The choices behind them (lossless footprints, circles as circumscribed 32-gons) are in
:mod:`planner.world`'s docstring.
"""

from __future__ import annotations

import gc
import json
import math
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from shapely.geometry import Polygon
from shapely.geometry import box as shapely_box

from planner.errors import WorldWarning
from planner.time_windows import windows_to_json

__all__ = ["Prism", "Bounds", "FORMAT_VERSION", "CIRCLE_SIDES", "circle_polygon", "warn_clipped", "pack_prisms",
           "unpack_prisms"]

FORMAT_VERSION = 1
CIRCLE_SIDES = 32


@dataclass(frozen=True)
class Bounds:
    """The axis-aligned box the vehicles must stay in, ENU metres."""

    xmin: float
    ymin: float
    zmin: float
    xmax: float
    ymax: float
    zmax: float

    def as_tuple(self) -> tuple[float, float, float, float, float, float]:
        return (self.xmin, self.ymin, self.zmin, self.xmax, self.ymax, self.zmax)

    def contains(self, point: Sequence[float], tol: float = 1e-9) -> bool:
        x, y, z = point[:3]
        return (self.xmin - tol <= x <= self.xmax + tol and self.ymin - tol <= y <= self.ymax + tol
                and self.zmin - tol <= z <= self.zmax + tol)

    @property
    def footprint(self) -> Polygon:
        return shapely_box(self.xmin, self.ymin, self.xmax, self.ymax)


@dataclass(frozen=True, eq=False)
class Prism:
    """A vertical prism: a simple polygon footprint (ENU metres) extruded from ``zmin`` to ``zmax``.

    ``kind`` is ``"box"`` (axis-aligned, the fast path of the collision checker), ``"polygon"`` or
    ``"circle"`` (then ``circle`` holds ``(cx, cy, r)`` and ``footprint`` the circumscribed polygon).
    ``windows``: when a no-fly zone is in force, (start, end) Unix seconds UTC
    (:mod:`planner.time_windows`); empty, the default, for always. Planners ignore it (a zone is an
    obstacle to them whenever it is in the world); the dispatcher adds and lifts a windowed zone in
    its windows (:mod:`fleet.dispatch.zone_windows`).
    """

    footprint: np.ndarray
    zmin: float
    zmax: float
    id: str | None = None
    kind: str = "polygon"
    circle: tuple[float, float, float] | None = None
    tags: dict[str, str] = field(default_factory=dict)
    windows: tuple[tuple[float, float], ...] = ()

    @classmethod
    def box(cls, xmin: float, ymin: float, zmin: float, xmax: float, ymax: float, zmax: float,
            id: str | None = None) -> Prism:
        fp = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]], dtype=float)
        return cls(fp, float(zmin), float(zmax), id, "box")

    @classmethod
    def polygon(cls, points: Iterable[Sequence[float]], zmin: float, zmax: float,
                id: str | None = None, tags: dict[str, str] | None = None) -> Prism:
        return cls(np.asarray(list(points), dtype=float).reshape(-1, 2), float(zmin), float(zmax), id,
                   "polygon", None, dict(tags or {}))

    @classmethod
    def circular(cls, cx: float, cy: float, r: float, zmin: float, zmax: float,
                 id: str | None = None) -> Prism:
        return cls(circle_polygon(cx, cy, r), float(zmin), float(zmax), id, "circle",
                   (float(cx), float(cy), float(r)))

    @property
    def is_box(self) -> bool:
        return self.kind == "box"

    @property
    def bbox(self) -> tuple[float, float, float, float, float, float]:
        """(xmin, ymin, zmin, xmax, ymax, zmax) in metres."""
        lo = self.footprint.min(axis=0)
        hi = self.footprint.max(axis=0)
        return (float(lo[0]), float(lo[1]), self.zmin, float(hi[0]), float(hi[1]), self.zmax)

    def defect(self) -> str | None:
        """Why this prism cannot take part in planning, or None: a footprint that is not an (n >= 3, 2)
        array of finite metres, a floor or top that is not finite, a top not above the floor, or a
        footprint that is not simple (crossing itself, or of zero area). The readers of worlds and
        requests refuse these first with the field's name; this is the last guard of code that adds a
        prism to a live world (GEOS raises deep inside planning on a NaN vertex)."""
        fp = self.footprint
        if fp.ndim != 2 or fp.shape[1] != 2 or fp.shape[0] < 3:
            return f"the footprint has shape {fp.shape}; it needs at least 3 [x, y] points"
        if not np.isfinite(fp).all():
            return "the footprint has a coordinate that is not a finite number"
        if not (math.isfinite(self.zmin) and math.isfinite(self.zmax)):
            return f"the heights {self.zmin}..{self.zmax} are not finite numbers"
        if not self.zmax > self.zmin:
            return f"the top {self.zmax:g} m is not above the floor {self.zmin:g} m"
        shape = self.shape
        if not shape.is_valid or shape.area <= 0:
            from shapely.validation import explain_validity

            return f"the footprint is not simple ({explain_validity(shape)})"
        return None

    @property
    def shape(self) -> Polygon:
        """The footprint as a shapely polygon."""
        return Polygon(self.footprint)

    def ccw(self) -> np.ndarray:
        """The footprint vertices counter-clockwise (a copy when they were clockwise)."""
        x, y = self.footprint[:, 0], self.footprint[:, 1]
        area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
        return self.footprint.copy() if area2 >= 0 else self.footprint[::-1].copy()

    @property
    def area(self) -> float:
        return float(self.shape.area)

    def label(self, index: int, group: str = "obstacles") -> str:
        return f"{group}[{index}]" + (f" (id {self.id!r})" if self.id is not None else "")

    def to_dict(self) -> dict[str, Any]:
        if self.kind == "box":
            d: dict[str, Any] = {"box": list(self.bbox)}
        elif self.kind == "circle" and self.circle is not None:
            d = {"circle": list(self.circle), "zmin": self.zmin, "zmax": self.zmax}
        else:
            d = {"polygon": self.footprint.tolist(), "zmin": self.zmin, "zmax": self.zmax}
        if self.id is not None:
            d["id"] = self.id
        if self.tags:
            d["tags"] = dict(self.tags)
        if self.windows:
            d["windows"] = windows_to_json(self.windows)
        return d

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Prism):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(json.dumps(self.to_dict(), sort_keys=True))


def circle_polygon(cx: float, cy: float, r: float, sides: int = CIRCLE_SIDES) -> np.ndarray:
    """The regular polygon circumscribed about a circle (it contains the circle)."""
    R = r / math.cos(math.pi / sides)
    a = np.arange(sides) * (2 * math.pi / sides)
    return np.column_stack([cx + R * np.cos(a), cy + R * np.sin(a)])


def pack_prisms(prisms: Sequence[Prism]) -> dict[str, Any] | tuple[Prism, ...]:
    """``prisms`` as a few arrays and lists, for pickling (:func:`unpack_prisms` gives them back).

    Why: pickling 50,000 prisms one by one (a dataclass and a small numpy array each, every one a
    reduce call, and under Ray's serialiser a Python-level hook per object) took 0.50 s to dump and
    0.57 s to load for the 50,000-building city's world; one coordinates array with the ring lengths,
    the heights as one array and the ids and kinds as flat lists take 0.10 s and 0.13 s (the load is
    making the 50,000 Prism objects, with the collector paused: with it, twice that). Exact: the
    coordinates are float64 either way and the heights come back as the same Python floats. Prisms
    that do not fit that form (a footprint not float64 (k, 2), a height not a float) are returned as
    they are, pickled one by one as before.
    """
    prisms = tuple(prisms)
    fits = all(type(p.zmin) is float and type(p.zmax) is float and isinstance(p.footprint, np.ndarray)
               and p.footprint.dtype == np.float64 and p.footprint.ndim == 2 and p.footprint.shape[1] == 2
               for p in prisms)
    if not fits or not prisms:
        return prisms
    return {"xy": np.concatenate([p.footprint for p in prisms]),
            "sizes": np.array([len(p.footprint) for p in prisms], dtype=np.int64),
            "z": np.array([(p.zmin, p.zmax) for p in prisms], dtype=np.float64),
            "ids": [p.id for p in prisms], "kinds": [p.kind for p in prisms],
            "circles": {i: p.circle for i, p in enumerate(prisms) if p.circle is not None},
            "tags": {i: p.tags for i, p in enumerate(prisms) if p.tags},
            "windows": {i: p.windows for i, p in enumerate(prisms) if p.windows}}


def unpack_prisms(state: dict[str, Any] | tuple[Prism, ...]) -> tuple[Prism, ...]:
    """The prisms :func:`pack_prisms` packed. Each footprint is a view into one coordinates array (one
    buffer instead of 50,000; prisms are immutable, nothing writes to a footprint)."""
    if isinstance(state, tuple):
        return state
    # the collector would walk the growing heap several times while 50,000 prisms are made (half the time)
    paused = gc.isenabled()
    gc.disable()
    try:
        return _unpack(state)
    finally:
        if paused:
            gc.enable()


def _unpack(state: dict[str, Any]) -> tuple[Prism, ...]:
    xy, ends = state["xy"], np.cumsum(state["sizes"]).tolist()
    fps = [xy[a:b] for a, b in zip([0, *ends[:-1]], ends, strict=True)]  # 4x faster than np.split
    circles, tags, windows = state["circles"], state["tags"], state.get("windows", {})
    return tuple(Prism(fp, z0, z1, pid, kind, circles.get(i), dict(tags.get(i, ())), windows.get(i, ()))
                 for i, (fp, (z0, z1), pid, kind) in enumerate(zip(fps, state["z"].tolist(), state["ids"],
                                                                   state["kinds"], strict=True)))


def warn_clipped(message: str) -> None:
    warnings.warn(message, WorldWarning, stacklevel=3)
