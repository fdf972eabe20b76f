"""The swarm: every vehicle, one fixed-step clock, one event loop serving every socket.

Each tick (``1 / rate_hz`` simulated seconds) the loop: reads every socket that has data (one
``selectors`` call over all of them), delivers the datagrams the link faults let through, runs the
mission servers' timers, steps the physics of all vehicles together (numpy), drains batteries, checks
crashes, arrivals, touchdowns, fences and failsafes, fires due timers, sends due telemetry and flushes
every link. At a finite ``speedup`` it then waits (serving sockets) until the tick's wall deadline; at
``speedup = inf`` it never waits. If the CPU cannot keep up, simulated time simply runs slower than
asked (the clock never skips physics steps).

Threading: :meth:`Swarm.start` runs the loop in a background thread; every public method is then
executed *inside* the loop between two ticks (a call queue), so callers never race the simulation.
Without :meth:`start`, :meth:`run_for` steps the swarm in the caller's thread.

Who owns what: the swarm owns the clock, the shared arrays (``kin``, ``batteries``, ``airborne``, the
homes), the vehicles, timers and arrival watches, the stations and the event log, and serves the
vehicles as their :class:`~sim.vehicle.host.VehicleHost`. It is composed of objects that own their
state: ``loop`` (:class:`~sim.swarm.loop.SwarmLoop`: the thread, the call queue, the pacing),
``sockets`` (:class:`~sim.swarm.sockets.SwarmSockets`: the selector, the links with input or output),
``isolation`` (:class:`~sim.swarm.fault_isolation.FaultIsolation`: one vehicle's exception is that
vehicle's), ``stream_clock`` (:class:`~sim.swarm.streams.StreamClock`), ``proximity``
(:class:`~sim.swarm.proximity.ProximityMonitor`), ``buildings``
(:class:`~sim.swarm.collision.BuildingChecker`) and ``custody_ledger``
(:class:`~sim.vehicle.custody.ParcelLedger`). The public methods are safe from any thread; what they
report and switch of a vehicle is :mod:`sim.swarm.api`.

Mission protocol timers (re-requests, give-up) run on the wall clock: they are about the peer's
latency, which is real; everything else (physics, rates, hold times, faults) runs on simulated time.
"""

from __future__ import annotations

import heapq
import random
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from planner.geo import Origin, enu_to_geodetic, geodetic_to_enu
from sim.errors import ControlError, SimConfigError
from sim.swarm.api import set_link_faults, set_vehicle_faults, vehicle_ports, vehicle_state
from sim.swarm.collision import BuildingChecker
from sim.swarm.config import SwarmConfig
from sim.swarm.fault_isolation import FaultIsolation
from sim.swarm.loop import SwarmLoop
from sim.swarm.proximity import ProximityMonitor
from sim.swarm.sockets import SwarmSockets
from sim.swarm.streams import StreamClock
from sim.vehicle.ardupilot import ArduCopter
from sim.vehicle.battery import BatteryArray, capacity_j
from sim.vehicle.custody import ParcelLedger
from sim.vehicle.personality import Px4
from sim.vehicle.physics import KinematicArray
from sim.vehicle.vehicle import Vehicle
from sim.wire.telemetry_fast import StreamFrame

__all__ = ["Swarm", "VehicleEvent"]

_AIRBORNE_M = 0.05
_FENCE_EVERY = 5


@dataclass(frozen=True)
class VehicleEvent:
    """One line of what happened: simulated time (s), system id, text, STATUSTEXT severity."""

    t_s: float
    sysid: int
    text: str
    severity: int

    def __str__(self) -> str:
        return f"t={self.t_s:9.2f}s vehicle {self.sysid}: {self.text}"


