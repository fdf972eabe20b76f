import json

import pytest
from feasibility import violations
from fleet_budgets import SMALL_GA, SMALL_PSO

from fleet import ALGORITHMS, lower_bound, solve, thesis_instance


def _params(alg):
    return SMALL_PSO if alg == "pso" else SMALL_GA if alg in ("ga", "ga-ls") else {}


@pytest.mark.parametrize("alg", ALGORITHMS)
@pytest.mark.parametrize("fixture", ["thesis_30_k1", "thesis_30_k5"])
def test_every_schedule_is_feasible(alg, fixture, request):
    inst = request.getfixturevalue(fixture)
    s = solve(inst, alg, seed=1, **_params(alg))
    d = json.loads(json.dumps(s.to_dict()))
    assert violations(d) == []
    assert s.makespan >= s.lower_bound - 1e-9
    assert len(d["operations"]) == inst.table().n_ops


def test_dropped_handoff_schedules_are_feasible():
    inst = thesis_instance(20, 2, seed=5, handoff="dropped")
    for alg in ALGORITHMS:
        assert violations(solve(inst, alg, seed=0, **_params(alg)).to_dict()) == []


def test_the_checker_catches_broken_schedules(thesis_30_k1):
    d = solve(thesis_30_k1, "fjf").to_dict()
    bad = json.loads(json.dumps(d))
    bad["operations"][1]["start"] -= 5.0
    assert violations(bad)
    bad = json.loads(json.dumps(d))
    first = bad["operations"][0]
    clash = next(o for o in bad["operations"][1:] if o["drone"] != first["drone"])
    clash["drone"] = first["drone"]
    assert violations(bad)
    bad = json.loads(json.dumps(d))
    for o in bad["operations"]:
        o["energy"] *= 3
    assert any("battery" in v or "full charge" in v for v in violations(bad))


@pytest.mark.parametrize("fixture", ["thesis_30_k1", "thesis_30_k5"])
def test_ga_is_never_worse_than_its_fjf_seed(fixture, request):
    inst = request.getfixturevalue(fixture)
    fjf = solve(inst, "fjf").makespan
    for seed in (0, 1):
        assert solve(inst, "ga", seed=seed, **SMALL_GA).makespan <= fjf + 1e-9


@pytest.mark.parametrize("alg", ["ga", "pso", "ga-ls"])
def test_same_seed_same_schedule(alg, thesis_30_k5):
    a = solve(thesis_30_k5, alg, seed=7, **_params(alg)).to_dict()
    b = solve(thesis_30_k5, alg, seed=7, **_params(alg)).to_dict()
    assert a["operations"] == b["operations"]


def test_bound_is_below_every_schedule_and_tight_for_one_job():
    inst = thesis_instance(1, 1, seed=2)
    s = solve(inst, "fcfs")
    assert s.makespan == pytest.approx(lower_bound(inst.table()))


def test_search_beats_fcfs_at_k1(thesis_30_k1):
    fcfs = solve(thesis_30_k1, "fcfs").makespan
    assert solve(thesis_30_k1, "ga", seed=0, **SMALL_GA).makespan < fcfs


def test_idle_figures(thesis_30_k5):
    s = solve(thesis_30_k5, "fjf")
    used = {o.drone for o in s.operations}
    assert s.idle_drones_pct == pytest.approx(100 * (1 - len(used) / (5 * 66)))
    assert 0 < s.idle_time_pct < 100


def test_without_idle_charging_schedules_are_feasible():
    busy = thesis_instance(25, 1, seed=6, charge_while_idle=False)
    for alg in ALGORITHMS:
        s = solve(busy, alg, seed=0, **_params(alg))
        d = s.to_dict()
        assert d["charge_while_idle"] is False
        assert violations(d) == []
        assert s.makespan >= s.lower_bound - 1e-9


def test_the_checker_knows_the_charging_model(thesis_30_k1):
    d = solve(thesis_30_k1, "fcfs").to_dict()
    # an idle-charging schedule read as no-idle charging needs charge it had no time for
    strict = dict(d, charge_while_idle=False)
    assert any("no time to charge" in v or "battery" in v for v in violations(strict))
