"""A decoded schedule: who flies which operation when, the drones' timelines, and ``schedule.json``.

Times are seconds from the start of the schedule; positions ENU metres; energies seconds of flight.

``schedule.json`` (version 1) is self-contained, so anyone can check it without our code:

* ``stations`` [{id, x, y}], ``depot`` [x, y] (the first depot; ``depots`` lists them all),
  ``drones`` [{id, station}], ``speed`` (m/s), ``capacity`` (flight time of a full charge, s),
  ``charge_rate`` (flight time regained per second idle at home);
* ``jobs`` [{id, destination [x, y], route (station ids), depot}];
* ``operations`` [{job, index, drone, pickup [x, y], dropoff [x, y], start, dropped, end, energy}] in
  time order (by start, then job id, then index): the drone leaves its home station at ``start``, picks
  the parcel up at ``pickup``, puts it down at ``dropoff`` at ``dropped`` and is back home at ``end``;
  ``energy`` is the flight time it drained (equal to ``end - start`` for straight legs);
* ``makespan`` (the last ``end``), ``handoff`` ("home": a job's next operation starts no earlier than the
  previous drone is back home; "dropped": no earlier than the parcel is put down), ``charge_while_idle``
  (true: a drone charges whenever it is at home, from full at t = 0, never above capacity),
  ``idle_drones_pct`` (drones that fly nothing, thesis Table 11), ``idle_time_pct`` (drone time not
  flying, over drones x makespan), ``algorithm``, ``seed``, ``lower_bound`` when known.

Feasibility, as the tests check it: a job's operations chain depot -> route -> destination in index
order, each starting after the previous one's ``end`` (or ``dropped``); one operation at a time per drone;
battery (capacity, recharged while idle at ``charge_rate``) never below zero; every drone ends at home.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fleet import input_fields as F
from fleet.jobs import OperationTable
from planner.json_input import read_json

__all__ = ["ScheduledOperation", "Schedule", "from_decoded"]


@dataclass(frozen=True)
class ScheduledOperation:
    """Operation ``op`` (table id) of job ``job`` flown by ``drone`` from ``station``."""

    op: int
    job: int
    index: int
    drone: int
    station: int
    start_s: float
    dropped_s: float
    end_s: float
    energy_s: float


@dataclass
class Schedule:
    """Every operation's drone and times (:class:`ScheduledOperation`, indexed by operation id)."""

    table: OperationTable
    handoff: str
    operations: tuple[ScheduledOperation, ...]
    makespan: float
    algorithm: str = ""
    seed: int | None = None
    lower_bound: float | None = None
    stats: dict[str, Any] = field(default_factory=dict)
    charge_while_idle: bool = True

    # ---- figures --------------------------------------------------------------------------------
    @property
    def idle_drones_pct(self) -> float:
        """Share of drones that fly no operation, percent (the thesis' Table 11)."""
        used = {o.drone for o in self.operations}
        return 100.0 * (1.0 - len(used) / self.table.n_drones)

    @property
    def idle_time_pct(self) -> float:
        """Share of drone time (drones x makespan) not spent flying, percent."""
        if self.makespan <= 0:
            return 100.0
        busy = sum(o.end_s - o.start_s for o in self.operations)
        return 100.0 * (1.0 - busy / (self.table.n_drones * self.makespan))

    def job_span(self, job: int) -> tuple[float, float]:
        """(start of the first operation, end of the last) of job ``job``, seconds."""
        t = self.table
        ops = self.operations[t.first[job]: t.first[job] + t.count[job]]
        return (ops[0].start_s, ops[-1].end_s)

    def timeline(self, drone: int) -> list[tuple[str, float, float, int | None]]:
        """Drone ``drone``'s events in time order: ("fly", start, end, op id) and ("charge", start, end,
        None): with idle charging, the charging at home after each flight until full or until the next
        flight; without, the wait just before a flight that needs it."""
        t = self.table
        ops = sorted((o for o in self.operations if o.drone == drone), key=lambda o: o.start_s)
        out: list[tuple[str, float, float, int | None]] = []
        battery, clock = t.capacity_s, 0.0
        for o in ops:
            if self.charge_while_idle:
                need = (t.capacity_s - battery) / t.charge_rate
                if need > 1e-12 and o.start_s > clock:
                    out.append(("charge", clock, min(o.start_s, clock + need), None))
                battery = min(t.capacity_s, battery + (o.start_s - clock) * t.charge_rate) - o.energy_s
            else:
                need = max(0.0, o.energy_s - battery) / t.charge_rate
                if need > 1e-12:
                    out.append(("charge", o.start_s - need, o.start_s, None))
                battery = max(battery, o.energy_s) - o.energy_s
            out.append(("fly", o.start_s, o.end_s, o.op))
            clock = o.end_s
        if self.charge_while_idle and battery < t.capacity_s - 1e-12:
            out.append(("charge", clock, clock + (t.capacity_s - battery) / t.charge_rate, None))
        return out

    # ---- schedule.json --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        t = self.table
        m = t.model
        ops = sorted(self.operations, key=lambda o: (o.start_s, t.jobs[o.job].id, o.index))
        legs = t.operations
        out: dict[str, Any] = {
            "version": 1,
            "stations": [{"id": s.id, "x": s.x, "y": s.y} for s in m.stations],
            "depot": [m.depots[0].x, m.depots[0].y],
            "depots": [{"id": d.id, "x": d.x, "y": d.y} for d in m.depots],
            "drones": [{"id": d, "station": int(t.drone_station[d])} for d in range(t.n_drones)],
            "speed": self.stats.get("speed", 1.0),
            "capacity": t.capacity_s,
            "charge_rate": t.charge_rate,
            "handoff": self.handoff,
            "charge_while_idle": self.charge_while_idle,
            "jobs": [{"id": j.id, "destination": list(j.destination[:2]), "route": list(r), "depot": j.depot,
                      **({"priority": j.priority} if j.priority else {})}
                     for j, r in zip(t.jobs, t.routes, strict=True)],
            "operations": [{"job": t.jobs[o.job].id, "index": o.index, "drone": o.drone,
                            "pickup": list(legs[o.op].pickup[:2]), "dropoff": list(legs[o.op].dropoff[:2]),
                            "start": o.start_s, "dropped": o.dropped_s, "end": o.end_s,
                            "energy": o.energy_s} for o in ops],
            "makespan": self.makespan,
            "idle_drones_pct": self.idle_drones_pct,
            "idle_time_pct": self.idle_time_pct,
            "algorithm": self.algorithm,
            "seed": self.seed,
        }
        if self.lower_bound is not None:
            out["lower_bound"] = self.lower_bound
        return out

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1) + "\n", encoding="utf-8")

    @classmethod
    def load(cls, table: OperationTable, path: str | Path) -> Schedule:
        """Read ``schedule.json`` over ``table`` (see :meth:`from_dict`); a bad file is a ScheduleError."""
        from fleet.errors import ScheduleError

        return cls.from_dict(table, read_json(path, ScheduleError), source=str(path))

    @classmethod
    def from_dict(cls, table: OperationTable, data: Any, source: str = "<schedule>") -> Schedule:
        """The schedule of ``schedule.json`` data over ``table`` (the same instance's
        :meth:`fleet.instance.Instance.table`), e.g. to re-schedule after a restart. Operations are matched
        by (job id, index); every operation of the table must be there, once, with finite times in order
        (start <= dropped <= end) and a drone of the table. Fields the table already fixes (stations,
        routes, positions) are not read back."""
        from fleet.errors import ScheduleError

        def err(where: str, what: str) -> ScheduleError:
            return ScheduleError(f"{source}: {where}: {what}")

        data = F.obj(data, source, ScheduleError)
        index = {(job.id, int(i)): int(table.first[j]) + int(i) for j, job in enumerate(table.jobs)
                 for i in range(int(table.count[j]))}
        ops: dict[int, ScheduledOperation] = {}
        for k, o in enumerate(F.items(data.get("operations", []), f"{source}: operations", table.n_ops,
                                      ScheduleError)):
            where = f"operations[{k}]"
            o = F.obj(o, f"{source}: {where}", ScheduleError)
            job = F.text(o.get("job"), f"{source}: {where}.job", ScheduleError, numbers=True)
            i = F.integer(o.get("index"), f"{source}: {where}.index", 0, 10**6, ScheduleError)
            if (job, i) not in index:
                raise err(where, f"job {job!r} operation {i} is not an operation of this instance")
            op = index[(job, i)]
            if op in ops:
                raise err(where, f"job {job!r} operation {i} is listed twice")
            drone = o.get("drone")
            if isinstance(drone, int) and not isinstance(drone, bool) and not 0 <= drone < table.n_drones:
                raise err(where, f"drone {drone} does not exist")
            drone = F.integer(drone, f"{source}: {where}.drone", 0, table.n_drones - 1, ScheduleError)
            t = [F.number(o.get(key), f"{source}: {where}.{key}", 0.0, 1e12, ScheduleError)
                 for key in ("start", "dropped", "end")]
            if not t[0] <= t[1] <= t[2]:
                raise err(where, f"times must run start <= dropped <= end, got {t[0]:g}, {t[1]:g}, {t[2]:g}")
            energy = F.number(o.get("energy", t[2] - t[0]), f"{source}: {where}.energy", 0.0, 1e12, ScheduleError)
            ops[op] = ScheduledOperation(op, int(table.op_job[op]), i, drone, int(table.drone_station[drone]),
                                         t[0], t[1], t[2], energy)
        missing = [o for o in range(table.n_ops) if o not in ops]
        if missing:
            absent = table.operations[missing[0]]
            raise ScheduleError(f"{source}: job {table.jobs[absent.job].id} operation {absent.index} is missing")
        handoff = data.get("handoff", "home")
        if handoff not in ("home", "dropped"):
            raise err("handoff", f"must be 'home' or 'dropped', got {F.show(handoff)}")
        idle = data.get("charge_while_idle", True)
        if not isinstance(idle, bool):
            raise err("charge_while_idle", f"must be true or false, got {F.show(idle)}")
        seed = data.get("seed")
        seed = None if seed is None else F.integer(seed, f"{source}: seed", -2**63, 2**63 - 1, ScheduleError)
        bound = data.get("lower_bound")
        bound = None if bound is None else F.number(bound, f"{source}: lower_bound", 0.0, 1e12, ScheduleError)
        stats = {"speed": F.number(data.get("speed", 1.0), f"{source}: speed", 1e-9, 1e9, ScheduleError)}
        algorithm = F.text(data.get("algorithm", ""), f"{source}: algorithm", ScheduleError)
        return cls(table, handoff, tuple(ops[o] for o in range(table.n_ops)),
                   float(max((o.end_s for o in ops.values()), default=0.0)), algorithm, seed, bound, stats, idle)


def from_decoded(table: OperationTable, handoff: str, decoded: dict[str, Any],
                 fixed: dict[int, ScheduledOperation] | None = None, **meta: Any) -> Schedule:
    """A :class:`Schedule` from :meth:`fleet.decoder.Decoder.decode` output, plus ``fixed`` operations
    (by operation id) kept from an earlier schedule."""
    ops = []
    fixed = fixed or {}
    for o in range(table.n_ops):
        if o in fixed:
            ops.append(fixed[o])
            continue
        c = int(decoded["option"][o])
        start = float(decoded["start"][o])
        ops.append(ScheduledOperation(o, int(table.op_job[o]), int(table.op_index[o]), int(decoded["drone"][o]),
                                      int(table.opt_station[c]), start, start + float(table.opt_drop[c]),
                                      float(decoded["end"][o]), float(table.opt_energy[c])))
    makespan = max((o.end_s for o in ops), default=0.0)
    return Schedule(table, handoff, tuple(ops), float(makespan), **meta)

