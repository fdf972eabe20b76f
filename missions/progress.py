"""Following a mission: MISSION_CURRENT, MISSION_ITEM_REACHED and HEARTBEAT into progress and an end.

:class:`ProgressTracker` holds one vehicle's progress, as planned item indices (the caller maps
ArduPilot's home at seq 0 away), and resolves the futures of whoever follows the mission:

* finished = MISSION_CURRENT ``mission_state`` COMPLETE (5); or, for autopilots that do not send a
  state (0: PX4 v1.15), the last item reached (MAVSDK's rule); or the last item was current while the
  vehicle was armed and then it disarmed (``landed``): ArduCopter 4.5.7 ends a mission whose last item is
  NAV_LAND with no MISSION_ITEM_REACHED for it and no COMPLETE, and right after the disarm resets the
  mission to its first item (MISSION_CURRENT seq 1, state ACTIVE; recorded in
  ``ardupilot-copter-4.5.7-wire.md``, "A mission that ends with NAV_LAND"). So the item that counts is
  the furthest one current since the vehicle armed, not the last MISSION_CURRENT: the reset comes before
  the HEARTBEAT that says disarmed. Choice: the furthest item rather than the last, which a mission with
  DO_JUMP going back would need; our missions have none;
* a MISSION_ITEM_REACHED with the seq of the one before is a repeat, not an event: PX4 v1.15.4 sends
  each one again about once a second for ~10 s (``px4-v1.15.4-sitl-wire.md``), and a repeat of the last
  mission's last item must not end the next mission's follower at once; an arming starts a new flight
  (``reached`` back to -1, the furthest item to the current one, ``landed`` cleared);
* a follower only accepts the end after it saw the mission run (state ACTIVE/PAUSED, or an item
  reached), so a COMPLETE left over from the previous flight does not end a new one at once;
* a vehicle that disarms before the end (landed elsewhere, crashed, failsafe) fails every follower
  with :class:`~missions.errors.MissionFlightError` naming the item and the last STATUSTEXT.

Not thread-safe by itself: the client calls it under its connection lock.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from missions.errors import MissionFlightError

__all__ = ["MissionProgress", "ProgressTracker"]



@dataclass(frozen=True)
class MissionProgress:
    """Where a vehicle is in its mission: planned item indices (ArduPilot's home not counted).

    ``current`` is the item being flown, ``reached`` the last item reached (-1: none yet), ``total`` the
    number of planned items, ``state`` MISSION_CURRENT.mission_state (0 unknown ... 5 complete),
    ``landed`` the vehicle disarmed after its last item was current (see the module docstring).
    """

    current: int
    reached: int
    total: int
    state: int
    landed: bool = False

    @property
    def finished(self) -> bool:
        return (self.state == mavlink.MISSION_STATE_COMPLETE or self.landed
                or (self.state == 0 and self.total > 0 and self.reached >= self.total - 1))


class _Follower:
    def __init__(self, callback: Callable[[MissionProgress], None] | None) -> None:
        self.future: Future = Future()
        self.callback = callback
        self.active = False
        self.last: MissionProgress | None = None


class ProgressTracker:
    """One vehicle's mission progress and the futures of its followers (see the module docstring)."""

    def __init__(self, system: int) -> None:
        self.system = system
        self.current, self.reached, self.total, self.state = 0, -1, 0, 0
        self.armed = False
        self.furthest = -1  # the furthest item current or reached since the vehicle armed
        self.landed = False  # disarmed after the last item was current (until the next arming)
        self._last_reached_seq = -1  # the last MISSION_ITEM_REACHED seen, kept across flights (repeats)
        self.last_text = ""
        self._followers: list[_Follower] = []

    @property
    def following(self) -> bool:
        """Someone follows the mission (a follower's future is pending)."""
        return bool(self._followers)

    def snapshot(self) -> MissionProgress:
        return MissionProgress(self.current, self.reached, self.total, self.state, self.landed)

    def follow(self, callback: Callable[[MissionProgress], None] | None = None) -> Future:
        """A future of the final progress; ``callback(progress)`` at every change until then."""
        f = _Follower(callback)
        self._followers.append(f)
        return f.future

    def on_mission_current(self, current: int, total: int, state: int) -> None:
        self.current, self.total, self.state = current, max(0, total), state
        if self.armed:
            self.furthest = max(self.furthest, current)
        self._update()

    def on_item_reached(self, seq: int) -> None:
        if seq == self._last_reached_seq:
            return  # a repeat (PX4 sends each about once a second for ~10 s), perhaps of the last flight's
        self._last_reached_seq = self.reached = seq
        if self.armed:
            self.furthest = max(self.furthest, seq)
        for f in self._followers:
            f.active = True
        self._update()

    def on_heartbeat(self, armed: bool) -> None:
        if armed and not self.armed:  # a new flight: what the last one reached no longer counts
            self.furthest, self.reached, self.landed = self.current, -1, False
        was_armed, self.armed = self.armed, armed
        if was_armed and not armed:
            self.landed = self.total > 0 and self.furthest >= self.total - 1
            self._update()
            self._disarmed()

    def on_text(self, text: str) -> None:
        self.last_text = text

    def fail_all(self, exc: Exception) -> None:
        for f in self._followers:
            if not f.future.done():
                f.future.set_exception(exc)
        self._followers.clear()

    def _update(self) -> None:
        snap = self.snapshot()
        for f in list(self._followers):
            if snap.state in (mavlink.MISSION_STATE_ACTIVE, mavlink.MISSION_STATE_PAUSED):
                f.active = True
            if snap != f.last and f.callback is not None:
                f.callback(snap)
            f.last = snap
            if f.active and snap.finished:
                self._followers.remove(f)
                f.future.set_result(snap)

    def _disarmed(self) -> None:
        snap = self.snapshot()
        if snap.finished:
            return
        why = f" (last message: {self.last_text})" if self.last_text else ""
        item = max(self.furthest, 0)
        for f in list(self._followers):
            if f.active:
                self._followers.remove(f)
                f.future.set_exception(MissionFlightError(
                    f"system {self.system} disarmed at mission item {item} before the end{why}"))
