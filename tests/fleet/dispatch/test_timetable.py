"""The timetable on a fake clock (:mod:`fleet.dispatch.departures`): legs reserved ahead in queue order,
uploaded while the drone waits on the ground, started at their planned take-off; the upload time
measured and in the plan; a late leg re-reserved ahead of the later legs in its way; a failure re-planned.
Toys fly each mission in its planned duration (``paced``), so the flight can follow the plan."""

from __future__ import annotations

from core_harness import new_core, run

from fleet.dispatch.late_legs import LATE_S
from fleet.dispatch.operation import Flight
from fleet.dispatch.report import build_report
from fleet.dispatch.timetable import LinkTimes, fly_on_paper, round_trips

STEP_S = 0.5


def _report(core):
    return build_report(core.store, core.world, core.table, core.vehicles, core.options)


def _takeoffs(core):
    return [e for e in core.store.events("took-off") if e.data["planned_s"] is not None]


def test_the_flight_takes_off_when_the_timetable_says_and_lands_when_it_predicted(tmp_path):
    core, fleet = new_core(tmp_path, paced=True)
    fleet.upload_s = {v: 4.0 for v in core.drone_of}
    run(core, fleet, step_s=STEP_S)
    assert {j: v.status for j, v in core.store.jobs().items()} == {"p1": "delivered", "p2": "delivered"}
    epoch = [e for e in core.store.events("timetable") if e.data["reason"] == "epoch"]
    # measured on the first legs' uploads (the toys answer in 4 s whatever the size: about 4 s a mission)
    assert len(epoch) == 1 and abs(epoch[0].data["upload_s"] - 4.0) < 0.5
    ups = _takeoffs(core)
    assert len(ups) == len(core.store.operations())
    slack = core.options.intent_slack_s
    for e in ups:  # every leg left at its planned take-off, within the half slack its intent allows it
        # (a step of the toy's clock more), else it would have been reserved again
        assert abs(e.t_s - e.data["planned_s"]) <= max(LATE_S, slack / 2) + STEP_S, e
    # each mission was on board before it was started, and uploaded only while its drone was down
    assert len(fleet.uploads) == len(fleet.starts) == len(ups)
    assert all(not a.start for a in fleet.uploads)
    r = _report(core)
    assert r["makespan_planned_s"] and r["makespan_flown_s"]
    assert abs(r["makespan_flown_s"] / r["makespan_planned_s"] - 1) < 0.02
    # a drone flying two legs turned round on the ground for at least the measured upload
    for d in r["drones"]:
        for (_, end, _), (start, _, _) in zip(d["flights"], d["flights"][1:], strict=False):
            assert start - end >= 4.0 - 1e-6


def test_holds_are_granted_in_the_timetable_order_not_to_the_first_drone_ready(tmp_path):
    # drone of the first leg in queue order answers its upload 30 s late (past the warm-up): under
    # first come, first served the other drone would take the shared depot's slot; here it keeps its
    # planned hold and the late one is reserved again behind it
    core, fleet = new_core(tmp_path, paced=True, warmup_s=5.0)
    first = core.store.operations()[0]
    fleet.upload_s = {first.drone: 30.0}
    run(core, fleet, step_s=STEP_S)
    assert {j: v.status for j, v in core.store.jobs().items()} == {"p1": "delivered", "p2": "delivered"}
    late = core.store.events("late")
    assert late and late[0].vehicle == first.drone and late[0].job == first.job
    assert late[0].data["new_start_s"] >= late[0].t_s
    others = [e for e in _takeoffs(core) if e.job != first.job]
    assert others and abs(others[0].t_s - others[0].data["planned_s"]) <= LATE_S + STEP_S
    reserved = {(e.job, e.data["index"]): e for e in core.store.events("intent-reserved")}
    # (late again if its new slot needed a new upload: it is the last re-reservation that it flies)
    last = [e for e in late if (e.job, e.data["index"]) == (first.job, first.index)][-1]
    assert reserved[(first.job, first.index)].data["start_s"] == last.data["new_start_s"]
    # the late leg flew the mission on board: the last one uploaded to its drone before its take-off
    # (re-uploaded when its new slot is at another altitude layer)
    flown = next(r for r in core.store.operations() if (r.job, r.index) == (first.job, first.index))
    assert flown.leg["cruise_alt_m"] == last.data["cruise_alt_m"]
    key = (first.job, first.index)
    took_off = next(e for e in core.store.events("took-off") if (e.job, e.data["index"]) == key)
    before = [a for a, t in zip(fleet.uploads, fleet.upload_times, strict=True)
              if a.vehicle == first.drone and t <= took_off.t_s]
    assert [(it.command, it.x, it.y, it.z) for it in before[-1].items] == [
        (row[2], row[7], row[8], row[9]) for row in flown.leg["items"]]


