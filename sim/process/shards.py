"""Swarms past 254 vehicles: the vehicles split over several MAVLink networks, the networks over processes.

A MAVLink system id is one byte (1..254 usable, 255 is the ground station's by custom), so one network
- one set of ports that a ground station listens on - holds at most 254 vehicles. A larger swarm is
sharded: ``ceil(N / per_network)`` networks (``per_network`` 254 by default), the vehicles split as
evenly as possible and in order (network 0 has global vehicles 0..n0-1, network 1 the next, ...).
Each network is its own :class:`~sim.swarm.config.SwarmConfig`, with its own system ids ``sysid .. sysid +
n - 1`` (so network 0 and network 1 both have a system 1), and so its own :class:`~sim.swarm.swarm.Swarm`.

Port layout - network ``n`` (0-based) uses network 0's ports plus ``n * stride`` (``stride`` 1000):
every UDP port of network 0 (the GCS link's bound ports and its remote, the API link's bound ports and
remotes; PX4 SITL's 18570+i -> 14550 and 14580+i -> 14540..14549 by default) is moved by the same
offset, so network 1 is 19570+i -> 15550 and 15580+i -> 15540..15549. Why: a ground station or MAVSDK
tells the networks apart by the port it listens on, which is all a connection string names, and an
offset of a round thousand keeps the PX4 numbers recognisable (15550 is "14550 of network 1"). With the
default ports and 254 vehicles a network spans 14540..14833 and 18570..18823, so networks 0..3 fit
(1,016 vehicles); network 4 would meet network 0 (18540 + ...), which :func:`plan_networks` refuses,
naming both networks (a smaller ``stride``, e.g. 500, gives 8 networks). MAVLink TCP servers (ArduPilot
SITL's ``tcp_port_base + 10 i``) keep the global index ``i``, so they never repeat across networks.

Homes continue over the networks: global vehicle ``g`` gets ``homes[g]`` or grid place ``g`` (ten a
row, ``spacing_m`` apart) of the one ``home``, so vehicles of two networks never share a home.

Processes: the networks are grouped into ``processes`` contiguous groups (:func:`group_networks`,
as even in vehicles as may be); ``skyrelay sim`` runs group ``k`` in child process ``k``
(:mod:`sim.process.shard_process`), each with one :class:`~sim.swarm.swarm.Swarm` per network.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace

from planner.geo import Origin, enu_to_geodetic
from sim.errors import SimConfigError
from sim.swarm.config import SwarmConfig

__all__ = ["Network", "plan_networks", "group_networks", "default_processes", "MAX_PER_NETWORK",
           "NETWORK_STRIDE"]

MAX_PER_NETWORK = 254
NETWORK_STRIDE = 1000


@dataclass(frozen=True)
class Network:
    """One MAVLink network of a sharded swarm: its number, the global index of its first vehicle, and
    the swarm configuration (its own ports and system ids)."""

    index: int
    first: int
    config: SwarmConfig

    @property
    def vehicles(self) -> int:
        return self.config.vehicles

    def port_ranges(self) -> list[tuple[str, int, int]]:
        """Every port range this network binds or streams to: ``(name, first, last)``, inclusive."""
        c, n = self.config, self.config.vehicles
        out = [("GCS ports", c.gcs_port(0), c.gcs_port(n - 1)), ("GCS remote", c.gcs_remote(0), c.gcs_remote(n - 1)),
               ("API ports", c.api_port(0), c.api_port(n - 1)),
               ("API remotes", c.api_remote_port(0), c.api_remote_port(n - 1))]
        if c.tcp_port_base is not None:
            out.append(("TCP ports", c.tcp_port(0), c.tcp_port(n - 1)))
        return out


def _split(total: int, parts: int) -> list[int]:
    return [total // parts + (1 if k < total % parts else 0) for k in range(parts)]


def _grid_homes(base: SwarmConfig, total: int) -> list[tuple[float, float, float]]:
    """The homes of global vehicles 0..total-1: ``base.homes`` or the grid around ``base.home``
    (the same grid a single :class:`~sim.swarm.swarm.Swarm` lays out)."""
    if base.homes is not None:
        if len(base.homes) < total:
            raise SimConfigError(f"{len(base.homes)} homes given for {total} vehicles")
        return [tuple(map(float, h)) for h in base.homes[:total]]
    o = Origin(*base.home)
    out = []
    for g in range(total):
        lat, lon, _ = enu_to_geodetic((g % 10) * base.spacing_m, (g // 10) * base.spacing_m, 0.0, o)
        out.append((float(lat), float(lon), float(base.home[2])))
    return out


def plan_networks(total: int, base: SwarmConfig, per_network: int = MAX_PER_NETWORK,
                  stride: int = NETWORK_STRIDE) -> list[Network]:
    """``total`` vehicles over networks of at most ``per_network``; ``base`` gives network 0's ports and
    everything else (its ``vehicles`` is ignored). One network (``total <= per_network``) keeps
    ``base``'s homes and ports as they are. Raises :class:`SimConfigError` when two networks' port
    ranges would meet or run past 65535."""
    if total < 1:
        raise SimConfigError(f"--vehicles must be at least 1, got {total}")
    if not 1 <= per_network <= MAX_PER_NETWORK:
        raise SimConfigError(f"--per-network must be in 1..{MAX_PER_NETWORK} (one byte of system ids), "
                             f"got {per_network}")
    if stride < 1:
        raise SimConfigError(f"--network-stride must be a positive number of ports, got {stride}")
    count = math.ceil(total / per_network)
    if count == 1:
        return [Network(0, 0, replace(base, vehicles=total))]
    homes = _grid_homes(base, total)
    out: list[Network] = []
    first = 0
    for n, size in enumerate(_split(total, count)):
        off = n * stride
        try:
            cfg = replace(base, vehicles=size, homes=homes[first:first + size], first_index=first,
                          gcs_port_base=base.gcs_port_base + off, gcs_remote_port=base.gcs_remote_port + off,
                          api_port_base=base.api_port_base + off, api_remote_base=base.api_remote_base + off,
                          tcp_port_base=None if base.tcp_port_base is None else base.tcp_port_base + 10 * first,
                          seed=base.seed + n)
        except SimConfigError as exc:
            raise SimConfigError(f"network {n} (ports of network 0 + {off}): {exc}") from None
        out.append(Network(n, first, cfg))
        first += size
    _check_disjoint(out, stride)
    return out


def _check_disjoint(networks: list[Network], stride: int) -> None:
    ranges = [(net.index, name, lo, hi) for net in networks for name, lo, hi in net.port_ranges()]
    for k, (n1, name1, lo1, hi1) in enumerate(ranges):
        for n2, name2, lo2, hi2 in ranges[k + 1:]:
            if n1 != n2 and lo1 <= hi2 and lo2 <= hi1:
                raise SimConfigError(
                    f"{sum(net.vehicles for net in networks)} vehicles need {len(networks)} networks, but network "
                    f"{n2}'s {name2} {lo2}..{hi2} meet network {n1}'s {name1} {lo1}..{hi1} (network n = "
                    f"network 0's ports + n * {stride}): use a smaller --network-stride or fewer vehicles")


def group_networks(networks: list[Network], processes: int) -> list[list[Network]]:
    """The networks in ``processes`` contiguous groups, each as close to ``total / processes`` vehicles
    as whole networks allow (at most one group per network)."""
    if processes < 1:
        raise SimConfigError(f"--processes must be at least 1, got {processes}")
    groups: list[list[Network]] = []
    sizes = _split(len(networks), min(processes, len(networks)))
    start = 0
    for size in sizes:
        groups.append(networks[start:start + size])
        start += size
    return groups


def default_processes(networks: int) -> int:
    """One process per network, up to the number of CPUs (a swarm's loop is one thread: it uses one core)."""
    return max(1, min(networks, os.cpu_count() or 1))
