"""Remote ID on the ground side: the health rule on a fake clock (``fleet.remote_id``), the operator's
messages, and the core refusing a leg on a vehicle whose Remote ID is not healthy, with its reason in
the store's events and the report, where the operation requires it (``require_remote_id``)."""

from __future__ import annotations

from core_harness import new_core, run
from pymavlink.dialects.v20 import common as mavlink

from fleet.dispatch.report import build_report
from fleet.dispatch.vehicle_io import operator_broadcast
from fleet.remote_id import (
    DEFAULT_OPERATOR_ID,
    OperatorBroadcast,
    OperatorInfo,
    RemoteIdSeen,
    remote_id_fault,
    remote_id_pending,
)


def _location(status=mavlink.MAV_ODID_STATUS_GROUND):
    return mavlink.MAVLink_open_drone_id_location_message(0, 0, [0] * 20, status, 0, 0, 0, 0, 0, 0.0, 0.0, 1, 0.0,
                                                          0, 0, 0, 0, 0.0, 0)


def test_health_needs_location_within_3_s_a_basic_id_and_a_good_arm_status():
    seen = RemoteIdSeen()
    assert remote_id_fault(seen, 0.0) == "no OPEN_DRONE_ID_LOCATION received"
    seen.update(_location(), 10.0)
    assert remote_id_fault(seen, 10.5) == "no OPEN_DRONE_ID_BASIC_ID received"
    uas_id = list(b"SKYR70000002".ljust(20, b"\0"))
    seen.update(mavlink.MAVLink_open_drone_id_basic_id_message(0, 0, [0] * 20, 1, 2, uas_id), 10.6)
    assert seen.basic_id == "SKYR70000002"
    assert remote_id_fault(seen, 12.9) is None  # no ARM_STATUS ever: judged on the two alone
    assert remote_id_fault(seen, 13.2) == "no OPEN_DRONE_ID_LOCATION for 3.2 s"
    seen.update(_location(), 13.2)
    seen.update(mavlink.MAVLink_open_drone_id_arm_status_message(0, b""), 13.2)
    assert remote_id_fault(seen, 14.0) is None
    seen.update(mavlink.MAVLink_open_drone_id_arm_status_message(1, b"transmitter failure"), 14.0)
    assert remote_id_fault(seen, 14.5) == "Remote ID module not ready: transmitter failure"
    seen.update(mavlink.MAVLink_open_drone_id_arm_status_message(0, b""), 14.6)
    seen.update(_location(), 18.0)
    assert remote_id_fault(seen, 18.0) == "no OPEN_DRONE_ID_ARM_STATUS for 3.4 s"  # once sent, it must go on


def test_the_operator_broadcast_once_a_second_with_the_area():
    info = OperatorInfo(60.17, 24.94, 5.0, 12, 320.4, 125.0, 5.0)
    b = OperatorBroadcast(info)
    sent = [m.get_type() for t in (0.0, 0.4, 0.99, 1.0, 1.5, 2.1) for m in b.due(t, 1_767_225_600.0 + t)]
    assert sent == ["OPEN_DRONE_ID_SYSTEM", "OPEN_DRONE_ID_OPERATOR_ID"] * 3
    system = b.system(1_767_225_600.0)
    assert (system.operator_latitude, system.operator_longitude) == (601_700_000, 249_400_000)
    assert (system.area_count, system.area_radius, system.area_ceiling, system.area_floor) == (12, 320, 125.0, 5.0)
    assert system.operator_location_type == mavlink.MAV_ODID_OPERATOR_LOCATION_TYPE_FIXED
    assert system.classification_type == mavlink.MAV_ODID_CLASSIFICATION_TYPE_EU
    assert system.category_eu == mavlink.MAV_ODID_CATEGORY_EU_SPECIFIC
    assert system.timestamp == 1_767_225_600 - 1_546_300_800  # seconds since 2019-01-01
    sent_id = b.operator_id().operator_id
    assert (sent_id.decode() if isinstance(sent_id, bytes) else sent_id) == DEFAULT_OPERATOR_ID


