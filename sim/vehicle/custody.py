"""The chain of custody of every parcel: where it was put, who held it, where it was dropped.

A parcel is placed at a point (by the test, the dispatcher or the CLI) and then moves only with a
gripper: DO_GRIPPER grab (param2 = 1) takes the nearest free parcel within ``SIM_GRAB_RAD`` metres
horizontally of a vehicle at most ``SIM_GRAB_ALT`` metres above the ground; release (param2 = 0) drops
it straight down to the ground under the vehicle (the record keeps the release height). A gripper
holds at most one parcel. A crash drops what the vehicle held (``how = "crash"``).

Every change is one :class:`CustodyEvent`; positions are ENU metres of the swarm frame plus lat/lon
degrees and altitude metres AMSL.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["CustodyEvent", "ParcelLedger"]


@dataclass(frozen=True)
class CustodyEvent:
    """One custody change. ``vehicle`` is a system id (None when placed by an operator)."""

    t_s: float
    parcel: str
    action: str  # "placed", "grabbed", "released"
    vehicle: int | None
    x: float
    y: float
    z: float
    lat: float
    lon: float
    alt: float
    how: str = ""
    release_alt_m: float | None = None

    def to_dict(self) -> dict:
        return asdict(self)


class ParcelLedger:
    """Where every parcel is (``position``, ``holder``) and how it got there (``events``)."""

    def __init__(self) -> None:
        self.position: dict[str, np.ndarray] = {}
        self.holder: dict[str, int | None] = {}
        self.events: list[CustodyEvent] = []

    def place(self, parcel: str, pos, t_s: float, geo) -> None:
        """Put a parcel on the ground at ``pos`` (ENU metres); re-placing a free parcel moves it."""
        if self.holder.get(parcel) is not None:
            raise ValueError(f"parcel {parcel!r} is held by vehicle {self.holder[parcel]}")
        p = np.asarray(pos, dtype=float).copy()
        self.position[parcel], self.holder[parcel] = p, None
        self._log(t_s, parcel, "placed", None, p, geo)

    def grab(self, vehicle: int, pos, agl: float, t_s: float, radius_m: float, max_agl_m: float,
             geo) -> str | None:
        """The nearest free parcel in reach of a vehicle at ``pos``, now held by it; None if none."""
        if agl > max_agl_m:
            return None
        best, best_d = None, radius_m
        for parcel, where in self.position.items():
            if self.holder[parcel] is not None:
                continue
            d = float(np.hypot(where[0] - pos[0], where[1] - pos[1]))
            if d <= best_d:
                best, best_d = parcel, d
        if best is None:
            return None
        self.holder[best] = vehicle
        self._log(t_s, best, "grabbed", vehicle, np.asarray(pos, dtype=float), geo)
        return best

    def release(self, vehicle: int, parcel: str, pos, ground, t_s: float, geo, how: str = "") -> None:
        """``vehicle`` lets go of ``parcel`` at ``pos``; it lands at ``ground`` (ENU metres)."""
        g = np.asarray(ground, dtype=float).copy()
        self.position[parcel], self.holder[parcel] = g, None
        release_alt = float(pos[2] - g[2])
        self._log(t_s, parcel, "released", vehicle, g, geo, how=how, release_alt_m=release_alt)

    def chain(self, parcel: str | None = None) -> list[dict]:
        """The events of one parcel (or all), oldest first, as dicts."""
        return [e.to_dict() for e in self.events if parcel is None or e.parcel == parcel]

    def parcels(self) -> dict[str, dict]:
        """Every parcel's holder (system id or None) and current position (ENU metres)."""
        return {p: {"holder": self.holder[p], "position": [float(v) for v in self.position[p]]}
                for p in self.position}

    def _log(self, t_s, parcel, action, vehicle, pos, geo, how="", release_alt_m=None) -> None:
        lat, lon, alt = (float(v) for v in geo)
        self.events.append(CustodyEvent(float(t_s), parcel, action, vehicle, float(pos[0]), float(pos[1]),
                                        float(pos[2]), lat, lon, alt, how, release_alt_m))
