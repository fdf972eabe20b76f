"""One simulated vehicle: its state, the components it is composed of, and its physics.

:class:`~sim.vehicle.vehicle.Vehicle` (identity, links, arming, modes) holds its components, each an
object owning its own state: the inbox (:mod:`sim.vehicle.inbox`, what it does with each message,
the mission and parameter protocols), the failsafes (:mod:`sim.vehicle.failsafes`), the gripper
(:mod:`sim.vehicle.gripper`), the navigator (:mod:`sim.vehicle.navigator`, modes and missions) and
the Remote ID (:mod:`sim.vehicle.remote_id`). Commands are :mod:`sim.vehicle.commands`, telemetry
builders :mod:`sim.vehicle.telemetry`; what the vehicle shows on the wire is its personality, PX4
(:mod:`sim.vehicle.personality`) or ArduCopter (:mod:`sim.vehicle.ardupilot`). The motion is the
swarm's arrays, vectorised across vehicles: :mod:`sim.vehicle.physics`, :mod:`sim.vehicle.battery`;
the geofence :mod:`sim.vehicle.fence`; the parcels' ledger :mod:`sim.vehicle.custody`. What a vehicle
needs of the swarm it runs in is :class:`~sim.vehicle.host.VehicleHost`. Imports ``sim.wire`` and
nothing above it.
"""

from sim.vehicle.ardupilot import ArduCopter
from sim.vehicle.battery import BatteryArray, capacity_j
from sim.vehicle.custody import CustodyEvent, ParcelLedger
from sim.vehicle.fence import FenceMonitor
from sim.vehicle.host import VehicleHost
from sim.vehicle.navigator import Navigator
from sim.vehicle.personality import Px4
from sim.vehicle.physics import KinematicArray
from sim.vehicle.remote_id import RemoteId, RemoteIdState, serial_number
from sim.vehicle.telemetry import DEFAULT_RATES_HZ, build_message
from sim.vehicle.vehicle import MAX_UNIQUE_SYSIDS, SEVERITY, Vehicle, system_id

__all__ = [
    "Vehicle",
    "VehicleHost",
    "system_id",
    "SEVERITY",
    "MAX_UNIQUE_SYSIDS",
    "Navigator",
    "Px4",
    "ArduCopter",
    "KinematicArray",
    "BatteryArray",
    "capacity_j",
    "FenceMonitor",
    "CustodyEvent",
    "ParcelLedger",
    "RemoteId",
    "RemoteIdState",
    "serial_number",
    "DEFAULT_RATES_HZ",
    "build_message",
]
