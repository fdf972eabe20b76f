"""One vehicle's failure is that vehicle's: the swarm's guard around every piece of per-vehicle work.

A mixin of :class:`~sim.swarm.swarm.Swarm`. Every callback the loop runs for one vehicle (a message, a
timer, an arrival, a failsafe, a stream builder) goes through :meth:`FaultIsolation._guard`: an
exception is logged (the traceback on stderr, "simulator error in ..." in the event log, as a
STATUSTEXT when the links still work) and, for the vehicle's own per-tick work, that vehicle is
stopped for good (it would fail again every tick) while the others fly on. A target or speed that is
not finite is caught before the physics step, so a NaN never reaches the shared arrays.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Callable

import numpy as np

__all__ = ["FaultIsolation"]


class FaultIsolation:
    """Mixin of :class:`~sim.swarm.swarm.Swarm`: guards, error reports, faulting one vehicle."""

    def _guard(self, i: int, where: str, fn: Callable, *args) -> None:
        """Run one vehicle's callback; if it raises, fault that vehicle (the loop goes on)."""
        try:
            fn(*args)
        except Exception as exc:  # noqa: BLE001 - a simulator bug in one vehicle must not stop the others
            self._fault(i, where, exc)

    def _report(self, i: int, where: str, exc: BaseException) -> None:
        """Log a vehicle's exception: the traceback on stderr, one line in the event log (STATUSTEXT)."""
        v = self.vehicles[i]
        print(f"skyrelay sim: vehicle {v.sysid}: error in {where}:", file=sys.stderr)
        traceback.print_exception(exc, file=sys.stderr)
        try:
            v.event(f"simulator error in {where}: {type(exc).__name__}", "error")
        except Exception:  # noqa: BLE001 - its links may be what failed: the event log still gets it
            self.record_event(v.sysid, f"simulator error in {where}: {type(exc).__name__}", 3)

    def _fault(self, i: int, where: str, exc: BaseException) -> None:
        """A failure in a vehicle's own per-tick work: log it and stop that vehicle for good (it would
        fail again every tick); the others fly on."""
        self._report(i, where, exc)
        kin = self.kin
        kin.frozen[i], kin.active[i], kin.falling[i] = True, False, False
        kin.vel[i] = 0.0
        bad = ~np.isfinite(kin.pos[i])
        kin.pos[i, bad] = self.home_enu[i, bad]
        kin.target[i] = kin.pos[i]
        self.unwatch(i)
        v = self.vehicles[i]
        v.armed, v.crashed = False, True

    def _sane_targets(self) -> None:
        """A target that is not finite (a bug, or an input that slipped through) faults its vehicle
        before the NaN reaches the shared arrays and every vehicle's telemetry."""
        kin = self.kin
        if np.isfinite(kin.target).all() and np.isfinite(kin.cruise).all():
            return
        for i in np.nonzero(~(np.isfinite(kin.target).all(axis=1) & np.isfinite(kin.cruise)))[0]:
            kin.target[i] = kin.pos[i]
            kin.cruise[i] = 5.0
            self._fault(int(i), "position controller", ValueError("a target or speed is not finite"))
