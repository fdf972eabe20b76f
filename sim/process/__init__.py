"""The simulator as child processes: ``skyrelay sim`` run and talked to from another program.

:class:`~sim.process.process.SwarmProcess` runs one ``skyrelay sim`` child and talks to it over its
control channel; more than 254 vehicles are planned into MAVLink networks (:mod:`sim.process.shards`)
and run as plain child processes (:mod:`sim.process.shard_process`); :mod:`sim.process.ports` finds
free UDP port ranges; :mod:`sim.process.pytest_plugin` offers a swarm to other projects' tests.
Imports ``sim.swarm`` and below.
"""

from sim.process.ports import free_udp_base, ports_free
from sim.process.process import NetworkPorts, SwarmProcess
from sim.process.shard_process import ShardChildren
from sim.process.shards import (
    MAX_PER_NETWORK,
    NETWORK_STRIDE,
    Network,
    default_processes,
    group_networks,
    plan_networks,
)

__all__ = [
    "SwarmProcess",
    "NetworkPorts",
    "ShardChildren",
    "Network",
    "plan_networks",
    "group_networks",
    "default_processes",
    "MAX_PER_NETWORK",
    "NETWORK_STRIDE",
    "free_udp_base",
    "ports_free",
]
