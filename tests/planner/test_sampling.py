"""The sampling planners of thesis chapter 5 on small fixed worlds.

Paths are verified by an independent check (shapely distances to the raw, uninflated footprints; not
the planners' collision checker), failures must name the budget that ran out, and a seed must fix the
result.
"""

import numpy as np
import pytest
import shapely
from scipy.spatial import cKDTree

from planner.cost import LENGTH_ONLY, EnergyCost
from planner.errors import NoPathError
from planner.geo import Origin
from planner.plan import plan, planner_names
from planner.problem import Budget, PlanningProblem
from planner.sampling import SAMPLING_PLANNERS, NearIndex, SamplingSettings
from planner.sampling.settings import gamma_lower_bound, near_radius
from planner.world import Bounds, Prism, World

ORIGIN = Origin(60.17, 24.94, 0.0)
MARGIN = 1.5          # drone radius + clearance used by every test here, metres
ALGORITHMS = sorted(SAMPLING_PLANNERS)
FAST = {"extra_after_first": 150, "max_samples": 20_000, "refine_rounds": 2}


def wall_world() -> World:
    """200 x 200 x 60: a wall with a gap at one end, a tall tower, and low blocks to fly over or around."""
    obstacles = [
        Prism.box(60, 0, 0, 70, 150, 60),            # reaches the ceiling: the way is round its north end
        Prism.box(120, 50, 0, 135, 200, 60),         # the second wall: round its south end
        Prism.box(20, 100, 0, 45, 130, 25),
        Prism.box(150, 20, 0, 170, 40, 30),
        Prism.polygon([(90, 160), (110, 150), (105, 185)], 0, 40),
    ]
    return World(ORIGIN, Bounds(0, 0, 0, 200, 200, 60), tuple(obstacles))


def flat_world() -> World:
    """A 2D-style world: every obstacle spans floor to ceiling (thesis 5.4.1 style)."""
    obstacles = [Prism.box(40, 0, 0, 50, 70, 20), Prism.box(40, 90, 0, 50, 200, 20),
                 Prism.box(100, 30, 0, 130, 200, 20), Prism.box(150, 0, 0, 160, 160, 20)]
    return World(ORIGIN, Bounds(0, 0, 0, 200, 200, 20), tuple(obstacles))


def violations(world: World, path: np.ndarray, margin: float, tol: float = 1e-3) -> list[str]:
    """Independent check: every piece of the path that is level with an obstacle (its height range
    widened by ``margin``) keeps at least ``margin - tol`` metres of horizontal distance from its raw
    footprint (shapely distance, round corners: weaker than the planners' mitred inflation, so a correct
    path always passes), and the path stays in the bounds."""
    out = []
    b = world.bounds
    lo, hi = np.array([b.xmin, b.ymin, b.zmin]), np.array([b.xmax, b.ymax, b.zmax])
    if np.any(path < lo - 1e-6) or np.any(path > hi + 1e-6):
        out.append("out of bounds")
    for k in range(len(path) - 1):
        a, c = path[k], path[k + 1]
        d = c - a
        for i, p in enumerate(world.obstacles):
            zlo = -np.inf if p.zmin <= b.zmin else p.zmin - margin + tol
            zhi = np.inf if p.zmax >= b.zmax else p.zmax + margin - tol
            if abs(d[2]) < 1e-12:
                if not zlo <= a[2] <= zhi:
                    continue
                t0, t1 = 0.0, 1.0
            else:
                ta, tb = (zlo - a[2]) / d[2], (zhi - a[2]) / d[2]
                t0, t1 = max(0.0, min(ta, tb)), min(1.0, max(ta, tb))
                if t0 > t1:
                    continue
            p0, p1 = a[:2] + t0 * d[:2], a[:2] + t1 * d[:2]
            piece = shapely.LineString([p0, p1]) if np.linalg.norm(p1 - p0) > 1e-12 else shapely.Point(p0)
            dist = p.shape.distance(piece)
            if dist < margin - tol:
                out.append(f"segment {k} passes {dist:.3f} m from obstacle {i}")
    return out


