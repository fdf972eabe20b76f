"""No-fly zones with a time window: in force from ``start_s`` to ``end_s`` (seconds on the vehicles' clock).

``POST /no-fly`` with a window writes a ``no-fly-window`` event (the zone and its window) before it
answers, so a service killed and resumed keeps the window. A zone whose window has begun is given to
the dispatcher at once (:meth:`fleet.dispatch.Dispatcher.add_no_fly`: the flights under way whose track
crosses it are re-planned, later legs plan around it); one that starts later is given to it when its
start comes; at ``end_s`` it is lifted (:meth:`~fleet.dispatch.Dispatcher.lift_no_fly`: later legs are
planned without it; flights already planned around it keep their legs). A thread of this module checks
the clock twice a second. Without a window a zone applies from now on, for good, as before. The world's
own windowed zones (``skyrelay world import-zones``) are applied by the dispatcher itself
(:mod:`fleet.dispatch.zone_windows`); a zone posted with one of their ids is refused like any duplicate.
"""

from __future__ import annotations

import math
import sys
import threading
from collections.abc import Callable
from typing import Any

from fleet.dispatch import Dispatcher, DispatchStore
from planner import Prism

__all__ = ["NoFlyWindows"]


class NoFlyWindows:
    """See the module docstring. ``clock()``: seconds on the vehicles' clock."""

    def __init__(self, dispatcher: Dispatcher, clock: Callable[[], float], period_s: float = 0.5) -> None:
        self.d, self.clock, self.period_s = dispatcher, clock, period_s
        self.store = DispatchStore.open(dispatcher.db_path)
        self._lock = threading.Lock()
        self.windows: dict[str, dict[str, Any]] = {}  # zone id -> {zone, start_s, end_s, state}
        lifted = {e.data["zone"] for e in self.store.events("no-fly-lifted")}
        active = {z.id for z in dispatcher.read_model.world.no_fly}
        for e in self.store.events("no-fly-window"):
            w = e.data
            zone = Prism.polygon(w["footprint"], w["floor_m"], w["ceiling_m"], id=w["zone"])
            state = "ended" if w["zone"] in lifted else "active" if w["zone"] in active else "waiting"
            self.windows[w["zone"]] = {"zone": zone, "start_s": w["start_s"], "end_s": w["end_s"], "state": state}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="no-fly windows", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(5.0)
        self.store.close()

    def add(self, zone: Prism, start_s: float | None, end_s: float | None, timeout_s: float = 20.0) -> dict[str, Any]:
        """Record ``zone``'s window and apply it if it has begun; {"replanning", "active", "start_s", "end_s"}."""
        now = self.clock()
        start = now if start_s is None else float(start_s)
        end = math.inf if end_s is None else float(end_s)
        if end <= now:
            raise ValueError(f"end_s: the window ended already (the vehicles' clock reads {now:.1f} s)")
        rm = self.d.read_model
        if zone.id in self.windows or any(z.id == zone.id for z in (*rm.world.no_fly, *rm.timed_zones)):
            raise ValueError(f"id: a no-fly zone {zone.id!r} exists already")
        with self._lock:
            self.store.log("no-fly-window", now, None, None, zone=zone.id, footprint=zone.footprint.tolist(),
                           floor_m=zone.zmin, ceiling_m=zone.zmax, start_s=start,
                           end_s=None if math.isinf(end) else end)
            w = self.windows[zone.id] = {"zone": zone, "start_s": start, "end_s": None if math.isinf(end) else end,
                                         "state": "waiting"}
        replanning = self._begin(w, timeout_s) if start <= now else []
        return {"replanning": replanning, "active": w["state"] == "active", "start_s": w["start_s"],
                "end_s": w["end_s"]}

    def _begin(self, w: dict[str, Any], timeout_s: float = 20.0) -> list[str]:
        w["state"] = "active"
        return self.d.add_no_fly(w["zone"], timeout_s=timeout_s)

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            now = self.clock()
            for w in list(self.windows.values()):
                try:
                    if w["state"] == "waiting" and w["start_s"] <= now:
                        self._begin(w)
                    if w["state"] == "active" and w["end_s"] is not None and w["end_s"] <= now:
                        self.d.lift_no_fly(w["zone"], timeout_s=20.0)
                        w["state"] = "ended"
                except TimeoutError:
                    pass  # the dispatcher is busy: the next turn tries again
                except Exception as exc:  # noqa: BLE001 - one zone refused must not end the windows of the rest
                    w["state"] = "failed"
                    print(f"skyrelay serve: no-fly zone {w['zone'].id!r}: not applied ({exc})", file=sys.stderr)
