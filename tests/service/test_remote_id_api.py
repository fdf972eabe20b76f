"""Network Remote ID and the intents on a running service (real HTTP on 127.0.0.1, the real simulator
and dispatcher): while an order is flown, ``GET /rid/v2/uss/flights`` and ``.../details`` answer with the
token, their bodies valid against the vendored ASTM F3411-22a schema and their positions those the
vehicles report; ``GET /intents`` valid against the vendored F3548-21 schema; and the refusals (no or
a wrong token 401, a bad view 400, a view over 7 km 413, an unknown flight 404) in F3411's shape."""

from __future__ import annotations

import httpx
import pytest
from service_fixtures import NEAR, TOKEN, running_service

from planner.geo import Origin, geodetic_to_enu
from tests.openapi_schemas import F3411, F3548, errors
from tests.waiting import wait_until

pytestmark = pytest.mark.timeout(240)
AUTH = {"Authorization": f"Bearer {TOKEN}"}
FLIGHTS = "/rid/v2/uss/flights"


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    with running_service(tmp_path_factory.mktemp("rid")) as (svc, sim):
        yield svc, sim


@pytest.fixture()
def http(service):
    with httpx.Client(base_url=service[0].url, timeout=30.0) as c:
        yield c


@pytest.fixture(scope="module")
def origin(service):
    with httpx.Client(base_url=service[0].url, timeout=30.0) as c:
        o = c.get("/world", headers=AUTH).json()["origin"]
    return Origin(o["lat"], o["lon"], o["alt"])


def _view(origin: Origin, half_deg: float) -> str:
    return f"{origin.lat - half_deg},{origin.lon - 2 * half_deg},{origin.lat + half_deg},{origin.lon + 2 * half_deg}"


def _valid(schema_file, schema, body):
    assert errors(schema_file, schema, body) == [], body
    return body


def _flying(http) -> list[dict]:
    return [v for v in http.get("/vehicles", headers=AUTH).json()["vehicles"] if v["leg"] and v["in_air"]]


def test_flights_details_and_intents_while_an_order_is_flown(http, origin):
    view = _view(origin, 0.004)   # about 900 m by 900 m around the world's origin
    empty = _valid(F3411, "GetFlightsResponse", http.get(FLIGHTS, params={"view": view}, headers=AUTH).json())
    assert empty["flights"] == [] and "no_isas_present" not in empty
    order = http.post("/orders", headers=AUTH, json={"destination": {"x": NEAR[2][0], "y": NEAR[2][1]}}).json()
    flying = wait_until(lambda: [v for v in _flying(http) if v["leg"]["order"] == order["id"]], 120.0,
                        interval_s=0.25)
    assert flying, "the order's leg never took off"
    vehicle = flying[0]
    answer = http.get(FLIGHTS, params={"view": view, "recent_positions_duration": "10"}, headers=AUTH)
    assert answer.status_code == 200, answer.text
    body = _valid(F3411, "GetFlightsResponse", answer.json())
    mine = [f for f in body["flights"] if f["id"] == f"{vehicle['id']}.{order['id']}.0"]
    assert len(mine) == 1, body
    state = mine[0]["current_state"]
    assert state["operational_status"] == "Airborne" and mine[0]["simulated"] is True
    # where the vehicle said it was (its own GLOBAL_POSITION_INT, through ENU and back): the service's
    # cached read is at most 0.2 s older or newer than the one /vehicles gave, at a few m/s
    x, y, z = geodetic_to_enu(state["position"]["lat"], state["position"]["lng"], state["position"]["alt"], origin)
    assert abs(x - vehicle["x"]) < 15.0 and abs(y - vehicle["y"]) < 15.0 and abs(z - vehicle["z"]) < 10.0
    assert state["position"]["height"]["distance"] == pytest.approx(z, abs=0.2)
    assert mine[0]["recent_positions"], "a flight in the air for a while has recent positions"
    details = http.get(f"{FLIGHTS}/{mine[0]['id']}/details", headers=AUTH)
    assert details.status_code == 200, details.text
    d = _valid(F3411, "GetFlightDetailsResponse", details.json())["details"]
    assert d["id"] == mine[0]["id"] and d["uas_id"]["utm_id"]
    # the serial the vehicle's Remote ID broadcasts (BASIC_ID) and the operator id the operation sends
    assert d["uas_id"]["serial_number"].startswith("SKYR") and d["operator_id"] == "SKYRELAY-OPERATOR"
    # a view outside the world: no flight, and no area this provider serves
    away = f"{origin.lat + 0.02},{origin.lon + 0.04},{origin.lat + 0.03},{origin.lon + 0.05}"
    far = _valid(F3411, "GetFlightsResponse", http.get(FLIGHTS, params={"view": away}, headers=AUTH).json())
    assert far["flights"] == [] and far["no_isas_present"] is True
    intents = http.get("/intents", headers=AUTH).json()
    ours = [f for f in intents["features"] if f["properties"]["vehicle"] == vehicle["id"]]
    assert ours and any(f["properties"]["reference"]["state"] == "Activated" for f in ours)
    for f in intents["features"]:
        assert errors(F3548, "OperationalIntent", f["properties"]) == [], f["id"]
        assert f["properties"]["reference"]["uss_base_url"] == str(http.base_url).rstrip("/")


@pytest.mark.parametrize("path", [FLIGHTS + "?view=60.1,24.9,60.11,24.91", FLIGHTS + "/d1.o1.0/details"])
def test_remote_id_wants_the_token(http, path):
    for headers in ({}, {"Authorization": "Bearer wrong-token-0123456789"}, {"Authorization": TOKEN}):
        r = http.get(path, headers=headers)
        assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"
        assert "token" in _valid(F3411, "ErrorResponse", r.json())["message"]


@pytest.mark.parametrize("params,status,words", [
    ({}, 400, "view: missing"),
    ({"view": "60.1,24.9"}, 400, "2 values"),
    ({"view": "north,24.9,60.11,24.91"}, 400, "not four numbers"),
    ({"view": "91,24.9,60.11,24.91"}, 400, "lat1 91.0 is outside"),
    ({"view": "60.10,24.90,60.11,24.91", "recent_positions_duration": "61"}, 400, "recent_positions_duration"),
    ({"view": "60.10,24.90,60.16,24.96"}, 413, "NetMaxDisplayAreaDiagonal"),
])
def test_bad_views_are_refused_as_f3411_says(http, params, status, words):
    r = http.get(FLIGHTS, params=params, headers=AUTH)
    assert r.status_code == status, r.text
    assert words in _valid(F3411, "ErrorResponse", r.json())["message"]


def test_an_unknown_flight_is_404(http):
    r = http.get(f"{FLIGHTS}/nobody.o0.0/details", headers=AUTH)
    assert r.status_code == 404 and "nobody.o0.0" in _valid(F3411, "ErrorResponse", r.json())["message"]
