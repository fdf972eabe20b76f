"""The WebSocket's feed: one collector for every subscriber, sending the fleet's changes.

Every ``period_s`` (0.5 s: vehicle positions at 2 Hz) :class:`LiveFeed` reads the vehicles and the store
events since the last turn (in a worker thread: the reads take locks) and puts one frame on every
subscriber's queue. Frames (JSON):

* ``{"type": "vehicles", "full": true, "t_s", "vehicles": [...]}``: every vehicle, each with all its
  fields; the first frame a subscriber gets, and again whenever its queue overflowed (it lost frames,
  so the changes after them would not apply);
* ``{"type": "vehicles", "full": false, "t_s", "vehicles": [...], "removed": [id, ...]}``: each turn
  after, only the vehicles that changed since the turn before, each as ``{"id", <its changed fields>}``,
  and the ids of vehicles gone. An unchanged vehicle is not resent; a turn with no change is a frame of
  a few dozen bytes that still moves the page's clock (``t_s``, seconds on the vehicles' clock);
* ``{"type": "event", ...}`` for each store event, and ``{"type": "alert", ...}`` for those of
  :data:`~skyrelay.service.operations.ALERT_KINDS`.

What counts as a change is judged on the values rounded as sent (:func:`rounded`): positions to 0.1 m
(ENU ``x``, ``y``, ``z``; ``alt_m``) and 1e-6 degree (``lat``, ``lon``: 0.11 m), heading to 1 degree,
battery to 1 %, velocity to 0.1 m/s. Finer than the page can draw at city scale, coarse enough that a
drone at rest (whose telemetry still jitters in the last digits) is not resent. The telemetry's own
time (``time_s``, :data:`VOLATILE`) moves with every report, so it alone is no change: it is sent
with a vehicle's other changes (and in every full frame), else the frame's ``t_s`` stands for it.

A subscriber that does not keep up loses its oldest frames, never the service's time; it then gets a
full frame instead of the changes.
"""

from __future__ import annotations

import asyncio
import contextlib
from typing import Any

from skyrelay.service.operations import ALERT_KINDS

__all__ = ["LiveFeed", "rounded", "vehicle_changes"]

#: decimals each numeric field of a vehicle is sent with (see the module docstring)
DECIMALS = {"x": 1, "y": 1, "z": 1, "alt_m": 1, "lat": 6, "lon": 6, "heading_deg": 0, "battery_pct": 0,
            "velocity_mps": 1}
#: fields that change with every report: sent with a vehicle's other changes, never a change alone
VOLATILE = frozenset({"time_s"})


def rounded(vehicle: dict[str, Any]) -> dict[str, Any]:
    """``vehicle`` (one item of :meth:`Operations.vehicles`) with its numbers rounded as sent."""
    out = dict(vehicle)
    for field, decimals in DECIMALS.items():
        value = out.get(field)
        if isinstance(value, float):
            out[field] = _round(value, decimals)
        elif isinstance(value, list):
            out[field] = [_round(v, decimals) if isinstance(v, float) else v for v in value]
    return out


def _round(value: float, decimals: int) -> float:
    return round(value, decimals) if decimals else float(round(value))


def vehicle_changes(before: dict[str, dict[str, Any]], after: dict[str, dict[str, Any]]
                    ) -> tuple[list[dict[str, Any]], list[str]]:
    """(changed, removed) from ``before`` to ``after`` (id -> rounded vehicle): each changed vehicle as
    ``{"id", <the fields that differ>}`` (a new vehicle with all its fields), and the ids gone. A
    vehicle whose only differences are in :data:`VOLATILE` fields is unchanged.

    >>> vehicle_changes({"d1": {"id": "d1", "x": 1.0, "y": 2.0}}, {"d1": {"id": "d1", "x": 1.5, "y": 2.0}})
    ([{'id': 'd1', 'x': 1.5}], [])
    """
    changed = []
    for vid, v in after.items():
        old = before.get(vid)
        if old is None:
            changed.append(v)
            continue
        diff = {k: value for k, value in v.items() if k not in old or old[k] != value}
        if diff.keys() - VOLATILE:
            changed.append({"id": vid, **diff})
    return changed, [vid for vid in before if vid not in after]


class LiveFeed:
    """See the module docstring. ``ops`` needs ``now_s()``, ``vehicles()`` and ``events_after(seq)``
    (:class:`~skyrelay.service.operations.Operations` has them)."""

    def __init__(self, ops: Any, period_s: float = 0.5, queue_frames: int = 64) -> None:
        self.ops, self.period_s, self.queue_frames = ops, period_s, queue_frames
        self.subscribers: set[asyncio.Queue] = set()
        self._seq = 0
        self._task: asyncio.Task | None = None
        self.recent: list[dict[str, Any]] = []  # the last events, for a new subscriber
        self.state: dict[str, dict[str, Any]] = {}  # id -> rounded vehicle, as last sent; changed on the loop only
        self.t_s: float | None = None

    def start(self) -> None:
        self._seq = 0
        self._task = asyncio.get_running_loop().create_task(self._run())

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task

    def snapshot(self) -> dict[str, Any]:
        """The full frame of the fleet as last sent."""
        return {"type": "vehicles", "full": True, "t_s": self.t_s, "vehicles": list(self.state.values())}

    def subscribe(self) -> asyncio.Queue:
        """A new subscriber's queue: the full frame first (once the feed has read the fleet), then the
        recent events, then every frame after."""
        q: asyncio.Queue = asyncio.Queue(self.queue_frames)
        if self.t_s is not None:
            q.put_nowait(self.snapshot())
        for e in self.recent[-(self.queue_frames - 1):]:
            q.put_nowait(e)
        self.subscribers.add(q)
        return q

    def unsubscribe(self, q: asyncio.Queue) -> None:
        self.subscribers.discard(q)

    def _collect(self) -> tuple[float, dict[str, dict[str, Any]], list[dict[str, Any]]]:
        """(t_s, the fleet rounded, the events since the last turn as frames); in a worker thread."""
        t_s = self.ops.now_s()
        fleet = {v["id"]: rounded(v) for v in self.ops.vehicles()}
        events = self.ops.events_after(self._seq)
        if events:
            self._seq = events[-1]["seq"]
        return t_s, fleet, [{"type": "alert" if e["kind"] in ALERT_KINDS else "event", **e} for e in events]

    def _publish(self, t_s: float, fleet: dict[str, dict[str, Any]], events: list[dict[str, Any]]) -> None:
        """On the loop: the changes since the last turn to every subscriber, then the events."""
        first = self.t_s is None
        changed, removed = vehicle_changes(self.state, fleet)
        self.state, self.t_s = fleet, t_s
        self.recent = (self.recent + events)[-40:]
        frame = self.snapshot() if first else {"type": "vehicles", "full": False, "t_s": t_s,
                                               "vehicles": changed, "removed": removed}
        for q in list(self.subscribers):
            if q.qsize() + 1 + len(events) > self.queue_frames:
                # behind: frames it has not read are dropped, so it starts again from a full frame
                while not q.empty():
                    q.get_nowait()
                q.put_nowait(self.snapshot())
                events_kept = events[-(self.queue_frames - 1):]
            else:
                q.put_nowait(frame)
                events_kept = events
            for e in events_kept:
                q.put_nowait(e)

    async def _run(self) -> None:
        while True:
            try:
                collected = await asyncio.to_thread(self._collect)
            except Exception:  # noqa: BLE001 - a failed read (the run closing) costs one turn, not the feed
                collected = None
            if collected is not None:
                self._publish(*collected)
            await asyncio.sleep(self.period_s)
