"""Pruning never raises the cost, never leaves free space and keeps the endpoints."""

import numpy as np
import pytest
from path_oracle import assert_path_safe
from planner_fixtures import city_world

from planner import LENGTH_ONLY, EnergyCost, PlanningProblem
from planner.prune import prune, shortcut, tighten


def random_free_walk(checker, rng, start, n=25, step=25.0):
    pts = [np.asarray(start, float)]
    while len(pts) < n:
        q = pts[-1] + rng.normal(scale=step, size=3) * (1, 1, 0.3)
        q = np.clip(q, (0, 0, 1), (200, 200, 59))
        if checker.segment_free(pts[-1], q):
            pts.append(q)
    return np.array(pts)


@pytest.mark.parametrize("cost", [LENGTH_ONLY, EnergyCost(), EnergyCost(w_turn=20.0)])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_prune_never_increases_cost(cost, seed):
    world = city_world()
    problem = PlanningProblem.create(world, (5, 100, 10), (190, 160, 10), cost, 2.0, 0.5)
    rng = np.random.default_rng(seed)
    path = random_free_walk(problem.checker, rng, (5, 100, 10))
    before = cost.cost(path)
    for f in (shortcut, tighten, prune):
        out = f(path, problem.checker, cost)
        assert cost.cost(out) <= before + 1e-9
        assert np.allclose(out[0], path[0]) and np.allclose(out[-1], path[-1])
        assert problem.checker.path_free(out)
        assert_path_safe(world, out, 2.5)


def test_tighten_slides_a_bend_down_a_vertical_edge():
    world = city_world()
    problem = PlanningProblem.create(world, (5, 100, 10), (190, 160, 10), LENGTH_ONLY, 1.0, 0.0)
    # around the tower's corner but 30 m too high: only moving the bend (not deleting it) helps
    path = np.array([[20.0, 150.0, 10.0], [39.0, 161.0, 40.0], [80.0, 170.0, 10.0]])
    assert problem.checker.path_free(path)
    out = tighten(path, problem.checker, LENGTH_ONLY)
    assert LENGTH_ONLY.cost(out) < LENGTH_ONLY.cost(path) - 5.0
