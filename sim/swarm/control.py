"""The control channel: newline-delimited JSON over TCP on 127.0.0.1 (see the package docstring).

One request per line, one reply per line, in order. Served by the swarm's own event loop (the
listening socket and every connection are in the same selector as the MAVLink sockets), so a request
runs between two ticks and sees a consistent swarm. Bounds: a line longer than ``MAX_LINE`` bytes
(64 KiB) is answered with an error and the connection closed; a request nested deeper than
``MAX_DEPTH`` (32) is refused before it is parsed; a request that fails in any way is an error reply,
never the end of the loop.
"""

from __future__ import annotations

import json
import re
import selectors
import socket
from typing import TYPE_CHECKING

import numpy as np

from sim.errors import ControlError, SimError
from sim.swarm.api import set_link_faults, set_vehicle_faults

if TYPE_CHECKING:
    from sim.swarm.swarm import Swarm

__all__ = ["ControlChannel", "ControlClient", "OPS"]

MAX_LINE = 64 * 1024
MAX_DEPTH = 32
_SEND_TIMEOUT_S = 1.0
_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"')
_LINK_FAULT_KEYS = ("loss", "delay_s", "jitter_s", "duplicate", "reorder", "outages")
_VEHICLE_FAULT_KEYS = ("battery_failure", "motor_failure", "gps_loss", "remote_id_failure")


def _status(s: Swarm, r: dict):
    return {"t_s": s.t, "vehicles": s.n, "speedup": s.config.speedup if s.config.speedup != float("inf") else "max",
            "ports": [s.ports(i) for i in range(s.n)], "near_misses": s.proximity.near_misses,
            "collisions": s.proximity.collisions}


def _encounters(s: Swarm, r: dict):
    sysids = [v.sysid for v in s.vehicles]
    return [e.to_dict(sysids) for e in s.proximity.records()[int(r.get("since", 0)):]]


def _state(s: Swarm, r: dict):
    return s.state_now(int(r["vehicle"]))


def _faults(s: Swarm, r: dict):
    vehicle = r.get("vehicle")
    link = {k: r[k] for k in _LINK_FAULT_KEYS if k in r}
    veh = {k: bool(r[k]) for k in _VEHICLE_FAULT_KEYS if k in r}
    unknown = set(r) - set(_LINK_FAULT_KEYS) - set(_VEHICLE_FAULT_KEYS) - {"op", "id", "vehicle", "link"}
    if unknown:
        raise ControlError(f"unknown fault field(s): {', '.join(sorted(unknown))}")
    if link:
        set_link_faults(s.select(None if vehicle is None else int(vehicle)), r.get("link"), link)
    if veh:
        for v in s.select(None if vehicle is None else int(vehicle)):
            set_vehicle_faults(v, s.batteries, veh.get("battery_failure"), veh.get("motor_failure"),
                               veh.get("gps_loss"), veh.get("remote_id_failure"))
    return None


def _custody(s: Swarm, r: dict):
    return s.custody_ledger.chain(r.get("parcel"))


def _parcels(s: Swarm, r: dict):
    return s.custody_ledger.parcels()


def _add_parcel(s: Swarm, r: dict):
    s.place_parcel(str(r["parcel"]), r.get("lat"), r.get("lon"), r.get("enu"))


def _add_station(s: Swarm, r: dict):
    s.add_station(float(r["lat"]), float(r["lon"]), float(r.get("radius_m", 5.0)))


def _events(s: Swarm, r: dict):
    since = int(r.get("since", 0))
    evs = list(s.events)[since:]
    return [{"t_s": e.t_s, "sysid": e.sysid, "text": e.text, "severity": e.severity} for e in evs]


OPS = {"status": _status, "state": _state, "faults": _faults, "custody": _custody, "parcels": _parcels,
       "add_parcel": _add_parcel, "add_station": _add_station, "events": _events, "encounters": _encounters}


