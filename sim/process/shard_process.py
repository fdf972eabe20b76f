"""The child processes of a sharded ``skyrelay sim`` (see :mod:`sim.process.shards`), as plain child processes.

:class:`ShardChildren` starts one ``python -P -m skyrelay.cli sim ... --shard K`` per group of networks
(this project's root first on the child's path, as :class:`~sim.process.process.SwarmProcess` does), reads
their output lines into one queue of ``(child, line)`` (``line`` None when a child's output ends), lets
their standard error through to ours (a child's error line is the user's), and on :meth:`stop` sends
each live child SIGINT, waits, and kills what has not ended. A child whose parent has gone (killed
without a chance to stop it) ends by itself: ``skyrelay sim --shard`` watches its parent's pid.
"""

from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import threading
from pathlib import Path

__all__ = ["ShardChildren"]

_ROOT = Path(__file__).resolve().parents[2]


class ShardChildren:
    """One ``skyrelay sim`` child per entry of ``child_args`` (each the child's options after ``sim``)."""

    def __init__(self, child_args: list[list[str]], python: str = sys.executable) -> None:
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (str(_ROOT), env.get("PYTHONPATH", "")) if p)
        self.lines: queue.Queue[tuple[int, str | None]] = queue.Queue()
        self.procs: list[subprocess.Popen] = []
        self._readers: list[threading.Thread] = []
        try:
            for args in child_args:
                self.procs.append(subprocess.Popen([python, "-P", "-m", "skyrelay.cli", "sim", *args],
                                                   stdout=subprocess.PIPE, text=True, env=env))
        except BaseException:
            self.stop()
            raise
        for k, proc in enumerate(self.procs):
            t = threading.Thread(target=self._read, args=(k, proc), daemon=True)
            t.start()
            self._readers.append(t)

    def _read(self, k: int, proc: subprocess.Popen) -> None:
        for line in proc.stdout:
            self.lines.put((k, line.rstrip("\n")))
        self.lines.put((k, None))

    def returncodes(self) -> list[int | None]:
        return [p.poll() for p in self.procs]

    def stop(self, timeout_s: float = 10.0) -> list[int | None]:
        """SIGINT every live child, wait up to ``timeout_s`` for all, kill the rest; their exit codes."""
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in self.procs:
            try:
                p.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
        for t in self._readers:
            t.join(timeout=5)
        for p in self.procs:
            if p.stdout is not None:
                p.stdout.close()
        return [p.returncode for p in self.procs]
