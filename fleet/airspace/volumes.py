"""Volume4D and the corridor of a flight timeline: the space-time extents an operational intent reserves.

Frames and units: local ENU metres of the world (x east, y north, z up); times in seconds on the
dispatcher's clock (``t_s``, the simulator's/vehicles' time), never wall time.

A volume is one piece of the flown polyline: its 2D footprint is the piece buffered by **half** the
horizontal minimum, its altitude band the piece's z range **+- half** the vertical minimum, its time window
the nominal time over the piece widened by the time uncertainty at either end. Half, so that two volumes
intersect (the F3548 test: any extent of one meets any extent of the other in space and time) exactly when
the two centre lines come closer than the minima at overlapping times: each intent carries its own half of
the separation. The footprint is a stadium (a segment buffered by a radius); the conflict test is exact for
it (2D segment-segment distance), the published outline polygon is that stadium as a polygon whose vertices
lie on the stadium's boundary.

The time uncertainty grows along the leg: ``u(t) = uncertainty_s0 + uncertainty_growth * t`` at flight time
``t`` after take-off (a vehicle that is 2 % slow is 2 s late after 100 s). Long straight pieces are cut into
pieces of at most ``piece_s`` seconds, so that a crossing reserves the short stretch near the crossing for a
short while, not a kilometre for a minute.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import shapely

__all__ = [
    "FlightTimelineLike",
    "SeparationMinima",
    "TimeUncertainty",
    "Volume4D",
    "VolumeTable",
    "outlines_enu",
    "corridor",
    "knots",
    "DEFAULT_PIECE_S",
    "DEFAULT_MINIMA",
]

DEFAULT_PIECE_S = 5.0


@runtime_checkable
class FlightTimelineLike(Protocol):
    """The shape of ``fleet.timing.FlightTimeline`` this package needs: the flown polyline and its times.

    ``points``: (n, 3) ENU metres; ``times_s``: (n,) seconds from the start of the flight at which each
    point is reached, non-decreasing. If the object also has ``holds`` ((point index, hover seconds)
    pairs, as ``FlightTimeline`` does), the vehicle hovers that long at the point after reaching it, and
    the next point's time includes the hover (see :func:`knots`).
    """

    points: np.ndarray
    times_s: np.ndarray


@dataclass(frozen=True)
class SeparationMinima:
    """Two airborne vehicles are separated when at least ``horizontal_m`` apart horizontally **or**
    ``vertical_m`` apart vertically (metres). Exactly at the minimum counts as separated."""

    horizontal_m: float = 10.0
    vertical_m: float = 5.0

    def __post_init__(self) -> None:
        if not (self.horizontal_m > 0 and self.vertical_m > 0):
            raise ValueError(f"separation minima must be positive, got {self.horizontal_m}, {self.vertical_m}")


DEFAULT_MINIMA = SeparationMinima()


@dataclass(frozen=True)
class TimeUncertainty:
    """How early or late the vehicle may be at flight time ``t``: ``s0 + growth * t`` seconds."""

    s0: float = 2.0
    growth: float = 0.05

    def at(self, t_s):
        return self.s0 + self.growth * np.asarray(t_s, dtype=float)


@dataclass(frozen=True)
class Volume4D:
    """One reserved extent: the segment ``a``-``b`` (ENU m) buffered by ``half_width_m`` horizontally,
    altitudes ``alt_lower_m``..``alt_upper_m`` (ENU z, m), times ``time_start_s``..``time_end_s`` (dispatcher
    clock). ``nominal_end_s`` is when the vehicle leaves the piece on schedule (without uncertainty)."""

    a: tuple[float, float, float]
    b: tuple[float, float, float]
    half_width_m: float
    alt_lower_m: float
    alt_upper_m: float
    time_start_s: float
    time_end_s: float
    nominal_end_s: float

    def outline_enu(self, quad_segs: int = 4) -> np.ndarray:
        """The footprint as a polygon: (k, 2) ENU metres, counter-clockwise, not closed, k >= 3."""
        a, b = self.a[:2], self.b[:2]
        line = shapely.Point(a) if a == b else shapely.LineString([a, b])
        poly = shapely.orient_polygons(line.buffer(self.half_width_m, quad_segs=quad_segs))
        return np.asarray(poly.exterior.coords)[:-1]

    def shifted(self, dt_s: float) -> Volume4D:
        """The same volume ``dt_s`` seconds later."""
        return Volume4D(self.a, self.b, self.half_width_m, self.alt_lower_m, self.alt_upper_m,
                        self.time_start_s + dt_s, self.time_end_s + dt_s, self.nominal_end_s + dt_s)


def outlines_enu(volumes: Sequence[Volume4D], quad_segs: int = 4) -> list[np.ndarray]:
    """:meth:`Volume4D.outline_enu` of each volume (the same vertices, ENU metres), buffered in one
    vectorised shapely call: a corridor's volumes share a call instead of one each."""
    if not volumes:
        return []
    ends = np.array([[v.a[0], v.a[1], v.b[0], v.b[1]] for v in volumes], dtype=float)
    still = (ends[:, 0] == ends[:, 2]) & (ends[:, 1] == ends[:, 3])
    shapes = np.empty(len(volumes), dtype=object)
    shapes[still] = shapely.points(ends[still, :2])
    shapes[~still] = shapely.linestrings(ends[~still].reshape(-1, 2, 2))
    widths = np.array([v.half_width_m for v in volumes], dtype=float)
    rings = shapely.get_exterior_ring(shapely.orient_polygons(shapely.buffer(shapes, widths, quad_segs=quad_segs)))
    coords, owner = shapely.get_coordinates(rings, return_index=True)
    starts = np.searchsorted(owner, np.arange(len(volumes) + 1))
    return [coords[starts[k]:starts[k + 1] - 1] for k in range(len(volumes))]  # not closed


