"""``skyrelay serve`` as its own process, killed with SIGKILL right after its 201s and restarted with
``--resume``: every accepted order is delivered exactly once by the simulator's own custody record; and
the token file is written with mode 0600 and read back on the restart."""

from __future__ import annotations

import json
import math
import os
import queue
import re
import signal
import stat
import subprocess
import sys
import threading
from dataclasses import replace

import httpx
import pytest
from service_fixtures import NEAR, small_city

from skyrelay.sim_process import SimProcess
from tests.waiting import wait_until

pytestmark = pytest.mark.timeout(300)


def _start_serve(args: list[str]) -> tuple[subprocess.Popen, str, list[str]]:
    """The process, its URL, and the list its output lines go on being appended to (for a failure's message)."""
    proc = subprocess.Popen([sys.executable, "-m", "skyrelay.cli", "serve", "--port", "0", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    lines: queue.Queue = queue.Queue()
    seen: list[str] = []
    threading.Thread(target=lambda: [(lines.put(x), seen.append(x)) for x in proc.stdout], daemon=True).start()
    def serving_url() -> str | None:
        try:
            line = lines.get(timeout=0.5)
        except queue.Empty:
            return None
        m = re.search(r"serving on (http://127\.0\.0\.1:\d+)/", line)
        return m.group(1) if m else None

    url = wait_until(serving_url, 60.0, interval_s=0)
    if url:
        return proc, url, seen
    proc.kill()
    proc.wait(10)
    raise AssertionError("serve did not start: " + "".join(seen))


def test_orders_accepted_before_a_kill_9_are_delivered_once_after_resume(tmp_path):
    world, path, instance, homes, specs = small_city(tmp_path)
    instance = replace(instance, jobs=(), _table=None)
    stations = [tuple(world.to_geodetic([s.position])[0][:2]) for s in instance.model.stations]
    inst, veh, db, tok = (tmp_path / n for n in ("instance.json", "vehicles.json", "run.sqlite", "token"))
    instance.save(inst)
    with SimProcess.start(homes, speedup=30.0, world_path=str(path), stations=stations) as sim:
        veh.write_text(json.dumps([{"id": s.id, "connect": f"udpin:127.0.0.1:{sim.gcs_remote_port}",
                                    "sysid": s.sysid, "station": s.station} for s in specs]))
        common = ["--db", str(db), "--token-file", str(tok), "--sim-control", str(sim.control_port)]
        first, url, _ = _start_serve(["--world", str(path), "--stations", str(inst), "--vehicles", str(veh), *common])
        try:
            assert stat.S_IMODE(os.stat(tok).st_mode) == 0o600
            auth = {"Authorization": f"Bearer {tok.read_text().strip()}"}
            with httpx.Client(base_url=url, headers=auth, timeout=30) as c:
                accepted = [c.post("/orders", json={"destination": {"x": x, "y": y}}) for x, y in NEAR[:3]]
            os.kill(first.pid, signal.SIGKILL)  # at once, right after the last 201
        finally:
            first.kill()
            first.wait(10)
        assert [r.status_code for r in accepted] == [201] * 3, [r.text for r in accepted]
        ids = [r.json()["id"] for r in accepted]
        second, url, log = _start_serve(["--resume", *common])
        try:
            with httpx.Client(base_url=url, headers=auth, timeout=30) as c:
                def statuses() -> dict[str, str]:
                    return {o["id"]: o["status"] for o in c.get("/orders").json()["orders"]}

                wait_until(lambda: all(statuses().get(i) == "delivered" for i in ids), 150.0, interval_s=0.5)
                status = statuses()
                assert c.get("/orders").status_code == 200 and httpx.get(f"{url}/orders").status_code == 401
        finally:
            second.send_signal(signal.SIGINT)
            try:
                second.wait(30)
            except subprocess.TimeoutExpired:
                second.kill()
                second.wait(10)
        custody = sim.request("custody")
    assert status == {i: "delivered" for i in ids}, "".join(log[-80:])
    for i, (x, y) in zip(ids, NEAR[:3], strict=True):
        finals = [r for r in custody if r["parcel"] == i and r["action"] == "released"
                  and math.dist((r["x"], r["y"]), (x, y)) < 3.0]
        assert len(finals) == 1, (i, [r for r in custody if r["parcel"] == i])
