"""How a swarm runs: paced or flat out, in the caller's thread or its own, and calls into the loop.

:class:`SwarmLoop` is an object the swarm holds, owning the loop thread, its stop flag, the queue of
calls from other threads, the wall-clock pacing origin and the error that killed the loop, if any. It
sees the swarm through :class:`Stepped`: simulated time, the step, and serving sockets while it waits.

:meth:`SwarmLoop.run_for` steps in the caller's thread; :meth:`SwarmLoop.start` runs the loop in a
daemon thread until :meth:`SwarmLoop.stop`. At a finite ``speedup`` each tick has a wall deadline
and the loop serves sockets (and queued calls) while it waits; at ``speedup = inf`` it never waits.
When far behind (more than a wall second, the CPU is starved) the pacing restarts from now rather
than catching up in a burst. A loop that dies on an exception records it in ``error``, prints the
traceback and fails every pending and later :meth:`SwarmLoop.call`.
"""

from __future__ import annotations

import math
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future
from typing import Protocol

__all__ = ["SwarmLoop", "Stepped"]


class Stepped(Protocol):
    """What the loop runs (:class:`~sim.swarm.swarm.Swarm`)."""

    t: float
    """Simulated seconds since start."""
    dt: float
    """Simulated seconds per tick."""

    def step(self) -> None:
        """One tick (it runs the queued calls first: :meth:`SwarmLoop.run_calls`)."""

    def serve(self, timeout_s: float) -> None:
        """Read the sockets that have data, waiting at most ``timeout_s`` wall seconds."""


class SwarmLoop:
    """Runs ``swarm`` at ``speedup`` times real time (``math.inf``: as fast as the CPU goes)."""

    def __init__(self, swarm: Stepped, speedup: float) -> None:
        self._swarm = swarm
        self._speedup = speedup
        self._calls: deque[tuple[Callable, Future]] = deque()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.error: BaseException | None = None
        """The exception that killed the loop thread, or None."""
        self._wall0 = time.monotonic()  # wall seconds at simulated time 0 (the pacing's origin)

    @property
    def running(self) -> bool:
        """The loop runs in its own thread (:meth:`start`, not yet stopped or dead)."""
        return self._thread is not None and self._thread.is_alive()

    def run_for(self, sim_seconds: float) -> None:
        """Step for ``sim_seconds`` of simulated time in this thread, at the configured speedup."""
        end = self._swarm.t + sim_seconds
        while self._swarm.t < end - 1e-9 and not self._stop.is_set():
            self._tick_paced()

    def _tick_paced(self) -> None:
        swarm = self._swarm
        if math.isinf(self._speedup):
            swarm.step()
            return
        deadline = self._wall0 + (swarm.t + swarm.dt) / self._speedup
        swarm.step()
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                if left < -1.0:  # far behind (CPU starved): do not try to catch up in a burst
                    self._wall0 += -left
                return
            swarm.serve(left)
            self.run_calls()

    def start(self) -> None:
        """Run the loop in a background thread until :meth:`stop`."""
        if self._thread is not None:
            return
        self._stop.clear()
        self._wall0 = time.monotonic() - self._swarm.t / (self._speedup if math.isfinite(self._speedup) else 1)
        self._thread = threading.Thread(target=self._run, name="skyrelay-sim", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                self._tick_paced()
        except BaseException as exc:  # a simulator bug: stop loudly rather than hang the callers
            self.error = exc
            traceback.print_exc()
            self._stop.set()
            self.fail_calls(f"the simulator loop died: {exc!r}")

    def stop(self) -> None:
        """Stop the loop thread (if any); the caller closes the sockets."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
            self._thread = None

    # ---- calls from other threads ------------------------------------------------------------------
    def call(self, fn: Callable, timeout_s: float = 10.0):
        """Run ``fn()`` inside the loop (between ticks) and return its result."""
        if self._thread is None or threading.current_thread() is self._thread:
            return fn()
        if self.error is not None or self._stop.is_set():
            raise RuntimeError(f"the simulator loop is not running: {self.error!r}")
        fut: Future = Future()
        self._calls.append((fn, fut))
        return fut.result(timeout=timeout_s)

    def run_calls(self) -> None:
        """Run the calls queued from other threads (the loop's own thread, between ticks)."""
        while self._calls:
            fn, fut = self._calls.popleft()
            try:
                fut.set_result(fn())
            except Exception as exc:  # noqa: BLE001 - handed to the caller
                fut.set_exception(exc)

    def fail_calls(self, why: str) -> None:
        """Fail every queued call with ``RuntimeError(why)`` (the loop died, or the swarm was closed)."""
        while self._calls:
            _fn, fut = self._calls.popleft()
            fut.set_exception(RuntimeError(why))