@dataclass(frozen=True)
class VolumeTable:
    """Volumes as columns, for vectorised tests: ``seg`` (m, 4) x0 y0 x1 y1, ``z`` (m, 2) lower upper,
    ``t`` (m, 2) start end; all volumes share one half width (one airspace, one set of minima)."""

    seg: np.ndarray
    z: np.ndarray
    t: np.ndarray

    def __len__(self) -> int:
        return len(self.seg)

    @classmethod
    def of(cls, volumes: Sequence[Volume4D]) -> VolumeTable:
        if not volumes:
            return cls(np.zeros((0, 4)), np.zeros((0, 2)), np.zeros((0, 2)))
        seg = np.array([(v.a[0], v.a[1], v.b[0], v.b[1]) for v in volumes], dtype=float)
        z = np.array([(v.alt_lower_m, v.alt_upper_m) for v in volumes], dtype=float)
        t = np.array([(v.time_start_s, v.time_end_s) for v in volumes], dtype=float)
        return cls(seg, z, t)

    def shifted(self, dt_s: float) -> VolumeTable:
        return VolumeTable(self.seg, self.z, self.t + dt_s)


def knots(timeline: FlightTimelineLike) -> tuple[np.ndarray, np.ndarray]:
    """The timeline as (m, 3) points and (m,) times between which the vehicle moves at constant speed: a
    point with a hover appears twice, reached and left. Without ``holds`` these are ``points``/``times_s``."""
    p = np.asarray(timeline.points, dtype=float)
    t = np.asarray(timeline.times_s, dtype=float)
    holds = {int(i): float(s) for i, s in getattr(timeline, "holds", ()) if s > 0}
    if not holds:
        return p, t
    index, times = [], []
    for i in range(len(p)):
        index.append(i)
        times.append(t[i])
        if i in holds:
            index.append(i)
            times.append(t[i] + holds[i])
    return p[index], np.asarray(times)


def corridor(timeline: FlightTimelineLike, start_s: float, minima: SeparationMinima | None = None,
             uncertainty: TimeUncertainty | None = None, *, piece_s: float = DEFAULT_PIECE_S
             ) -> list[Volume4D]:
    """The volumes a flight reserves when it takes off at ``start_s``: one per piece of the timeline.

    Each polyline segment is cut into ``ceil(duration / piece_s)`` equal pieces (a hover, two equal points,
    is one piece: a disc for the hover's time). Raises ``ValueError`` for a timeline that is not (n, 3)
    points with (n,) non-decreasing times, n >= 2.
    """
    p, tt = knots(timeline)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2 or tt.shape != (len(p),):
        raise ValueError(f"timeline needs (n, 3) points and (n,) times with n >= 2, got {p.shape}, {tt.shape}")
    if np.any(np.diff(tt) < 0):
        raise ValueError("timeline times_s must be non-decreasing")
    minima = minima or DEFAULT_MINIMA
    uncertainty = uncertainty or TimeUncertainty()
    half_w, half_v = minima.horizontal_m / 2.0, minima.vertical_m / 2.0
    volumes: list[Volume4D] = []
    for i in range(len(p) - 1):
        n = max(1, int(np.ceil((tt[i + 1] - tt[i]) / piece_s - 1e-9)))
        f = np.linspace(0.0, 1.0, n + 1)
        pts = p[i] + f[:, None] * (p[i + 1] - p[i])
        ts = tt[i] + f * (tt[i + 1] - tt[i])
        u = uncertainty.at(ts)
        for k in range(n):
            za, zb = pts[k, 2], pts[k + 1, 2]
            volumes.append(Volume4D(
                a=tuple(map(float, pts[k])), b=tuple(map(float, pts[k + 1])), half_width_m=half_w,
                alt_lower_m=float(min(za, zb) - half_v), alt_upper_m=float(max(za, zb) + half_v),
                time_start_s=float(start_s + ts[k] - u[k]), time_end_s=float(start_s + ts[k + 1] + u[k + 1]),
                nominal_end_s=float(start_s + ts[k + 1])))
    return volumes
