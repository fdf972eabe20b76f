"""The simulator's building crashes (``sim/collision.py``) through the planner's CollisionChecker: the
same vehicles inside the same buildings as a plain test of every vehicle against every building."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely

from planner import World
from sim.collision import BuildingChecker

ROOT = Path(__file__).resolve().parents[2]


def _every_pair(world: World, pos: np.ndarray, mask: np.ndarray) -> list[tuple[int, int]]:
    """The rule spelled out: vehicle ``i`` of ``mask`` is in building ``k`` when the open footprint
    holds its x, y and ``zmin <= z < zmax``."""
    out = []
    for i in np.nonzero(mask)[0]:
        x, y, z = pos[i]
        for k, p in enumerate(world.obstacles):
            if p.zmin <= z < p.zmax and shapely.contains_xy(p.shape, x, y):
                out.append((int(i), k))
    return out


def _world(obstacles: list[dict], bounds=(0, 0, 0, 200, 200, 100)) -> World:
    return World.from_dict({"version": 1, "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
                            "bounds": list(bounds), "obstacles": obstacles})


def test_helsinki_vehicles_inside_the_same_buildings_as_every_pair_tested():
    world = World.load(ROOT / "data" / "helsinki.json")
    b = world.bounds
    rng = np.random.default_rng(24)
    n = 3000
    pos = np.column_stack([rng.uniform(b.xmin - 30, b.xmax + 30, n), rng.uniform(b.ymin - 30, b.ymax + 30, n),
                           rng.uniform(-5.0, b.zmax + 40.0, n)])
    mask = rng.random(n) < 0.8
    checker = BuildingChecker(world)
    expected = _every_pair(world, pos, mask)
    assert len(expected) > 20  # the sample does reach into buildings
    assert checker.hits(pos, mask) == expected


def test_a_building_keeps_its_own_floor_and_top_and_the_bounds_hold_none():
    world = _world([{"box": [10, 10, 0, 30, 30, 150], "id": "tall"},          # above the ceiling (100 m)
                    {"box": [30, 10, 0, 50, 30, 40], "id": "beside"},         # touches "tall"
                    {"polygon": [[100, 100], [140, 100], [120, 150]], "zmin": 20, "zmax": 35, "id": "deck"}])
    pos = np.array([[20, 20, 5], [20, 20, 120], [20, 20, 160],                # tall: low, above 100 m, over it
                    [40, 20, 39], [40, 20, 41],                              # beside: under its roof, over it
                    [120, 110, 10], [120, 110, 25], [120, 110, 36],          # deck: under, in, over
                    [250, 20, 5], [20, 20, -3]], dtype=float)                # outside the bounds
    mask = np.ones(len(pos), dtype=bool)
    checker = BuildingChecker(world)
    hits = checker.hits(pos, mask)
    assert hits == _every_pair(world, pos, mask)
    assert hits == [(0, 0), (1, 0), (3, 1), (6, 2)]
    assert checker.name(2) == "obstacles[2] (id 'deck')"
    mask[0] = False
    assert checker.hits(pos, mask) == [(1, 0), (3, 1), (6, 2)]


def test_no_world_and_no_buildings_hold_no_vehicle():
    pos = np.array([[20.0, 20.0, 5.0]])
    mask = np.ones(1, dtype=bool)
    assert BuildingChecker(None).hits(pos, mask) == []
    assert BuildingChecker(_world([])).hits(pos, mask) == []
    no_fly = World.from_dict({"version": 1, "origin": {"lat": 47.4, "lon": 8.5, "alt": 0.0},
                              "bounds": [0, 0, 0, 200, 200, 100],
                              "no_fly": [{"box": [0, 0, 0, 100, 100, 100]}]})
    assert BuildingChecker(no_fly).hits(pos, mask) == []  # no-fly zones are not solid


def test_a_vehicle_on_a_wall_or_roof_is_in_the_building():
    """The choice in sim/collision.py: the closed prism (no tolerance), so touching is hitting."""
    world = _world([{"box": [10, 10, 0, 30, 30, 40], "id": "b"}])
    pos = np.array([[10, 20, 5], [20, 20, 40], [30, 30, 40], [9.999, 20, 5], [20, 20, 40.001]], dtype=float)
    hits = BuildingChecker(world).hits(pos, np.ones(len(pos), dtype=bool))
    assert hits == [(0, 0), (1, 0), (2, 0)]
