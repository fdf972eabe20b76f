"""Network Remote ID for the fleet's own flights: the ASTM F3411-22a Service Provider's display endpoints.

A Display Provider polls ``GET {base}/uss/flights?view=lat1,lng1,lat2,lng2[&recent_positions_duration=S]``
for the flights in a rectangle and ``GET {base}/uss/flights/{id}/details`` for one flight's details; the
answers are F3411's ``GetFlightsResponse``, ``GetFlightDetailsResponse`` and, for a refusal,
``ErrorResponse`` (``{"message"}``), in the shapes of the API InterUSS uses (``uastech/standards``,
``remoteid/canonical.yaml`` at tag ``astm_rid_api_2.1``, vendored in ``schemas/astm-f3411-22a/``; the
service mounts them at ``base = /rid/v2``, as the InterUSS DSS's v2 base URLs are).

This module is pure: :func:`search_flights` and :func:`flight_details` turn a :class:`Snapshot` (what
:meth:`skyrelay.service.operations.Operations.remote_id_snapshot` reads) into those answers;
:func:`parse_view` and :func:`parse_recent_positions_duration` read the query. No I/O, no clock.

What a flight is and what it shows (choices where F3411 leaves them to the provider):

* **Flights**: the vehicles flying a leg of the operation now (an ``active`` operation in the run's
  store) whose position is known. The id is ``vehicle.order.leg`` (:func:`flight_id`), the characters
  F3411 forbids in an id replaced by ``_``. A flight that has ended is no longer answered (404).
* **Which flights a view returns**: those whose current position, or any position of the last
  ``NetMaxNearRealTimeDataPeriod`` (60 s), lies in the view ("all flights that have any recent positions
  inside the requested view ... must be returned").
* **Positions**: the snapshot's ENU metres (the frame the dispatcher and the live page use) turned into
  WGS84 with the world's origin through :func:`planner.geo.enu_to_geodetic`, the conversion
  ``intents.geojson`` uses, so a flight's ``alt`` and its intent's ``W84`` volumes share one datum (the
  origin's altitude taken as the WGS84 height, see :mod:`fleet.airspace.geojson`). ``height`` is ENU z
  above ``GroundLevel`` (the world's ground is z = 0). Speed and track come from GLOBAL_POSITION_INT's
  velocity; below 0.5 m/s horizontally the track is F3411's "unknown", 361. Accuracies are unknown
  (``HAUnknown``, ``VAUnknown``, ``SAUnknown``): the dispatcher does not read the GPS's.
* **Times**: the vehicles' clock plus the run's epoch (the Unix time at which it read 0), as in
  ``intents.geojson``; against a simulator at a speed-up other than 1 this runs ahead of the wall.
  ``timestamp_accuracy`` is 0.1 s, F3411's timestamp resolution.
* **Recent positions**: the vehicle's track samples of the last ``recent_positions_duration`` seconds,
  at least 1 s apart (F3411's minimum refresh rate is 1 Hz), those in the view and, at an entry or exit,
  the sample just outside it (F3411 allows positions outside the view "transitionally").
* **Status**: ``Emergency`` when the vehicle reports MAV_STATE_CRITICAL or EMERGENCY (HEARTBEAT), else
  ``Airborne`` in the air and ``Ground`` on it (EXTENDED_SYS_STATE's landed state; a vehicle that does not
  send it shows ``Ground``). ``aircraft_type`` is ``Helicopter`` (which F3411 says includes multirotors).
* **Details**: ``uas_id.utm_id`` is a UUIDv4 of the run and the flight (:func:`fleet.airspace.entity_uuid`);
  ``uas_id.serial_number`` the serial the vehicle's own Remote ID broadcasts (its last
  OPEN_DRONE_ID_BASIC_ID, where one was heard), ``operator_id`` the one the operation broadcasts
  (OPEN_DRONE_ID_OPERATOR_ID, :class:`fleet.dispatch.DispatchOptions` ``operator_id``); no CAA
  registration is known to the dispatcher.
* **View limits**: a view whose diagonal exceeds ``NetMaxDisplayAreaDiagonal`` (7 km) is refused with
  413, a view that does not parse (four finite numbers, latitudes in [-90, 90], longitudes in
  [-180, 180]) or a ``recent_positions_duration`` outside [0, 60] with 400. The box is the smallest one
  bounded by the corners, from the lesser to the greater longitude (a view across the antimeridian is not
  supported). ``no_isas_present`` is true when the view misses the world's bounds, the one area this
  provider serves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fleet.airspace import entity_uuid, rfc3339
from planner.geo import Origin, enu_to_geodetic, geodesic_distance_m

__all__ = ["Snapshot", "FlightState", "View", "RemoteIdRefusal", "parse_view", "parse_recent_positions_duration",
           "search_flights", "flight_details", "flight_id", "NET_MAX_DISPLAY_AREA_DIAGONAL_M",
           "NET_MAX_NEAR_REAL_TIME_DATA_PERIOD_S"]

#: F3411-22a NetMaxDisplayAreaDiagonal (7 km): a larger view is refused with 413
NET_MAX_DISPLAY_AREA_DIAGONAL_M = 7000.0
#: F3411-22a NetMaxNearRealTimeDataPeriod (60 s): how far back "recent" reaches, and the largest
#: ``recent_positions_duration``
NET_MAX_NEAR_REAL_TIME_DATA_PERIOD_S = 60.0
#: F3411 Table 1's "invalid, no value or unknown" track, and its limits on speed and vertical speed
UNKNOWN_TRACK_DEG = 361.0
MAX_SPEED_MPS = 254.25
MAX_VERTICAL_SPEED_MPS = 62.0
#: below this horizontal speed the vehicle is taken as not moving: its track is unknown
STILL_MPS = 0.5
#: the least time between two recent positions (F3411's NetMinUasLocRefreshFrequency, 1 Hz)
RECENT_SPACING_S = 1.0
TIMESTAMP_ACCURACY_S = 0.1
_FORBIDDEN_IN_ID = frozenset("\0\t\r\n#%/:?@[\\]")


class RemoteIdRefusal(Exception):
    """A request F3411 answers with an ``ErrorResponse``: ``status`` (400, 401, 404, 413) and ``message``."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status, self.message = status, message

    def body(self) -> dict:
        """The F3411 ``ErrorResponse``."""
        return {"message": self.message}