def problem(world: World, start, goal, cost=LENGTH_ONLY, **options) -> PlanningProblem:
    opts = {**FAST, **options}
    return PlanningProblem.create(world, start, goal, cost, clearance_m=1.0, drone_radius_m=0.5, **opts)


@pytest.fixture(scope="module")
def wall():
    return wall_world()


@pytest.mark.parametrize("name", ALGORITHMS)
def test_path_is_collision_free_by_an_independent_check(wall, name):
    start, goal = (5, 5, 10), (195, 195, 10)
    pr = problem(wall, start, goal, EnergyCost(), seed=7)
    r = SAMPLING_PLANNERS[name]().solve(pr, Budget(time_s=30))
    assert np.allclose(r.path[0], start) and np.allclose(r.path[-1], goal)
    assert violations(wall, r.path, MARGIN) == []
    assert not pr.checker.segment_free(start, goal)           # the straight line is blocked: real detour
    assert r.length > np.linalg.norm(np.subtract(goal, start))
    assert r.stats["tree_nodes"] >= 2 and r.stats["samples"] >= 1
    assert r.stats["peak_mem_mb"] is not None and r.stats["peak_mem_mb"] >= 0
    assert r.cost <= r.stats["raw_cost"] + 1e-6 or r.cost == pytest.approx(EnergyCost().cost(r.path))
    assert r.algorithm == name


@pytest.mark.parametrize("name", ["rrt", "birrt-star-ab", "ib-rrt-star"])
def test_two_dimensional_mode_stays_on_the_start_plane(name):
    world = flat_world()
    pr = problem(world, (10, 100, 10), (190, 190, 10), seed=3, dims=2)
    r = SAMPLING_PLANNERS[name]().solve(pr, Budget(time_s=30))
    assert np.allclose(r.path[:, 2], 10.0)
    assert violations(world, r.path, MARGIN) == []


@pytest.mark.parametrize("name", ALGORITHMS)
def test_same_seed_same_path_other_seed_other_tree(wall, name):
    start, goal = (5, 5, 10), (195, 195, 10)
    runs = [SAMPLING_PLANNERS[name]().solve(problem(wall, start, goal, seed=s, prune=False), Budget(time_s=30))
            for s in (11, 11, 12)]
    assert np.array_equal(runs[0].path, runs[1].path)
    assert runs[0].stats["samples"] == runs[1].stats["samples"]
    assert runs[0].stats["tree_nodes"] == runs[1].stats["tree_nodes"]
    assert not (np.array_equal(runs[0].path, runs[2].path)
                and runs[0].stats["tree_nodes"] == runs[2].stats["tree_nodes"])


def walled_in_goal_world() -> World:
    """The goal sits in a courtyard closed on four sides up to the ceiling: no path exists."""
    ring = [Prism.box(140, 140, 0, 180, 145, 60), Prism.box(140, 175, 0, 180, 180, 60),
            Prism.box(140, 140, 0, 145, 180, 60), Prism.box(175, 140, 0, 180, 180, 60)]
    return World(ORIGIN, Bounds(0, 0, 0, 200, 200, 60), tuple(ring))


@pytest.mark.parametrize("name", ALGORITHMS)
def test_sample_budget_runs_out_cleanly(name):
    pr = problem(walled_in_goal_world(), (10, 10, 10), (160, 160, 10), seed=1, max_samples=400)
    with pytest.raises(NoPathError, match="sample budget of 400 samples ran out") as exc:
        SAMPLING_PLANNERS[name]().solve(pr, Budget(time_s=30))
    assert exc.value.exit_code == 3
    assert exc.value.stats["samples"] == 400 and exc.value.stats["stop"] == "samples"
    assert exc.value.stats["tree_nodes"] >= 1


def test_time_and_node_budgets_run_out_cleanly():
    world = walled_in_goal_world()
    with pytest.raises(NoPathError, match=r"time limit of 0.2 s"):
        SAMPLING_PLANNERS["birrt-star-ab"]().solve(problem(world, (10, 10, 10), (160, 160, 10)), Budget(time_s=0.2))
    with pytest.raises(NoPathError, match="node budget of 50 tree nodes"):
        SAMPLING_PLANNERS["rrt-star"]().solve(problem(world, (10, 10, 10), (160, 160, 10), max_nodes=50),
                                              Budget(time_s=30))


