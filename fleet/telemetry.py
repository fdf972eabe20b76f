"""What the dispatcher knows of each vehicle, from its own telemetry, and the links it talks over.

:class:`VehicleLinks` opens one :class:`missions.client.MissionClient` per network (several vehicles
may share a port, as all simulated vehicles do on the GCS port 14550) and keeps a :class:`VehicleState`
per (network, system id), updated in the connection's reader thread from HEARTBEAT,
GLOBAL_POSITION_INT (position, velocity), SYS_STATUS / BATTERY_STATUS (percentage, energy
consumed), EXTENDED_SYS_STATE, STATUSTEXT and the vehicle's Remote ID (OPEN_DRONE_ID_LOCATION, BASIC_ID, and
the broadcast module's ARM_STATUS from whichever component of the system sends it; :mod:`fleet.remote_id`).

The vehicles' clock: ``time_boot_ms`` of GLOBAL_POSITION_INT. Against the simulator every vehicle boots
at once, so it is one clock for the whole fleet, running at the simulator's speed-up; against real
vehicles each has its own, so :meth:`VehicleLinks.clock_s` falls back to the dispatcher's monotonic
clock for vehicles that send no time. Wall-clock time is used only for "has not been heard for N s".

A vehicle is addressed by (network, sysid), not by sysid alone: a system id is one byte, so a swarm of
more than 254 (``skyrelay sim`` sharded, :mod:`sim.process.shards`) reuses ids 1.. on each network, and two
vehicles with system 1 on ports 14550 and 15550 are two vehicles. The network is what the connection
string names (:attr:`VehicleSpec.network`): for a port we listen on (``udpin:``, ``udp:``), the port
alone, since ``udpin:0.0.0.0:14550`` and ``udpin:127.0.0.1:14550`` cannot both be bound; otherwise the
string itself. Two specs with the same network and system id are refused (:class:`ValueError`).

Tracks are kept as ``(t_s, lat deg, lon deg, alt m AMSL)`` samples, one per metre moved or per
second, whichever comes first, so a long flight stays small.
"""

from __future__ import annotations

import bisect
import math
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass, field, replace

from fleet.remote_id import REMOTE_ID_MESSAGES, RemoteIdSeen
from missions.client import MissionClient
from missions.modes import decode_mode
from planner.geo import Origin, geodetic_to_enu

__all__ = ["VehicleState", "VehicleLinks", "VehicleSpec"]


@dataclass(frozen=True)
class VehicleSpec:
    """A vehicle of the fleet: its id, MAVLink connection string and system id, and its home station."""

    id: str
    connect: str
    sysid: int
    station: int

    @property
    def network(self) -> str:
        """The MAVLink network the vehicle is on (see the module docstring): ``udpin:14550`` for any
        ``udpin:HOST:14550`` or ``udp:HOST:14550``, else the connection string as given."""
        kind, _, rest = self.connect.partition(":")
        port = rest.rpartition(":")[2]
        if kind in ("udpin", "udp") and port.isdigit():
            return f"udpin:{int(port)}"
        return self.connect


@dataclass
class VehicleState:
    """The latest telemetry of one vehicle; positions degrees and metres AMSL, velocities m/s (``climb``
    up, ``north``, ``east``), battery percent, energy joules; ``mode`` is the meaning of its flight mode
    (:class:`missions.modes.Meaning` value)."""

    sysid: int
    heard_wall_s: float = 0.0
    time_s: float | None = None
    lat: float | None = None
    lon: float | None = None
    alt_m: float | None = None
    rel_alt_m: float | None = None
    climb_mps: float = 0.0
    north_mps: float = 0.0
    east_mps: float = 0.0
    battery_pct: float | None = None
    energy_j: float | None = None
    armed: bool = False
    mode: str = ""
    landed_state: int = 0
    system_status: int = 0
    texts: list[tuple[float | None, str]] = field(default_factory=list)
    remote_id: RemoteIdSeen = field(default_factory=RemoteIdSeen)
    track: list[tuple[float, float, float, float]] = field(default_factory=list)

    @property
    def in_air(self) -> bool:
        return self.landed_state in (2, 3, 4)

    @property
    def on_ground(self) -> bool:
        return self.landed_state == 1