@dataclass(frozen=True)
class FlightState:
    """One vehicle flying a leg, as the dispatcher knows it. Positions ENU metres of the world (x east,
    y north, z up from the ground); times on the vehicles' clock, seconds; velocities m/s (east, north,
    up). ``recent`` are track samples ``(t_s, x, y, z)``, oldest first."""

    vehicle: str
    order: str
    leg: int
    t_s: float
    position_m: tuple[float, float, float]
    velocity_mps: tuple[float, float, float]
    in_air: bool
    emergency: bool = False
    recent: tuple[tuple[float, float, float, float], ...] = ()
    #: the ANSI/CTA-2063 serial number of the vehicle's last OPEN_DRONE_ID_BASIC_ID (None: not heard)
    serial_number: str | None = None

    @property
    def flight_id(self) -> str:
        return flight_id(self.vehicle, self.order, self.leg)


@dataclass(frozen=True)
class Snapshot:
    """What the answers are made from: the flights, the vehicles' clock now (``now_s``), the Unix time at
    which it read 0 (``epoch_unix_s``), the world's origin, the run's id (the namespace of ``utm_id``),
    whether the vehicles are simulated, and the world's bounds ``(xmin, ymin, xmax, ymax)`` ENU metres
    (the area served; None: everywhere)."""

    now_s: float
    epoch_unix_s: float
    origin: Origin
    run_id: str
    flights: tuple[FlightState, ...] = ()
    simulated: bool = False
    area_m: tuple[float, float, float, float] | None = field(default=None)
    #: the operator id the operation broadcasts in OPEN_DRONE_ID_OPERATOR_ID (None: none)
    operator_id: str | None = None


@dataclass(frozen=True)
class View:
    """The rectangle asked for, degrees: from (``lat_lo``, ``lng_lo``) to (``lat_hi``, ``lng_hi``)."""

    lat_lo: float
    lng_lo: float
    lat_hi: float
    lng_hi: float

    @property
    def diagonal_m(self) -> float:
        """Corner to corner on the WGS84 ellipsoid, metres."""
        return geodesic_distance_m(self.lat_lo, self.lng_lo, self.lat_hi, self.lng_hi)

    def contains(self, lat, lng):
        """Whether each point (degrees; scalars or arrays) is in the rectangle, its edges included."""
        lat, lng = np.asarray(lat), np.asarray(lng)
        return (lat >= self.lat_lo) & (lat <= self.lat_hi) & (lng >= self.lng_lo) & (lng <= self.lng_hi)


