"""The API hammered from eight threads while the loop re-plans: every answer consistent, no 5xx, the
loop alive. Real HTTP and WebSocket on 127.0.0.1, the real simulator, dispatcher and SQLite file.

Two threads post orders (each one makes the loop extend its operation table and re-schedule: the
state the service once read half-replaced), four read ``GET /orders``, ``GET /orders/{id}`` and
``GET /vehicles`` as fast as they are answered, one reads ``/report`` and ``/world``, one follows the
WebSocket feed. Each answer is checked on its own (an order listed has its destination and priority as
posted and, once scheduled, a drone on every leg: the table and job index of one turn; a vehicle's leg
names an order that exists) and against what happened before it (an order answered 201 is in every
later list; each thread's ``now_s`` and the feed's event ``seq`` only grow). Bounded: a fixed number of
requests per thread, each with a timeout, and the whole under ``pytest.mark.timeout``.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
from service_fixtures import NEAR, TOKEN, running_service
from websockets.sync.client import connect

pytestmark = pytest.mark.timeout(300)
AUTH = {"Authorization": f"Bearer {TOKEN}"}
ORDERS_PER_POSTER = 6
READS_PER_READER = 20
FEED_FRAMES = 12
STATUSES = {"pending", "scheduled", "in_flight", "delivered", "lost", "cancelled"}


class Ledger:
    """What the posting threads were answered, shared by every thread under a lock."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.posted: dict[str, dict] = {}  # order id -> {"destination", "priority"} as posted

    def add(self, oid: str, destination: list[float], priority: int) -> None:
        with self.lock:
            assert oid not in self.posted, f"order id {oid} answered twice"
            self.posted[oid] = {"destination": destination, "priority": priority}

    def known(self) -> dict[str, dict]:
        with self.lock:
            return dict(self.posted)


def _check_order(order: dict, posted: dict[str, dict]) -> None:
    """One order of one answer: of a known status, its fields from one turn of the read model."""
    assert order["status"] in STATUSES, order
    mine = posted.get(order["id"])
    if mine is not None:
        assert order["destination"] == mine["destination"], order
        assert order["priority"] == mine["priority"], order
    assert order["destination"] is not None, order  # the job is in the table the answer read
    if order["status"] in ("scheduled", "in_flight", "delivered"):
        assert order["legs"] and all(leg["drone"] for leg in order["legs"]), order
    if order["status"] == "pending" and order["legs"]:
        assert [leg["index"] for leg in order["legs"]] == list(range(len(order["legs"]))), order


def _poster(url: str, ledger: Ledger, which: int) -> int:
    posted = []
    with httpx.Client(base_url=url, headers=AUTH, timeout=30.0) as c:
        for k in range(ORDERS_PER_POSTER):
            x, y = NEAR[(which * ORDERS_PER_POSTER + k) % len(NEAR)]
            priority = k % 2
            r = c.post("/orders", json={"destination": {"x": x, "y": y}, "priority": priority})
            assert r.status_code == 201, r.text
            order = r.json()
            ledger.add(order["id"], [x, y], priority)
            posted.append(int(order["id"].removeprefix("o")))
            again = c.get(f"/orders/{order['id']}")
            assert again.status_code == 200, again.text
            _check_order(again.json(), ledger.known())
    assert posted == sorted(posted), posted  # one thread's orders get increasing ids
    return len(posted)