@pytest.mark.parametrize("name", ["rrt-star", "ib-rrt-star", "rrt-star-ab", "birrt-star-ab"])
def test_table6_termination_x_plus_n_samples(wall, name):
    pr = problem(wall, (5, 5, 10), (195, 195, 10), seed=5, extra_after_first=120)
    r = SAMPLING_PLANNERS[name]().solve(pr, Budget(time_s=30))
    assert r.stats["stop"] == "converged"
    assert r.stats["samples"] - r.stats["first_path_sample"] == 120


def test_rrt_stops_at_its_first_path(wall):
    pr = problem(wall, (5, 5, 10), (195, 195, 10), seed=2, extra_after_first=None)   # RRT's own default: 0
    r = SAMPLING_PLANNERS["rrt"]().solve(pr, Budget(time_s=30))
    assert r.stats["samples"] == r.stats["first_path_sample"]


def test_every_planner_is_in_the_registry_and_takes_a_seed(wall):
    names = planner_names()
    for n in ["layered", "rrt", "rrt-star", "ib-rrt-star", "rrt-star-ab", "birrt-star-ab", "auto"]:
        assert n in names
    a = plan(wall, (5, 5, 10), (195, 195, 10), algorithm="birrt-star-ab", seed=4, clearance=1.0,
             drone_radius=0.5, **FAST)
    b = plan(wall, (5, 5, 10), (195, 195, 10), algorithm="birrt-star-ab", seed=4, clearance=1.0,
             drone_radius=0.5, **FAST)
    assert a.stats["seed"] == 4 and np.array_equal(a.path, b.path)
    assert violations(wall, a.path, MARGIN) == []


def test_settings_object_and_validation():
    s = SamplingSettings(seed=9, extra_after_first=100)
    assert s.with_(seed=10).seed == 10
    with pytest.raises(ValueError, match="dims"):
        SamplingSettings(dims=4)
    with pytest.raises(ValueError, match="extra_counts"):
        SamplingSettings(extra_counts="hours")


def test_radius_follows_eq_5_2_and_5_3():
    g = gamma_lower_bound(500.0 * 500.0, 2)
    assert g == pytest.approx((2 * 1.5) ** 0.5 * (500 * 500 / np.pi) ** 0.5)
    assert near_radius(200.0, 1, 2, 30.0) == 30.0                 # one vertex: eta
    assert near_radius(200.0, 10**6, 2, 30.0) == pytest.approx(200 * (np.log(1e6) / 1e6) ** 0.5)
    assert near_radius(1e6, 100, 3, 30.0) == 30.0                  # capped by eta


def test_near_index_matches_brute_force_across_rebuilds():
    rng = np.random.default_rng(0)
    pts = rng.uniform(0, 100, (3000, 3))
    idx = NearIndex(3, capacity=4, min_buffer=16, fraction=0.25)
    queries = rng.uniform(0, 100, (40, 3))
    for n, p in enumerate(pts, start=1):
        idx.add(p)
        if n in (1, 17, 500, 3000):
            ref = cKDTree(pts[:n])
            for q in queries:
                d, i = ref.query(q)
                assert idx.nearest(q)[1] == pytest.approx(d)
                assert sorted(idx.within(q, 12.0).tolist()) == sorted(ref.query_ball_point(q, 12.0))
    assert 1 < idx.rebuilds < 40                                     # batched, not per insertion


def test_the_independent_check_catches_what_it_should(wall):
    assert violations(wall, np.array([[5, 5, 10], [195, 195, 10]]), MARGIN)           # through both walls
    assert violations(wall, np.array([[59, 5, 10], [59, 145, 10]]), MARGIN)           # 1 m from a wall face
    assert violations(wall, np.array([[5, 5, 10], [5, 195, 10]]), MARGIN) == []
