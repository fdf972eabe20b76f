"""``intents.geojson``: the fleet's operational intents as ASTM F3548-21 objects, in a GeoJSON document.

One GeoJSON ``Feature`` per intent. Its ``geometry`` is a ``MultiPolygon`` of the volumes' outlines
(``[lon, lat]``, so that any GeoJSON viewer draws the corridor). Its ``properties`` are an F3548
``OperationalIntent`` (``reference`` and ``details``, the object a USS answers
``GET /uss/v1/operational_intents/{entityid}`` with) plus three fields of ours, which F3548 readers ignore
("fields specified in a message but not declared in the API must be ignored"):

* ``reference`` (``OperationalIntentReference``): ``id`` (a UUIDv4, see below), ``manager``,
  ``uss_availability``, ``version``, ``ovn``, ``state``, ``time_start``/``time_end`` (F3548 ``Time``),
  ``uss_base_url``, ``subscription_id``;
* ``details`` (``OperationalIntentDetails``): ``volumes`` (F3548 ``Volume4D``: ``volume`` = ``Volume3D``
  with ``outline_polygon.vertices`` = ``[{"lat", "lng"}, ...]`` (at least 3, not closed),
  ``altitude_lower``/``altitude_upper`` = ``{"value", "reference": "W84", "units": "M"}``, and
  ``time_start``/``time_end`` = ``{"value": RFC 3339 with Z, "format": "RFC3339"}``),
  ``off_nominal_volumes`` (always empty: no intent of ours is Nonconforming or Contingent) and
  ``priority``;
* ours: ``intent`` (our id, ``d3-7``: also the Feature's ``id``), ``vehicle``, and ``state``
  (``Accepted``, ``Activated`` or ``Ended``: the lifecycle, which the live page reads).

The schema is the InterUSS-published F3548-21 OpenAPI file vendored in ``schemas/astm-f3548-21/``;
``tests/fleet/test_intents_f3548.py`` validates every Feature against it. Choices it forced:

* **Ended.** F3548's ``OperationalIntentState`` has no ``Ended``: a USS deletes the reference when the
  flight ends. The file keeps ended intents as the run's record, so their ``reference.state`` is the state
  they were last shared in (``intent.ended_from``: ``Activated``, or ``Accepted`` for a leg cancelled before
  take-off) and our ``state`` says ``Ended``. An ended intent lists every volume it had.
* **Volumes.** An Accepted or Activated intent lists the volumes still reserved (the passed ones have
  ended, as a USS would update its intent); F3548 wants at least one, so a flight past its last volume's
  nominal end but not landed yet keeps that last volume.
* **Identifiers.** F3548 ids are UUIDv4 and an OVN is 16 to 128 characters, which ``d3-7`` and ``d3-7.3``
  are not. ``reference.id`` is a UUIDv4 made from the run's id (``run_id``, kept in the run's SQLite file)
  and our id, so it is the same in every answer and across a resume; ``ovn`` is that UUID and the version;
  ``subscription_id`` one UUIDv4 of the run (no DSS subscription exists: the fleet deconflicts only
  itself). ``uss_base_url`` is where the service answers (``skyrelay serve`` sets its own address; a file
  written without a service carries :data:`DEFAULT_USS_BASE_URL`, serve's default address).

Altitudes: ENU z plus the origin's altitude, through :func:`planner.geo.enu_to_geodetic` (the only module
that converts); the origin's altitude is taken as the WGS84 height (``planner.geo`` treats it as AMSL and
uses pymap3d's ellipsoidal height as-is), so a world whose origin altitude is AMSL is off by the local geoid
undulation, the same for every volume.
"""

from __future__ import annotations

import hashlib
import uuid
from collections.abc import Sequence
from datetime import UTC, datetime

import numpy as np

from fleet.airspace.intents import IntentState, OperationalIntent
from fleet.airspace.volumes import Volume4D, outlines_enu
from planner.geo import Origin, enu_to_geodetic, geojson_coordinate

__all__ = ["intents_geojson", "rfc3339", "entity_uuid", "MANAGER", "DEFAULT_USS_BASE_URL"]

MANAGER = "skyrelay"
#: ``uss_base_url`` of intents written without a running service: ``skyrelay serve``'s default address
DEFAULT_USS_BASE_URL = "http://127.0.0.1:8080"