def _reader(url: str, ledger: Ledger, specs: set[str]) -> int:
    answers = 0
    last_now = -1.0
    with httpx.Client(base_url=url, headers=AUTH, timeout=30.0) as c:
        for k in range(READS_PER_READER):
            before = ledger.known()  # every order answered 201 before this request must be listed
            r = c.get("/orders")
            assert r.status_code == 200, r.text
            body = r.json()
            assert body["now_s"] >= last_now
            last_now = body["now_s"]
            ids = [o["id"] for o in body["orders"]]
            assert len(ids) == len(set(ids)), ids
            assert set(before) <= set(ids), sorted(set(before) - set(ids))
            for order in body["orders"]:
                _check_order(order, ledger.known())
            if before:
                oid = sorted(before)[k % len(before)]
                one = c.get(f"/orders/{oid}")
                assert one.status_code == 200, one.text
                _check_order(one.json(), ledger.known())
            v = c.get("/vehicles")
            assert v.status_code == 200, v.text
            vehicles = v.json()["vehicles"]
            assert {x["id"] for x in vehicles} == specs
            listed = set(ids)
            for x in vehicles:
                assert x["leg"] is None or x["leg"]["order"] in listed | set(ledger.known()), x
            answers += 3
    return answers


def _whole(url: str) -> int:
    answers = 0
    with httpx.Client(base_url=url, headers=AUTH, timeout=30.0) as c:
        for _ in range(READS_PER_READER // 2):
            report = c.get("/report")
            assert report.status_code == 200, report.text
            world = c.get("/world")
            assert world.status_code == 200, world.text
            assert world.json()["depots"] and world.json()["stations"]
            answers += 2
    return answers


def _feed(url: str, specs: set[str]) -> int:
    seqs: list[int] = []
    frames = 0
    ws_url = url.replace("http://", "ws://") + "/ws"
    with connect(ws_url, subprotocols=["bearer", TOKEN], open_timeout=10) as ws:
        end = time.monotonic() + 60.0
        while frames < FEED_FRAMES and time.monotonic() < end:
            frame = json.loads(ws.recv(timeout=10.0))
            frames += 1
            if frame["type"] == "vehicles":
                assert {v["id"] for v in frame["vehicles"]} <= specs, frame
            else:
                seqs.append(frame["seq"])
    assert seqs == sorted(set(seqs)), seqs  # the store's events, each once, in order
    return frames


def test_eight_threads_while_the_loop_replans_get_consistent_answers(tmp_path):
    with running_service(tmp_path, speedup=30.0) as (svc, _sim):
        specs = {s.id for s in svc.d.specs}
        ledger = Ledger()
        with ThreadPoolExecutor(8) as pool:
            jobs = [pool.submit(_poster, svc.url, ledger, 0), pool.submit(_poster, svc.url, ledger, 1)]
            jobs += [pool.submit(_reader, svc.url, ledger, specs) for _ in range(4)]
            jobs += [pool.submit(_whole, svc.url), pool.submit(_feed, svc.url, specs)]
            counts = [f.result(timeout=240) for f in jobs]  # a thread's failed check is raised here
        assert counts[:2] == [ORDERS_PER_POSTER, ORDERS_PER_POSTER]
        assert svc.error is None and svc._run_thread.is_alive()  # the loop survived it, and still runs
        posted = ledger.known()
        with httpx.Client(base_url=svc.url, headers=AUTH, timeout=30.0) as c:
            deadline = time.monotonic() + 60.0
            while True:  # every order reaches the plan: none refused, none lost in the hand-over
                orders = {o["id"]: o for o in c.get("/orders").json()["orders"]}
                if all(orders[oid]["status"] != "pending" for oid in posted) or time.monotonic() > deadline:
                    break
                time.sleep(0.5)
        assert set(posted) <= set(orders)
        assert all(orders[oid]["status"] in ("scheduled", "in_flight", "delivered") for oid in posted), orders
        con = sqlite3.connect(svc.d.db_path)
        try:
            added = con.execute("SELECT count(*) FROM events WHERE kind = 'order-added'").fetchone()[0]
            replans = con.execute("SELECT count(*) FROM events WHERE kind = 'rescheduled'").fetchone()[0]
        finally:
            con.close()
        assert added == len(posted) and replans >= 1  # the loop re-planned while it was read
        assert svc.d.read_model.turn > 0 and set(posted) <= set(svc.d.read_model.job_index)
