"""One vehicle's failure is that vehicle's: the swarm's guard around every piece of per-vehicle work.

:class:`FaultIsolation` is an object the swarm holds; it is given the state it touches (the
vehicles, the kinematics arrays, the homes) and the swarm's ``unwatch`` and event sink. Every callback
the loop runs for one vehicle (a message, a timer, an arrival, a failsafe, a stream builder) goes
through :meth:`FaultIsolation.guard`: an exception is logged (the traceback on stderr, "simulator
error in ..." in the event log, as a STATUSTEXT when the links still work) and, for the vehicle's own
per-tick work, that vehicle is stopped for good (it would fail again every tick) while the others fly
on. A target or speed that is not finite is caught before the physics step, so a NaN never reaches
the shared arrays.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Callable, Sequence

import numpy as np

from sim.vehicle.physics import KinematicArray
from sim.vehicle.vehicle import Vehicle

__all__ = ["FaultIsolation"]


class FaultIsolation:
    """Guards, error reports, faulting one vehicle (row ``i`` of ``kin``; ``homes``: (n, 3) ENU metres)."""

    def __init__(self, vehicles: Sequence[Vehicle], kin: KinematicArray, homes: np.ndarray,
                 unwatch: Callable[[int], None], record_event: Callable[[int, str, int], None]) -> None:
        self._vehicles = vehicles
        self._kin = kin
        self._homes = homes
        self._unwatch = unwatch
        self._record_event = record_event

    def guard(self, i: int, where: str, fn: Callable, *args) -> None:
        """Run one vehicle's callback; if it raises, fault that vehicle (the loop goes on)."""
        try:
            fn(*args)
        except Exception as exc:  # noqa: BLE001 - a simulator bug in one vehicle must not stop the others
            self.fault(i, where, exc)

    def report(self, i: int, where: str, exc: BaseException) -> None:
        """Log a vehicle's exception: the traceback on stderr, one line in the event log (STATUSTEXT)."""
        v = self._vehicles[i]
        print(f"skyrelay sim: vehicle {v.sysid}: error in {where}:", file=sys.stderr)
        traceback.print_exception(exc, file=sys.stderr)
        try:
            v.event(f"simulator error in {where}: {type(exc).__name__}", "error")
        except Exception:  # noqa: BLE001 - its links may be what failed: the event log still gets it
            self._record_event(v.sysid, f"simulator error in {where}: {type(exc).__name__}", 3)

    def fault(self, i: int, where: str, exc: BaseException) -> None:
        """A failure in a vehicle's own per-tick work: log it and stop that vehicle for good (it would
        fail again every tick); the others fly on."""
        self.report(i, where, exc)
        kin = self._kin
        kin.frozen[i] = True
        kin.active[i] = False
        kin.falling[i] = False
        kin.vel[i] = 0.0
        bad = ~np.isfinite(kin.pos[i])
        kin.pos[i, bad] = self._homes[i, bad]
        kin.target[i] = kin.pos[i]
        self._unwatch(i)
        v = self._vehicles[i]
        v.armed = False
        v.crashed = True

    def sane_targets(self) -> None:
        """A target that is not finite (a bug, or an input that slipped through) faults its vehicle
        before the NaN reaches the shared arrays and every vehicle's telemetry."""
        kin = self._kin
        if np.isfinite(kin.target).all() and np.isfinite(kin.cruise).all():
            return
        for i in np.nonzero(~(np.isfinite(kin.target).all(axis=1) & np.isfinite(kin.cruise)))[0]:
            kin.target[i] = kin.pos[i]
            kin.cruise[i] = 5.0
            self.fault(int(i), "position controller", ValueError("a target or speed is not finite"))
