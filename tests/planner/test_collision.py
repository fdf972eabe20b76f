"""The collision checker against hand-made cases and an independent brute-force oracle."""

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

from planner.collision import CollisionChecker
from planner.geo import Origin
from planner.world import Bounds, Prism, World

ORIGIN = Origin(60.0, 25.0, 0.0)


def make_world(prisms, bounds=(0, 0, 0, 100, 100, 50), no_fly=()):
    return World(ORIGIN, Bounds(*bounds), tuple(prisms), tuple(no_fly))


BOX = Prism.box(40, 40, 0, 60, 60, 30)
L_SHAPE = Prism.polygon([(10, 10), (40, 10), (40, 20), (20, 20), (20, 40), (10, 40)], 0, 30)


def test_box_hits_and_misses():
    c = CollisionChecker(make_world([BOX]))
    assert not c.segment_free((0, 50, 10), (100, 50, 10))          # straight through
    assert c.segment_free((0, 50, 35), (100, 50, 35))              # over the top
    assert c.segment_free((0, 50, 30), (100, 50, 30))              # along the top face: touching
    assert c.segment_free((40, 0, 10), (40, 100, 10))              # along a side face
    assert not c.segment_free((40, 40, 10), (60, 60, 10))          # corner to corner through the inside
    assert c.segment_free((39, 61, 10), (41, 59 + 2, 10))          # passes beside a corner
    assert not c.point_free((50, 50, 29))
    assert c.point_free((50, 50, 31))


def test_corner_graze_that_sampling_misses():
    # clips the box corner (40, 40) by 1 mm over 0.002 m: a 1 m sampled check misses it
    c = CollisionChecker(make_world([BOX]))
    assert not c.segment_free((0, 80.001, 10), (80.001, 0, 10))
    assert c.segment_free((0, 79.999, 10), (79.999, 0, 10))


def test_floor_prism_is_closed_and_ceiling_prism_cannot_be_overflown():
    low = make_world([Prism.box(40, 40, 0, 60, 60, 30)])
    c = CollisionChecker(low)
    assert not c.segment_free((0, 50, 0), (100, 50, 0))            # no slipping along z = 0 under it
    tall = make_world([Prism.box(40, 0, 0, 60, 100, 50)])
    c = CollisionChecker(tall)
    assert not c.segment_free((0, 50, 50), (100, 50, 50))          # along the ceiling: blocked
    bridge = make_world([Prism.box(40, 0, 20, 60, 100, 30)])
    c = CollisionChecker(bridge)
    assert c.segment_free((0, 50, 10), (100, 50, 10))              # under a bridge
    assert c.segment_free((0, 50, 20), (100, 50, 20))              # touching its underside
    assert not c.segment_free((0, 50, 25), (100, 50, 25))


def test_out_of_bounds():
    c = CollisionChecker(make_world([]))
    assert not c.point_free((-1, 5, 5))
    assert not c.segment_free((5, 5, 5), (5, 5, 51))
    assert c.segment_free((0, 0, 0), (100, 100, 50))


def test_non_convex_polygon_notch_and_vertical_segments():
    c = CollisionChecker(make_world([L_SHAPE]))
    assert c.segment_free((30, 30, 5), (35, 35, 5))                # in the notch
    assert c.segment_free((20, 40, 5), (40, 20, 5))                # across the notch between two corners
    assert not c.segment_free((15, 35, 5), (35, 15, 5))            # through both arms
    assert not c.segment_free((12, 12, 40), (12, 12, 10))          # vertical, into the top
    assert c.segment_free((30, 30, 40), (30, 30, 0))               # vertical in the notch
    assert c.segment_free((10, 40, 5), (20, 40, 5))                # along an edge


def test_no_fly_zones_are_avoided():
    nf = Prism.polygon([(70, 70), (90, 70), (90, 90)], 0, 1000)
    c = CollisionChecker(make_world([], no_fly=[nf]))
    assert not c.segment_free((85, 60, 40), (85, 95, 40))


