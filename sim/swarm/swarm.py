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

Mission protocol timers (re-requests, give-up) run on the wall clock: they are about the peer's
latency, which is real; everything else (physics, rates, hold times, faults) runs on simulated time.
"""

from __future__ import annotations

import heapq
import random
import selectors
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.geo import Origin, enu_to_geodetic, geodetic_to_enu
from sim.swarm.collision import BuildingChecker
from sim.swarm.api import SwarmApi
from sim.swarm.config import SwarmConfig
from sim.swarm.fault_isolation import FaultIsolation
from sim.swarm.loop import SwarmLoop
from sim.swarm.proximity import ProximityMonitor
from sim.swarm.sockets import SwarmSockets
from sim.swarm.streams import StreamClock
from sim.vehicle.ardupilot import ArduCopter
from sim.vehicle.battery import Batteries, capacity_j
from sim.vehicle.custody import ParcelLedger
from sim.vehicle.personality import Px4
from sim.vehicle.physics import Kinematics
from sim.vehicle.vehicle import Vehicle
from sim.wire.link import Link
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


class Swarm(SwarmLoop, SwarmApi, FaultIsolation, SwarmSockets):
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
        self.kin = Kinematics(n, self.home_enu)
        self.kin.wind[:2] = cfg.wind_en
        self.batteries = Batteries(n, np.zeros(n), cfg.cost)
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
        self.dirty: set[Link] = set()
        self._pending: set[Link] = set()
        self._busy_missions: set[Vehicle] = set()
        self._calls: deque = deque()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.error: BaseException | None = None
        self.selector = selectors.DefaultSelector()
        self.on_close: list[Callable[[], None]] = []  # services in this loop (the control channel)
        self.utc_epoch_s = time.time()  # the vehicles' GPS (UTC) time at t = 0
        self.vehicles = [Vehicle(self, i, homes[i], kin=self.kin, batteries=self.batteries, airborne=self.airborne,
                                 homes=self.home_enu, params=cfg.params, first_sysid=cfg.sysid,
                                 personality=ArduCopter() if cfg.autopilot == "ardupilot" else Px4(),
                                 global_index=cfg.first_index + i)
                         for i in range(n)]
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
                self._open_links(v, rng)
                cap = capacity_j(v.params["BAT_N_CELLS"], v.params["BAT1_CAPACITY"])
                self.batteries.capacity[v.i] = self.batteries.energy[v.i] = cap
        except BaseException:
            self.close()
            raise
        self._wall0 = time.monotonic()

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
        self._run_calls()
        self._read_sockets(0.0)
        self._deliver()
        self._physics()
        self._fire_timers()
        self.stream_clock.send_due(self.t, self.vehicles, self._stream_frame,
                                   lambda i, name, exc: self._fault(i, f"building {name}", exc))
        self._send_remote_ids()
        if self.ticks % int(round(1.0 / self.dt)) == 0:
            for v in self.vehicles:
                self._guard(v.i, "slow tick", v.slow_tick)
                self._remote_id_due[v.i] = v.remote_id.next_due_s  # a SET_MESSAGE_INTERVAL, DID_ENABLE
        for link in list(self.dirty):
            link.flush(self.t)
            if link.idle:
                self.dirty.discard(link)

    def _send_remote_ids(self) -> None:
        """The OPEN_DRONE_ID messages due (:mod:`sim.vehicle.remote_id`): one comparison over the swarm, a call only
        for the vehicles with something due."""
        due = self._remote_id_due
        for i in np.nonzero(due <= self.t)[0].tolist():
            v = self.vehicles[i]
            self._guard(i, "remote id", v.send_remote_id)
            due[i] = v.remote_id.next_due_s

    def _read_sockets(self, timeout: float) -> None:
        for key, _ in self.selector.select(timeout):
            if key.data is None:
                continue
            if callable(key.data):
                key.data()
                continue
            _v, link = key.data
            link.read_socket(self.t)
            self._pending.add(link)

    def _deliver(self) -> None:
        for link in list(self._pending):
            v = link.owner
            for msg, addr in link.receive(self.t):
                try:
                    v.handle(msg, link, addr)
                except Exception as exc:  # noqa: BLE001 - a bad message must not stop the swarm
                    self._report(v.i, f"handling {msg.get_type()}", exc)
                if msg.get_type().startswith("MISSION_"):
                    self._busy_missions.add(v)
            if not link.inbound.pending:
                self._pending.discard(link)
        for v in list(self._busy_missions):
            self._guard(v.i, "mission timers", v.poll_missions)
            if v.missions.next_deadline() is None:
                self._busy_missions.discard(v)

    def _physics(self) -> None:
        kin, bat, dt = self.kin, self.batteries, self.dt
        self._sane_targets()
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
            self._guard(i, "crash", self.vehicles[i].crash, "hit the ground without thrust")
        for i, k in self.buildings.hits(kin.pos, self.airborne & ~kin.frozen):
            self._guard(i, "crash", self.vehicles[i].crash, f"hit building {self.buildings.name(k)}")
        self._encounters()
        self._arrivals()
        if self.ticks % _FENCE_EVERY == 0:
            for v in self.vehicles:
                if v.fence_enabled and not v.fence.empty and self.airborne[v.i]:
                    what = v.fence.check(kin.pos[v.i])
                    if what:
                        self._guard(v.i, "geofence", v.fence_breached, what)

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
            self._guard(e.a, "crash", a.crash, f"collided with vehicle {b.sysid}")
            self._guard(e.b, "crash", b.crash, f"collided with vehicle {a.sysid}")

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
                self._guard(i, "battery failsafe", v.check_battery, float(frac[i]))
            else:
                self._guard(i, "battery", v.battery_recharged)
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
                self._guard(i, "arrival", fn)
        if self._touch.any():
            down = self._touch & ~self.airborne
            for i in np.nonzero(down)[0]:
                self._touch[i] = False
                fn, self._touch_fn[i] = self._touch_fn[i], None
                self._guard(i, "touchdown", fn)

    def _fire_timers(self) -> None:
        while self._timers and self._timers[0][0] <= self.t:
            _, _, fn, i = heapq.heappop(self._timers)
            if i is None:
                fn()
            else:
                self._guard(i, "timer", fn)

    def close(self) -> None:
        """Close every socket (idempotent)."""
        if getattr(self, "_closed", False):
            return
        self._closed = True
        for v in getattr(self, "vehicles", []):
            for link in v.links:
                try:
                    self.selector.unregister(link.sock)
                except (KeyError, ValueError):
                    pass
                link.close()
        for fn in getattr(self, "on_close", []):
            fn()
        self.selector.close()
        while self._calls:
            fn, fut = self._calls.popleft()
            fut.set_exception(RuntimeError("the swarm was stopped"))
