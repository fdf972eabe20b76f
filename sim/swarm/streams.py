"""When each telemetry stream of each link is due, for all vehicles at once, and sending it.

For every streamed message there are two (n, links) arrays, one row per vehicle and one column per
link (0 GCS, 1 API, 2 the TCP link of the ArduPilot personality): the interval in seconds (0 = off)
and the next due time (simulated seconds). Each tick one comparison per message finds what is due.
All streams start at the same phase (PX4 sends a cycle's messages together; aligning the vehicles as
well makes each tick's batch one numpy call), so the links of a vehicle are due on the same tick and
each message is built once for all of them. The fast
builders of :mod:`sim.wire.telemetry_fast` fill whole columns of due vehicles with numpy and pack them
straight into payloads; other messages use the pymavlink builders of :mod:`sim.vehicle.telemetry`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from sim.vehicle.telemetry import DEFAULT_RATES_HZ, build_message
from sim.vehicle.vehicle import Vehicle
from sim.wire.telemetry_fast import FAST_BUILDERS, StreamFrame

__all__ = ["StreamClock"]


class StreamClock:
    """Stream intervals and due times of every (vehicle, link, message)."""

    def __init__(self, n: int, phase: np.ndarray, links: int = 2) -> None:
        self.names = list(DEFAULT_RATES_HZ)
        self.links = links
        self.interval = {k: np.full((n, links), 1.0 / hz) for k, hz in DEFAULT_RATES_HZ.items()}
        self.next_due = {k: np.repeat(np.asarray(phase, dtype=float)[:, None], links, axis=1) for k in self.names}
        self._soonest = {k: float(self.next_due[k].min()) for k in self.names}  # skip a name until then

    def set_interval(self, i: int, k: int, name: str, interval_s: float | None, now_s: float) -> None:
        """``interval_s`` seconds between messages (0: off; None: PX4's default); first one now."""
        if name not in self.interval:
            n = len(next(iter(self.interval.values())))
            self.interval[name] = np.zeros((n, self.links))
            self.next_due[name] = np.full((n, self.links), np.inf)
            self.names.append(name)
        if interval_s is None:
            rate = DEFAULT_RATES_HZ.get(name)
            interval_s = 1.0 / rate if rate else 0.0
        self.interval[name][i, k] = max(0.0, interval_s)
        self.next_due[name][i, k] = now_s if interval_s > 0 else np.inf
        self._soonest[name] = float(self.next_due[name].min())

    def rate_hz(self, i: int, k: int, name: str) -> float:
        iv = self.interval.get(name)
        return 0.0 if iv is None or iv[i, k] <= 0 else 1.0 / float(iv[i, k])

    def send_due(self, t: float, vehicles: Sequence[Vehicle], frame: Callable[[], StreamFrame],
                 on_error: Callable[[int, str, Exception], None]) -> None:
        """Send every message due at ``t`` (simulated s) on every link of ``vehicles``; ``frame()`` gives
        the arrays of this tick for the fast builders (called only when one of them is due). A builder
        that fails for a vehicle is reported as ``on_error(row, message name, exception)``; the other
        vehicles' messages still go out (a failed batch is rebuilt one vehicle at a time)."""
        soonest = self._soonest
        arrays: StreamFrame | None = None
        for name in self.names:
            if soonest[name] > t:
                continue
            due_at = self.next_due[name]
            iv = self.interval[name]
            rows, cols = np.nonzero(due_at <= t)
            due_at[rows, cols] = np.maximum(due_at[rows, cols] + iv[rows, cols], t)
            soonest[name] = float(due_at.min())
            fast = FAST_BUILDERS.get(name)
            if fast is not None:
                uniq = np.unique(rows)
                if arrays is None:
                    arrays = frame()
                try:
                    cls, payloads = fast(arrays, uniq)
                except Exception:  # noqa: BLE001 - one vehicle's bad state: rebuild one at a time
                    fast = None
                else:
                    where = dict(zip(uniq.tolist(), payloads, strict=True))
                    for i, k in zip(rows.tolist(), cols.tolist(), strict=True):
                        p = where[i]
                        if p is not None:
                            vehicles[i].links[k].send_payload(cls, p)
                    continue
            built: dict[int, object] = {}
            for i, k in zip(rows.tolist(), cols.tolist(), strict=True):
                try:
                    msg = built.get(i)
                    if msg is None and i not in built:
                        msg = built[i] = build_message(name, vehicles[i])
                    if msg is not None:
                        vehicles[i].links[k].send(msg)
                except Exception as exc:  # noqa: BLE001 - fault that vehicle, not the swarm
                    built[i] = None
                    on_error(i, name, exc)
