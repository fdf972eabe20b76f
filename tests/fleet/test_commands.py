import json

from feasibility import violations

from skyrelay.cli import main


def test_generate_then_schedule_writes_a_feasible_schedule_and_pictures(tmp_path, capsys):
    inst = tmp_path / "i.json"
    assert main(["fleet", "generate", "--thesis", "--jobs", "15", "--k", "2", "--seed", "3", "-o", str(inst)]) == 0
    assert "66 stations" in capsys.readouterr().out
    out, png, mp = tmp_path / "s.json", tmp_path / "g.png", tmp_path / "m.png"
    code = main(["schedule", str(inst), "--algorithm", "ga", "--seed", "1", "--generations", "10",
                 "--population", "10", "--out", str(out), "--gantt", str(png), "--map", str(mp)])
    assert code == 0
    d = json.loads(out.read_text())
    assert violations(d) == [] and len(d["jobs"]) == 15
    assert png.read_bytes()[:4] == b"\x89PNG" and mp.read_bytes()[:4] == b"\x89PNG"
    assert main(["schedule", str(inst), "--algorithm", "fcfs", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["algorithm"] == "fcfs" and summary["makespan"] >= summary["lower_bound"]


def test_bad_instance_is_one_line_with_exit_2(tmp_path, capsys):
    inst = tmp_path / "i.json"
    assert main(["fleet", "generate", "--thesis", "--jobs", "3", "-o", str(inst)]) == 0
    d = json.loads(inst.read_text())
    d["jobs"][2]["destination"] = [-40.0, 3.0]
    inst.write_text(json.dumps(d))
    capsys.readouterr()
    assert main(["schedule", str(inst)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "job j2" in err[0] and "outside every cell" in err[0]
    assert main(["schedule", str(tmp_path / "missing.json")]) == 2


def test_generate_over_a_world_moves_stations_and_schedules(tmp_path, capsys):
    from planner.geo import Origin
    from planner.world import Bounds, Prism, World

    world = World(Origin(60.17, 24.94, 10.0), Bounds(0, 0, 0, 300, 240, 80),
                  obstacles=(Prism.box(140, 160, 0, 180, 200, 30, id="tall"),))
    wpath = tmp_path / "w.json"
    world.save(wpath)
    inst = tmp_path / "i.json"
    code = main(["fleet", "generate", "--world", str(wpath), "--cell-side", "40", "--jobs", "8", "--k", "1",
                 "--speed", "8", "-o", str(inst)])
    assert code == 0
    captured = capsys.readouterr()
    assert "warning: station" in captured.err and "moved" in captured.err
    d = json.loads(inst.read_text())
    assert d["capacity"] == 6 * 40 / 8 and d["legs"] == {"source": "euclidean"}
    out = tmp_path / "s.json"
    assert main(["schedule", str(inst), "--algorithm", "fjf", "--out", str(out)]) == 0
    assert violations(json.loads(out.read_text())) == []
    assert main(["fleet"]) == 2


def test_generate_express_jobs(tmp_path):
    inst = tmp_path / "i.json"
    assert main(["fleet", "generate", "--thesis", "--jobs", "20", "--express", "0.5", "--seed", "4",
                 "-o", str(inst)]) == 0
    jobs = json.loads(inst.read_text())["jobs"]
    express = {j["id"] for j in jobs if j["priority"] == 1}
    assert 0 < len(express) < 20
    out = tmp_path / "s.json"
    assert main(["schedule", str(inst), "--algorithm", "fjf", "--out", str(out)]) == 0
    d = json.loads(out.read_text())
    assert violations(d) == []
    assert {j["id"] for j in d["jobs"] if j.get("priority") == 1} == express
    done: dict[str, float] = {}
    for o in d["operations"]:
        done[o["job"]] = max(done.get(o["job"], 0.0), o["end"])
    mean = lambda ids: sum(done[j] for j in ids) / len(ids)  # noqa: E731
    normal = set(done) - express
    assert mean(express) < mean(normal)  # served first, so delivered sooner on average


def test_pads_writes_a_homes_file_the_simulator_reads_with_the_dispatchers_pads(tmp_path, capsys):
    from pathlib import Path

    from fleet.dispatch import home_pads
    from fleet.dispatch.inputs import read_instance
    from planner import World
    from sim import load_homes

    world_path = Path(__file__).resolve().parents[2] / "data" / "helsinki.json"
    inst, homes = tmp_path / "inst.json", tmp_path / "homes.json"
    assert main(["fleet", "generate", "--world", str(world_path), "--cell-side", "200", "--jobs", "2", "--k", "2",
                 "-o", str(inst)]) == 0
    assert main(["fleet", "pads", "--world", str(world_path), "--stations", str(inst), "-o", str(homes)]) == 0
    assert "home pads at" in capsys.readouterr().out
    read = load_homes(homes)
    world = World.load(world_path)
    pads = home_pads(world, read_instance(inst, inst), 12.0)
    assert len(read) == len(pads) == 2 * len(json.loads(inst.read_text())["cells"]["stations"])
    back = world.from_geodetic(read)
    assert max(abs(a - b) for p, q in zip(pads, back, strict=True) for a, b in zip(p[:2], q[:2], strict=True)) < 0.01
    assert main(["fleet", "pads", "--world", str(world_path), "--stations", str(tmp_path / "no.json"),
                 "-o", str(homes)]) == 2