def oracle_segment_free(world, a, b, step=0.01):
    """Independent check: dense samples tested with shapely against the prisms (no broad phase)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = max(2, int(np.linalg.norm(b - a) / step) + 1)
    ts = np.linspace(0, 1, n)
    pts = a + ts[:, None] * (b - a)
    for p in world.prisms:
        poly = Polygon(p.footprint).buffer(-1e-4)
        zlo = -np.inf if p.zmin <= world.bounds.zmin else p.zmin + 1e-4
        zhi = np.inf if p.zmax >= world.bounds.zmax else p.zmax - 1e-4
        inz = (pts[:, 2] > zlo) & (pts[:, 2] < zhi)
        if inz.any() and shapely.contains_xy(poly, pts[inz, 0], pts[inz, 1]).any():
            return False
    return True


def test_random_segments_agree_with_oracle():
    rng = np.random.default_rng(7)
    prisms = [BOX, L_SHAPE, Prism.circular(75, 25, 8, 5, 25), Prism.box(70, 60, 10, 90, 80, 50)]
    world = make_world(prisms)
    c = CollisionChecker(world)
    A = rng.uniform((0, 0, 0), (100, 100, 50), size=(300, 3))
    B = A + rng.normal(scale=25, size=(300, 3))
    B = np.clip(B, (0, 0, 0), (100, 100, 50))
    got = c.segments_free(A, B)
    # away from the grazing band the sampled oracle is reliable
    agree = [got[i] == oracle_segment_free(world, A[i], B[i]) for i in range(len(A))]
    assert np.mean(agree) == 1.0
    assert 0 < got.sum() < len(got)
    assert c.stats.segment_queries == 300 and c.stats.obstacles_tested > 0
    singles = np.array([c.segment_free(A[i], B[i]) for i in range(len(A))])
    assert np.array_equal(singles, got)


def test_inflated_world_keeps_clearance():
    world = make_world([BOX])
    c = CollisionChecker(world.inflated(2.0))
    assert not c.segment_free((0, 61.5, 10), (100, 61.5, 10))
    assert c.segment_free((0, 62.0, 10), (100, 62.0, 10))
    assert Point(50, 62).distance(Polygon(BOX.footprint)) == pytest.approx(2.0)


def _geos_segments_free(c, A, B):
    """The checker's GEOS path alone (STRtree broad phase, GEOS intersects), as before the compiled one."""
    free = c._in_bounds(A) & c._in_bounds(B)
    qi, oj = c._candidates(A, B, np.nonzero(free)[0])
    if len(qi):
        free[qi[c._narrow(A[qi], B[qi], oj)]] = False
    return free


def test_compiled_test_agrees_with_geos_on_grazing_segments():
    # touching walls (closed contacts), an L, a circle, a box at the bound; zero clearance puts the
    # corner-to-corner segments exactly on faces and through vertices
    prisms = [BOX, L_SHAPE, Prism.circular(75, 25, 8, 5, 25), Prism.box(60, 40, 0, 70, 60, 20),
              Prism.box(90, 0, 0, 100, 20, 50)]
    c = CollisionChecker(make_world(prisms))
    corners = np.concatenate([np.column_stack([p.footprint, np.full(len(p.footprint), z)])
                              for p in prisms for z in (5.0, 20.0, 30.0)])
    rng = np.random.default_rng(3)
    i, j = rng.integers(0, len(corners), (2, 3000))
    A = np.vstack([corners[i], rng.uniform((0, 0, 0), (100, 100, 50), size=(3000, 3))])
    B = np.vstack([corners[j], rng.uniform((0, 0, 0), (100, 100, 50), size=(3000, 3))])
    got = c.segments_free(A, B)
    assert np.array_equal(got, _geos_segments_free(c, A, B))
    assert 0 < got.sum() < len(got)
    ext = CollisionChecker(make_world(prisms[:3])).extended(c.world)
    assert np.array_equal(ext.segments_free(A, B), got)
    assert np.array_equal(ext.points_free(A), c.points_free(A))
