"""Cutting UDP datagrams into MAVLink frames and decoding them, never raising.

A datagram may hold several frames (PX4 packs a send cycle into one datagram; so do we). Each datagram
is parsed on its own, so a truncated frame cannot swallow the start of the next datagram. Garbage is
skipped byte by byte until a frame with a valid CRC is found.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

__all__ = ["FrameDecoder"]

_V1, _V2 = 0xFE, 0xFD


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
