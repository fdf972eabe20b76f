"""Cutting UDP datagrams into MAVLink frames and decoding them, never raising.

A datagram may hold several frames (PX4 packs a send cycle into one datagram; so do we). Each datagram
is parsed on its own, so a truncated frame cannot swallow the start of the next datagram. Garbage is
skipped byte by byte until a frame with a valid CRC is found.
"""

from __future__ import annotations

import hashlib
import struct

from pymavlink.dialects.v20 import common as mavlink

try:
    from fastcrc.crc16 import mcrf4xx as _mcrf4xx
except ImportError:  # pragma: no cover - pymavlink's own (slower) CRC
    def _mcrf4xx(data: bytes, crc: int) -> int:
        return mavlink.x25crc(data).crc

__all__ = ["FrameDecoder", "FrameEncoder"]

_HEADER = struct.Struct("<BBBBBBBHB")

_V1, _V2 = mavlink.PROTOCOL_MARKER_V1, mavlink.PROTOCOL_MARKER_V2


class FrameDecoder:
    """Decodes frames with pymavlink's common dialect; bad frames are counted and dropped."""

    def __init__(self) -> None:
        self._mav = mavlink.MAVLink(None)
        self.bad = 0

    def decode(self, data: bytes, accept=None) -> list[tuple[mavlink.MAVLink_message, bytes]]:
        """Messages of a datagram with their raw frames; ``accept(frame) -> bool`` filters (signing)."""
        out = []
        i, n = 0, len(data)
        while i < n:
            b = data[i]
            if b == _V2 and i + 10 <= n:
                end = i + 12 + data[i + 1] + (13 if data[i + 2] & 0x01 else 0)
            elif b == _V1 and i + 6 <= n:
                end = i + 8 + data[i + 1]
            else:
                i += 1
                continue
            if end > n:
                i += 1
                continue
            frame = data[i:end]
            try:
                msg = self._mav.decode(bytearray(frame))
            except Exception:  # noqa: BLE001 - any malformed frame is dropped, the link lives on
                self.bad += 1
                i += 1
                continue
            i = end
            if isinstance(msg, mavlink.MAVLink_unknown):
                continue
            if accept is not None and not accept(frame):
                continue
            out.append((msg, frame))
        return out


class FrameEncoder:
    """Packs messages into MAVLink 2 frames with this link's ids, sequence numbers and signature.

    Messages without array fields (all the streamed telemetry) take a short path: one ``struct``
    pack of the payload in wire order, trailing zeros trimmed, CRC-16/MCRF4XX with the message's
    ``crc_extra``, and on a signed link the 13-byte signature block (link id, timestamp,
    ``sha256(key + frame + link id + timestamp)[:6]``): the same bytes as pymavlink's ``pack``, at a
    third of the cost. Messages with arrays go through pymavlink.
    """

    def __init__(self, mav: mavlink.MAVLink) -> None:
        self.mav = mav

    def encode(self, msg) -> bytes:
        """One frame of a pymavlink message."""
        mav = self.mav
        cls = type(msg)
        if any(cls.array_lengths):
            frame = msg.pack(mav)
            mav.seq = (mav.seq + 1) & 0xFF
            return frame
        payload = getattr(msg, "_sim_payload", None)
        if payload is None:  # one message sent on both links is packed once
            payload = cls.unpacker.pack(*[getattr(msg, f) for f in cls.ordered_fieldnames]).rstrip(b"\0") or b"\0"
            msg._sim_payload = payload
        return self.frame(cls, payload)

    def encode_as(self, msg, component: int) -> bytes:
        """One frame of a pymavlink message from ``component`` of the system (the Remote ID's messages,
        :mod:`sim.vehicle.remote_id`, with array fields): pymavlink packs it once, and the payload it packed
        (trimmed, as MAVLink 2 sends it) is kept on the message for the vehicle's other links."""
        payload = getattr(msg, "_sim_payload", None)
        if payload is not None:
            return self.frame(type(msg), payload, component)
        mav = self.mav
        own = mav.srcComponent
        mav.srcComponent = component
        try:
            frame = msg.pack(mav)
        finally:
            mav.srcComponent = own
        mav.seq = (mav.seq + 1) & 0xFF
        msg._sim_payload = frame[10:10 + frame[1]]
        return frame

    def frame(self, cls, payload: bytes, component: int | None = None) -> bytes:
        """One frame of an already packed (and trimmed) payload of message class ``cls``."""
        mav = self.mav
        signing = mav.signing
        signed = signing.sign_outgoing
        mid = cls.id
        head = _HEADER.pack(0xFD, len(payload), 1 if signed else 0, 0, mav.seq, mav.srcSystem,
                            mav.srcComponent if component is None else component, mid & 0xFFFF, mid >> 16)
        mav.seq = (mav.seq + 1) & 0xFF
        crc = _mcrf4xx(head[1:] + payload + bytes((cls.crc_extra,)), 0xFFFF)
        frame = head + payload + struct.pack("<H", crc)
        if signed:
            tail = struct.pack("<BQ", signing.link_id, signing.timestamp)[:7]
            signing.timestamp += 1
            frame += tail + hashlib.sha256(signing.secret_key + frame + tail).digest()[:6]
        return frame
