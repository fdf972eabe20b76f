"""A MAVLink 2 connection for the mission client: pymavlink opens it, we route and pace it.

:class:`MavlinkConnection` takes pymavlink connection strings (``udpin:0.0.0.0:14540``,
``udpout:127.0.0.1:14580``, ``tcp:127.0.0.1:5760``, ``/dev/ttyACM0`` with ``baud``) and uses
``mavutil`` only to open the port; it packs and parses with its own ``pymavlink.dialects.v20.common``
codec, so fence and rally transfers keep their ``mission_type`` whatever ``MAVLINK20`` says.

Why not ``mavutil``'s own reading and writing: on a ``udpin`` port several vehicles talk to one socket
and ``mavutil`` sends every message to every client it has heard; we remember the address of each
system id and send to that one only, so one process can drive 100 vehicles on one port.

One reader thread per connection receives, calls every subscriber with ``(msg, now_s)`` and then every
ticker with ``now_s`` (about every 10 ms), all under one re-entrant lock that callers share
(:attr:`lock`): the state machines it drives are touched by one thread at a time. A GCS HEARTBEAT goes
out once a second (PX4 and ``udpout`` peers need to hear from us). Times are ``time.monotonic()``
seconds.

An exception in a subscriber or ticker does not end the reader thread silently: every failure handler
(:meth:`MavlinkConnection.on_failure`) is called with it at once, so that whoever waits on the
connection (the client's pending transfers) fails instead of waiting forever, and reading goes on.

Connection strings are checked before pymavlink sees them (a port outside 0..65535 is a
:class:`~missions.errors.MissionError`, exit code 2, not an OverflowError). With ``signing_key`` (32
bytes) every frame we send is MAVLink 2 signed (link id ``signing_link_id``, timestamps in 10 us since
2015 from the wall clock) and pymavlink drops incoming frames that are not correctly signed.
"""

from __future__ import annotations

import select
import threading
import time
from collections.abc import Callable

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from missions.errors import MissionConnectionError, MissionError

__all__ = ["MavlinkConnection", "SystemSeen"]

_UDP_MAX = 65535
_NETWORK_PREFIXES = ("udpin:", "udpout:", "udp:", "udpbcast:", "tcp:", "tcpin:")
_SIGNING_EPOCH_S = 1420070400  # 2015-01-01 00:00:00 UTC


def check_url(url: str) -> None:
    """Raise :class:`~missions.errors.MissionError` (exit 2) for a network connection string whose
    port is not an integer in 0..65535 (``udpin:127.0.0.1:99999``), before pymavlink overflows on it."""
    if not url.startswith(_NETWORK_PREFIXES):
        return
    _, _, address = url.partition(":")
    host, sep, port = address.rpartition(":")
    if not sep or not host:
        raise MissionError(f"connection {url!r}: expected HOST:PORT after {url.split(':')[0]}:")
    if not port.isdigit() or not 0 <= int(port) <= 65535:
        raise MissionError(f"connection {url!r}: port {port!r} is not in 0..65535")


class SystemSeen:
    """What we know of a system from its traffic: last HEARTBEAT (component 1) and address."""

    def __init__(self) -> None:
        self.heartbeat = None
        self.component = 1
        self.address = None
        self.last_s = 0.0


