"""How a swarm runs: paced or flat out, in the caller's thread or its own, and calls into the loop.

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
from collections.abc import Callable
from concurrent.futures import Future

__all__ = ["SwarmLoop"]


class SwarmLoop:
    """Mixin of :class:`~sim.swarm.swarm.Swarm`: running, stopping, and calls from other threads."""

    def run_for(self, sim_seconds: float) -> None:
        """Step for ``sim_seconds`` of simulated time in this thread, at the configured speedup."""
        end = self.t + sim_seconds
        while self.t < end - 1e-9 and not self._stop.is_set():
            self._tick_paced()

    def _tick_paced(self) -> None:
        speedup = self.config.speedup
        if math.isinf(speedup):
            self.step()
            return
        deadline = self._wall0 + (self.t + self.dt) / speedup
        self.step()
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                if left < -1.0:  # far behind (CPU starved): do not try to catch up in a burst
                    self._wall0 += -left
                return
            self._read_sockets(left)
            self._run_calls()

    def start(self) -> SwarmLoop:
        """Run the loop in a background thread until :meth:`stop`."""
        if self._thread is not None:
            return self
        self._stop.clear()
        self._wall0 = time.monotonic() - self.t / (self.config.speedup if math.isfinite(self.config.speedup) else 1)
        self._thread = threading.Thread(target=self._run, name="skyrelay-sim", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                self._tick_paced()
        except BaseException as exc:  # a simulator bug: stop loudly rather than hang the callers
            self.error = exc
            traceback.print_exc()
            self._stop.set()
            while self._calls:
                _fn, fut = self._calls.popleft()
                fut.set_exception(RuntimeError(f"the simulator loop died: {exc!r}"))

    def stop(self) -> None:
        """Stop the loop thread (if any) and close every socket."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
            self._thread = None
        self.close()

    def __enter__(self) -> SwarmLoop:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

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

    def _run_calls(self) -> None:
        while self._calls:
            fn, fut = self._calls.popleft()
            try:
                fut.set_result(fn())
            except Exception as exc:  # noqa: BLE001 - handed to the caller
                fut.set_exception(exc)
