"""What the service (issue 12) asks of the dispatch core, on the fake clock: orders arriving together
added in one go, an order cancelled at its pickup never flown, a duplicate in a batch refused with
nothing written, and a core in ``serve`` mode that keeps running when every parcel is done."""

from __future__ import annotations

import pytest
from core_harness import new_core, run

from fleet import Job
from fleet.dispatch import CancelOrder, DispatchError, NewOrders


def _events(core, kind):
    return core.store.events(kind)


def test_orders_together_are_added_at_once_and_a_cancelled_one_is_not_flown(tmp_path):
    core, fleet = new_core(tmp_path)
    batch = (Job("p3", (300.0, 40.0, 0.0), "depot"), Job("p4", (120.0, 30.0, 0.0), "depot"),
             Job("p5", (90.0, 60.0, 0.0), "depot"))
    state = {"added": False}

    def hook(now):
        if not state["added"] and now >= 8.0:
            state["added"] = True
            fleet.apply(core.handle(NewOrders(batch), now), now)
            fleet.apply(core.handle(CancelOrder("p5"), now), now)
            with pytest.raises(DispatchError, match="no longer at its pickup|already"):
                core.handle(CancelOrder("p5"), now)

    run(core, fleet, hook=hook)
    jobs = core.store.jobs()
    assert {j: v.status for j, v in jobs.items()} == {"p1": "delivered", "p2": "delivered", "p3": "delivered",
                                                         "p4": "delivered", "p5": "cancelled"}
    assert [e.job for e in _events(core, "order-added")] == ["p3", "p4", "p5"]
    assert [e.data["reason"] for e in _events(core, "rescheduled")].count("3 orders") == 1
    assert not [e for e in _events(core, "operation-started") if e.job == "p5"]
    assert core.done and core.store.finished()  # a cancelled order ends like a delivered one


def test_a_batch_with_a_duplicate_is_refused_whole(tmp_path):
    core, _ = new_core(tmp_path)
    with pytest.raises(DispatchError, match="p1"):
        core.handle(NewOrders((Job("p9", (300.0, 40.0, 0.0), "depot"), Job("p1", (120.0, 30.0, 0.0), "depot"))), 1.0)
    with pytest.raises(DispatchError, match="p8"):
        core.handle(NewOrders((Job("p8", (300.0, 40.0, 0.0), "depot"),) * 2), 1.0)
    assert set(core.store.jobs()) == {"p1", "p2"} and not _events(core, "order-added")


def test_a_serving_core_keeps_running_when_every_parcel_is_done(tmp_path):
    core, fleet = new_core(tmp_path, serve=True)
    end = run(core, fleet, until_s=600.0)
    assert {v.status for v in core.store.jobs().values()} == {"delivered"}
    assert not core.done and not core.store.finished() and end >= 600.0