def flight_id(vehicle: str, order: str, leg: int) -> str:
    """``vehicle.order.leg``, each character F3411 forbids in a flight id (``\\0 \\t \\r \\n # % / : ? @ [ \\ ]``)
    replaced by ``_``, at most 255 characters.

    >>> flight_id("d3", "o12", 1)
    'd3.o12.1'
    >>> flight_id("d3", "a/b?", 0)
    'd3.a_b_.0'
    """
    text = f"{vehicle}.{order}.{leg}"
    return "".join("_" if c in _FORBIDDEN_IN_ID else c for c in text)[:255]


def parse_view(text: str | None) -> View:
    """The ``view`` query parameter, ``lat1,lng1,lat2,lng2`` in degrees; raises :class:`RemoteIdRefusal`
    400 when it is missing or does not parse, 413 when its diagonal exceeds 7 km."""
    if text is None:
        raise RemoteIdRefusal(400, "view: missing (lat1,lng1,lat2,lng2 in degrees)")
    parts = text.split(",")
    if len(parts) != 4:
        raise RemoteIdRefusal(400, f"view: {len(parts)} values where lat1,lng1,lat2,lng2 (4) are wanted")
    try:
        lat1, lng1, lat2, lng2 = (float(p) for p in parts)
    except ValueError:
        raise RemoteIdRefusal(400, f"view: {text!r} is not four numbers lat1,lng1,lat2,lng2") from None
    for name, value, limit in (("lat1", lat1, 90.0), ("lng1", lng1, 180.0), ("lat2", lat2, 90.0),
                               ("lng2", lng2, 180.0)):
        if not math.isfinite(value) or abs(value) > limit:
            raise RemoteIdRefusal(400, f"view: {name} {value} is outside [-{limit:g}, {limit:g}] degrees")
    view = View(min(lat1, lat2), min(lng1, lng2), max(lat1, lat2), max(lng1, lng2))
    diagonal_m = view.diagonal_m
    if diagonal_m > NET_MAX_DISPLAY_AREA_DIAGONAL_M:
        raise RemoteIdRefusal(413, f"view: its diagonal of {diagonal_m / 1000:.2f} km exceeds "
                                   f"NetMaxDisplayAreaDiagonal ({NET_MAX_DISPLAY_AREA_DIAGONAL_M / 1000:g} km)")
    return view


def parse_recent_positions_duration(text: str | None) -> float:
    """The ``recent_positions_duration`` query parameter, seconds (0 when not given); raises
    :class:`RemoteIdRefusal` 400 for a value that is not a number in [0, 60]."""
    if text is None:
        return 0.0
    try:
        value = float(text)
    except ValueError:
        raise RemoteIdRefusal(400, f"recent_positions_duration: {text!r} is not a number of seconds") from None
    if not 0.0 <= value <= NET_MAX_NEAR_REAL_TIME_DATA_PERIOD_S:
        raise RemoteIdRefusal(400, f"recent_positions_duration: {value} is outside [0, "
                                   f"{NET_MAX_NEAR_REAL_TIME_DATA_PERIOD_S:g}] seconds")
    return value


# ---- the answers ---------------------------------------------------------------------------------------
def search_flights(snapshot: Snapshot, view: View, recent_positions_duration_s: float = 0.0) -> dict:
    """The F3411 ``GetFlightsResponse`` for ``view`` (see the module docstring for which flights and
    positions it holds)."""
    flights = []
    for f in snapshot.flights:
        geo = _Geodetic(f, snapshot.origin, snapshot.now_s)
        if not geo.seen_in(view):
            continue
        flight = {"id": f.flight_id, "aircraft_type": "Helicopter", "current_state": _state(f, geo, snapshot),
                  "simulated": snapshot.simulated}
        if recent_positions_duration_s > 0.0:
            flight["recent_positions"] = geo.recent_positions(view, snapshot, recent_positions_duration_s)
        flights.append(flight)
    answer = {"timestamp": rfc3339(snapshot.epoch_unix_s + snapshot.now_s), "flights": flights}
    if snapshot.area_m is not None and not _meets_area(view, snapshot):
        answer["no_isas_present"] = True
    return answer


