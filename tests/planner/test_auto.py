"""``algorithm="auto"``: the layered graph first, BiRRT*-AB when the layered graph exceeds its budget."""

import numpy as np
import pytest
from test_sampling import MARGIN, ORIGIN, violations, wall_world, walled_in_goal_world

from planner.errors import NoPathError
from planner.layered import solve_layered
from planner.plan import plan
from planner.problem import Budget, PlanningProblem
from planner.world import Bounds, Prism, World

KW = {"clearance": 1.0, "drone_radius": 0.5}
FAST = {"extra_after_first": 150, "refine_rounds": 2}


def dense_world() -> World:
    """144 towers of 37 different heights on a 14 m grid, all tall enough to block the start's altitude:
    the layered graph has a plane per height and a grid line per tower side, so it needs many nodes."""
    obstacles = []
    for k in range(144):
        i, j = divmod(k, 12)
        x, y = 20 + 14 * i, 20 + 14 * j
        obstacles.append(Prism.box(x, y, 0, x + 6, y + 6, 32 + (7 * k) % 37))
    return World(ORIGIN, Bounds(0, 0, 0, 200, 200, 80), tuple(obstacles))


def big_world() -> World:
    """The thesis' 1500 x 1500 x 100 family with 1000 boxes (sides 5-20 m, heights 1-80 m)."""
    rng = np.random.default_rng(5)
    obstacles = []
    for _ in range(1000):
        x, y = rng.integers(25, 1460, 2)
        w, d = rng.integers(5, 21, 2)
        obstacles.append(Prism.box(float(x), float(y), 0, float(x + w), float(y + d), float(rng.integers(1, 81))))
    return World(ORIGIN, Bounds(0, 0, 0, 1500, 1500, 100), tuple(obstacles))


def test_auto_answers_with_the_layered_graph_when_it_fits():
    world = wall_world()
    r = plan(world, (5, 5, 10), (195, 195, 10), algorithm="auto", seed=1, **KW)
    assert r.algorithm == "layered"
    assert r.stats["requested"] == "auto" and r.stats["fallback_reason"] is None
    assert violations(world, r.path, MARGIN) == []


def test_node_budget_exceeded_falls_back_to_birrt_star_ab():
    world = dense_world()
    start, goal = (5, 5, 30), (195, 195, 30)
    # the world exceeds the budget: the layered graph alone gives up
    pr = PlanningProblem.create(world, start, goal, clearance_m=1.0, drone_radius_m=0.5)
    with pytest.raises(NoPathError, match="budget"):
        solve_layered(pr, Budget(time_s=30, max_expansions=10))
    r = plan(world, start, goal, algorithm="auto", seed=3, layered_max_expansions=10, **KW, **FAST)
    assert r.algorithm == "birrt-star-ab"
    assert r.stats["fallback_reason"] == "nodes"
    assert "expansion budget" in r.stats["fallback_detail"]
    assert r.stats["tree_nodes"] >= 2 and r.stats["seed"] == 3
    assert violations(world, r.path, MARGIN) == []


def test_memory_budget_exceeded_falls_back_with_reason_memory():
    world = dense_world()
    r = plan(world, (5, 5, 30), (195, 195, 30), algorithm="auto", seed=4, layered_max_mem_mb=0.02, **KW, **FAST)
    assert r.algorithm == "birrt-star-ab" and r.stats["fallback_reason"] == "memory"
    assert violations(world, r.path, MARGIN) == []


def test_deadline_exceeded_falls_back_with_reason_deadline():
    world = big_world()
    r = plan(world, (1, 1, 10), (1499, 1499, 10), algorithm="auto", seed=2, layered_time_share=0.005,
             budget=Budget(time_s=20), **KW, **FAST)
    assert r.algorithm == "birrt-star-ab" and r.stats["fallback_reason"] == "deadline"
    assert r.stats["layered_time_s"] < r.stats["time_s"]
    assert violations(world, r.path, MARGIN) == []


def test_a_proven_no_path_is_not_retried_by_sampling():
    with pytest.raises(NoPathError) as exc:
        plan(walled_in_goal_world(), (10, 10, 10), (160, 160, 10), algorithm="auto", **KW)
    assert "budget" not in str(exc.value)
