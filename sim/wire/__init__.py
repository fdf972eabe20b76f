"""The wire: what travels between a simulated vehicle and its ground stations, knowing nothing of the vehicle.

MAVLink v2 framing (:mod:`sim.wire.framing`), message signing (:mod:`sim.wire.signing`), the UDP link
with its faults (:mod:`sim.wire.link`, :mod:`sim.wire.faults`) and ArduPilot's TCP server
(:mod:`sim.wire.tcp_link`), the parameter table and its PARAM_VALUE encoding (:mod:`sim.wire.params`),
the PX4 mode numbers a HEARTBEAT carries (:mod:`sim.wire.modes`) and the bulk packing of the high-rate
telemetry over the swarm's arrays (:mod:`sim.wire.telemetry_fast`). Imports only ``sim.errors``,
``planner`` and ``missions`` of ours: the vehicle and the swarm are above it.
"""

from sim.wire import modes
from sim.wire.faults import FaultyPipe, LinkFaults, VehicleFaults
from sim.wire.framing import FrameDecoder, FrameEncoder
from sim.wire.link import Link
from sim.wire.params import DEFAULTS, RANGES, ParameterTable, decode_value, encode_value
from sim.wire.signing import SignatureVerifier, key_from_passphrase, load_key, signing_timestamp
from sim.wire.tcp_link import TcpLink
from sim.wire.telemetry_fast import FAST_BUILDERS, StreamFrame

__all__ = [
    "modes",
    "Link",
    "TcpLink",
    "LinkFaults",
    "VehicleFaults",
    "FaultyPipe",
    "FrameDecoder",
    "FrameEncoder",
    "ParameterTable",
    "DEFAULTS",
    "RANGES",
    "encode_value",
    "decode_value",
    "SignatureVerifier",
    "key_from_passphrase",
    "load_key",
    "signing_timestamp",
    "StreamFrame",
    "FAST_BUILDERS",
]
