"""The driver: one loop, in one thread, that runs the dispatch core over the vehicle links.

:class:`Dispatcher` is the API the command line, the demo and the HTTP service use: ``run()`` (until
every parcel is delivered or lost, or ``stop()``), ``submit(job)``, ``cancel(id)`` and
``add_no_fly(zone)`` from any thread while it runs (they go through its
:class:`~fleet.dispatch.requests.RequestQueue`, which the loop drains), ``status()``, ``resume(db)``.

Every ``poll_s`` (50 ms) the loop carries out the queued requests, hands the core a
:class:`~fleet.dispatch.events.Snapshot` of each vehicle (:class:`fleet.telemetry.VehicleLinks` keeps
them up to date from the links' reader threads) and a tick, and carries out the actions it returns. The
MAVLink work of an action (fence, rally and mission upload with read-back, arm, start; a read-back on
resume) runs as a chain of the mission client's futures, advanced by the same loop without blocking
it, so one slow upload never holds up another vehicle's telemetry, and there is no thread per drone.
Each turn also sends the operation's Remote ID as a ground station does (OPEN_DRONE_ID_SYSTEM with the
depot as the operator's position, OPERATOR_ID; once a second of the vehicles' clock), asks each vehicle
for its BASIC_ID until one is heard, and gives each snapshot its Remote ID verdict
(:func:`fleet.remote_id.remote_id_fault`), which the core refuses a leg on.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import replace
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from fleet.airspace import DEFAULT_USS_BASE_URL
from fleet.dispatch.core import DispatchCore
from fleet.dispatch.events import (
    Action,
    IoDone,
    Notify,
    ReadBack,
    Snapshot,
    Start,
    Tick,
    Upload,
)
from fleet.dispatch.options import DispatchOptions, RunFinished, assign_vehicles
from fleet.dispatch.parcels import Spots
from fleet.dispatch.preflight import predict, predicted_schedule
from fleet.dispatch.read_model import Publisher, ReadModel
from fleet.dispatch.requests import RequestHandler, RequestKind, RequestQueue
from fleet.dispatch.run_timetable import Reason
from fleet.dispatch.store import DispatchStore
from fleet.dispatch.vehicle_io import (
    BASIC_ID_RATE_HZ,
    TELEMETRY_RATES_HZ,
    IoChain,
    mode_step,
    operator_broadcast,
    start_steps,
)
from fleet.dispatch.zone_windows import world_at
from fleet.instance import Instance
from fleet.jobs import Job
from fleet.legs import PathLegs
from fleet.remote_id import OperatorBroadcast, remote_id_fault, remote_id_pending
from fleet.schedule import Schedule
from fleet.schedulers import solve
from fleet.schedulers.retime import retime_schedule
from fleet.telemetry import VehicleLinks, VehicleSpec
from missions.errors import MissionError
from missions.modes import ARDUPILOT, Meaning
from planner import Prism, World
from planner.kinematics import DEFAULT_KINEMATICS

__all__ = ["Dispatcher"]

class Dispatcher:
    """See the module docstring. ``on_event(kind, data)`` sees every notification (progress display, the
    demo's fault injection); it runs in the loop's thread: keep it short.

    A new run: ``Dispatcher(world, instance, vehicles, db_path, options).run()``; after a crash:
    ``Dispatcher.resume(db_path).run()``."""

    def __init__(self, world: World, instance: Instance, vehicles: Sequence[VehicleSpec], db_path: str | Path,
                 options: DispatchOptions | None = None,
                 on_event: Callable[[str, dict[str, Any]], None] | None = None,
                 links: VehicleLinks | None = None, *, force_new: bool = False, poll_s: float = 0.05) -> None:
        options = options or DispatchOptions()
        self.world, self.instance, self.options = world, instance, options
        self.specs = list(vehicles)
        assign_vehicles(instance, vehicles)  # refuse a mismatch before anything is opened
        self.db_path, self.force_new, self.poll_s = str(db_path), force_new, poll_s
        self.on_event = on_event or (lambda kind, data: None)
        self._links = links  # opened when first used (run): see links
        self._own_links = links is None
        self._links_lock = threading.Lock()
        self.core: DispatchCore | None = None
        #: the loop's state as of its last turn, for other threads (:mod:`fleet.dispatch.read_model`);
        #: None until the core is built (by :meth:`run`, or :meth:`resume`)
        self.read_model: ReadModel | None = None
        self._publisher = Publisher()
        self._published = threading.Condition()  # notified at each publication (next_read_model)
        self.schedule: Schedule | None = None
        #: what other threads ask of the loop (:mod:`fleet.dispatch.requests`)
        self.requests = RequestQueue()
        self._stop = threading.Event()
        self._io: dict[str, IoChain] = {}
        self._texts_seen: dict[str, int] = {}
        self._track_saved: dict[str, int] = {}
        self._paths: dict = {}  # the planner cache: filled by the prediction, used by the core's legs
        self.prediction: dict[str, Any] | None = None
        self._epoch_unix_s = time.time()
        # what is planned before the run: the world as it will be at the start (its windowed zones due then)
        start_unix_s = self._epoch_unix_s if options.start_unix_s is None else options.start_unix_s
        self._start_world = world_at(world, start_unix_s, options.zone_lead_s)
        self._spots = Spots(self._start_world, instance, instance.table(), options.pad_spacing_m)
        self._operator: OperatorBroadcast | None = None  # the ground's Remote ID messages (run)
        self._basic_id_asked: dict[str, float] = {}  # vehicle -> when BASIC_ID was last asked for (vehicles' clock)
        #: the address the run's intents name as their USS (``skyrelay serve`` sets its own)
        self.uss_base_url = DEFAULT_USS_BASE_URL

    @classmethod
    def resume(cls, db_path: str | Path, on_event: Callable[[str, dict[str, Any]], None] | None = None,
               links: VehicleLinks | None = None) -> Dispatcher:
        """The run recorded in ``db_path``, ready to :meth:`run` on from where it was. A finished run
        raises :class:`~fleet.dispatch.options.RunFinished` saying so (nothing is re-attached or written)."""
        store = DispatchStore.open(db_path)
        if store.finished():
            jobs = store.jobs().values()
            store.close()
            raise RunFinished(f"{db_path}: this run is finished ({sum(j.status == 'delivered' for j in jobs)} "
                                f"delivered, {sum(j.status == 'lost' for j in jobs)} lost); nothing to resume")
        core = DispatchCore.open(store)
        d = cls(core.world, core.instance, core.specs, db_path, core.options, on_event, links)
        d.core, d.schedule = core, core.schedule
        d._publish()  # readable before it runs (the service's intake on a resumed run)
        return d

    # ---- the API ----------------------------------------------------------------------------------
    @property
    def links(self) -> VehicleLinks:
        """Opened at first use (:meth:`run`): readers opened before :meth:`plan_schedule` took half its time.

        Under a lock: the service asks for the clock from its own thread while :meth:`run` opens the
        links in the loop's; two openings bound two readers to one ``udpin`` port, the vehicles'
        heartbeats went to the one nobody waited on and a resumed run stood still."""
        with self._links_lock:
            if self._links is None:
                self._links = VehicleLinks(self.specs)
            return self._links

    @property
    def store(self) -> DispatchStore | None:
        return self.core.store if self.core else None

    @property
    def table(self):
        return self.core.table if self.core else self.instance.table()

    def plan_schedule(self) -> Schedule:
        """Schedule the instance with :data:`DispatchOptions.algorithm`; with ``retime`` (the default),
        re-time it with the legs as they will be flown (planned around the buildings at the cruise
        altitude, timed take-off to disarm by :mod:`fleet.timing`), so that its times predict the flight.
        The battery is not re-checked there (each leg was feasible in the scheduler's own model), and the
        re-timed plan hands off as the dispatcher does: a job's next leg may start once its parcel is
        put down (``"dropped"``), not when the previous drone is home. Then the run is flown on paper
        through the airspace (:func:`fleet.dispatch.preflight.predict`): the predicted makespan with the
        holds the intents need, stored with the run (``meta.prediction``)."""
        o = self.options
        schedule = solve(self.instance, o.algorithm, seed=o.seed)
        if o.retime:
            legs = PathLegs(self._start_world, o.speed_mps, kinematics=DEFAULT_KINEMATICS,
                            cruise_alt_m=o.cruise_alt_m, clearance=o.clearance_m)
            schedule = retime_schedule(replace(schedule, handoff="dropped"), legs, capacity_s=1e9)
        self.schedule = schedule
        self.prediction = predict(self._start_world, self.instance, schedule,
                                  assign_vehicles(self.instance, self.specs), o, self._paths)
        return schedule

    @property
    def planned_schedule(self) -> Schedule | None:
        """The plan to read beside the flight: the schedule at the times of the timetable the run was
        flown by (:mod:`fleet.dispatch.departures`, made once the first uploads were measured), else at
        its predicted times (:func:`~fleet.dispatch.preflight.predicted_schedule`) once
        :meth:`plan_schedule` has flown it on paper, else the schedule as made."""
        if self.schedule is None:
            return None
        epoch = next((e for e in self.core.store.events("timetable") if e.data["reason"] == Reason.EPOCH.value),
                     None) if self.core is not None else None
        if epoch is not None and epoch.data.get("ops"):  # the timetable flown by (the measured uploads in it)
            ops = {}
            for key, times in epoch.data["ops"].items():
                job, idx = key.rsplit(".", 1)
                if job in self.core.job_index:
                    ops[self.core.op_id(job, int(idx))] = tuple(times)
            makespan_s = epoch.data["end_s"] - epoch.data["epoch_s"]
            return predicted_schedule(self.schedule, {"ops": ops, "makespan_s": makespan_s})
        if not self.prediction:
            return self.schedule
        return predicted_schedule(self.schedule, self.prediction)

    def depot_spot(self, job: int) -> tuple[float, float, float]:
        """Where job ``job``'s parcel waits at its depot (ENU metres): place it there."""
        return (self.core.spots if self.core else self._spots).depot_spot(job)

    def order_spot(self, job_id: str) -> tuple[float, float, float]:
        """Where order ``job_id``'s parcel waits at its depot (ENU metres), by its id. For an ``on_event``
        callback, which runs in the loop's thread, where an order just added is already known (the turn's
        read model is published at its end); other threads read :attr:`read_model`'s ``depot_spot``."""
        return self.core.spots.depot_spot(self.core.job_index[job_id])

    def pickup(self, op: int) -> tuple[float, float, float]:
        return (self.core.spots if self.core else self._spots).pickup(op)

    def dropoff(self, op: int) -> tuple[float, float, float]:
        return (self.core.spots if self.core else self._spots).dropoff(op)

    def stop(self) -> None:
        """End :meth:`run` at the next loop turn; the store keeps the run for a resume."""
        self._stop.set()

    def close(self) -> None:
        if self._own_links and self._links is not None:
            self._links.close()
        if self.core is not None:
            self.core.store.close()

    # ---- requests from other threads (carried out by the loop: fleet.dispatch.requests) ----------------
    def submit(self, job: Job, timeout_s: float = 30.0) -> str:
        """Add an order to the running plan (from any thread); returns its id once it is scheduled.
        Raises the core's error (duplicate id, destination outside the cells)."""
        return self.requests.ask(RequestKind.ORDER, job, timeout_s)

    def submit_all(self, jobs: Sequence[Job]) -> list[Future]:
        """Add orders to the running plan together, without waiting (from any thread): one future per
        job, its id once it is scheduled or the core's error. Orders waiting together are added in one go
        (one table extension and one re-schedule)."""
        return [self.requests.put(RequestKind.ORDER, job) for job in jobs]

    def add_no_fly(self, zone: Prism, timeout_s: float = 30.0) -> list[str]:
        """A new no-fly zone, now; returns the vehicles asked to re-plan their flight under way."""
        return self.requests.ask(RequestKind.NO_FLY, zone, timeout_s)

    def lift_no_fly(self, zone: Prism, timeout_s: float = 30.0) -> str:
        """The no-fly zone of ``zone.id`` applies no more (from now on legs are planned without it)."""
        return self.requests.ask(RequestKind.NO_FLY_LIFTED, zone, timeout_s)

    def cancel(self, job_id: str, timeout_s: float = 30.0) -> str:
        """Withdraw an order still at its pickup (from any thread); raises
        :class:`~fleet.dispatch.options.DispatchError` for an unknown id or a parcel that has left."""
        return self.requests.ask(RequestKind.CANCEL, job_id, timeout_s)

    def status(self) -> dict[str, int]:
        """Counts for a live display (:meth:`DispatchCore.status`); empty before the core is built."""
        if self.core is None:
            return {}
        if self.requests.on_loop_thread():
            return self.core.status()
        return self.requests.ask(RequestKind.STATUS, None, 10.0)

    def intents_geojson(self) -> dict[str, Any] | None:
        """``intents.geojson``: the run's operational intents (ASTM F3548 Volume4D shape, lon/lat, WGS84
        altitudes, ISO 8601 times from the wall time at which the vehicles' clock read 0); None without
        an airspace."""
        if self.core is None or self.core.slots is None:
            return None
        if not self.requests.loop_started or self.requests.on_loop_thread() or self._stop.is_set():
            return self._intents_document()
        return self.requests.ask(RequestKind.INTENTS, None, 10.0)  # the loop changes the reservations: read them there

    def _intents_document(self) -> dict[str, Any]:
        """:meth:`intents_geojson` where the reservations may be read (the loop's thread, or no loop)."""
        return self.core.slots.geojson(self._epoch_unix_s, run_id=self.core.store.run_id(),
                                       uss_base_url=self.uss_base_url)

    @property
    def epoch_unix_s(self) -> float:
        """The Unix time at which the vehicles' clock read 0 (set when :meth:`run` starts): the times the
        run publishes (intents, Remote ID) are this plus the vehicles' clock."""
        return self._epoch_unix_s

    def summary(self) -> dict[str, Any]:
        """The run's report (:func:`fleet.dispatch.report.build_report`), from the store alone."""
        from fleet.dispatch.report import build_report

        return build_report(self.core.store, self.core.world, self.core.table, self.core.vehicles, self.options)

    # ---- the loop ---------------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Fly every operation until each parcel is delivered or lost; returns :meth:`summary`."""
        if self.core is None:
            if self.schedule is None:
                self.plan_schedule()
            self.core = DispatchCore.create(self.db_path, self.world, self.instance, self.specs, self.options,
                                            self.schedule, force_new=self.force_new, paths=self._paths,
                                            prediction=self.prediction)
        core = self.core
        self.requests.serve_from_this_thread()
        handler = RequestHandler(core, self._execute, self.links.clock_s, self._intents_document)
        self._epoch_unix_s = time.time() - self.links.clock_s()
        self._publish()
        self._notify(Notify("schedule", {"t_s": self.links.clock_s(), "vehicle": None, "job": None,
                                         "operations": len(core.store.operations())}))
        self._wait_vehicles()
        self._operator = operator_broadcast(core.world, core.instance, len(self.specs), self.options.operator_id)
        self._send_remote_id()
        self._feed_snapshots()
        # the vehicles' clock is theirs once they have been heard: the run's start time is read against it
        self._wait_clock(5.0 if core.zone_windows.zones else 0.0)
        start_unix_s = time.time() if self.options.start_unix_s is None else self.options.start_unix_s
        self._epoch_unix_s = start_unix_s - self.links.clock_s()
        self._execute(core.begin_zone_windows(self._epoch_unix_s, self.links.clock_s()))
        if core.zone_windows.epoch_unix_s is not None:  # the clock the run's zones are read on (kept on resume)
            self._epoch_unix_s = core.zone_windows.epoch_unix_s
        self._execute(core.start(self.links.clock_s()))
        deadline = math.inf if self.options.serve else time.monotonic() + self.options.deadline_wall_s
        next_save = next_status = 0.0
        while not core.done and not self._stop.is_set() and time.monotonic() < deadline:
            handler.carry_out(self.requests.take_all())
            self._send_remote_id()
            self._feed_snapshots()
            self._poll_io()
            self._execute(core.handle(Tick(), self.links.clock_s()))
            if time.monotonic() >= next_save:
                self._save_tracks()
                next_save = time.monotonic() + 2.0
            if time.monotonic() >= next_status:
                self._notify(Notify("status", {"t_s": self.links.clock_s(), **core.status()}))
                next_status = time.monotonic() + self.options.status_every_s
            self._publish()
            time.sleep(self.poll_s)
        if not core.done and not self._stop.is_set():
            for jid, j in core.store.jobs().items():
                if j.status not in ("delivered", "lost"):
                    self._execute(core.lose(jid, "the run ended before it was delivered", self.links.clock_s()))
            core.store.finish(self.links.clock_s())
        handler.carry_out(self.requests.take_all())
        self._save_tracks()
        self._publish()
        return self.summary()

    def _publish(self) -> None:
        """The turn's read model, swapped in by one assignment: a reader holds either the last or this."""
        model = self._publisher.publish(self.core, self._epoch_unix_s)
        with self._published:
            self.read_model = model
            self._published.notify_all()

    def next_read_model(self, timeout_s: float = 10.0) -> ReadModel | None:
        """The read model of a turn that ends after this call, from any thread but the loop's: where a
        caller whose request the loop has answered (a no-fly zone, orders) reads that change, since the
        loop carries out the queued requests at the start of a turn and publishes at its end. After ``timeout_s``
        (the loop busy, or stopped) the last one published."""
        with self._published:
            seen = self.read_model.turn if self.read_model is not None else -1
            self._published.wait_for(lambda: self.read_model is not None and self.read_model.turn > seen,
                                     timeout=timeout_s)
            return self.read_model

    def _feed_snapshots(self) -> None:
        now = self.links.clock_s()
        states = [self.links.state(spec.id) for spec in self.specs]  # positions converted in one call
        heard = [i for i, s in enumerate(states) if s.lat is not None]
        enu = self.core.world.from_geodetic([[states[i].lat, states[i].lon, states[i].alt_m] for i in heard]
                                            ) if heard else []
        pos = {i: (float(e[0]), float(e[1]), float(e[2])) for i, e in zip(heard, enu, strict=True)}
        for i, spec in enumerate(self.specs):
            if states[i].remote_id.basic_id is None:
                self._ask_basic_id(spec, now)
            self._execute(self.core.handle(self._snapshot(spec, states[i], pos.get(i), now), now))

    def _send_remote_id(self) -> None:
        """The operation's OPEN_DRONE_ID_SYSTEM and OPERATOR_ID once a second of the vehicles' clock, to
        every vehicle of every network (:class:`fleet.remote_id.OperatorBroadcast`); fire and forget."""
        if self._operator is None:
            return
        now = self.links.clock_s()
        for msg in self._operator.due(now, self._epoch_unix_s + now):
            for client in self.links.clients.values():
                try:
                    client.conn.send(msg)
                except OSError:
                    pass  # a link that cannot send now: the vehicle's silence is judged elsewhere

    def _ask_basic_id(self, spec: VehicleSpec, now: float) -> None:
        """PX4 sends OPEN_DRONE_ID_BASIC_ID only when asked: ask, and again every 5 s until one is heard."""
        if now - self._basic_id_asked.get(spec.id, -math.inf) < 1.0 / BASIC_ID_RATE_HZ:
            return
        self._basic_id_asked[spec.id] = now
        self.links.client(spec.id).conn.send(mavlink.MAVLink_command_long_message(
            spec.sysid, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, mavlink.MAVLINK_MSG_ID_OPEN_DRONE_ID_BASIC_ID,
            1e6 / BASIC_ID_RATE_HZ, 0, 0, 0, 0, 0), system=spec.sysid)

    def _snapshot(self, spec: VehicleSpec, s, pos: tuple[float, float, float] | None, now: float) -> Snapshot:
        texts = self.links.texts_since(spec.id, self._texts_seen.get(spec.id, 0))
        self._texts_seen[spec.id] = self._texts_seen.get(spec.id, 0) + len(texts)
        p = self.links.client(spec.id).mission_progress(spec.sysid)
        silent = self.links.silence_s(s)
        pending = remote_id_pending(s.remote_id, time.monotonic() - self.links.opened_s)
        fault = None if pending else remote_id_fault(s.remote_id, now)
        return Snapshot(spec.id, silent, pos, s.climb_mps, s.armed, s.mode, s.landed_state, s.system_status,
                        s.battery_pct, s.energy_j, p.current, p.total, p.state, tuple(t for _, t in texts),
                        mission_ended=p.finished, remote_id_fault=fault, remote_id_pending=pending)

    def _execute(self, actions: list[Action]) -> None:
        for a in actions:
            if isinstance(a, Notify):
                self._notify(a)
            elif isinstance(a, Upload):
                self._io[a.vehicle] = IoChain("upload", self._upload_steps(a))
            elif isinstance(a, Start):
                client, sysid = self.links.client(a.vehicle), self._spec(a.vehicle).sysid
                self._io[a.vehicle] = IoChain("start", start_steps(client, sysid, arm=True))
            elif isinstance(a, ReadBack):
                client, sysid = self.links.client(a.vehicle), self._spec(a.vehicle).sysid
                self._io[a.vehicle] = IoChain("readback", [lambda c=client, s=sysid: c.download_async(system=s)])

    def _upload_steps(self, a: Upload) -> list[Callable[[], Future]]:
        spec = self._spec(a.vehicle)
        client, sysid = self.links.client(a.vehicle), spec.sysid
        steps: list[Callable[[], Future]] = []
        if a.restart and client.profile(sysid).family == ARDUPILOT:
            # ArduPilot writes a mission's items as they arrive (PX4 swaps it in whole): flying on in AUTO
            # it would follow a mix of the old and new mission, so it holds (LOITER) until the new is in.
            steps.append(mode_step(client, sysid, Meaning.HOLD))
        for items in (a.fence, a.rally):
            if items is not None:
                steps.append(lambda items=items: client.upload_async(items, system=sysid))
        steps.append(lambda: client.upload_async(a.items, system=sysid, verify=True))
        return steps + (start_steps(client, sysid, arm=not a.restart) if a.start or a.restart else [])

    def _poll_io(self) -> None:
        for v, chain in list(self._io.items()):
            finished, error = chain.poll()
            if finished:
                del self._io[v]
                items = tuple(chain.result or ()) if chain.kind == "readback" and error is None else ()
                self._execute(self.core.handle(IoDone(v, chain.kind, error, items), self.links.clock_s()))

    def _spec(self, vehicle: str) -> VehicleSpec:
        return next(s for s in self.specs if s.id == vehicle)

    def _notify(self, n: Notify) -> None:
        try:
            self.on_event(n.kind, n.data)
        except Exception:  # noqa: BLE001 - a display must not stop the fleet
            pass

    def _save_tracks(self) -> None:
        for spec in self.specs:
            track = self.links.track(spec.id)
            done = self._track_saved.get(spec.id, 0)
            if len(track) > done:
                self.core.store.add_track(spec.id, track[done:])
                self._track_saved[spec.id] = len(track)

    def _wait_clock(self, timeout_s: float) -> None:
        """Wait up to ``timeout_s`` (wall) for a vehicle's own time (``time_boot_ms``): before it,
        :meth:`~fleet.telemetry.VehicleLinks.clock_s` is the links' monotonic fallback, and an epoch read
        on it would put the windowed zones' clock off by the vehicles' uptime."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if any(self.links.state(spec.id).time_s is not None for spec in self.specs):
                return
            time.sleep(0.05)

    def _wait_vehicles(self) -> None:
        """Wait for every vehicle's heartbeat and turn its telemetry down to what the dispatcher reads
        (a swarm at a high speed-up would otherwise send more than one Python process can parse)."""
        for spec in self.specs:
            client = self.links.client(spec.id)
            try:
                client.wait_vehicle(spec.sysid, timeout_s=20.0)
            except MissionError:
                continue  # the core sees it silent and takes it out
            for msg_id, hz in TELEMETRY_RATES_HZ.items():  # fire and forget: a lost one costs only CPU
                client.conn.send(mavlink.MAVLink_command_long_message(
                    spec.sysid, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / hz if hz > 0 else -1,
                    0, 0, 0, 0, 0), system=spec.sysid)
