"""The swarm's sockets: each vehicle's UDP links (PX4 SITL's GCS and API ports) and, where asked, its
MAVLink TCP server (ArduPilot SITL's 5760 + 10 i).

:class:`SwarmSockets` is an object the swarm holds, owning the ``selector`` the loop waits on, the
``dirty`` set of links with output to flush and the ``pending`` set of links with input to deliver.
Other services of the loop (the control channel) register their sockets in the same selector with a
callable as the key's data; the callable is run when the socket is readable.
"""

from __future__ import annotations

import random
import selectors
import socket

from sim.errors import SimConfigError
from sim.swarm.config import SwarmConfig
from sim.vehicle.vehicle import Vehicle
from sim.wire.faults import LinkFaults
from sim.wire.link import Link
from sim.wire.tcp_link import TcpLink

__all__ = ["SwarmSockets"]


class SwarmSockets:
    """Opens a vehicle's links; a bind that fails is a :class:`SimConfigError` naming the port."""

    def __init__(self, config: SwarmConfig) -> None:
        self._config = config
        self.selector = selectors.DefaultSelector()
        self.dirty: set[Link] = set()
        """Links with output to flush (each link adds itself when it has some)."""
        self.pending: set[Link] = set()
        """Links read from whose datagrams are not all delivered yet."""

    def open_links(self, v: Vehicle, rng: random.Random) -> None:
        """Bind vehicle ``v``'s UDP links (and its TCP server if the config has a TCP port base)."""
        cfg = self._config
        specs = [("gcs", cfg.gcs_port(v.i), cfg.gcs_remote(v.i)), ("api", cfg.api_port(v.i), cfg.api_remote_port(v.i))]
        for k, (name, local, remote) in enumerate(specs):
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                sock.setblocking(False)
                sock.bind((cfg.host, local))
            except OSError as exc:
                sock.close()
                raise SimConfigError(f"vehicle {v.sysid}: cannot bind UDP {cfg.host}:{local} ({name} link): "
                                     f"{exc.strerror or exc}") from None
            faults = LinkFaults(loss=cfg.loss, delay_s=cfg.latency_s)
            link = Link(name, sock, (cfg.remote_host, remote), v.sysid, faults, random.Random(rng.random()),
                        cfg.signing_key, link_id=k)
            link.dirty = self.dirty
            link.owner = v
            v.links.append(link)
            self.selector.register(sock, selectors.EVENT_READ, (v, link))
        if cfg.tcp_port_base is not None:
            self._open_tcp(v, rng)

    def _open_tcp(self, v: Vehicle, rng: random.Random) -> None:
        cfg = self._config
        port = cfg.tcp_port(v.i)
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind((cfg.host, port))
            sock.listen(1)
            sock.setblocking(False)
        except OSError as exc:
            sock.close()
            raise SimConfigError(f"vehicle {v.sysid}: cannot listen on TCP {cfg.host}:{port}: "
                                 f"{exc.strerror or exc}") from None
        link = TcpLink("tcp", sock, self.selector, v.sysid, LinkFaults(loss=cfg.loss, delay_s=cfg.latency_s),
                       random.Random(rng.random()), cfg.signing_key, link_id=2)
        link.dirty = self.dirty
        link.owner = v
        v.links.append(link)

    def read(self, t: float, timeout_s: float) -> None:
        """Read every socket that has data (waiting at most ``timeout_s`` wall seconds) at simulated
        time ``t``; a link read from is ``pending`` until its datagrams are delivered."""
        for key, _ in self.selector.select(timeout_s):
            if key.data is None:
                continue
            if callable(key.data):
                key.data()
                continue
            _v, link = key.data
            link.read_socket(t)
            self.pending.add(link)

    def flush(self, t: float) -> None:
        """Send what every link has queued for simulated time ``t``."""
        for link in list(self.dirty):
            link.flush(t)
            if link.idle:
                self.dirty.discard(link)

    def close_links(self, vehicles: list[Vehicle]) -> None:
        """Close every vehicle's links (the selector stays open for the other services to leave it)."""
        for v in vehicles:
            for link in v.links:
                try:
                    self.selector.unregister(link.sock)
                except (KeyError, ValueError):
                    pass
                link.close()

    def close(self) -> None:
        """Close the selector (after :meth:`close_links` and the other services' own close)."""
        self.selector.close()