class VehicleLinks:
    """Mission clients and telemetry for a fleet of vehicles (thread-safe reads through :meth:`state`)."""

    def __init__(self, vehicles: Iterable[VehicleSpec], *, source_system: int = 250) -> None:
        self.specs: dict[str, VehicleSpec] = {}
        owner: dict[tuple[str, int], str] = {}
        for v in vehicles:
            key = (v.network, v.sysid)
            if v.id in self.specs:
                raise ValueError(f"vehicle id {v.id!r} is given twice")
            if key in owner:
                raise ValueError(f"vehicles {owner[key]!r} and {v.id!r} are both system {v.sysid} on {v.network}")
            self.specs[v.id], owner[key] = v, v.id
        self.clients: dict[str, MissionClient] = {}  # by network
        self._states: dict[tuple[str, int], VehicleState] = {}  # by (network, sysid)
        self._lock = threading.Lock()
        #: monotonic seconds when the links were opened: the silence of a vehicle never heard counts from
        #: here, and the clock before any vehicle's time is known
        self.opened_s = time.monotonic()
        for spec in self.specs.values():  # every state first: a network's reader starts with its client
            self._states[(spec.network, spec.sysid)] = VehicleState(spec.sysid)
        try:
            for spec in self.specs.values():
                if spec.network not in self.clients:
                    client = MissionClient(spec.connect, source_system=source_system)
                    client.conn.subscribe(self._on_message_for(spec.network))
                    self.clients[spec.network] = client
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        for c in self.clients.values():
            c.close()

    def client(self, vehicle: str) -> MissionClient:
        return self.clients[self.specs[vehicle].network]

    def state(self, vehicle: str) -> VehicleState:
        """A snapshot copy of a vehicle's state (texts and track are not copied: read them through
        :meth:`texts_since` and :meth:`track`)."""
        spec = self.specs[vehicle]
        with self._lock:
            s = self._states[(spec.network, spec.sysid)]
            return replace(s, texts=[], track=[], remote_id=s.remote_id.copy())

    def texts_since(self, vehicle: str, index: int) -> list[tuple[float | None, str]]:
        spec = self.specs[vehicle]
        with self._lock:
            return list(self._states[(spec.network, spec.sysid)].texts[index:])

    def track(self, vehicle: str) -> list[tuple[float, float, float, float]]:
        spec = self.specs[vehicle]
        with self._lock:
            return list(self._states[(spec.network, spec.sysid)].track)

    def track_since(self, vehicle: str, t_s: float) -> list[tuple[float, float, float, float]]:
        """The samples of :meth:`track` from ``t_s`` (vehicles' clock, s) on: a copy of the tail only."""
        spec = self.specs[vehicle]
        with self._lock:
            track = self._states[(spec.network, spec.sysid)].track
            return track[bisect.bisect_left(track, t_s, key=lambda sample: sample[0]):]

    def clock_s(self) -> float:
        """The vehicles' clock (see the module docstring), seconds."""
        with self._lock:
            times = [s.time_s for s in self._states.values() if s.time_s is not None]
        return max(times) if times else time.monotonic() - self.opened_s

    def silent_s(self, vehicle: str) -> float:
        """Wall seconds since anything was heard from the vehicle, or since the links were opened if
        nothing has been yet: a vehicle is given the same time to speak first as to speak again (a
        resumed run's first turn came before the vehicles' next messages had been read, and every one
        of them was taken out as silent for ever)."""
        return self.silence_s(self.state(vehicle))

    def silence_s(self, state: VehicleState) -> float:
        """:meth:`silent_s` of a state read with :meth:`state`."""
        return time.monotonic() - (state.heard_wall_s or self.opened_s)

    # -- reader threads -----------------------------------------------------------------------------
    def _on_message_for(self, network: str):
        def on_message(msg, now_s: float) -> None:
            sysid = msg.get_srcSystem()
            state = self._states.get((network, sysid))
            if state is None or (msg.get_srcComponent() != 1 and msg.get_type() not in REMOTE_ID_MESSAGES):
                return
            with self._lock:
                self._update(state, msg, now_s)
        return on_message

    def _update(self, s: VehicleState, msg, now_s: float) -> None:
        s.heard_wall_s = time.monotonic()
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            s.armed = bool(msg.base_mode & 128)
            s.system_status = msg.system_status
            s.mode = decode_mode(msg).meaning.value  # "mission", "rtl", "land", ... for PX4 and ArduPilot alike
        elif kind == "GLOBAL_POSITION_INT":
            s.time_s = msg.time_boot_ms / 1000.0
            s.lat, s.lon = msg.lat / 1e7, msg.lon / 1e7
            s.alt_m, s.rel_alt_m = msg.alt / 1000.0, msg.relative_alt / 1000.0
            s.climb_mps = -msg.vz / 100.0  # vz is cm/s, NED (down positive)
            s.north_mps, s.east_mps = msg.vx / 100.0, msg.vy / 100.0  # cm/s, NED
            self._sample(s)
        elif kind == "BATTERY_STATUS":
            if msg.battery_remaining >= 0:
                s.battery_pct = float(msg.battery_remaining)
            if msg.energy_consumed >= 0:  # hJ; -1: not sent
                s.energy_j = msg.energy_consumed * 100.0
        elif kind == "SYS_STATUS" and msg.battery_remaining >= 0 and s.battery_pct is None:
            s.battery_pct = float(msg.battery_remaining)
        elif kind == "EXTENDED_SYS_STATE":
            s.landed_state = msg.landed_state
        elif kind in REMOTE_ID_MESSAGES:
            s.remote_id.update(msg, s.time_s)
        elif kind == "STATUSTEXT":
            text = msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace")
            s.texts.append((s.time_s, text.rstrip("\x00")))

    @staticmethod
    def _sample(s: VehicleState) -> None:
        if s.time_s is None:
            return
        point = (s.time_s, s.lat, s.lon, s.alt_m)
        if not s.track:
            s.track.append(point)
            return
        t, lat, lon, alt = s.track[-1]
        if s.time_s - t >= 1.0 or math.hypot(*geodetic_to_enu(s.lat, s.lon, s.alt_m, Origin(lat, lon, alt))) >= 1.0:
            s.track.append(point)
