"""A kinematic MAVLink vehicle swarm that MAVSDK, MAVProxy and QGroundControl take for PX4 SITL.

One process, many vehicles, one event loop, a fixed-step clock (50 Hz by default) at ``speedup``
times real time (``math.inf``: as fast as the CPU goes). Vehicle ``i`` (0-based) is system ``i + 1``,
component 1, with PX4 SITL's UDP ports (GCS link 18570+i -> 14550, API link 14580+i -> 14540+i, the
API remote clamped to 14549 from i = 10 as PX4 does); see :mod:`sim.swarm.config`.
``SwarmConfig(autopilot="ardupilot")`` makes them speak ArduCopter 4.5 instead.

Four packages, imports flowing one way (``wire`` <- ``vehicle`` <- ``swarm`` <- ``process``):

* :mod:`sim.wire`: framing, signing, the UDP and TCP links with their faults, the parameter table,
  the mode numbers, the bulk telemetry packing; it knows nothing of the vehicle.
* :mod:`sim.vehicle`: one vehicle composed of its components (inbox, failsafes, gripper, navigator,
  Remote ID), its commands and telemetry, its personality (PX4 or ArduCopter), and the physics,
  battery, geofence and custody ledger it writes into.
* :mod:`sim.swarm`: the swarm, composed of its loop, sockets, fault isolation and API; its
  configuration, stream clock, collision and proximity checks, and the control channel.
* :mod:`sim.process`: ``skyrelay sim`` as child processes (one, or sharded over networks), free
  ports, the pytest plugin.

The mission protocol itself is ``missions.transfer.MissionTransferServer`` (one implementation for
both ends).

Python API
----------
>>> from sim import Swarm, SwarmConfig                        # doctest: +SKIP
>>> with Swarm(SwarmConfig(vehicles=3, speedup=10, gcs_port_base=28570, api_port_base=24580,
...                        api_remote_base=24540, gcs_remote_port=24550)) as swarm:
...     swarm.add_parcel("p1", enu=(0, 0, 0))
...     swarm.wait_for(lambda: swarm.vehicle(0).armed, timeout_s=30)
...     swarm.custody("p1")

``Swarm(config)`` binds every socket; ``start()`` runs the loop in a thread (also ``with``),
``stop()`` ends it and closes the sockets; ``run_for(sim_s)`` steps in the caller's thread instead.
The public methods of :class:`~sim.swarm.swarm.Swarm` (``state``, ``set_link_faults``,
``set_vehicle_faults``, ``add_parcel``, ``add_station``, ``custody``, ``parcels``, ``load_mission``,
``energy``, ``event_log``, ``wait_for``, ``ports``) are safe from any thread.

Control channel
---------------
``skyrelay sim --control-port PORT`` (0 picks a free port, printed at start) listens on TCP
127.0.0.1; in Python, ``sim.swarm.control.ControlChannel(swarm, port)`` serves one swarm the same way.
Each request is one JSON object on one line; each reply is one line
``{"id": <the request's id>, "ok": true, "result": ...}`` or ``{"id": ..., "ok": false, "error": "..."}``.
Vehicles are 0-based indices; positions ENU metres or lat/lon degrees. Ops:

* ``{"op": "status"}`` -> ``{"t_s", "vehicles", "speedup", "ports": [{"gcs", "gcs_remote", "api", "api_remote"}],
  "near_misses", "collisions"}`` (counts of encounters, :mod:`sim.swarm.proximity`)
* ``{"op": "encounters", "since": 0}`` -> ``[{"t_s", "vehicles": [sysid, sysid], "min_horizontal_m",
  "min_vertical_m", "min_3d_m", "kind" ("near-miss" | "collision")}]``
* ``{"op": "state", "vehicle": 0}`` -> mode, armed, airborne, crashed, enu, lat, lon, alt, battery, parcel, mission,
  remote_id (serial, healthy, what the ground sent: operator_id, operator)
* ``{"op": "faults", "vehicle": 0 | null, "link": "gcs" | "api" | null, <fields>}`` with link fields
  ``loss``, ``delay_s``, ``jitter_s``, ``duplicate``, ``reorder`` (probabilities / seconds),
  ``outages`` (``[[start_s, end_s], ...]`` simulated time) and vehicle fields ``battery_failure``,
  ``motor_failure``, ``gps_loss``, ``remote_id_failure`` (booleans); ``vehicle: null`` means all -> ``null``
* ``{"op": "add_parcel", "parcel": "p1", "lat": .., "lon": ..}`` (or ``"enu": [x, y, z]``) -> ``null``
* ``{"op": "add_station", "lat": .., "lon": .., "radius_m": 5}`` -> ``null``
* ``{"op": "custody", "parcel": "p1" | null}`` -> ``[{"t_s", "parcel", "action" (placed | grabbed |
  released), "vehicle" (sysid or null), "x", "y", "z", "lat", "lon", "alt", "how", "release_alt_m"}]``
* ``{"op": "parcels"}`` -> ``{"p1": {"holder": sysid | null, "position": [x, y, z]}}``
* ``{"op": "events", "since": 0}`` -> ``[{"t_s", "sysid", "text", "severity"}]`` from that index on

:class:`~sim.swarm.control.ControlClient` is a blocking client: ``ControlClient(port).request("custody")``.
:class:`~sim.process.process.SwarmProcess` runs ``skyrelay sim`` as a child process and talks to it this way:
``with SwarmProcess(["--vehicles", "3", "--speedup", "10"]) as p: p.request("custody")``.
More than 254 vehicles are sharded over MAVLink networks and child processes (:mod:`sim.process.shards`:
network ``n`` on network 0's ports + ``n * 1000``, its own system ids; :func:`plan_networks`,
:func:`group_networks`; :mod:`sim.process.shard_process` runs the children); ``SwarmProcess.networks`` and
``request(op, network=n)`` address them.
Faults can also be set at start: ``skyrelay sim --fault '{"vehicle": 1, "motor_failure": true}'``
(the same fields as the ``faults`` op; repeatable).
"""

from sim.errors import ControlError, SimConfigError, SimError
from sim.process import Network, NetworkPorts, SwarmProcess, group_networks, plan_networks
from sim.swarm import PX4_HOME, ControlClient, Swarm, SwarmConfig, VehicleEvent, load_homes, parse_home, parse_speedup
from sim.vehicle import CustodyEvent, ParcelLedger, RemoteId, RemoteIdState, serial_number
from sim.wire import LinkFaults, SignatureVerifier, VehicleFaults, key_from_passphrase, load_key

__all__ = [
    "Swarm",
    "SwarmConfig",
    "SwarmProcess",
    "NetworkPorts",
    "Network",
    "plan_networks",
    "group_networks",
    "VehicleEvent",
    "PX4_HOME",
    "load_homes",
    "parse_home",
    "parse_speedup",
    "ControlClient",
    "CustodyEvent",
    "ParcelLedger",
    "LinkFaults",
    "VehicleFaults",
    "RemoteId",
    "RemoteIdState",
    "serial_number",
    "SignatureVerifier",
    "load_key",
    "key_from_passphrase",
    "SimError",
    "SimConfigError",
    "ControlError",
]
