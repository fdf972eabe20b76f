"""The leg matrix's shared planning context: built once here with the legs' planes, carried with the leg
source in one pickle, registered on the other side so that the copy plans on it and builds nothing."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest

from fleet import PathLegs, needed_legs, plan_legs, world_instance
from fleet.leg_matrix import plan_chunk
from fleet.leg_matrix_context import SharedLegs, leg_heights, prepare
from planner import World, roadmap
from planner.citygen import generate_city
from planner.citygen_files import city_world_dict
from planner.roadmap import LAYER_SNAP_M
from skyrelay.study import crop


@pytest.fixture(scope="module")
def world_and_pairs():
    world = crop(World.from_dict(city_world_dict(generate_city(150, 1))), [-450, -450, 450, 450])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        inst = world_instance(world, None, 250, 4, 1, 0, altitude_m=30)
    # legs at two heights: the stations lifted to 30 m, and one station 7 m above the ground lifted to 37 m
    pairs = needed_legs(inst)[:12]
    a = pairs[1][0]
    pairs.append((a, (a[0] + 40.0, a[1] + 25.0, 37.0)))
    return world, pairs


def test_prepare_adds_the_legs_planes_once_and_plan_uses_that_context(world_and_pairs):
    world, pairs = world_and_pairs
    source = PathLegs(world, 10.0, 30.0)
    assert leg_heights(source, pairs) == [30.0, 37.0]
    ctx = prepare(source, pairs)
    heights = ctx.roadmap.heights
    for h in (30.0, 37.0):
        assert np.min(np.abs(heights - h)) <= LAYER_SNAP_M
    assert roadmap.context(world, 2.0, 0.5) is ctx
    n = ctx.roadmap.n_vertices
    report = plan_legs(source, pairs)
    assert report.planned == len(pairs) and not report.failures
    assert ctx.roadmap.n_vertices == n, "a query added a plane that prepare should have added"


def test_an_unpickled_copy_plans_on_the_shipped_roadmap_with_the_same_answers(world_and_pairs):
    world, pairs = world_and_pairs
    source = PathLegs(world, 10.0, 30.0)
    ctx = prepare(source, pairs)
    here = plan_chunk(source, pairs)
    copy = pickle.loads(pickle.dumps(SharedLegs(source, ctx)))
    assert copy.source.world is not world and copy.context.world is copy.source.world
    assert roadmap.context(copy.source.world, 2.0, 0.5) is copy.context, "the copy's context is not registered"
    assert copy.context.roadmap.n_vertices == ctx.roadmap.n_vertices
    assert plan_chunk(copy, pairs) == here
    assert all(not isinstance(x[0], str) for x in here)


def test_straight_legs_need_no_context():
    from fleet.legs import EuclideanLegs

    assert prepare(EuclideanLegs(10.0), [((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))]) is None
