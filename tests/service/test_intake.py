"""An order is in SQLite, ``pending``, before anything schedules it (what ``POST /orders`` answers from),
and a service that stopped between the receipt and the scheduling (as one killed right after a 201)
flies it after ``--resume``, its ``deadline_s`` kept: the real simulator, the real dispatcher and
SQLite file, uvicorn on a free port."""

from __future__ import annotations

import json
import math
import sqlite3
from dataclasses import replace

import httpx
import pytest
from service_fixtures import NEAR, TOKEN, small_city

from fleet.dispatch import Dispatcher, DispatchOptions
from fleet.telemetry import VehicleSpec
from skyrelay.service import Service
from skyrelay.service.intake import Intake
from skyrelay.sim_process import SimProcess
from tests.waiting import wait_until

pytestmark = pytest.mark.timeout(300)
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def test_an_order_received_and_never_scheduled_is_flown_after_a_resume(tmp_path):
    world, path, instance, homes, specs = small_city(tmp_path)
    instance = replace(instance, jobs=(), _table=None)
    stations = [tuple(world.to_geodetic([s.position])[0][:2]) for s in instance.model.stations]
    db = tmp_path / "run.sqlite"
    with SimProcess.start(homes, speedup=30.0, world_path=str(path), stations=stations) as sim:
        specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
        place = lambda oid, enu: sim.request("add_parcel", parcel=oid, enu=enu)  # noqa: E731
        d = Dispatcher(world, instance, specs, db, DispatchOptions(algorithm="fjf", serve=True))
        d.plan_schedule()
        with Service(d, TOKEN, port=0, place_parcel=place):
            pass  # the run's record, as a first start writes it
        # the receipt alone, with no loop to schedule it: what a 201 answers from
        held = Dispatcher.resume(db)
        intake = Intake(held, held.links.clock_s)
        with pytest.raises(ValueError, match="^destination: .*outside every cell"):
            intake.receive((5000.0, 95.0), 0, 0, None)
        oid = intake.receive(NEAR[0], 0, 0, 9e5)
        intake.stop()
        held.close()
        con = sqlite3.connect(db)
        try:
            received = [json.loads(r[0]) for r in con.execute(
                "SELECT data FROM events WHERE kind = 'order-received' AND job = ?", (oid,))]
            job = con.execute("SELECT status FROM jobs WHERE id = ?", (oid,)).fetchone()
        finally:
            con.close()
        assert len(received) == 1 and received[0]["deadline_s"] == 9e5 and received[0]["eta_s"] > 0
        assert job is None  # not in the plan: only received
        with Service(Dispatcher.resume(db), TOKEN, port=0, place_parcel=place) as svc, \
                httpx.Client(base_url=svc.url, headers=AUTH, timeout=30) as c:
            first = c.get(f"/orders/{oid}").json()
            assert first["status"] in ("pending", "scheduled", "in_flight") and first["deadline_s"] == 9e5
            wait_until(lambda: c.get(f"/orders/{oid}").json()["status"] == "delivered", 150.0, interval_s=0.5)
            o = c.get(f"/orders/{oid}").json()
            assert o["status"] == "delivered" and o["deadline_s"] == 9e5 and o["late"] is False
            assert [x["id"] for x in c.get("/orders").json()["orders"]] == [oid]
        custody = sim.request("custody")
    finals = [r for r in custody if r["parcel"] == oid and r["action"] == "released"]
    assert len(finals) == 1 and math.dist((finals[0]["x"], finals[0]["y"]), NEAR[0]) < 3.0
