"""The request bodies of the HTTP API (pydantic models: FastAPI validates them and writes the schema).

Positions: ``{"lat", "lon"}`` in degrees (WGS84) or ``{"x", "y"}`` in ENU metres of the world's frame;
altitudes in metres above the world's origin; times in seconds on the vehicles' clock.

The API refuses what the input files' readers refuse, in the same words, because it calls the same
checks: ENU coordinates and heights through :func:`planner.world_io.coordinate` (finite, within
1e7 m), outlines through :func:`planner.world_io.parse_outline` (at least 3 points, simple, the first not
repeated). Every other number must be finite (``allow_inf_nan=False``): Python's and JavaScript's JSON
writers emit ``NaN`` and ``Infinity``, and a NaN vertex once reached GEOS and the dispatcher's loop.
A GeoJSON ring is closed (RFC 7946 3.1.6): its closing position is dropped before the outline check;
an unclosed ring is taken as it is.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from planner import WorldError
from planner.json_input import finite_number
from planner.world_io import MAX_COORDINATE_M, coordinate, parse_outline

__all__ = ["Destination", "OrderIn", "NoFlyIn", "GeoPolygon"]

#: what every request body refuses: unknown fields, non-finite numbers
_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)


def _checked(check, *args):
    """``check(*args)`` with its :class:`~planner.WorldError` as the ``ValueError`` pydantic reports
    (422 naming the field, with the reader's words)."""
    try:
        return check(*args)
    except WorldError as exc:
        raise ValueError(str(exc)) from None


class Destination(BaseModel):
    """Where the parcel goes: ``lat`` and ``lon`` (degrees), or ``x`` and ``y`` (ENU metres); not both."""

    # the schema says "one form or the other, the other absent or null" as the validator below does (a
    # client's generator, and Schemathesis, then build destinations the API can take)
    model_config = ConfigDict(**_STRICT, json_schema_extra={"oneOf": [
        {"required": ["lat", "lon"], "properties": {"lat": {"type": "number"}, "lon": {"type": "number"},
                                                    "x": {"type": "null"}, "y": {"type": "null"}}},
        {"required": ["x", "y"], "properties": {"x": {"type": "number"}, "y": {"type": "number"},
                                                "lat": {"type": "null"}, "lon": {"type": "null"}}}]})
    lat: float | None = Field(None, ge=-90.0, le=90.0)
    lon: float | None = Field(None, ge=-180.0, le=180.0)
    x: float | None = None
    y: float | None = None

    @field_validator("x", "y", mode="before")
    @classmethod
    def _enu(cls, value, info):
        return None if value is None else _checked(coordinate, value, info.field_name)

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
    misses it; it does not change the schedule); ``snap``: a destination inside a building or a no-fly
    zone is delivered to the nearest free drop point instead of refused (422 naming both)."""

    model_config = _STRICT
    destination: Destination
    pickup: int = Field(0, ge=0)
    priority: int = Field(0, ge=0, le=9)
    deadline_s: float | None = Field(None, gt=0.0)
    snap: bool = False


class GeoPolygon(BaseModel):
    """A GeoJSON Polygon geometry: ``coordinates`` is a list of rings of [lon, lat] (only the outer ring
    is used)."""

    model_config = ConfigDict(allow_inf_nan=False)
    type: Literal["Polygon"]
    coordinates: list[list[list[float]]] = Field(min_length=1)

    @field_validator("coordinates", mode="before")
    @classmethod
    def _positions(cls, rings):
        """Each position [lon, lat] or [lon, lat, alt]: finite numbers, lon in [-180, 180], lat in
        [-90, 90] (degrees)."""
        if not isinstance(rings, list):
            return rings  # pydantic names the type
        for r, ring in enumerate(rings):
            for i, p in enumerate(ring if isinstance(ring, list) else []):
                where = f"coordinates[{r}][{i}]"
                if not isinstance(p, list) or len(p) not in (2, 3):
                    raise ValueError(f"{where} must be [lon, lat] or [lon, lat, alt]")
                lon, lat = (_checked(finite_number, v, f"{where}[{k}]", WorldError) for k, v in enumerate(p[:2]))
                if not -180.0 <= lon <= 180.0 or not -90.0 <= lat <= 90.0:
                    raise ValueError(f"{where} = [{lon:g}, {lat:g}] is not a [lon, lat] in degrees")
        return rings

    def outer_ring(self) -> list[list[float]]:
        """The outer ring's [lon, lat] positions, without the closing one (a GeoJSON ring repeats its first
        position at the end)."""
        ring = [p[:2] for p in self.coordinates[0]]
        return ring[:-1] if len(ring) > 1 and ring[0] == ring[-1] else ring


class NoFlyIn(BaseModel):
    """A no-fly zone: a GeoJSON ``polygon`` (lon/lat) or a ``footprint`` of ENU [x, y] metres, between
    ``floor_m`` and ``ceiling_m`` (metres above the world's origin); in force from ``start_s`` (default
    now) until ``end_s`` (default for good), seconds on the vehicles' clock."""

    # one shape or the other, in the schema as in the validator below
    model_config = ConfigDict(**_STRICT, json_schema_extra={"oneOf": [
        {"required": ["polygon"], "properties": {"polygon": {"type": "object"}, "footprint": {"type": "null"}}},
        {"required": ["footprint"], "properties": {"footprint": {"type": "array"}, "polygon": {"type": "null"}}}]})
    polygon: GeoPolygon | None = None
    footprint: list[list[float]] | None = None
    floor_m: float = Field(0.0, ge=0.0, le=MAX_COORDINATE_M)
    ceiling_m: float = Field(1000.0, gt=0.0, le=MAX_COORDINATE_M)
    id: str | None = Field(None, max_length=64)
    start_s: float | None = Field(None, ge=0.0)
    end_s: float | None = Field(None, gt=0.0)

    @field_validator("footprint", mode="before")
    @classmethod
    def _outline(cls, value):
        return None if value is None else _checked(parse_outline, value, "footprint").tolist()

    @field_validator("floor_m", "ceiling_m", mode="before")
    @classmethod
    def _height(cls, value, info):
        return _checked(coordinate, value, info.field_name)

    @model_validator(mode="after")
    def _one_shape(self) -> NoFlyIn:
        if (self.polygon is None) == (self.footprint is None):
            raise ValueError("give a GeoJSON polygon or an ENU footprint, one of them")
        if self.polygon is not None and len(self.polygon.outer_ring()) < 3:
            raise ValueError("polygon: the outer ring needs at least 3 distinct positions")
        if self.ceiling_m <= self.floor_m:
            raise ValueError("ceiling_m must be above floor_m")
        if self.start_s is not None and self.end_s is not None and self.end_s <= self.start_s:
            raise ValueError("end_s must be after start_s")
        return self
