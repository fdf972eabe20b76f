"""The world model: obstacles as vertical prisms, no-fly zones, bounds and a geodetic origin.

Frame: local ENU metres (x east, y north, z up, z = 0 at the origin's altitude). The JSON format
(version 1) is the one of ``DESIGN.md``::

    {"version": 1,
     "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
     "bounds": [0, 0, 0, 1500, 1500, 100],
     "obstacles": [{"box": [10, 20, 0, 25, 31, 60]},
                   {"polygon": [[100, 100], [140, 100], [120, 150]], "zmin": 0, "zmax": 35, "id": "b17"}],
     "no_fly": [{"polygon": [[600, 600], [700, 600], [700, 700]], "zmin": 0, "zmax": 1000}]}

Beyond DESIGN.md, a zone may be a circle, ``{"circle": [cx, cy, r], "zmin": .., "zmax": ..}`` (fences
have circles), any obstacle may carry ``"tags": {...}`` (strings, for instance OSM's ``name``), and a
no-fly zone may carry ``"windows": [{"start": RFC 3339, "end": RFC 3339}, ...]``: in force only in them
(:mod:`planner.time_windows`; without it, at all times, as every older file means). ``z = 0`` is the
ground: the world has no terrain, its ground is the plane at the origin's altitude (AMSL).
Loading then saving gives the same JSON back (keys in canonical order).

Choices:

* A footprint keeps the orientation and first vertex it was given (lossless); planners that need
  counter-clockwise rings call :meth:`Prism.ccw`.
* A circle's footprint, used by the planners, is the circumscribed 32-gon: it contains the circle, so a
  path around the polygon never enters the circle.
* Obstacles that straddle the bounds are clipped (footprint intersected with the bounds rectangle, heights
  clamped) with a :class:`WorldWarning`; one wholly outside is a :class:`WorldError`.
* Inflation (thesis 5.1, configuration space) buffers footprints with mitred joins, which keeps the vertex
  count (corners stay corners for the layered graph) and contains the exact Minkowski sum with the disc;
  heights grow by the same margin, except a prism on the floor stays on the floor (closed at the bottom).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import Polygon

from planner.errors import WorldError
from planner.geo import Origin, enu_to_geodetic, geodetic_to_enu
from planner.json_input import load_json, read_json
from planner.prism import (
    CIRCLE_SIDES,
    FORMAT_VERSION,
    Bounds,
    Prism,
    circle_polygon,
    pack_prisms,
    unpack_prisms,
    warn_clipped,
)
from planner.world_io import parse_world

__all__ = ["Prism", "Bounds", "World", "Origin", "FORMAT_VERSION", "CIRCLE_SIDES", "circle_polygon", "warn_clipped"]

@dataclass(frozen=True)
class World:
    """Buildings and no-fly zones in a bounded local ENU frame tied to a geodetic origin."""

    origin: Origin
    bounds: Bounds
    obstacles: tuple[Prism, ...] = ()
    no_fly: tuple[Prism, ...] = ()
    source: str | None = field(default=None, compare=False)

    # ---- construction and I/O -------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | Path) -> World:
        """Read a world JSON file; a malformed world raises :class:`WorldError` naming the file."""
        return cls.from_dict(read_json(path, WorldError), source=str(path))

    @classmethod
    def loads(cls, text: str, source: str = "<string>") -> World:
        return cls.from_dict(load_json(text, source, WorldError), source=source)

    @classmethod
    def from_dict(cls, data: Any, source: str = "<data>") -> World:
        parts = parse_world(data, source)
        return cls(parts.origin, parts.bounds, parts.obstacles, parts.no_fly, source=source)

    def to_dict(self) -> dict[str, Any]:
        return {
            "version": FORMAT_VERSION,
            "origin": self.origin.to_dict(),
            "bounds": list(self.bounds.as_tuple()),
            "obstacles": [p.to_dict() for p in self.obstacles],
            "no_fly": [p.to_dict() for p in self.no_fly],
        }

    def dumps(self, indent: int | None = None) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.dumps(indent=1) + "\n", encoding="utf-8")

    # ---- pickling (a worker's copy) -------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """The prisms packed into a few arrays (:func:`planner.prism.pack_prisms`: 50,000 prisms one by
        one took 0.50 s to dump and 0.57 s to load, packed 0.10 s and 0.13 s). Two World objects that
        share a tuple of prisms (the dispatcher's world grown by a no-fly zone) come back from one
        pickle with equal, not identical, prisms; :mod:`planner.roadmap.cache` then builds the grown
        world's roadmap instead of deriving it, which gives the same answers."""
        return {"origin": self.origin, "bounds": self.bounds, "obstacles": pack_prisms(self.obstacles),
                "no_fly": pack_prisms(self.no_fly), "source": self.source}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k in ("origin", "bounds", "source"):
            object.__setattr__(self, k, state[k])
        object.__setattr__(self, "obstacles", unpack_prisms(state["obstacles"]))
        object.__setattr__(self, "no_fly", unpack_prisms(state["no_fly"]))

    # ---- geometry ---------------------------------------------------------------------------------
    @property
    def prisms(self) -> tuple[Prism, ...]:
        """Everything a path must avoid: buildings, then no-fly zones."""
        return self.obstacles + self.no_fly

    def inflated(self, margin_m: float) -> World:
        """A new world whose prisms are grown by ``margin_m`` (drone radius + clearance), metres.

        The caller's world is untouched; a margin above the diagonal of the bounds is a :class:`WorldError`.
        Footprints are buffered with mitred joins (containing the
        Minkowski sum with a disc of that radius), boxes stay boxes, tops rise by the margin and bottoms
        sink by it, except that a prism on the floor of the bounds stays closed at the floor.
        """
        if margin_m < 0 or not math.isfinite(margin_m):
            raise WorldError(f"inflation margin must be a finite number >= 0, got {margin_m}")
        b = self.bounds
        diagonal = math.dist((b.xmin, b.ymin, b.zmin), (b.xmax, b.ymax, b.zmax))
        if margin_m > diagonal:
            # a margin wider than the world buries every point next to any obstacle, and margins near
            # 1e308 overflow the polygon buffering (GEOS meets inf); refuse rather than compute nonsense
            raise WorldError(f"inflation margin {margin_m:g} m (drone radius + clearance) exceeds the diagonal "
                             f"of the world's bounds ({diagonal:.0f} m)")
        if margin_m == 0:
            return self
        return replace(self, obstacles=tuple(_inflate(p, margin_m, self.bounds) for p in self.obstacles),
                       no_fly=tuple(_inflate(p, margin_m, self.bounds) for p in self.no_fly))

    def to_geodetic(self, points: npt.ArrayLike) -> np.ndarray:
        """(n, 3) ENU metres -> (n, 3) [lat deg, lon deg, alt m AMSL]."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        lat, lon, alt = enu_to_geodetic(p[:, 0], p[:, 1], p[:, 2], self.origin)
        return np.column_stack([lat, lon, alt])

    def from_geodetic(self, points: npt.ArrayLike) -> np.ndarray:
        """(n, 3) [lat deg, lon deg, alt m AMSL] -> (n, 3) ENU metres."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        x, y, z = geodetic_to_enu(p[:, 0], p[:, 1], p[:, 2], self.origin)
        return np.column_stack([x, y, z])

    def summary(self) -> dict[str, Any]:
        """Figures for ``skyrelay world info``: counts, footprint area (m^2), tallest obstacle (m)."""
        tallest = max(self.obstacles, key=lambda p: p.zmax, default=None)
        union = shapely.union_all([p.shape for p in self.obstacles]) if self.obstacles else None
        b = self.bounds
        floor = (b.xmax - b.xmin) * (b.ymax - b.ymin)
        area = float(union.area) if union is not None else 0.0
        return {
            "source": self.source,
            "origin": self.origin.to_dict(),
            "bounds": list(b.as_tuple()),
            "obstacles": len(self.obstacles),
            "boxes": sum(p.is_box for p in self.obstacles),
            "polygons": sum(not p.is_box for p in self.obstacles),
            "no_fly": len(self.no_fly),
            "no_fly_windowed": sum(bool(p.windows) for p in self.no_fly),
            "footprint_area_m2": area,
            "floor_covered_pct": 100.0 * area / floor if floor > 0 else 0.0,
            "tallest": None if tallest is None else {"id": tallest.id, "zmax": tallest.zmax},
        }


def _inflate(p: Prism, margin: float, bounds: Bounds) -> Prism:
    zmin = p.zmin if p.zmin <= bounds.zmin else p.zmin - margin
    zmax = p.zmax + margin
    if p.kind == "box":
        x0, y0, _, x1, y1, _ = p.bbox
        return Prism.box(x0 - margin, y0 - margin, zmin, x1 + margin, y1 + margin, zmax, p.id)
    if p.kind == "circle" and p.circle is not None:
        cx, cy, r = p.circle
        return Prism.circular(cx, cy, r + margin, zmin, zmax, p.id)
    grown = Polygon(p.footprint).buffer(margin, join_style="mitre", mitre_limit=5.0)
    if grown.geom_type != "Polygon":
        grown = grown.convex_hull
    ring = np.asarray(grown.exterior.coords)[:-1]
    return Prism(ring, zmin, zmax, p.id, "polygon", None, dict(p.tags))
