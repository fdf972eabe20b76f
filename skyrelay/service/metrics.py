"""``GET /metrics``: the run's counters in the Prometheus text exposition format (``prometheus_client``).

Each app has a registry of its own (:class:`prometheus_client.CollectorRegistry`, never the process'
global one: several services in one process, as in the tests, would clash on the same names). Two
things are in it:

* :class:`ReportCollector` reads the run at scrape time: ``GET /report``'s totals (parcels delivered,
  hand-offs, operations flown, failures by kind with crashes among them, separation losses, intents
  reserved, hold and energy totals), the orders by API status and the vehicles by state. So the figures
  are the report's own, never a second count that could drift from it; a scrape costs one report (the
  report's reads of the store, as ``GET /report``). One exception: parcels lost are the orders whose
  status is ``lost``. The report is written for a run that has ended and counts every parcel not
  delivered as lost (``skyrelay serve``'s ``GET /report`` so far says 12 lost while 12 are on their
  way); a Prometheus counter must never go down, and that one would as they are delivered.
* :class:`RequestMetrics`, ASGI middleware counting the API's HTTP requests and their latency by
  method, route template (``/orders/{order_id}``, so ids do not make new series) and status.

The endpoint wants the bearer token as the rest of the API does (the counters are the run's data; a
Prometheus scrape job sends it with ``authorization: {credentials_file: ...}``).
"""

from __future__ import annotations

import time
from collections import Counter
from typing import Any

from prometheus_client import CONTENT_TYPE_LATEST, CollectorRegistry, Histogram, generate_latest
from prometheus_client.core import CounterMetricFamily, GaugeMetricFamily
from prometheus_client.registry import Collector

__all__ = ["ReportCollector", "RequestMetrics", "service_registry", "exposition", "CONTENT_TYPE_LATEST"]

#: the report's totals exposed as counters: (report field, metric name without ``_total``, help)
REPORT_COUNTERS = (
    ("delivered", "skyrelay_parcels_delivered", "Parcels delivered"),
    ("handoffs", "skyrelay_handoffs", "Parcel hand-offs between drones at stations"),
    ("operations_flown", "skyrelay_operations_flown", "Legs flown"),
    ("intents", "skyrelay_intents_reserved", "Operational intents reserved (one per leg)"),
    ("holds_s", "skyrelay_hold_seconds", "Seconds legs were held on the ground for airspace, summed"),
    ("energy_used_j", "skyrelay_energy_used_joules", "Energy the fleet used, joules"),
)

#: API statuses of an order (``skyrelay.service.operations``), each given a series even at 0
ORDER_STATUSES = ("pending", "scheduled", "in_flight", "delivered", "lost", "cancelled")


class ReportCollector(Collector):
    """The run's figures, read from ``ops`` (:class:`~skyrelay.service.operations.Operations`: its
    ``report()``, ``orders()`` and ``vehicles()``) at every scrape."""

    def __init__(self, ops: Any) -> None:
        self.ops = ops

    def collect(self):
        report = self.ops.report()
        for field, name, text in REPORT_COUNTERS:
            yield CounterMetricFamily(name, text, value=float(report.get(field) or 0.0))
        failures = CounterMetricFamily("skyrelay_failures", "Vehicle failures by kind (crash among them)",
                                       labels=["kind"])
        for kind, n in sorted(Counter(f["kind"] for f in report.get("failures", [])).items()):
            failures.add_metric([kind], float(n))
        yield failures
        crashes = sum(1 for f in report.get("failures", []) if f["kind"] == "crash")
        yield CounterMetricFamily("skyrelay_crashes", "Vehicles crashed (failures of kind crash)", value=float(crashes))
        separation = report.get("separation") or {}
        yield CounterMetricFamily("skyrelay_separation_losses", "Losses of separation between drones in flight",
                                  value=float(separation.get("losses") or 0))
        yield from self._orders()
        yield from self._vehicles()

    def _orders(self):
        by_status = Counter(o["status"] for o in self.ops.orders())
        yield CounterMetricFamily("skyrelay_parcels_lost", "Parcels lost (orders whose status is lost)",
                                  value=float(by_status.get("lost", 0)))
        orders = GaugeMetricFamily("skyrelay_orders", "Orders by status now", labels=["status"])
        for status in ORDER_STATUSES:
            orders.add_metric([status], float(by_status.get(status, 0)))
        yield orders
        yield CounterMetricFamily("skyrelay_orders_received", "Orders received (every status)",
                                  value=float(sum(by_status.values())))

    def _vehicles(self):
        vehicles = self.ops.vehicles()
        flying = sum(1 for v in vehicles if v.get("armed") and v.get("z") is not None)
        yield GaugeMetricFamily("skyrelay_vehicles", "Vehicles of the fleet", value=float(len(vehicles)))
        yield GaugeMetricFamily("skyrelay_vehicles_flying", "Vehicles armed with a position", value=float(flying))
        yield GaugeMetricFamily("skyrelay_vehicles_carrying", "Vehicles holding a parcel",
                                value=float(sum(1 for v in vehicles if v.get("parcel"))))


class RequestMetrics:
    """ASGI middleware: ``skyrelay_http_request_duration_seconds`` (a histogram, so ``_count`` is the
    number of requests) by ``method``, ``route`` (the route's template; ``other`` for a path no route
    matched) and ``status``. WebSockets are not counted (one connection lasts the whole session)."""

    def __init__(self, app, registry: CollectorRegistry) -> None:
        self.app = app
        self.latency = Histogram("skyrelay_http_request_duration_seconds", "HTTP API requests: latency, seconds",
                                 ["method", "route", "status"], registry=registry,
                                 buckets=(0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 10.0))

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        status = {"code": "500"}

        async def watched_send(message) -> None:
            if message["type"] == "http.response.start":
                status["code"] = str(message["status"])
            await send(message)

        t0 = time.perf_counter()
        try:
            await self.app(scope, receive, watched_send)
        finally:
            route = getattr(scope.get("route"), "path", None) or "other"
            self.latency.labels(scope.get("method", ""), route, status["code"]).observe(time.perf_counter() - t0)


def service_registry(ops: Any) -> CollectorRegistry:
    """A registry of the service's own with a :class:`ReportCollector` over ``ops``."""
    registry = CollectorRegistry(auto_describe=False)
    registry.register(ReportCollector(ops))
    return registry


def exposition(registry: CollectorRegistry) -> bytes:
    """The registry in the Prometheus text format, to be sent as :data:`CONTENT_TYPE_LATEST` (the
    library's content type for what ``generate_latest`` writes)."""
    return generate_latest(registry)
