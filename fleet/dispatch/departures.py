"""The core's take-offs by the timetable (:mod:`fleet.dispatch.timetable`): plan ahead, upload ahead,
take off on time: :class:`Departures`, an object over the run state
(:class:`~fleet.dispatch.run_state.RunState`) and the timetable it plans
(:class:`~fleet.dispatch.run_timetable.Timetable`), composed into :class:`~fleet.dispatch.core.DispatchCore`.

* **Warm-up.** At the first tick with every vehicle heard, each drone's first leg is planned and
  reserved in queue order (as the prediction does) from the epoch (``Timetable.epoch_s``), and
  uploaded, one vehicle at a time (uploads at once share the link and the loop: timed together they would say
  nothing of the one upload of a turn-round; 19 together took 65 s of the demo's clock), none
  started. Once every one of those uploads is answered (or ``warmup_s`` has passed) the timetable
  is shifted by the time they took (every intent re-issued: the same flights, later), the
  first legs are started, and once one is seen flying the rest of the run is planned with the upload
  and start times just measured, a few legs a loop turn (``PLAN_PER_TICK``). That timetable is the
  plan the report's flown makespan is compared with (``timetable`` event, :attr:`Reason.EPOCH`).
* **Upload ahead.** A drone on the ground whose next leg is in the timetable uploads it at once (its
  parcel need not be there yet), then waits for the leg's planned take-off less the measured start
  time, and its parcel; then it is started (:class:`~fleet.dispatch.events.Start`).
* **Remote ID.** A leg about to take off on a vehicle whose Remote ID is not healthy is refused, where
  the operation requires Remote ID (:meth:`~fleet.dispatch.recovery.Recovery.remote_id_refusal`).
* **Late.** A leg that cannot take off within half of ``intent_slack_s`` of its slot is reserved
  again from now, keeping its place ahead of the later legs (:mod:`fleet.dispatch.late_legs`). Legs on
  time keep theirs, so holds are granted in the timetable's order, not first come, first served.
* **Re-planned.** When the queues change (a failure, an order, a lost or cancelled parcel, a no-fly
  zone), the entries that no longer match a drone's queue are dropped (their intents ended) and the
  operations without one are planned from now: the timetable in force (``timetable`` event,
  :attr:`Reason.REPLANNED`; the report's ``makespan_replanned_s``).

An operation that cannot be planned (no path, no slot) is left to the first-come path
(:mod:`fleet.dispatch.first_come`), which loses its parcel or holds it as before. Without
``options.timetable`` none of this runs. Both paths take off through
:func:`fleet.dispatch.take_off.take_off`. Times are seconds on the dispatcher's clock.
"""

from __future__ import annotations

import functools

from fleet.dispatch.assignment import queue_heads
from fleet.dispatch.events import Action, Notify, Upload
from fleet.dispatch.late_legs import LATE_S, LateLegs
from fleet.dispatch.leg_planning import LegPlanning
from fleet.dispatch.operation import LegBuilder
from fleet.dispatch.recovery import Recovery
from fleet.dispatch.run_state import Hold, RunState
from fleet.dispatch.run_timetable import Phase, Reason, Timetable, UploadUnderWay
from fleet.dispatch.store import ENDED, JobRow, OperationRow, VehicleRow
from fleet.dispatch.take_off import take_off
from fleet.dispatch.timetable import LegSlot, PackForecast, Planned, fly_on_paper, release_s, round_trips

__all__ = ["Departures", "PLAN_PER_TICK"]

PLAN_PER_TICK = 2  # legs planned (and reserved) in one loop turn


