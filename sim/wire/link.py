"""One MAVLink UDP endpoint of a vehicle, as PX4 SITL opens them.

A link binds a local port, streams to a fixed remote port from boot, and also answers (and streams to)
every address that has written to it in the last ``PEER_TTL_S`` seconds of wall time, so ``udpout``
clients (pymavlink, MAVSDK ``udpout://``) work. Replies to a request go only to its sender.

Frames queued during one tick are packed into as few datagrams as fit (at most ``MAX_DATAGRAM`` bytes),
one batch per destination, as PX4 packs a send cycle; the batch then passes through the link's faults.
"""

from __future__ import annotations

import random
import socket
import time

from pymavlink.dialects.v20 import common as mavlink

from sim.wire.faults import FaultyPipe, LinkFaults
from sim.wire.framing import FrameDecoder, FrameEncoder
from sim.wire.signing import SignatureVerifier, setup_outgoing

__all__ = ["Link", "PEER_TTL_S", "MAX_DATAGRAM"]

PEER_TTL_S = 10.0
MAX_DATAGRAM = 1400
_MAX_READS_PER_TICK = 2000

Address = tuple[str, int]


class Link:
    """A vehicle's UDP endpoint ``name`` ("gcs" or "api") bound to ``sock`` (non-blocking)."""

    def __init__(self, name: str, sock: socket.socket, remote: Address, sysid: int, faults: LinkFaults,
                 rng: random.Random, key: bytes | None = None, link_id: int = 0) -> None:
        self.name = name
        self.sock = sock
        self.remote = remote
        self.faults = faults
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=1)
        self.decoder = FrameDecoder()
        self.encoder = FrameEncoder(self.mav)
        self.verifier = SignatureVerifier(key) if key else None
        if key:
            setup_outgoing(self.mav, key, link_id)
        self.outbound = FaultyPipe(faults, rng)
        self.inbound = FaultyPipe(faults, rng)
        self.peers: dict[Address, float] = {}
        self._batches: dict[Address, list[bytes]] = {}
        self.sent_datagrams = 0
        self.send_errors = 0
        self.received_messages = 0
        self.owner = None  # the Vehicle, set by the swarm
        self.dirty: set | None = None  # the swarm's set of links with something to flush

    @property
    def port(self) -> int:
        return self.sock.getsockname()[1]

    def destinations(self) -> list[Address]:
        if not self.peers:
            return [self.remote]
        now = time.monotonic()
        out = [self.remote]
        for addr, seen in list(self.peers.items()):
            if now - seen > PEER_TTL_S:
                del self.peers[addr]
            elif addr != self.remote:
                out.append(addr)
        return out

    def send(self, msg, to: Address | None = None, component: int | None = None) -> None:
        """Queue a message: to one address, or (``to`` None) to the remote and every live peer; from
        ``component`` of the vehicle's system (None: the autopilot, 1)."""
        frame = self.encoder.encode(msg) if component is None else self.encoder.encode_as(msg, component)
        for dest in ([to] if to is not None else self.destinations()):
            self._batches.setdefault(dest, []).append(frame)
        if self.dirty is not None:
            self.dirty.add(self)

    def send_payload(self, cls, payload: bytes, to: Address | None = None) -> None:
        """Queue a message given as its class and packed payload (the fast telemetry path)."""
        frame = self.encoder.frame(cls, payload)
        for dest in ([to] if to is not None else self.destinations()):
            self._batches.setdefault(dest, []).append(frame)
        if self.dirty is not None:
            self.dirty.add(self)

    def flush(self, t_s: float) -> None:
        """Pack this tick's frames into datagrams, pass them through the faults, send what is due."""
        direct = not self.faults.active and not self.outbound.pending
        for dest, frames in self._batches.items():
            data = b"".join(frames)
            if len(data) <= MAX_DATAGRAM:
                self._out(t_s, dest, data, direct)
                continue
            buf = b""
            for f in frames:
                if buf and len(buf) + len(f) > MAX_DATAGRAM:
                    self._out(t_s, dest, buf, direct)
                    buf = b""
                buf += f
            if buf:
                self._out(t_s, dest, buf, direct)
        self._batches.clear()
        if direct:
            return
        self.outbound.flush_held(t_s)
        for dest, data in self.outbound.due(t_s):
            self._sendto(data, dest)

    def _out(self, t_s: float, dest: Address, data: bytes, direct: bool) -> None:
        if direct:
            self._sendto(data, dest)
        else:
            self.outbound.push(t_s, (dest, data), key=dest)

    def _sendto(self, data: bytes, dest: Address) -> None:
        try:
            self.sock.sendto(data, dest)
            self.sent_datagrams += 1
        except OSError:
            self.send_errors += 1

    def read_socket(self, t_s: float) -> None:
        """Move every datagram waiting on the socket into the inbound fault pipe."""
        for _ in range(_MAX_READS_PER_TICK):
            try:
                data, addr = self.sock.recvfrom(65535)
            except BlockingIOError:
                return
            except OSError:  # ICMP port unreachable from an earlier send, and the like
                continue
            self.inbound.push(t_s, (addr, data), key=addr)

    @property
    def idle(self) -> bool:
        """Nothing queued to send, nothing in flight outbound."""
        return not self._batches and not self.outbound.pending

    def receive(self, t_s: float) -> list[tuple[object, Address]]:
        """Messages whose datagrams the faults let through by ``t_s``, each with its sender address."""
        out = []
        self.inbound.flush_held(t_s)
        accept = self.verifier.accept if self.verifier is not None else None
        for addr, data in self.inbound.due(t_s):
            msgs = self.decoder.decode(data, accept)
            if msgs:
                self.peers[addr] = time.monotonic()
            for msg, _frame in msgs:
                out.append((msg, addr))
        self.received_messages += len(out)
        return out

    def close(self) -> None:
        self.sock.close()