class MavlinkConnection:
    """One pymavlink port, MAVLink 2, a reader thread, per-system routing (see the module docstring)."""

    def __init__(self, url: str, *, source_system: int = 255, source_component: int = 190,
                 baud: int = 57600, heartbeat_period_s: float = 1.0, tick_s: float = 0.01,
                 signing_key: bytes | None = None, signing_link_id: int = 1) -> None:
        check_url(url)
        if signing_key is not None and len(signing_key) != 32:
            raise MissionError(f"a MAVLink signing key has 32 bytes, got {len(signing_key)}")
        try:
            self._port = mavutil.mavlink_connection(url, baud=baud, source_system=source_system,
                                                    source_component=source_component, autoreconnect=False)
        except (OSError, ValueError, OverflowError) as exc:
            raise MissionConnectionError(f"cannot open {url!r}: {exc}") from None
        self.url = url
        self.source_system = source_system
        self.source_component = source_component
        self._codec = mavlink.MAVLink(None, srcSystem=source_system, srcComponent=source_component)
        self._codec.robust_parsing = True
        if signing_key is not None:
            self._codec.signing.secret_key = bytes(signing_key)
            self._codec.signing.link_id = signing_link_id & 0xFF
            self._codec.signing.timestamp = int((time.time() - _SIGNING_EPOCH_S) * 100_000)
            self._codec.signing.sign_outgoing = True
        self._failure_handlers: list[Callable[[BaseException], None]] = []
        self._udp_server = isinstance(self._port, mavutil.mavudp) and self._port.udp_server
        self.lock = threading.RLock()
        self._send_lock = threading.Lock()
        self.systems: dict[int, SystemSeen] = {}
        self._subscribers: list[Callable[[object, float], None]] = []
        self._tickers: list[Callable[[float], None]] = []
        self._heartbeat_period_s = heartbeat_period_s
        self._tick_s = tick_s
        self._next_heartbeat_s = 0.0
        self._running = True
        self._heard = threading.Condition(self.lock)
        self._thread = threading.Thread(target=self._run, name=f"mavlink {url}", daemon=True)
        self._thread.start()

    # -- public -------------------------------------------------------------------------------
    def subscribe(self, callback: Callable[[object, float], None]) -> None:
        """Call ``callback(msg, now_s)`` for every decoded message (reader thread, lock held)."""
        with self.lock:
            self._subscribers.append(callback)

    def add_ticker(self, callback: Callable[[float], None]) -> None:
        """Call ``callback(now_s)`` after each read (reader thread, lock held)."""
        with self.lock:
            self._tickers.append(callback)

    def on_failure(self, callback: Callable[[BaseException], None]) -> None:
        """Call ``callback(exc)`` (reader thread, lock held) when a subscriber or ticker raises."""
        with self.lock:
            self._failure_handlers.append(callback)

    def unsubscribe(self, callback: Callable[[object, float], None]) -> None:
        """Stop calling ``callback`` (no error if it was not subscribed)."""
        with self.lock:
            if callback in self._subscribers:
                self._subscribers.remove(callback)

    def remove_ticker(self, callback: Callable[[float], None]) -> None:
        """Stop calling the ticker ``callback`` (no error if it was not added)."""
        with self.lock:
            if callback in self._tickers:
                self._tickers.remove(callback)

    def send(self, msg, system: int | None = None) -> None:
        """Pack with our ids and send, to ``system``'s address on a udpin port (else to all known)."""
        with self._send_lock:
            buf = msg.pack(self._codec)
            self._codec.seq = (self._codec.seq + 1) % 256
            try:
                if self._udp_server:
                    seen = self.systems.get(system) if system is not None else None
                    if seen is not None and seen.address is not None:
                        self._port.port.sendto(buf, seen.address)
                    else:
                        for addr in {s.address for s in self.systems.values() if s.address is not None}:
                            self._port.port.sendto(buf, addr)
                else:
                    self._port.write(buf)
            except OSError:
                pass  # a datagram that cannot leave is a lost datagram: the protocol retries

    def wait_heartbeat(self, system: int | None = None, timeout_s: float = 10.0) -> int:
        """Block until a HEARTBEAT from ``system`` (any autopilot if None) arrives; returns its id."""
        deadline = time.monotonic() + timeout_s
        with self._heard:
            while True:
                for sysid, seen in self.systems.items():
                    if seen.heartbeat is not None and (system is None or sysid == system):
                        return sysid
                left = deadline - time.monotonic()
                if left <= 0:
                    who = f"system {system}" if system is not None else "any vehicle"
                    raise MissionConnectionError(f"no HEARTBEAT from {who} on {self.url} in {timeout_s:g} s")
                self._heard.wait(min(left, 0.1))

    def close(self) -> None:
        """Stop the reader thread and close the port."""
        self._running = False
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)
        try:
            self._port.close()
        except OSError:
            pass

    # -- reader thread ------------------------------------------------------------------------
    def _read_available(self) -> list[tuple[bytes, object]]:
        chunks = []
        fd = self._port.fd if self._port.fd is not None else None
        if fd is not None:
            ready, _, _ = select.select([fd], [], [], self._tick_s)
            if not ready:
                return chunks
        for _ in range(1000):
            try:
                if self._udp_server:
                    data, addr = self._port.port.recvfrom(_UDP_MAX)
                else:
                    data, addr = self._port.recv(_UDP_MAX), None
            except (TimeoutError, BlockingIOError, InterruptedError):
                break
            except OSError:
                break
            if not data:
                break
            chunks.append((bytes(data), addr))
            if not self._udp_server and fd is None:
                break
        if fd is None and not chunks:
            time.sleep(self._tick_s)
        return chunks

    def _run(self) -> None:
        while self._running:
            try:
                chunks = self._read_available()
            except (OSError, ValueError):
                if not self._running:
                    return
                time.sleep(self._tick_s)
                continue
            now = time.monotonic()
            with self.lock:
                try:
                    self._process(chunks, now)
                except Exception as exc:  # noqa: BLE001 - reported to the waiters, who fail with it
                    for handler in list(self._failure_handlers):
                        handler(exc)

    def _process(self, chunks: list[tuple[bytes, object]], now: float) -> None:
        for data, addr in chunks:
            try:
                msgs = self._codec.parse_buffer(data) or []
            except mavlink.MAVError:
                continue
            for msg in msgs:
                self._dispatch(msg, addr, now)
        if now >= self._next_heartbeat_s and self._heartbeat_period_s > 0:
            self._next_heartbeat_s = now + self._heartbeat_period_s
            self.send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                                        mavlink.MAV_STATE_ACTIVE, 3))
        for tick in list(self._tickers):
            tick(now)

    def _dispatch(self, msg, addr, now: float) -> None:
        if msg.get_type() == "BAD_DATA":
            return
        sysid = msg.get_srcSystem()
        seen = self.systems.get(sysid)
        if seen is None:
            seen = self.systems[sysid] = SystemSeen()
        if addr is not None:
            seen.address = addr
        seen.last_s = now
        if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
            seen.heartbeat = msg
            self._heard.notify_all()
        for cb in list(self._subscribers):
            cb(msg, now)
