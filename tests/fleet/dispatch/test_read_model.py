"""The read model the loop publishes for other threads: immutable, of one turn, and cheap when nothing
changed; a core on a fake clock (the toy fleet of ``core_harness``), its state changed by new orders
and a no-fly zone between two publications."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from core_harness import new_core

from fleet import Job
from fleet.dispatch import NewOrders, NoFly
from fleet.dispatch.read_model import Publisher
from planner import Prism


def test_nothing_in_it_can_be_changed_and_the_cores_own_table_stays_writable(tmp_path):
    core, _fleet = new_core(tmp_path)
    model = Publisher().publish(core, 1000.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.world = None  # type: ignore[misc]
    with pytest.raises(TypeError):
        model.job_index["p9"] = 5  # type: ignore[index]
    with pytest.raises(TypeError):
        model.vehicles[0] = None  # type: ignore[index]
    with pytest.raises(ValueError, match="read-only"):
        model.table.opt_drop[0] = -1.0
    assert model.table is not core.table and np.shares_memory(model.table.opt_drop, core.table.opt_drop)
    assert core.table.opt_drop.flags.writeable  # the core's arrays are untouched
    assert isinstance(model.specs, tuple) and isinstance(model.depot_spots, tuple)
    assert model.job_index == {"p1": 0, "p2": 1} and model.epoch_unix_s == 1000.0


def test_a_turn_that_changed_nothing_reuses_the_copies_and_counts_one_more_turn(tmp_path):
    core, _fleet = new_core(tmp_path)
    publisher = Publisher()
    first = publisher.publish(core, 0.0)
    second = publisher.publish(core, 0.0)
    assert second.turn == first.turn + 1
    assert second.table is first.table and second.job_index is first.job_index
    assert second.depot_spots is first.depot_spots and second.world is first.world


def test_orders_and_a_zone_are_in_the_next_model_and_not_in_the_one_held(tmp_path):
    core, fleet = new_core(tmp_path)
    publisher = Publisher()
    held = publisher.publish(core, 0.0)
    jobs = (Job("p3", (300.0, 40.0, 0.0), "depot"), Job("p4", (120.0, 30.0, 0.0), "depot"))
    fleet.apply(core.handle(NewOrders(jobs), 1.0), 1.0)
    zone = Prism.polygon([[250.0, 10.0], [270.0, 10.0], [270.0, 30.0]], 0.0, 200.0, id="crane")
    fleet.apply(core.handle(NoFly(zone), 2.0), 2.0)
    after = publisher.publish(core, 0.0)
    # the model a reader held is the turn it was: two jobs, no zone
    assert dict(held.job_index) == {"p1": 0, "p2": 1} and len(held.table.jobs) == 2 == len(held.depot_spots)
    assert "crane" not in [z.id for z in held.world.no_fly]
    # the next has both orders, its table, index and spots agreeing, and the zone
    assert dict(after.job_index) == {"p1": 0, "p2": 1, "p3": 2, "p4": 3}
    assert [j.id for j in after.table.jobs] == ["p1", "p2", "p3", "p4"]
    assert after.depot_spots[:2] == held.depot_spots
    assert [after.depot_spot(j) for j in ("p3", "p4")] == [core.spots.depot_spot(2), core.spots.depot_spot(3)]
    assert after.depot_spot("p9") is None and after.job("p9") is None
    assert "crane" in [z.id for z in after.world.no_fly]
