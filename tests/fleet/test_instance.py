import json

import pytest

from fleet import CellModel, Instance, InstanceError, Job, solve, thesis_instance


def test_instance_round_trips_through_json(tmp_path):
    inst = thesis_instance(12, 2, seed=9)
    path = tmp_path / "i.json"
    inst.save(path)
    back = Instance.load(path)
    assert back.to_dict() == inst.to_dict()
    assert solve(back, "fjf").to_dict()["operations"] == solve(inst, "fjf").to_dict()["operations"]


def test_thesis_instance_jobs_avoid_stations_and_stay_in_cells():
    inst = thesis_instance(200, 1, seed=0)
    m = inst.model
    for j in inst.jobs:
        assert m.cell_at(j.destination) is not None
        assert all((s.x, s.y) != j.destination[:2] for s in m.stations)
    table = inst.table()
    # a job's route starts in the depot's cell and ends in its destination's cell
    for job, route in zip(inst.jobs, table.routes, strict=True):
        if route:
            assert route[0] in m.cells[m.depots[0].cell].stations
            assert route[-1] in m.cells[m.cell_at(job.destination)].stations
            for a, b in zip(route, route[1:], strict=False):
                assert m.linked(a, b)


def test_schedule_json_has_the_documented_fields(thesis_30_k1):
    d = solve(thesis_30_k1, "fjf").to_dict()
    for key in ("stations", "depot", "drones", "speed", "capacity", "charge_rate", "jobs", "operations",
                "makespan"):
        assert key in d
    assert set(d["stations"][0]) >= {"id", "x", "y"}
    assert set(d["drones"][0]) == {"id", "station"}
    assert set(d["jobs"][0]) >= {"id", "destination", "route"}
    assert set(d["operations"][0]) >= {"job", "index", "drone", "pickup", "dropoff", "start", "dropped", "end"}
    assert d["capacity"] == 30.0 and d["charge_rate"] == 1.0 and d["speed"] == 1.0


def _bad(tmp_path, mutate) -> str:
    d = thesis_instance(3, 1, seed=1).to_dict()
    mutate(d)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    with pytest.raises(InstanceError) as err:
        Instance.load(path).table()
    assert "\n" not in str(err.value)
    return str(err.value)


def test_bad_instances_fail_with_one_line_naming_the_problem(tmp_path):
    msg = _bad(tmp_path, lambda d: d["jobs"][1].update(destination=[500.0, 500.0]))
    assert "job j1" in msg and "outside every cell" in msg
    msg = _bad(tmp_path, lambda d: d.update(capacity=8.0))
    assert "job j0" in msg and "full charge" in msg
    msg = _bad(tmp_path, lambda d: d["cells"]["stations"][7].update(drones=0))
    assert "station 7" in msg and "no drones" in msg
    msg = _bad(tmp_path, lambda d: d.update(speed=-1))
    assert "speed" in msg
    path = tmp_path / "broken.json"
    path.write_text("{")
    with pytest.raises(InstanceError, match="broken.json: bad JSON"):
        Instance.load(path)


def test_duplicate_job_ids_are_refused():
    m = CellModel.thesis(1)
    inst = Instance(m, (Job("a", (10.0, 10.0, 0.0)), Job("a", (30.0, 30.0, 0.0))))
    with pytest.raises(InstanceError, match="job a: the id is used twice"):
        inst.table()
