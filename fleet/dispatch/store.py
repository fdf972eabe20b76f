"""The dispatcher's durable state: jobs, operations, vehicles, parcel custody and every event, in SQLite.

One SQLite file in WAL mode; every state change is one transaction that updates the row(s) and appends
an event, so a dispatcher killed at any instant (even with SIGKILL) leaves a file that says exactly
what had happened, and :meth:`DispatchStore.open` on it resumes from there.

Tables:

* ``meta(key, value)``: the run's inputs as JSON (instance, schedule, vehicles, options), ``kind``
  (``"skyrelay-dispatch"``: how a file is known to be ours), ``run_id`` (a UUID: the namespace of the
  ids the run publishes) and ``finished`` (the run ended).
* ``jobs(id, status, handoffs, delivered_at_s, lost_x, lost_y, lost_z)``: status ``pending``,
  ``in_transit``, ``delivered``, ``lost`` or ``cancelled`` (withdrawn while still at its pickup).
* ``operations(job, idx, drone, status, attempt, started_at_s, ended_at_s, rank, leg)``: status
  ``pending``, ``active`` (uploaded and flying), ``done`` or ``failed``; ``rank`` orders a drone's
  queue (the estimated start, seconds); ``leg`` is the JSON of the leg being flown (its mission items,
  grab/release seqs, planned track and duration), so a resumed run follows the very mission it uploaded.
* ``vehicles(id, status, reason)``: ``ok`` or ``out``.
* ``custody(parcel, seq, holder_kind, holder, x, y, z, t_s)``: append-only; holder_kind is ``depot``,
  ``station``, ``drone``, ``point`` (dropped somewhere) or ``destination``.
* ``track(vehicle, t_s, lat, lon, alt)``: the flown tracks from the vehicles' own telemetry (degrees,
  metres AMSL), appended in batches; telemetry, not state, so batched rather than one row a change.
* ``events(seq, t_s, kind, vehicle, job, data)``: append-only log; ``data`` is JSON.

Times ``*_s`` are seconds on the vehicles' clock (simulated time against the simulator), positions are
ENU metres of the world.

Reads return typed rows, one frozen dataclass per table: :class:`JobRow`, :class:`OperationRow`,
:class:`VehicleRow`, :class:`Custody`, :class:`EventRow` (``meta`` stays a dictionary of its keys'
JSON values, ``track`` tuples of samples).

Opening is careful with what it is given (issue 16): :meth:`DispatchStore.create` refuses a file that
exists unless ``force_new``; :meth:`DispatchStore.open` first inspects the file read-only and refuses,
without writing a byte, a file that is not SQLite, is corrupt, holds other tables than ours, or whose
``meta`` rows do not parse.
"""

from __future__ import annotations

import json
import sqlite3
import uuid
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from fleet.dispatch.store_inspect import StoreError, inspect_file

__all__ = ["DispatchStore", "Custody", "JobRow", "OperationRow", "VehicleRow", "EventRow", "StoreError", "KIND",
           "ENDED"]

KIND = "skyrelay-dispatch"
#: job statuses after which nothing more is flown for the job
ENDED = ("delivered", "lost", "cancelled")

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY, status TEXT NOT NULL DEFAULT 'pending', handoffs INTEGER NOT NULL DEFAULT 0,
    delivered_at_s REAL, lost_x REAL, lost_y REAL, lost_z REAL);
CREATE TABLE IF NOT EXISTS operations (
    job TEXT NOT NULL, idx INTEGER NOT NULL, drone TEXT, status TEXT NOT NULL DEFAULT 'pending',
    attempt INTEGER NOT NULL DEFAULT 0, started_at_s REAL, ended_at_s REAL, rank REAL NOT NULL DEFAULT 0,
    leg TEXT, PRIMARY KEY (job, idx));
CREATE TABLE IF NOT EXISTS vehicles (id TEXT PRIMARY KEY, status TEXT NOT NULL DEFAULT 'ok', reason TEXT);
CREATE TABLE IF NOT EXISTS custody (
    parcel TEXT NOT NULL, seq INTEGER NOT NULL, holder_kind TEXT NOT NULL, holder TEXT,
    x REAL, y REAL, z REAL, t_s REAL, PRIMARY KEY (parcel, seq));
