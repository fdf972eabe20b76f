"""Schemathesis against the live service's own ``/openapi.json`` (issue 27): every operation, bodies and
parameters that fit the schema and bodies that do not, a bounded number of each. No answer may be a
5xx, the service must still answer afterwards (its loop alive), and its SQLite file must be whole and
resume (``Dispatcher.resume``, as ``skyrelay serve --resume`` does) with the orders it accepted.

The real service (simulator, dispatcher, SQLite, uvicorn) on 127.0.0.1; Schemathesis sends the requests
over real sockets. Examples per operation and mode are bounded (``EXAMPLES``), Hypothesis has no
deadline (a POST waits for the dispatcher's loop) and no example database (nothing written to disk)."""

from __future__ import annotations

import sqlite3

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode
from service_fixtures import TOKEN, running_service

from fleet.dispatch import Dispatcher
from skyrelay.service import Service

pytestmark = pytest.mark.timeout(600)
AUTH = {"Authorization": f"Bearer {TOKEN}"}
#: examples per operation and generation mode (positive: what the schema allows; negative: what it refuses)
EXAMPLES = 25


def _fuzz(url: str, mode: GenerationMode) -> dict[str, set[int]]:
    """{operation: the statuses it answered} after ``EXAMPLES`` requests of each operation in ``mode``;
    asserts on each answer as it comes."""
    raw = httpx.get(f"{url}/openapi.json", headers=AUTH, timeout=10.0).json()
    operations = [result.ok() for result in schemathesis.openapi.from_dict(raw).get_all_operations()]
    assert {op.label for op in operations} >= {"POST /orders", "GET /orders/{order_id}", "POST /no-fly"}
    answers: dict[str, set[int]] = {}
    for op in operations:
        try:
            _fuzzer(op, mode, url, answers.setdefault(op.label, set()))()
        except Unsatisfiable:
            # negative mode only: nothing to send (GET /orders) or only a free string (an order id)
            assert mode is GenerationMode.NEGATIVE, op.label
    return answers


def _fuzzer(op, mode: GenerationMode, url: str, statuses: set[int]):
    """The Hypothesis test of one operation: each case sent to ``url``, its status added to ``statuses``."""

    @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(case=op.as_strategy(generation_mode=mode))
    def fuzz(case) -> None:
        response = case.call(base_url=url, headers=AUTH, timeout=30.0)
        statuses.add(response.status_code)
        assert response.status_code < 500, (case.method, case.formatted_path, case.body, response.text)
        assert "Traceback" not in response.text

    return fuzz


def test_no_request_gets_a_5xx_and_the_run_still_serves_and_resumes(tmp_path):
    with running_service(tmp_path) as (svc, _sim):
        positive = _fuzz(svc.url, GenerationMode.POSITIVE)
        negative = _fuzz(svc.url, GenerationMode.NEGATIVE)
        # orders the world holds are taken (and flown meanwhile); a random footprint is rarely simple, so
        # POST /no-fly's 201s are left to test_api.py
        assert 201 in positive["POST /orders"] and 422 in positive["POST /no-fly"], positive
        # (a negative case may still be taken: x = -5e-324 is outside the schema's [0, 400] but within the
        # bounds' 1e-9 m tolerance)
        assert 422 in negative["POST /orders"] and 422 in negative["POST /no-fly"], negative
        # still serving: the loop alive, a read and a valid order answered
        assert svc.error is None and svc._run_thread.is_alive()
        with httpx.Client(base_url=svc.url, headers=AUTH, timeout=30.0) as http:
            assert http.get("/vehicles").status_code == 200
            # "snap": a zone the fuzzing added may cover the point; the order is then delivered beside it
            taken = http.post("/orders", json={"destination": {"x": 85.0, "y": 95.0}, "snap": True})
            assert taken.status_code == 201, taken.text
            accepted = {o["id"] for o in http.get("/orders").json()["orders"]}
        svc.stop()
        con = sqlite3.connect(svc.d.db_path)
        try:
            assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        finally:
            con.close()
        with Service(Dispatcher.resume(svc.d.db_path), TOKEN, port=0) as again:
            with httpx.Client(base_url=again.url, headers=AUTH, timeout=30.0) as http:
                assert {o["id"] for o in http.get("/orders").json()["orders"]} >= accepted
                assert http.get("/vehicles").status_code == 200
