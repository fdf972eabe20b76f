"""End to end: the dispatcher flies a relay instance on the simulator (its own process, real UDP on
127.0.0.1, a real SQLite file), checked against the simulator's own custody record and the flown
tracks; then a motor failure mid-leg, then a dispatcher killed with SIGKILL and resumed."""

from __future__ import annotations

import math
import os
import signal
import sqlite3
import subprocess
import sys
import threading

import pytest
from dispatch_fixtures import custody_by_parcel, small_city, track_points_inside_buildings, write_inputs

from fleet.dispatch import Dispatcher, DispatchOptions
from fleet.dispatch.store import DispatchStore
from fleet.telemetry import VehicleSpec
from skyrelay.sim_process import SimProcess
from tests.openapi_schemas import F3548, errors
from tests.waiting import wait_until

SPEEDUP = 60.0
pytestmark = pytest.mark.timeout(420)


def _start(tmp_path):
    world, path, instance, homes, specs = small_city(tmp_path)
    stations = [tuple(world.to_geodetic([s.position])[0][:2]) for s in instance.model.stations]
    sim = SimProcess.start(homes, speedup=SPEEDUP, world_path=str(path), stations=stations)
    specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
    return world, path, instance, specs, sim


def _place_parcels(sim, dispatcher):
    with sim.control() as c:
        for j, job in enumerate(dispatcher.table.jobs):
            c.request("add_parcel", parcel=job.id, enu=list(dispatcher.depot_spot(j)))


def _check_chain(chain, destination, legs):
    """The simulator's record of one parcel: placed, then grab/release pairs, each grab where the parcel
    was last put, the last release at the destination."""
    assert chain[0]["action"] == "placed"
    moves = chain[1:]
    assert [m["action"] for m in moves] == ["grabbed", "released"] * legs
    where = (chain[0]["x"], chain[0]["y"])
    for grab, release in zip(moves[::2], moves[1::2], strict=True):
        assert math.dist(where, (grab["x"], grab["y"])) < 5.0
        assert grab["vehicle"] == release["vehicle"] and release["how"] != "crash"
        where = (release["x"], release["y"])
    assert math.dist(where, destination[:2]) < 3.0


def test_every_parcel_relayed_and_delivered(tmp_path):
    world, _, instance, specs, sim = _start(tmp_path)
    with sim:
        d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite", DispatchOptions(algorithm="fjf"))
        try:
            d.plan_schedule()
            _place_parcels(sim, d)
            report = d.run()
            tracks = d.store.tracks()
            intents = d.intents_geojson()  # what `dispatch` writes as intents.geojson
        finally:
            d.close()
        custody = custody_by_parcel(sim.request("custody"))
        events = sim.request("events", since=0)
        status = sim.request("status")
    assert report["delivered"] == 2 and report["lost"] == 0 and report["failures"] == []
    # the simulator's own proximity monitor (0.5 m radii, 10 m / 5 m minima) saw no vehicles meet
    assert status["collisions"] == 0 and status["near_misses"] == 0
    legs = {p: int(instance.table().count[j]) for j, p in enumerate(("p1", "p2"))}
    for p in report["parcels"]:
        assert p["handoffs"] >= 2 and p["handoffs"] == legs[p["id"]] - 1
    for job in instance.jobs:
        _check_chain(custody[job.id], job.destination, legs[job.id])
    assert not any("crash" in e["text"] for e in events)
    assert track_points_inside_buildings(world, tracks) == []
    assert sum(len(t) for t in tracks.values()) > 100
    # the plan predicts the flight: every leg within 10 % of its timeline, the energy within 10 %
    assert len(report["legs"]) == sum(legs.values())
    for leg in report["legs"]:
        assert abs(leg["flown_s"] / leg["planned_s"] - 1) < 0.10, leg
    assert abs(report["energy_used_j"] / report["energy_planned_j"] - 1) < 0.10
    assert report["energy_source"] == "energy_consumed"
    # kept apart by the airspace, by the vehicles' own tracks
    assert report["separation"]["losses"] == 0 and report["intents"] == sum(legs.values())
    # each intent an ASTM F3548-21 OperationalIntent (the vendored InterUSS schema), ended as it landed
    # (a reservation the timetable re-made before its take-off, as a late turn-round makes it under load,
    # is in the record too: shared as Accepted, never Activated)
    flown = [f for f in intents["features"] if f["properties"]["reference"]["state"] == "Activated"]
    assert len(flown) == report["intents"]
    for f in intents["features"]:
        assert errors(F3548, "OperationalIntent", f["properties"]) == [], f["id"]
        assert f["properties"]["state"] == "Ended"
        assert f["properties"]["reference"]["state"] in ("Activated", "Accepted")


