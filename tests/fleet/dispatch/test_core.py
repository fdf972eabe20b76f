"""The dispatch core on a fake clock: every path of issue 11 item 1, with a real SQLite store and the real
planner, no simulator. Vehicles are :mod:`core_harness` toys that fly uploaded missions item by item."""

from __future__ import annotations

import math

import numpy as np
from core_harness import new_core, run
from pymavlink.dialects.v20 import common as mavlink
from shapely.geometry import LineString

from fleet import Job
from fleet.dispatch import DispatchCore, DispatchStore, NewOrder, NoFly
from fleet.dispatch.report import build_report
from missions.builder import GRIPPER_GRAB, GRIPPER_RELEASE
from planner import Prism


def _events(core, kind):
    return core.store.events(kind)


def _assert_precedence(core):
    """No leg of a job starts before the job's previous leg put the parcel down."""
    starts = {(e.job, e.data["index"]): e.t_s for e in _events(core, "operation-started")}
    puts = {(e.job, e.data["index"]): e.t_s for e in _events(core, "handed-off")}
    for (job, idx), t in starts.items():
        if idx > 0:
            assert t >= puts[(job, idx - 1)]


def test_a_normal_run_delivers_every_parcel_by_relay(tmp_path):
    core, fleet = new_core(tmp_path)
    run(core, fleet)
    assert core.done and core.store.finished()
    jobs = core.store.jobs()
    legs = {j.id: int(core.table.count[i]) for i, j in enumerate(core.table.jobs)}
    assert {j: v.status for j, v in jobs.items()} == {"p1": "delivered", "p2": "delivered"}
    for jid, v in jobs.items():
        assert v.handoffs == legs[jid] - 1 >= 2
        chain = [c.kind for c in core.store.custody_chain(jid)]
        assert chain == ["drone", "station"] * (legs[jid] - 1) + ["drone", "destination"]
    for up in fleet.uploads:  # each mission: grab before release, both gripper items
        grippers = [it for it in up.items if it.command == mavlink.MAV_CMD_DO_GRIPPER]
        grabs = [it.seq for it in grippers if it.param2 == GRIPPER_GRAB]
        releases = [it.seq for it in grippers if it.param2 == GRIPPER_RELEASE]
        assert len(grabs) == len(releases) == 1 and grabs[0] < releases[0]
    assert all(r.status == "done" for r in core.store.operations())
    _assert_precedence(core)
    report = build_report(core.store, core.world, core.table, core.vehicles, core.options)
    assert len(report["legs"]) == sum(legs.values()) and report["energy_source"] == "energy_consumed"
    assert all(leg["planned_s"] > 0 and leg["flown_s"] > 0 for leg in report["legs"])


def test_a_missed_grab_is_flown_again_by_the_same_drone(tmp_path):
    core, fleet = new_core(tmp_path)
    first = next(r for r in core.store.operations() if r.job == "p1" and r.index == 0).drone
    fleet.vehicles[first].miss_grab = True

    def heal(now):
        if any(e.job == "p1" for e in _events(core, "operation-failed")):
            fleet.vehicles[first].miss_grab = False

    run(core, fleet, hook=heal)
    failed = _events(core, "operation-failed")
    assert [(e.job, e.data["index"], e.vehicle) for e in failed] == [("p1", 0, first)]
    flown = [e.vehicle for e in _events(core, "operation-started") if e.job == "p1" and e.data["index"] == 0]
    assert flown == [first, first]
    assert core.store.jobs()["p1"].status == "delivered"


