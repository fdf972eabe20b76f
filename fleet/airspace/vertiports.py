"""Stations as vertiports: pads, and one vehicle at a time in each approach volume.

A vertiport is a charging station seen from the air: its ``pads`` are the parcel spots around it (ENU
x, y metres), where a drone lands and waits, landed, for its parcel or its next leg. Its approach
volumes (:class:`ApproachVolume`) are vertical cylinders up to ``approach_top_m`` above its ground (ENU
z); take-offs and landings are sequenced through them: each books the volume it passes for the time it
spends inside (:meth:`ApproachVolume.occupancy_s` of its timeline), and
:meth:`ApproachVolume.first_free` gives the first time it is free.
:meth:`fleet.airspace.Airspace.reserve` with ``departure=``/``arrival=`` finds a take-off time at which
the airspace and both approach volumes are free (:func:`first_free_for_all`) and books the slots with
the intent (given back when the intent ends before them, re-booked when it is reissued).

Two layouts (``pad_radius_m``):

* one volume for the whole station (``pad_radius_m`` None): a cylinder of ``approach_radius_m`` around
  its centre, one vehicle at a time for all its pads;
* one volume per pad (``pad_radius_m`` given): a cylinder of that radius around each pad, so take-offs
  and landings at different pads of one station proceed in parallel (issue 23 item 2: a station's one
  approach volume passed its take-offs one at a time). The pads must be at least ``2 * pad_radius_m``
  apart, so the volumes do not overlap (an :class:`AirspaceError` names the two pads that are not).
  What keeps two vehicles at neighbouring pads apart is then the airspace's separation minima, as
  anywhere else: their intents' volumes are checked against each other from the ground up, so pads
  closer than the horizontal minimum are sequenced by the intents instead.

A flight's volume is the one over the point it takes off from (lands at): :meth:`Vertiport.approach_at`.
Sans-I/O: times are dispatcher clock seconds given by the caller.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass

import numpy as np

from fleet.airspace.errors import AirspaceError
from fleet.airspace.volumes import FlightTimelineLike, knots

__all__ = ["Vertiport", "ApproachVolume", "Booking", "first_free_for_all", "MAX_SLOT_ROUNDS"]

MAX_SLOT_ROUNDS = 100


@dataclass(frozen=True)
class Booking:
    """``vehicle`` is in the approach volume from ``start_s`` to ``end_s`` (dispatcher clock seconds)."""

    vehicle: str
    start_s: float
    end_s: float


class ApproachVolume:
    """One approach volume: the vertical cylinder of ``radius_m`` around ``center`` (x, y, z ENU m; z the
    ground) up to ``top_m`` above it, and its bookings, one vehicle at a time.

    ``vertical_s``: (take-off s, landing s) a vertical take-off needs to climb out through the volume's
    top and a vertical landing from its top to the touchdown (:func:`fleet.timing.vertical_pass_s` of
    ``top_m``); without it the occupancy is read off the flight's knots only (see :meth:`occupancy_s`).
    ``name`` says where it is in messages (``"s3"``, ``"s3 pad 2"``)."""

    def __init__(self, name: str, center: Sequence[float], radius_m: float, top_m: float,
                 vertical_s: tuple[float, float] | None = None) -> None:
        self.name = name
        self.center = tuple(float(c) for c in center) + (0.0,) * (3 - len(center))
        self.radius_m = float(radius_m)
        self.top_m = float(top_m)
        self.vertical_s = vertical_s
        self._bookings: list[Booking] = []

    def contains(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """Which of the (n, 3) ENU points are inside the volume."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        cx, cy, cz = self.center
        return (np.hypot(p[:, 0] - cx, p[:, 1] - cy) <= self.radius_m) & (p[:, 2] <= cz + self.top_m)

    def occupancy_s(self, timeline: FlightTimelineLike, *, landing: bool = False) -> float:
        """Seconds the flight spends in the volume after take-off (or, ``landing=True``, before touching
        down), from the timeline's points: up to the first point outside (after the last point outside),
        so a point sampled just outside counts the whole segment to it, on the safe side.

        A flight's knots are its waypoints, so a vertical take-off to a 40 m cruise is one piece whose
        end is outside: all of the climb would count. When the flight leaves (arrives) straight up
        (down) from a point inside through the top and ``vertical_s`` is known, the time to pass the top
        counts instead, if shorter (both are upper bounds)."""
        p, t = knots(timeline)
        inside = self.contains(p)
        outside = np.nonzero(~inside)[0]
        if landing:
            by_knots = float(t[-1] - (t[outside[-1]] if len(outside) else t[0]))
            a, b = (len(p) - 1, len(p) - 2) if len(p) > 1 else (0, 0)
        else:
            by_knots = float((t[outside[0]] if len(outside) else t[-1]) - t[0])
            a, b = 0, min(1, len(p) - 1)
        if self.vertical_s is None or a == b or not inside[a] or inside[b]:
            return by_knots
        ground, top = p[a], p[b]
        if np.hypot(*(top[:2] - ground[:2])) > 0.01 or top[2] <= self.center[2] + self.top_m:
            return by_knots  # not a vertical pass through the top
        return min(by_knots, float(self.vertical_s[1 if landing else 0]))

    def bookings(self) -> list[Booking]:
        return sorted(self._bookings, key=lambda b: b.start_s)

    def is_free(self, start_s: float, end_s: float, *, vehicle: str | None = None) -> bool:
        """Whether nobody but ``vehicle`` has the volume in ``[start_s, end_s)``."""
        return all(b.vehicle == vehicle or b.end_s <= start_s or end_s <= b.start_s for b in self._bookings)

    def first_free(self, earliest_s: float, occupy_s: float, *, vehicle: str | None = None,
                   ignore: Collection[Booking] = ()) -> float:
        """The first time >= ``earliest_s`` from which the volume is free for ``occupy_s``
        (``vehicle``'s own bookings and those in ``ignore`` do not count)."""
        t = earliest_s
        for b in self.bookings():   # sorted by start: each booking can only push t later
            if b.vehicle != vehicle and b.start_s < t + occupy_s and t < b.end_s and b not in ignore:
                t = b.end_s
        return t

    def slot(self, vehicle: str, earliest_s: float, occupy_s: float) -> float:
        """Book the volume for ``vehicle`` at the first free time >= ``earliest_s``, for ``occupy_s``
        seconds; returns that time."""
        t = self.first_free(earliest_s, occupy_s, vehicle=vehicle)
        self.book(vehicle, t, occupy_s)
        return t

    def book(self, vehicle: str, start_s: float, occupy_s: float) -> Booking:
        """Book ``start_s`` .. ``start_s + occupy_s`` as given, free or not (a reissued flight that is
        already committed); :meth:`slot` is the one that looks for a free time."""
        if occupy_s < 0:
            raise AirspaceError(f"vertiport {self.name}: negative occupancy {occupy_s} s for {vehicle}")
        booking = Booking(vehicle, start_s, start_s + occupy_s)
        self._bookings.append(booking)
        return booking

    def unbook(self, booking: Booking) -> None:
        """Drop one booking (its flight was re-planned or cancelled); unknown bookings are ignored."""
        if booking in self._bookings:
            self._bookings.remove(booking)

    def cancel(self, vehicle: str) -> None:
        """Drop every booking of ``vehicle``."""
        self._bookings = [b for b in self._bookings if b.vehicle != vehicle]

    def expire(self, now_s: float) -> None:
        """Forget the bookings that ended before ``now_s``."""
        self._bookings = [b for b in self._bookings if b.end_s > now_s]