class Departures:
    """See the module docstring: ``run``, the run; ``timetable``, its entries and phase; ``legs``, how a
    leg is planned and reserved; ``late``, what a late leg does; ``recovery``, a vehicle refused or
    failed."""

    def __init__(self, run: RunState, timetable: Timetable, legs: LegPlanning, late: LateLegs,
                 recovery: Recovery) -> None:
        self.run = run
        self.timetable = timetable
        self.legs = legs
        self.late = late
        self.recovery = recovery

    # ---- planning -------------------------------------------------------------------------------
    def batteries(self, now_s: float) -> PackForecast:
        """Each drone's pack as the vehicles report it: now for those on the ground, at the end of its
        leg (less the energy still to fly) for those flying."""
        options = self.run.options
        packs = PackForecast.of(options)
        for vehicle, snap in self.run.snaps.items():
            if snap.battery_pct is None:
                continue
            joules = snap.battery_pct / 100.0 * options.battery_j
            flight = self.run.flights.get(vehicle)
            if flight is None:
                packs.set(vehicle, joules, now_s)
                continue
            began_s = flight.began_s(otherwise_s=now_s)
            leg = flight.watch.leg
            share_to_fly = min(1.0, max(0.0, 1.0 - (now_s - began_s) / max(1.0, leg.duration_s)))
            packs.set(vehicle, joules - share_to_fly * leg.energy_j, max(now_s, began_s + leg.duration_s))
        return packs

    def plan_ahead(self, now_s: float, *, first_only: bool = False, limit: int | None = None) -> list[Planned]:
        """Plan every pending operation not in the timetable, in queue order (module docstring)."""
        timetable = self.timetable
        timetable.validate(now_s)
        free_s = self._when_free(now_s, first_only)
        packs = self.batteries(now_s)
        order, ready_s = self._queue_order(now_s, free_s, packs)

        @functools.cache  # each operation's stops found once a round
        def builder(job: str, index: int, vehicle: str) -> LegBuilder:
            return self.legs.builder(job, index, vehicle)

        def plan_leg(job: str, index: int, vehicle: str, earliest_s: float) -> LegSlot:
            return self.legs.plan(job, index, vehicle, earliest_s, builder(job, index, vehicle))

        def need_j(job: str, index: int, vehicle: str) -> float:
            # the energy at the run's cruise altitude (the layer it gets may differ a little: the reserve covers it)
            return builder(job, index, vehicle)(self.run.options.cruise_alt_m).energy_j

        planned, failed = fly_on_paper(order, plan_leg, free_s=free_s, ready_s=ready_s,
                                       turnaround_s=timetable.link.turnaround_s(), first_only=first_only,
                                       limit=limit, batteries=packs, need_j=need_j)
        timetable.add(planned)
        timetable.unplannable.update(key for key, _ in failed)
        timetable.dirty = False
        return planned

    def _when_free(self, now_s: float, first_only: bool) -> dict[str, float]:
        """When each live vehicle can next take off, its flight under way and its turn-round counted
        (``first_only``: the warm-up's first legs, uploaded before the epoch, need none)."""
        run = self.run
        link = self.timetable.link
        out_vehicles = {v for v, r in run.store.vehicles().items() if r.status == "out"}
        free_s: dict[str, float] = {}
        for vehicle in run.drone_of:
            if vehicle in out_vehicles or vehicle in run.settling:
                continue
            flight = run.flights.get(vehicle)
            if flight is not None:
                began_s = flight.began_s(otherwise_s=now_s + link.start_s())
                free_s[vehicle] = max(now_s, began_s + flight.watch.leg.duration_s) + link.turnaround_s()
            else:
                free_s[vehicle] = now_s + (0.0 if first_only else link.turnaround_s())
        return free_s

    def _queue_order(self, now_s: float, free_s: dict[str, float], packs: PackForecast
                     ) -> tuple[list[tuple[str, int, str]], dict[str, float]]:
        """The pending operations without an entry, as (job, index, vehicle) in queue order, and when
        each job's parcel is down at its next pickup. The entries in force are booked on their drones
        (``free_s``, ``packs``); an operation that could not be planned stops its drone's queue."""
        run = self.run
        timetable = self.timetable
        link = timetable.link
        jobs = run.store.jobs()
        ready_s: dict[str, float] = {}
        order: list[tuple[str, int, str]] = []
        for row in run.store.operations():
            job, index, vehicle = row.job, int(row.index), row.drone
            if jobs[job].status in ENDED:
                continue
            if row.status == "active":
                ready_s[job] = self._released_s(vehicle, now_s)
                continue
            if row.status != "pending" or vehicle is None:
                continue
            entry = timetable.entries.get((job, index))
            if entry is not None:
                free_s[vehicle] = max(free_s.get(vehicle, now_s), entry.end_s + link.turnaround_s())
                ready_s[job] = entry.release_s
                packs.spend(vehicle, entry.start_s, entry.end_s, entry.leg.energy_j)
                continue
            if (job, index) in timetable.unplannable:
                free_s.pop(vehicle, None)
                continue
            custody = run.store.custody(job)
            if job not in ready_s and index == run.next_index(job) and (custody is None or custody.kind != "drone"):
                ready_s[job] = now_s
            order.append((job, index, vehicle))
        return order, ready_s

    def _released_s(self, vehicle: str, now_s: float) -> float:
        """When the parcel of ``vehicle``'s flight under way is down (now if it is, or if there is none)."""
        flight = self.run.flights.get(vehicle)
        if flight is None or flight.watch.released:
            return now_s
        began_s = flight.began_s(otherwise_s=now_s + self.timetable.link.start_s())
        return max(now_s, began_s + release_s(flight.watch.leg))

    # ---- the warm-up and the take-offs ----------------------------------------------------------
    def tick(self, now_s: float, vehicles: dict[str, VehicleRow], rows: list[OperationRow],
             jobs: dict[str, JobRow]) -> list[Action]:
        """The timetable's part of a tick (before the first-come path, which takes what is left):
        the phase moves on, the legs due take off (or upload ahead, or wait), then a few legs are
        planned. ``vehicles``, ``rows``, ``jobs``: the store's, read this tick."""
        run = self.run
        out: list[Action] = []
        if not self._advance_phase(now_s, vehicles):
            return out
        heads = queue_heads(rows, jobs)
        for vehicle in sorted(run.drone_of, key=run.drone_of.get):
            if vehicles[vehicle].status == "out" or vehicle in run.flights or vehicle in run.settling:
                continue
            snap = run.snaps.get(vehicle)
            if snap is None or not (snap.on_ground and not snap.armed):
                continue
            head = heads.get(vehicle)
            entry = None if head is None else self.timetable.entries.get((head.job, int(head.index)))
            if entry is None or entry.vehicle != vehicle:
                continue
            actions = self._depart(vehicle, entry, head, rows, now_s)
            out += actions
            if any(isinstance(a, Notify) and a.kind == "failure" for a in actions):
                break  # a leg refused: the queues changed, the other take-offs wait for the next tick
        self._plan_some(now_s)
        return out

    def _advance_phase(self, now_s: float, vehicles: dict) -> bool:
        """The warm-up's steps (module docstring); False while not every live vehicle has been heard."""
        run = self.run
        timetable = self.timetable
        if timetable.phase is Phase.NEW:
            live = [v for v in run.drone_of if vehicles[v].status != "out"]
            if not all(v in run.snaps for v in live):
                return False
            timetable.epoch_s = now_s
            self.plan_ahead(now_s, first_only=True)
            timetable.phase = Phase.WARMUP
        elif timetable.phase is Phase.WARMUP:
            waiting = [e for e in timetable.entries.values() if timetable.onboard.get(e.vehicle) != e.key
                       and vehicles[e.vehicle].status != "out"]
            if not waiting or now_s - timetable.epoch_s > run.options.warmup_s:
                timetable.shift(now_s - timetable.epoch_s)
                timetable.epoch_s = now_s
                timetable.phase = Phase.EPOCH
        elif timetable.phase is Phase.EPOCH:
            # the first legs are started; the rest is planned once one of them is seen flying, so that
            # every later turn-round counts a measured start too (none of them can leave before that)
            if timetable.link.starts_s or not run.flights or now_s - timetable.epoch_s > run.options.warmup_s:
                timetable.phase = Phase.RUNNING
                timetable.dirty = True
                timetable.reason = Reason.EPOCH
        return True

    def _plan_some(self, now_s: float) -> None:
        """A few legs a turn, after the take-offs due: planning a whole round at once would hold the loop
        (and every take-off due meanwhile) for seconds. The round is logged once it is complete."""
        timetable = self.timetable
        if timetable.phase is not Phase.RUNNING or not timetable.dirty:
            return
        planned = self.plan_ahead(now_s, limit=PLAN_PER_TICK)
        timetable.round += planned
        if len(planned) >= PLAN_PER_TICK:
            timetable.dirty = True
        elif timetable.round or timetable.reason is Reason.EPOCH:
            timetable.log(timetable.reason, now_s, timetable.round)
            timetable.round = []
            timetable.reason = Reason.REPLANNED

    def _depart(self, vehicle: str, entry: Planned, head: OperationRow, rows: list[OperationRow],
                now_s: float) -> list[Action]:
        """``vehicle`` on the ground with ``entry`` next: upload it ahead, hold, reserve it again if late,
        charge, or take off (module docstring)."""
        run = self.run
        timetable = self.timetable
        if timetable.onboard.get(vehicle) != entry.key:
            return self._upload_ahead(vehicle, entry, now_s)
        if timetable.phase not in (Phase.EPOCH, Phase.RUNNING) or not run.ready(head, rows):
            return []
        lead_s = timetable.link.start_s()
        charge_s = run.charge_wait_s(vehicle, entry.leg)  # the pack short of the leg and the reserve: charge first
        if now_s + lead_s + charge_s < entry.start_s:
            if vehicle not in run.held and entry.start_s - (now_s + lead_s) > LATE_S:
                run.held[vehicle] = Hold(now_s, entry.start_s)
                run.store.log("hold", now_s, vehicle, entry.job, index=entry.index, until_s=entry.start_s)
                return [run.note("hold", vehicle, entry.job, index=entry.index, until_s=entry.start_s)]
            return []
        late = now_s + lead_s + charge_s > entry.start_s + run.options.intent_slack_s / 2
        if late and not self.late.late_take_off(vehicle, entry, now_s, lead_s + charge_s):
            return []
        if charge_s > 0:
            return []
        refused = self.recovery.remote_id_refusal(vehicle, entry.job, entry.index, now_s)
        return refused if refused is not None else self._take_off(vehicle, entry, now_s)

    def _upload_ahead(self, vehicle: str, entry: Planned, now_s: float) -> list[Action]:
        """Put ``entry``'s mission on board ``vehicle`` now, not started (the first legs one at a time:
        each upload timed alone, as a turn-round's is)."""
        uploading = self.timetable.uploading
        if vehicle in uploading or (self.timetable.phase is Phase.WARMUP and uploading):
            return []
        fence, rally = self.run.first_fence(vehicle)
        uploading[vehicle] = UploadUnderWay(entry.key, now_s, round_trips(fence, rally, verified=entry.leg.items),
                                            round_trips(verified=entry.leg.items))
        return [Upload(vehicle, entry.leg.items, fence, rally, start=False)]

    def _take_off(self, vehicle: str, entry: Planned, now_s: float) -> list[Action]:
        run = self.run
        self.timetable.took_off(entry)
        if run.slots is not None and entry.intent is not None:
            run.slots.intent_of[vehicle] = entry.intent
            run.store.log("intent-reserved", now_s, vehicle, entry.job, index=entry.index, intent=entry.intent,
                          start_s=entry.start_s, cruise_alt_m=entry.leg.cruise_alt_m, resolution=entry.resolution,
                          hold_s=entry.hold_s)
        return take_off(run, vehicle, entry.job, entry.index, entry.leg, now_s, timetabled=entry,
                        upload_s=self.timetable.last_upload_s.get(vehicle))

    def upload_answered(self, vehicle: str, error: str | None, now_s: float) -> list[Action]:
        """An ``Upload(start=False)`` finished: the leg is on board (measured), or the vehicle failed."""
        upload = self.timetable.uploading.pop(vehicle)
        if error is not None:
            return self.recovery.vehicle_failed(vehicle, "upload-failed", error, self.run.position(vehicle), now_s)
        self.timetable.uploaded(vehicle, upload, now_s)
        return []
