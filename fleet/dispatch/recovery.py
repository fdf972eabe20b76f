"""The core's answers to what the plan did not foresee: failures, lost parcels, re-scheduling, a resume,
new orders and new no-fly zones. Methods of :class:`Recovery`, a base of
:class:`~fleet.dispatch.core.DispatchCore`; each writes the store and returns the actions for the driver
(see the core's module docstring for the rules).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from shapely.geometry import LineString

from fleet.dispatch.assignment import replan_queues
from fleet.dispatch.events import MAV_STATE_EMERGENCY, Action, IoDone, Notify, Snapshot, Upload
from fleet.dispatch.operation import Flight, LegWatch, build_leg
from fleet.dispatch.options import DispatchError, DispatchOptions
from fleet.dispatch.parcels import where_it_fell
from fleet.dispatch.store import ENDED, DispatchStore, StoreError
from fleet.errors import FleetError
from fleet.instance import Instance
from fleet.jobs import Job, StationGraph, extend_operations
from fleet.schedule import Schedule
from fleet.telemetry import VehicleSpec
from missions.builder import GRIPPER_GRAB, GRIPPER_RELEASE
from missions.items import items_match
from planner import PlanningError, Prism, World

__all__ = ["Recovery", "ORDER_SEARCH_TRIALS"]

#: moves the local search tries after a batch of new orders is inserted (each one re-simulates the whole
#: plan: a bound keeps a batch's cost from growing with the orders already waiting)
ORDER_SEARCH_TRIALS = 60


class Recovery:
    """The core's handling of failures, lost parcels, re-scheduling, resume, new orders and zones: a
    base class of :class:`~fleet.dispatch.core.DispatchCore`, which holds the state these methods use
    (``store``, ``world``, ``options``, ``flights``, ``settling``, ...). A base class rather than
    functions over the core, so that this module needs nothing from ``core`` (imports flow one way)."""


    @classmethod
    def from_store(cls, store: DispatchStore) -> Recovery:
        """A core over the run recorded in ``store`` (its inputs from ``meta``)."""
        meta = store.meta()
        try:
            world = World.from_dict(meta["world"], source=f"{store.path}: world")
            instance = Instance.from_dict(meta["instance"], source=f"{store.path}: instance")
            vehicles = [VehicleSpec(**v) for v in meta["vehicles"]]
            options = DispatchOptions(**meta["options"])
            timed = World.from_dict({**meta["world"], "obstacles": [], "no_fly": meta.get("timed_zones", [])},
                                    source=f"{store.path}: timed_zones").no_fly
        except (KeyError, TypeError, AttributeError) as exc:
            raise StoreError(f"{store.path}: not a complete dispatch run ({exc})") from None
        try:  # the plan as made (its times may be re-timed ones; orders added later are not in it)
            schedule = Schedule.from_dict(instance.table(), meta["schedule"], source=f"{store.path}: schedule")
        except (FleetError, KeyError, TypeError, ValueError):
            schedule = None
        return cls(store, world, instance, vehicles, options, schedule, timed)


    def _note_at(self, kind: str, v: str | None, job: str | None, now_s: float, **data: Any) -> Notify:
        return Notify(kind, {"t_s": now_s, "vehicle": v, "job": job, **data})


    def vehicle_failed(self, v: str, kind: str, detail: str, position, now_s: float) -> list[Action]:
        """``v`` is out: logged now (when its telemetry showed it); a parcel on board is placed once the
        vehicle has come to rest (:func:`settle`), or lost at once with a silent carrier; its operations
        go to the drones left."""
        f = self.flights.pop(v, None)
        self.held.pop(v, None)
        self.reserved.pop(v, None)
        self.uploading.pop(v, None)
        self.onboard.pop(v, None)
        self.loaded.pop(v, None)
        if self.slots is not None:
            self.slots.end(v, now_s)
        self.awaiting_readback.discard(v)
        out: list[Action] = []
        handled = "rescheduled"
        if f is not None:
            c = self.store.custody(f.job)
            carried = c is not None and c.kind == "drone" and c.holder == v
            status = self.store.jobs()[f.job].status
            row = next(r for r in self.store.operations(legs=False) if r.job == f.job and r.index == f.index)
            if status not in ("delivered", "lost") and row.status == "active":
                self.store.fail_operation(f.job, f.index, v, now_s, f"{kind}: {detail}")
            where = position or f.watch.last_position
            if carried and kind == "link-lost":
                out += self.lose(f.job, f"its carrier {v} failed ({kind}) with it on board", now_s, where)
                handled = "parcel lost with its carrier" + ("" if where else " (position unknown)")
            elif carried:
                self.settling[v] = (f, now_s, kind)
                handled = "rescheduled; parcel placed where the vehicle comes to rest"
        if position is None:
            position = f.watch.last_position if f is not None else self._position(v)
        self.store.vehicle_out(v, now_s, kind, handled, detail, position)
        out.append(self._note_at("failure", v, None, now_s, failure=kind, detail=detail, handled_by=handled))
        out += self.reschedule(now_s, f"{v} out")
        self.queues_changed(now_s)
        return out


    def settle(self, s: Snapshot, now_s: float) -> list[Action]:
        """A failed carrier's snapshot: once it is at rest (on the ground, still after a crash, or silent),
        its parcel lies below the position it last reported."""
        f = self.settling[s.vehicle][0]
        if s.position is not None:
            f.watch.last_position = s.position
        still = abs(s.climb_mps) < 0.2 and not s.in_air
        silent = s.silent_s > self.options.link_timeout_s
        if s.on_ground or silent or (s.system_status == MAV_STATE_EMERGENCY and still):
            return self._place(s.vehicle, now_s)
        return []


    def settle_timeouts(self, now_s: float) -> list[Action]:
        out: list[Action] = []
        for v, (_, since, _) in list(self.settling.items()):
            if now_s - since > self.options.settle_s:
                out += self._place(v, now_s)
        return out


    def _place(self, v: str, now_s: float) -> list[Action]:
        f, _, kind = self.settling.pop(v)
        where = f.watch.last_position
        if where is None:
            out = self.lose(f.job, f"came down with {v} at an unknown position", now_s)
            handled = "parcel lost (position unknown)"
        else:
            ground, inside = where_it_fell(self.world, where)
            if inside is not None:
                out = self.lose(f.job, f"came down inside {inside}", now_s, where)
                handled = f"parcel lost in {inside}"
            else:
                self.store.record_custody(f.job, "point", None, ground, now_s, "dropped")
                self.tt_dirty = True  # its next leg can be planned: the parcel lies still
                out = []
                handled = "rescheduled; parcel recovered from where it came down"
        self.store.log("failure-handled", now_s, v, f.job, failure=kind, handled_by=handled,
                       position=None if where is None else list(where))
        return [*out, self._note_at("parcel-down", v, f.job, now_s, handled_by=handled)]


    def lose(self, job: str, reason: str, now_s: float, position=None) -> list[Action]:
        """The parcel of ``job`` is lost at ``position`` (ENU metres; else where it was last known)."""
        if self.store.jobs()[job].status in ("delivered", "lost"):
            return []
        c = self.store.custody(job)
        where = position or (c.position if c is not None else None) or (math.nan, math.nan, math.nan)
        self.store.parcel_lost(job, now_s, tuple(float(x) for x in where), reason)
        for v, (key, _, _) in list(self.reserved.items()):  # a drone held for this parcel's leg is free again
            if key[0] == job:
                del self.reserved[v]
                self.held.pop(v, None)
                if self.slots is not None:
                    self.slots.end(v, now_s)
        self.queues_changed(now_s)
        return [self._note_at("parcel-lost", None, job, now_s, reason=reason)]


    def reschedule(self, now_s: float, reason: str, search_all: bool = True) -> list[Action]:
        """Give every pending operation without a live drone one (insertion, then local search over the
        pending operations, or only over those just placed unless ``search_all``; flights under way
        frozen). Operations no drone left can fly lose their parcel."""
        t = self.table
        rows = self.store.operations(legs=False)
        jobs = self.store.jobs()
        out_vehicles = {v for v, r in self.store.vehicles().items() if r.status == "out"}
        live = [d for v, d in self.drone_of.items() if v not in out_vehicles]
        station_of = {d: spec.station for d, spec in self.vehicles.items()}
        free = {d: now_s for d in live}
        ready: dict[int, float] = {}
        nxt: dict[int, int] = {}
        assign: dict[int, int | None] = {}
        rank: dict[int, float] = {}
        for r in rows:
            j = self.job_index[r.job]
            if jobs[r.job].status in ENDED:
                continue
            op = self.op_id(r.job, r.index)
            if r.status == "done":
                nxt[j] = max(nxt.get(j, 0), r.index + 1)
            elif r.status == "active":
                d = self.drone_of[r.drone]
                f = self.flights.get(r.drone)
                end = now_s + (f.watch.leg.duration_s - (now_s - f.watch.started_s) if f else 0.0)
                free[d] = max(now_s, end)
                ready[j], nxt[j] = max(now_s, end), r.index + 1
            elif r.status == "pending":
                d = self.drone_of.get(r.drone) if r.drone else None
                assign[op] = d if r.drone not in out_vehicles else None
                rank[op] = r.rank
        if all(d is not None for d in assign.values()):
            self.queues_changed(now_s)
            return []
        ready = {j: ready.get(j, now_s) for j in set(ready) | set(nxt) | {int(t.op_job[o]) for o in assign}}
        plan, unplaceable = replan_queues(t, assign, rank, station_of, live, free, ready, nxt,
                                          movable=assign if search_all else (),
                                          max_trials=None if search_all else ORDER_SEARCH_TRIALS)
        moves = [(t.jobs[int(t.op_job[o])].id, int(t.op_index[o]), self.vehicles[d].id, s)
                 for o, (d, s) in plan.items()]
        self.store.assign(moves, now_s, reason)
        out: list[Action] = []
        for o in unplaceable:
            out += self.lose(t.jobs[int(t.op_job[o])].id, "no drone left can fly its next leg", now_s)
        self.queues_changed(now_s)
        return out + [self._note_at("rescheduled", None, None, now_s, reason=reason, operations=len(moves))]


    def reattach(self, e: IoDone, f: Flight, now_s: float) -> list[Action]:
        """Resume: the vehicle's mission read back. If it holds the stored leg and flew it, follow on;
        otherwise the operation is flown anew."""
        v = e.vehicle
        self.awaiting_readback.discard(v)
        s = self.snaps.get(v)
        same = e.error is None and items_match(e.items, f.watch.leg.items)
        flown = s is not None and (s.in_air or s.armed or s.mission_state == 5 or s.mission_current > 1)
        if same and flown:
            c = self.store.custody(f.job)
            f.uploading, f.watch.attached = False, True
            f.watch.grabbed = c is not None and c.kind == "drone" and c.holder == v
            f.energy0_j = None
            return [self._note_at("reattach", v, f.job, now_s, flying=True)]
        del self.flights[v]
        self.store.restart_operation(f.job, f.index, v, now_s, "not flying its leg after the resume")
        return [self._note_at("reattach", v, f.job, now_s, flying=False)]


    def add_orders(self, jobs: tuple[Job, ...], now_s: float) -> list[Action]:
        """New parcels, inserted into the running plan: one operation table and one re-schedule for them
        all. Raises :class:`DispatchError` for a duplicate id and :class:`~fleet.errors.InstanceError` for a
        destination the cells do not cover, before anything is written."""
        ids = [job.id for job in jobs]
        for jid in ids:
            if jid in self.job_index or ids.count(jid) > 1:
                raise DispatchError(f"order {jid}: a parcel with that id is already in the run")
        graph = getattr(self, "_station_graph", None)
        if graph is None:  # built once: only the new orders' routes and operations are added to the table
            i = self.instance
            graph = self._station_graph = StationGraph(i.model, i.legs, i.capacity_s)
        table = extend_operations(self.table, jobs, graph)
        instance = replace(self.instance, jobs=self.instance.jobs + tuple(jobs), _table=table)
        n0 = len(self.instance.jobs)
        out: list[Action] = []
        for k, job in enumerate(jobs):  # one transaction each, with the inputs as they are once it is in
            ops = [(i, None, math.inf) for i in range(int(table.count[n0 + k]))]
            upto = replace(self.instance, jobs=self.instance.jobs + tuple(jobs[:k + 1]), _table=None)
            self.store.add_job(job.id, ops, now_s, {"instance": upto.to_dict()}, destination=list(job.destination))
            out.append(self._note_at("order-added", None, job.id, now_s, legs=len(ops)))
        self._set_instance(instance)
        # only the new operations are placed and moved: the plan the others have stays (a service taking
        # orders all day would otherwise re-search every pending operation for each batch)
        return out + self.reschedule(now_s, f"order {jobs[0].id}" if len(jobs) == 1 else f"{len(jobs)} orders",
                                     search_all=False)


    def cancel_order(self, job: str, now_s: float) -> list[Action]:
        """Withdraw order ``job`` while it is still at its pickup (its airspace reservation is given back).
        Raises :class:`DispatchError` for an unknown id or a parcel that has left its pickup."""
        if job not in self.job_index:
            raise DispatchError(f"order {job}: no such order")
        if not self.store.cancel_job(job, now_s, "cancelled by the operator"):
            raise DispatchError(f"order {job}: no longer at its pickup ({self.store.jobs()[job].status})")
        for v, (key, _leg, _t) in list(self.reserved.items()):
            if key[0] == job:
                del self.reserved[v]
                self.held.pop(v, None)
                if self.slots is not None:
                    self.slots.end(v, now_s)
        self.queues_changed(now_s)
        return [self._note_at("order-cancelled", None, job, now_s)]


    def add_no_fly(self, zone: Prism, now_s: float) -> list[Action]:
        """A no-fly zone from now on: later legs plan around it (and upload the new fence); flights whose
        planned track crosses it are re-planned from where the vehicle is and restarted. A zone that
        cannot be planned around (:meth:`~planner.Prism.defect`) raises :class:`DispatchError` before
        anything changes: a NaN vertex once entered the world and stopped the loop at its next plan."""
        defect = zone.defect()
        if defect is not None:
            raise DispatchError(f"no-fly zone {zone.id!r}: {defect}")
        self.world = replace(self.world, no_fly=self.world.no_fly + (zone,))
        self.spots.world = self.world
        self.paths.clear()
        self.fence_sent.clear()
        if self.tt_phase != "off":  # the timetable's legs were planned before the zone: plan them again
            self.drop_entries(list(self.timetable), now_s)
        for v in list(self.reserved):  # planned before the zone: plan again (and reserve again)
            del self.reserved[v]
            self.held.pop(v, None)
            if self.slots is not None:
                self.slots.end(v, now_s)
        self.store.set_meta("world", self.world.to_dict())  # a resumed run plans around it too
        hit: list[str] = []
        out: list[Action] = []
        for v, f in sorted(self.flights.items()):
            track = f.watch.leg.track
            crosses = (track[:, 2] <= zone.zmax).any() and LineString(track[:, :2]).intersects(zone.shape)
            if f.uploading or not crosses:
                continue
            here = f.watch.last_position
            if here is None:
                continue
            w = f.watch
            stops = ([(self.spots.pickup(f.op, self.store.custody(f.job)), GRIPPER_GRAB)]
                     if not (w.grabbed or w.missed_grab) else [])
            stops += [(self.spots.dropoff(f.op), GRIPPER_RELEASE)] if not w.released else []
            home = self.spots.home(self.drone_of[v])
            try:
                leg = build_leg(self.world, here, home, stops, airborne=True, cruise_alt_m=w.leg.cruise_alt_m,
                                speed_mps=self.options.speed_mps, clearance_m=self.options.clearance_m, cost=self.cost)
            except PlanningError as exc:
                out.append(self._note_at("replan-failed", v, f.job, now_s, reason=str(exc)))
                continue
            meets = self.slots.reissue(v, leg, now_s) if self.slots is not None else 0
            self.store.set_leg(f.job, f.index, leg.to_json(), now_s, vehicle=v, from_enu=list(here),
                               items=len(leg.items), intents_met=meets)
            f.watch = LegWatch(leg, home, w.started_s, grabbed=w.grabbed, released=w.released,
                               missed_grab=w.missed_grab, link_timeout_s=w.link_timeout_s, was_flying=True,
                               last_position=here)
            f.uploading = True
            hit.append(v)
            out += [self._note_at("replanned", v, f.job, now_s, index=f.index, items=len(leg.items)),
                    Upload(v, leg.items, restart=True)]
        self.store.log("no-fly-added", now_s, zone=zone.to_dict(), replanned=hit)
        return [self._note_at("no-fly-added", None, None, now_s, zone=zone.id, replanning=hit), *out]


    def begin_zone_windows(self, epoch_unix_s: float, now_s: float) -> list[Action]:
        """The run starts: the windowed zones' clock is fixed (``epoch_unix_s``, the UTC instant at which
        the vehicles' clock read 0, kept in the store; a resumed run keeps the stored one) and the zones
        due now are added before anything is planned (:mod:`fleet.dispatch.zone_windows`)."""
        zw = self.zone_windows
        if not zw.zones:
            return []
        if zw.epoch_unix_s is None:
            zw.epoch_unix_s = float(epoch_unix_s)
            self.store.set_meta("zones_epoch_unix_s", zw.epoch_unix_s)
        return self.apply_zone_windows(now_s)


    def apply_zone_windows(self, now_s: float) -> list[Action]:
        """Add the windowed zones whose window (less the lead) has begun, lift those whose window has ended."""
        if not self.zone_windows.zones:
            return []
        add, lift = self.zone_windows.changes(now_s, (z.id for z in self.world.no_fly))
        out: list[Action] = []
        for zone in lift:
            out += self.lift_no_fly(zone.id, now_s)
        for zone in add:
            out += self.add_no_fly(zone, now_s)
        return out


    def lift_no_fly(self, zone_id: str, now_s: float) -> list[Action]:
        """The no-fly zone ``zone_id`` applies no more: later legs are planned without it (and upload the
        fence without it); flights under way keep their legs (planned around it, still clear)."""
        if not any(z.id == zone_id for z in self.world.no_fly):
            return []
        self.world = replace(self.world, no_fly=tuple(z for z in self.world.no_fly if z.id != zone_id))
        self.spots.world = self.world
        self.paths.clear()
        self.fence_sent.clear()
        self.store.set_meta("world", self.world.to_dict())
        self.store.log("no-fly-lifted", now_s, zone=zone_id)
        return [self._note_at("no-fly-lifted", None, None, now_s, zone=zone_id)]
