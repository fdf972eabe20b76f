"""The swarm's sockets: each vehicle's UDP links (PX4 SITL's GCS and API ports) and, where asked, its
MAVLink TCP server (ArduPilot SITL's 5760 + 10 i). A base class of :class:`~sim.swarm.swarm.Swarm`, which holds
the ``config``, the ``selector`` the loop waits on and the ``dirty`` set of links with output."""

from __future__ import annotations

import random
import selectors
import socket
from typing import TYPE_CHECKING

from sim.errors import SimConfigError
from sim.wire.faults import LinkFaults
from sim.wire.link import Link
from sim.wire.tcp_link import TcpLink

if TYPE_CHECKING:
    from sim.vehicle.vehicle import Vehicle

__all__ = ["SwarmSockets"]


class SwarmSockets:
    """Opens a vehicle's links; a bind that fails is a :class:`SimConfigError` naming the port."""

    def _open_links(self, v: Vehicle, rng: random.Random) -> None:
        cfg = self.config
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
        cfg = self.config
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
