"""The HTTP API against a real service (real HTTP on 127.0.0.1, the real simulator): orders in SQLite
before the 201 and delivered, cancel, 401 without the token and 422 naming the field on every
endpoint, 404, the WebSocket's feed."""

from __future__ import annotations

import json
import sqlite3
import time

import httpx
import pytest
from service_fixtures import NEAR, TOKEN, running_service
from shapely.geometry import Point
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from tests.waiting import wait_until

pytestmark = pytest.mark.timeout(240)
AUTH = {"Authorization": f"Bearer {TOKEN}"}
ENDPOINTS = [("POST", "/orders"), ("GET", "/orders"), ("GET", "/orders/o1"), ("DELETE", "/orders/o1"),
             ("GET", "/vehicles"), ("GET", "/intents"), ("POST", "/no-fly"), ("GET", "/report"), ("GET", "/world"),
             ("GET", "/metrics"),
             ("GET", "/openapi.json")]


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    with running_service(tmp_path_factory.mktemp("serve")) as (svc, sim):
        yield svc, sim


@pytest.fixture()
def http(service):
    with httpx.Client(base_url=service[0].url, timeout=30.0) as c:
        yield c


@pytest.mark.parametrize("method,path", ENDPOINTS)
def test_every_endpoint_wants_the_token(http, method, path):
    for headers in ({}, {"Authorization": "Bearer wrong-token-0123456789"}, {"Authorization": TOKEN}):
        r = http.request(method, path, headers=headers, json={"destination": {"x": 85, "y": 95}})
        assert r.status_code == 401, (method, path, r.status_code)
        assert r.headers["www-authenticate"] == "Bearer" and "token" in r.json()["detail"]
    assert "access-control-allow-origin" not in r.headers


@pytest.mark.parametrize("path,body,field", [
    ("/orders", {"destination": {"lat": 95.0, "lon": 24.9}}, "destination.lat"),
    ("/orders", {"destination": {"x": 85.0}}, "destination"),
    ("/orders", {"destination": {"x": 85.0, "y": 95.0}, "priority": "high"}, "priority"),
    ("/orders", {"destination": {"x": 85.0, "y": 95.0}, "pickup": 7}, "pickup"),
    ("/orders", {"destination": {"x": 5000.0, "y": 95.0}}, "destination"),
    ("/orders", {"destination": {"x": 85.0, "y": 95.0}, "deadline_s": -1}, "deadline_s"),
    ("/orders", {"destination": {"x": 85.0, "y": 95.0}, "colour": "red"}, "colour"),
    ("/no-fly", {"footprint": [[0, 0], [10, 0]]}, "footprint"),
    ("/no-fly", {"footprint": [[0, 0], [50, 50], [50, 0], [0, 50]]}, "footprint"),
    ("/no-fly", {"footprint": [[500, 0], [510, 0], [510, 10]]}, "footprint: lies wholly outside"),
    ("/no-fly", {"polygon": {"type": "Polygon", "coordinates": [[[24.9401, 60.1701], [24.9405, 60.1705],
                                                              [24.9405, 60.1701], [24.9401, 60.1705]]]}},
     "polygon.coordinates[0] is not simple"),
    ("/no-fly", {"polygon": {"type": "Polygon", "coordinates": [[[24.9401, 60.1701], [24.9405, 60.1705],
                                                              [24.9401, 60.1701]]]}}, "body"),
    ("/no-fly", {"polygon": {"type": "Polygon", "coordinates": [[[24.9401, 95.0], [24.9405, 60.1705],
                                                              [24.9405, 60.1701]]]}}, "polygon.coordinates"),
    ("/no-fly", {"footprint": [[0, 0], [10, 0], [10, 10]], "floor_m": -5}, "floor_m"),
    ("/no-fly", {"polygon": {"type": "Point", "coordinates": [[[24.9, 60.1]]]}}, "polygon.type"),
    ("/no-fly", {"footprint": [[0, 0], [10, 0], [10, 10]], "start_s": 50, "end_s": 10}, "body"),
    ("/no-fly", {"footprint": [[0, 0], [10, 0], [10, 10]], "end_s": -3}, "end_s"),
])
def test_bad_bodies_get_422_naming_the_field(http, path, body, field):
    r = http.post(path, headers=AUTH, json=body)
    assert r.status_code == 422, r.text
    assert r.json()["detail"].startswith(field), r.json()["detail"]
    assert "Traceback" not in r.text


