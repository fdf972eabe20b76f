"""What a simulated vehicle needs from the world it runs in: the swarm's narrow service.

:class:`VehicleHost` is implemented by :class:`~sim.swarm.swarm.Swarm`: the clock (simulated seconds
``t``; ``wall_s`` for the mission protocol's timers, which are about the peer's real latency), timers
and arrival watches, frame conversion (ENU metres of the swarm frame <-> lat/lon degrees, altitude
metres AMSL), the parcels' custody ledger, the event sink, and the rate of a telemetry stream.
:class:`EventSink` is how a vehicle's components announce what happened (``Vehicle.event``).

What each part of the vehicle sees of the vehicle is not here: each part states it next to itself,
as a protocol of only what it uses (``NavigatedVehicle`` in :mod:`sim.vehicle.navigator`,
``CommandedVehicle`` in :mod:`sim.vehicle.commands`, ``ReportedVehicle`` in
:mod:`sim.vehicle.telemetry`, ``PersonalityVehicle`` in :mod:`sim.vehicle.personality`,
``InboxVehicle`` in :mod:`sim.vehicle.inbox`, ``FailsafeVehicle`` in :mod:`sim.vehicle.failsafes`),
or is handed the state objects it needs (:class:`~sim.vehicle.gripper.Gripper`).
The vehicle's motion is not behind a protocol either: it is row ``i`` of the swarm's arrays
(:class:`~sim.vehicle.physics.KinematicArray`, :class:`~sim.vehicle.battery.BatteryArray`, ``airborne``: a
boolean array updated in place), which the vehicle is given when it is made.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from planner.geo import Origin
from sim.vehicle.custody import ParcelLedger

__all__ = ["VehicleHost", "EventSink"]


class VehicleHost(Protocol):
    """The services of the swarm a vehicle runs in (see the module docstring)."""

    t: float
    """Simulated seconds since start."""
    utc_epoch_s: float
    """Unix seconds (UTC) at simulated time 0: the vehicles' GPS time (the Remote ID's timestamps)."""
    origin: Origin
    """The swarm frame's origin."""
    custody_ledger: ParcelLedger
    """The parcels' chain of custody."""

    def wall_s(self) -> float:
        """Monotonic wall-clock seconds (the mission protocol's timers run on it)."""

    def schedule(self, delay_s: float, fn: Callable[[], None], i: int | None = None) -> None:
        """Call ``fn`` once ``delay_s`` simulated seconds from now (on behalf of vehicle row ``i``)."""

    def watch(self, i: int, radius_m: float, dz_m: float, then: Callable[[], None]) -> None:
        """Call ``then`` once vehicle row ``i`` is within ``radius_m`` / ``dz_m`` of its target."""

    def watch_touchdown(self, i: int, then: Callable[[], None]) -> None:
        """Call ``then`` once vehicle row ``i`` is on the ground."""

    def unwatch(self, i: int) -> None:
        """Forget vehicle row ``i``'s arrival and touchdown watches."""

    def to_enu(self, latlonalt) -> np.ndarray:
        """(m, 3) [lat deg, lon deg, alt m AMSL] -> (m, 3) ENU metres of the swarm frame."""

    def geodetic_of(self, point) -> tuple[float, float, float]:
        """One ENU point (metres) -> lat, lon (degrees), alt (metres AMSL)."""

    def geodetic(self, i: int) -> np.ndarray:
        """lat, lon (deg), alt (m AMSL) of vehicle row ``i`` now."""

    def record_event(self, sysid: int, text: str, severity: int) -> None:
        """The event sink: one line of what happened to system ``sysid``."""

    def set_stream_interval(self, i: int, link: int, name: str, interval_s: float | None) -> None:
        """Stream ``name`` on link ``link`` of row ``i`` every ``interval_s`` s (0 off, None default)."""


class EventSink(Protocol):
    """A vehicle's event: logged, and as STATUSTEXT on every link when ``wire`` (``Vehicle.event``)."""

    def __call__(self, text: str, severity: int | str = "info", wire: bool = True) -> None: ...
