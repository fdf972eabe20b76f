"""``skyrelay sim`` as a child process: started with free loopback ports, ended by its own handle.

Used by the demo and the end-to-end tests: the simulator runs in its own process (as real vehicles
would be elsewhere), the dispatcher talks to it over real UDP on 127.0.0.1, and faults and the parcel
custody record go through its JSON control channel.
"""

from __future__ import annotations

import json
import re
import socket
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from sim.control import ControlClient

__all__ = ["SimProcess", "free_udp_base"]


def free_udp_base(count: int, start: int = 20000, stop: int = 60000) -> int:
    """A port number p such that UDP ports p .. p + count - 1 on 127.0.0.1 are free right now."""
    p = start
    while p + count < stop:
        socks = []
        try:
            for i in range(count):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                socks.append(s)
                s.bind(("127.0.0.1", p + i))
            return p
        except OSError:
            p += count + 7
        finally:
            for s in socks:
                s.close()
    raise RuntimeError(f"no {count} consecutive free UDP ports between {start} and {stop}")


@dataclass
class SimProcess:
    """A running simulator: its process, the GCS port the vehicles stream to, its control port."""

    proc: subprocess.Popen
    gcs_remote_port: int
    control_port: int
    workdir: tempfile.TemporaryDirectory
    log: object

    @classmethod
    def start(cls, homes: list[tuple[float, float, float]], *, speedup: float, world_path: str | None = None,
              stations: list[tuple[float, float]] = (), station_radius_m: float = 5.0, seed: int = 0,
              extra: list[str] = ()) -> SimProcess:
        """Start ``skyrelay sim`` with one vehicle per home (lat, lon, alt AMSL) on free ports."""
        n = len(homes)
        work = tempfile.TemporaryDirectory(prefix="skyrelay-sim-")
        homes_file = Path(work.name) / "homes.json"
        homes_file.write_text(json.dumps([list(h) for h in homes]))
        base = free_udp_base(2 * n + 1 + 10)
        cmd = [sys.executable, "-m", "skyrelay.cli", "sim", "--vehicles", str(n), "--homes", str(homes_file),
               "--speedup", str(speedup), "--control-port", "0", "--quiet", "--seed", str(seed),
               "--gcs-port-base", str(base), "--gcs-remote-port", str(base + n),
               "--api-port-base", str(base + n + 1), "--api-remote-base", str(base + 2 * n + 1)]
        if world_path:
            cmd += ["--world", str(world_path)]
        for lat, lon in stations:
            cmd += ["--station", f"{lat:.8f},{lon:.8f},{station_radius_m:g}"]
        log = open(Path(work.name) / "stderr.log", "w")  # noqa: SIM115 - closed in stop()
        proc = subprocess.Popen(cmd + list(extra), stdout=subprocess.PIPE, stderr=log, text=True)
        line = proc.stdout.readline()
        m = re.search(r"control port (\d+)", line)
        if m is None:
            proc.kill()
            proc.wait(timeout=10)
            log.close()
            err = (Path(work.name) / "stderr.log").read_text()
            work.cleanup()
            raise RuntimeError(f"the simulator did not start: {line.strip()} {err.strip()}")
        return cls(proc, base + n, int(m.group(1)), work, log)

    def control(self) -> ControlClient:
        return ControlClient(self.control_port)

    def request(self, op: str, **fields):
        with self.control() as c:
            return c.request(op, **fields)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        if self.proc.stdout is not None:
            self.proc.stdout.close()
        self.log.close()
        self.workdir.cleanup()

    def __enter__(self) -> SimProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