def test_motor_failure_mid_leg_is_recovered(tmp_path):
    world, _, instance, specs, sim = _start(tmp_path)
    injected = threading.Event()

    def on_event(kind, data):
        # stop the motors of the drone carrying p1 on its second leg, 8 simulated seconds after the grab
        if kind == "grabbed" and data["job"] == "p1" and data["index"] == 1 and not injected.is_set():
            injected.set()
            sysid = next(s.sysid for s in specs if s.id == data["vehicle"])
            threading.Timer(8.0 / SPEEDUP, lambda: sim.request("faults", vehicle=sysid - 1,
                                                               motor_failure=True)).start()

    with sim:
        d = Dispatcher(world, instance, specs, tmp_path / "run.sqlite", DispatchOptions(algorithm="fjf"),
                       on_event=on_event)
        try:
            d.plan_schedule()
            _place_parcels(sim, d)
            report = d.run()
        finally:
            d.close()
        custody = custody_by_parcel(sim.request("custody"))
    assert injected.is_set()
    assert [f["kind"] for f in report["failures"]] == ["motor"]
    assert "recovered" in report["failures"][0]["handled_by"]
    p1 = next(p for p in report["parcels"] if p["id"] == "p1")
    chain = custody["p1"]
    crash = [c for c in chain if c["how"] == "crash"]
    assert len(crash) == 1
    if p1["status"] == "delivered":
        after = chain[chain.index(crash[0]) + 1]
        assert after["action"] == "grabbed" and after["vehicle"] != crash[0]["vehicle"]
        assert math.dist((after["x"], after["y"]), (crash[0]["x"], crash[0]["y"])) < 5.0
        assert math.dist((chain[-1]["x"], chain[-1]["y"]), instance.jobs[0].destination[:2]) < 3.0
    else:
        assert p1["position"] is not None
    assert next(p for p in report["parcels"] if p["id"] == "p2")["status"] == "delivered"


def _mid_flight(db) -> bool:
    """At least one hand-off done, and a parcel in a gripper on a leg under way."""
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1)
        handoffs = con.execute("SELECT coalesce(sum(handoffs), 0) FROM jobs").fetchone()[0]
        held = con.execute(
            "SELECT count(*) FROM operations o WHERE o.status = 'active' AND (SELECT holder_kind FROM custody c "
            "WHERE c.parcel = o.job ORDER BY seq DESC LIMIT 1) = 'drone'").fetchone()[0]
        con.close()
        return handoffs >= 1 and held >= 1
    except sqlite3.Error:
        return False


def test_killed_dispatcher_resumes_and_delivers_each_parcel_once(tmp_path):
    world, path, instance, specs, sim = _start(tmp_path)
    db = tmp_path / "run.sqlite"
    with sim:
        files = write_inputs(tmp_path, instance, specs, sim.gcs_remote_port)
        from fleet.dispatch import parcel_spot  # the same spots the dispatcher will use

        spacing = DispatchOptions().pad_spacing_m
        with sim.control() as c:
            depot = instance.model.depots[0]
            for j, job in enumerate(instance.jobs):
                c.request("add_parcel", parcel=job.id,
                          enu=list(parcel_spot((depot.x, depot.y, depot.z), j, spacing, world)))
        cmd = [sys.executable, "-m", "skyrelay.cli", "dispatch", "--world", str(path), "--stations",
               str(files["instance"]), "--jobs", str(files["instance"]), "--vehicles", str(files["vehicles"]),
               "--db", str(db), "--out", str(tmp_path / "out"), "--algorithm", "fjf", "--quiet"]
        first = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            def mid_flight_or_ended() -> str | None:
                if first.poll() is not None:
                    return "ended"
                return "caught" if _mid_flight(db) else None

            outcome = wait_until(mid_flight_or_ended, 240.0, interval_s=0.1)
            if outcome == "caught":
                os.kill(first.pid, signal.SIGKILL)  # at once: the parcel is in a gripper right now
            assert outcome == "caught", first.stderr.read() if outcome == "ended" else "no leg under way in time"
        finally:
            first.kill()
            first.wait(timeout=10)
            first.stderr.close()
        resumed = subprocess.run([sys.executable, "-m", "skyrelay.cli", "dispatch", "--resume", str(db), "--out",
                                  str(tmp_path / "out"), "--quiet"], capture_output=True, text=True, timeout=300)
        custody = custody_by_parcel(sim.request("custody"))
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    store = DispatchStore.open(db)
    jobs = store.jobs()
    assert {j: v.status for j, v in jobs.items()} == {"p1": "delivered", "p2": "delivered"}
    assert len(store.events("delivered")) == 2
    resumed_events = store.events("resumed")
    assert len(resumed_events) == 1 and resumed_events[0].data["reattach"]  # a vehicle was still flying its leg
    for job in instance.jobs:
        chain = custody[job.id]
        finals = [c for c in chain if c["action"] == "released"
                  and math.dist((c["x"], c["y"]), job.destination[:2]) < 3.0]
        assert len(finals) == 1  # delivered exactly once, by the simulator's own record
        assert chain[-1] is finals[0] or chain[-1] == finals[0]
    assert (tmp_path / "out" / "report.json").is_file()
