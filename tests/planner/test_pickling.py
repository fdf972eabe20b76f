"""Pickled copies of a world, its collision checker, enclosure proof and roadmap context answer every
query as the originals do (they are packed as arrays and WKB blobs and rebuilt on load: the prisms,
the shapes and the STRtrees)."""

from __future__ import annotations

import pickle
from dataclasses import replace

import numpy as np
import pytest
from planner_fixtures import city_world, make_world, walled_goal_world

from planner import World, plan, roadmap
from planner.citygen import generate_city
from planner.citygen_files import city_world_dict
from planner.collision import CollisionChecker
from planner.reachability import Enclosures
from planner.world import Prism


def _copy(obj):
    return pickle.loads(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))


@pytest.fixture(scope="module")
def town() -> World:
    """A generated district: polygon footprints, abutting buildings (closed contacts), no-fly zones."""
    return World.from_dict(city_world_dict(generate_city(120, 3)))


def _segments(world: World, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random segments inside the bounds (metres), half of them level, some short."""
    rng = np.random.default_rng(seed)
    b = world.bounds
    lo, hi = np.array([b.xmin, b.ymin, b.zmin]), np.array([b.xmax, b.ymax, b.zmax])
    A = lo + rng.random((n, 3)) * (hi - lo)
    B = np.where(rng.random((n, 1)) < 0.2, A + rng.normal(0, 15, (n, 3)), lo + rng.random((n, 3)) * (hi - lo))
    B = np.clip(B, lo, hi)
    B[: n // 2, 2] = A[: n // 2, 2]
    return A, B


def test_a_world_comes_back_equal_with_its_kinds_ids_tags_and_circles():
    w = make_world([Prism.box(10, 10, 0, 30, 40, 25, id="b"),
                    Prism.polygon([(50, 50), (90, 55), (70, 95)], 5.0, 40.0, tags={"name": "x"}),
                    Prism.circular(150, 150, 12, 0, 60, id="c")],
                   no_fly=[Prism.circular(20, 150, 10, 0, 1000, id="nfz")])
    w = replace(w, source="here.json")
    c = _copy(w)
    assert c == w and c.to_dict() == w.to_dict() and c.source == "here.json"
    for p, q in zip(c.prisms, w.prisms, strict=True):
        assert (p.kind, p.id, p.circle, p.tags, type(p.zmin), type(p.zmax)) == (
            q.kind, q.id, q.circle, q.tags, float, float)
        assert p.footprint.dtype == np.float64 and np.array_equal(p.footprint, q.footprint)
    assert c.prisms[1].tags is not w.prisms[1].tags
    assert _copy(make_world()) == make_world()


def test_prisms_that_do_not_fit_the_packed_form_are_pickled_as_they_are():
    odd = Prism(np.array([[0, 0], [10, 0], [10, 10]]), 0, 20)   # int footprint and heights
    w = make_world([odd, Prism.box(50, 50, 0, 60, 60, 10)])
    c = _copy(w)
    assert c == w and c.obstacles[0].footprint.dtype == odd.footprint.dtype and type(c.obstacles[0].zmax) is int


def _abutting() -> World:
    """Closed contacts (no inflation): two boxes sharing a wall, an L touching one, a box on the bounds."""
    return make_world([Prism.box(40, 40, 0, 70, 80, 30), Prism.box(70, 40, 0, 100, 80, 45),
                       Prism.polygon([(100, 60), (130, 60), (130, 120), (115, 120), (115, 75), (100, 75)], 0, 40),
                       Prism.box(0, 150, 0, 30, 180, 20)])


@pytest.mark.parametrize("name", ["town", "city", "walled", "abutting"])
def test_a_checker_copy_gives_the_same_answers(name, town):
    world = {"town": town.inflated(2.5), "city": city_world().inflated(2.5), "walled": walled_goal_world(),
             "abutting": _abutting()}[name]
    c = CollisionChecker(world)
    assert name != "abutting" or c.closed_contacts == 4
    k = _copy(c)
    assert k.prisms == world.prisms and all(p is q for p, q in zip(k.prisms, k.world.prisms, strict=True))
    assert k.closed_contacts == c.closed_contacts and k._contacts == c._contacts
    assert all(a.equals_exact(b, 0.0) and a.geom_type == b.geom_type for a, b in zip(k._shapes, c._shapes, strict=True))
    A, B = _segments(world, 3000, 7)
    assert np.array_equal(k.segments_free(A, B), c.segments_free(A, B))
    assert np.array_equal(k.points_free(A), c.points_free(A))
    for a, b in zip(A[:200], B[:200], strict=True):
        assert k.blocking(a, b) == c.blocking(a, b)
        assert k.containing(a) == c.containing(a)
    b = world.bounds
    assert np.array_equal(k.prisms_near(b.xmin, b.ymin, (b.xmin + b.xmax) / 2, b.ymax),
                          c.prisms_near(b.xmin, b.ymin, (b.xmin + b.xmax) / 2, b.ymax))


def test_a_checker_of_an_empty_world_round_trips():
    k = _copy(CollisionChecker(make_world()))
    assert k._tree is None and k.segment_free((1, 1, 1), (150, 150, 30)) and not k.point_free((-1, 0, 0))


def test_a_checker_copy_extends_with_a_new_zone_as_a_fresh_checker_does(town):
    copy = _copy(CollisionChecker(town.inflated(2.5)))
    b = town.bounds
    cx, cy = (b.xmin + b.xmax) / 2, (b.ymin + b.ymax) / 2
    zone = Prism.circular(cx, cy, 60.0, 0, 1000, id="new")
    grown = replace(copy.world, no_fly=copy.world.no_fly + (zone,))
    ext, fresh = copy.extended(grown), CollisionChecker(grown)
    A, B = _segments(town, 2000, 11)
    assert np.array_equal(ext.segments_free(A, B), fresh.segments_free(A, B))


def test_an_enclosure_proof_copy_gives_the_same_proofs():
    e = Enclosures(CollisionChecker(walled_goal_world().inflated(2.5)))
    k = _copy(e)
    assert len(k._faces) == len(e._faces) > 1
    for start, goal in (((20, 20, 10), (150, 150, 10)), ((20, 20, 10), (190, 20, 10)), ((150, 150, 5), (20, 20, 5))):
        assert k.proof(start, goal) == e.proof(start, goal)


def test_a_roadmap_context_copy_plans_the_same_legs(town):
    roadmap.clear()
    ctx = roadmap.context(town, 2.0, 0.5)
    ctx.enclosures  # noqa: B018 - shipped built, as fleet.leg_matrix_context does
    ctx.roadmap.add_layer(30.0)
    b = town.bounds
    legs = [((b.xmin + 5, b.ymin + 5, 30.0), (b.xmax - 5, b.ymax - 5, 30.0)),
            ((b.xmax - 5, b.ymin + 5, 30.0), (b.xmin + 5, b.ymax - 5, 30.0))]
    here = [plan(town, a, g, algorithm="roadmap").path for a, g in legs]
    copy = _copy(ctx)
    assert copy.world is not town and copy.checker.world is not ctx.checker.world
    roadmap.adopt(copy)
    assert roadmap.context(copy.world, 2.0, 0.5) is copy
    there = [plan(copy.world, a, g, algorithm="roadmap").path for a, g in legs]
    assert all(np.array_equal(p, q) for p, q in zip(here, there, strict=True))
    assert copy.roadmap.n_vertices == ctx.roadmap.n_vertices
    roadmap.clear()
