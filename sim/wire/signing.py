"""MAVLink 2 message signing, receiver side done by the book.

With a key, a link accepts only frames whose signature is correct *and* whose timestamp is newer than
the last accepted one of the same stream ``(link_id, sysid, compid)``; a new stream may be at most one
minute (6,000,000 units of 10 us) behind the local clock. Unlike pymavlink's ``check_signature``, the
signature is verified **before** the stream timestamp is updated, so a forged frame with a far-future
timestamp cannot lock out the genuine sender. Unsigned and badly signed frames are dropped (no
exceptions, not even RADIO_STATUS: the simulator has no radio).

Outgoing frames are signed by pymavlink (``MAVLink.signing``) with a timestamp that starts at the wall
clock and never goes back. Timestamps: 10 microsecond units since 2015-01-01 00:00:00 UTC.
"""

from __future__ import annotations

import hashlib
import struct
import time
from pathlib import Path

from sim.errors import SimConfigError

__all__ = ["SignatureVerifier", "signing_timestamp", "load_key", "key_from_passphrase", "setup_outgoing"]

EPOCH_2015 = 1420070400
_NEW_STREAM_SLACK = 6_000_000  # one minute in 10 us units


def signing_timestamp(unix_s: float | None = None) -> int:
    """The MAVLink signing timestamp (10 us units since 2015) of a Unix time (default: now)."""
    t = time.time() if unix_s is None else unix_s
    return int((t - EPOCH_2015) * 100_000)


def key_from_passphrase(passphrase: str) -> bytes:
    """The 32-byte key MAVProxy's ``signing setup PASSPHRASE`` derives: sha256 of the text."""
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def load_key(path: str | Path) -> bytes:
    """Read a signing key file: 32 raw bytes, 64 hex digits, or a passphrase line (sha256 of it)."""
    data = Path(path).read_bytes()
    if len(data) == 32:
        return data
    text = data.decode("utf-8", errors="strict").strip() if data else ""
    if not text:
        raise SimConfigError(f"{path}: empty signing key file")
    try:
        raw = bytes.fromhex(text)
        if len(raw) == 32:
            return raw
    except ValueError:
        pass
    return key_from_passphrase(text)


class SignatureVerifier:
    """Accept-or-drop decisions for the frames of one link (verify first, then trust the timestamp)."""

    def __init__(self, key: bytes) -> None:
        if len(key) != 32:
            raise SimConfigError(f"a MAVLink signing key has 32 bytes, got {len(key)}")
        self.key = bytes(key)
        self.streams: dict[tuple[int, int, int], int] = {}
        self.accepted = 0
        self.rejected = 0

    def accept(self, frame: bytes | bytearray, now_ts: int | None = None) -> bool:
        """True if ``frame`` (one whole MAVLink 2 frame) is correctly signed and fresh."""
        ok = self._check(frame, signing_timestamp() if now_ts is None else now_ts)
        if ok:
            self.accepted += 1
        else:
            self.rejected += 1
        return ok

    def _check(self, frame: bytes | bytearray, now_ts: int) -> bool:
        if len(frame) < 12 + 13 or frame[0] != 0xFD or not frame[2] & 0x01:
            return False
        sig = hashlib.sha256(self.key + bytes(frame[:-6])).digest()[:6]
        if sig != bytes(frame[-6:]):
            return False
        link_id = frame[-13]
        lo, hi = struct.unpack("<IH", bytes(frame[-12:-6]))
        ts = lo | (hi << 32)
        stream = (link_id, frame[5], frame[6])
        last = self.streams.get(stream)
        if last is not None:
            if ts <= last:
                return False
        elif ts + _NEW_STREAM_SLACK < now_ts:
            return False
        self.streams[stream] = ts
        return True


def setup_outgoing(mav, key: bytes, link_id: int) -> None:
    """Make a pymavlink ``MAVLink`` encoder sign every frame it packs with ``key``."""
    mav.signing.secret_key = bytes(key)
    mav.signing.link_id = link_id & 0xFF
    mav.signing.timestamp = signing_timestamp()
    mav.signing.sign_outgoing = True