def serve_request(swarm: Swarm, line: bytes) -> dict:
    """Answer one request line (a JSON object with ``op``)."""
    rid = None
    try:
        if len(line) > MAX_LINE:
            raise ControlError(f"request longer than {MAX_LINE} bytes")
        if _depth(line) > MAX_DEPTH:
            raise ControlError(f"request nested deeper than {MAX_DEPTH} levels")
        req = json.loads(line)
        if not isinstance(req, dict):
            raise ControlError("a request is a JSON object")
        rid = req.get("id")
        op = OPS.get(req.get("op"))
        if op is None:
            raise ControlError(f"unknown op {req.get('op')!r} (known: {', '.join(sorted(OPS))})")
        return {"id": rid, "ok": True, "result": op(swarm, req)}
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        return {"id": rid, "ok": False, "error": f"bad JSON: {exc}"}
    except KeyError as exc:
        return {"id": rid, "ok": False, "error": f"missing field {exc}"}
    except (SimError, ValueError, TypeError, OverflowError) as exc:
        return {"id": rid, "ok": False, "error": str(exc)}
    except Exception as exc:  # noqa: BLE001 - a request must never stop the simulator
        return {"id": rid, "ok": False, "error": f"request failed: {type(exc).__name__}: {exc}"}


def _depth(line: bytes) -> int:
    """How deeply ``[`` / ``{`` nest in a JSON text (strings removed first), without parsing it."""
    b = np.frombuffer(_STRING.sub(b'""', line), dtype=np.uint8)
    if not len(b):
        return 0
    step = ((b == 91) | (b == 123)).astype(np.int32) - ((b == 93) | (b == 125)).astype(np.int32)
    return int(np.cumsum(step).max(initial=0))


class ControlChannel:
    """The listening socket and its connections, registered in the swarm's selector."""

    def __init__(self, swarm: Swarm, port: int) -> None:
        self.swarm = swarm
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.sock.bind(("127.0.0.1", port))
        except OSError as exc:
            self.sock.close()
            raise SimError(f"control channel: cannot bind TCP 127.0.0.1:{port}: {exc.strerror or exc}") from None
        self.sock.listen(8)
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self._conns: dict[socket.socket, bytearray] = {}
        swarm.sockets.selector.register(self.sock, selectors.EVENT_READ, self._accept)
        swarm.on_close.append(self.close)

    def _accept(self) -> None:
        try:
            conn, _ = self.sock.accept()
        except BlockingIOError:
            return
        conn.setblocking(False)
        self._conns[conn] = bytearray()
        self.swarm.sockets.selector.register(conn, selectors.EVENT_READ, lambda c=conn: self._read(c))

    def _read(self, conn: socket.socket) -> None:
        try:
            data = conn.recv(65536)
        except BlockingIOError:
            return
        except OSError:
            data = b""
        if not data:
            self._drop(conn)
            return
        buf = self._conns[conn]
        buf += data
        while b"\n" in buf:
            line, _, rest = bytes(buf).partition(b"\n")
            buf[:] = rest
            if line.strip():
                if not self._send(conn, serve_request(self.swarm, line)):
                    return
        if len(buf) > MAX_LINE:
            if self._send(conn, {"id": None, "ok": False, "error": f"request longer than {MAX_LINE} bytes"}):
                self._drop(conn)

    def _send(self, conn: socket.socket, reply: dict) -> bool:
        """Send one reply line; a client that does not read it within a second is dropped (the loop
        must not wait on it). False if the connection was dropped."""
        try:
            conn.settimeout(_SEND_TIMEOUT_S)
            conn.sendall(json.dumps(reply).encode() + b"\n")
            conn.setblocking(False)
            return True
        except OSError:
            self._drop(conn)
            return False

    def _drop(self, conn: socket.socket) -> None:
        try:
            self.swarm.sockets.selector.unregister(conn)
        except (KeyError, ValueError):
            pass
        self._conns.pop(conn, None)
        conn.close()

    def close(self) -> None:
        for conn in list(self._conns):
            self._drop(conn)
        try:
            self.swarm.sockets.selector.unregister(self.sock)
        except (KeyError, ValueError):
            pass
        self.sock.close()


class ControlClient:
    """A small blocking client of the control channel (for tests, scripts and the dispatcher)."""

    def __init__(self, port: int, host: str = "127.0.0.1", timeout_s: float = 10.0) -> None:
        self.sock = socket.create_connection((host, port), timeout=timeout_s)
        self._buf = b""
        self._id = 0

    def request(self, op: str, **fields):
        """Send one request; returns ``result`` or raises :class:`ControlError` with the error text."""
        self._id += 1
        self.sock.sendall(json.dumps({"id": self._id, "op": op, **fields}).encode() + b"\n")
        while b"\n" not in self._buf:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ControlError("control channel closed")
            self._buf += chunk
        line, _, self._buf = self._buf.partition(b"\n")
        reply = json.loads(line)
        if not reply.get("ok"):
            raise ControlError(reply.get("error", "request failed"))
        return reply.get("result")

    def close(self) -> None:
        self.sock.close()

    def __enter__(self) -> ControlClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
