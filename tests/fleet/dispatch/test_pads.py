"""Home pads: every drone of a station has its own, apart from the others and from every parcel spot."""

from __future__ import annotations

import itertools
import math

from fleet import world_instance
from fleet.dispatch import DispatchOptions, parcel_spot
from fleet.dispatch.parcels import Spots, home_pads
from planner import World
from skyrelay.demo import HELSINKI, demo_instance


def test_each_drone_has_its_own_pad_and_no_parcel_waits_on_one():
    world = World.load(HELSINKI)
    instance = demo_instance(world, str(HELSINKI), 12, 3, 1, 200.0)
    spacing = DispatchOptions().pad_spacing_m
    table = instance.table()
    pads = home_pads(world, instance, spacing)
    assert len(pads) == table.n_drones
    for st in set(table.drone_station.tolist()):
        mine = [pads[d] for d in range(table.n_drones) if table.drone_station[d] == st]
        assert len(mine) == 3
        # the first free points of the station's spiral (its centre, unless a building is too close)
        assert mine == [parcel_spot(instance.model.stations[st].position, r, spacing, world) for r in range(3)]
        for a, b in itertools.combinations(mine, 2):
            assert math.dist(a[:2], b[:2]) >= spacing - 1e-6
    spots = Spots(world, instance, table, spacing)
    assert [spots.home(d) for d in range(table.n_drones)] == pads
    on_pads = set(p[:2] for p in pads)
    for op in range(table.n_ops):
        o = table.operations[op]
        if o.index > 0:
            assert spots.pickup(op)[:2] not in on_pads
        if o.dropoff_station is not None:
            assert spots.dropoff(op)[:2] not in on_pads


def test_one_drone_per_station_flies_from_the_first_spot_of_its_spiral():
    world = World.load(HELSINKI)
    instance = world_instance(world, str(HELSINKI), 200.0, 4, 1, 1)
    pads = home_pads(world, instance, 12.0)
    stations = instance.model.stations
    drone_station = instance.table().drone_station.tolist()
    assert pads == [parcel_spot(stations[st].position, 0, 12.0, world) for st in drone_station]
    centred = sum(math.dist(p[:2], stations[st].position[:2]) < 0.01 for p, st in zip(pads, drone_station, strict=True))
    assert centred >= len(pads) // 2         # most stations stand clear of the buildings


def test_parcel_spots_near_the_edge_of_the_world_stay_inside_it():
    # a service's station near the edge gathers hundreds of parcel slots: none may lie out of bounds
    world = World.from_dict({"version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 5.0},
                             "bounds": [0, 0, 0, 400, 400, 120], "obstacles": [], "no_fly": []})
    spots = [parcel_spot((10.0, 200.0, 0.0), slot, 12.0, world) for slot in range(250)]
    assert len(set(spots)) == 250
    assert all(6.0 <= x <= 394.0 and 6.0 <= y <= 394.0 for x, y, _ in spots)
