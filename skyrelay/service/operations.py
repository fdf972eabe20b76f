"""What the service reads and asks of a running dispatcher: orders, vehicles, the world, the report.

:class:`Operations` sits between the HTTP layer and :class:`fleet.dispatch.Dispatcher`. Reads come from
the run's SQLite file (the one source of truth) through a connection of the service's own (WAL lets it
read while the dispatcher's loop writes), serialised by a lock since HTTP requests run in a thread
pool, and from the read model the loop publishes at the end of each turn
(:class:`fleet.dispatch.ReadModel`: the world in force, the cells, the operation table and job index,
the vehicles, the options; immutable, taken once per answer), never from the dispatch core's live
state; vehicle telemetry comes from the dispatcher's links (thread-safe copies). A new order goes to the
intake (:mod:`skyrelay.service.intake`: in SQLite before the answer, scheduled after, in batches); a
cancel and a no-fly zone go through the dispatcher's request queue and are applied by its loop.

Times ``*_s`` are seconds on the vehicles' clock (the simulated time against the simulator; ``now_s``
in each answer says where that clock is); positions are ENU metres of the world, or degrees.

API statuses of an order, from the store's job status: ``pending`` (received and not scheduled yet, or
not every leg has a drone yet),
``scheduled`` (every leg has one, the parcel still at its pickup), ``in_flight`` (the parcel has left
its pickup: on a drone or waiting at a station between legs), ``delivered``, ``lost``, ``cancelled``.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from fleet.dispatch import Custody, Dispatcher, DispatchError, DispatchStore, JobRow, OperationRow, ReadModel
from fleet.dispatch.report import build_report
from fleet.jobs import OperationTable
from planner import Prism
from planner.geo import geodetic_to_enu
from planner.world_io import parse_outline, within_bounds
from skyrelay.service.intake import Intake, Overloaded
from skyrelay.service.nofly import NoFlyWindows
from skyrelay.service.remote_id import NET_MAX_NEAR_REAL_TIME_DATA_PERIOD_S, FlightState, Snapshot

__all__ = ["Operations", "Overloaded", "NotFound", "NotCancellable", "ALERT_KINDS"]

#: store events the live page lists as alerts
ALERT_KINDS = frozenset({"failure", "parcel-lost", "hold", "airspace-full", "replan-failed", "operation-failed",
                         "separation-loss"})


#: the vehicle's MAV_STATE when it is in trouble (Remote ID's "Emergency")
_EMERGENCY_STATES = frozenset({mavlink.MAV_STATE_CRITICAL, mavlink.MAV_STATE_EMERGENCY})


class NotFound(Exception):
    """An unknown order id (HTTP 404)."""


class NotCancellable(Exception):
    """An order that can no longer be cancelled (HTTP 409)."""


class Operations:
    """See the module docstring. New orders go through ``intake`` (:class:`~skyrelay.service.intake.Intake`:
    in SQLite at once, scheduled after)."""

    def __init__(self, dispatcher: Dispatcher, intake: Intake, nofly: NoFlyWindows,
                 submit_timeout_s: float = 20.0, simulated: bool = False) -> None:
        self.d, self.intake, self.nofly = dispatcher, intake, nofly
        self.store = DispatchStore.open(dispatcher.db_path)
        self._db = threading.Lock()
        self.submit_timeout_s = submit_timeout_s
        self._last_xy: dict[str, tuple[float, float, float]] = {}  # vehicle -> (x, y, heading deg)
        self._vlock = threading.Lock()
        self._vehicles: tuple[float, list[dict[str, Any]]] | None = None  # (monotonic s, the last read)
        self.vehicles_s = 0.2
        #: the vehicles are a simulator's (Remote ID marks their flights ``simulated``)
        self.simulated = simulated

    def close(self) -> None:
        with self._db:
            self.store.close()

    def now_s(self) -> float:
        return float(self.d.links.clock_s())

    def model(self) -> ReadModel:
        """The dispatcher's read model as its loop last published it (:mod:`fleet.dispatch.read_model`):
        an answer takes it once and reads all of the loop's state it needs from that one turn."""
        return self.d.read_model

    # ---- orders -----------------------------------------------------------------------------------
    def submit(self, destination: tuple[float, float], pickup: int, priority: int,
               deadline_s: float | None = None, snap: bool = False) -> dict[str, Any]:
        """A new order (destination ENU metres, ``pickup`` a depot index, ``deadline_s`` on the vehicles'
        clock): in SQLite when this returns its :meth:`order`, status ``pending`` and an estimated ETA
        (:mod:`skyrelay.service.eta`); the dispatcher schedules it soon after. Raises ``ValueError``
        naming the field, or :class:`~skyrelay.service.intake.Overloaded`. ``snap``: see
        :meth:`~skyrelay.service.intake.Intake.receive`."""
        return self.order(self.intake.receive(destination, pickup, priority, deadline_s, snap))

    def cancel(self, oid: str) -> dict[str, Any]:
        self.order(oid)  # 404 first
        if self.intake.cancel(oid):  # not yet handed to the dispatcher: withdrawn here
            return self.order(oid)
        if self.intake.state(oid) == "closed":
            raise NotCancellable(f"order {oid}: no longer at its pickup (cancelled)")
        self.intake.wait_scheduled(oid, self.submit_timeout_s)
        try:
            self.d.cancel(oid, timeout_s=self.submit_timeout_s)
        except TimeoutError:
            raise Overloaded("the dispatcher did not answer in time", 503) from None
        except DispatchError as exc:
            raise NotCancellable(str(exc)) from None
        return self.order(oid)

    def orders(self) -> list[dict[str, Any]]:
        rm = self.model()
        with self._db:
            jobs, ops = self.store.jobs(), self.store.operations(legs=False)
        by_job: dict[str, list[OperationRow]] = {}
        for o in ops:
            by_job.setdefault(o.job, []).append(o)
        out = [self._order(rm, jid, j, by_job.get(jid, []), None) for jid, j in jobs.items()]
        return out + [self._received(oid) for oid in list(self.intake.received) if oid not in jobs]

    def order(self, oid: str) -> dict[str, Any]:
        if self.intake.state(oid) in ("waiting", "handing", "closed"):
            return self._received(oid)
        rm = self.model()
        with self._db:
            jobs = self.store.jobs()
            if oid not in jobs:
                if oid in self.intake.received:  # scheduled meanwhile, or refused
                    return self._received(oid)
                raise NotFound(f"no order {oid}")
            ops = self.store.operations(legs=False)
            chain = self.store.custody_chain(oid)
        return self._order(rm, oid, jobs[oid], [o for o in ops if o.job == oid], chain)

    def _received(self, oid: str) -> dict[str, Any]:
        """An order received and not scheduled yet (``pending``, the ETA estimated at its receipt), or
        withdrawn before it was (``cancelled``, with the reason)."""
        r = self.intake.received[oid]
        closed = self.intake.closed.get(oid)
        out = {"id": oid, "status": "cancelled" if closed else "pending", "eta_s": None if closed else r["eta_s"],
               "handoffs": 0, "delivered_at_s": None, "destination": list(r["destination"][:2]),
               "priority": r["priority"], "legs": [], "chain": [], "received_at_s": r["received_at_s"]}
        if closed:
            out["reason"] = closed
        return self._deadline(out)

    def _deadline(self, out: dict[str, Any]) -> dict[str, Any]:
        r = self.intake.received.get(out["id"])
        if r is not None and r.get("deadline_s") is not None:
            out["deadline_s"] = r["deadline_s"]
            out["late"] = out["eta_s"] is not None and out["eta_s"] > r["deadline_s"]
        return out

    def _order(self, rm: ReadModel, oid: str, j: JobRow, mine: list[OperationRow], chain: list[Custody] | None
               ) -> dict[str, Any]:
        """Order ``oid`` from its store rows (``j``, its operations ``mine``, its custody ``chain``) and
        the read model ``rm`` of one turn (its destination, priority and leg times)."""
        index = rm.job(oid)
        if index is None and oid in self.intake.received:
            return self._received(oid)  # in the store, not yet in a turn the loop has published: as received
        mine = sorted(mine, key=lambda o: o.index)
        status = {"in_transit": "in_flight"}.get(j.status, j.status)
        if status == "pending" and mine and all(o.drone and math.isfinite(o.rank) for o in mine):
            status = "scheduled"
        table = rm.table
        job = table.jobs[index] if index is not None else None
        out = {"id": oid, "status": status, "eta_s": self._eta(j, mine, index, table), "handoffs": j.handoffs,
               "delivered_at_s": j.delivered_at_s, "destination": list(job.destination[:2]) if job else None,
               "priority": job.priority if job else 0, "legs": [
                   {"index": o.index, "drone": o.drone, "status": o.status, "started_at_s": o.started_at_s,
                    "ended_at_s": o.ended_at_s,
                    "planned_s": o.leg_duration_s} for o in mine]}
        r = self.intake.received.get(oid)
        if out["eta_s"] is None and status == "pending" and r is not None:  # a leg without a drone yet
            out["eta_s"] = r["eta_s"]
        if chain is not None:
            out["chain"] = [{"kind": c.kind, "holder": c.holder, "t_s": c.t_s,
                             "position": None if c.position is None else [round(v, 2) for v in c.position]}
                            for c in chain]
        return self._deadline(out)

    def _eta(self, j: JobRow, mine: list[OperationRow], index: int | None, table: OperationTable) -> float | None:
        """When the parcel is (or was) put down at its destination, seconds: the delivery time; else the
        legs in order from now: a flown leg's end, the flight under way's start plus the schedule's time
        from take-off to the drop (the leg's own duration includes the flight home), then each pending
        leg from its queue's estimated start (or the leg before's end, if later) to its drop."""
        if j.status == "delivered":
            return j.delivered_at_s
        if j.status in ("lost", "cancelled") or not mine or index is None:
            return None
        t = self.now_s()
        for o in mine:
            op = int(table.first[index]) + int(o.index)
            drop = float(table.opt_drop[int(table.opt_ptr[op]):int(table.opt_ptr[op + 1])].min())
            if o.status == "done":
                t = max(t, o.ended_at_s or t)
            elif o.status == "active":
                t = max(t, (o.started_at_s or t) + drop)
            elif math.isfinite(o.rank):
                t = max(t, o.rank) + drop
            else:
                return None
        return round(t, 1)

    # ---- vehicles, airspace, world ------------------------------------------------------------------
    def vehicles(self) -> list[dict[str, Any]]:
        """Each vehicle: position (degrees and ENU m), heading (degrees from north, from its last move),
        the telemetry's time (``time_s``, vehicles' clock) and velocity (``velocity_mps``: east, north,
        up), ``in_air``, ``emergency`` (MAV_STATE critical or emergency), mode, battery, the parcel it
        holds and its current leg. Read at most every ``vehicles_s`` (0.2 s): the page's feed, Remote ID
        and every client share one read."""
        with self._vlock:
            if self._vehicles is not None and time.monotonic() - self._vehicles[0] < self.vehicles_s:
                return self._vehicles[1]
            out = self._read_vehicles()
            self._vehicles = (time.monotonic(), out)
            return out

    def _read_vehicles(self) -> list[dict[str, Any]]:
        rm = self.model()
        with self._db:
            rows = self.store.vehicles()
            active = {o.drone: o for o in self.store.operations(legs=False, status="active")}
            holding = {o.drone: self.store.custody(o.job) for o in active.values()}
        states = [self.d.links.state(spec.id) for spec in rm.specs]
        fixed = [s for s in states if s.lat is not None]
        enu = iter(rm.world.from_geodetic([[s.lat, s.lon, s.alt_m] for s in fixed]).round(2).tolist()
                   if fixed else [])  # one conversion for the fleet
        out = []
        for spec, s in zip(rm.specs, states, strict=True):
            x, y, z = next(enu) if s.lat is not None else (None, None, None)
            heading = self._heading(spec.id, x, y)
            op, c = active.get(spec.id), holding.get(spec.id)
            row = rows.get(spec.id)
            out.append({"id": spec.id, "station": spec.station, "status": row.status if row else None,
                        "lat": s.lat, "lon": s.lon, "alt_m": s.alt_m, "x": x, "y": y, "z": z,
                        "heading_deg": heading, "time_s": s.time_s,
                        "velocity_mps": [round(s.east_mps, 2), round(s.north_mps, 2), round(s.climb_mps, 2)],
                        "in_air": s.in_air, "emergency": s.system_status in _EMERGENCY_STATES,
                        "mode": s.mode, "armed": s.armed, "battery_pct": s.battery_pct,
                        "parcel": op.job if op and c and c.kind == "drone" and c.holder == spec.id else None,
                        "leg": None if op is None else {"order": op.job, "index": op.index,
                                                        "started_at_s": op.started_at_s,
                                                        "planned_s": op.leg_duration_s}})
        return out

    def _heading(self, vid: str, x: float | None, y: float | None) -> float | None:
        with self._db:
            last = self._last_xy.get(vid)
            if x is None:
                return last[2] if last else None
            heading = last[2] if last else None
            if last is not None and math.hypot(x - last[0], y - last[1]) > 0.5:
                heading = round(math.degrees(math.atan2(x - last[0], y - last[1])) % 360.0, 1)
            if last is None or heading != last[2] or math.hypot(x - last[0], y - last[1]) > 0.5:
                self._last_xy[vid] = (x, y, heading)
            return heading

    def remote_id_snapshot(self) -> Snapshot:
        """The flights Remote ID shows (:mod:`skyrelay.service.remote_id`): the vehicles of :meth:`vehicles`
        (the one cached read the live feed and ``GET /vehicles`` share: the links' thread-safe copies and
        the store's active operations) flying a leg, with their track of the last minute from the links
        (:meth:`~fleet.telemetry.VehicleLinks.track_since`, a copy of the tail), in ENU metres, and the
        serial number each vehicle's Remote ID broadcasts (a copy of its state); the world's origin, the
        epoch and the options from the read model."""
        rm = self.model()
        origin = rm.world.origin
        now_s = self.now_s()
        flights = []
        for v in self.vehicles():
            if v["leg"] is None or v["x"] is None:
                continue
            track = self.d.links.track_since(v["id"], now_s - NET_MAX_NEAR_REAL_TIME_DATA_PERIOD_S)
            recent: tuple[tuple[float, float, float, float], ...] = ()
            if track:
                t, lat, lon, alt = (np.array(column, dtype=float) for column in zip(*track, strict=True))
                x, y, z = geodetic_to_enu(lat, lon, alt, origin)
                recent = tuple(zip(t.tolist(), x.tolist(), y.tolist(), z.tolist(), strict=True))
            serial = self.d.links.state(v["id"]).remote_id.basic_id
            flights.append(FlightState(v["id"], v["leg"]["order"], int(v["leg"]["index"]),
                                       v["time_s"] if v["time_s"] is not None else now_s, (v["x"], v["y"], v["z"]),
                                       tuple(v["velocity_mps"]), v["in_air"], v["emergency"], recent, serial))
        with self._db:
            run_id = self.store.run_id()
        xmin, ymin, _zmin, xmax, ymax, _zmax = rm.world.bounds.as_tuple()
        operator_id = rm.options.operator_id if rm.options.require_remote_id else None
        return Snapshot(now_s, rm.epoch_unix_s, origin, run_id, tuple(flights), self.simulated,
                        (xmin, ymin, xmax, ymax), operator_id)

    def intents(self) -> dict[str, Any]:
        try:
            return self.d.intents_geojson() or {"type": "FeatureCollection", "features": []}
        except TimeoutError:
            raise Overloaded("the dispatcher did not answer in time", 503) from None

    def add_no_fly(self, footprint_enu: list[list[float]], floor_m: float, ceiling_m: float,
                   name: str | None, start_s: float | None = None, end_s: float | None = None,
                   shape_field: str | None = None) -> dict[str, Any]:
        """A no-fly prism (footprint ENU metres, altitudes metres above the world's origin) from
        ``start_s`` (None: now) to ``end_s`` (None: for good), seconds on the vehicles' clock
        (:mod:`skyrelay.service.nofly`); {"replanning": vehicles re-planning their flight around it now,
        "active", "start_s", "end_s", "clipped"}.

        The outline is checked as a world file's is (:func:`~planner.world_io.parse_outline`: a
        GeoJSON polygon can be simple in degrees and still fold once in ENU metres) and clipped to the
        world's bounds (:func:`~planner.world_io.within_bounds`); a zone wholly outside them is
        refused (``ValueError``: 422), one that straddles them is kept clipped (``"clipped": true``). A
        zone in force at once is in the read model when this returns (the turn that applied it ended)."""
        where = "footprint" if shape_field is None else shape_field
        world = self.model().world
        n = len(self.nofly.windows) + len(world.no_fly)
        asked = Prism(parse_outline(footprint_enu, where), float(floor_m), float(ceiling_m), name or f"nfz{n + 1}")
        zone = within_bounds(asked, world.bounds, where)
        try:
            answer = self.nofly.add(zone, start_s, end_s, timeout_s=self.submit_timeout_s)
        except TimeoutError:
            raise Overloaded("the dispatcher did not answer in time", 503) from None
        if answer["active"]:
            self.d.next_read_model(self.submit_timeout_s)  # so that the answer's world holds the zone
        return {**answer, "clipped": zone is not asked}

    def world(self) -> dict[str, Any]:
        """What the live page draws, ENU metres: bounds, buildings, no-fly zones, cells, stations, depots;
        and the geodetic origin (the page maps the intents' lon/lat to the local frame with it)."""
        rm = self.model()
        w, model = rm.world, rm.model
        b = w.bounds
        return {"bounds": [b.xmin, b.ymin, b.xmax, b.ymax], "origin": w.origin.to_dict(),
                "buildings": [{"id": p.id, "footprint": p.footprint.round(2).tolist(), "height_m": p.zmax}
                              for p in w.obstacles],
                "no_fly": [{"id": p.id, "footprint": p.footprint.round(2).tolist(), "floor_m": p.zmin,
                            "ceiling_m": p.zmax} for p in w.no_fly],
                "cells": [model.cell_polygon(i).round(2).tolist() for i in range(len(model.cells))],
                "stations": [[s.x, s.y] for s in model.stations],
                "depots": [{"id": d.id, "x": d.x, "y": d.y} for d in model.depots]}

    def bounds(self) -> tuple[float, float, float, float, float, float]:
        """The world's bounds, (xmin, ymin, zmin, xmax, ymax, zmax) in ENU metres."""
        return self.model().world.bounds.as_tuple()

    def depot_count(self) -> int:
        """How many depots an order's ``pickup`` can name (indices 0 .. count - 1)."""
        return len(self.model().model.depots)

    def to_enu(self, lat: float, lon: float) -> tuple[float, float]:
        world = self.model().world
        e = world.from_geodetic([[lat, lon, world.origin.alt]])[0]
        return float(e[0]), float(e[1])

    def report(self) -> dict[str, Any]:
        """``report.json`` so far, from the store."""
        rm = self.model()
        with self._db:
            return build_report(self.store, rm.world, rm.table, rm.vehicles, rm.options)

    def events_after(self, seq: int) -> list[dict[str, Any]]:
        """The store's events after ``seq``, each as one flat object (:meth:`~fleet.dispatch.EventRow.as_dict`)."""
        with self._db:
            return [e.as_dict() for e in self.store.events(after_seq=seq)]
