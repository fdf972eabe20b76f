"""Every coordinate conversion of skyrelay, in one place.

Frames and units:

* local **ENU** in metres: x east, y north, z up, ``z = 0`` at the world's origin altitude;
* **WGS84** geodetic: latitude and longitude in degrees, altitude in metres above mean sea level
  (the origin's ``alt`` is taken as AMSL and pymap3d's ellipsoidal height is used as-is relative to it,
  which is exact for differences, the only thing missions use);
* **degE7**: ``int32`` degrees times 1e7 as in ``MISSION_ITEM_INT``, always with ``round`` (``int``
  truncation moves a point by up to 1.1 cm and biases every coordinate towards zero).

File formats disagree on order: QGroundControl ``.plan`` writes ``[lat, lon, alt]``, GeoJSON writes
``[lon, lat, alt]``. The helpers at the bottom are the only places that know this.

Examples
--------
>>> from planner.geo import Origin, enu_to_geodetic, geodetic_to_enu
>>> o = Origin(47.397742, 8.545594, 488.0)
>>> lat, lon, alt = enu_to_geodetic(100.0, 200.0, 10.0, o)
>>> [round(float(v), 6) for v in geodetic_to_enu(lat, lon, alt, o)]
[100.0, 200.0, 10.0]
>>> to_e7(47.3977421)
473977421
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, SupportsFloat, SupportsInt, cast

import numpy as np
import numpy.typing as npt
import pymap3d
import pymap3d.vincenty

#: A scalar or a numpy array of them: the ENU and geodetic conversions take either, element-wise, and
#: answer in kind (scalars for scalars, arrays for arrays: typed ``Any``, as pymap3d answers).
Coordinate = float | npt.NDArray[np.floating[Any]]

__all__ = [
    "Coordinate",
    "Origin",
    "enu_to_geodetic",
    "geodetic_to_enu",
    "geodesic_distance_m",
    "to_e7",
    "from_e7",
    "plan_coordinate",
    "from_plan_coordinate",
    "geojson_coordinate",
    "from_geojson_coordinate",
]


@dataclass(frozen=True)
class Origin:
    """The geodetic point at local ENU (0, 0, 0): degrees and metres AMSL."""

    lat: float
    lon: float
    alt: float = 0.0

    def to_dict(self) -> dict[str, float]:
        return {"lat": self.lat, "lon": self.lon, "alt": self.alt}


def enu_to_geodetic(x: Coordinate, y: Coordinate, z: Coordinate,
                    origin: Origin) -> tuple[Any, Any, Any]:
    """Local ENU metres -> (lat deg, lon deg, alt m AMSL). Scalars or numpy arrays."""
    return pymap3d.enu2geodetic(x, y, z, origin.lat, origin.lon, origin.alt)


def geodetic_to_enu(lat: Coordinate, lon: Coordinate, alt: Coordinate,
                    origin: Origin) -> tuple[Any, Any, Any]:
    """(lat deg, lon deg, alt m AMSL) -> local ENU metres (x east, y north, z up)."""
    return pymap3d.geodetic2enu(lat, lon, alt, origin.lat, origin.lon, origin.alt)


def geodesic_distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """The distance between two points on the WGS84 ellipsoid, metres (Vincenty's inverse formula,
    :func:`pymap3d.vincenty.vdist`); degrees in."""
    distance_m, _azimuth = pymap3d.vincenty.vdist(lat1, lon1, lat2, lon2)
    return float(distance_m)


def to_e7(deg: npt.ArrayLike) -> int | npt.NDArray[np.int64]:
    """Degrees -> degE7 integer(s), rounded to nearest (never truncated)."""
    if np.ndim(deg) == 0:
        return int(round(float(cast(SupportsFloat, deg)) * 1e7))  # a 0-d value: a scalar
    return np.rint(np.asarray(deg, dtype=float) * 1e7).astype(np.int64)


def from_e7(value: npt.ArrayLike) -> float | npt.NDArray[np.float64]:
    """degE7 integer(s) -> degrees."""
    if np.ndim(value) == 0:
        return int(cast(SupportsInt, value)) / 1e7  # a 0-d value: a scalar
    return np.asarray(value, dtype=np.int64) / 1e7


def plan_coordinate(lat: float, lon: float, alt: float | None = None) -> list[float]:
    """A point as QGroundControl ``.plan`` writes it: ``[lat, lon]`` or ``[lat, lon, alt]``."""
    return [lat, lon] if alt is None else [lat, lon, alt]


def from_plan_coordinate(c: Sequence[Any]) -> tuple[float, float, float | None]:
    """``.plan`` ``[lat, lon(, alt)]`` -> (lat, lon, alt or None)."""
    return float(c[0]), float(c[1]), (float(c[2]) if len(c) > 2 and c[2] is not None else None)


def geojson_coordinate(lat: float, lon: float, alt: float | None = None) -> list[float]:
    """A point as GeoJSON writes it: ``[lon, lat]`` or ``[lon, lat, alt]``."""
    return [lon, lat] if alt is None else [lon, lat, alt]


def from_geojson_coordinate(c: Sequence[Any]) -> tuple[float, float, float | None]:
    """GeoJSON ``[lon, lat(, alt)]`` -> (lat, lon, alt or None)."""
    return float(c[1]), float(c[0]), (float(c[2]) if len(c) > 2 and c[2] is not None else None)