@pytest.mark.parametrize("path,body,field", [
    ("/no-fly", b'{"footprint": [[300, 10], [NaN, 10], [330, 40]]}', "footprint[1][0]"),
    ("/no-fly", b'{"footprint": [[300, 10], [330, 10], [330, 40]], "ceiling_m": Infinity}', "ceiling_m"),
    ("/no-fly", b'{"polygon": {"type": "Polygon", "coordinates": [[[24.9401, 60.1701], [NaN, 60.1705], '
                b'[24.9405, 60.1701]]]}}', "polygon.coordinates"),
    ("/orders", b'{"destination": {"x": Infinity, "y": 95}}', "destination.x"),
    ("/orders", b'{"destination": {"lat": NaN, "lon": 24.94}}', "destination.lat"),
    ("/orders", b'{"destination": {"x": 85, "y": 95}, "deadline_s": NaN}', "deadline_s"),
])
def test_numbers_that_are_not_finite_get_422_and_the_service_goes_on(service, http, path, body, field):
    """Python's and JavaScript's JSON writers emit NaN and Infinity; a NaN no-fly vertex once reached GEOS
    inside the dispatcher's loop, stopped it, and every later request hung (issue 27)."""
    r = http.post(path, headers={**AUTH, "Content-Type": "application/json"}, content=body)
    assert r.status_code == 422, r.text
    assert r.json()["detail"].startswith(field), r.json()["detail"]
    assert "Value error" not in r.text and "Traceback" not in r.text
    assert http.get("/vehicles", headers=AUTH, timeout=10.0).status_code == 200
    assert service[0].error is None and service[0]._run_thread.is_alive()


def test_a_zone_straddling_the_bounds_is_clipped_and_said_so(http):
    r = http.post("/no-fly", headers=AUTH, json={"footprint": [[390, 150], [410, 150], [410, 170], [390, 170]],
                                                 "ceiling_m": 20, "id": "edge"})
    assert r.status_code == 201, r.text
    assert r.json()["clipped"] is True
    edge = next(z for z in r.json()["no_fly"] if z["id"] == "edge")
    assert max(x for x, _ in edge["footprint"]) == 400 and max(y for _, y in edge["footprint"]) == 160


def test_bad_json_and_unknown_ids(http):
    r = http.post("/orders", headers={**AUTH, "Content-Type": "application/json"}, content=b"{not json")
    assert r.status_code == 422 and "Traceback" not in r.text
    for method in ("GET", "DELETE"):
        r = http.request(method, "/orders/nope", headers=AUTH)
        assert r.status_code == 404 and r.json()["detail"] == "no order nope"


def test_an_order_is_in_sqlite_at_the_201_and_is_delivered(service, http):
    svc, sim = service
    r = http.post("/orders", headers=AUTH, json={"destination": {"x": NEAR[0][0], "y": NEAR[0][1]}, "deadline_s": 9e5})
    assert r.status_code == 201, r.text
    order = r.json()
    con = sqlite3.connect(svc.d.db_path)
    try:  # received: in the file before the answer (the dispatcher adds it to the plan after)
        row = con.execute("SELECT data FROM events WHERE kind = 'order-received' AND job = ?",
                          (order["id"],)).fetchone()
    finally:
        con.close()
    assert row is not None and json.loads(row[0])["deadline_s"] == 9e5
    assert order["status"] == "pending" and order["eta_s"] > 0 and order["late"] is False
    assert order["chain"] == [] and order["destination"] == list(NEAR[0])
    lat, lon = svc.d.world.to_geodetic([[NEAR[1][0], NEAR[1][1], 0.0]])[0][:2]
    second = http.post("/orders", headers=AUTH, json={"destination": {"lat": lat, "lon": lon}}).json()
    assert abs(second["destination"][0] - NEAR[1][0]) < 0.01
    seen = {"moving": False}

    def both_delivered() -> bool:
        seen["order"] = http.get(f"/orders/{order['id']}", headers=AUTH).json()
        vs = http.get("/vehicles", headers=AUTH).json()["vehicles"]
        seen["moving"] |= any(v["leg"] and v["leg"]["order"] == order["id"] for v in vs)
        return seen["order"]["status"] == "delivered" and \
            http.get(f"/orders/{second['id']}", headers=AUTH).json()["status"] == "delivered"

    wait_until(both_delivered, 150.0, interval_s=0.5)
    o = seen["order"]
    assert o["status"] == "delivered" and seen["moving"]
    assert o["eta_s"] == o["delivered_at_s"] and [c["kind"] for c in o["chain"]][-1] == "destination"
    assert {x["id"] for x in http.get("/orders", headers=AUTH).json()["orders"]} >= {order["id"], second["id"]}
    r = http.delete(f"/orders/{order['id']}", headers=AUTH)
    assert r.status_code == 409 and "no longer at its pickup" in r.json()["detail"]
    report = http.get("/report", headers=AUTH).json()
    assert report["delivered"] >= 2
    released = [c for c in sim.request("custody") if c["parcel"] == order["id"] and c["action"] == "released"]
    assert len(released) == 1


