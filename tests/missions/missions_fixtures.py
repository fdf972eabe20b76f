"""Shared pieces of the missions tests: plans of every type, and an in-memory lossy link.

:class:`MemoryLink` connects a :class:`MissionClientTransfer` and a :class:`MissionTransferServer` on a
fake clock. Each message is packed by a real ``pymavlink`` MAVLink 2 encoder (so the source ids in the
header are real) and decoded on the other side after ``latency_s``; a seeded random generator drops or
duplicates messages in each direction. Time jumps from one event to the next, so a 30 %-loss upload of
1,000 items takes a fraction of a second of CPU.
"""

from __future__ import annotations

import random
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from missions.fence import circle_items, rally_point
from missions.items import MissionItem, renumber
from missions.transfer import MissionClientTransfer, MissionTransferServer
from planner.geo import to_e7

GCS_IDS = (255, 190)
VEHICLE_IDS = (1, 1)


def mission_plan(n: int, mission_type: int = 0) -> list[MissionItem]:
    """``n`` valid items of a type: waypoints, fence exclusion circles, or rally points."""
    items = []
    for i in range(n):
        lat, lon = 47.3977420 + 1e-5 * (i % 97), 8.5455940 + 1e-5 * (i // 97)
        if mission_type == 0:
            item = MissionItem.at(i, mavlink.MAV_CMD_NAV_WAYPOINT, lat, lon, 10.0 + i % 50,
                                  params=(0.0, 2.0, 0.0, float("nan")), current=int(i == 0))
        elif mission_type == 1:
            item = circle_items((to_e7(lat), to_e7(lon)), 5.0 + i % 7, inclusion=False)[0]
        else:
            item = rally_point(to_e7(lat), to_e7(lon), 30.0)
        items.append(item)
    return list(renumber(items, mission_type))


class MemoryLink:
    """Client and server on a fake clock, joined by a lossy in-memory MAVLink 2 link."""

    def __init__(self, client: MissionClientTransfer, server: MissionTransferServer, *,
                 loss_up: float = 0.0, loss_down: float = 0.0, duplicate: float = 0.0,
                 latency_s: float = 0.005, seed: int = 1) -> None:
        self.client, self.server = client, server
        self.loss_up, self.loss_down, self.duplicate = loss_up, loss_down, duplicate
        self.latency_s = latency_s
        self.rng = random.Random(seed)
        self.now = 0.0
        self._gcs = mavlink.MAVLink(None, *GCS_IDS)
        self._fc = mavlink.MAVLink(None, *VEHICLE_IDS)
        self._in_flight: list[tuple[float, str, object]] = []
        self.client_events: list = []
        self.server_events: list = []
        self.sent_to_server: list[str] = []
        self.sent_to_client: list[str] = []
        #: A hook that can decide to drop one message: f(direction, msg) -> True to drop.
        self.drop_if: Callable[[str, object], bool] | None = None

    def send(self, messages, direction: str) -> None:
        mav, loss = (self._gcs, self.loss_up) if direction == "up" else (self._fc, self.loss_down)
        log = self.sent_to_server if direction == "up" else self.sent_to_client
        for msg in messages:
            log.append(msg.get_type())
            if self.drop_if is not None and self.drop_if(direction, msg):
                continue
            copies = 2 if self.rng.random() < self.duplicate else 1
            buf = msg.pack(mav)
            for _ in range(copies):
                if self.rng.random() < loss:
                    continue
                decoded = mavlink.MAVLink(None).parse_buffer(buf)
                self._in_flight.append((self.now + self.latency_s, direction, decoded[0]))

    def _apply(self, step, direction_of_replies: str, events: list) -> None:
        events.extend(step.events)
        self.send(step.messages, direction_of_replies)

    def start(self, step) -> None:
        self._apply(step, "up", self.client_events)

    def run(self, max_s: float = 3600.0) -> list:
        """Run until the client is idle (or ``max_s`` of fake time); returns the client's events."""
        limit = self.now + max_s
        while self.client.busy and self.now < limit:
            self.advance()
        return self.client_events

    def run_for(self, seconds: float) -> None:
        limit = self.now + seconds
        while self.now < limit:
            self.advance(limit)

    def advance(self, limit: float | None = None) -> None:
        times = [t for t, _, _ in self._in_flight]
        for d in (self.client.next_deadline(), self.server.next_deadline()):
            if d is not None:
                times.append(d)
        nxt = min(times) if times else self.now + 0.1
        if limit is not None:
            nxt = min(nxt, limit)
        self.now = max(self.now, nxt)
        due = [m for m in self._in_flight if m[0] <= self.now]
        self._in_flight = [m for m in self._in_flight if m[0] > self.now]
        for _, direction, msg in due:
            if direction == "up":
                self._apply(self.server.handle(msg, self.now), "down", self.server_events)
            else:
                self._apply(self.client.handle(msg, self.now), "up", self.client_events)
        self._apply(self.server.poll(self.now), "down", self.server_events)
        self._apply(self.client.poll(self.now), "up", self.client_events)


def encode(msg, ids=GCS_IDS):
    """Pack with the given source ids and decode again, as a real link delivers a message."""
    return mavlink.MAVLink(None).parse_buffer(msg.pack(mavlink.MAVLink(None, *ids)))[0]
