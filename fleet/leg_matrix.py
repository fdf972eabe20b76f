"""The leg matrix: plan every leg an instance needs up front, in parallel, into the instance's cache.

:class:`~fleet.legs.PathLegs` plans a leg the first time the operation builder asks for it, one at a
time. On a metro-size instance that is thousands of legs of seconds each, so :func:`plan_leg_matrix`
lists them all (:func:`needed_legs`) and plans them as tasks on an **executor**: anything with
``submit(fn, *args)`` returning a future (``concurrent.futures`` executors, or the Ray executor of
:mod:`skyrelay.study`; this package never imports Ray). An executor may also offer ``share(obj)``,
which returns a handle its tasks receive as ``obj`` (Ray: the object store); the leg source (with its
world) is shared once, not sent with every task. For planned legs the world's planning context (the
roadmap, built once per world, and the collision checker) is built here first and shared with the
source (:mod:`fleet.leg_matrix_context`), so a worker deserialises it once and builds nothing.

Which legs an instance needs (the legs :func:`fleet.jobs.build_operations` asks for, so that building
the table afterwards plans nothing):

* every ordered pair of stations that share a cell (hand-offs and the drones' trips from their homes;
  independent of the jobs, and the bulk of the matrix), a station with itself included (a free leg,
  listed so that the cache answers every question the builder asks);
* depot <-> each station of the depot's cell;
* each job's destination <-> each station of the destination's cell, and depot -> destination when
  the destination lies in the depot's cell.

Results go into the instance's own leg source (:meth:`~fleet.legs.CachedLegSource.remember`), so a
second call plans nothing. A leg the planner cannot fly (:class:`~fleet.errors.LegError`) is cached as
a failure, as :class:`~fleet.legs.CachedLegSource` does, and reported; any other error of a leg (or a
task that dies) is reported but not cached, so a re-run tries that leg again. Nothing is fatal.
Tasks are chunks of legs in a fixed order, and a leg's answer depends only on the world and its two
points (the roadmap's planes for the legs' heights are added before any leg is planned), so the matrix
is the same serially and on any number of workers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future, as_completed
from dataclasses import dataclass, field
from typing import Any

from fleet.errors import InstanceError, LegError
from fleet.instance import Instance
from fleet.leg_matrix_context import SharedLegs, prepare
from fleet.legs import CachedLegSource, LegEstimate

__all__ = ["LegFailure", "LegMatrixReport", "MatrixLegs", "needed_legs", "plan_legs", "plan_leg_matrix", "plan_chunk"]

Point3 = tuple[float, float, float]
Pair = tuple[Point3, Point3]
Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class LegFailure:
    """A leg that was not planned: its end points (ENU m), the reason, and whether it is cached."""

    a: Point3
    b: Point3
    message: str
    cached: bool


@dataclass
class LegMatrixReport:
    """Figures of one :func:`plan_legs` call: legs asked for, already cached, planned now, failed;
    ``prepare_s`` of ``time_s`` went to building the planning context here and ``share_s`` to sharing
    it with the executor (seconds)."""

    needed: int
    cached: int
    planned: int
    tasks: int
    time_s: float
    failures: list[LegFailure] = field(default_factory=list)
    prepare_s: float = 0.0
    share_s: float = 0.0

    def summary(self) -> str:
        return (f"{self.needed} legs: {self.cached} cached, {self.planned} planned in {self.tasks} tasks, "
                f"{len(self.failures)} failed, {self.time_s:.1f} s"
                + (f" (context {self.prepare_s:.1f} s, sharing it {self.share_s:.1f} s)"
                   if self.prepare_s + self.share_s >= 0.05 else ""))


def _p3(p: Sequence[float]) -> Point3:
    return (float(p[0]), float(p[1]), float(p[2]) if len(p) > 2 else 0.0)


def needed_legs(instance: Instance) -> list[Pair]:
    """Every leg ``instance`` needs (module docstring), each ordered pair once, in a fixed order."""
    m = instance.model
    pos = [_p3(s.position) for s in m.stations]
    pairs: list[Pair] = []
    for s in m.stations:
        pairs += [(pos[s.id], pos[t]) for t in m.stations_of_cells(s.cells)]
    depots = {d.id: d for d in m.depots}
    for d in m.depots:
        dp = (d.x, d.y, d.z)
        for s in m.cells[d.cell].stations:
            pairs += [(dp, pos[s]), (pos[s], dp)]
    for j in instance.jobs:
        cell = m.cell_at(j.destination)
        if cell is None:
            continue  # build_operations names this job; there is no leg to plan for it
        dest = _p3(j.destination)
        for s in m.cells[cell].stations:
            pairs += [(pos[s], dest), (dest, pos[s])]
        d = depots.get(j.depot)
        if d is not None and d.cell == cell:
            pairs.append(((d.x, d.y, d.z), dest))
    return list(dict.fromkeys(pairs))


def plan_chunk(source: CachedLegSource | SharedLegs, pairs: Sequence[Pair],
               ) -> list[tuple[float, float] | tuple[str, str]]:
    """Plan ``pairs`` with ``source`` (a leg source, or one shared with its planning context): per leg
    ``(time_s, energy_s)``, or ``("leg", message)`` for a :class:`LegError`, or ``("error", message)``
    for any other error. Untimed legs bypass the source's cache (``compute``); timed ones go through
    ``leg`` (the timing is computed there).

    This is the task body; it runs in a worker, so it returns plain tuples.
    """
    if isinstance(source, SharedLegs):
        source = source.source
    timed = getattr(source, "kinematics", None) is not None
    out: list[tuple[float, float] | tuple[str, str]] = []
    for a, b in pairs:
        try:
            leg = source.leg(a, b) if timed else source.compute(a, b)
            out.append((float(leg.time_s), float(leg.energy_s)))
        except LegError as exc:
            out.append(("leg", str(exc)))
        except Exception as exc:  # noqa: BLE001 - one leg's bug must not lose the others' answers
            out.append(("error", f"{type(exc).__name__}: {exc}"))
    return out


def plan_legs(source: CachedLegSource, pairs: Iterable[Pair], executor: Any = None,
              chunk_size: int | None = None, progress: Progress | None = None) -> LegMatrixReport:
    """Plan the ``pairs`` not yet in ``source``'s cache on ``executor`` (None: here, one by one) and
    cache the answers in ``source``. ``progress(done, total)`` is called as chunks finish (legs).

    ``chunk_size`` defaults to an even split into about 64 tasks (at most 32 legs each): enough tasks
    to balance the workers and drive a progress bar, few enough that a task's overhead (milliseconds
    on Ray) is small against its legs (tens of milliseconds each on the roadmap).

    Planned legs: the planning context is built here first (``prepare_s``; a no-op when this process
    has it already) and, with an executor, shared with the source once (``share_s``; Ray: pickled into
    the object store). An executor without ``share`` gets the source and context with every task,
    which only suits thread pools.
    """
    if not isinstance(source, CachedLegSource):
        raise InstanceError(f"the leg matrix needs a caching leg source, got {type(source).__name__}")
    t0 = time.perf_counter()
    pairs = [(_p3(a), _p3(b)) for a, b in pairs]
    todo = list(dict.fromkeys(p for p in pairs if not source.known(*p)))
    report = LegMatrixReport(len(pairs), len(pairs) - len(todo), 0, 0, 0.0)
    size = chunk_size or max(1, min(32, math.ceil(len(todo) / 64)))
    chunks = [todo[i:i + size] for i in range(0, len(todo), size)]
    report.tasks = len(chunks)
    done = 0
    if progress:
        progress(0, len(todo))
    ctx = None
    if todo:
        t1 = time.perf_counter()
        ctx = prepare(source, todo)
        report.prepare_s = time.perf_counter() - t1

    def take(chunk: Sequence[Pair], answers: Sequence[Any] | None, error: str | None) -> None:
        nonlocal done
        for k, (a, b) in enumerate(chunk):
            ans = answers[k] if answers is not None else ("error", error or "task failed")
            if isinstance(ans[0], str):
                kind, msg = ans
                if kind == "leg":
                    source.remember(a, b, LegError(msg))
                report.failures.append(LegFailure(a, b, msg, kind == "leg"))
            else:
                source.remember(a, b, LegEstimate(*ans))
                report.planned += 1
        done += len(chunk)
        if progress:
            progress(done, len(todo))

    if executor is None:
        for chunk in chunks:
            take(chunk, plan_chunk(source, chunk), None)
    else:
        t1 = time.perf_counter()
        payload = SharedLegs(source, ctx) if ctx is not None else source
        shared = executor.share(payload) if hasattr(executor, "share") else payload
        report.share_s = time.perf_counter() - t1
        futures = {executor.submit(plan_chunk, shared, chunk): i for i, chunk in enumerate(chunks)}
        pending = list(futures)
        ordered = as_completed(pending) if all(isinstance(f, Future) for f in pending) else pending
        for f in ordered:
            chunk = chunks[futures[f]]
            try:
                answers, error = f.result(), None
            except Exception as exc:  # noqa: BLE001 - a dead task fails its legs, not the matrix
                answers, error = None, f"task failed: {type(exc).__name__}: {exc}"
            take(chunk, answers, error)
    report.time_s = time.perf_counter() - t0
    return report


def plan_leg_matrix(instance: Instance, executor: Any = None, chunk_size: int | None = None,
                    progress: Progress | None = None) -> LegMatrixReport:
    """Plan every leg ``instance`` needs into its leg source (module docstring); see :func:`plan_legs`."""
    return plan_legs(instance.legs, needed_legs(instance), executor, chunk_size, progress)


class MatrixLegs(CachedLegSource):
    """A world-free copy of some planned legs: answers exactly the pairs it was given, so an instance
    that carries it is small to send to a worker and plans nothing there.

    Built from a source that has those legs cached (a failure is copied as a failure; a pair the source
    has not computed is left out). Any other leg raises :class:`LegError`. ``describe()`` is the
    source's, so a saved instance still names where its legs came from.
    """

    def __init__(self, source: CachedLegSource, pairs: Iterable[Pair]) -> None:
        super().__init__()
        self._describe = source.describe()
        for a, b in pairs:
            if source.known(a, b):
                try:
                    self.remember(a, b, source.leg(a, b))
                except LegError as exc:
                    self.remember(a, b, exc)

    def compute(self, a, b) -> LegEstimate:
        raise LegError(f"leg ({a[0]:.1f}, {a[1]:.1f}) -> ({b[0]:.1f}, {b[1]:.1f}) is not in the leg matrix")

    def describe(self) -> dict[str, Any]:
        return dict(self._describe)