def test_an_order_cancelled_at_its_pickup_is_not_flown(service, http):
    svc, sim = service
    # more orders than the depot cell has drones: the last in a queue waits at the pickup for its drone
    posted = [http.post("/orders", headers=AUTH, json={"destination": {"x": x, "y": y}}).json()
              for x, y in NEAR + NEAR[:3]]
    waiting = [o for o in http.get("/orders", headers=AUTH).json()["orders"]
               if o["id"] in {p["id"] for p in posted} and o["status"] in ("pending", "scheduled")]
    assert waiting, "every order already left its pickup"
    last = max(waiting, key=lambda o: o["eta_s"])
    r = http.delete(f"/orders/{last['id']}", headers=AUTH)
    assert r.status_code == 200, r.text
    assert r.json()["status"] == "cancelled" and r.json()["eta_s"] is None
    # the other orders take off meanwhile, one at a time through the depot's approach volume (about
    # 25 simulated seconds apart): wait, bounded, until three of them have left
    def statuses() -> dict[str, str]:
        return {o["id"]: o["status"] for o in http.get("/orders", headers=AUTH).json()["orders"]}

    def flown(st: dict[str, str]) -> int:
        return sum(st[p["id"]] in ("in_flight", "delivered") for p in posted)

    def three_left() -> dict[str, str] | None:
        st = statuses()
        return st if flown(st) >= 3 else None

    st = wait_until(three_left, 30.0, interval_s=0.25) or statuses()
    assert st[last["id"]] == "cancelled" and flown(st) >= 3
    assert not [c for c in sim.request("custody") if c["parcel"] == last["id"] and c["action"] == "grabbed"]


def test_vehicles_intents_world_no_fly_and_the_schema(http):
    vs = http.get("/vehicles", headers=AUTH).json()["vehicles"]
    assert len(vs) == 18 and all(v["lat"] is not None and v["battery_pct"] is not None for v in vs)
    assert http.get("/intents", headers=AUTH).json()["type"] == "FeatureCollection"
    world = http.get("/world", headers=AUTH).json()
    assert len(world["buildings"]) == 3 and world["stations"] and world["cells"] and world["depots"][0]["x"] == 60
    r = http.post("/no-fly", headers=AUTH, json={"footprint": [[300, 10], [330, 10], [330, 40], [300, 40]],
                                                 "ceiling_m": 200, "id": "crane"})
    assert r.status_code == 201, r.text
    assert "crane" in [z["id"] for z in r.json()["no_fly"]] and r.json()["clipped"] is False
    assert "crane" in [z["id"] for z in http.get("/world", headers=AUTH).json()["no_fly"]]
    schema = http.get("/openapi.json", headers=AUTH).json()
    assert {"/orders", "/orders/{order_id}", "/vehicles", "/intents", "/no-fly", "/report"} <= set(schema["paths"])
    assert http.get("/docs").status_code == 200 and "cdn" not in http.get("/docs").text.lower()


def test_the_websocket_wants_the_token_and_streams_vehicles(service):
    url = service[0].url.replace("http://", "ws://") + "/ws"
    with pytest.raises(InvalidStatus) as denied:
        with connect(url, open_timeout=5):
            pass
    assert denied.value.response.status_code == 401
    with pytest.raises(InvalidStatus):
        with connect(url, subprotocols=["bearer", "wrong-token-0123456789"], open_timeout=5):
            pass
    frames = []
    with connect(url, subprotocols=["bearer", TOKEN], open_timeout=5) as ws:
        t_end = time.monotonic() + 3.0
        while time.monotonic() < t_end:
            frames.append(json.loads(ws.recv(timeout=3.0)))
    ticks = [f for f in frames if f["type"] == "vehicles"]
    assert len(ticks) >= 3  # >= 1 Hz over 3 s
    # the fleet in full first, then only what changed: a vehicle at rest is not resent
    assert ticks[0]["full"] and len(ticks[0]["vehicles"]) == 18
    assert all(not t["full"] and len(t["vehicles"]) < 18 and t["removed"] == [] for t in ticks[1:])
    with connect(url, additional_headers=AUTH, open_timeout=5) as ws:
        assert json.loads(ws.recv(timeout=3.0))["type"] in ("vehicles", "event", "alert")


