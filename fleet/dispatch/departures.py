"""The core's take-offs by the timetable (:mod:`fleet.dispatch.timetable`): plan ahead, upload ahead,
take off on time. Methods of :class:`Departures`, a base of :class:`~fleet.dispatch.core.DispatchCore`.

* **Warm-up.** At the first tick with every vehicle heard, each drone's first leg is planned and
  reserved in queue order (as the prediction does) with the run's clock at ``t0``, and uploaded, one
  vehicle at a time (uploads at once share the link and the loop: timed together they would say
  nothing of the one upload of a turn-round; 19 together took 65 s of the demo's clock), none
  started. Once every one of those uploads is answered (or ``warmup_s`` has passed) the timetable
  is shifted by the time they took (every intent re-issued: the same flights, later), the
  first legs are started, and once one is seen flying the rest of the run is planned with the upload
  and start times just measured, a few legs a loop turn (``PLAN_PER_TICK``). That timetable is the
  plan the report's flown makespan is compared with (``timetable`` event, reason ``epoch``).
* **Upload ahead.** A drone on the ground whose next leg is in the timetable uploads it at once (its
  parcel need not be there yet), then waits for the leg's planned take-off less the measured start
  time, and its parcel; then it is started (:class:`~fleet.dispatch.events.Start`).
* **Remote ID.** A leg about to take off on a vehicle whose Remote ID is not healthy is refused, where
  the operation requires Remote ID (:meth:`Departures.remote_id_refusal`).
* **Late.** A leg that cannot take off within half of ``intent_slack_s`` of its slot is reserved
  again from now, keeping its place ahead of the later legs (:mod:`fleet.dispatch.late_legs`). Legs on
  time keep theirs, so holds are granted in the timetable's order, not first come, first served.
* **Re-planned.** When the queues change (a failure, an order, a lost or cancelled parcel, a no-fly
  zone), the entries that no longer match a drone's queue are dropped (their intents ended) and the
  operations without one are planned from now: the timetable in force (``timetable`` event, reason
  ``replanned``; the report's ``makespan_replanned_s``).

An operation that cannot be planned (no path, no slot) is left to the first-come path of the core,
which loses its parcel or holds it as before. Without ``options.timetable`` none of this runs.
"""

from __future__ import annotations

from collections.abc import Callable

from fleet.dispatch.airspace import AirspaceError
from fleet.dispatch.assignment import queue_heads
from fleet.dispatch.events import Action, Notify, Start, Upload
from fleet.dispatch.late_legs import LATE_S, LateLegs
from fleet.dispatch.operation import Flight, Leg, build_leg, leg_lower_bound_s
from fleet.dispatch.store import ENDED, JobRow, OperationRow, VehicleRow
from fleet.dispatch.timetable import Batteries, Key, LinkTimes, Planned, fly_on_paper, release_s, round_trips
from missions import fence_from_world, rally_items
from missions.builder import GRIPPER_GRAB, GRIPPER_RELEASE

__all__ = ["Departures"]

PLAN_PER_TICK = 2  # legs planned (and reserved) in one loop turn


