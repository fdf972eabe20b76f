"""What the mission client keeps per vehicle (a leaf module shared by the client and its flight mixin)."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future

from missions.autopilot import PX4, AutopilotProfile
from missions.flight_watch import FlightWatch
from missions.progress import ProgressTracker
from missions.transfer import MissionClientTransfer

__all__ = ["VehicleSession", "TransferProgressCallback"]

TransferProgressCallback = Callable[[int, int], None]


class VehicleSession:
    """One vehicle of a client: its transfer state machine, profile, pending operations, progress."""

    def __init__(self, system: int, transfer: MissionClientTransfer) -> None:
        self.system = system
        self.transfer = transfer
        self.profile: AutopilotProfile = PX4
        self.future: Future | None = None
        self.progress: TransferProgressCallback | None = None
        self.command: dict | None = None
        self.tracker = ProgressTracker(system)
        self.watch: FlightWatch | None = None
        self.commands: tuple[int, ...] = ()  # MAV_CMDs of the last mission uploaded (FlightWatch)
        self.capacity: tuple[int, str] | None = None  # last "Only N items are supported" (N, text)
        self.retry: tuple[float, Callable[[], None]] | None = None  # (when, what): a count retried