def test_a_no_fly_zone_with_a_time_window_applies_only_within_it(service, http):
    svc, _ = service
    now = http.get("/vehicles", headers=AUTH).json()["now_s"]
    box = [[0, 145], [12, 145], [12, 158], [0, 158]]  # in the world's north-west corner, below the cruise
    later = http.post("/no-fly", headers=AUTH, json={"footprint": box, "ceiling_m": 15, "id": "fair",
                                                     "start_s": now + 1e6})
    assert later.status_code == 201 and later.json()["active"] is False and later.json()["replanning"] == []
    assert "fair" not in [z["id"] for z in later.json()["no_fly"]]
    short = http.post("/no-fly", headers=AUTH, json={"footprint": [[p[0] + 20, p[1]] for p in box], "id": "parade",
                                                     "ceiling_m": 15, "end_s": now + 20.0})
    assert short.status_code == 201 and short.json()["active"] is True, short.text
    assert "parade" in [z["id"] for z in short.json()["no_fly"]]
    assert http.post("/no-fly", headers=AUTH, json={"footprint": box, "id": "parade"}).status_code == 422
    def zones() -> list[str]:
        return [z["id"] for z in http.get("/world", headers=AUTH).json()["no_fly"]]

    wait_until(lambda: "parade" not in zones(), 60.0, interval_s=0.5)
    ids = zones()
    assert "parade" not in ids and "fair" not in ids
    con = sqlite3.connect(svc.d.db_path)
    try:
        rows = [(r[0], json.loads(r[1]).get("zone")) for r in con.execute(
            "SELECT kind, data FROM events WHERE kind IN ('no-fly-window', 'no-fly-lifted') ORDER BY seq")]
    finally:
        con.close()
    assert [z for k, z in rows if k == "no-fly-window"][-2:] == ["fair", "parade"]  # kept for a resume
    assert [z for k, z in rows if k == "no-fly-lifted"] == ["parade"]


def test_an_order_into_a_building_gets_422_and_with_snap_is_delivered_beside_it(service, http):
    """``skyrelay demo --serve`` delivered an order at a point inside a building by flying its descent
    into it (the issue's drone24 into w22328074). The church is 30 m tall, under the 40 m cruise: the
    planner reaches the point above it, and only the drop point check stops the descent."""
    svc, sim = service
    r = http.post("/orders", headers=AUTH, json={"destination": {"x": 105.0, "y": 120.0}})
    assert r.status_code == 422, r.text
    body = r.json()
    assert body["detail"].startswith("destination: (105, 120) is inside obstacles[2] (id 'church')"), body
    assert "nearest free drop point" in body["detail"] and '"snap": true' in body["detail"]
    nearest = body["nearest"]
    church = svc.d.world.obstacles[2].shape
    assert church.distance(Point(nearest["x"], nearest["y"])) >= 2.5  # the drone's radius and the clearance
    lat, lon = svc.d.world.to_geodetic([[nearest["x"], nearest["y"], 0.0]])[0][:2]
    assert abs(lat - nearest["lat"]) < 1e-6 and abs(lon - nearest["lon"]) < 1e-6
    snapped = http.post("/orders", headers=AUTH, json={"destination": {"x": 105.0, "y": 120.0}, "snap": True})
    assert snapped.status_code == 201, snapped.text
    order = snapped.json()
    assert order["destination"][:2] == [nearest["x"], nearest["y"]]
    def delivered():
        now = http.get(f"/orders/{order['id']}", headers=AUTH).json()
        return now if now["status"] == "delivered" else None

    order = wait_until(delivered, 150.0, interval_s=0.5) or http.get(f"/orders/{order['id']}", headers=AUTH).json()
    assert order["status"] == "delivered", order
    released = [c for c in sim.request("custody", parcel=order["id"]) if c["action"] == "released"]
    drop = released[-1]  # the last release is at the destination (the others at stations on the way)
    assert abs(drop["x"] - nearest["x"]) < 3.0 and abs(drop["y"] - nearest["y"]) < 3.0, drop
    assert not [e["text"] for e in sim.request("events") if "hit building" in e["text"]]