CREATE TABLE IF NOT EXISTS track (
    vehicle TEXT NOT NULL, t_s REAL NOT NULL, lat REAL, lon REAL, alt REAL, PRIMARY KEY (vehicle, t_s));
CREATE TABLE IF NOT EXISTS events (
    seq INTEGER PRIMARY KEY AUTOINCREMENT, t_s REAL, kind TEXT NOT NULL, vehicle TEXT, job TEXT, data TEXT);
"""


@dataclass(frozen=True)
class JobRow:
    """A ``jobs`` row: ``status`` pending/in_transit/delivered/lost/cancelled, the hand-offs so far, when
    it was delivered (s) and where it was lost (ENU m), if it was."""

    id: str
    status: str
    handoffs: int
    delivered_at_s: float | None
    lost_at: tuple[float, float, float] | None


@dataclass(frozen=True)
class OperationRow:
    """An ``operations`` row: leg ``index`` of ``job``, its ``drone`` (None: unassigned), ``status``
    pending/active/done/failed, the ``attempt``s started, start and end (s), ``rank`` (its queue's
    order, the estimated start, s; inf: not placed yet), ``leg_duration_s`` (the planned duration of
    the leg stored, s; None until it is flown) and ``leg``: the stored leg's JSON, parsed (mission
    items, grab/release seqs, track, timeline), when read with ``legs=True``, else None. The same
    parsed leg is handed to every reader until the text changes: never change it."""

    job: str
    index: int
    drone: str | None
    status: str
    attempt: int
    started_at_s: float | None
    ended_at_s: float | None
    rank: float
    leg_duration_s: float | None
    leg: dict[str, Any] | None


@dataclass(frozen=True)
class VehicleRow:
    """A ``vehicles`` row: ``status`` ok/out and the reason it is out."""

    id: str
    status: str
    reason: str | None


@dataclass(frozen=True)
class EventRow:
    """An ``events`` row: ``seq`` (its order), ``t_s``, ``kind``, the vehicle and job it concerns, and
    ``data``, the event's own fields (read-only)."""

    seq: int
    t_s: float | None
    kind: str
    vehicle: str | None
    job: str | None
    data: Mapping[str, Any]

    def as_dict(self) -> dict[str, Any]:
        """The event as one flat JSON object, ``data``'s fields beside the columns (the live feed's frames)."""
        return {"seq": self.seq, "t_s": self.t_s, "kind": self.kind, "vehicle": self.vehicle, "job": self.job,
                **self.data}


@dataclass(frozen=True)
class Custody:
    """Where a parcel is: ``kind`` in depot/station/drone/point/destination, ``holder`` its id."""

    kind: str
    holder: str | None
    position: tuple[float, float, float] | None
    t_s: float | None


