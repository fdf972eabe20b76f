"""MAVProxy (PyPI ``mavproxy``) as a real ground station: ``wp load`` and ``wp list`` of a WPL 110 file,
then ``arm throttle`` and ``long MISSION_START`` (MAVProxy 1.8.75's ``mode MISSION`` is broken for PX4)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from sim_harness import open_swarm

from tests.waiting import wait_until

MAVPROXY = shutil.which("mavproxy.py") or str(Path(sys.executable).with_name("mavproxy.py"))
pytestmark = pytest.mark.skipif(not Path(MAVPROXY).exists(), reason="MAVProxy is not installed")


class Console:
    """MAVProxy with its stdin as a pipe (closing it ends MAVProxy) and its output collected."""

    def __init__(self, port: int, cwd: Path) -> None:
        self.proc = subprocess.Popen([sys.executable, MAVPROXY, f"--master=udpout:127.0.0.1:{port}",
                                      "--source-system=255", "--source-component=230"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     cwd=cwd, text=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)

    def send(self, line: str) -> None:
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def wait_for(self, text: str, timeout_s: float = 20.0) -> bool:
        return wait_until(lambda: any(text in line for line in list(self.lines)), timeout_s)

    def close(self) -> None:
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=15)
        except (subprocess.TimeoutExpired, OSError):
            self.proc.kill()
            self.proc.wait(timeout=5)


def test_mavproxy_wp_load_list_arm_and_start(tmp_path):
    s = open_swarm(1, speedup=10).start()
    lat0, lon0, _ = s.config.home
    rows = [(22, lat0, 10.0), (16, lat0 + 1e-4, 15.0), (16, lat0 + 2e-4, 15.0), (21, lat0 + 2e-4, 0.0)]
    wpl = tmp_path / "mission.txt"
    wpl.write_text("QGC WPL 110\n" + "".join(
        f"{k}\t{int(k == 0)}\t3\t{cmd}\t0\t0\t0\t0\t{lat:.7f}\t{lon0:.7f}\t{alt:.6f}\t1\n"
        for k, (cmd, lat, alt) in enumerate(rows)))
    con = Console(s.ports(0)["gcs"], tmp_path)
    try:
        assert con.wait_for("Detected vehicle", 30)
        con.send(f"wp load {wpl}")
        assert con.wait_for("Sent all 4 waypoints") and con.wait_for("Got MISSION_ACK: TYPE_MISSION: ACCEPTED")
        con.send("wp list")
        assert con.wait_for("Saved 4 waypoints to")
        saved = (tmp_path / "way.txt").read_text().splitlines()[1:]
        got = [(int(r.split()[3]), float(r.split()[8]), float(r.split()[10])) for r in saved]
        assert [(c, round(la, 6), a) for c, la, a in got] == [(c, round(la, 6), a) for c, la, a in rows]
        con.send("arm throttle")
        assert con.wait_for("ARMED")
        con.send("long MISSION_START 0 0")
        assert s.wait_for(lambda: s.vehicle(0).nav.reached >= 1, timeout_s=30)
        assert s.wait_for(lambda: not s.vehicle(0).armed, timeout_s=40)  # NAV_LAND, then auto-disarm
        assert con.wait_for("DISARMED")
    finally:
        con.close()
        s.stop()
    assert s.vehicles[0].nav.state == 5
