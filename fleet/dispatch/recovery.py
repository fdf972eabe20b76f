"""The core's answers to what the plan did not foresee: failures, lost parcels, re-scheduling, a resume,
new orders and new no-fly zones: :class:`Recovery`, an object over the run state
(:class:`~fleet.dispatch.run_state.RunState`) and the timetable
(:class:`~fleet.dispatch.run_timetable.Timetable`, told when the queues change). Each method writes the
store and returns the actions for the driver (see the core's module docstring for the rules). Times are
seconds on the dispatcher's clock, positions ENU metres.
"""

from __future__ import annotations

import math
from dataclasses import replace

from pymavlink.dialects.v20 import common as mavlink
from shapely.geometry import LineString

from fleet.dispatch.assignment import replan_queues
from fleet.dispatch.events import Action, IoDone, Snapshot, Upload
from fleet.dispatch.operation import Flight, LegWatch, PlannedLeg, build_leg
from fleet.dispatch.options import DispatchError
from fleet.dispatch.parcels import where_it_fell
from fleet.dispatch.run_state import RunState, Settling
from fleet.dispatch.run_timetable import Timetable
from fleet.dispatch.store import ENDED
from fleet.jobs import Job, StationGraph, extend_operations
from missions.items import items_match
from planner import PlanningError, Prism

__all__ = ["Recovery", "ORDER_SEARCH_TRIALS"]

#: moves the local search tries after a batch of new orders is inserted (each one re-simulates the whole
#: plan: a bound keeps a batch's cost from growing with the orders already waiting)
ORDER_SEARCH_TRIALS = 60


