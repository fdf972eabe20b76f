"""The run's timetable as the core keeps it: :class:`Timetable`, its :class:`Phase` and the
:class:`Reason` it is logged with.

The rules it is planned by are :mod:`fleet.dispatch.timetable` (``fly_on_paper``); who plans, uploads
and starts its legs is :mod:`fleet.dispatch.departures`. This object owns what that needs to remember
between ticks: the entries (one :class:`~fleet.dispatch.timetable.Planned` per operation), the measured
link times, which leg each vehicle has on board or is uploading, what could not be planned, whether
the entries must be planned again (``dirty``), the epoch (``epoch_s``: the first take-offs) and the
round being planned over several loop turns. Its methods keep the entries consistent with the drones'
queues in the store and with the airspace (an entry dropped ends its intent). Times are seconds on
the dispatcher's clock.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable
from dataclasses import dataclass

from fleet.dispatch.run_state import RunState
from fleet.dispatch.store import ENDED
from fleet.dispatch.timetable import Key, LinkTimes, Planned, release_s
from missions.items import MissionItem

__all__ = ["Timetable", "Phase", "Reason", "UploadUnderWay", "LoadedLeg"]


class Phase(enum.Enum):
    """Where the run's timetable is (:mod:`fleet.dispatch.departures` has the warm-up's steps)."""

    OFF = "off"  #: no timetable: every leg first come, first served (``options.timetable`` False)
    NEW = "new"  #: not planned yet: waiting for every vehicle to be heard
    WARMUP = "warmup"  #: each drone's first leg planned and being uploaded, none started
    EPOCH = "epoch"  #: the first legs shifted by the uploads' time and started
    RUNNING = "running"  #: the rest planned with the measured link times, re-planned as queues change


class Reason(enum.Enum):
    """Why a ``timetable`` event was logged (its ``reason`` field, the value)."""

    EPOCH = "epoch"  #: the whole run planned after the first take-offs: the plan the flight is compared with
    REPLANNED = "replanned"  #: the queues changed and what no longer fitted was planned again


@dataclass(frozen=True)
class UploadUnderWay:
    """A timetabled leg being uploaded ahead: ``key``, issued at ``issued_s``, over ``round_trips`` link
    round trips (``mission_round_trips`` of them its mission's alone; :func:`~fleet.dispatch.timetable.round_trips`)."""

    key: Key
    issued_s: float
    round_trips: int
    mission_round_trips: int


@dataclass(frozen=True)
class LoadedLeg:
    """The last timetabled leg put on board a vehicle (``key``, its mission ``items``), until it takes
    off: an entry dropped and planned again the same finds its mission there."""

    key: Key
    items: tuple[MissionItem, ...]


class Timetable:
    """See the module docstring; ``run``: the run it plans; ``phase``: where it starts (:attr:`Phase.NEW`
    for a run by the timetable, :attr:`Phase.OFF` without)."""

    def __init__(self, run: RunState, phase: Phase) -> None:
        self.run = run
        self.phase = phase
        self.entries: dict[Key, Planned] = {}
        self.link = LinkTimes()
        self.onboard: dict[str, Key] = {}  # vehicle -> the timetabled leg on board, not flown yet
        self.loaded: dict[str, LoadedLeg] = {}
        self.uploading: dict[str, UploadUnderWay] = {}
        self.last_upload_s: dict[str, float] = {}  # vehicle -> seconds its last upload took
        self.unplannable: set[Key] = set()  # left to the first-come path until the queues change
        self.dirty = True  # something changed that the entries may not cover: plan again
        self.epoch_s = 0.0
        self.round: list[Planned] = []  # planned in the round under way (spread over loop turns)
        self.reason = Reason.REPLANNED

    @property
    def on(self) -> bool:
        """Whether the run flies by the timetable."""
        return self.phase is not Phase.OFF

    def forget(self, vehicle: str) -> None:
        """``vehicle`` is out: nothing of it is on board, loaded or uploading any more."""
        self.uploading.pop(vehicle, None)
        self.onboard.pop(vehicle, None)
        self.loaded.pop(vehicle, None)

    def took_off(self, entry: Planned) -> None:
        """``entry``'s leg is being started: it leaves the timetable and its mission is no longer waiting."""
        del self.entries[entry.key]
        self.onboard.pop(entry.vehicle, None)
        self.loaded.pop(entry.vehicle, None)

    def uploaded(self, vehicle: str, upload: UploadUnderWay, now_s: float) -> None:
        """``upload`` to ``vehicle`` was answered at ``now_s``: its time measured, its leg on board if it
        is still ``vehicle``'s entry."""
        self.link.add_upload(now_s - upload.issued_s, upload.round_trips, upload.mission_round_trips)
        self.last_upload_s[vehicle] = now_s - upload.issued_s
        entry = self.entries.get(upload.key)
        if entry is not None and entry.vehicle == vehicle:
            self.onboard[vehicle] = upload.key
            self.loaded[vehicle] = LoadedLeg(upload.key, entry.leg.items)

    def add(self, planned: Iterable[Planned]) -> None:
        """Planned entries in force; one whose mission is the one left on board keeps it there."""
        for entry in planned:
            self.entries[entry.key] = entry
            loaded = self.loaded.get(entry.vehicle)
            if loaded is not None and loaded.key == entry.key and loaded.items == entry.leg.items:
                self.onboard[entry.vehicle] = entry.key

    # ---- keeping the entries true -----------------------------------------------------------------------
    def drop(self, keys: Iterable[Key], now_s: float) -> None:
        """Drop the entries of ``keys``: their intents end (unless being flown), their legs are no longer
        on board for them, their drones no longer held for them; the rest is planned again."""
        run = self.run
        for key in list(keys):
            entry = self.entries.pop(key, None)
            if entry is None:
                continue
            flown = run.slots is not None and run.slots.intent_of.get(entry.vehicle) == entry.intent
            if entry.intent is not None and run.slots is not None and not flown:
                run.slots.air.end(entry.intent, now_s)
            if self.onboard.get(entry.vehicle) == key:
                del self.onboard[entry.vehicle]
            if entry.vehicle not in run.reserved:
                run.held.pop(entry.vehicle, None)  # it was held for this slot
        self.dirty = True

    def drop_all(self, now_s: float) -> None:
        """Every entry planned again (the world changed under them); nothing without a timetable."""
        if self.on:
            self.drop(list(self.entries), now_s)

    def queues_changed(self, now_s: float) -> None:
        """The drones' queues changed (a re-schedule, a lost or cancelled parcel): drop what no longer
        fits (:meth:`validate`); operations that could not be planned are tried again."""
        if not self.on:
            return
        self.validate(now_s)
        self.unplannable.clear()
        self.dirty = True

    def validate(self, now_s: float) -> None:
        """Drop the entries that no longer lead their drone's queue in order (an operation without one
        comes first: a re-flown leg, a re-schedule), and those whose parcel's previous leg lost its."""
        rows = self.run.store.operations()
        jobs = self.run.store.jobs()
        status = {(r.job, int(r.index)): r.status for r in rows}
        queues: dict[str, list[Key]] = {}
        for r in rows:
            if r.status == "pending" and r.drone is not None and jobs[r.job].status not in ENDED:
                queues.setdefault(r.drone, []).append((r.job, int(r.index)))
        keep: set[Key] = set()
        for vehicle, queue in queues.items():
            for key in queue:
                entry = self.entries.get(key)
                if entry is None or entry.vehicle != vehicle:
                    break
                keep.add(key)
        changed = True
        while changed:
            changed = False
            for key in list(keep):
                previous = (key[0], key[1] - 1)
                if key[1] > 0 and status.get(previous) == "pending" and previous not in keep:
                    keep.discard(key)
                    changed = True
        self.drop([key for key in self.entries if key not in keep], now_s)

    def shift(self, dt_s: float) -> None:
        """Every entry ``dt_s`` later (the first uploads took that long), its intent re-issued."""
        slots = self.run.slots
        for entry in self.entries.values():
            entry.earliest_s += dt_s
            entry.start_s += dt_s
            if entry.intent is not None and slots is not None and entry.leg.timeline is not None:
                slots.air.reissue(entry.intent, entry.leg.timeline, entry.start_s)

    # ---- reading ------------------------------------------------------------------------------------------
    def end_s(self, now_s: float) -> float:
        """When the timetable in force has every drone home: its last planned end, flights included (a
        flight not seen flying yet counted from ``now_s``)."""
        ends = [entry.end_s for entry in self.entries.values()]
        ends += [flight.began_s(otherwise_s=now_s) + flight.watch.leg.duration_s
                 for flight in self.run.flights.values()]
        return max(ends, default=now_s)

    def log(self, reason: Reason, now_s: float, planned: list[Planned]) -> None:
        """The ``timetable`` event: the timetable in force, and with :attr:`Reason.EPOCH` every leg's
        (take-off, release, end) from the epoch, the legs already started included."""
        ops = None
        if reason is Reason.EPOCH:
            epoch = self.epoch_s
            ops = {}
            for flight in self.run.flights.values():
                if flight.planned_takeoff_s is not None:
                    start = flight.planned_takeoff_s
                    leg = flight.watch.leg
                    ops[f"{flight.job}.{flight.index}"] = [start - epoch, start + release_s(leg) - epoch,
                                                           start + leg.duration_s - epoch]
            for entry in self.entries.values():
                ops[f"{entry.job}.{entry.index}"] = [entry.start_s - epoch, entry.release_s - epoch,
                                                     entry.end_s - epoch]
        self.run.store.log("timetable", now_s, reason=reason.value, epoch_s=self.epoch_s, end_s=self.end_s(now_s),
                           ops=ops, planned=len(planned), entries=len(self.entries),
                           holds_s=sum(entry.hold_s for entry in self.entries.values()),
                           upload_s=self.link.upload_s(), start_s=self.link.start_s())
