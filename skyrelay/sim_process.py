"""``skyrelay sim`` as a child process for the demo and the end-to-end tests, on free loopback ports.

:class:`sim.process.process.SwarmProcess` owns the child; this adds what a dispatch run needs around it: one
vehicle per home (written to a homes file), free UDP ports found on 127.0.0.1, the charging stations,
and control-channel requests that are safe from several threads (one short connection each: the demo's
fault injector runs in a timer thread).
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from sim.process import SwarmProcess, free_udp_base
from sim.swarm import ControlClient

__all__ = ["SimProcess", "free_udp_base"]


class SimProcess:
    """A running simulator: the GCS port its vehicles stream to, and its control port."""

    def __init__(self, swarm: SwarmProcess, workdir: tempfile.TemporaryDirectory) -> None:
        self.swarm = swarm
        self.workdir = workdir
        self.gcs_remote_port = swarm.gcs_remote_port
        self.control_port = swarm.control_port

    @classmethod
    def start(cls, homes: list[tuple[float, float, float]], *, speedup: float, world_path: str | None = None,
              stations: list[tuple[float, float]] = (), station_radius_m: float = 5.0, seed: int = 0,
              extra: list[str] = (), vehicle_radius_m: float = 0.5) -> SimProcess:
        """Start ``skyrelay sim`` with one vehicle per home (lat, lon, alt AMSL) on free ports.

        ``vehicle_radius_m`` is the simulator's own default, 0.5 m: two vehicles that touch both crash, so
        a dispatcher that fails to keep its drones apart is caught by the end-to-end tests. 0 turns
        collisions off (near misses are still logged), for a run flown on purpose without the airspace."""
        n = len(homes)
        work = tempfile.TemporaryDirectory(prefix="skyrelay-sim-")
        homes_file = Path(work.name) / "homes.json"
        homes_file.write_text(json.dumps([list(h) for h in homes]))
        base = free_udp_base(2 * n + 11)
        args = ["--vehicles", str(n), "--homes", str(homes_file), "--speedup", str(speedup), "--quiet",
                "--seed", str(seed), "--gcs-port-base", str(base), "--gcs-remote-port", str(base + n),
                "--api-port-base", str(base + n + 1), "--api-remote-base", str(base + 2 * n + 1),
                "--vehicle-radius", f"{vehicle_radius_m:g}"]
        if world_path:
            args += ["--world", str(world_path)]
        for lat, lon in stations:
            args += ["--station", f"{lat:.8f},{lon:.8f},{station_radius_m:g}"]
        try:
            swarm = SwarmProcess(args + list(extra))
        except Exception:
            work.cleanup()
            raise
        return cls(swarm, work)

    def control(self) -> ControlClient:
        return ControlClient(self.control_port)

    def request(self, op: str, **fields):
        with self.control() as c:
            return c.request(op, **fields)

    def stop(self) -> None:
        self.swarm.stop()
        self.workdir.cleanup()

    def __enter__(self) -> SimProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