def test_a_late_leg_keeps_its_place_and_the_later_leg_in_its_way_is_planned_again(tmp_path):
    # the first leg's upload is answered 8 s late (past the 5 s warm-up): 2.5 s late, more than the half
    # slack, with the other drone's leg reserved right behind it at the shared depot. The late one
    # takes off with the mission on board at once; the later one gives its slot up and is planned again
    core, fleet = new_core(tmp_path, paced=True, warmup_s=5.0)
    first, second = core.store.operations()[:2]
    fleet.upload_s = {first.drone: 8.0}
    run(core, fleet, step_s=STEP_S)
    assert {j: v.status for j, v in core.store.jobs().items()} == {"p1": "delivered", "p2": "delivered"}
    late = core.store.events("late")[0]
    assert (late.vehicle, late.job, late.data["index"]) == (first.drone, first.job, 0)
    assert late.data["late_s"] > core.options.intent_slack_s / 2 and late.data["new_start_s"] - late.t_s <= LATE_S
    bumped = core.store.events("bumped")[0]
    assert bumped.vehicle == first.drone and bumped.data["legs"] == [f"{second.job}.0"]
    offs = {(e.job, e.data["index"]): e for e in _takeoffs(core)}
    assert offs[(first.job, 0)].t_s < offs[(second.job, 0)].t_s
    assert offs[(second.job, 0)].data["planned_s"] > late.data["new_start_s"]
    # it flew what was on board: one upload to its drone before that take-off
    assert sum(1 for a, t in zip(fleet.uploads, fleet.upload_times, strict=True)
               if a.vehicle == first.drone and t <= offs[(first.job, 0)].t_s) == 1


def test_a_motor_failure_replans_the_timetable_and_the_report_keeps_both_predictions(tmp_path):
    core, fleet = new_core(tmp_path, paced=True)
    hit: dict = {}

    def fail(now):
        ops = {(r.job, r.index): r for r in core.store.operations()}
        if not hit and len(core.store.events("grabbed")) >= 3 and ops[("p1", 1)].status == "active":
            hit["v"] = ops[("p1", 1)].drone
            fleet.vehicles[hit["v"]].motor_failed_s = now

    run(core, fleet, step_s=STEP_S, hook=fail)
    assert hit and core.store.jobs()["p1"].status == "delivered"
    replans = [e for e in core.store.events("timetable") if e.data["reason"] == "replanned"]
    assert replans and replans[-1].t_s >= core.store.events("failure")[0].t_s
    r = _report(core)
    assert r["makespan_replanned_s"] > r["makespan_planned_s"]  # the recovery leg was not in the plan
    assert abs(r["makespan_flown_s"] / r["makespan_replanned_s"] - 1) < 0.05


def test_fly_on_paper_waits_for_drone_and_parcel_and_counts_the_turnaround():
    from types import SimpleNamespace

    def plan_leg(job, index, vehicle, earliest):  # 100 s legs, parcel down at 60 s; a slot at 500 s for p2
        leg = SimpleNamespace(duration_s=100.0, timeline=None)
        return leg, max(earliest, 500.0) if job == "p2" else earliest, None, "none"

    link = LinkTimes(starts_s=[2.0])
    for seconds, trips in ((8.0, 80), (10.0, 100), (30.0, 100)):  # 0.1 s a round trip, one slow
        link.add_upload(seconds, trips, 100)
    assert round_trips([1] * 4, [2] * 41, verified=[3] * 29) == 5 + 42 + 60
    assert abs(link.upload_s() - 10.0) < 1e-9 and abs(link.turnaround_s() - 12.0) < 1e-9
    order = [("p1", 0, "a"), ("p1", 1, "b"), ("p2", 0, "a"), ("p3", 0, "c")]
    planned, failed = fly_on_paper(order, plan_leg, free_s={"a": 0.0, "b": 0.0}, ready_s={"p1": 0.0, "p2": 0.0},
                                   turnaround_s=link.turnaround_s())
    got = {(p.job, p.index): (p.earliest_s, p.start_s) for p in planned}
    # no timeline: the parcel is down at the leg's end; p3's drone is unknown: not planned
    assert got == {("p1", 0): (0.0, 0.0), ("p1", 1): (100.0, 100.0), ("p2", 0): (112.0, 500.0)}
    assert not failed and planned[2].hold_s == 388.0


