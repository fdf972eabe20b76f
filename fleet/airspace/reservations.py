"""The airspace: operational intents of one fleet, checked and reserved against each other.

Sans-I/O: nothing here reads a clock or a file; every call gets the time (dispatcher clock seconds) from
its caller. See :mod:`fleet.airspace` for the workflow, :mod:`fleet.airspace.resolve` for the resolutions.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence

import numpy as np

from fleet.airspace.errors import AirspaceError
from fleet.airspace.geojson import DEFAULT_USS_BASE_URL, intents_geojson
from fleet.airspace.index import SpaceTimeIndex
from fleet.airspace.intents import Conflict, OperationalIntent, Reservation
from fleet.airspace.resolve import first_free_shift, heading_deg, layers_for_heading
from fleet.airspace.vertiports import MAX_SLOT_ROUNDS, ApproachVolume, Booking, Vertiport, first_free_for_all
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
)
from planner.geo import Origin

__all__ = ["Airspace", "DEFAULT_LAYERS_M", "DEFAULT_MAX_HOLD_S"]

DEFAULT_LAYERS_M = (30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0, 65.0)
DEFAULT_MAX_HOLD_S = 600.0

Candidates = Callable[[float], FlightTimelineLike]
Replan = Callable[[list[Volume4D]], FlightTimelineLike | None]
Need = tuple[ApproachVolume, float, float]  # (approach volume, seconds after take-off, seconds in it)


class Airspace:
    """Every intent of the fleet, and the index over the volumes still reserved.

    ``minima``: separation (metres); ``origin``: the world's geodetic origin, needed only by
    :meth:`to_geojson`; ``uncertainty_s0`` + ``uncertainty_growth`` * t: how early/late a vehicle may be
    ``t`` seconds into its flight; ``piece_s``: the longest time one volume covers (see
    :func:`~fleet.airspace.volumes.corridor`); ``n_directions``: heading sectors of the altitude layers.
    """

    def __init__(self, minima: SeparationMinima = DEFAULT_MINIMA, *, origin: Origin | None = None,
                 uncertainty_s0: float = 2.0, uncertainty_growth: float = 0.05,
                 piece_s: float = DEFAULT_PIECE_S, n_directions: int = 4) -> None:
        self.minima = minima
        self.origin = origin
        self.uncertainty = TimeUncertainty(uncertainty_s0, uncertainty_growth)
        self.piece_s = piece_s
        self.n_directions = n_directions
        self._intents: dict[str, OperationalIntent] = {}
        self._bookings: dict[str, list[tuple[ApproachVolume, Booking]]] = {}  # intent id -> its slots
        self._ports: dict[str, tuple[Vertiport | None, Vertiport | None]] = {}   # intent id -> (from, to)
        self._index = SpaceTimeIndex(minima.horizontal_m)
        self._serial = 0

    # --- questions --------------------------------------------------------------------------------------

    def corridor(self, timeline: FlightTimelineLike, start_s: float) -> list[Volume4D]:
        """The volumes ``timeline`` would reserve taking off at ``start_s``."""
        return corridor(timeline, start_s, self.minima, self.uncertainty, piece_s=self.piece_s)

    def conflicts(self, timeline: FlightTimelineLike, start_s: float, *, exclude_vehicle: str | None = None
                  ) -> list[Conflict]:
        """The reserved intents this flight would meet, one :class:`Conflict` per other intent."""
        return self._conflicts(VolumeTable.of(self.corridor(timeline, start_s)), self._excluded(exclude_vehicle))

    def intents(self) -> list[OperationalIntent]:
        """Every intent, in the order they were reserved (ended ones included)."""
        return list(self._intents.values())

    def intent(self, intent_id: str) -> OperationalIntent:
        try:
            return self._intents[intent_id]
        except KeyError:
            raise AirspaceError(f"unknown intent {intent_id!r}") from None

    # --- reserving ---------------------------------------------------------------------------------------

    def reserve(self, vehicle: str, candidates: Candidates, *, earliest_s: float, cruise_alt_m: float,
                layers_m: Sequence[float] = DEFAULT_LAYERS_M, max_hold_s: float = DEFAULT_MAX_HOLD_S,
                replan: Replan | None = None, departure: Vertiport | None = None,
                arrival: Vertiport | None = None, ignore: Collection[str] = (),
                lower_bound_s: Callable[[float], float] | None = None) -> Reservation:
        """Reserve a flight of ``vehicle``, cheapest resolution first.

        ``candidates(alt_m)`` builds the timeline of the leg cruising at ``alt_m`` (ENU z, m).
        ``cruise_alt_m`` at ``earliest_s`` when it is free (resolution ``"none"``); else, among
        ``cruise_alt_m`` and the other layers this leg's heading may use, the one that **lands first**:
        the smallest ground hold (the earliest free take-off, within ``max_hold_s``) plus the flight's
        duration, ties to the layer nearest ``cruise_alt_m`` (``"altitude"`` when it needs no hold,
        ``"hold"`` otherwise). Landing first, not the smallest hold, because a layer is not free of
        cost: a delivery climbs and descends three times (take-off, pickup, drop-off), so 30 m more
        altitude is about 90 s more flight, more than most holds (the first rule, "first free layer,
        then the shortest hold", made the demo's 40 parcels' makespan 10 % longer than this one).
        Then ``replan(volumes)`` at ``earliest_s`` or held (``"replan"``). ``replan`` gets the
        time-bound obstacles: every other intent's volume whose time window overlaps the asked flight's,
        those that block the asked path first (a detour may run into any of them; a planner that is not
        time-aware can treat them as obstacles for the whole flight, on the safe side). The vehicle's own
        other intents never block it.

        ``departure`` / ``arrival``: the vertiports it takes off from and lands at; the take-off time must
        also find their approach volumes free for the time the timeline spends in them, and those slots
        are booked with the intent. ``ignore``: intents reserved as if they were not there (volumes and
        vertiport slots): what a caller asks who will give those up if the new flight meets them
        (:meth:`in_the_way` says which). ``lower_bound_s(alt_m)``: seconds the flight cannot beat at
        that layer; a layer whose bound lands no earlier than the best found is not built. Raises
        :class:`AirspaceError` when nothing fits.
        """
        excluded = self._excluded(vehicle) + [i for i in ignore if i in self._intents]
        skip = {b for i in ignore for _, b in self._bookings.get(i, ())}
        ports = (departure, arrival)
        asked = candidates(cruise_alt_m)
        heading = heading_deg(asked)
        layers = [a for a in layers_for_heading(layers_m, heading, self.n_directions) if a != cruise_alt_m]
        layers.sort(key=lambda a: abs(a - cruise_alt_m))
        tried: list[tuple[float, FlightTimelineLike, VolumeTable]] = []
        best = None
        for alt in [cruise_alt_m, *layers]:
            if (alt != cruise_alt_m and best is not None and lower_bound_s is not None
                    and lower_bound_s(alt) >= best[0] - 1e-6):
                continue  # it cannot land first: its hold is 0 at best
            timeline = asked if alt == cruise_alt_m else candidates(alt)
            table = VolumeTable.of(self.corridor(timeline, earliest_s))
            needs = _needs(timeline, *ports)
            if (alt == cruise_alt_m and not self._index.pairs(table, exclude=excluded)[0].size
                    and first_free_for_all(needs, earliest_s, vehicle=vehicle, ignore=skip) == earliest_s):
                return self._grant(vehicle, timeline, earliest_s, alt, "none", earliest_s, ports)
            tried.append((alt, timeline, table))
            hold = self._hold(vehicle, table, earliest_s, excluded, needs, max_hold_s, skip)
            lands = hold + _flight_s(timeline)
            if hold <= max_hold_s and (best is None or lands < best[0] - 1e-6):
                best = (lands, hold, alt, timeline)
        if best is not None:
            _, hold, alt, timeline = best
            return self._grant(vehicle, timeline, earliest_s + hold, alt, "hold" if hold > 0 else "altitude",
                               earliest_s, ports)
        if replan is not None:
            timeline = replan(self._blocking(tried[0][2], excluded))
            if timeline is not None:
                table = VolumeTable.of(self.corridor(timeline, earliest_s))
                hold = self._hold(vehicle, table, earliest_s, excluded, _needs(timeline, *ports), max_hold_s, skip)
                if hold <= max_hold_s:
                    alt = float(np.max(np.asarray(timeline.points)[:, 2]))
                    return self._grant(vehicle, timeline, earliest_s + hold, alt, "replan", earliest_s, ports)
        raise AirspaceError(f"vehicle {vehicle}: no altitude layer, hold within {max_hold_s:.0f} s or re-plan "
                            f"frees its leg at {earliest_s:.1f} s")

    def in_the_way(self, intent_id: str, among: Collection[str]) -> list[str]:
        """Of the intents ``among`` (another vehicle's), those that meet ``intent_id``: a volume within the
        minima of one of its volumes at the same time, or a vertiport slot overlapping one of its own."""
        mine = self.intent(intent_id)
        others = [i for i in among if i in self._intents and i != intent_id]
        met = {c.intent_id for c in self._conflicts(VolumeTable.of(list(mine.remaining)), self._excluded(mine.vehicle))}
        slots = self._bookings.get(intent_id, [])
        for i in others:
            if i not in met and any(p is q and b.start_s < c.end_s and c.start_s < b.end_s
                                    for p, b in slots for q, c in self._bookings.get(i, ())):
                met.add(i)
        return [i for i in others if i in met]

    def reissue(self, intent_id: str, timeline: FlightTimelineLike, start_s: float, *,
                cruise_alt_m: float | None = None) -> Reservation:
        """Replace an intent's timeline (the flight was delayed or re-planned); it keeps its id and state.

        Recorded even if it now conflicts (the vehicle flies it anyway); the conflicts are returned in the
        reservation so that the caller can hold or re-plan the others."""
        old = self.intent(intent_id)
        alt = old.cruise_alt_m if cruise_alt_m is None else cruise_alt_m
        volumes = tuple(self.corridor(timeline, start_s))
        found = self._conflicts(VolumeTable.of(list(volumes)), self._excluded(old.vehicle))
        self._put(old.reissued(timeline, start_s, alt, volumes))
        self._book(intent_id, old.vehicle, start_s, _needs(timeline, *self._ports[intent_id]))
        return Reservation(intent_id, old.vehicle, start_s, alt, timeline, "reissue", None, tuple(found))

    # --- the flight --------------------------------------------------------------------------------------

    def activate(self, intent_id: str, now_s: float) -> None:
        """The flight took off (at ``now_s``; a late take-off is a :meth:`reissue`)."""
        self._put(self.intent(intent_id).activated())

    def progress(self, intent_id: str, now_s: float, *, flown_s: float | None = None) -> None:
        """End the volumes the vehicle has passed: those it leaves before ``flown_s`` seconds into its
        timeline (default ``now_s - start_s``, on schedule; the dispatcher passes the time of the mission
        item the vehicle has reached when it knows it)."""
        intent = self.intent(intent_id)
        self._put(intent.progressed(now_s - intent.start_s if flown_s is None else flown_s))

    def end(self, intent_id: str, now_s: float) -> None:
        """The flight landed or was cancelled: nothing of it is reserved any more (its vertiport slots
        that start after ``now_s`` are given back)."""
        self._put(self.intent(intent_id).ended())
        for volume, booking in self._bookings.pop(intent_id, []):
            if booking.start_s > now_s:
                volume.unbook(booking)

    # --- output ------------------------------------------------------------------------------------------

    def to_geojson(self, epoch_unix_s: float, *, run_id: str = "", uss_base_url: str = DEFAULT_USS_BASE_URL) -> dict:
        """``intents.geojson`` as a dict; ``epoch_unix_s`` is the Unix time of dispatcher clock 0, ``run_id``
        and ``uss_base_url`` as :func:`fleet.airspace.geojson.intents_geojson` says."""
        if self.origin is None:
            raise AirspaceError("intents.geojson needs the world's origin: Airspace(origin=...)")
        return intents_geojson(self.intents(), self.origin, epoch_unix_s, run_id=run_id, uss_base_url=uss_base_url)

    # --- inside ------------------------------------------------------------------------------------------

    def _excluded(self, vehicle: str | None) -> list[str]:
        return [] if vehicle is None else [i for i, o in self._intents.items() if o.vehicle == vehicle]

    def _conflicts(self, table: VolumeTable, excluded: Sequence[str]) -> list[Conflict]:
        qi, si = self._index.pairs(table, exclude=excluded)
        found: dict[str, Conflict] = {}
        stored = self._index.table
        for key, mine, row, t0, t1 in zip(self._index.owners(si), qi, self._index.rows(si),
                                          np.maximum(table.t[qi, 0], stored.t[si, 0]),
                                          np.minimum(table.t[qi, 1], stored.t[si, 1]), strict=True):
            c = found.get(key)
            if c is None:
                found[key] = Conflict(key, self._intents[key].vehicle, (int(mine),), (int(row),), t0, t1)
            else:
                found[key] = Conflict(key, c.vehicle, c.volumes + (int(mine),), c.other_volumes + (int(row),),
                                      min(c.time_start_s, t0), max(c.time_end_s, t1))
        return [Conflict(c.intent_id, c.vehicle, tuple(sorted(set(c.volumes))), tuple(sorted(set(c.other_volumes))),
                         float(c.time_start_s), float(c.time_end_s)) for c in found.values()]

    def _hold(self, vehicle: str, table: VolumeTable, earliest_s: float, excluded: Sequence[str],
              needs: list[Need], max_hold_s: float, skip: Collection[Booking] = ()) -> float:
        """The first take-off shift (s) after ``earliest_s`` that is free both in the airspace and at the
        vertiports; once past ``max_hold_s`` it stops looking and returns that larger shift."""
        qi, si = self._index.pairs(table, timed=False, exclude=excluded)
        shift = 0.0
        for _ in range(MAX_SLOT_ROUNDS):
            shift = first_free_shift(table, self._index.table, qi, si, at_least_s=shift)
            if shift > max_hold_s or not needs:
                return shift
            later = first_free_for_all(needs, earliest_s + shift, vehicle=vehicle, ignore=skip) - earliest_s
            if later <= shift:
                return shift
            shift = later
        return float("inf")

    def _blocking(self, table: VolumeTable, excluded: Sequence[str]) -> list[Volume4D]:
        """Blocking volumes first, then the others overlapping ``table``'s time span; no repeats."""
        _, blocking = self._index.pairs(table, exclude=excluded)
        stored = self._index.table
        t0, t1 = table.t[:, 0].min(), table.t[:, 1].max()
        during = np.nonzero((stored.t[:, 0] < t1) & (t0 < stored.t[:, 1]))[0]
        during = during[self._index.live(during)]
        rows = list(dict.fromkeys([*blocking.tolist(), *during.tolist()]))
        skip = set(excluded)
        return [self._intents[k].remaining[r] for k, r in zip(self._index.owners(np.array(rows, dtype=np.int64)),
                                                                self._index.rows(np.array(rows, dtype=np.int64)),
                                                                strict=True) if k not in skip]

    def _grant(self, vehicle: str, timeline: FlightTimelineLike, start_s: float, alt_m: float,
               resolution: str, earliest_s: float, ports: tuple[Vertiport | None, Vertiport | None]
               ) -> Reservation:
        self._serial += 1
        intent_id = f"{vehicle}-{self._serial}"
        self._put(OperationalIntent(intent_id, vehicle, start_s, alt_m, timeline,
                                    tuple(self.corridor(timeline, start_s))))
        self._ports[intent_id] = ports
        self._book(intent_id, vehicle, start_s, _needs(timeline, *ports))
        return Reservation(intent_id, vehicle, start_s, alt_m, timeline, resolution, earliest_s)

    def _book(self, intent_id: str, vehicle: str, start_s: float, needs: list[Need]) -> None:
        for volume, booking in self._bookings.pop(intent_id, []):
            volume.unbook(booking)
        self._bookings[intent_id] = [(volume, volume.book(vehicle, start_s + offset, occupy))
                                     for volume, offset, occupy in needs]

    def _put(self, intent: OperationalIntent) -> None:
        self._intents[intent.intent_id] = intent
        self._index.put(intent.intent_id, VolumeTable.of(list(intent.remaining)))


def _flight_s(timeline: FlightTimelineLike) -> float:
    """Take-off to the end of the flight (its ``duration_s`` when it has one, else its last knot), s."""
    d = getattr(timeline, "duration_s", None)
    return float(d) if d is not None else float(knots(timeline)[1][-1])


def _needs(timeline: FlightTimelineLike, departure: Vertiport | None, arrival: Vertiport | None) -> list[Need]:
    """The approach-volume slots a flight needs: its take-off at ``departure`` (the volume over its first
    point), its landing at ``arrival`` (over its last)."""
    needs: list[Need] = []
    if departure is None and arrival is None:
        return needs
    points, times = knots(timeline)
    if departure is not None:
        up = departure.approach_at(points[0])
        needs.append((up, 0.0, up.occupancy_s(timeline)))
    if arrival is not None:
        down = arrival.approach_at(points[-1])
        occupy = down.occupancy_s(timeline, landing=True)
        needs.append((down, float(times[-1]) - occupy, occupy))
    return needs