def test_the_operator_is_at_the_depot_and_the_area_holds_every_station(tmp_path):
    core, _ = new_core(tmp_path)
    info = operator_broadcast(core.world, core.instance, len(core.specs), "FIN87astrdge12k8").info
    lat, lon, _ = core.world.to_geodetic([[60.0, 80.0, 0.0]])[0]
    assert abs(info.lat - lat) < 1e-9 and abs(info.lon - lon) < 1e-9 and abs(info.alt_m - 5.0) < 0.01
    far = max(((s.x - 60.0) ** 2 + (s.y - 80.0) ** 2) ** 0.5 for s in core.instance.model.stations)
    assert info.area_radius_m == far and info.area_count == len(core.specs)
    assert (info.area_floor_m, info.area_ceiling_m, info.operator_id) == (5.0, 125.0, "FIN87astrdge12k8")


def test_a_vehicle_with_remote_id_failed_is_refused_its_leg_with_the_reason(tmp_path):
    core, fleet = new_core(tmp_path)
    first = next(r for r in core.store.operations() if r.job == "p1" and r.index == 0).drone
    fleet.vehicles[first].remote_id_fault = "Remote ID module not ready: transmitter failure"
    run(core, fleet)
    failures = core.store.events("failure")
    assert [(e.vehicle, e.data["failure"]) for e in failures] == [(first, "remote-id")]
    assert failures[0].data["detail"] == "leg p1.0 refused: Remote ID module not ready: transmitter failure"
    assert not any(e.vehicle == first for e in core.store.events("operation-started"))  # never took off
    assert fleet.vehicles[first].armed is False and not any(s.vehicle == first for s in fleet.starts)
    assert core.store.vehicles()[first].status == "out"
    report = build_report(core.store, core.world, core.table, core.vehicles, core.options)
    assert [(f["vehicle"], f["kind"], f["detail"]) for f in report["failures"]] == [
        (first, "remote-id", "leg p1.0 refused: Remote ID module not ready: transmitter failure")]
    # the depot's only drone is out: p1's first leg has no other drone in reach (the instance's 30 s legs),
    # which the re-schedule says; p2 is flown by the others
    assert {p["id"]: p["status"] for p in report["parcels"]} == {"p1": "lost", "p2": "delivered"}
    assert [e.data["reason"] for e in core.store.events("parcel-lost")] == ["no drone left can fly its next leg"]


def test_an_operation_that_does_not_require_remote_id_flies_anyway(tmp_path):
    core, fleet = new_core(tmp_path, require_remote_id=False)
    first = next(r for r in core.store.operations() if r.job == "p1" and r.index == 0).drone
    fleet.vehicles[first].remote_id_fault = "no OPEN_DRONE_ID_LOCATION received"
    run(core, fleet)
    assert core.store.events("failure") == []
    assert {j: v.status for j, v in core.store.jobs().items()} == {"p1": "delivered", "p2": "delivered"}


def test_a_remote_id_never_heard_is_not_judged_in_the_first_seconds_and_the_leg_waits(tmp_path):
    seen = RemoteIdSeen()
    assert remote_id_pending(seen, 2.0) and not remote_id_pending(seen, 10.0)
    seen.update(_location(), 1.0)
    assert remote_id_pending(seen, 2.0)  # still no BASIC_ID
    seen.basic_id = "SKYR70000000"
    assert not remote_id_pending(seen, 2.0)
    core, fleet = new_core(tmp_path)
    first = next(r for r in core.store.operations() if r.job == "p1" and r.index == 0).drone
    toy = fleet.vehicles[first]
    toy.remote_id_pending = True
    run(core, fleet, until_s=30.0)
    assert core.store.events("failure") == [] and not any(s.vehicle == first for s in fleet.starts)
    toy.remote_id_pending = False  # heard: the leg goes
    run(core, fleet, t0=30.0)
    assert any(s.vehicle == first for s in fleet.starts) and core.store.events("failure") == []
