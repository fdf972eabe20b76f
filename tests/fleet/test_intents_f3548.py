"""intents.geojson against the ASTM F3548-21 OpenAPI schema as InterUSS publishes it (vendored in
``schemas/astm-f3548-21/utm.yaml``): every Feature's properties are an ``OperationalIntent`` in every
state we publish, plus the rules of the schema's own descriptions that JSON Schema cannot say."""

from __future__ import annotations

import json
from datetime import datetime

import pytest

from fleet.airspace import Airspace, entity_uuid
from planner.geo import Origin
from tests.fleet.airspace_legs import leg
from tests.openapi_schemas import F3548, errors

ORIGIN = Origin(60.1699, 24.9384, 12.0)
EPOCH = 1_797_000_000.0       # dispatcher clock 0 as Unix time
RUN = "7d7c0a52-52e8-4d37-9a1c-1b7f8a0e3c11"
BASE = "http://127.0.0.1:8123"


def _flight(air, vehicle, a, b):
    return air.reserve(vehicle, lambda alt: leg(a, b, alt), earliest_s=10.0, cruise_alt_m=40.0).intent_id


@pytest.fixture
def published():
    """An intent in each state we publish: Accepted; Activated partly flown; Activated past its last
    volume's end (not landed yet); Ended after flying; Ended before take-off (cancelled)."""
    air = Airspace(origin=ORIGIN)
    accepted = _flight(air, "d1", (0.0, 0.0), (300.0, 0.0))
    flying = _flight(air, "d2", (150.0, -150.0), (150.0, 150.0))
    overdue = _flight(air, "d3", (-200.0, -200.0), (-200.0, 100.0))
    landed = _flight(air, "d4", (-300.0, 200.0), (0.0, 200.0))
    cancelled = _flight(air, "d5", (400.0, -300.0), (400.0, 0.0))
    for i in (flying, overdue, landed):
        air.activate(i, 10.0)
    air.progress(flying, 40.0)
    air.progress(overdue, 10_000.0)
    air.end(landed, 60.0)
    air.end(cancelled, 5.0)
    doc = json.loads(json.dumps(air.to_geojson(EPOCH, run_id=RUN, uss_base_url=BASE)))
    return air, {f["id"]: f for f in doc["features"]}, {
        "accepted": accepted, "flying": flying, "overdue": overdue, "landed": landed, "cancelled": cancelled}


def _time(t):
    assert t["value"].endswith("Z"), t        # F3548: "The time zone must be 'Z'."
    return datetime.fromisoformat(t["value"]).timestamp()


def test_every_feature_is_an_f3548_operational_intent(published):
    _, features, _ = published
    assert len(features) == 5
    for f in features.values():
        assert errors(F3548, "OperationalIntent", f["properties"]) == [], f["id"]
        response = {"operational_intent": {k: f["properties"][k] for k in ("reference", "details")}}
        assert errors(F3548, "GetOperationalIntentDetailsResponse", response) == []
        for v4 in f["properties"]["details"]["volumes"]:
            assert errors(F3548, "Volume4D", v4) == []


def test_what_the_schema_describes_but_cannot_check(published):
    _, features, _ = published
    for f in features.values():
        ref, details = f["properties"]["reference"], f["properties"]["details"]
        assert ref["state"] in ("Accepted", "Activated") and len(details["volumes"]) >= 1  # "at least one item"
        assert details["off_nominal_volumes"] == []                       # none when Accepted or Activated
        assert not ref["uss_base_url"].endswith("/")
        starts, ends = [], []
        for v4 in details["volumes"]:
            v3 = v4["volume"]
            assert ("outline_polygon" in v3) != ("outline_circle" in v3)                   # exactly one outline
            vertices = [(p["lat"], p["lng"]) for p in v3["outline_polygon"]["vertices"]]
            assert len(set(vertices)) == len(vertices)                                   # no vertex duplicated
            assert v3["altitude_lower"]["value"] < v3["altitude_upper"]["value"]
            assert _time(v4["time_start"]) < _time(v4["time_end"])
            starts.append(_time(v4["time_start"]))
            ends.append(_time(v4["time_end"]))
        assert _time(ref["time_start"]) == pytest.approx(min(starts), abs=1e-3)
        assert _time(ref["time_end"]) == pytest.approx(max(ends), abs=1e-3)


def test_states_versions_and_ids(published):
    air, features, ids = published
    state = {k: (features[i]["properties"]["state"], features[i]["properties"]["reference"]["state"])
             for k, i in ids.items()}
    assert state == {"accepted": ("Accepted", "Accepted"), "flying": ("Activated", "Activated"),
                     "overdue": ("Activated", "Activated"), "landed": ("Ended", "Activated"),
                     "cancelled": ("Ended", "Accepted")}
    for i in ids.values():
        p = features[i]["properties"]
        ref = p["reference"]
        assert p["intent"] == i == features[i]["id"]
        assert ref["id"] == entity_uuid(RUN, i) and ref["version"] == air.intent(i).version
        assert ref["ovn"] == f"{ref['id']}.v{ref['version']}"
        assert ref["uss_base_url"] == BASE and ref["subscription_id"] == entity_uuid(RUN, "subscription")
    assert len({features[i]["properties"]["reference"]["id"] for i in ids.values()}) == 5
    overdue = features[ids["overdue"]]["properties"]["details"]["volumes"]
    assert air.intent(ids["overdue"]).remaining == () and len(overdue) == 1          # the last volume kept


def test_the_validator_refuses_what_we_used_to_write(published):
    """The check can fail: the shapes of before (our own ids, a short OVN, Ended, no base URL or
    subscription) are refused, each by name."""
    _, features, ids = published
    old = json.loads(json.dumps(features[ids["landed"]]["properties"]))
    old["reference"].update(id="d4-4", ovn="d4-4.3", state="Ended")
    del old["reference"]["uss_base_url"], old["reference"]["subscription_id"]
    found = "\n".join(errors(F3548, "OperationalIntent", old))
    for needle in ("reference.id", "reference.ovn", "reference.state", "'uss_base_url' is a required",
                   "'subscription_id' is a required"):
        assert needle in found, found
    old = json.loads(json.dumps(features[ids["flying"]]["properties"]))
    old["details"]["volumes"][0]["volume"]["altitude_lower"]["reference"] = "AMSL"
    old["details"]["volumes"][0]["time_end"]["value"] = "yesterday"
    found = "\n".join(errors(F3548, "OperationalIntent", old))
    assert "altitude_lower" in found and "time_end" in found, found
