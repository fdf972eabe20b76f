"""The roadmap planner: the graph built once and cached (disk and process), proofs of "no path", closed
sides at zero clearance, and every planner's path through the exact checker and an independent oracle."""

import time
import warnings
import zipfile

import numpy as np
import pytest
from path_oracle import assert_path_safe
from planner_fixtures import city_world, make_world, walled_goal_world

from planner import LENGTH_ONLY, NoPathError, World, plan
from planner.collision import CollisionChecker
from planner.plan import planner_names
from planner.problem import PlanningProblem
from planner.roadmap import RoadmapCacheWarning, cache_path, clear, context
from planner.world import Prism

KW = {"clearance": 1.0, "drone_radius": 0.5}


@pytest.fixture
def city_file(tmp_path):
    p = tmp_path / "city.json"
    city_world().save(p)
    return p


def test_one_roadmap_per_world_in_the_process(city):
    a = plan(city, (5, 100, 10), (190, 160, 10), algorithm="roadmap", **KW)
    b = plan(city, (5, 60, 10), (190, 100, 10), algorithm="roadmap", **KW)
    ctx = context(city, KW["clearance"], KW["drone_radius"])
    assert ctx.roadmap is context(city, 1.0, 0.5).roadmap          # the same object, not rebuilt
    assert a.stats["roadmap"]["vertices"] > 0 and b.algorithm == "roadmap"
    other = context(city, 2.0, 0.5)                                 # other margins: another roadmap
    assert other.checker is not ctx.checker


def test_disk_cache_is_reused_and_a_changed_world_rebuilds(city_file):
    clear()
    w = World.load(city_file)
    r = plan(w, (5, 100, 10), (190, 160, 10), algorithm="roadmap", **KW)
    path = cache_path(w, context(w, 1.0, 0.5).settings)
    assert path.exists() and r.stats["roadmap"]["loaded_from"] is None
    clear()
    w2 = World.load(city_file)
    r2 = plan(w2, (5, 100, 10), (190, 160, 10), algorithm="roadmap", **KW)
    assert r2.stats["roadmap"]["loaded_from"] == str(path)
    assert np.array_equal(r.path, r2.path)
    # the world changes on disk: the cache file no longer matches its digest and is rebuilt
    changed = World(w.origin, w.bounds, w.obstacles + (Prism.box(80, 170, 0, 95, 185, 50, id="new"),))
    changed.save(city_file)
    clear()
    w3 = World.load(city_file)
    r3 = plan(w3, (5, 100, 10), (190, 160, 10), algorithm="roadmap", **KW)
    assert r3.stats["roadmap"]["loaded_from"] is None
    assert r3.stats["roadmap"]["vertices"] != r.stats["roadmap"]["vertices"]


def test_the_cache_file_keeps_the_components_and_a_load_labels_nothing(city_file):
    """The components' labels are stored with the graph (cache format 2): the loaded ones are those of a
    fresh labelling of the loaded graph, so a load needs no graph pass (nor scipy.sparse)."""
    from planner.roadmap.adjacency import _components

    clear()
    w = World.load(city_file)
    built = context(w, 1.0, 0.5).roadmap
    clear()
    w2 = World.load(city_file)
    ctx = context(w2, 1.0, 0.5)
    loaded = ctx.roadmap
    assert ctx.loaded_from == str(cache_path(w2, ctx.settings))
    with np.load(ctx.loaded_from) as z:
        assert "comp" in z.files
    assert loaded.comp.dtype == np.int32
    assert np.array_equal(loaded.comp, built.comp)
    assert np.array_equal(loaded.comp, _components(loaded.indptr, loaded.indices, len(loaded.V)))


def test_nearest_vertices_by_scan_are_the_k_d_tree_s(city, monkeypatch):
    """A plane's nearest vertices by the scan (small planes) and by the k-d tree (planes above
    NEAREST_SCAN_MAX) are the same, up to ties at the last distance."""
    import planner.roadmap.build as build

    r = context(city, 1.0, 0.5, disk=False).roadmap
    rng = np.random.default_rng(4)
    b = city.bounds
    asked = 0
    for q in range(len(r.heights)):
        for p in rng.uniform([b.xmin, b.ymin], [b.xmax, b.ymax], size=(20, 2)):
            for count in (1, 5, 24):
                monkeypatch.setattr(build, "NEAREST_SCAN_MAX", 10**9)
                scanned = r.nearest(q, p, count)
                monkeypatch.setattr(build, "NEAREST_SCAN_MAX", 0)
                treed = r.nearest(q, p, count)
                assert len(scanned) == len(treed) == min(count, len(r.plane_ids(q)))
                d = np.hypot(*(r.V[:, :2] - p).T)
                assert np.allclose(np.sort(d[scanned]), np.sort(d[treed]))
                assert np.all(r.layer[scanned] == q)
                asked += 1
    assert asked == len(r.heights) * 60


