"""A fleet of hundreds of moving vehicles for the live page, without a simulator of that size.

:class:`SyntheticFleet` answers the reads the live page's server code makes of
:class:`skyrelay.service.operations.Operations` (``now_s``, ``vehicles``, ``events_after`` for the
WebSocket's feed; ``world``, ``orders``, ``intents``, ``remote_id_snapshot`` for the page's HTTP calls) from
a formula: vehicle
``i`` flies a circle of 40 m radius at 12 m/s about its own home on a grid over a 3 km square, with
its fields as ``Operations.vehicles`` gives them. :func:`serving` puts it behind the real app
(:func:`skyrelay.service.api.create_app`: the real routes, the real :class:`~skyrelay.service.live.LiveFeed`,
uvicorn's real WebSocket on 127.0.0.1). Only the source of the vehicle states is made up; what the
page, the server and the socket do with them is the service's own. Used by the 500-vehicle page test
and ``bench/live_page.py``.
"""

from __future__ import annotations

import math
import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import uvicorn

from planner.geo import Origin
from skyrelay.service.api import create_app
from skyrelay.service.remote_id import FlightState, Snapshot
from tests.waiting import wait_until

__all__ = ["SyntheticFleet", "serving"]

SIDE_M = 3000.0
RADIUS_M = 40.0
SPEED_MPS = 12.0
ORIGIN = {"lat": 60.1699, "lon": 24.9384, "alt": 0.0}
M_PER_DEG_LAT = 111_320.0


class SyntheticFleet:
    """``n`` vehicles, the first ``moving`` of them flying their circles, the rest at rest where they
    are; ``clock`` in seconds (the vehicles' clock is the same)."""

    def __init__(self, n: int = 500, moving: int | None = None, clock: Callable[[], float] = time.monotonic) -> None:
        self.n, self.clock = n, clock
        self.t0 = clock()
        columns = math.ceil(math.sqrt(n))
        step = SIDE_M / columns
        self.homes = [((i % columns + 0.5) * step, (i // columns + 0.5) * step) for i in range(n)]
        self.phase0 = [2.0 * math.pi * i / n for i in range(n)]
        self._frozen: dict[int, float] = {}  # vehicle -> the phase it stopped at
        self._lock = threading.Lock()
        self.set_moving(n if moving is None else moving)

    def set_moving(self, moving: int) -> None:
        """From now, only the first ``moving`` vehicles move; the others stop where they are."""
        with self._lock:
            t = self.now_s()
            for i in range(self.n):
                if i >= moving and i not in self._frozen:
                    self._frozen[i] = self._phase(i, t)
                elif i < moving:
                    self._frozen.pop(i, None)

    def now_s(self) -> float:
        return self.clock() - self.t0

    def _phase(self, i: int, t: float) -> float:
        return self._frozen.get(i, self.phase0[i] + SPEED_MPS / RADIUS_M * t)

    def vehicles(self) -> list[dict[str, Any]]:
        """Each vehicle as :meth:`Operations.vehicles` gives it (ENU metres, degrees, heading from north)."""
        with self._lock:
            t = self.now_s()
            return [self._vehicle(i, t) for i in range(self.n)]

    def _vehicle(self, i: int, t: float) -> dict[str, Any]:
        phase = self._phase(i, t)
        hx, hy = self.homes[i]
        x, y = round(hx + RADIUS_M * math.cos(phase), 2), round(hy + RADIUS_M * math.sin(phase), 2)
        heading = round(math.degrees(math.atan2(-math.sin(phase), math.cos(phase))) % 360.0, 1)  # counter-clockwise
        moving = i not in self._frozen
        east = -SPEED_MPS * math.sin(phase) if moving else 0.0
        north = SPEED_MPS * math.cos(phase) if moving else 0.0
        lat = ORIGIN["lat"] + y / M_PER_DEG_LAT
        lon = ORIGIN["lon"] + x / (M_PER_DEG_LAT * math.cos(math.radians(ORIGIN["lat"])))
        parcel = f"o{i}" if i % 5 == 0 else None
        return {"id": f"drone{i + 1}", "station": i, "status": "flying", "lat": lat, "lon": lon, "alt_m": 40.0,
                "x": x, "y": y, "z": 40.0, "heading_deg": heading, "time_s": t,
                "velocity_mps": [round(east, 2), round(north, 2), 0.0], "in_air": True, "emergency": False,
                "mode": "AUTO.MISSION", "armed": True, "battery_pct": 80.0, "parcel": parcel,
                "leg": {"order": parcel, "index": 0, "started_at_s": 0.0, "planned_s": 300.0} if parcel else None}

    def events_after(self, seq: int) -> list[dict[str, Any]]:
        return []

    def world(self) -> dict[str, Any]:
        """A 3 km square with a building beside each fourth home and square cells of 500 m."""
        box = [[0.0, 0.0], [12.0, 0.0], [12.0, 9.0], [0.0, 9.0]]
        buildings = [{"id": f"b{i}", "footprint": [[hx + 50 + bx, hy - 50 + by] for bx, by in box], "height_m": 20.0}
                     for i, (hx, hy) in enumerate(self.homes) if i % 4 == 0]
        cells = [[[cx, cy], [cx + 500, cy], [cx + 500, cy + 500], [cx, cy + 500]]
                 for cx in range(0, int(SIDE_M), 500) for cy in range(0, int(SIDE_M), 500)]
        return {"bounds": [0.0, 0.0, SIDE_M, SIDE_M], "origin": ORIGIN, "buildings": buildings, "no_fly": [],
                "cells": cells, "stations": [list(h) for h in self.homes[::10]],
                "depots": [{"id": 0, "x": 50.0, "y": 50.0}]}

    def orders(self) -> list[dict[str, Any]]:
        return []

    def intents(self) -> dict[str, Any]:
        return {"type": "FeatureCollection", "features": []}

    def remote_id_snapshot(self) -> Snapshot:
        """What Remote ID shows: the vehicles flying a leg (each fifth), as ``Operations`` builds it."""
        flights = tuple(FlightState(v["id"], v["leg"]["order"], 0, v["time_s"], (v["x"], v["y"], v["z"]),
                                    tuple(v["velocity_mps"]), True) for v in self.vehicles() if v["leg"])
        return Snapshot(self.now_s(), 1.8e9, Origin(ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt"]), "synthetic",
                        flights, True, (0.0, 0.0, SIDE_M, SIDE_M))


@contextmanager
def serving(source: SyntheticFleet, token: str, ws_period_s: float = 0.5) -> Iterator[str]:
    """The real app over ``source`` on a free 127.0.0.1 port; yields its base URL."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(("127.0.0.1", 0))
    config = uvicorn.Config(create_app(source, token, ws_period_s), log_level="warning", access_log=False,
                            lifespan="on", ws="websockets-sansio")
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, name="http", daemon=True)
    thread.start()
    wait_until(lambda: server.started or not thread.is_alive(), 20.0, interval_s=0.02)
    if not server.started:
        raise TimeoutError("the HTTP server did not start")
    try:
        yield f"http://127.0.0.1:{sock.getsockname()[1]}"
    finally:
        server.should_exit = True
        thread.join(10)
