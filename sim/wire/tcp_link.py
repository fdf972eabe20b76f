"""A vehicle's MAVLink TCP server, as ArduPilot SITL opens SERIAL0 on TCP 5760 + 10 i.

The link listens on ``host:port`` and serves one ground station at a time (a new connection replaces
the old one, as SITL's TCP driver does); nothing is sent before a client connects. It behaves like a
:class:`~sim.wire.link.Link` otherwise (faults, signing, streams): the byte stream is cut into whole
MAVLink frames before decoding (a frame split over two reads waits for its end), and the frames
queued in one tick go out in one ``send``.
"""

from __future__ import annotations

import selectors
import socket

from pymavlink.dialects.v20 import common as mavlink

from sim.wire.link import Address, Link

__all__ = ["TcpLink"]

_V1, _V2 = mavlink.PROTOCOL_MARKER_V1, mavlink.PROTOCOL_MARKER_V2
_MAX_BUFFER = 1 << 20
_SEND_TIMEOUT_S = 0.5


def split_frames(buf: bytes) -> tuple[bytes, bytes]:
    """``buf`` -> (whole frames and any garbage before them, the incomplete frame at the end)."""
    i, n = 0, len(buf)
    last = 0
    while i < n:
        b = buf[i]
        if b == _V2 and i + 3 <= n:
            end = i + 12 + buf[i + 1] + (13 if buf[i + 2] & 0x01 else 0)
        elif b == _V1 and i + 2 <= n:
            end = i + 8 + buf[i + 1]
        elif b in (_V1, _V2):
            break  # a header cut short
        else:
            i += 1
            last = i
            continue
        if end > n:
            break
        i = last = end
    return buf[:last], buf[last:]


class TcpLink(Link):
    """The TCP link ``name`` of a vehicle: a listening socket and at most one client."""

    def __init__(self, name: str, listener: socket.socket, selector: selectors.BaseSelector, sysid: int,
                 faults, rng, key: bytes | None = None, link_id: int = 0) -> None:
        super().__init__(name, listener, ("0.0.0.0", 0), sysid, faults, rng, key, link_id)
        self.selector = selector
        self.conn: socket.socket | None = None
        self._stream = b""
        selector.register(listener, selectors.EVENT_READ, self._accept)

    @property
    def port(self) -> int:
        return self.sock.getsockname()[1]

    def destinations(self) -> list[Address]:
        return [self.remote] if self.conn is not None else []

    def _accept(self) -> None:
        try:
            conn, addr = self.sock.accept()
        except (BlockingIOError, OSError):
            return
        self._drop()
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.conn, self.remote, self._stream = conn, addr, b""
        self.selector.register(conn, selectors.EVENT_READ, (self.owner, self))

    def _drop(self) -> None:
        if self.conn is None:
            return
        try:
            self.selector.unregister(self.conn)
        except (KeyError, ValueError):
            pass
        self.conn.close()
        self.conn, self._stream = None, b""

    def read_socket(self, t_s: float) -> None:
        if self.conn is None:
            return
        try:
            data = self.conn.recv(65536)
        except BlockingIOError:
            return
        except OSError:
            data = b""
        if not data:
            self._drop()
            return
        frames, self._stream = split_frames(self._stream + data)
        if len(self._stream) > _MAX_BUFFER:
            self._stream = b""
        if frames:
            self.inbound.push(t_s, (self.remote, frames), key=self.remote)

    def _sendto(self, data: bytes, dest: Address) -> None:
        if self.conn is None or dest != self.remote:
            return
        try:
            self.conn.settimeout(_SEND_TIMEOUT_S)
            self.conn.sendall(data)
            self.conn.setblocking(False)
            self.sent_datagrams += 1
        except OSError:  # the client went away, or stopped reading: let it reconnect
            self.send_errors += 1
            self._drop()

    def close(self) -> None:
        self._drop()
        try:
            self.selector.unregister(self.sock)
        except (KeyError, ValueError):
            pass
        self.sock.close()
