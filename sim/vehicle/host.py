"""What a simulated vehicle needs from the world it runs in, and what its parts see of the vehicle.

Two protocols, so that no module of ``sim`` needs to import the swarm or the vehicle for its types
(a leaf module: it imports nothing of ``sim`` at all):

* :class:`VehicleHost` is the narrow service a vehicle uses, implemented by :class:`~sim.swarm.swarm.Swarm`:
  the clock (simulated seconds ``t``; ``wall_s`` for the mission protocol's timers, which are about the
  peer's real latency), timers and arrival watches, frame conversion (ENU metres of the swarm frame <->
  lat/lon degrees, altitude metres AMSL), the parcels' custody ledger, the event sink, and the rate of
  a telemetry stream.
* :class:`Autopilot` is the vehicle as its parts (the navigator, the command handlers, the telemetry
  builders, the failsafes) use it, implemented by :class:`~sim.vehicle.vehicle.Vehicle`.

The vehicle's motion is not behind the protocol: it is row ``i`` of the swarm's arrays
(``kin``: :class:`~sim.vehicle.physics.Kinematics`, ``batteries``: :class:`~sim.vehicle.battery.Batteries`,
``airborne``: a boolean array updated in place), which the vehicle is given when it is made.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

__all__ = ["VehicleHost", "Autopilot"]


class VehicleHost(Protocol):
    """The services of the swarm a vehicle runs in (see the module docstring)."""

    t: float
    """Simulated seconds since start."""
    utc_epoch_s: float
    """Unix seconds (UTC) at simulated time 0: the vehicles' GPS time (the Remote ID's timestamps)."""
    origin: Any
    """The swarm frame's origin (``planner.geo.Origin``)."""
    custody_ledger: Any
    """The parcels' chain of custody (``sim.vehicle.custody.ParcelLedger``)."""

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


class Autopilot(Protocol):
    """One vehicle as the navigator, command handlers, telemetry and failsafes see it."""

    i: int
    sysid: int
    host: VehicleHost
    kin: Any
    batteries: Any
    params: Any
    links: list
    mode: Any
    armed: bool
    crashed: bool
    faults: Any
    fence: Any
    fence_enabled: bool
    nav: Any
    parcel: str | None
    takeoff_alt: float
    rally: np.ndarray
    home_geo: tuple[float, float, float]
    home_enu: np.ndarray
    ground_amsl: float
    offboard_seen_s: float
    personality: Any
    """What the vehicle shows on the wire (``sim.vehicle.personality.Px4`` or ``sim.vehicle.ardupilot.ArduCopter``)."""
    wire_mode: int
    """The mode number a custom-mode autopilot shows (ArduCopter's; unused by PX4)."""
    wire_params: Any
    """The parameters under the personality's names and units."""
    remote_id: Any
    """The vehicle's Remote ID (``sim.vehicle.remote_id.RemoteId``)."""

    @property
    def airborne(self) -> bool: ...

    def landed_state(self) -> int: ...

    def mission_state(self) -> int: ...

    def arm_denied_reason(self) -> str | None: ...

    def arm(self) -> str | None: ...

    def disarm(self, force: bool = False, reason: str = "disarmed") -> bool: ...

    def set_mode(self, mode, reason: str = "") -> None: ...

    def schedule_auto_disarm(self) -> None: ...

    def event(self, text: str, severity: int | str = "info", wire: bool = True) -> None: ...

    def broadcast(self, msg) -> None: ...

    def reply(self, link, addr, msg) -> None: ...

    def heartbeat_now(self) -> None: ...

    def mission_changed(self) -> None: ...

    def item_reached(self, seq: int) -> None: ...

    def change_speed(self, speed: float) -> None: ...

    def gripper(self, action: int) -> bool: ...

    def crash(self, what: str) -> None: ...