def flight_details(snapshot: Snapshot, wanted: str) -> dict:
    """The F3411 ``GetFlightDetailsResponse`` of flight ``wanted``; :class:`RemoteIdRefusal` 404 if it is
    not flying now."""
    for f in snapshot.flights:
        if f.flight_id == wanted:
            uas_id = {"utm_id": entity_uuid(snapshot.run_id, f"rid:{f.flight_id}")}
            if f.serial_number:
                uas_id["serial_number"] = f.serial_number
            details = {"id": f.flight_id, "uas_id": uas_id,
                       "operation_description": f"skyrelay parcel delivery: order {f.order}, leg {f.leg}, "
                                                f"vehicle {f.vehicle}"}
            if snapshot.operator_id:
                details["operator_id"] = snapshot.operator_id
            return {"details": details}
    raise RemoteIdRefusal(404, f"no flight {wanted} is flying now")


class _Geodetic:
    """One flight's current and recent positions in WGS84 (one conversion for all of them)."""

    def __init__(self, f: FlightState, origin: Origin, now_s: float) -> None:
        since = now_s - NET_MAX_NEAR_REAL_TIME_DATA_PERIOD_S
        recent = [r for r in f.recent if r[0] >= since]
        enu = np.array([f.position_m] + [r[1:] for r in recent], dtype=float)
        lat, lng, alt = enu_to_geodetic(enu[:, 0], enu[:, 1], enu[:, 2], origin)
        self.lat, self.lng, self.alt = np.atleast_1d(lat), np.atleast_1d(lng), np.atleast_1d(alt)
        self.height = enu[:, 2]
        self.t_s = np.array([f.t_s] + [r[0] for r in recent])

    def seen_in(self, view: View) -> bool:
        """Whether the current or a recent (60 s) position is in the view."""
        return bool(np.any(view.contains(self.lat, self.lng)))

    def position(self, i: int) -> dict:
        """F3411 ``RIDAircraftPosition`` of position ``i`` (0: the current one)."""
        height_m = round(float(self.height[i]), 1) + 0.0  # + 0.0: no "-0.0" on the ground
        return {"lat": round(float(self.lat[i]), 7), "lng": round(float(self.lng[i]), 7),
                "alt": round(float(self.alt[i]), 1), "height": {"distance": height_m, "reference": "GroundLevel"}}

    def recent_positions(self, view: View, snapshot: Snapshot, duration_s: float) -> list[dict]:
        """F3411 ``RIDRecentAircraftPosition`` list, oldest first (module docstring, "Recent positions")."""
        picked: list[int] = []
        for i in range(1, len(self.t_s)):
            if self.t_s[i] >= snapshot.now_s - duration_s and (
                    not picked or self.t_s[i] - self.t_s[picked[-1]] >= RECENT_SPACING_S):
                picked.append(i)
        inside = [bool(v) for v in view.contains(self.lat[picked], self.lng[picked])] if picked else []
        kept = [i for k, i in enumerate(picked)
                if inside[k] or (k > 0 and inside[k - 1]) or (k + 1 < len(picked) and inside[k + 1])]
        return [{"time": rfc3339(snapshot.epoch_unix_s + float(self.t_s[i])), "position": self.position(i)}
                for i in kept]


def _state(f: FlightState, geo: _Geodetic, snapshot: Snapshot) -> dict:
    """F3411 ``RIDAircraftState`` of the flight now."""
    east, north, up = f.velocity_mps
    speed = math.hypot(east, north)
    track = UNKNOWN_TRACK_DEG if speed < STILL_MPS else round(math.degrees(math.atan2(east, north)) % 360.0, 1)
    status = "Emergency" if f.emergency else "Airborne" if f.in_air else "Ground"
    position = {**geo.position(0), "accuracy_h": "HAUnknown", "accuracy_v": "VAUnknown"}
    return {"timestamp": rfc3339(snapshot.epoch_unix_s + f.t_s), "timestamp_accuracy": TIMESTAMP_ACCURACY_S,
            "operational_status": status, "position": position, "track": track,
            "speed": round(min(speed, MAX_SPEED_MPS) * 4.0) / 4.0, "speed_accuracy": "SAUnknown",
            "vertical_speed": round(max(-MAX_VERTICAL_SPEED_MPS, min(MAX_VERTICAL_SPEED_MPS, up)), 2)}


def _meets_area(view: View, snapshot: Snapshot) -> bool:
    """Whether the view overlaps the served area (the world's bounds, as a lat/lng box of its corners)."""
    xmin, ymin, xmax, ymax = snapshot.area_m
    lat, lng, _ = enu_to_geodetic(np.array([xmin, xmax, xmin, xmax]), np.array([ymin, ymin, ymax, ymax]),
                                  np.zeros(4), snapshot.origin)
    return not (view.lat_hi < lat.min() or view.lat_lo > lat.max() or view.lng_hi < lng.min()
                or view.lng_lo > lng.max())
