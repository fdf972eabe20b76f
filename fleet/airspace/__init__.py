"""Airspace: 4D reservations (strategic deconfliction) of one fleet's flights, and stations as vertiports.

Before a leg is uploaded it reserves its operational intent: the corridor of its flight timeline as a
sequence of Volume4D (footprint buffered by half the horizontal minimum, altitude band +- half the vertical
minimum, a time window that widens along the leg). A new intent is checked against the active ones through
a space-time index; a conflict is resolved, cheapest first, by another cruise altitude (layers by heading),
a ground hold (the first free take-off time) or a re-plan around the other intents' volumes. Intents end
as the vehicle passes them and are re-issued when a flight is delayed or re-planned::

    from fleet.airspace import Airspace, SeparationMinima
    air = Airspace(SeparationMinima(10.0, 5.0), origin=world.origin)
    r = air.reserve("d1", lambda alt: timeline_at(alt), earliest_s=now, cruise_alt_m=40.0)
    r.start_s, r.cruise_alt_m, r.resolution, r.hold_s     # fly r.timeline, taking off at r.start_s
    air.activate(r.intent_id, now); air.progress(r.intent_id, now); air.end(r.intent_id, now)
    json.dump(air.to_geojson(epoch_unix_s), open("intents.geojson", "w"))

Frames: ENU metres, dispatcher-clock seconds; only :mod:`fleet.airspace.geojson` speaks lon/lat (through
``planner.geo``). Sans-I/O throughout: every call gets the time from its caller.

The timeline is any object with ``points`` (n, 3) and ``times_s`` (n,) (``fleet.timing.FlightTimeline``;
see :class:`FlightTimelineLike`).

The index: shapely ``STRtree`` + vectorised numpy (:mod:`fleet.airspace.index`). python-fcl, which
issue 11 proposed (capsules in a space whose z is scaled by the ratio of the minima, its dynamic AABB
tree, exact capsule-capsule collision), was measured against it in ``bench/airspace.py`` and lost, so it
is no longer a dependency (it stays in the ``bench`` extra for that comparison). Why: (1) speed, 4-5x
fewer checks per CPU-second at 100 and 1,000 active intents and 3x fewer add-and-check cycles, because
python-fcl reports each candidate pair through a Python callback and every object is a Python wrapper,
while the STRtree answers all of a flight's pieces in one bulk query and the narrow phase is one numpy
pass; (2) correctness, the sphere that the scaled capsules test sits inside the h-by-v separation
cylinder, so fcl found only 50-57 % of the conflicting pairs (two flights 9 m apart horizontally and 4 m
vertically are a loss of separation but 12 m apart in the scaled space); the prism test here is exact
for the volumes we publish; (3) fcl has no time axis, so the time filter is a second pass anyway.
"""

from fleet.airspace.errors import AirspaceError
from fleet.airspace.geojson import DEFAULT_USS_BASE_URL, entity_uuid, intents_geojson, rfc3339
from fleet.airspace.index import SpaceTimeIndex, segment_distances_2d
from fleet.airspace.intents import Conflict, IntentState, OperationalIntent, Reservation
from fleet.airspace.reservations import DEFAULT_LAYERS_M, DEFAULT_MAX_HOLD_S, Airspace
from fleet.airspace.resolve import as_no_fly, first_free_shift, heading_deg, layers_for_heading
from fleet.airspace.vertiports import ApproachVolume, Booking, Vertiport, first_free_for_all
from fleet.airspace.volumes import (
    DEFAULT_MINIMA,
    DEFAULT_PIECE_S,
    FlightTimelineLike,
    SeparationMinima,
    TimeUncertainty,
    Volume4D,
    VolumeTable,
    corridor,
    knots,
    outlines_enu,
)

__all__ = [
    "Airspace", "AirspaceError", "DEFAULT_LAYERS_M", "DEFAULT_MAX_HOLD_S",
    "Conflict", "IntentState", "OperationalIntent", "Reservation",
    "SeparationMinima", "TimeUncertainty", "Volume4D", "VolumeTable", "FlightTimelineLike", "corridor", "knots",
    "outlines_enu",
    "DEFAULT_PIECE_S", "DEFAULT_MINIMA",
    "SpaceTimeIndex", "segment_distances_2d",
    "heading_deg", "layers_for_heading", "first_free_shift", "as_no_fly",
    "Vertiport", "ApproachVolume", "Booking", "first_free_for_all",
    "intents_geojson", "rfc3339", "entity_uuid", "DEFAULT_USS_BASE_URL",
]
