"""The swarm as a subprocess (``skyrelay sim``), driven through its control channel.

For callers that want the simulator out of their process (the dispatcher's demo, tests of a client
that must not share the interpreter): :class:`SwarmProcess` starts ``python -P -m skyrelay.cli sim``
(this project's root first on its path, the current folder not on it) with the given options and
``--control-port 0``, reads the first line for the ports, and offers the control channel's ops (see
the package docstring) as :meth:`SwarmProcess.request`. Event lines are collected in
:attr:`SwarmProcess.lines`. :meth:`SwarmProcess.stop` sends SIGINT, waits, and kills if needed.

A sharded swarm (more than ``--per-network`` vehicles, :mod:`sim.process.shards`) prints one ports line per
network: :attr:`SwarmProcess.networks` holds them in network order (:class:`NetworkPorts`), the
attributes ``gcs_port_base`` etc. are network 0's, and ``request(op, network=n)`` talks to network
``n``'s control channel (``vehicle`` then is the index within that network).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from sim.errors import SimError
from sim.swarm.control import ControlClient

__all__ = ["SwarmProcess", "NetworkPorts"]

_ROOT = Path(__file__).resolve().parents[2]

_FIRST = re.compile(r"skyrelay sim: (?:network \d+: )?(\d+) vehicles, GCS ports (\d+)\.\.(\d+) -> (\d+), "
                    r"API ports (\d+)\.\.(\d+) -> (\d+)\.\.(\d+), control port (\d+)")
_SHARDED = re.compile(r"^skyrelay sim: (\d+) vehicles in (\d+) networks over (\d+) processes")


@dataclass(frozen=True)
class NetworkPorts:
    """One network's ports, from its line: vehicle ``i`` binds ``gcs_port_base + i`` and
    ``api_port_base + i``, streams to ``gcs_remote_port`` and ``api_remote_base + min(i, 9)``."""

    vehicles: int
    gcs_port_base: int
    gcs_remote_port: int
    api_port_base: int
    api_remote_base: int
    control_port: int

    @classmethod
    def parse(cls, line: str) -> NetworkPorts | None:
        m = _FIRST.search(line)
        if m is None:
            return None
        g = [int(x) for x in m.groups()]
        return cls(g[0], g[1], g[3], g[4], g[6], g[8])


class SwarmProcess:
    """``skyrelay sim`` in a child process. ``args`` are its command-line options, for instance
    ``["--vehicles", "3", "--speedup", "10", "--gcs-port-base", "28570"]``."""

    def __init__(self, args: list[str], startup_timeout_s: float = 30.0, python: str = sys.executable) -> None:
        # -P: the caller's folder is not put first on the child's path (a ``sim/`` folder there shadowed
        # this package); this project's root goes first instead, so the child runs the parent's code
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_ROOT), env.get("PYTHONPATH", "")) if p)
        self.proc = subprocess.Popen([python, "-P", "-m", "skyrelay.cli", "sim", *args, "--control-port", "0"],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        self.lines: list[str] = []
        self._first = threading.Event()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        if not self._first.wait(startup_timeout_s) or not self.lines:
            err = self._stderr()
            self.stop()
            raise SimError(f"skyrelay sim did not start: {err or 'no output'}")
        sharded = _SHARDED.search(self.lines[0])
        count = int(sharded.group(2)) if sharded else 1
        first = 1 if sharded else 0
        end = time.monotonic() + startup_timeout_s
        while len(self.lines) < first + count and self.proc.poll() is None and time.monotonic() < end:
            time.sleep(0.02)
        nets = [NetworkPorts.parse(line) for line in self.lines[first:first + count]]
        if len(nets) < count or None in nets:
            err = self._stderr()
            self.stop()
            raise SimError(f"skyrelay sim: unexpected first lines {self.lines[:first + count]!r} {err}".rstrip())
        self.networks: list[NetworkPorts] = nets
        self.vehicles = int(sharded.group(1)) if sharded else nets[0].vehicles
        net0 = nets[0]
        self.gcs_port_base, self.gcs_remote_port = net0.gcs_port_base, net0.gcs_remote_port
        self.api_port_base, self.api_remote_base = net0.api_port_base, net0.api_remote_base
        self.control_port = net0.control_port
        self.controls = [ControlClient(n.control_port) for n in nets]
        self.control = self.controls[0]

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))
            self._first.set()
        self._first.set()

    def _stderr(self) -> str:
        if self.proc.poll() is None:
            return ""
        return (self.proc.stderr.read() or "").strip()

    def request(self, op: str, network: int = 0, **fields):
        """One control-channel request (``status``, ``state``, ``faults``, ``custody``, ...) to network
        ``network``'s swarm (0, the only one, unless sharded)."""
        return self.controls[network].request(op, **fields)

    def wait_line(self, text: str, timeout_s: float = 30.0) -> str | None:
        """The first output line containing ``text`` within ``timeout_s`` wall seconds, else None."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            for line in list(self.lines):
                if text in line:
                    return line
            if self.proc.poll() is not None:
                return None
            time.sleep(0.05)
        return None

    def stop(self, timeout_s: float = 10.0) -> int:
        """End the child (SIGINT, then kill after ``timeout_s``); returns its exit code."""
        for control in getattr(self, "controls", []):
            control.close()
        self.controls, self.control = [], None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        self._reader.join(timeout=5)
        for stream in (self.proc.stdout, self.proc.stderr):
            if stream is not None:
                stream.close()
        return self.proc.returncode

    def __enter__(self) -> SwarmProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