class Departures(LateLegs):
    """See the module docstring; the state lives on the core (set up by :meth:`init_departures`)."""

    def init_departures(self, phase: str) -> None:
        self.timetable: dict[Key, Planned] = {}
        self.link = LinkTimes()
        self.onboard: dict[str, Key] = {}               # vehicle -> the timetabled leg on board, not flown
        self.loaded: dict[str, tuple[Key, tuple]] = {}   # vehicle -> (leg, items) its last timetable upload
        # put on board, until it takes off: a leg dropped and planned again the same finds it there
        self.uploading: dict[str, tuple[Key, float, int, int]] = {}  # vehicle -> (leg, issued s, round trips:
        # this upload's, its mission's alone)
        self.unplannable: set[Key] = set()
        self.tt_phase = phase  # "off", "new" (before the warm-up), "warmup", "running"
        self.tt_dirty = True
        self.tt_t0 = 0.0
        self.last_upload_s: dict[str, float] = {}
        self.tt_round: list[Planned] = []  # planned in the round under way (spread over loop turns)
        self.tt_reason = "replanned"

    # ---- planning -------------------------------------------------------------------------------
    def _builder(self, job: str, index: int, v: str) -> Callable[[float], Leg]:
        op = self.op_id(job, index)
        nxt = self._next_index(job)
        stops = [(self.spots.pickup(op, self.store.custody(job) if index == nxt else None), GRIPPER_GRAB),
                 (self.spots.dropoff(op), GRIPPER_RELEASE)]
        return self.leg_builder(self.spots.home(self.drone_of[v]), stops)

    def batteries(self, now_s: float) -> Batteries:
        """Each drone's pack as the vehicles report it: now for those on the ground, at the end of its
        leg (less the energy still to fly) for those flying."""
        o = self.options
        b = Batteries.of(o)
        for v, s in self.snaps.items():
            if s.battery_pct is None:
                continue
            j, f = s.battery_pct / 100.0 * o.battery_j, self.flights.get(v)
            if f is None:
                b.set(v, j, now_s)
            else:
                began, leg = f.mission_start_s if f.mission_start_s is not None else now_s, f.watch.leg
                left = min(1.0, max(0.0, 1.0 - (now_s - began) / max(1.0, leg.duration_s)))
                b.set(v, j - left * leg.energy_j, max(now_s, began + leg.duration_s))
        return b

    def _plan_leg(self, job: str, index: int, v: str, earliest: float,
                  build: Callable[[float], Leg] | None = None) -> tuple[Leg, float, str | None, str]:
        build = build or self._builder(job, index, v)
        if self.slots is None:
            leg = build(self.options.cruise_alt_m)
            return leg, self.reserve(v, leg, earliest), None, "none"
        return self._reserve(v, build, self.options.cruise_alt_m, earliest)

    def _reserve(self, v: str, build, alt: float, earliest: float, *, max_hold_s: float | None = None,
                 layers: bool = True, ignore=()):
        """(leg, take-off s, intent, resolution) of ``build`` reserved from ``earliest``; with a
        ``max_hold_s`` (and ``layers`` False: ``alt`` only) None when that finds nothing."""
        flying = self.slots.intent_of.get(v)  # reserving ahead must not lose the intent being flown
        station = f"s{self.instance.model.stations[self.vehicles[self.drone_of[v]].station].id}"
        try:
            leg, r = self.slots.reserve(v, station, build, alt, earliest, max_hold_s=max_hold_s, layers=layers,
                                        ignore=ignore)
        except AirspaceError:
            if max_hold_s is None:
                raise
            return None
        finally:
            if flying is None:
                self.slots.intent_of.pop(v, None)
            else:
                self.slots.intent_of[v] = flying
        return leg, r.start_s, r.intent_id, r.resolution

    def _next_index(self, job: str) -> int:
        return sum(1 for r in self.store.operations() if r.job == job and r.status == "done")

    def plan_ahead(self, now_s: float, *, first_only: bool = False, limit: int | None = None) -> list[Planned]:
        """Plan every pending operation not in the timetable, in queue order (module docstring)."""
        self._validate(now_s)
        rows = self.store.operations()
        jobs = self.store.jobs()
        out_v = {v for v, r in self.store.vehicles().items() if r.status == "out"}
        link = self.link
        free: dict[str, float] = {}
        for v in self.drone_of:
            if v in out_v or v in self.settling:
                continue
            f = self.flights.get(v)
            if f is not None:
                began = f.mission_start_s if f.mission_start_s is not None else now_s + link.start_s()
                free[v] = max(now_s, began + f.watch.leg.duration_s) + link.turnaround_s()
            else:
                free[v] = now_s + (0.0 if first_only else link.turnaround_s())
        ready: dict[str, float] = {}
        order: list[tuple[str, int, str]] = []
        packs = self.batteries(now_s)
        for r in rows:
            job, idx, v = r.job, int(r.index), r.drone
            if jobs[job].status in ENDED:
                continue
            if r.status == "active":
                f = self.flights.get(v)
                if f is None or f.watch.released:
                    ready[job] = now_s
                else:
                    began = f.mission_start_s if f.mission_start_s is not None else now_s + link.start_s()
                    ready[job] = max(now_s, began + release_s(f.watch.leg))
                continue
            if r.status != "pending" or v is None:
                continue
            e = self.timetable.get((job, idx))
            if e is not None:
                free[v] = max(free.get(v, now_s), e.end_s + link.turnaround_s())
                ready[job] = e.release_s
                packs.spend(v, e.start_s, e.end_s, e.leg.energy_j)
                continue
            if (job, idx) in self.unplannable:
                free.pop(v, None)
                continue
            c = self.store.custody(job)
            if job not in ready and idx == self._next_index(job) and (c is None or c.kind != "drone"):
                ready[job] = now_s
            order.append((job, idx, v))
        builders: dict[Key, Callable[[float], Leg]] = {}  # each operation's stops found once a round

        def builder(job: str, index: int, v: str) -> Callable[[float], Leg]:
            if (job, index) not in builders:
                builders[(job, index)] = self._builder(job, index, v)
            return builders[(job, index)]

        planned, failed = fly_on_paper(
            order, lambda job, index, v, t: self._plan_leg(job, index, v, t, builder(job, index, v)), free_s=free,
            ready_s=ready, turnaround_s=link.turnaround_s(), first_only=first_only, limit=limit, batteries=packs,
            # the energy at the run's cruise altitude (the layer it gets may differ a little: the reserve covers it)
            need_j=lambda job, index, v: builder(job, index, v)(self.options.cruise_alt_m).energy_j)
        for p in planned:
            self.timetable[p.key] = p
            if self.loaded.get(p.vehicle) == (p.key, p.leg.items):  # dropped, planned again the same
                self.onboard[p.vehicle] = p.key
        self.unplannable.update(k for k, _ in failed)
        self.tt_dirty = False
        return planned

    def timetable_end_s(self, now_s: float) -> float:
        """When the timetable in force has every drone home: its last planned end, flights included."""
        ends = [e.end_s for e in self.timetable.values()]
        ends += [(f.mission_start_s or now_s) + f.watch.leg.duration_s for f in self.flights.values()]
        return max(ends, default=now_s)

    def _log_timetable(self, reason: str, now_s: float, planned: list[Planned]) -> None:
        ops = None
        if reason == "epoch":  # per leg, from the first take-off: the legs already started included
            t0 = self.tt_t0
            ops = {f"{f.job}.{f.index}": [f.planned_takeoff_s - t0, f.planned_takeoff_s + release_s(f.watch.leg) - t0,
                                          f.planned_takeoff_s + f.watch.leg.duration_s - t0]
                   for f in self.flights.values() if f.planned_takeoff_s is not None}
            ops.update({f"{e.job}.{e.index}": [e.start_s - t0, e.release_s - t0, e.end_s - t0]
                        for e in self.timetable.values()})
        self.store.log("timetable", now_s, reason=reason, epoch_s=self.tt_t0, end_s=self.timetable_end_s(now_s),
                       ops=ops, planned=len(planned), entries=len(self.timetable),
                       holds_s=sum(p.hold_s for p in self.timetable.values()),
                       upload_s=self.link.upload_s(), start_s=self.link.start_s())

    def drop_entries(self, keys, now_s: float) -> None:
        for k in list(keys):
            e = self.timetable.pop(k, None)
            if e is None:
                continue
            if e.intent is not None and self.slots is not None and self.slots.intent_of.get(e.vehicle) != e.intent:
                self.slots.air.end(e.intent, now_s)
            if self.onboard.get(e.vehicle) == k:
                del self.onboard[e.vehicle]
            if e.vehicle not in self.reserved:
                self.held.pop(e.vehicle, None)  # it was held for this slot
        self.tt_dirty = True

    def queues_changed(self, now_s: float) -> None:
        """The drones' queues changed (a re-schedule, a lost or cancelled parcel): re-plan what no longer
        fits (module docstring: re-planned); operations that could not be planned are tried again."""
        if self.tt_phase == "off":
            return
        self._validate(now_s)
        self.unplannable.clear()
        self.tt_dirty = True

    def _validate(self, now_s: float) -> None:
        """Drop the entries that no longer lead their drone's queue in order (an operation without one
        comes first: a re-flown leg, a re-schedule), and those whose parcel's previous leg lost its."""
        rows = self.store.operations()
        jobs = self.store.jobs()
        status = {(r.job, int(r.index)): r.status for r in rows}
        keep: set[Key] = set()
        queues: dict[str, list[Key]] = {}
        for r in rows:
            if r.status == "pending" and r.drone is not None and jobs[r.job].status not in ENDED:
                queues.setdefault(r.drone, []).append((r.job, int(r.index)))
        for v, q in queues.items():
            for k in q:
                e = self.timetable.get(k)
                if e is None or e.vehicle != v:
                    break
                keep.add(k)
        changed = True
        while changed:
            changed = False
            for k in list(keep):
                prev = (k[0], k[1] - 1)
                if k[1] > 0 and status.get(prev) == "pending" and prev not in keep:
                    keep.discard(k)
                    changed = True
        self.drop_entries([k for k in self.timetable if k not in keep], now_s)

    # ---- the warm-up and the take-offs ----------------------------------------------------------
    def leg_builder(self, home, stops) -> Callable[[float], Leg]:
        """The leg from ``home`` through ``stops`` and back, as a function of its cruise altitude (ENU
        metres): what the airspace tries layer by layer."""

        def build(alt: float) -> Leg:
            return build_leg(self.world, home, home, stops, airborne=False, cruise_alt_m=alt,
                             speed_mps=self.options.speed_mps, clearance_m=self.options.clearance_m, cost=self.cost,
                             path_cache=self.paths)
        build.lower_bound_s = lambda alt: leg_lower_bound_s(home, stops, alt)
        return build

    def departures_tick(self, now_s: float, vehicles: dict[str, VehicleRow], rows: list[OperationRow],
                        jobs: dict[str, JobRow]) -> list[Action]:
        """The timetable's part of a tick (before the first-come path, which takes what is left)."""
        out: list[Action] = []
        if self.tt_phase == "new":
            live = [v for v in self.drone_of if vehicles[v].status != "out"]
            if not all(v in self.snaps for v in live):
                return out
            self.tt_t0 = now_s
            self.plan_ahead(now_s, first_only=True)
            self.tt_phase = "warmup"
        elif self.tt_phase == "warmup":
            waiting = [e for e in self.timetable.values() if self.onboard.get(e.vehicle) != e.key
                       and vehicles[e.vehicle].status != "out"]
            if not waiting or now_s - self.tt_t0 > self.options.warmup_s:
                self._shift(now_s - self.tt_t0, now_s)
                self.tt_t0 = now_s
                self.tt_phase = "epoch"
        elif self.tt_phase == "epoch":
            # the first legs are started; the rest is planned once one of them is seen flying, so that
            # every later turn-round counts a measured start too (none of them can leave before that)
            if self.link.starts_s or not self.flights or now_s - self.tt_t0 > self.options.warmup_s:
                self.tt_phase = "running"
                self.tt_dirty, self.tt_reason = True, "epoch"
        heads = queue_heads(rows, jobs)
        for v in sorted(self.drone_of, key=lambda x: self.drone_of[x]):
            if vehicles[v].status == "out" or v in self.flights or v in self.settling:
                continue
            s = self.snaps.get(v)
            if s is None or not (s.on_ground and not s.armed):
                continue
            head = heads.get(v)
            e = None if head is None else self.timetable.get((head.job, int(head.index)))
            if e is None or e.vehicle != v:
                continue
            actions = self._depart(v, e, head, rows, now_s)
            out += actions
            if any(isinstance(a, Notify) and a.kind == "failure" for a in actions):
                break  # a leg refused: the queues changed, the other take-offs wait for the next tick
        if self.tt_phase == "running" and self.tt_dirty:
            # a few legs a turn, after the take-offs due: planning a whole round at once would hold the
            # loop (and every take-off due meanwhile) for seconds
            planned = self.plan_ahead(now_s, limit=PLAN_PER_TICK)
            self.tt_round += planned
            if len(planned) >= PLAN_PER_TICK:
                self.tt_dirty = True
            elif self.tt_round or self.tt_reason == "epoch":
                self._log_timetable(self.tt_reason, now_s, self.tt_round)
                self.tt_round, self.tt_reason = [], "replanned"
        return out

    def _shift(self, dt_s: float, now_s: float) -> None:
        for e in self.timetable.values():
            e.earliest_s += dt_s
            e.start_s += dt_s
            if e.intent is not None and self.slots is not None and e.leg.timeline is not None:
                self.slots.air.reissue(e.intent, e.leg.timeline, e.start_s)

    def _depart(self, v: str, e: Planned, head: OperationRow, rows: list[OperationRow], now_s: float) -> list[Action]:
        if self.onboard.get(v) != e.key:
            if v in self.uploading or (self.tt_phase == "warmup" and self.uploading):
                return []  # the first legs one at a time: each upload timed alone, as a turn-round's is
            fence = rally = None
            if self.options.upload_fence and v not in self.fence_sent:
                fence = fence_from_world(self.world)
                rally = rally_items([st.position for st in self.instance.model.stations], self.world.origin)
                self.fence_sent.add(v)
            self.uploading[v] = (e.key, now_s, round_trips(fence, rally, verified=e.leg.items),
                                 round_trips(verified=e.leg.items))
            return [Upload(v, e.leg.items, fence, rally, start=False)]
        if self.tt_phase not in ("epoch", "running") or not self._ready(head, rows):
            return []
        lead = self.link.start_s()
        charge = self._charge_wait_s(v, e.leg)  # the pack short of the leg and the reserve: charge first
        if now_s + lead + charge < e.start_s:
            if v not in self.held and e.start_s - (now_s + lead) > LATE_S:
                self.held[v] = (now_s, e.start_s)
                self.store.log("hold", now_s, v, e.job, index=e.index, until_s=e.start_s)
                return [self._note("hold", v, e.job, index=e.index, until_s=e.start_s)]
            return []
        if now_s + lead + charge > e.start_s + self.options.intent_slack_s / 2 and not self.late_take_off(
                v, e, now_s, lead + charge):
            return []
        if charge > 0:
            return []
        refused = self.remote_id_refusal(v, e.job, e.index, now_s)
        return refused if refused is not None else self._take_off(v, e, now_s)

    def remote_id_refusal(self, v: str, job: str, index: int, now_s: float) -> list[Action] | None:
        """Where the operation requires Remote ID (``options.require_remote_id``), a vehicle whose Remote ID
        is not healthy (its snapshot's ``remote_id_fault``, :func:`fleet.remote_id.remote_id_fault`) is
        refused the leg about to take off: it is taken out (failure ``remote-id``, the reason in its
        detail), and its legs go to the drones left, as after any failure on the ground. None: it may
        go; ``[]``: not judged yet, it waits.
        Taken out rather than held: nothing on the ground mends a Remote ID module during a run, and a
        vehicle held for ever would hold its queue with it."""
        if not self.options.require_remote_id:
            return None
        s = self.snaps.get(v)
        if s is not None and s.remote_id_pending:
            return []  # not judged yet (fleet.remote_id.remote_id_pending): wait
        if s is None or s.remote_id_fault is None:
            return None
        return self.vehicle_failed(v, "remote-id", f"leg {job}.{index} refused: {s.remote_id_fault}", s.position,
                                   now_s)

    def _charge_wait_s(self, v: str, leg: Leg) -> float:
        """Seconds of charging before ``v``'s pack holds ``leg``'s energy and the reserve (0: it does)."""
        s = self.snaps.get(v)
        if s is None or s.battery_pct is None:
            return 0.0
        pack = Batteries.of(self.options)
        pack.set(v, s.battery_pct / 100.0 * self.options.battery_j, 0.0)
        return pack.ready_s(v, 0.0, leg.energy_j)

    def _take_off(self, v: str, e: Planned, now_s: float) -> list[Action]:
        del self.timetable[e.key]
        self.onboard.pop(v, None)
        self.loaded.pop(v, None)
        hold = self.held.pop(v, None)
        s = self.snaps[v]
        d = self.drone_of[v]
        home = self.spots.home(d)
        leg = e.leg
        if self.slots is not None and e.intent is not None:
            self.slots.intent_of[v] = e.intent
            self.store.log("intent-reserved", now_s, v, e.job, index=e.index, intent=e.intent, start_s=e.start_s,
                           cruise_alt_m=leg.cruise_alt_m, resolution=e.resolution, hold_s=e.hold_s)
        self.store.start_operation(e.job, e.index, v, now_s, leg.to_json(), battery_pct=s.battery_pct,
                                   energy_j=s.energy_j, planned_j=leg.energy_j, planned_s=leg.duration_s,
                                   length_m=leg.length_m, hold_s=0.0 if hold is None else now_s - hold[0],
                                   planned_takeoff_s=e.start_s, upload_s=self.last_upload_s.get(v))
        self.flights[v] = Flight(self.op_id(e.job, e.index), e.job, e.index, self._watch(leg, home, now_s),
                                 energy0_j=s.energy_j, planned_takeoff_s=e.start_s)
        return [self._note("operation-started", v, e.job, index=e.index, planned_duration_s=leg.duration_s),
                Start(v)]

    def upload_answered(self, v: str, error: str | None, now_s: float) -> list[Action]:
        """An ``Upload(start=False)`` finished: the leg is on board (measured), or the vehicle failed."""
        key, began, trips, mission_trips = self.uploading.pop(v)
        if error is not None:
            return self.vehicle_failed(v, "upload-failed", error, self._position(v), now_s)
        self.link.add_upload(now_s - began, trips, mission_trips)
        self.last_upload_s[v] = now_s - began
        if key in self.timetable and self.timetable[key].vehicle == v:
            self.onboard[v] = key
            self.loaded[v] = (key, self.timetable[key].leg.items)
        return []