def test_a_motor_failure_is_seen_at_once_and_the_parcel_recovered_where_it_fell(tmp_path):
    core, fleet = new_core(tmp_path)
    hit: dict = {}

    def fail(now):
        if hit:
            return
        g = [e for e in _events(core, "grabbed") if e.job == "p1"]
        ops = {(r.job, r.index): r for r in core.store.operations()}
        if len(g) >= 2 and ops[("p1", 1)].status == "active":
            v = ops[("p1", 1)].drone
            fleet.vehicles[v].motor_failed_s = now
            hit.update(vehicle=v, t_s=now)

    run(core, fleet, hook=fail)
    failure = _events(core, "failure")
    assert [(e.vehicle, e.data["failure"]) for e in failure] == [(hit["vehicle"], "falling")]
    assert failure[0].t_s - hit["t_s"] <= 2.0  # seen from the vehicle's own descent, at once
    rested = fleet.vehicles[hit["vehicle"]].position
    dropped = next(c for c in core.store.custody_chain("p1") if c.kind == "point")
    assert math.dist(dropped.position[:2], rested[:2]) < 1e-6  # where it last reported itself
    assert core.store.vehicles()[hit["vehicle"]].status == "out"
    assert {j: v.status for j, v in core.store.jobs().items()} == {"p1": "delivered", "p2": "delivered"}
    again = [e.vehicle for e in _events(core, "operation-started") if e.job == "p1" and e.data["index"] == 1]
    assert again[0] == hit["vehicle"] and again[1] != hit["vehicle"]
    report = build_report(core.store, core.world, core.table, core.vehicles, core.options)
    assert "recovered" in report["failures"][0]["handled_by"]


def test_a_lost_link_loses_the_parcel_at_its_last_known_position(tmp_path):
    core, fleet = new_core(tmp_path, link_timeout_s=6.0)
    hit: dict = {}

    def silence(now):
        g = [e for e in _events(core, "grabbed") if e.job == "p2"]
        if g and not hit:
            v = g[0].vehicle
            fleet.vehicles[v].silent = True
            hit.update(vehicle=v, t_s=now, where=fleet.vehicles[v].position)

    run(core, fleet, hook=silence)
    failure = _events(core, "failure")
    assert [(e.vehicle, e.data["failure"]) for e in failure] == [(hit["vehicle"], "link-lost")]
    assert 6.0 < failure[0].t_s - hit["t_s"] <= 7.0
    p2 = core.store.jobs()["p2"]
    assert p2.status == "lost" and p2.lost_at is not None
    assert core.store.jobs()["p1"].status == "delivered"


def test_resume_after_kill_follows_the_flight_under_way(tmp_path):
    core, fleet = new_core(tmp_path)
    mid: dict = {}

    def kill_when_carrying(now):
        if not mid and core.store.jobs()["p1"].handoffs >= 1 and any(
                (c := core.store.custody(j)) is not None and c.kind == "drone" for j in ("p1", "p2")):
            mid["t"] = now
            core.run.done = True  # stop the loop here: nothing else is written (as under kill -9)

    t = run(core, fleet, hook=kill_when_carrying)
    flying = {r.drone for r in core.store.operations() if r.status == "active"}
    assert mid and flying
    core.store._conn.close()  # the process is gone; its file stays
    again = DispatchCore.open(DispatchStore.open(tmp_path / "run.sqlite"))
    fleet.core = again
    run(again, fleet, t0=t)
    store = again.store
    assert {j: v.status for j, v in store.jobs().items()} == {"p1": "delivered", "p2": "delivered"}
    assert len(store.events("delivered")) == 2
    resumed = store.events("resumed")
    assert len(resumed) == 1 and set(resumed[0].data["reattach"]) == flying
    assert not store.events("operation-restarted")  # each vehicle still held its leg: followed on


def test_a_no_fly_zone_mid_leg_replans_the_flight_from_where_it_is(tmp_path):
    core, fleet = new_core(tmp_path)
    added: dict = {}

    def add_zone(now):
        ops = {(r.job, r.index): r for r in core.store.operations()}
        row = ops[("p1", 1)]
        if added or row.status != "active" or core.store.custody("p1").kind != "drone":
            return
        op = core.op_id("p1", 1)
        a, b = np.array(core.spots.pickup(op)[:2]), np.array(core.spots.dropoff(op)[:2])
        mid, along = (a + b) / 2, (b - a) / np.linalg.norm(b - a)
        side = np.array([-along[1], along[0]])
        zone = Prism.polygon([tuple(mid + s * 6 * along + w * 15 * side) for s, w in
                              ((-1, -1), (1, -1), (1, 1), (-1, 1))], 0.0, 120.0, id="pop-up")
        acts = core.handle(NoFly(zone), now)
        for done in fleet.apply(acts, now):  # the re-planned mission is on board and restarted
            fleet.apply(core.handle(done, now), now)
        added.update(zone=zone, vehicle=row.drone, acts=acts)

    run(core, fleet, hook=add_zone)
    assert added
    restarts = [u for u in fleet.uploads if u.restart]
    assert [u.vehicle for u in restarts] == [added["vehicle"]]
    replanned = _events(core, "replanned")
    assert [e.vehicle for e in replanned] == [added["vehicle"]]
    row = next(r for r in core.store.operations() if r.job == "p1" and r.index == 1)
    track = np.asarray(row.leg["track"])
    assert not LineString(track[:, :2]).intersects(added["zone"].shape)
    assert core.world.no_fly[-1].id == "pop-up" and core.store.meta()["world"]["no_fly"]
    assert {j: v.status for j, v in core.store.jobs().items()} == {"p1": "delivered", "p2": "delivered"}