def test_the_corner_rings_are_each_footprint_s_hull():
    """The corner table's rings, hulled in one vectorised call, are what footprint_hull gives one prism at
    a time (same corners, same order): boxes as they are, an L-shape without its reflex corner."""
    from planner.layered_graph import footprint_hull
    from planner.roadmap.build import _rings

    prisms = [Prism.box(0, 0, 0, 10, 10, 20),
              Prism.polygon([[20, 0], [40, 0], [40, 10], [30, 10], [30, 30], [20, 30]], 0, 25, id="L"),
              Prism.polygon([[50, 0], [60, 5], [52, 12]], 0, 15),
              Prism.polygon([[70, 0], [80, 0], [80, 10], [75, 4], [70, 10]], 0, 30)]
    rings = _rings(prisms)
    expected = [p.footprint if p.is_box else footprint_hull(p.footprint) for p in prisms]
    assert len(rings) == len(expected) == 4
    for got, want in zip(rings, expected, strict=True):
        assert np.array_equal(got, want)
    assert len(rings[1]) == 5 and [30, 10] not in rings[1].tolist()


@pytest.mark.parametrize("damage", ["garbage", "flipped", "truncated"])
def test_a_corrupt_cache_file_is_rebuilt_with_a_warning(city_file, damage):
    clear()
    w = World.load(city_file)
    good = plan(w, (5, 100, 10), (190, 160, 10), algorithm="roadmap", **KW)
    path = cache_path(w, context(w, 1.0, 0.5).settings)
    data = bytearray(path.read_bytes())
    if damage == "garbage":
        data = bytearray(b"not a zip file at all")
    elif damage == "flipped":                 # one byte in the vertex array: CRC or checksum catches it
        with zipfile.ZipFile(path) as z:
            off = z.getinfo("V.npy").header_offset
        data[off + 200] ^= 0xFF
    else:
        data = data[: len(data) // 2]
    path.write_bytes(bytes(data))
    clear()
    with pytest.warns(RoadmapCacheWarning, match="unusable"):
        again = plan(World.load(city_file), (5, 100, 10), (190, 160, 10), algorithm="roadmap", **KW)
    assert again.stats["roadmap"]["loaded_from"] is None
    assert np.array_equal(good.path, again.path)
    clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # the rebuilt file is good again
        third = plan(World.load(city_file), (5, 100, 10), (190, 160, 10), algorithm="roadmap", **KW)
    assert third.stats["roadmap"]["loaded_from"] == str(path)


@pytest.mark.parametrize("algorithm", ["auto", "roadmap", "layered", "birrt-star-ab"])
def test_walled_goal_is_proven_unreachable_at_once_naming_the_walls(algorithm):
    w = walled_goal_world(size=3000.0)
    t = time.perf_counter()
    with pytest.raises(NoPathError, match=r"goal \(150, 150, 10\) is enclosed by obstacles\[0\] \(id 's'\), "
                                          r"obstacles\[1\] \(id 'n'\), obstacles\[2\] \(id 'w'\), "
                                          r"obstacles\[3\] \(id 'e'\)") as e:
        plan(w, (10, 10, 10), (150, 150, 10), algorithm=algorithm, **KW)
    assert e.value.exit_code == 3
    assert time.perf_counter() - t < 30         # bounded; the speed itself is bench/planner.py's figure


def test_start_inside_an_obstacle_and_goal_above_the_ceiling_are_proofs(city):
    with pytest.raises(NoPathError, match=r"goal \(115, 60, 10\) is inside obstacle obstacles\[1\] "
                                          r"\(id 'low'\)") as e:
        plan(city, (5, 100, 10), (115, 60, 10), **KW)
    assert e.value.exit_code == 3
    with pytest.raises(NoPathError, match=r"goal \(190, 160, 75\) is above the ceiling") as e:
        plan(city, (5, 100, 10), (190, 160, 75), **KW)
    assert e.value.exit_code == 3


def test_a_gap_in_the_wall_is_not_a_proof():
    w = walled_goal_world(gap=10.0)
    r = plan(w, (10, 10, 10), (150, 150, 10), cost=LENGTH_ONLY, **KW)
    assert_path_safe(w, r.path, 1.5, (10, 10, 10), (150, 150, 10))
    assert r.path[:, 0].max() > 176            # through the gap in the east wall


def _corridor_world():
    """Walls from the west bound and from the east bound alternately, touching it, up to the ceiling."""
    walls = [Prism.box(0, 40, 0, 160, 44, 50, id="w1"), Prism.box(40, 90, 0, 200, 94, 50, id="w2"),
             Prism.box(0, 140, 0, 160, 144, 50, id="w3")]
    return make_world(walls, bounds=(0, 0, 0, 200, 200, 50))


def test_walls_touching_the_bounds_close_that_side_at_zero_clearance():
    w = _corridor_world()
    c = CollisionChecker(w)                     # zero clearance, zero radius: the raw walls
    assert not c.segment_free((0, 10, 10), (0, 190, 10))          # along the west bound past w1
    assert not c.segment_free((200, 80, 10), (200, 100, 10))      # along the east bound past w2
    assert c.segment_free((0, 10, 10), (0, 40, 10))               # up to the wall's corner is free
    for algorithm in ("auto", "roadmap", "layered"):
        r = plan(w, (100, 10, 10), (100, 190, 10), algorithm=algorithm, cost=LENGTH_ONLY, clearance=0.0,
                 drone_radius=0.0)
        p = r.path
        # the serpentine: round the east end of w1, the west end of w2, the east end of w3
        assert p[:, 0].max() >= 160 - 1e-6 and p[:, 0].min() <= 40 + 1e-6, algorithm
        assert not np.any((np.abs(p[:, 0]) < 1e-6) | (np.abs(p[:, 0] - 200) < 1e-6)), algorithm
        assert CollisionChecker(w).path_free(p)


def test_abutting_walls_leave_no_slit_at_zero_clearance():
    # four walls meeting at their ends enclose the goal: the seams are closed, which the proof relies on
    walls = [Prism.box(120, 120, 0, 180, 122, 60, id="s"), Prism.box(120, 178, 0, 180, 180, 60, id="n"),
             Prism.box(120, 122, 0, 122, 178, 60, id="w"), Prism.box(178, 122, 0, 180, 178, 60, id="e")]
    w = make_world(walls)
    assert not CollisionChecker(w).segment_free((121, 110, 10), (121, 130, 10))   # through the seam
    with pytest.raises(NoPathError, match="enclosed by"):
        plan(w, (10, 10, 10), (150, 150, 10), clearance=0.0, drone_radius=0.0)


@pytest.mark.parametrize("algorithm", planner_names())
def test_every_planners_path_passes_the_exact_checker(city, algorithm):
    start, goal = (5, 100, 10), (190, 160, 10)
    r = plan(city, start, goal, algorithm=algorithm, seed=1, extra_after_first=100, refine_rounds=2,
             max_samples=20_000, **KW)
    problem = PlanningProblem.create(city, start, goal, clearance_m=1.0, drone_radius_m=0.5)
    assert CollisionChecker(problem.inflated_world).path_free(r.path), algorithm
    assert_path_safe(city, r.path, 1.5, start, goal)


def test_compiled_build_tests_agree_with_the_checker():
    # the roadmap's numba slab tests over a grid must answer exactly what the checker answers
    from planner.environments import thesis_boxes
    from planner.roadmap import free3, level_free

    for world in (thesis_boxes(300, size=600.0, seed=3).world.inflated(1.0), city_world().inflated(1.0),
                  _corridor_world()):
        c = CollisionChecker(world)
        b, rng, n = c.bounds, np.random.default_rng(5), 3000
        lo, hi = np.array([b.xmin, b.ymin, b.zmin]), np.array([b.xmax, b.ymax, b.zmax])
        A = rng.uniform(lo, hi, (n, 3))
        B = np.clip(A + rng.normal(0, 40, (n, 3)), lo, hi)
        B[:300, :2] = A[:300, :2]                          # vertical
        assert np.array_equal(free3(c, A, B), c.segments_free(A, B))
        for h in (5.0, 20.0, 40.0):
            P = np.vstack([A, B])
            P[:, 2] = h
            E = np.column_stack([np.arange(n), np.arange(n, 2 * n)])
            blocking = (c._zlo <= h) & (h <= c._zhi)
            assert np.array_equal(level_free(c, blocking, P, E), c.segments_free(P[:n], P[n:]))


def test_a_new_no_fly_zone_derives_the_roadmap_instead_of_rebuilding(city):
    from dataclasses import replace

    from planner.roadmap.adjacency import _edges_of  # white-box: the derived graph equals a rebuilt one

    start, goal = (5, 100, 10), (190, 100, 10)
    plan(city, start, goal, algorithm="roadmap", **KW)
    zone = Prism.polygon([(150, 95), (165, 95), (165, 110), (150, 110)], 0, 1000, id="new")
    grown = replace(city, no_fly=city.no_fly + (zone,))      # what the dispatcher's add_no_fly does
    r = plan(grown, start, goal, algorithm="roadmap", **KW)
    assert r.stats["roadmap"]["loaded_from"] == "derived"
    assert_path_safe(grown, r.path, 1.5, start, goal)
    ctx = context(grown, 1.0, 0.5)
    E = _edges_of(ctx.roadmap.indptr, ctx.roadmap.indices)
    assert ctx.checker.segments_free(ctx.roadmap.V[E[:, 0]], ctx.roadmap.V[E[:, 1]]).all()
    assert not CollisionChecker(ctx.checker.world).segment_free((140, 102, 10), (170, 102, 10))


def test_a_zone_that_cuts_the_derived_roadmap_is_a_miss_not_a_path(city):
    """A derived roadmap keeps the old component labels joined by its new edges (coarse: a zone may cut
    a component in two without a new label); a query across the cut is searched and misses."""
    from dataclasses import replace

    from planner import EnergyCost
    from planner.roadmap import RoadmapMiss
    from planner.roadmap.search import query

    b = city.bounds
    ctx = context(city, 1.0, 0.5, disk=False)
    before = ctx.roadmap
    # a zone across the whole world below the top plane's height: the roadmap's planes are cut in two
    top = float(before.heights.max())
    wall = Prism.polygon([(100, b.ymin - 5), (104, b.ymin - 5), (104, b.ymax + 5), (100, b.ymax + 5)], 0,
                         top + 1.0, id="cut")
    grown = replace(city, no_fly=city.no_fly + (wall,))
    grown_ctx = context(grown, 1.0, 0.5, disk=False)
    derived = grown_ctx.roadmap
    assert grown_ctx.loaded_from == "derived"
    west = np.nonzero(derived.V[:, 0] < 95)[0]
    east = np.nonzero(derived.V[:, 0] > 110)[0]
    assert len(west) and len(east)
    assert np.intersect1d(derived.comp[west], derived.comp[east]).size      # coarse: one label across
    with pytest.raises(RoadmapMiss, match="different components"):      # searched, not found
        query(derived, np.array([20.0, 100.0, 10.0]), np.array([190.0, 100.0, 10.0]), EnergyCost(),
              time.perf_counter() + 30)


@pytest.fixture(scope="module")
def five_heights():
    from planner.environments import thesis_boxes

    return thesis_boxes(1000, seed=0, five_heights=True)


THESIS_KW = {"cost": LENGTH_ONLY, "clearance": 0.0, "drone_radius": 0.0, "roadmap_cache": False}


def test_any_angle_search_keeps_a_thesis_world_within_the_gap_target(five_heights):
    """Issue 25 item 2: on the five-height thesis world (1,000 boxes, no margins, length only) the plain
    A* chose the corridor whose zig-zag over the roadmap's edges was cheaper and pruned to 0.237 % over
    the visibility-graph reference; with Lazy Theta* beside it the roadmap stays within 0.2 % (the
    early answer within the bound is off here: it is the search that is under test)."""
    from planner.reference import reference_path

    env = five_heights
    r = plan(env.world, env.start, env.goal, algorithm="roadmap", bound_gap=0.0, **THESIS_KW)
    plain = plan(env.world, env.start, env.goal, algorithm="roadmap", bound_gap=0.0, any_angle=(False,),
                 **THESIS_KW)
    problem = PlanningProblem.create(env.world, env.start, env.goal, LENGTH_ONLY, 0.0, 0.0)
    ref = reference_path(problem, upper_bound=r.cost, time_limit_s=120)
    assert r.cost <= plain.cost
    assert 100 * (r.cost / ref.cost - 1) <= 0.2
    assert_path_safe(env.world, r.path, 0.0)


def test_a_first_answer_within_the_bound_ends_the_query(five_heights):
    """Issue 25 item 1: a first answer within ``bound_gap`` of the straight segment's cost (a lower
    bound) is returned after the search that found it: fewer expansions, a cost within the bound."""
    env = five_heights
    straight = float(np.linalg.norm(np.subtract(env.goal, env.start)))
    fast = plan(env.world, env.start, env.goal, algorithm="roadmap", **THESIS_KW)
    full = plan(env.world, env.start, env.goal, algorithm="roadmap", bound_gap=0.0, **THESIS_KW)
    assert fast.stats.get("within_bound") and "within_bound" not in full.stats
    assert fast.stats["expanded"] < full.stats["expanded"]
    assert full.cost <= fast.cost <= straight * 1.002
    assert_path_safe(env.world, fast.path, 0.0)