def test_fly_on_paper_charges_a_pack_short_of_a_leg_and_its_reserve():
    from types import SimpleNamespace

    from fleet.dispatch.timetable import PackForecast

    def plan_leg(job, index, vehicle, earliest):  # 100 s legs of 40 kJ
        return SimpleNamespace(duration_s=100.0, timeline=None, energy_j=40_000.0), earliest, None, "none"

    packs = PackForecast(capacity_j=100_000.0, reserve_j=20_000.0, charge_w=500.0)
    packs.set("a", 70_000.0, 0.0)
    order = [("p1", 0, "a"), ("p2", 0, "a"), ("p3", 0, "a")]
    planned, _ = fly_on_paper(order, plan_leg, free_s={"a": 0.0}, ready_s={"p1": 0.0, "p2": 0.0, "p3": 0.0},
                              turnaround_s=0.0, batteries=packs, need_j=lambda j, i, v: 40_000.0)
    # 70 kJ: the first leaves at once (60 kJ needed), lands with 30 kJ at 100 s and charges 30 kJ
    # more (60 s) for the second; that one lands with 20 kJ at 260 s: 80 s more for the third
    assert [round(p.start_s, 6) for p in planned] == [0.0, 160.0, 340.0]
    assert abs(packs.at("a", 440.0) - 20_000.0) < 1e-6
    assert packs.ready_s("a", 440.0, 500_000.0) == 440.0 + 80_000.0 / 500.0  # more than a pack: when full
    assert abs(packs.ready_s("b", 0.0, 40_000.0)) < 1e-9  # unknown: full


def test_a_drone_short_of_charge_waits_on_its_pad_until_its_pack_holds_the_leg(tmp_path):
    core, fleet = new_core(tmp_path, paced=True, charge_w=2000.0)
    first = core.store.operations()[0]
    toy = fleet.vehicles[first.drone]
    toy.battery_pct, toy.charge_w, toy.battery_j = 10.0, 2000.0, core.options.battery_j
    run(core, fleet, step_s=STEP_S)
    assert {j: v.status for j, v in core.store.jobs().items()} == {"p1": "delivered", "p2": "delivered"}
    start = next(e for e in core.store.events("operation-started") if (e.job, e.data["index"]) == (first.job, 0))
    o = core.options
    need = (start.data["planned_j"] + o.battery_reserve * o.battery_j) / o.battery_j * 100.0
    assert start.data["battery_pct"] >= need - 1.0  # took off charged (to the toy's 1 % steps)
    # and the timetable knew: its take-off was planned after the charge it needed from 10 %
    offs = {(e.job, e.data["index"]): e for e in _takeoffs(core)}
    charge_s = (need - 10.0) / 100.0 * o.battery_j / o.charge_w
    assert offs[(first.job, 0)].data["planned_s"] >= charge_s - 2.0


def test_a_flight_that_took_off_at_zero_counts_from_zero_in_the_timetables_end(tmp_path):
    # "when did this flight begin" once read (mission_start_s or now_s): a take-off at 0.0 counted from now
    core, _ = new_core(tmp_path)
    row = next(r for r in core.store.operations() if r.index == 0)
    leg = core.legs.builder(row.job, 0, row.drone)(core.options.cruise_alt_m)
    home = core.spots.home(core.drone_of[row.drone])
    flight = Flight(core.op_id(row.job, 0), row.job, 0, core.run.watch(leg, home, 0.0), uploading=False,
                    mission_start_s=0.0)
    core.run.flights[row.drone] = flight
    now = leg.duration_s / 2
    assert core.timetable.end_s(now) == leg.duration_s
    assert flight.began_s(otherwise_s=now) == 0.0
    flight.mission_start_s = None  # not seen flying yet: counted from now
    assert core.timetable.end_s(now) == now + leg.duration_s
