import pytest
from feasibility import violations
from fleet_budgets import SMALL_GA

from fleet import ScheduleError, reschedule, solve


def test_reschedule_without_drones_keeps_started_operations(thesis_30_k5):
    s = solve(thesis_30_k5, "ga", seed=0, **SMALL_GA)
    now = s.makespan / 3
    under_way = [o for o in s.operations if o.start_s < now < o.end_s]
    removed = sorted({o.drone for o in under_way if o.dropped_s <= now})[:2]
    idle = sorted({o.drone for o in s.operations if o.start_s >= now} - set(removed))[:3]
    gone = removed + idle
    r = reschedule(s, now, gone, "ga", seed=0, **SMALL_GA)
    assert violations(r.to_dict()) == []
    for o, new in zip(s.operations, r.operations, strict=True):
        if o.start_s < now:
            assert new == o  # started: fixed
        else:
            assert new.start_s >= now - 1e-9 and new.drone not in gone
    assert r.stats["aborted"] == []


def test_flight_lost_with_its_parcel_is_flown_again(thesis_30_k5):
    s = solve(thesis_30_k5, "fjf")
    op = next(o for o in s.operations if o.index == 1)
    now = (op.start_s + op.dropped_s) / 2
    r = reschedule(s, now, [op.drone], "fjf")
    assert r.stats["aborted"] == [op.op]
    again = r.operations[op.op]
    assert again.drone != op.drone and again.start_s >= now
    assert violations(r.to_dict()) == []


def test_no_drone_left_for_an_operation_fails_naming_the_job(thesis_30_k1):
    s = solve(thesis_30_k1, "fjf")
    depot_cell = s.table.model.cells[s.table.model.depots[0].cell]
    drones = [d for d in range(s.table.n_drones) if s.table.drone_station[d] in depot_cell.stations]
    with pytest.raises(ScheduleError, match="job .*: no remaining drone"):
        reschedule(s, 0.0, drones, "fjf")
    with pytest.raises(ScheduleError, match="does not exist"):
        reschedule(s, 0.0, [10_000], "fjf")


def test_reschedule_from_schedule_json_after_a_restart(thesis_30_k5, tmp_path):
    import json

    from fleet import Schedule

    s = solve(thesis_30_k5, "fjf")
    path = tmp_path / "s.json"
    s.save(path)
    back = Schedule.from_dict(thesis_30_k5.table(), json.loads(path.read_text()))
    assert back.operations == s.operations and back.makespan == s.makespan
    now = s.makespan / 2
    a = reschedule(s, now, [3, 4], "fjf").to_dict()["operations"]
    b = reschedule(back, now, [3, 4], "fjf").to_dict()["operations"]
    assert a == b
    broken = json.loads(path.read_text())
    broken["operations"].pop()
    with pytest.raises(ScheduleError, match="is missing"):
        Schedule.from_dict(thesis_30_k5.table(), broken)


def test_reschedule_without_idle_charging():
    from fleet import thesis_instance

    inst = thesis_instance(25, 2, seed=8, charge_while_idle=False)
    s = solve(inst, "ga", seed=0, **SMALL_GA)
    now = s.makespan / 2
    gone = sorted({o.drone for o in s.operations if o.start_s >= now})[:3]
    r = reschedule(s, now, gone, "ga", seed=0, **SMALL_GA)
    assert r.charge_while_idle is False
    assert violations(r.to_dict()) == []
