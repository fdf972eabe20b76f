"""Operational intents and their states, conflicts and reservations: the data the airspace hands out.

States (ASTM F3548 names): ``Accepted`` (reserved, not flying yet), ``Activated`` (the flight started),
and ``Ended`` (landed or cancelled). F3548 removes an intent when its flight ends (its API has no
``Ended`` state); we keep it with the state ``Ended`` so that ``intents.geojson`` is the run's record of
what was reserved, and ``ended_from`` says the F3548 state it was last shared in (``Accepted`` for a
flight cancelled before take-off, ``Activated`` for one that flew). ``version`` grows on
every change (the F3548 ``version``/``ovn`` role). An intent's volumes end as the vehicle passes them:
``passed`` counts the leading volumes that no longer reserve anything.

Transitions are pure: each returns a new :class:`OperationalIntent` (the intent is frozen), or raises
:class:`~fleet.airspace.errors.AirspaceError` when the current state does not allow it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import StrEnum

from fleet.airspace.errors import AirspaceError
from fleet.airspace.volumes import FlightTimelineLike, Volume4D

__all__ = ["IntentState", "OperationalIntent", "Conflict", "Reservation"]


class IntentState(StrEnum):
    ACCEPTED = "Accepted"
    ACTIVATED = "Activated"
    ENDED = "Ended"


@dataclass(frozen=True)
class OperationalIntent:
    """One flight's reservation: its volumes (in flight order), the timeline and take-off time they were
    made from (``start_s``, dispatcher clock seconds), the cruise altitude (ENU z, m) and the state."""

    intent_id: str
    vehicle: str
    start_s: float
    cruise_alt_m: float
    timeline: FlightTimelineLike = field(repr=False, compare=False)
    volumes: tuple[Volume4D, ...] = field(repr=False)
    state: IntentState = IntentState.ACCEPTED
    version: int = 1
    passed: int = 0
    priority: int = 0
    ended_from: IntentState | None = None

    @property
    def remaining(self) -> tuple[Volume4D, ...]:
        """The volumes still reserved: none once ended."""
        return () if self.state is IntentState.ENDED else self.volumes[self.passed:]

    @property
    def end_s(self) -> float:
        """When the last volume's time window closes (dispatcher clock seconds)."""
        return max(v.time_end_s for v in self.volumes)

    def activated(self) -> OperationalIntent:
        if self.state is not IntentState.ACCEPTED:
            raise AirspaceError(f"intent {self.intent_id}: cannot activate an intent that is {self.state.value}")
        return replace(self, state=IntentState.ACTIVATED, version=self.version + 1)

    def progressed(self, flown_s: float) -> OperationalIntent:
        """Ends the volumes the vehicle has left when it is ``flown_s`` seconds into its timeline."""
        if self.state is not IntentState.ACTIVATED:
            raise AirspaceError(f"intent {self.intent_id}: progress on an intent that is {self.state.value}")
        reached = self.start_s + flown_s
        passed = self.passed
        while passed < len(self.volumes) and self.volumes[passed].nominal_end_s <= reached:
            passed += 1
        return self if passed == self.passed else replace(self, passed=passed, version=self.version + 1)

    def ended(self) -> OperationalIntent:
        if self.state is IntentState.ENDED:
            raise AirspaceError(f"intent {self.intent_id}: already ended")
        return replace(self, state=IntentState.ENDED, version=self.version + 1, ended_from=self.state)

    def reissued(self, timeline: FlightTimelineLike, start_s: float, cruise_alt_m: float,
                 volumes: tuple[Volume4D, ...]) -> OperationalIntent:
        """The same intent over a new timeline (delayed or re-planned); its state is kept."""
        if self.state is IntentState.ENDED:
            raise AirspaceError(f"intent {self.intent_id}: cannot reissue an ended intent")
        return replace(self, timeline=timeline, start_s=start_s, cruise_alt_m=cruise_alt_m, volumes=volumes,
                       passed=0, version=self.version + 1)


@dataclass(frozen=True)
class Conflict:
    """A flight meets another intent: ``intent_id``/``vehicle`` are the other's, ``volumes`` the indices of
    the asking flight's volumes that conflict, ``other_volumes`` the other's (into its ``remaining``), and
    ``time_start_s``..``time_end_s`` the span of the overlapping time windows."""

    intent_id: str
    vehicle: str
    volumes: tuple[int, ...]
    other_volumes: tuple[int, ...]
    time_start_s: float
    time_end_s: float


@dataclass(frozen=True)
class Reservation:
    """What :meth:`Airspace.reserve` (or ``reissue``) granted. ``start_s`` is the take-off time (>= the
    asked ``earliest_s``; the difference is the ground hold), ``resolution`` one of ``"none"``,
    ``"altitude"``, ``"hold"``, ``"replan"`` (``"reissue"`` for a reissue); ``conflicts`` is empty except
    for a reissue, which is recorded as flown even if it conflicts (the vehicle is already committed) and
    reports what it meets so the caller can hold the others."""

    intent_id: str
    vehicle: str
    start_s: float
    cruise_alt_m: float
    timeline: FlightTimelineLike = field(repr=False, compare=False)
    resolution: str
    earliest_s: float | None = None
    conflicts: tuple[Conflict, ...] = ()

    @property
    def hold_s(self) -> float:
        """Seconds of ground hold: take-off time minus the asked earliest time (0 for a reissue)."""
        return 0.0 if self.earliest_s is None else max(0.0, self.start_s - self.earliest_s)
