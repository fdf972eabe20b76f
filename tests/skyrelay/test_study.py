"""The leg matrix and ``skyrelay study``: legs planned once into the instance, failures reported, and a
tiny study on a real two-node local Ray cluster giving the same table as the same study run serially.

Ray start-up is slow on 2 cores, so the module shares one cluster (started only by the Ray test)."""

from __future__ import annotations

import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import pytest

from fleet import needed_legs, plan_leg_matrix, plan_legs, world_instance
from planner import World
from planner.citygen import generate_city
from planner.citygen_files import city_world_dict
from skyrelay.cli import main
from skyrelay.study import StudyError, crop, pareto_front, parse_spec, read_csv, run_study, write_csv

TINY = {
    "world": {"city": {"buildings": 150, "seed": 1}, "region": [-400, -400, 400, 400]},
    "legs": "planned", "speed": 10, "altitude": 30,
    "scheduler_params": {"generations": 5, "population": 8},
    "grid": {"k": [1, 2], "cell_side": [250], "parcels": [3], "scheduler": ["fjf", "ga"], "seed": [3],
             "deadline": [200]},
}


@pytest.fixture(scope="module")
def small_world():
    return crop(World.from_dict(city_world_dict(generate_city(150, 1))), [-450, -450, 450, 450])


def _instance(world, planned):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return world_instance(world, None, 250, 6, 1, 0, planned=planned, altitude_m=30)