def rfc3339(unix_s: float) -> dict:
    """An F3548 ``Time``: ``{"value": "2026-12-15T10:20:50.520Z", "format": "RFC3339"}`` (UTC, ms)."""
    text = datetime.fromtimestamp(unix_s, UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")
    return {"value": text, "format": "RFC3339"}


def entity_uuid(run_id: str, name: str) -> str:
    """A UUIDv4 (the F3548 ``EntityID`` / ``SubscriptionID`` format) that is a function of ``run_id`` and
    ``name``: the first 128 bits of their SHA-256 with the version and variant bits set (RFC 4122), so
    the same intent gets the same id in every answer of a run and after a resume.

    >>> entity_uuid("run", "d1-1") == entity_uuid("run", "d1-1") != entity_uuid("run", "d1-2")
    True
    >>> entity_uuid("run", "d1-1")[14]
    '4'
    """
    digest = hashlib.sha256(f"{run_id}\x00{name}".encode()).digest()
    return str(uuid.UUID(bytes=digest[:16], version=4))


def _altitude(value_m: float) -> dict:
    return {"value": round(float(value_m), 2), "reference": "W84", "units": "M"}


def _volumes4d(volumes: Sequence[Volume4D], origin: Origin, epoch_unix_s: float) -> list[tuple[dict, list]]:
    """Each volume's F3548 ``Volume4D`` and its closed GeoJSON ring; the outlines and the altitudes of
    all of them are converted in one call each (pymap3d's cost is per call: one call per volume made a
    document of 3,000 volumes take seconds in the dispatcher's loop)."""
    if not volumes:
        return []
    outlines = outlines_enu(volumes)
    xy = np.concatenate(outlines)
    lat, lon, _ = enu_to_geodetic(xy[:, 0], xy[:, 1], np.zeros(len(xy)), origin)
    heights = np.array([[v.alt_lower_m, v.alt_upper_m] for v in volumes], dtype=float).ravel()
    _, _, alt = enu_to_geodetic(np.zeros(len(heights)), np.zeros(len(heights)), heights, origin)
    alt = np.asarray(alt).reshape(-1, 2)
    out, start = [], 0
    for k, (v, outline) in enumerate(zip(volumes, outlines, strict=True)):
        end = start + len(outline)
        vertices = [{"lat": float(a), "lng": float(o)} for a, o in zip(lat[start:end], lon[start:end], strict=True)]
        volume = {
            "volume": {
                "outline_polygon": {"vertices": vertices},
                "altitude_lower": _altitude(alt[k, 0]),
                "altitude_upper": _altitude(alt[k, 1]),
            },
            "time_start": rfc3339(epoch_unix_s + v.time_start_s),
            "time_end": rfc3339(epoch_unix_s + v.time_end_s),
        }
        ring = [geojson_coordinate(p["lat"], p["lng"]) for p in vertices]
        out.append((volume, ring + ring[:1]))
        start = end
    return out


def _listed(intent: OperationalIntent) -> tuple[Volume4D, ...]:
    """The volumes the intent publishes (module docstring, "Volumes")."""
    if intent.state is IntentState.ENDED:
        return intent.volumes
    return intent.remaining or intent.volumes[-1:]


def _shared_state(intent: OperationalIntent) -> str:
    """The F3548 ``OperationalIntentState`` of the intent (module docstring, "Ended")."""
    if intent.state is IntentState.ENDED:
        return (intent.ended_from or IntentState.ACTIVATED).value
    return intent.state.value


class _Publisher:
    """What every Feature of one document shares: the frame, the clock and the identifiers."""

    def __init__(self, origin: Origin, epoch_unix_s: float, run_id: str, uss_base_url: str) -> None:
        self.origin, self.epoch_unix_s = origin, epoch_unix_s
        self.run_id, self.uss_base_url = run_id, uss_base_url.rstrip("/")
        self.subscription_id = entity_uuid(run_id, "subscription")

    def feature(self, intent: OperationalIntent) -> dict:
        listed = _listed(intent)
        pairs = _volumes4d(listed, self.origin, self.epoch_unix_s)
        t0 = min((v.time_start_s for v in listed), default=intent.start_s)
        t1 = max((v.time_end_s for v in listed), default=intent.start_s)
        uid = entity_uuid(self.run_id, intent.intent_id)
        return {
            "type": "Feature",
            "id": intent.intent_id,
            "geometry": {"type": "MultiPolygon", "coordinates": [[ring] for _, ring in pairs]},
            "properties": {
                "reference": {
                    "id": uid,
                    "manager": MANAGER,
                    "uss_availability": "Normal",
                    "version": intent.version,
                    "state": _shared_state(intent),
                    "ovn": f"{uid}.v{intent.version}",
                    "time_start": rfc3339(self.epoch_unix_s + t0),
                    "time_end": rfc3339(self.epoch_unix_s + t1),
                    "uss_base_url": self.uss_base_url,
                    "subscription_id": self.subscription_id,
                },
                "details": {"volumes": [v for v, _ in pairs], "off_nominal_volumes": [],
                            "priority": intent.priority},
                "intent": intent.intent_id,
                "vehicle": intent.vehicle,
                "state": intent.state.value,
            },
        }


def intents_geojson(intents: Sequence[OperationalIntent], origin: Origin, epoch_unix_s: float, *,
                    run_id: str = "", uss_base_url: str = DEFAULT_USS_BASE_URL) -> dict:
    """The ``FeatureCollection`` of ``intents`` (see the module docstring); ``epoch_unix_s`` is the Unix
    time of dispatcher clock 0, ``run_id`` the run's id (the namespace of the UUIDs), ``uss_base_url``
    the service's address (no trailing ``/``, as F3548 says)."""
    publisher = _Publisher(origin, epoch_unix_s, run_id, uss_base_url)
    return {"type": "FeatureCollection", "features": [publisher.feature(i) for i in intents]}
