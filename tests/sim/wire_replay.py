"""Replaying a recorded exchange against the simulator: a ground station over real UDP that keeps every
message it receives, and the comparison of what it received with what a recording shows.

A recording (``shared/reference/*-wire.md``) says what a real autopilot sent, in which order and with
which fields. :class:`WireRecorder` plays the ground station's side of the exchange against a started
swarm and keeps every message with the simulated time it arrived at (the last ``time_boot_ms`` the
vehicle sent, so that a test can speak of "about once a second" whatever the speed-up).
:func:`messages` turns what was received into the sequence a recording describes: the messages of the
watched types in arrival order, each reduced to the watched fields, a periodic message (HEARTBEAT,
MISSION_CURRENT ...) only where those fields changed. :func:`assert_sequence` compares that with the
recorded sequence message by message and prints both in full when they differ.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from sim_harness import connect

from tests.waiting import wait_until

__all__ = ["WireRecorder", "Received", "messages", "assert_sequence", "NAN", "Text", "armed"]

#: Streamed at a rate whatever happens: only a change of the watched fields is an event of the exchange.
PERIODIC = frozenset({"HEARTBEAT", "MISSION_CURRENT", "EXTENDED_SYS_STATE", "EKF_STATUS_REPORT", "SYS_STATUS",
                      "GPS_RAW_INT", "GLOBAL_POSITION_INT", "BATTERY_STATUS"})
_CLOCKS = ("ATTITUDE", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED")  # carry time_boot_ms (simulated)


def armed(m) -> bool:
    """HEARTBEAT's MAV_MODE_FLAG_SAFETY_ARMED (128)."""
    return bool(m.base_mode & 128)


#: fields computed from a message rather than read from it
DERIVED: dict[str, Callable] = {"armed": armed}


class _Nan:
    """Matches a NaN (NaN != NaN, so a recorded "param4 NaN comes back NaN" needs a matcher)."""

    def __eq__(self, other) -> bool:
        return isinstance(other, float) and math.isnan(other)

    def __repr__(self) -> str:
        return "NaN"


NAN = _Nan()


class Text:
    """Matches a STATUSTEXT whose text matches ``pattern`` in full (a recorded value that varies, such as
    a touchdown speed)."""

    def __init__(self, pattern: str) -> None:
        self.pattern = pattern

    def __eq__(self, other) -> bool:
        return isinstance(other, str) and re.fullmatch(self.pattern, other) is not None

    def __repr__(self) -> str:
        return f"Text({self.pattern!r})"


@dataclass(frozen=True)
class Received:
    """One message as the ground station got it: ``t_s`` the simulated time it arrived at."""

    msg: object
    t_s: float

    @property
    def type(self) -> str:
        return self.msg.get_type()


