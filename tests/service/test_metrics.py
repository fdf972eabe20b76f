"""``GET /metrics`` against a real service (simulator, dispatcher, SQLite, uvicorn): the bearer token is
wanted, the answer is the Prometheus text format (parsed by prometheus_client's own parser), and after an
order is delivered its counters are ``GET /report``'s and ``GET /orders``' figures."""

from __future__ import annotations

import httpx
import pytest
from prometheus_client.parser import text_string_to_metric_families
from service_fixtures import NEAR, TOKEN, running_service

from tests.waiting import wait_until

pytestmark = pytest.mark.timeout(240)
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def _samples(text: str) -> dict[tuple[str, tuple[tuple[str, str], ...]], float]:
    return {(s.name, tuple(sorted(s.labels.items()))): s.value
            for family in text_string_to_metric_families(text) for s in family.samples}


def test_metrics_are_the_reports_counters_after_a_delivery(tmp_path):
    with running_service(tmp_path) as (svc, _sim), httpx.Client(base_url=svc.url, timeout=30.0) as http:
        assert http.get("/metrics").status_code == 401
        before = _samples(http.get("/metrics", headers=AUTH).text)
        assert before[("skyrelay_parcels_delivered_total", ())] == 0.0
        assert before[("skyrelay_vehicles", ())] == 18.0
        order = http.post("/orders", headers=AUTH, json={"destination": {"x": NEAR[0][0], "y": NEAR[0][1]}}).json()
        seen: dict = {"on_its_way": None}

        def delivered() -> bool:
            status = http.get(f"/orders/{order['id']}", headers=AUTH).json()["status"]
            if status == "in_flight" and seen["on_its_way"] is None:
                seen["on_its_way"] = _samples(http.get("/metrics", headers=AUTH).text)
            return status == "delivered"

        wait_until(delivered, 150.0, interval_s=0.5)
        on_its_way = seen["on_its_way"]
        # on its way, not lost (the report so far counts it lost)
        assert on_its_way is not None and on_its_way[("skyrelay_parcels_lost_total", ())] == 0.0
        answer = http.get("/metrics", headers=AUTH)
        report = http.get("/report", headers=AUTH).json()
        orders = http.get("/orders", headers=AUTH).json()["orders"]
    assert answer.status_code == 200 and answer.headers["content-type"].startswith("text/plain; version=")
    now = _samples(answer.text)
    assert report["delivered"] == 1
    assert now[("skyrelay_parcels_delivered_total", ())] == report["delivered"]
    # lost: the orders lost (the report counts every parcel not delivered yet as lost)
    assert now[("skyrelay_parcels_lost_total", ())] == sum(o["status"] == "lost" for o in orders) == report["lost"]
    assert now[("skyrelay_operations_flown_total", ())] == report["operations_flown"]
    assert now[("skyrelay_hold_seconds_total", ())] == pytest.approx(report["holds_s"])
    assert now[("skyrelay_handoffs_total", ())] == report["handoffs"]
    assert now[("skyrelay_intents_reserved_total", ())] == report["intents"] >= 1
    assert now[("skyrelay_separation_losses_total", ())] == report["separation"]["losses"]
    assert now[("skyrelay_crashes_total", ())] == sum(f["kind"] == "crash" for f in report["failures"])
    assert now[("skyrelay_orders_received_total", ())] == len(orders) == 1
    assert now[("skyrelay_orders", (("status", "delivered"),))] == 1.0
    assert now[("skyrelay_orders", (("status", "pending"),))] == 0.0
    polled = now[("skyrelay_http_request_duration_seconds_count",
                  (("method", "GET"), ("route", "/orders/{order_id}"), ("status", "200")))]
    assert polled >= 1 and ("skyrelay_http_request_duration_seconds_count",
                            (("method", "GET"), ("route", "/metrics"), ("status", "401"))) in now