class Vertiport:
    """One station: ``name``, ``center`` (x, y, z ENU m; z its ground), ``pads`` (x, y ENU m), and its
    approach volumes: one of ``approach_radius_m`` around the centre (``pad_radius_m`` None), or one of
    ``pad_radius_m`` around each pad (see the module docstring), each ``approach_top_m`` high.
    ``vertical_s``: as :class:`ApproachVolume` says."""

    def __init__(self, name: str, center: Sequence[float], pads: Sequence[Sequence[float]], *,
                 approach_radius_m: float = 20.0, approach_top_m: float = 15.0,
                 vertical_s: tuple[float, float] | None = None, pad_radius_m: float | None = None) -> None:
        if not pads:
            raise AirspaceError(f"vertiport {name}: needs at least one pad")
        self.name = name
        self.center = tuple(float(c) for c in center) + (0.0,) * (3 - len(center))
        self.pads: list[tuple[float, float]] = [(float(p[0]), float(p[1])) for p in pads]
        ground = self.center[2]
        self.approaches: tuple[ApproachVolume, ...]
        if pad_radius_m is None:
            self.approaches = (ApproachVolume(name, self.center, approach_radius_m, approach_top_m, vertical_s),)
        else:
            _check_apart(name, self.pads, 2.0 * pad_radius_m)
            self.approaches = tuple(ApproachVolume(f"{name} pad {i}", (x, y, ground), pad_radius_m, approach_top_m,
                                                   vertical_s) for i, (x, y) in enumerate(self.pads))
        self._pad_of: dict[str, int] = {}

    # --- pads ---------------------------------------------------------------------------------------------

    def assign_pad(self, vehicle: str) -> int:
        """The pad ``vehicle`` lands on and waits on: its own if it has one here, else the first free."""
        if vehicle in self._pad_of:
            return self._pad_of[vehicle]
        taken = set(self._pad_of.values())
        for i in range(len(self.pads)):
            if i not in taken:
                self._pad_of[vehicle] = i
                return i
        raise AirspaceError(f"vertiport {self.name}: all {len(self.pads)} pads are taken")

    def release_pad(self, vehicle: str) -> None:
        """``vehicle`` has left its pad (took off for good)."""
        self._pad_of.pop(vehicle, None)

    # --- the approach volumes -----------------------------------------------------------------------------

    def approach_at(self, point: Sequence[float]) -> ApproachVolume:
        """The approach volume a flight taking off from (landing at) ``point`` (x, y[, z] ENU m) passes:
        the station's one, or the volume of the pad nearest the point."""
        if len(self.approaches) == 1:
            return self.approaches[0]
        x, y = float(point[0]), float(point[1])
        return min(self.approaches, key=lambda a: math.hypot(a.center[0] - x, a.center[1] - y))

    def bookings(self) -> list[Booking]:
        """Every booking of every approach volume of the station, by start."""
        return sorted((b for a in self.approaches for b in a.bookings()), key=lambda b: b.start_s)

    def cancel(self, vehicle: str) -> None:
        """Drop every booking of ``vehicle`` at this station."""
        for a in self.approaches:
            a.cancel(vehicle)

    def expire(self, now_s: float) -> None:
        """Forget the bookings that ended before ``now_s``."""
        for a in self.approaches:
            a.expire(now_s)


