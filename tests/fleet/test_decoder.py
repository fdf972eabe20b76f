import math

import numpy as np
import pytest
from feasibility import violations

from fleet import CellModel, Decoder, Instance, Job, solve
from fleet.schedulers import fjf_order

SIDE_OP = 5.0 + 2.0 + math.hypot(5.0 * math.sqrt(3) / 2, 0.5)  # side station -> depot -> dest -> home


def _one_cell(jobs: int, capacity: float = 12.0, rate: float = 0.5) -> Instance:
    """One hexagon of side 5 around the depot (22.5, 20), one drone per vertex; every job goes to
    (22.5, 22), 2 m north of the depot. From the top station (22.5, 25) the round trip is
    5 + 2 + 3 = 10; from the two upper side stations 5 + 2 + 4.359 = 11.359; the lower three stations
    would need more than the capacity of 12 and are no candidates."""
    model = CellModel.rectangle(0, 0, 45, 40, 5.0, 1, radius=0)
    return Instance(model, tuple(Job(f"j{i}", (22.5, 22.0, 0.0)) for i in range(jobs)), 1.0, capacity, rate)


def test_options_are_the_candidates_that_fit_a_charge():
    table = _one_cell(1).table()
    options = table.operations[0].options
    assert [round(o.time_s, 6) for o in options] == [10.0, round(SIDE_OP, 6), round(SIDE_OP, 6)]
    assert table.model.stations[options[0].station].xy == pytest.approx((22.5, 25.0))


def test_hand_checked_algorithm_9_with_a_recharge():
    inst = _one_cell(4)
    table = inst.table()
    dec = Decoder(table, "home")
    out = dec.decode(np.arange(4))
    top = table.operations[0].options[0].station
    # j0: the top drone, 0 -> 10, leaving 2 s of flight in its battery (full at 10 + 10 / 0.5 = 30)
    assert (out["start"][0], out["end"][0]) == (0.0, 10.0)
    assert table.drone_station[out["drone"][0]] == top
    # j1, j2: the top drone could only start at 26 (battery 12 - 0.5 * (30 - 26) = 10), finishing at 36;
    # the idle side drones finish at 11.359, so they take them
    for o in (1, 2):
        assert out["start"][o] == 0.0 and out["end"][o] == pytest.approx(SIDE_OP)
    assert len({int(out["drone"][o]) for o in range(3)}) == 3
    # j3: the side drones would wait for charge until 11.359 + 2 * 11.359 - 2 * (12 - 11.359) = 32.8
    # and finish at 44.16; the top drone recharges from 10 to 26 and finishes at 36
    assert out["start"][3] == pytest.approx(26.0)
    assert out["end"][3] == pytest.approx(36.0)
    assert out["drone"][3] == out["drone"][0]
    assert out["makespan"] == pytest.approx(36.0)


def test_the_schedule_of_the_hand_example_is_feasible_and_shows_the_recharge():
    s = solve(_one_cell(4), "fcfs")
    assert violations(s.to_dict()) == []
    drone = s.operations[0].drone
    events = s.timeline(drone)
    assert [e[0] for e in events] == ["fly", "charge", "fly", "charge"]
    assert events[1][1:3] == pytest.approx((10.0, 26.0))


def test_repair_keeps_each_jobs_operations_in_sequence(thesis_30_k1):
    table = thesis_30_k1.table()
    dec = Decoder(table)
    rng = np.random.default_rng(0)
    order = dec.repair(rng.permutation(dec.remaining))
    assert sorted(order.tolist()) == dec.remaining.tolist()
    seen = {}
    for o in order:
        j = table.op_job[o]
        assert table.op_index[o] == seen.get(j, -1) + 1
        seen[j] = table.op_index[o]


def test_batch_decode_equals_single_decode(thesis_30_k5):
    dec = Decoder(thesis_30_k5.table())
    rng = np.random.default_rng(1)
    pop = np.stack([rng.permutation(dec.remaining) for _ in range(6)] + [fjf_order(dec)])
    singles = [dec.decode(p)["makespan"] for p in pop]
    assert dec.makespans(pop.copy()).tolist() == pytest.approx(singles)


def test_dropped_handoff_is_never_slower_than_home(thesis_30_k5):
    table = thesis_30_k5.table()
    order = fjf_order(Decoder(table))
    home = Decoder(table, "home").decode(order)["makespan"]
    dropped = Decoder(table, "dropped").decode(order)["makespan"]
    assert dropped < home


def test_express_jobs_are_decoded_first(thesis_30_k1):
    base = thesis_30_k1
    jobs = tuple(j if i % 10 else type(j)(j.id, j.destination, j.depot, 1) for i, j in enumerate(base.jobs))
    inst = Instance(base.model, jobs, base.speed_mps, base.capacity_s, base.charge_rate)
    table = inst.table()
    dec = Decoder(table)
    order = dec.repair(np.random.default_rng(2).permutation(dec.remaining))
    express = np.flatnonzero(table.priority[table.op_job[order]] > 0)
    assert express.tolist() == list(range(len(express)))
    s = solve(inst, "fcfs")
    first_ops = [s.operations[table.first[j]].start_s for j in range(len(jobs)) if jobs[j].priority]
    assert max(first_ops) == 0.0  # express jobs start at once at k = 1 with 3 express jobs


def test_pair_bound_sees_two_jobs_competing_for_the_top_drone():
    from fleet import lower_bound

    inst = _one_cell(3)
    # chain bound 10 (the top drone); two of the jobs cannot both have it at t = 0, so >= 11.359
    assert lower_bound(inst.table()) == pytest.approx(SIDE_OP)
    assert solve(inst, "ga", generations=5, population=4).makespan == pytest.approx(SIDE_OP)


def test_idle_charging_or_not_on_the_hand_example():
    """The four jobs above, then a fifth released at t = 100. With idle charging every drone is full by
    then: the top drone flies it 100 -> 110. Without, the top drone came back from j3 empty at 36 and
    charges only now: 10 s of flight at 0.5 take 20 s, so 120 -> 130 (the side drones, 0.641 left, would
    need 21.44 s and finish at 132.8)."""
    jobs = _one_cell(4).jobs + (Job("late", (22.5, 22.0, 0.0), release_s=100.0),)
    model = _one_cell(4).model
    idle = Instance(model, jobs, 1.0, 12.0, 0.5)
    busy = Instance(model, jobs, 1.0, 12.0, 0.5, charge_while_idle=False)
    a = solve(idle, "fcfs")
    b = solve(busy, "fcfs")
    assert (a.operations[4].start_s, a.operations[4].end_s) == pytest.approx((100.0, 110.0))
    assert (b.operations[4].start_s, b.operations[4].end_s) == pytest.approx((120.0, 130.0))
    assert b.operations[4].drone == b.operations[0].drone
    assert [e[0] for e in b.timeline(b.operations[0].drone)] == ["fly", "charge", "fly", "charge", "fly"]
    assert violations(a.to_dict()) == [] and violations(b.to_dict()) == []
