"""The dispatcher's SQLite store: one transaction per change, custody chains, no double delivery,
and a file that survives SIGKILL of its writer."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import uuid

import pytest

from fleet.dispatch.store import DispatchStore, JobRow, StoreError, VehicleRow
from tests.waiting import wait_until


def _new(tmp_path):
    return DispatchStore.create(tmp_path / "run.sqlite", {"instance": {"jobs": 2}},
                                jobs=["p1", "p2"],
                                operations=[("p1", 0, "d1", 0.0), ("p1", 1, "d2", 10.0), ("p2", 0, "d1", 5.0)],
                                vehicles=["d1", "d2"])


def test_a_parcel_relayed_then_delivered(tmp_path):
    s = _new(tmp_path)
    s.record_custody("p1", "depot", "depot", (0, 0, 0), 0.0)
    s.start_operation("p1", 0, "d1", 1.0, {"items": []})
    s.record_custody("p1", "drone", "d1", (0, 0, 0), 2.0)
    s.finish_operation("p1", 0, "d1", 10.0, ("station", "s4"), (5, 5, 0), final=False)
    s.start_operation("p1", 1, "d2", 11.0, {"items": []})
    s.record_custody("p1", "drone", "d2", (5, 5, 0), 12.0)
    s.finish_operation("p1", 1, "d2", 20.0, ("destination", "p1"), (9, 9, 0), final=True)
    jobs = s.jobs()
    assert jobs["p1"] == JobRow("p1", "delivered", 1, 20.0, None)
    assert jobs["p2"].status == "pending"
    assert [c.kind for c in s.custody_chain("p1")] == ["depot", "drone", "station", "drone", "destination"]
    assert s.custody("p1").position == (9, 9, 0)
    assert [e.kind for e in s.events()][-2:] == ["custody", "delivered"]


def test_no_parcel_is_delivered_twice(tmp_path):
    s = _new(tmp_path)
    s.finish_operation("p2", 0, "d1", 5.0, ("destination", "p2"), (1, 1, 0), final=True)
    with pytest.raises(StoreError, match="p2 would be delivered twice"):
        s.finish_operation("p2", 0, "d1", 6.0, ("destination", "p2"), (1, 1, 0), final=True)
    # the failed transaction left nothing behind
    assert s.jobs()["p2"].delivered_at_s == 5.0
    assert len(s.custody_chain("p2")) == 1


def test_failure_and_reassignment(tmp_path):
    s = _new(tmp_path)
    s.start_operation("p1", 0, "d1", 1.0, {"items": []})
    s.vehicle_out("d1", 3.0, "motor", handled_by="rescheduled")
    s.fail_operation("p1", 0, "d1", 3.0, "motor failure")
    s.assign([("p1", 0, "d2", 4.0), ("p2", 0, "d2", 9.0)], 3.5, "d1 out")
    ops = {(o.job, o.index): o for o in s.operations()}
    assert ops[("p1", 0)].drone == "d2" and ops[("p1", 0)].status == "pending"
    assert ops[("p1", 0)].attempt == 1
    assert s.vehicles()["d1"] == VehicleRow("d1", "out", "motor")
    s.parcel_lost("p2", 4.0, (3, 4, 0), "fell in a courtyard")
    assert s.jobs()["p2"].lost_at == (3, 4, 0)


def test_reopen_and_bad_files(tmp_path):
    s = _new(tmp_path)
    s.close()
    again = DispatchStore.open(tmp_path / "run.sqlite")
    meta = again.meta()
    run_id = meta.pop("run_id")
    assert meta == {"kind": "skyrelay-dispatch", "instance": {"jobs": 2}}
    assert str(uuid.UUID(run_id)) == run_id == again.run_id()  # the namespace of the ids the run publishes
    with pytest.raises(StoreError, match="no such dispatch database"):
        DispatchStore.open(tmp_path / "missing.sqlite")
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(StoreError, match="not a dispatch database"):
        DispatchStore.open(junk)


WRITER = textwrap.dedent("""
    import sys
    from fleet.dispatch.store import DispatchStore
    s = DispatchStore.create(sys.argv[1], {"n": 1}, jobs=[f"p{i}" for i in range(100000)],
                             operations=[], vehicles=["d"])
    print("ready", flush=True)
    i = 0
    while True:
        s.finish_operation(f"p{i}", 0, "d", float(i), ("destination", f"p{i}"), (0, 0, 0), final=True)
        i += 1
""")


def test_sigkill_mid_write_leaves_a_consistent_file(tmp_path):
    db = tmp_path / "killed.sqlite"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(db)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"

        def fifty_delivered() -> bool:
            probe = DispatchStore.open(db)
            n = sum(j.status == "delivered" for j in probe.jobs().values())
            probe.close()
            return n >= 50

        wait_until(fifty_delivered, 20.0, interval_s=0.3)  # mid-run, then killed whatever it wrote
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait(timeout=10)
    s = DispatchStore.open(db)
    delivered = {j for j, v in s.jobs().items() if v.status == "delivered"}
    events = {e.job for e in s.events("delivered")}
    assert len(delivered) >= 50
    assert delivered == events  # each delivery and its event landed together, or neither did
    assert all(len(s.custody_chain(j)) == 1 for j in delivered)