def _check_apart(name: str, pads: Sequence[tuple[float, float]], min_m: float) -> None:
    """Raise naming the first two pads closer than ``min_m`` (their approach volumes would overlap)."""
    for i, (xi, yi) in enumerate(pads):
        for j in range(i + 1, len(pads)):
            gap = math.hypot(pads[j][0] - xi, pads[j][1] - yi)
            if gap < min_m - 1e-9:
                raise AirspaceError(f"vertiport {name}: pads {i} and {j} are {gap:.1f} m apart, less than the "
                                    f"{min_m:g} m two pad approach volumes need")


def first_free_for_all(needs: Sequence[tuple[ApproachVolume, float, float]], start_s: float, *,
                       vehicle: str | None = None, ignore: Collection[Booking] = ()) -> float:
    """The first take-off time >= ``start_s`` at which every ``(approach volume, offset_s, occupy_s)``
    need is free: the volume from ``take-off + offset_s`` for ``occupy_s`` seconds (offset 0 for the
    take-off, the flight's duration minus the landing's occupancy for the landing)."""
    t = start_s
    for _ in range(MAX_SLOT_ROUNDS):
        later = max((volume.first_free(t + offset, occupy, vehicle=vehicle, ignore=ignore) - offset
                     for volume, offset, occupy in needs), default=t)
        if later <= t:
            return t
        t = later
    raise AirspaceError(f"vehicle {vehicle}: no common free slot at its vertiports after {MAX_SLOT_ROUNDS} rounds")