class Swarm:
    """``n`` simulated PX4 vehicles in one process (see the package docstring for the API)."""

    def __init__(self, config: SwarmConfig | None = None, **options) -> None:
        self.config = config or SwarmConfig(**options)
        cfg = self.config
        n = int(cfg.vehicles)
        self.n = n
        self.dt = 1.0 / cfg.rate_hz
        self.t = 0.0
        self.ticks = 0
        homes = self._homes()
        self.origin = cfg.world.origin if cfg.world is not None else Origin(*homes[0])
        self.home_enu = self.to_enu(np.array(homes))  # (n, 3) ENU metres; row i is vehicle i's home
        self.kin = KinematicArray(n, self.home_enu)
        self.kin.wind[:2] = cfg.wind_en
        self.batteries = BatteryArray(n, np.zeros(n), cfg.cost)
        self.airborne = np.zeros(n, dtype=bool)  # updated in place: the vehicles hold this array
        self.custody_ledger = ParcelLedger()
        self.buildings = BuildingChecker(cfg.world)
        self.proximity = ProximityMonitor(n, cfg.vehicle_radius_m, *cfg.separation_m)
        self.stations = np.zeros((0, 3))  # charging stations: ENU x, y (metres) and radius (metres)
        for lat, lon, radius in cfg.stations:
            p = self.to_enu([[lat, lon, self.origin.alt]])[0]
            self.stations = np.vstack([self.stations, [p[0], p[1], radius]])
        self.events: deque[VehicleEvent] = deque(maxlen=100_000)
        self.listeners: list[Callable[[VehicleEvent], None]] = []
        self._timers: list = []
        self._seq = 0
        self._watch = np.zeros(n, dtype=bool)
        self._watch_r = np.zeros(n)
        self._watch_dz = np.zeros(n)
        self._watch_fn: list = [None] * n
        self._touch = np.zeros(n, dtype=bool)
        self._touch_fn: list = [None] * n
        self._battery_level = np.zeros(n, dtype=np.int8)
        self._geo_tick = -1
        self._geo = np.zeros((n, 3))
        self.sockets = SwarmSockets(cfg)
        self._busy_missions: set[Vehicle] = set()
        self.on_close: list[Callable[[], None]] = []  # services in this loop (the control channel)
        self._closed = False
        self.utc_epoch_s = time.time()  # the vehicles' GPS (UTC) time at t = 0
        self.vehicles = [Vehicle(self, i, homes[i], kin=self.kin, batteries=self.batteries, airborne=self.airborne,
                                 homes=self.home_enu, params=cfg.params, first_sysid=cfg.sysid,
                                 personality=ArduCopter() if cfg.autopilot == "ardupilot" else Px4(),
                                 global_index=cfg.first_index + i)
                         for i in range(n)]
        self.isolation = FaultIsolation(self.vehicles, self.kin, self.home_enu, self.unwatch, self.record_event)
        rng = random.Random(cfg.seed)
        # every vehicle's streams share one phase: the high-rate messages of the whole swarm are due on the
        # same ticks and built in one numpy batch (with one coordinate conversion) per tick
        phase = rng.random() * 0.2
        self.stream_clock = StreamClock(n, np.full(n, phase), links=2 if cfg.tcp_port_base is None else 3)
        for v in self.vehicles:  # the Remote ID's messages in the same datagrams as the 1 Hz streams
            v.remote_id.delay(phase)
        self._remote_id_due = np.array([v.remote_id.next_due_s for v in self.vehicles])  # simulated s
        for v in self.vehicles:  # the rates in which the autopilot differs from PX4's
            for name, hz in v.personality.stream_rates_hz.items():
                for link in range(self.stream_clock.links):
                    self.stream_clock.set_interval(v.i, link, name, 1.0 / hz if hz > 0 else 0.0, 0.0)
        if cfg.speedup < 1.0:  # slow motion: keep HEARTBEAT at 1 Hz of wall time (MAVSDK drops a link after 3 s)
            self.stream_clock.interval["HEARTBEAT"][:] = cfg.speedup
        try:
            for v in self.vehicles:
                self.sockets.open_links(v, rng)
                cap = capacity_j(v.params["BAT_N_CELLS"], v.params["BAT1_CAPACITY"])
                self.batteries.capacity[v.i] = self.batteries.energy[v.i] = cap
        except BaseException:
            self.close()
            raise
        self.loop = SwarmLoop(self, cfg.speedup)

    # ---- set-up ------------------------------------------------------------------------------------
    def _homes(self) -> list[tuple[float, float, float]]:
        cfg = self.config
        if cfg.homes is not None:
            return [tuple(map(float, h)) for h in cfg.homes[: cfg.vehicles]]
        o = Origin(*cfg.home)
        out = []
        for i in range(cfg.vehicles):
            e, nth = (i % 10) * cfg.spacing_m, (i // 10) * cfg.spacing_m
            lat, lon, alt = enu_to_geodetic(e, nth, 0.0, o)
            out.append((float(lat), float(lon), float(cfg.home[2])))
        return out

    # ---- clocks, conversions -----------------------------------------------------------------------
    def wall_s(self) -> float:
        return time.monotonic()

    def to_enu(self, latlonalt) -> np.ndarray:
        """(m, 3) [lat deg, lon deg, alt m AMSL] -> (m, 3) ENU metres of the swarm frame."""
        p = np.atleast_2d(np.asarray(latlonalt, dtype=float))
        x, y, z = geodetic_to_enu(p[:, 0], p[:, 1], p[:, 2], self.origin)
        return np.column_stack([x, y, z])

    def geodetic_of(self, point) -> tuple[float, float, float]:
        lat, lon, alt = enu_to_geodetic(float(point[0]), float(point[1]), float(point[2]), self.origin)
        return float(lat), float(lon), float(alt)

    def geodetic(self, i: int) -> np.ndarray:
        """lat, lon (deg), alt (m AMSL) of vehicle row ``i`` now (all rows converted once per tick)."""
        if self._geo_tick != self.ticks:
            p = self.kin.pos
            lat, lon, alt = enu_to_geodetic(p[:, 0], p[:, 1], p[:, 2], self.origin)
            self._geo = np.column_stack([lat, lon, alt])
            self._geo_tick = self.ticks
        return self._geo[i]

    # ---- services for the vehicles -----------------------------------------------------------------
    def schedule(self, delay_s: float, fn: Callable[[], None], i: int | None = None) -> None:
        """Call ``fn`` after ``delay_s`` simulated seconds (``i``: the vehicle row it belongs to, which
        is faulted alone if ``fn`` fails)."""
        self._seq += 1
        delay = delay_s if delay_s > 0 else 0.0  # also a NaN
        heapq.heappush(self._timers, (self.t + delay, self._seq, fn, i))

    def watch(self, i: int, radius_m: float, dz_m: float, then: Callable[[], None]) -> None:
        """Call ``then`` once vehicle ``i`` is within ``radius_m`` horizontally and ``dz_m`` vertically
        of its target (replaces an earlier watch)."""
        self._watch[i], self._watch_r[i], self._watch_dz[i], self._watch_fn[i] = True, radius_m, dz_m, then
        self._touch[i] = False

    def unwatch(self, i: int) -> None:
        """Forget vehicle ``i``'s arrival and touchdown watches (it crashed)."""
        self._watch[i] = self._touch[i] = False
        self._watch_fn[i] = self._touch_fn[i] = None

    def watch_touchdown(self, i: int, then: Callable[[], None]) -> None:
        self._touch[i], self._touch_fn[i] = True, then
        self._watch[i] = False

    def record_event(self, sysid: int, text: str, severity: int) -> None:
        ev = VehicleEvent(round(self.t, 3), sysid, text, severity)
        self.events.append(ev)
        for fn in self.listeners:
            fn(ev)

    def set_stream_interval(self, i: int, link: int, name: str, interval_s: float | None) -> None:
        self.stream_clock.set_interval(i, link, name, interval_s, self.t)

    def _stream_frame(self) -> StreamFrame:
        kin = self.kin
        gps_lost = np.fromiter((v.faults.gps_loss for v in self.vehicles), dtype=bool, count=self.n)
        return StreamFrame(self.t, kin.pos, kin.vel, kin.heading, kin.wind, self._geo_now, self.home_enu[:, 2],
                           gps_lost, self.airborne, kin.active)

    def _geo_now(self) -> np.ndarray:
        """(n, 3) lat, lon, alt of every vehicle now (converted once per tick, when first asked)."""
        self.geodetic(0)
        return self._geo

    # ---- the loop ----------------------------------------------------------------------------------
    def step(self) -> None:
        """One tick (see the module docstring)."""
        self.loop.run_calls()
        self.sockets.read(self.t, 0.0)
        self._deliver()
        self._physics()
        self._fire_timers()
        self.stream_clock.send_due(self.t, self.vehicles, self._stream_frame, self._stream_failed)
        self._send_remote_ids()
        if self.ticks % int(round(1.0 / self.dt)) == 0:
            for v in self.vehicles:
                self.isolation.guard(v.i, "slow tick", v.slow_tick)
                self._remote_id_due[v.i] = v.remote_id.next_due_s  # a SET_MESSAGE_INTERVAL, DID_ENABLE
        self.sockets.flush(self.t)

    def serve(self, timeout_s: float) -> None:
        """Read the sockets that have data, waiting at most ``timeout_s`` wall seconds (the loop's pacing)."""
        self.sockets.read(self.t, timeout_s)

    def _stream_failed(self, i: int, name: str, exc: Exception) -> None:
        self.isolation.fault(i, f"building {name}", exc)

    def _send_remote_ids(self) -> None:
        """The OPEN_DRONE_ID messages due (:mod:`sim.vehicle.remote_id`): one comparison over the swarm, a call only
        for the vehicles with something due."""
        due = self._remote_id_due
        for i in np.nonzero(due <= self.t)[0].tolist():
            v = self.vehicles[i]
            self.isolation.guard(i, "remote id", v.send_remote_id)
            due[i] = v.remote_id.next_due_s

    def _deliver(self) -> None:
        pending = self.sockets.pending
        for link in list(pending):
            v = link.owner
            for msg, addr in link.receive(self.t):
                try:
                    v.inbox.handle(msg, link, addr)
                except Exception as exc:  # noqa: BLE001 - a bad message must not stop the swarm
                    self.isolation.report(v.i, f"handling {msg.get_type()}", exc)
                if msg.get_type().startswith("MISSION_"):
                    self._busy_missions.add(v)
            if not link.inbound.pending:
                pending.discard(link)
        for v in list(self._busy_missions):
            self.isolation.guard(v.i, "mission timers", v.inbox.poll_missions)
            if v.inbox.missions.next_deadline() is None:
                self._busy_missions.discard(v)

    def _physics(self) -> None:
        kin, bat, dt = self.kin, self.batteries, self.dt
        self.isolation.sane_targets()
        air = kin.step(dt)
        self.t += dt
        self.ticks += 1
        agl = kin.pos[:, 2] - kin.ground
        was_airborne = self.airborne.copy()
        self.airborne[:] = (agl > _AIRBORNE_M) | (kin.falling & (agl > 0.0))
        bat.drain(air, self.airborne & ~kin.frozen, dt)
        if len(self.stations):
            st = self.stations
            d = np.hypot(kin.pos[:, None, 0] - st[None, :, 0], kin.pos[:, None, 1] - st[None, :, 1])
            on_station = (d <= self.stations[None, :, 2]).any(axis=1)
            charging = on_station & ~self.airborne & ~kin.active & ~kin.frozen
            bat.recharge(charging, dt)
        self._battery_failsafes(was_airborne)
        landed_hard = np.nonzero(kin.falling & ~self.airborne & was_airborne)[0]
        for i in landed_hard:
            self.isolation.guard(i, "crash", self.vehicles[i].failsafes.crash, "hit the ground without thrust")
        for i, k in self.buildings.hits(kin.pos, self.airborne & ~kin.frozen):
            self.isolation.guard(i, "crash", self.vehicles[i].failsafes.crash, f"hit building {self.buildings.name(k)}")
        self._encounters()
        self._arrivals()
        if self.ticks % _FENCE_EVERY == 0:
            for v in self.vehicles:
                if v.fence_enabled and not v.fence.empty and self.airborne[v.i]:
                    what = v.fence.check(kin.pos[v.i])
                    if what:
                        self.isolation.guard(v.i, "geofence", v.failsafes.fence_breached, what)

    def _encounters(self) -> None:
        """Vehicles meeting: a near miss goes to the event log of both, a collision crashes both."""
        began, collided = self.proximity.step(self.t, self.kin.pos, self.airborne & ~self.kin.frozen)
        for e in began:
            if e.kind == "near-miss":
                a, b = self.vehicles[e.a], self.vehicles[e.b]
                text = "near miss with vehicle {}: {:.1f} m horizontal, {:.1f} m vertical"
                self.record_event(a.sysid, text.format(b.sysid, e.min_horizontal_m, e.min_vertical_m), 4)
                self.record_event(b.sysid, text.format(a.sysid, e.min_horizontal_m, e.min_vertical_m), 4)
        for e in collided:
            a, b = self.vehicles[e.a], self.vehicles[e.b]
            self.isolation.guard(e.a, "crash", a.failsafes.crash, f"collided with vehicle {b.sysid}")
            self.isolation.guard(e.b, "crash", b.failsafes.crash, f"collided with vehicle {a.sysid}")

    def _battery_failsafes(self, was_airborne: np.ndarray) -> None:
        bat = self.batteries
        frac = bat.fraction
        level = np.zeros(self.n, dtype=np.int8)
        level[frac <= bat.low_thr] = 1
        level[frac <= bat.crit_thr] = 2
        level[frac <= bat.emergency_thr] = 3
        for i in np.nonzero(level != self._battery_level)[0]:
            v = self.vehicles[i]
            if level[i] > self._battery_level[i]:
                self.isolation.guard(i, "battery failsafe", v.failsafes.check_battery, float(frac[i]))
            else:
                self.isolation.guard(i, "battery", v.failsafes.battery_recharged)
            self._battery_level[i] = level[i]
        empty = np.nonzero((self.batteries.energy <= 0) & self.airborne & ~self.kin.falling)[0]
        for i in empty:
            self.vehicles[i].event("battery empty: motors stopped", "emergency")
            self.kin.falling[i] = True
            self.kin.active[i] = False

    def _arrivals(self) -> None:
        kin = self.kin
        if self._watch.any():
            err = kin.target - kin.pos
            near = self._watch & (np.hypot(err[:, 0], err[:, 1]) <= self._watch_r) \
                & (np.abs(err[:, 2]) <= self._watch_dz)
            for i in np.nonzero(near)[0]:
                self._watch[i] = False
                fn, self._watch_fn[i] = self._watch_fn[i], None
                self.isolation.guard(i, "arrival", fn)
        if self._touch.any():
            down = self._touch & ~self.airborne
            for i in np.nonzero(down)[0]:
                self._touch[i] = False
                fn, self._touch_fn[i] = self._touch_fn[i], None
                self.isolation.guard(i, "touchdown", fn)

    def _fire_timers(self) -> None:
        while self._timers and self._timers[0][0] <= self.t:
            _, _, fn, i = heapq.heappop(self._timers)
            if i is None:
                fn()
            else:
                self.isolation.guard(i, "timer", fn)

    # ---- running (the loop's) -------------------------------------------------------------------------
    def run_for(self, sim_seconds: float) -> None:
        """Step for ``sim_seconds`` of simulated time in this thread, at the configured speedup."""
        self.loop.run_for(sim_seconds)

    def start(self) -> Swarm:
        """Run the loop in a background thread until :meth:`stop`."""
        self.loop.start()
        return self

    def stop(self) -> None:
        """Stop the loop thread (if any) and close every socket."""
        self.loop.stop()
        self.close()

    def __enter__(self) -> Swarm:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def call(self, fn: Callable, timeout_s: float = 10.0):
        """Run ``fn()`` inside the loop (between ticks) and return its result."""
        return self.loop.call(fn, timeout_s)

    @property
    def error(self) -> BaseException | None:
        """The exception that killed the loop thread, or None."""
        return self.loop.error

    def close(self) -> None:
        """Close every socket (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self.sockets.close_links(getattr(self, "vehicles", []))
        for fn in self.on_close:
            fn()
        self.sockets.close()
        loop = getattr(self, "loop", None)  # not yet made when a socket of the constructor failed
        if loop is not None:
            loop.fail_calls("the swarm was stopped")

    # ---- the public API: safe from any thread (each runs inside the loop) ---------------------------
    def vehicle(self, i: int) -> Vehicle:
        """The :class:`~sim.vehicle.vehicle.Vehicle` at index ``i`` (for reading in the loop thread only)."""
        if not 0 <= int(i) < self.n:
            raise ControlError(f"no vehicle {i}: the swarm has vehicles 0..{self.n - 1}")
        return self.vehicles[int(i)]

    def ports(self, i: int) -> dict[str, int]:
        """Bound and remote UDP ports of vehicle ``i``: gcs, gcs_remote, api, api_remote (and tcp)."""
        return vehicle_ports(self.vehicle(i))

    def state(self, i: int) -> dict:
        """A snapshot of vehicle ``i``: mode, armed, position, battery, mission progress, faults."""
        return self.call(lambda: self.state_now(i))

    def state_now(self, i: int) -> dict:
        """:meth:`state` in the loop's own thread (the control channel's ``state`` op)."""
        v = self.vehicle(i)
        return vehicle_state(v, self.t, self.geodetic(v.i), bool(self.airborne[v.i]), self.batteries)

    def time_s(self) -> float:
        """Simulated seconds since start."""
        return self.t

    def event_log(self, sysid: int | None = None) -> list[str]:
        """Every event so far as text lines, optionally of one system id."""
        return self.call(lambda: [str(e) for e in self.events if sysid is None or e.sysid == sysid])

    def encounters(self) -> list[dict]:
        """Every loss of separation so far (see :mod:`sim.swarm.proximity`): ``t_s``, ``vehicles`` (sysids),
        ``min_horizontal_m``, ``min_vertical_m``, ``min_3d_m``, ``kind`` ("near-miss" | "collision")."""
        return self.call(lambda: [e.to_dict([v.sysid for v in self.vehicles]) for e in self.proximity.records()])

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float = 30.0, poll_s: float = 0.02) -> bool:
        """Poll ``predicate()`` (run inside the loop) until true or ``timeout_s`` wall seconds pass."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if self.call(predicate):
                return True
            time.sleep(poll_s)
        return bool(self.call(predicate))

    def set_link_faults(self, vehicle: int | None = None, link: str | None = None, **faults) -> None:
        """Set link faults (``loss``, ``delay_s``, ``jitter_s``, ``duplicate``, ``reorder``, ``outages``)
        on one vehicle or all (``vehicle=None``), one link ("gcs", "api") or both. Outage windows
        are absolute simulated times ``[(start_s, end_s), ...]``."""
        self.call(lambda: set_link_faults(self.select(vehicle), link, faults))

    def set_vehicle_faults(self, vehicle: int | None = None, *, battery_failure: bool | None = None,
                           motor_failure: bool | None = None, gps_loss: bool | None = None,
                           remote_id_failure: bool | None = None) -> None:
        """Switch vehicle faults on (or off) for one vehicle or all; takes effect at the next tick.
        ``remote_id_failure``: the Remote ID module reports PRE_ARM_FAIL_GENERIC (:mod:`sim.vehicle.remote_id`)."""

        def switch() -> None:
            for v in self.select(vehicle):
                set_vehicle_faults(v, self.batteries, battery_failure, motor_failure, gps_loss, remote_id_failure)

        self.call(switch)

    def select(self, vehicle: int | None) -> list[Vehicle]:
        """Vehicle ``vehicle`` (an index) as a list, or every vehicle when None."""
        return list(self.vehicles) if vehicle is None else [self.vehicle(vehicle)]

    def add_parcel(self, parcel: str, lat: float | None = None, lon: float | None = None,
                   enu: Iterable[float] | None = None) -> None:
        """Put parcel ``parcel`` on the ground at lat/lon (degrees) or at an ENU point (metres)."""
        self.call(lambda: self.place_parcel(str(parcel), lat, lon, enu))

    def place_parcel(self, parcel: str, lat: float | None, lon: float | None, enu: Iterable[float] | None) -> None:
        """:meth:`add_parcel` in the loop's own thread; at lat/lon the parcel is on the ground of the
        vehicle nearest to it (the ground is flat per vehicle)."""
        if enu is not None:
            p = np.asarray(list(enu), dtype=float)[:3]
        elif lat is not None and lon is not None:
            p = self.to_enu([[lat, lon, self.origin.alt]])[0]
            p[2] = self._ground_at(p)
        else:
            raise ControlError("add_parcel needs lat and lon, or enu")
        self.custody_ledger.place(parcel, p, self.t, self.geodetic_of(p))

    def _ground_at(self, p) -> float:
        d = np.hypot(self.kin.pos[:, 0] - p[0], self.kin.pos[:, 1] - p[1])
        return float(self.kin.ground[int(np.argmin(d))])

    def add_station(self, lat: float, lon: float, radius_m: float = 5.0) -> None:
        """A charging station: a vehicle landed and disarmed within ``radius_m`` metres recharges."""
        if not radius_m > 0:
            raise SimConfigError(f"a station radius must be > 0 m, got {radius_m}")

        def add() -> None:
            p = self.to_enu([[lat, lon, self.origin.alt]])[0]
            self.stations = np.vstack([self.stations, [p[0], p[1], radius_m]])

        self.call(add)

    def custody(self, parcel: str | None = None) -> list[dict]:
        """The chain of custody (events, oldest first) of one parcel, or of all."""
        return self.call(lambda: self.custody_ledger.chain(parcel))

    def parcels(self) -> dict[str, dict]:
        """Every parcel's current holder (system id or None) and ENU position."""
        return self.call(self.custody_ledger.parcels)

    def load_mission(self, i: int, items, mission_type: int = 0) -> None:
        """Store a plan (``missions.items.MissionItem`` list) on vehicle ``i`` without the protocol."""
        self.call(lambda: self.vehicle(i).inbox.load_plan(list(items), mission_type))

    def command(self, i: int, fn: Callable) -> object:
        """Run ``fn(vehicle)`` inside the loop (for in-process tests and benchmarks)."""
        return self.call(lambda: fn(self.vehicle(i)))

    def energy(self, i: int) -> dict:
        """Battery figures of vehicle ``i`` (joules, see :mod:`sim.vehicle.battery`)."""
        return self.call(lambda: self.batteries.report(self.vehicle(i).i))