def test_leg_matrix_fills_the_instance_so_the_table_plans_nothing(small_world):
    inst = _instance(small_world, planned=False)
    pairs = needed_legs(inst)
    assert len(pairs) == len(set(pairs)) > 20
    with ThreadPoolExecutor(2) as ex:
        report = plan_leg_matrix(inst, ex, chunk_size=4)
    assert report.planned == len(pairs) and not report.failures and report.tasks == -(-len(pairs) // 4)
    before = inst.legs.computed
    table = inst.table()
    assert table.n_ops >= len(inst.jobs) and inst.legs.computed == before, "the table asked for a leg again"
    again = plan_leg_matrix(inst)
    assert (again.planned, again.cached, again.tasks) == (0, len(pairs), 0)


def test_a_failing_leg_is_reported_and_cached_not_fatal(small_world):
    inst = _instance(small_world, planned=True)
    park = next(z for z in small_world.no_fly if z.tags.get("landuse") == "park")
    inside = (*park.shape.representative_point().coords[0], 0.0)
    st = inst.model.stations[0].position
    good = [p for p in needed_legs(inst) if p[0] == st and p[1] != st][:2]
    report = plan_legs(inst.legs, [*good, (st, inside)])
    assert report.planned == 2 and len(report.failures) == 1
    f = report.failures[0]
    assert f.cached and f.b == inside and "no-fly" in f.message
    assert plan_legs(inst.legs, [(st, inside)]).cached == 1
    assert all(inst.legs.leg(*p).time_s > 0 for p in good)


def test_bad_study_file_is_one_error_line(tmp_path, capsys):
    bad = tmp_path / "s.yaml"
    bad.write_text("world: {city: {buildings: 10}}\ngrid: {drones: [1]}\n")
    assert main(["study", str(bad), "--serial", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "grid: unknown axis" in err and "drones" in err and "Traceback" not in err
    with pytest.raises(StudyError, match="scheduler"):
        parse_spec({**TINY, "grid": {"scheduler": ["sa"]}})


@pytest.fixture(scope="module")
def serial_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    spec = out / "tiny.json"
    import json

    spec.write_text(json.dumps(TINY))
    assert main(["study", str(spec), "--serial", "--quiet", "--out", str(out)]) == 0
    return out


def test_serial_study_writes_table_and_plots(serial_rows):
    rows = read_csv(serial_rows / "results.csv")
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    assert {(r["k"], r["scheduler"]) for r in rows} == {("1", "fjf"), ("1", "ga"), ("2", "fjf"), ("2", "ga")}
    for r in rows:
        assert 0.0 <= float(r["on_time"]) <= 1.0 and float(r["makespan_s"]) > 0
        assert int(r["drones"]) == int(r["k"]) * int(r["stations"]) >= int(r["drones_used"]) > 0
        assert r["ground_holds"] == "0" and r["flown"] == "False" and r["legs_failed"] == "0"
    k1 = [float(r["makespan_s"]) for r in rows if r["k"] == "1"]
    k2 = [float(r["makespan_s"]) for r in rows if r["k"] == "2"]
    assert min(k2) <= min(k1)  # more drones per station never make the best schedule slower
    for name in ("makespan.png", "on_time.png", "pareto.png"):
        assert (serial_rows / name).read_bytes()[:4] == b"\x89PNG"


def test_two_node_ray_cluster_gives_the_serial_table(serial_rows, tmp_path):
    ray = pytest.importorskip("ray")
    from ray.cluster_utils import Cluster

    from skyrelay.study.ray_executor import RayExecutor

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False,
                                                            "object_store_memory": 100 * 1024 * 1024})
    try:
        cluster.add_node(num_cpus=1, object_store_memory=100 * 1024 * 1024)
        ray.init(address=cluster.address, logging_level="ERROR", log_to_driver=False)
        try:
            with RayExecutor() as ex:
                assert ex.workers == 2
                assert len({n["NodeID"] for n in ray.nodes() if n["Alive"]}) == 2
                rows = run_study(parse_spec(TINY), ex, show_progress=False, log=lambda m: None)
        finally:
            ray.shutdown()
    finally:
        cluster.shutdown()
    write_csv(rows, tmp_path / "results.csv")
    assert (tmp_path / "results.csv").read_text() == (serial_rows / "results.csv").read_text()


def test_pareto_front_is_over_configurations_averaged_over_seeds():
    def row(k, side, seed, on_time, drones):
        return {"k": k, "cell_side": side, "charge_rate": 1.0, "parcels": 5, "scheduler": "ga", "seed": seed,
                "deadline": 100.0, "drones": drones, "on_time": on_time, "makespan_s": 10.0 / k, "status": "ok"}

    rows = [row(1, 300.0, 0, 1.0, 6), row(1, 300.0, 1, 0.5, 6),      # lucky once: mean 0.75
            row(2, 300.0, 0, 0.9, 12), row(2, 300.0, 1, 0.9, 12),
            row(1, 200.0, 0, 0.6, 16), row(1, 200.0, 1, 0.6, 16),    # more drones, fewer on time: off
            row(4, 300.0, 0, 1.0, 24), row(4, 300.0, 1, 1.0, 24)]
    front = pareto_front(rows)
    assert [(c["k"], c["cell_side"], c["on_time"]) for c in front] == [(1, 300.0, 0.75), (2, 300.0, 0.9),
                                                                        (4, 300.0, 1.0)]


def test_a_flown_point_reports_its_ground_holds_and_flown_makespan(tmp_path):
    """The ``fly`` block: the first scheduled point flown by the dispatcher on the real simulator."""
    spec = parse_spec({**TINY, "grid": {"k": [1], "cell_side": [250], "parcels": [2], "scheduler": ["fjf"],
                                        "seed": [3], "deadline": [200]},
                       "fly": {"points": 1, "speedup": 25, "wall_s": 240}})
    rows = run_study(spec, None, show_progress=False, log=lambda m: None, fly_dir=tmp_path)
    (row,) = rows
    assert row["status"] == "ok" and row["flown"] is True, row.get("fly_note")
    assert row["delivered"] == 2 and row["ground_holds"] >= 0.0
    assert row["flown_makespan_s"] > 0 and (tmp_path / "point-0" / "run.sqlite").exists()
    # the schedule's own columns are those of the same point not flown
    (plain,) = run_study(replace(spec, fly=None), None, show_progress=False, log=lambda m: None)
    assert {k: row[k] for k in ("makespan_s", "on_time", "energy_s")} == {
        k: plain[k] for k in ("makespan_s", "on_time", "energy_s")}
    assert plain["flown"] is False and plain["ground_holds"] == 0
