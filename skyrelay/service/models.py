"""The request bodies of the HTTP API (pydantic models: FastAPI validates them and writes the schema).

Positions: ``{"lat", "lon"}`` in degrees (WGS84) or ``{"x", "y"}`` in ENU metres of the world's frame;
altitudes in metres above the world's origin; times in seconds on the vehicles' clock.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["Destination", "OrderIn", "NoFlyIn", "GeoPolygon"]


class Destination(BaseModel):
    """Where the parcel goes: ``lat`` and ``lon`` (degrees), or ``x`` and ``y`` (ENU metres); not both."""

    model_config = ConfigDict(extra="forbid")
    lat: float | None = Field(None, ge=-90.0, le=90.0)
    lon: float | None = Field(None, ge=-180.0, le=180.0)
    x: float | None = None
    y: float | None = None

    @model_validator(mode="after")
    def _one_form(self) -> Destination:
        geo, enu = (self.lat is not None, self.lon is not None), (self.x is not None, self.y is not None)
        if any(geo) and any(enu):
            raise ValueError("give lat/lon or x/y, not both")
        if any(geo) and not all(geo) or any(enu) and not all(enu) or not any(geo + enu):
            raise ValueError("needs lat and lon (degrees) or x and y (ENU metres)")
        return self


class OrderIn(BaseModel):
    """A parcel order. ``pickup``: the index of the depot the parcel waits at (0, the depot, by default:
    the scheduler's model starts every parcel at a depot); ``priority``: 0 normal, higher is more urgent;
    ``deadline_s``: wanted delivery time, seconds on the vehicles' clock (the answer says if the ETA
    misses it; it does not change the schedule)."""

    model_config = ConfigDict(extra="forbid")
    destination: Destination
    pickup: int = Field(0, ge=0)
    priority: int = Field(0, ge=0, le=9)
    deadline_s: float | None = Field(None, gt=0.0)


class GeoPolygon(BaseModel):
    """A GeoJSON Polygon geometry: ``coordinates`` is a list of rings of [lon, lat] (only the outer ring
    is used)."""

    type: Literal["Polygon"]
    coordinates: list[list[list[float]]] = Field(min_length=1)


class NoFlyIn(BaseModel):
    """A no-fly zone: a GeoJSON ``polygon`` (lon/lat) or a ``footprint`` of ENU [x, y] metres, between
    ``floor_m`` and ``ceiling_m`` (metres above the world's origin); in force from ``start_s`` (default
    now) until ``end_s`` (default for good), seconds on the vehicles' clock."""

    model_config = ConfigDict(extra="forbid")
    polygon: GeoPolygon | None = None
    footprint: list[list[float]] | None = None
    floor_m: float = Field(0.0, ge=0.0)
    ceiling_m: float = Field(1000.0, gt=0.0)
    id: str | None = Field(None, max_length=64)
    start_s: float | None = Field(None, ge=0.0)
    end_s: float | None = Field(None, gt=0.0)

    @model_validator(mode="after")
    def _one_shape(self) -> NoFlyIn:
        if (self.polygon is None) == (self.footprint is None):
            raise ValueError("give a GeoJSON polygon or an ENU footprint, one of them")
        ring = self.footprint if self.footprint is not None else self.polygon.coordinates[0]
        if len(ring) < 3 or any(len(p) < 2 for p in ring):
            raise ValueError("the outline needs at least 3 points of 2 coordinates")
        if self.ceiling_m <= self.floor_m:
            raise ValueError("ceiling_m must be above floor_m")
        if self.start_s is not None and self.end_s is not None and self.end_s <= self.start_s:
            raise ValueError("end_s must be after start_s")
        return self
