"""MAVLink 2 signing: with a key, unsigned or badly signed frames are ignored, signed ones obeyed,
replays refused, and a forged far-future timestamp does not lock out the genuine sender."""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink
from sim_harness import NET_SPEEDUP, connect, recv

from sim.wire import SignatureVerifier, key_from_passphrase, signing_timestamp

KEY = key_from_passphrase("skyrelay test key")


def test_unsigned_arm_is_ignored_and_signed_arm_accepted(swarms):
    s = swarms(1, signing_key=KEY, speedup=NET_SPEEDUP).start()
    plain = connect(s)
    plain.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    assert recv(plain, "COMMAND_ACK", 1.5) is None
    assert not s.state(0)["armed"]
    wrong = connect(s)
    wrong.setup_signing(key_from_passphrase("not the key"), sign_outgoing=True)
    wrong.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    assert recv(wrong, "COMMAND_ACK", 1.5) is None and not s.state(0)["armed"]
    signed = connect(s)
    signed.setup_signing(KEY, sign_outgoing=True)
    signed.mav.heartbeat_send(6, 8, 0, 0, 0)
    signed.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    ack = recv(signed, "COMMAND_ACK", 5, where=lambda m: m.command == 400)
    assert ack is not None and ack.result == 0 and ack._signed  # the vehicle signs its own frames
    assert s.state(0)["armed"]
    for c in (plain, wrong, signed):
        c.close()


def _signed_frame(msg, key: bytes, ts: int, link_id: int = 3, good: bool = True) -> bytes:
    mav = mavlink.MAVLink(None, 255, 190)
    mav.signing.secret_key, mav.signing.link_id, mav.signing.timestamp = key, link_id, ts
    mav.signing.sign_outgoing = True
    frame = bytearray(msg.pack(mav))
    if not good:
        frame[-1] ^= 0xFF
    return bytes(frame)


def test_verifier_checks_signature_before_trusting_the_timestamp():
    v = SignatureVerifier(KEY)
    now = signing_timestamp()
    ping = mavlink.MAVLink_ping_message(1, 1, 0, 0)
    assert v.accept(_signed_frame(ping, KEY, now), now)
    assert not v.accept(_signed_frame(ping, KEY, now), now)  # replay: same timestamp
    forged = _signed_frame(ping, KEY, now + 10**12, good=False)
    assert not v.accept(forged, now)
    assert v.accept(_signed_frame(ping, KEY, now + 5), now)  # not locked out by the forgery
    assert not v.accept(_signed_frame(ping, KEY, now - 10**9, link_id=9), now)  # new stream, too old
    unsigned = ping.pack(mavlink.MAVLink(None, 255, 190))
    assert not v.accept(unsigned, now)


def test_replayed_signed_datagram_gets_no_second_answer(swarms):
    s = swarms(1, signing_key=KEY, speedup=NET_SPEEDUP).start()
    conn = connect(s)
    conn.setup_signing(KEY, sign_outgoing=True)
    frame = _signed_frame(mavlink.MAVLink_ping_message(5, 77, 0, 0), KEY, signing_timestamp())
    conn.write(frame)
    assert recv(conn, "PING", 5, where=lambda m: m.seq == 77) is not None
    conn.write(frame)
    assert recv(conn, "PING", 1.5, where=lambda m: m.seq == 77) is None
    conn.close()
