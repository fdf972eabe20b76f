"""The report's throughput and ETA blocks, from a real SQLite store: orders received through the intake
(with their 201's ETA), a batch parcel known at the start, deliveries at known times."""

from __future__ import annotations

import pytest

from fleet.dispatch.delivery_figures import arrivals, eta_figures, throughput_figures
from fleet.dispatch.store import DispatchStore


def _run(tmp_path) -> DispatchStore:
    store = DispatchStore.create(tmp_path / "run.sqlite", {}, ["p1"], [("p1", 0, "drone1", 0.0)],
                                 ["drone1", "drone2"])
    # p1: in the batch, flown 100..160 s; o1, o2: received at 200 s and 210 s with ETAs 300 s and 260 s
    store.start_operation("p1", 0, "drone1", 100.0, {})
    store.finish_operation("p1", 0, "drone1", 160.0, ("point", None), (0.0, 0.0, 0.0), final=True)
    for oid, t_s, eta_s in (("o1", 200.0, 300.0), ("o2", 210.0, 260.0), ("o3", 220.0, 400.0)):
        store.log("order-received", t_s, None, oid, eta_s=eta_s)
        store.add_job(oid, [(0, "drone2", t_s)], t_s, {})
    store.start_operation("o1", 0, "drone2", 230.0, {})
    store.finish_operation("o1", 0, "drone2", 350.0, ("point", None), (0.0, 0.0, 0.0), final=True)  # 50 s late
    store.start_operation("o2", 0, "drone2", 350.0, {})
    store.finish_operation("o2", 0, "drone2", 250.0 + 150.0, ("point", None), (0.0, 0.0, 0.0), final=True)
    return store  # o3 never delivered


def test_throughput_counts_from_each_arrival_to_the_last_delivery(tmp_path):
    store = _run(tmp_path)
    jobs, events = store.jobs(), store.events()
    arrived = arrivals(jobs, events, run_start_s=100.0)
    assert arrived == {"p1": 100.0, "o1": 200.0, "o2": 210.0, "o3": 220.0}
    flights = {"drone1": [(100.0, 160.0, "p1.0")], "drone2": [(230.0, 350.0, "o1.0"), (350.0, 400.0, "o2.0")]}
    t = throughput_figures(jobs, arrived, flights, n_drones=2, flown_s=300.0, holds_s=12.0)
    assert t["window_s"] == 300.0                              # first arrival 100 s, last delivery 400 s
    assert t["parcels_per_hour"] == pytest.approx(3 / 300.0 * 3600.0)
    # deliveries 60 s (p1), 150 s (o1), 190 s (o2): numpy's linear percentiles
    assert t["delivery_s_p50"] == 150.0 and t["delivery_s_p95"] == pytest.approx(186.0)
    assert t["drones_flown"] == 2 and t["drone_busy"] == pytest.approx(230.0 / 600.0)
    assert t["holds_s"] == 12.0
    store.close()


def test_eta_error_is_measured_on_the_delivered_orders_that_had_one(tmp_path):
    store = _run(tmp_path)
    eta = eta_figures(store.jobs(), store.events())
    # o1: |350 - 300| / (300 - 200) = 0.5, 50 s late; o2: |400 - 260| / (260 - 210) = 2.8, 140 s late
    assert eta["orders"] == 2
    assert eta["error_p50"] == pytest.approx(1.65) and eta["error_p95"] == pytest.approx(2.685)
    assert eta["late_s_p50"] == pytest.approx(95.0) and eta["late_s_p95"] == pytest.approx(135.5)
    store.close()


def test_a_batch_run_has_no_eta_block_and_an_empty_run_no_rates(tmp_path):
    store = DispatchStore.create(tmp_path / "empty.sqlite", {}, ["p1"], [("p1", 0, None, 0.0)], ["drone1"])
    jobs, events = store.jobs(), store.events()
    assert eta_figures(jobs, events) is None
    t = throughput_figures(jobs, arrivals(jobs, events, None), {}, n_drones=1, flown_s=None, holds_s=0.0)
    assert t["parcels_per_hour"] is None and t["delivery_s_p50"] is None and t["drone_busy"] is None
    assert t["drones_flown"] == 0
    store.close()