class Recovery:
    """See the module docstring. Owns the station graph new orders are routed on (built at the first
    order, then only the new orders' routes and operations are added to the table)."""

    def __init__(self, run: RunState, timetable: Timetable) -> None:
        self.run = run
        self.timetable = timetable
        self.station_graph: StationGraph | None = None

    # ---- failures -----------------------------------------------------------------------------------------
    def vehicle_failed(self, vehicle: str, kind: str, detail: str, position, now_s: float) -> list[Action]:
        """``vehicle`` is out: logged now (when its telemetry showed it); a parcel on board is placed once
        the vehicle has come to rest (:meth:`settle`), or lost at once with a silent carrier; its
        operations go to the drones left."""
        run = self.run
        flight = run.flights.pop(vehicle, None)
        run.held.pop(vehicle, None)
        run.reserved.pop(vehicle, None)
        self.timetable.forget(vehicle)
        if run.slots is not None:
            run.slots.end(vehicle, now_s)
        run.awaiting_readback.discard(vehicle)
        out: list[Action] = []
        handled = "rescheduled"
        if flight is not None:
            custody = run.store.custody(flight.job)
            carried = custody is not None and custody.kind == "drone" and custody.holder == vehicle
            status = run.store.jobs()[flight.job].status
            row = next(r for r in run.store.operations(legs=False)
                       if r.job == flight.job and r.index == flight.index)
            if status not in ("delivered", "lost") and row.status == "active":
                run.store.fail_operation(flight.job, flight.index, vehicle, now_s, f"{kind}: {detail}")
            where = position or flight.watch.last_position
            if carried and kind == "link-lost":
                out += self.lose(flight.job, f"its carrier {vehicle} failed ({kind}) with it on board", now_s, where)
                handled = "parcel lost with its carrier" + ("" if where else " (position unknown)")
            elif carried:
                run.settling[vehicle] = Settling(flight, now_s, kind)
                handled = "rescheduled; parcel placed where the vehicle comes to rest"
        if position is None:
            position = flight.watch.last_position if flight is not None else run.position(vehicle)
        run.store.vehicle_out(vehicle, now_s, kind, handled, detail, position)
        out.append(run.note_at("failure", vehicle, None, now_s, failure=kind, detail=detail, handled_by=handled))
        out += self.reschedule(now_s, f"{vehicle} out")
        self.timetable.queues_changed(now_s)
        return out

    def remote_id_refusal(self, vehicle: str, job: str, index: int, now_s: float) -> list[Action] | None:
        """Where the operation requires Remote ID (``options.require_remote_id``), a vehicle whose Remote
        ID is not healthy (its snapshot's ``remote_id_fault``, :func:`fleet.remote_id.remote_id_fault`)
        is refused the leg about to take off: it is taken out (failure ``remote-id``, the reason in its
        detail), and its legs go to the drones left, as after any failure on the ground. None: it may
        go; ``[]``: not judged yet, it waits.
        Taken out rather than held: nothing on the ground mends a Remote ID module during a run, and a
        vehicle held for ever would hold its queue with it."""
        if not self.run.options.require_remote_id:
            return None
        snap = self.run.snaps.get(vehicle)
        if snap is not None and snap.remote_id_pending:
            return []  # not judged yet (fleet.remote_id.remote_id_pending): wait
        if snap is None or snap.remote_id_fault is None:
            return None
        return self.vehicle_failed(vehicle, "remote-id", f"leg {job}.{index} refused: {snap.remote_id_fault}",
                                   snap.position, now_s)

    def settle(self, snap: Snapshot, now_s: float) -> list[Action]:
        """A failed carrier's snapshot: once it is at rest (on the ground, still after a crash, or
        silent), its parcel lies below the position it last reported."""
        flight = self.run.settling[snap.vehicle].flight
        if snap.position is not None:
            flight.watch.last_position = snap.position
        still = abs(snap.climb_mps) < 0.2 and not snap.in_air
        silent = snap.silent_s > self.run.options.link_timeout_s
        if snap.on_ground or silent or (snap.system_status == mavlink.MAV_STATE_EMERGENCY and still):
            return self._place(snap.vehicle, now_s)
        return []

    def settle_timeouts(self, now_s: float) -> list[Action]:
        """Failed carriers that have not come to rest within ``options.settle_s``: their parcels placed
        where they were last heard of."""
        out: list[Action] = []
        for vehicle, settling in list(self.run.settling.items()):
            if now_s - settling.since_s > self.run.options.settle_s:
                out += self._place(vehicle, now_s)
        return out

    def _place(self, vehicle: str, now_s: float) -> list[Action]:
        run = self.run
        settling = run.settling.pop(vehicle)
        flight = settling.flight
        where = flight.watch.last_position
        if where is None:
            out = self.lose(flight.job, f"came down with {vehicle} at an unknown position", now_s)
            handled = "parcel lost (position unknown)"
        else:
            ground, inside = where_it_fell(run.world, where)
            if inside is not None:
                out = self.lose(flight.job, f"came down inside {inside}", now_s, where)
                handled = f"parcel lost in {inside}"
            else:
                run.store.record_custody(flight.job, "point", None, ground, now_s, "dropped")
                self.timetable.dirty = True  # its next leg can be planned: the parcel lies still
                out = []
                handled = "rescheduled; parcel recovered from where it came down"
        run.store.log("failure-handled", now_s, vehicle, flight.job, failure=settling.failure, handled_by=handled,
                      position=None if where is None else list(where))
        return [*out, run.note_at("parcel-down", vehicle, flight.job, now_s, handled_by=handled)]

    def lose(self, job: str, reason: str, now_s: float, position=None) -> list[Action]:
        """The parcel of ``job`` is lost at ``position`` (ENU metres; else where it was last known)."""
        run = self.run
        if run.store.jobs()[job].status in ("delivered", "lost"):
            return []
        custody = run.store.custody(job)
        where = position or (custody.position if custody is not None else None) or (math.nan, math.nan, math.nan)
        run.store.parcel_lost(job, now_s, tuple(float(x) for x in where), reason)
        run.release_bookings(now_s, job)  # a drone held for this parcel's leg is free again
        self.timetable.queues_changed(now_s)
        return [run.note_at("parcel-lost", None, job, now_s, reason=reason)]

    # ---- re-scheduling and resume ---------------------------------------------------------------------
    def reschedule(self, now_s: float, reason: str, search_all: bool = True) -> list[Action]:
        """Give every pending operation without a live drone one (insertion, then local search over the
        pending operations, or only over those just placed unless ``search_all``; flights under way
        frozen). Operations no drone left can fly lose their parcel."""
        run = self.run
        table = run.table
        rows = run.store.operations(legs=False)
        jobs = run.store.jobs()
        out_vehicles = {v for v, r in run.store.vehicles().items() if r.status == "out"}
        live = [d for v, d in run.drone_of.items() if v not in out_vehicles]
        station_of = {d: spec.station for d, spec in run.vehicles.items()}
        free = {d: now_s for d in live}
        ready: dict[int, float] = {}
        next_leg: dict[int, int] = {}
        assign: dict[int, int | None] = {}
        rank: dict[int, float] = {}
        for r in rows:
            j = run.job_index[r.job]
            if jobs[r.job].status in ENDED:
                continue
            op = run.op_id(r.job, r.index)
            if r.status == "done":
                next_leg[j] = max(next_leg.get(j, 0), r.index + 1)
            elif r.status == "active":
                d = run.drone_of[r.drone]
                flight = run.flights.get(r.drone)
                end = now_s + (flight.watch.leg.duration_s - (now_s - flight.watch.started_s) if flight else 0.0)
                free[d] = max(now_s, end)
                ready[j] = max(now_s, end)
                next_leg[j] = r.index + 1
            elif r.status == "pending":
                d = run.drone_of.get(r.drone) if r.drone else None
                assign[op] = d if r.drone not in out_vehicles else None
                rank[op] = r.rank
        if all(d is not None for d in assign.values()):
            self.timetable.queues_changed(now_s)
            return []
        waiting = set(ready) | set(next_leg) | {int(table.op_job[o]) for o in assign}
        ready = {j: ready.get(j, now_s) for j in waiting}
        plan, unplaceable = replan_queues(table, assign, rank, station_of, live, free, ready, next_leg,
                                          movable=assign if search_all else (),
                                          max_trials=None if search_all else ORDER_SEARCH_TRIALS)
        moves = [(table.jobs[int(table.op_job[o])].id, int(table.op_index[o]), run.vehicles[d].id, start)
                 for o, (d, start) in plan.items()]
        run.store.assign(moves, now_s, reason)
        out: list[Action] = []
        for o in unplaceable:
            out += self.lose(table.jobs[int(table.op_job[o])].id, "no drone left can fly its next leg", now_s)
        self.timetable.queues_changed(now_s)
        return out + [run.note_at("rescheduled", None, None, now_s, reason=reason, operations=len(moves))]

    def reattach(self, done: IoDone, flight: Flight, now_s: float) -> list[Action]:
        """Resume: the vehicle's mission read back. If it holds the stored leg and flew it, follow on;
        otherwise the operation is flown anew."""
        run = self.run
        vehicle = done.vehicle
        run.awaiting_readback.discard(vehicle)
        snap = run.snaps.get(vehicle)
        same = done.error is None and items_match(done.items, flight.watch.leg.items)
        flown = snap is not None and (snap.in_air or snap.armed or snap.mission_state == mavlink.MISSION_STATE_COMPLETE
                                      or snap.mission_current > 1)
        if same and flown:
            custody = run.store.custody(flight.job)
            flight.uploading = False
            flight.watch.attached = True
            flight.watch.grabbed = custody is not None and custody.kind == "drone" and custody.holder == vehicle
            flight.energy0_j = None
            return [run.note_at("reattach", vehicle, flight.job, now_s, flying=True)]
        del run.flights[vehicle]
        run.store.restart_operation(flight.job, flight.index, vehicle, now_s, "not flying its leg after the resume")
        return [run.note_at("reattach", vehicle, flight.job, now_s, flying=False)]

    # ---- orders -------------------------------------------------------------------------------------------
    def add_orders(self, jobs: tuple[Job, ...], now_s: float) -> list[Action]:
        """New parcels, inserted into the running plan: one operation table and one re-schedule for them
        all. Raises :class:`DispatchError` for a duplicate id and :class:`~fleet.errors.InstanceError` for
        a destination the cells do not cover, before anything is written."""
        run = self.run
        ids = [job.id for job in jobs]
        for jid in ids:
            if jid in run.job_index or ids.count(jid) > 1:
                raise DispatchError(f"order {jid}: a parcel with that id is already in the run")
        if self.station_graph is None:
            i = run.instance
            self.station_graph = StationGraph(i.model, i.legs, i.capacity_s)
        table = extend_operations(run.table, jobs, self.station_graph)
        instance = replace(run.instance, jobs=run.instance.jobs + tuple(jobs), _table=table)
        n0 = len(run.instance.jobs)
        out: list[Action] = []
        for k, job in enumerate(jobs):  # one transaction each, with the inputs as they are once it is in
            ops = [(i, None, math.inf) for i in range(int(table.count[n0 + k]))]
            upto = replace(run.instance, jobs=run.instance.jobs + tuple(jobs[:k + 1]), _table=None)
            run.store.add_job(job.id, ops, now_s, {"instance": upto.to_dict()}, destination=list(job.destination))
            out.append(run.note_at("order-added", None, job.id, now_s, legs=len(ops)))
        run.set_instance(instance)
        # only the new operations are placed and moved: the plan the others have stays (a service taking
        # orders all day would otherwise re-search every pending operation for each batch)
        reason = f"order {jobs[0].id}" if len(jobs) == 1 else f"{len(jobs)} orders"
        return out + self.reschedule(now_s, reason, search_all=False)

    def cancel_order(self, job: str, now_s: float) -> list[Action]:
        """Withdraw order ``job`` while it is still at its pickup (its airspace reservation is given
        back). Raises :class:`DispatchError` for an unknown id or a parcel that has left its pickup."""
        run = self.run
        if job not in run.job_index:
            raise DispatchError(f"order {job}: no such order")
        if not run.store.cancel_job(job, now_s, "cancelled by the operator"):
            raise DispatchError(f"order {job}: no longer at its pickup ({run.store.jobs()[job].status})")
        run.release_bookings(now_s, job)
        self.timetable.queues_changed(now_s)
        return [run.note_at("order-cancelled", None, job, now_s)]

    # ---- no-fly zones -------------------------------------------------------------------------------------
    def add_no_fly(self, zone: Prism, now_s: float) -> list[Action]:
        """A no-fly zone from now on: later legs plan around it (and upload the new fence); flights whose
        planned track crosses it are re-planned from where the vehicle is and restarted. A zone that
        cannot be planned around (:meth:`~planner.Prism.defect`) raises :class:`DispatchError` before
        anything changes: a NaN vertex once entered the world and stopped the loop at its next plan."""
        run = self.run
        defect = zone.defect()
        if defect is not None:
            raise DispatchError(f"no-fly zone {zone.id!r}: {defect}")
        run.set_world(replace(run.world, no_fly=run.world.no_fly + (zone,)))
        self.timetable.drop_all(now_s)  # the timetable's legs were planned before the zone: plan them again
        run.release_bookings(now_s)  # planned before the zone: plan again (and reserve again)
        hit: list[str] = []
        out: list[Action] = []
        for vehicle, flight in sorted(run.flights.items()):
            track = flight.watch.leg.track
            crosses = (track[:, 2] <= zone.zmax).any() and LineString(track[:, :2]).intersects(zone.shape)
            if flight.uploading or not crosses:
                continue
            here = flight.watch.last_position
            if here is None:
                continue
            home = run.spots.home(run.drone_of[vehicle])
            try:
                leg = self._replanned_in_the_air(flight, here, home)
            except PlanningError as exc:
                out.append(run.note_at("replan-failed", vehicle, flight.job, now_s, reason=str(exc)))
                continue
            meets = run.slots.reissue(vehicle, leg, now_s) if run.slots is not None else 0
            run.store.set_leg(flight.job, flight.index, leg.to_json(), now_s, vehicle=vehicle, from_enu=list(here),
                              items=len(leg.items), intents_met=meets)
            watch = flight.watch
            flight.watch = LegWatch(leg, home, watch.started_s, grabbed=watch.grabbed, released=watch.released,
                                    missed_grab=watch.missed_grab, link_timeout_s=watch.link_timeout_s,
                                    was_flying=True, last_position=here)
            flight.uploading = True
            hit.append(vehicle)
            out += [run.note_at("replanned", vehicle, flight.job, now_s, index=flight.index, items=len(leg.items)),
                    Upload(vehicle, leg.items, restart=True)]
        run.store.log("no-fly-added", now_s, zone=zone.to_dict(), replanned=hit)
        return [run.note_at("no-fly-added", None, None, now_s, zone=zone.id, replanning=hit), *out]

    def _replanned_in_the_air(self, flight: Flight, here: tuple[float, float, float],
                              home: tuple[float, float, float]) -> PlannedLeg:
        """The rest of ``flight``'s leg from ``here`` (in the air), in the world in force: the stops it
        has not made yet, then ``home``."""
        run = self.run
        watch = flight.watch
        stops = []
        if not (watch.grabbed or watch.missed_grab):
            stops.append((run.spots.pickup(flight.op, run.store.custody(flight.job)), mavlink.GRIPPER_ACTION_GRAB))
        if not watch.released:
            stops.append((run.spots.dropoff(flight.op), mavlink.GRIPPER_ACTION_RELEASE))
        return build_leg(run.world, here, home, stops, airborne=True, cruise_alt_m=watch.leg.cruise_alt_m,
                         speed_mps=run.options.speed_mps, clearance_m=run.options.clearance_m, cost=run.cost)

    def begin_zone_windows(self, epoch_unix_s: float, now_s: float) -> list[Action]:
        """The run starts: the windowed zones' clock is fixed (``epoch_unix_s``, the UTC instant at which
        the vehicles' clock read 0, kept in the store; a resumed run keeps the stored one) and the zones
        due now are added before anything is planned (:mod:`fleet.dispatch.zone_windows`)."""
        windows = self.run.zone_windows
        if not windows.zones:
            return []
        if windows.epoch_unix_s is None:
            windows.epoch_unix_s = float(epoch_unix_s)
            self.run.store.set_meta("zones_epoch_unix_s", windows.epoch_unix_s)
        return self.apply_zone_windows(now_s)

    def apply_zone_windows(self, now_s: float) -> list[Action]:
        """Add the windowed zones whose window (less the lead) has begun, lift those whose window has ended."""
        windows = self.run.zone_windows
        if not windows.zones:
            return []
        add, lift = windows.changes(now_s, (z.id for z in self.run.world.no_fly))
        out: list[Action] = []
        for zone in lift:
            out += self.lift_no_fly(zone.id, now_s)
        for zone in add:
            out += self.add_no_fly(zone, now_s)
        return out

    def lift_no_fly(self, zone_id: str, now_s: float) -> list[Action]:
        """The no-fly zone ``zone_id`` applies no more: later legs are planned without it (and upload the
        fence without it); flights under way keep their legs (planned around it, still clear)."""
        run = self.run
        if not any(z.id == zone_id for z in run.world.no_fly):
            return []
        run.set_world(replace(run.world, no_fly=tuple(z for z in run.world.no_fly if z.id != zone_id)))
        run.store.log("no-fly-lifted", now_s, zone=zone_id)
        return [run.note_at("no-fly-lifted", None, None, now_s, zone=zone_id)]
