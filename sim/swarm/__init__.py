"""The swarm: every vehicle in one process, one fixed-step clock, one event loop over every socket.

:class:`~sim.swarm.swarm.Swarm` holds the vehicles, the shared arrays and the components that run
them: the loop (:mod:`sim.swarm.loop`), the sockets (:mod:`sim.swarm.sockets`), the fault isolation
(:mod:`sim.swarm.fault_isolation`), the public thread-safe API (:mod:`sim.swarm.api`), the stream
clock (:mod:`sim.swarm.streams`), the building and vehicle encounter checks
(:mod:`sim.swarm.collision`, :mod:`sim.swarm.proximity`). Its configuration is
:mod:`sim.swarm.config`; its JSON control channel :mod:`sim.swarm.control`. Imports ``sim.vehicle``
and ``sim.wire``, nothing above it.
"""

from sim.swarm.config import PX4_HOME, SwarmConfig, load_homes, parse_home, parse_speedup
from sim.swarm.control import ControlChannel, ControlClient, serve_request
from sim.swarm.proximity import Encounter, ProximityMonitor
from sim.swarm.swarm import Swarm, VehicleEvent

__all__ = [
    "Swarm",
    "VehicleEvent",
    "SwarmConfig",
    "PX4_HOME",
    "load_homes",
    "parse_home",
    "parse_speedup",
    "ControlChannel",
    "ControlClient",
    "serve_request",
    "Encounter",
    "ProximityMonitor",
]