class WireRecorder:
    """A pymavlink ground station (sysid 255, compid 190) on vehicle ``i``'s GCS link that keeps every
    message it receives; every call is bounded in wall time."""

    def __init__(self, swarm, i: int = 0) -> None:
        self.swarm = swarm
        self.sysid = swarm.vehicle(i).sysid
        self.conn = connect(swarm, i)
        self.received: list[Received] = []
        self._sim_ms = 0
        self._heartbeat_wall = time.monotonic()

    def close(self) -> None:
        self.conn.close()

    # -- receiving -------------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """The vehicle's simulated time as last received."""
        return self._sim_ms / 1000.0

    def _read(self, timeout_s: float) -> Received | None:
        if time.monotonic() - self._heartbeat_wall > 1.0:  # stay a live peer of the link
            self.conn.mav.heartbeat_send(6, 8, 0, 0, 0)
            self._heartbeat_wall = time.monotonic()
        m = self.conn.recv_match(blocking=True, timeout=timeout_s)
        if m is None or m.get_type() == "BAD_DATA":
            return None
        if m.get_type() in _CLOCKS:
            self._sim_ms = max(self._sim_ms, m.time_boot_ms)
        r = Received(m, self.t_s)
        self.received.append(r)
        return r

    def wait(self, kind: str | Sequence[str], where: Callable | None = None, timeout_s: float = 20.0):
        """Receive until a message of ``kind`` satisfying ``where`` arrives (returned), or None after
        ``timeout_s`` wall seconds; everything received on the way is kept."""
        kinds = {kind} if isinstance(kind, str) else set(kind)

        def next_match():
            r = self._read(0.1)
            return r.msg if r is not None and r.type in kinds and (where is None or where(r.msg)) else None

        return wait_until(next_match, timeout_s, interval_s=0)

    def wait_sim(self, seconds: float, timeout_s: float = 20.0) -> bool:
        """Receive until ``seconds`` of simulated time have passed (False if ``timeout_s`` passes first)."""
        until = self.t_s + seconds

        def passed() -> bool:
            self._read(0.05)
            return self.t_s >= until

        return wait_until(passed, timeout_s, interval_s=0)

    def mark(self) -> int:
        """Where the next message will be kept: the start of a part of the exchange."""
        return len(self.received)

    def since(self, mark: int) -> list[Received]:
        return self.received[mark:]

    # -- the ground station's side -----------------------------------------------------------------
    def command(self, cmd: int, *params: float, timeout_s: float = 10.0):
        """COMMAND_LONG to the vehicle; its COMMAND_ACK."""
        p = (list(params) + [0.0] * 7)[:7]
        self.conn.mav.command_long_send(self.sysid, 1, cmd, 0, *p)
        return self.wait("COMMAND_ACK", lambda m: m.command == cmd, timeout_s)

    def upload(self, items, mission_type: int = 0, timeout_s: float = 20.0):
        """Upload MISSION_ITEM_INT ``items`` as a ground station does (each when asked for); the final
        MISSION_ACK."""
        self.conn.mav.mission_count_send(self.sysid, 1, len(items), mission_type)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            m = self.wait(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], timeout_s=end - time.monotonic())
            if m is None or m.get_type() == "MISSION_ACK":
                return m
            it = items[m.seq]
            self.conn.mav.mission_item_int_send(self.sysid, 1, m.seq, it.frame, it.command, it.current,
                                                it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                                                it.x, it.y, it.z, mission_type)
        return None

    def download(self, mission_type: int = 0, timeout_s: float = 20.0) -> list | None:
        """Download with MISSION_REQUEST_INT, as our client does; the MISSION_ITEM_INTs (None if cut)."""
        self.conn.mav.mission_request_list_send(self.sysid, 1, mission_type)
        count = self.wait("MISSION_COUNT", lambda m: m.mission_type == mission_type, timeout_s)
        if count is None:
            return None
        out = []
        for seq in range(count.count):
            self.conn.mav.mission_request_int_send(self.sysid, 1, seq, mission_type)
            m = self.wait("MISSION_ITEM_INT", lambda m, s=seq: m.seq == s, timeout_s)
            if m is None:
                return None
            out.append(m)
        self.conn.mav.mission_ack_send(self.sysid, 1, 0, mission_type)
        return out


def _value(m, field: str):
    return DERIVED[field](m) if field in DERIVED else getattr(m, field)


def messages(received: Iterable[Received], fields: dict[str, Sequence[str]]) -> list[tuple[str, dict]]:
    """The received messages of the types in ``fields`` in arrival order, each as ``(type, {field:
    value})`` for its watched fields; a periodic message only where they changed since the last one of
    its type."""
    out: list[tuple[str, dict]] = []
    last: dict[str, dict] = {}
    for r in received:
        watched = fields.get(r.type)
        if watched is None:
            continue
        values = {f: _value(r.msg, f) for f in watched}
        if r.type in PERIODIC:
            if last.get(r.type) == values:
                continue
            last[r.type] = values
        out.append((r.type, values))
    return out


def assert_sequence(got: Sequence[tuple[str, dict]], recorded: Sequence[tuple[str, dict]], source: str) -> None:
    """``got`` is the ``recorded`` sequence, message by message (a value may be a matcher: :data:`NAN`,
    :class:`Text`)."""
    same = len(got) == len(recorded) and all(
        g_type == r_type and all(r_values[k] == g_values[k] for k in r_values)
        for (g_type, g_values), (r_type, r_values) in zip(got, recorded, strict=True))
    if not same:
        lines = [f"not as recorded ({source}):", "  received:"] + [f"    {g}" for g in got] + \
            ["  recorded:"] + [f"    {r}" for r in recorded]
        raise AssertionError("\n".join(lines))