class DispatchStore:
    """SQLite-backed state of one dispatch run. Not shared between threads: one owner calls it."""

    def __init__(self, conn: sqlite3.Connection, path: str) -> None:
        self._conn = conn
        self.path = path
        self._legs_parsed: dict[str, Any] = {}  # leg JSON text -> parsed (see operations)
        self._writes = 0  # transactions committed through this connection
        self._read: dict[tuple, tuple[tuple[int, int], Any]] = {}  # (reader, args) -> (version, rows)

    # ---- opening ----------------------------------------------------------------------------------
    @classmethod
    def create(cls, path: str | Path, meta: dict[str, Any], jobs: list[str],
               operations: list[tuple[str, int, str | None, float]], vehicles: list[str], *,
               force_new: bool = False) -> DispatchStore:
        """A new run in a new file: ``operations`` are (job, index, drone, rank). An existing file is
        refused (it may be the record a resume needs, or not ours at all) unless ``force_new``."""
        path = Path(path)
        if path.exists() and not force_new:
            raise StoreError(f"{path} already exists: continue that run with --resume {path}, "
                             f"or replace it with --force-new")
        if force_new:
            for suffix in ("", "-wal", "-shm"):
                Path(str(path) + suffix).unlink(missing_ok=True)
        store = cls._connect(path)
        with store._tx() as c:
            c.executemany("INSERT INTO meta VALUES (?, ?)",
                          [(k, json.dumps(v)) for k, v in {"kind": KIND, "run_id": str(uuid.uuid4()), **meta}.items()])
            c.executemany("INSERT INTO jobs (id) VALUES (?)", [(j,) for j in jobs])
            c.executemany("INSERT INTO operations (job, idx, drone, rank) VALUES (?, ?, ?, ?)", operations)
            c.executemany("INSERT INTO vehicles (id) VALUES (?)", [(v,) for v in vehicles])
            c.execute("INSERT INTO events (t_s, kind, data) VALUES (0, 'run-created', ?)",
                      (json.dumps({"jobs": len(jobs), "operations": len(operations)}),))
        return store

    @classmethod
    def open(cls, path: str | Path) -> DispatchStore:
        """An existing run, to resume it; see the module docstring for what is refused."""
        path = Path(path)
        if not path.is_file():
            raise StoreError(f"{path}: no such dispatch database")
        inspect_file(path)
        try:
            store = cls._connect(path)
            meta = store.meta()
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{path}: not a dispatch database ({exc})") from None
        if meta.get("kind") != KIND:
            raise StoreError(f"{path}: holds no dispatch run")
        return store

    @classmethod
    def _connect(cls, path: Path) -> DispatchStore:
        conn = sqlite3.connect(str(path), isolation_level=None, check_same_thread=False)
        conn.execute("PRAGMA journal_mode=WAL")
        conn.execute("PRAGMA synchronous=NORMAL")
        conn.executescript(SCHEMA)
        return cls(conn, str(path))

    def close(self) -> None:
        self._conn.close()

    @contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        c = self._conn
        c.execute("BEGIN IMMEDIATE")
        try:
            yield c
        except BaseException:
            c.execute("ROLLBACK")
            raise
        c.execute("COMMIT")
        self._writes += 1

    def _cached(self, key: tuple, read: Callable[[], Any]) -> Any:
        """``read()``, or what it returned last time if the database has not changed since: not through
        this connection (its commits are counted) nor through another (SQLite's ``data_version``). The
        core reads its jobs and operations a few times per loop turn, and most turns write nothing."""
        version = (self._writes, self._conn.execute("PRAGMA data_version").fetchone()[0])
        hit = self._read.get(key)
        if hit is not None and hit[0] == version:
            return hit[1]
        value = read()
        self._read[key] = (version, value)
        return value

    def _event(self, c: sqlite3.Connection, t_s: float | None, kind: str, vehicle: str | None = None,
               job: str | None = None, **data: Any) -> None:
        c.execute("INSERT INTO events (t_s, kind, vehicle, job, data) VALUES (?, ?, ?, ?, ?)",
                  (t_s, kind, vehicle, job, json.dumps(data)))

    # ---- reading ----------------------------------------------------------------------------------
    def run_id(self) -> str:
        """The run's id: a UUID written when the run was created (the namespace of the ids the run
        publishes, :func:`fleet.airspace.entity_uuid`); for a file written before it was, the file's
        resolved path, which a resume keeps."""
        r = self._conn.execute("SELECT value FROM meta WHERE key = 'run_id'").fetchone()
        return json.loads(r[0]) if r is not None else str(Path(self.path).resolve())

    def meta(self) -> dict[str, Any]:
        return {k: json.loads(v) for k, v in self._conn.execute("SELECT key, value FROM meta")}

    def jobs(self) -> dict[str, JobRow]:
        """Every job by id (:class:`JobRow`). The same rows are returned until the database changes."""
        return dict(self._cached(("jobs",), self._jobs))

    def _jobs(self) -> dict[str, JobRow]:
        rows = self._conn.execute("SELECT id, status, handoffs, delivered_at_s, lost_x, lost_y, lost_z FROM jobs")
        return {r[0]: JobRow(r[0], r[1], r[2], r[3], None if r[4] is None else (r[4], r[5], r[6])) for r in rows}

    def operations(self, legs: bool = True, status: str | None = None) -> list[OperationRow]:
        """Every operation (of ``status`` only, if given), in queue order (rank), its ``leg`` parsed
        (None until it is flown); without ``legs``, ``leg`` is None and only ``leg_duration_s`` is read
        (a leg holds its mission and track: parsing every one is what a frequent reader cannot
        afford). The same rows are returned until the database changes."""
        return list(self._cached(("operations", legs, status), lambda: self._operations(legs, status)))

    def _operations(self, legs: bool, status: str | None) -> list[OperationRow]:
        leg = "leg" if legs else "json_extract(leg, '$.duration_s')"
        where = "" if status is None else " WHERE status = ?"
        rows = self._conn.execute(f"SELECT job, idx, drone, status, attempt, started_at_s, ended_at_s, rank, {leg} "
                                  f"FROM operations{where} ORDER BY rank, job, idx",
                                  () if status is None else (status,)).fetchall()
        # the core reads every operation a few times per loop turn: a leg's JSON (its mission and timeline,
        # tens of kB) is parsed once per text, not each time (read-only: callers never change it)
        cache = self._legs_parsed
        if len(cache) > 4 * len(rows) + 64:
            cache.clear()
        out = []
        for job, idx, drone, state, attempt, started, ended, rank, stored in rows:
            parsed = duration = None
            if stored is not None and legs:
                if stored not in cache:
                    cache[stored] = json.loads(stored)
                parsed = cache[stored]
                duration = parsed.get("duration_s")
            elif stored is not None:
                duration = stored
            out.append(OperationRow(job, idx, drone, state, attempt, started, ended, rank, duration, parsed))
        return out

    def finished(self) -> bool:
        """The run ended (every parcel delivered or lost)."""
        r = self._conn.execute("SELECT value FROM meta WHERE key = 'finished'").fetchone()
        return bool(r and json.loads(r[0]))

    def vehicles(self) -> dict[str, VehicleRow]:
        """Every vehicle by id (:class:`VehicleRow`). The same rows are returned until the database changes."""
        return dict(self._cached(("vehicles",), lambda: {
            r[0]: VehicleRow(r[0], r[1], r[2]) for r in self._conn.execute("SELECT id, status, reason FROM vehicles")}))

    def custody(self, parcel: str) -> Custody | None:
        r = self._conn.execute("SELECT holder_kind, holder, x, y, z, t_s FROM custody WHERE parcel = ? "
                               "ORDER BY seq DESC LIMIT 1", (parcel,)).fetchone()
        if r is None:
            return None
        return Custody(r[0], r[1], None if r[2] is None else (r[2], r[3], r[4]), r[5])

    def custody_chain(self, parcel: str) -> list[Custody]:
        rows = self._conn.execute("SELECT holder_kind, holder, x, y, z, t_s FROM custody WHERE parcel = ? "
                                  "ORDER BY seq", (parcel,))
        return [Custody(r[0], r[1], None if r[2] is None else (r[2], r[3], r[4]), r[5]) for r in rows]

    def events(self, kind: str | None = None, after_seq: int = 0) -> list[EventRow]:
        """The events in order; of one ``kind`` only if given; those after ``after_seq`` (a live tail)."""
        sql = "SELECT seq, t_s, kind, vehicle, job, data FROM events WHERE seq > ?"
        rows = self._conn.execute(sql + (" AND kind = ? ORDER BY seq" if kind else " ORDER BY seq"),
                                  (after_seq, kind) if kind else (after_seq,))
        return [EventRow(r[0], r[1], r[2], r[3], r[4], MappingProxyType(json.loads(r[5] or "{}"))) for r in rows]

    # ---- state changes: one transaction each --------------------------------------------------------
    def set_meta(self, key: str, value: Any) -> None:
        with self._tx() as c:
            c.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, json.dumps(value)))

    def record_custody(self, parcel: str, kind: str, holder: str | None, position: tuple[float, float, float] | None,
                       t_s: float, event: str = "custody") -> None:
        with self._tx() as c:
            self._custody(c, parcel, kind, holder, position, t_s)
            self._event(c, t_s, event, holder if kind == "drone" else None, parcel, holder_kind=kind, holder=holder)

    def _custody(self, c: sqlite3.Connection, parcel: str, kind: str, holder: str | None,
                 position: tuple[float, float, float] | None, t_s: float) -> None:
        seq = c.execute("SELECT coalesce(max(seq), -1) + 1 FROM custody WHERE parcel = ?", (parcel,)).fetchone()[0]
        x, y, z = position if position is not None else (None, None, None)
        c.execute("INSERT INTO custody VALUES (?, ?, ?, ?, ?, ?, ?, ?)", (parcel, seq, kind, holder, x, y, z, t_s))

    def start_operation(self, job: str, idx: int, drone: str, t_s: float, leg: dict[str, Any],
                        **data: Any) -> None:
        """The operation is being uploaded and flown with ``leg`` (JSON-able); ``data`` (battery, planned
        figures) goes to the event."""
        with self._tx() as c:
            c.execute("UPDATE operations SET status = 'active', drone = ?, attempt = attempt + 1, started_at_s = ?, "
                      "leg = ? WHERE job = ? AND idx = ?", (drone, t_s, json.dumps(leg), job, idx))
            c.execute("UPDATE jobs SET status = 'in_transit' WHERE id = ? AND status = 'pending'", (job,))
            self._event(c, t_s, "operation-started", drone, job, index=idx, **data)

    def finish_operation(self, job: str, idx: int, drone: str, t_s: float, parcel_at: tuple[str, str | None],
                         position: tuple[float, float, float], final: bool) -> None:
        """The leg is flown and the parcel is put down at ``parcel_at`` (kind, id); ``final``: delivered."""
        with self._tx() as c:
            c.execute("UPDATE operations SET status = 'done', ended_at_s = ? WHERE job = ? AND idx = ?",
                      (t_s, job, idx))
            self._custody(c, job, parcel_at[0], parcel_at[1], position, t_s)
            if final:
                n = c.execute("UPDATE jobs SET status = 'delivered', delivered_at_s = ? "
                              "WHERE id = ? AND status != 'delivered'", (t_s, job)).rowcount
                if n != 1:
                    raise StoreError(f"{self.path}: parcel {job} would be delivered twice")
            else:
                c.execute("UPDATE jobs SET handoffs = handoffs + 1 WHERE id = ?", (job,))
            self._event(c, t_s, "delivered" if final else "handed-off", drone, job, index=idx,
                        at=list(parcel_at))

    def fail_operation(self, job: str, idx: int, drone: str, t_s: float, reason: str, keep_drone: bool = False) -> None:
        """The flight ended without its work done: the operation is pending again (on the same drone
        if ``keep_drone``, e.g. a missed grab flown again; else unassigned until re-scheduled)."""
        with self._tx() as c:
            c.execute("UPDATE operations SET status = 'pending', leg = NULL, drone = CASE WHEN ? THEN drone END "
                      "WHERE job = ? AND idx = ?", (keep_drone, job, idx))
            self._event(c, t_s, "operation-failed", drone, job, index=idx, reason=reason)

    def restart_operation(self, job: str, idx: int, drone: str, t_s: float, reason: str) -> None:
        """An active operation that never left (found on resume): pending again on the same drone."""
        with self._tx() as c:
            c.execute("UPDATE operations SET status = 'pending', leg = NULL WHERE job = ? AND idx = ?", (job, idx))
            self._event(c, t_s, "operation-restarted", drone, job, index=idx, reason=reason)

    def set_leg(self, job: str, idx: int, leg: dict[str, Any], t_s: float, **data: Any) -> None:
        """The flight under way was re-planned: its new leg, and a ``replanned`` event."""
        with self._tx() as c:
            c.execute("UPDATE operations SET leg = ? WHERE job = ? AND idx = ?", (json.dumps(leg), job, idx))
            self._event(c, t_s, "replanned", data.pop("vehicle", None), job, index=idx, **data)

    def assign(self, assignments: list[tuple[str, int, str, float]], t_s: float, reason: str) -> None:
        """Drones and ranks for pending operations (after a re-schedule): (job, index, drone, rank)."""
        with self._tx() as c:
            c.executemany("UPDATE operations SET drone = ?, rank = ? WHERE job = ? AND idx = ? AND status = 'pending'",
                          [(d, r, j, i) for j, i, d, r in assignments])
            self._event(c, t_s, "rescheduled", None, None, reason=reason, operations=len(assignments))

    def add_job(self, job: str, operations: list[tuple[int, str | None, float]], t_s: float,
                meta: dict[str, Any], **data: Any) -> None:
        """An order that arrived during the run: its row, its operations (index, drone, rank), the
        updated run inputs ``meta`` (the instance with the job in it), one transaction."""
        with self._tx() as c:
            c.execute("INSERT INTO jobs (id) VALUES (?)", (job,))
            c.executemany("INSERT INTO operations (job, idx, drone, rank) VALUES (?, ?, ?, ?)",
                          [(job, i, d, r) for i, d, r in operations])
            c.executemany("INSERT OR REPLACE INTO meta VALUES (?, ?)", [(k, json.dumps(v)) for k, v in meta.items()])
            self._event(c, t_s, "order-added", None, job, operations=len(operations), **data)

    def cancel_job(self, job: str, t_s: float, reason: str) -> bool:
        """Withdraw a job that has not left its pickup (still ``pending``, no operation started):
        its operations are ``failed``; False (and nothing written) when it is past that."""
        with self._tx() as c:
            n = c.execute("UPDATE jobs SET status = 'cancelled' WHERE id = ? AND status = 'pending' AND NOT EXISTS "
                          "(SELECT 1 FROM operations WHERE job = ? AND status IN ('active', 'done'))",
                          (job, job)).rowcount
            if n == 1:
                c.execute("UPDATE operations SET status = 'failed' WHERE job = ?", (job,))
                self._event(c, t_s, "order-cancelled", None, job, reason=reason)
        return n == 1

    def vehicle_out(self, vehicle: str, t_s: float, kind: str, handled_by: str, detail: str = "",
                    position: tuple[float, float, float] | None = None) -> None:
        """``vehicle`` is out (``position``: where it last reported itself, ENU m, if known)."""
        with self._tx() as c:
            c.execute("UPDATE vehicles SET status = 'out', reason = ? WHERE id = ?", (kind, vehicle))
            self._event(c, t_s, "failure", vehicle, None, failure=kind, handled_by=handled_by, detail=detail,
                        position=None if position is None else [float(v) for v in position])

    def parcel_lost(self, job: str, t_s: float, position: tuple[float, float, float], reason: str) -> None:
        with self._tx() as c:
            c.execute("UPDATE jobs SET status = 'lost', lost_x = ?, lost_y = ?, lost_z = ? WHERE id = ?",
                      (*position, job))
            c.execute("UPDATE operations SET status = 'failed' WHERE job = ? AND status != 'done'", (job,))
            self._custody(c, job, "point", None, position, t_s)
            self._event(c, t_s, "parcel-lost", None, job, reason=reason, position=list(position))

    def add_track(self, vehicle: str, points: list[tuple[float, float, float, float]]) -> None:
        """Append telemetry samples ``(t_s, lat, lon, alt)``; samples already stored are skipped."""
        if points:
            with self._tx() as c:
                c.executemany("INSERT OR IGNORE INTO track VALUES (?, ?, ?, ?, ?)", [(vehicle, *p) for p in points])

    def tracks(self) -> dict[str, list[tuple[float, float, float, float]]]:
        out: dict[str, list[tuple[float, float, float, float]]] = {}
        for v, t, lat, lon, alt in self._conn.execute("SELECT vehicle, t_s, lat, lon, alt FROM track "
                                                      "ORDER BY vehicle, t_s"):
            out.setdefault(v, []).append((t, lat, lon, alt))
        return out

    def finish(self, t_s: float) -> None:
        """Mark the run ended: a resume says so and stops."""
        with self._tx() as c:
            c.execute("INSERT OR REPLACE INTO meta VALUES ('finished', 'true')")
            self._event(c, t_s, "run-finished")

    def log(self, kind: str, t_s: float | None, vehicle: str | None = None, job: str | None = None,
            **data: Any) -> None:
        """An event that changes no state (progress, re-plans, warnings)."""
        with self._tx() as c:
            self._event(c, t_s, kind, vehicle, job, **data)