def test_a_leg_waits_for_its_parcel_and_for_its_take_off_slot(tmp_path):
    core, fleet = new_core(tmp_path, airspace=False)
    slot = 25.0
    held = next(r for r in core.store.operations() if r.job == "p2" and r.index == 0).drone
    core.legs.slot_without_airspace = lambda v, leg, now: max(now, slot) if v == held else now  # the airspace's answer
    run(core, fleet)
    _assert_precedence(core)  # hand-off legs waited for the parcel
    holds = _events(core, "hold")
    # the slot was given in the timetable made at t = 0, which then moved by the first uploads' time
    shift = next(e.data["epoch_s"] for e in _events(core, "timetable") if e.data["reason"] == "epoch")
    assert holds and holds[0].vehicle == held and holds[0].data["until_s"] == slot + shift
    start = next(e for e in _events(core, "operation-started") if e.vehicle == held)
    took = next(e for e in _events(core, "took-off") if e.vehicle == held)
    assert took.t_s >= slot and start.data["hold_s"] == start.t_s - holds[0].t_s
    report = build_report(core.store, core.world, core.table, core.vehicles, core.options)
    assert report["holds_s"] >= slot - holds[0].t_s and report["delivered"] == 2


def test_an_order_arriving_mid_run_is_inserted_and_delivered(tmp_path):
    core, fleet = new_core(tmp_path)
    orders = [Job("p3", (300.0, 40.0, 0.0), "depot"), Job("p4", (120.0, 30.0, 0.0), "depot")]

    def order(now):
        if orders and now >= 8.0:
            fleet.apply(core.handle(NewOrder(orders.pop(0)), now), now)

    run(core, fleet, hook=order)
    jobs = core.store.jobs()
    assert {j: v.status for j, v in jobs.items()} == {p: "delivered" for p in ("p1", "p2", "p3", "p4")}
    assert [e.job for e in _events(core, "order-added")] == ["p3", "p4"]
    assert "p4" in [j["id"] for j in core.store.meta()["instance"]["jobs"]]  # a resume knows it
    _assert_precedence(core)
    added = next(e for e in _events(core, "order-added") if e.job == "p3").t_s
    assert min(e.t_s for e in _events(core, "operation-started") if e.job == "p3") >= added


def test_two_legs_whose_intents_conflict_are_kept_apart_by_the_airspace(tmp_path):
    core, fleet = new_core(tmp_path)  # p1 and p2 both start at the depot, at once
    run(core, fleet)
    reserved = _events(core, "intent-reserved")
    assert len(reserved) == len(core.store.operations())  # one intent per leg flown
    first = sorted(reserved, key=lambda e: e.seq)[:2]
    assert first[0].data["resolution"] == "none" and first[1].data["resolution"] in ("altitude", "hold")
    for e in reserved:  # each took off at its reserved time (within a step of the toys' clock), at its altitude
        start = next(s for s in _events(core, "took-off") if s.vehicle == e.vehicle
                     and s.job == e.job and s.data["index"] == e.data["index"])
        assert start.t_s >= e.data["start_s"] - 0.5
        row = next(r for r in core.store.operations() if r.job == e.job and r.index == e.data["index"])
        assert row.leg["cruise_alt_m"] == e.data["cruise_alt_m"]
    ends = [i for i in core.slots.air.intents() if i.state.value == "Ended"]
    assert len(ends) == len(reserved)
    assert {j: v.status for j, v in core.store.jobs().items()} == {"p1": "delivered", "p2": "delivered"}
