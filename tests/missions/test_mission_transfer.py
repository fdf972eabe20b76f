"""The sans-I/O mission transfer: client driving server in memory on a fake clock, with loss and
duplication, and each side alone against hand-written messages (like MAVSDK's transfer tests)."""

from __future__ import annotations

import math

import pytest
from missions_fixtures import GCS_IDS, VEHICLE_IDS, encode, mission_plan
from pymavlink.dialects.v20 import common as mavlink

from missions.errors import (
    MissionCancelledError,
    MissionInvalidParam1Error,
    MissionInvalidParam5XError,
    MissionNoSpaceError,
    MissionProtocolError,
    MissionTimeoutError,
    MissionUnsupportedError,
    MissionUnsupportedFrameError,
)
from missions.items import MissionItem, items_match
from missions.transfer import (
    FailReason,
    MissionClientTransfer,
    MissionTransferServer,
    PlanAccepted,
    PlanCleared,
    SetCurrentRequested,
    TransferDone,
    TransferFailed,
    TransferOp,
    TransferProgress,
    UploadFailed,
)


def last(events, kind=(TransferDone, TransferFailed)):
    found = [e for e in events if isinstance(e, kind)]
    assert found, f"no {kind} in {events}"
    return found[-1]


def upload(link, items, mission_type=None):
    link.start(link.client.start_upload(items, link.now, mission_type))
    return last(link.run())


def download(link, mission_type):
    link.start(link.client.start_download(mission_type, link.now))
    return last(link.run())


@pytest.mark.parametrize("mission_type", [0, 1, 2])
@pytest.mark.parametrize("n", [1, 100, 1000])
def test_upload_then_download_gives_the_same_plan(make_link, n, mission_type):
    link = make_link()
    plan = mission_plan(n, mission_type)
    done = upload(link, plan)
    assert isinstance(done, TransferDone) and done.op is TransferOp.UPLOAD
    assert items_match(link.server.plan(mission_type), plan)
    accepted = [e for e in link.server_events if isinstance(e, PlanAccepted)]
    assert len(accepted) == 1 and accepted[0].peer == GCS_IDS
    got = download(link, mission_type)
    assert isinstance(got, TransferDone) and items_match(got.items, plan)
    other = 1 if mission_type == 0 else 0
    assert link.server.plan(other) == ()


def test_progress_events_count_up_to_the_total(make_link):
    link = make_link()
    upload(link, mission_plan(20))
    progress = [e for e in link.client_events if isinstance(e, TransferProgress)]
    assert [p.done for p in progress] == list(range(1, 21)) and {p.total for p in progress} == {20}


@pytest.mark.parametrize("loss", [0.1, 0.3])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_lossy_and_duplicating_link_still_uploads_and_downloads(make_link, loss, seed):
    link = make_link(loss_up=loss, loss_down=loss, duplicate=0.1, seed=seed)
    plan = mission_plan(300)
    done = upload(link, plan)
    assert isinstance(done, TransferDone), done
    assert link.sent_to_server.count("MISSION_ITEM_INT") > len(plan)  # the loss was real
    assert items_match(link.server.plan(0), plan)
    got = download(link, 0)
    assert isinstance(got, TransferDone) and items_match(got.items, plan)


def test_duplicating_link_without_loss_does_not_multiply_the_traffic(make_link):
    link = make_link(duplicate=0.3, seed=4)
    done = upload(link, mission_plan(200))
    assert isinstance(done, TransferDone)
    assert link.sent_to_server.count("MISSION_ITEM_INT") < 1.5 * 200
    assert link.sent_to_client.count("MISSION_REQUEST_INT") < 1.5 * 200


def test_lost_final_ack_is_recovered_by_the_server_acking_the_repeated_last_item(make_link):
    link = make_link()
    dropped = []

    def drop_first_accept(direction, msg):
        if direction == "down" and msg.get_type() == "MISSION_ACK" and not dropped:
            dropped.append(msg)
            return True
        return False

    link.drop_if = drop_first_accept
    done = upload(link, mission_plan(5))
    assert dropped and isinstance(done, TransferDone)
    assert link.sent_to_client.count("MISSION_ACK") == 2


def test_lost_mission_count_is_resent(make_link):
    link = make_link()
    link.drop_if = lambda d, m: d == "up" and m.get_type() == "MISSION_COUNT" and \
        link.sent_to_server.count("MISSION_COUNT") == 1
    assert isinstance(upload(link, mission_plan(3)), TransferDone)
    assert link.sent_to_server.count("MISSION_COUNT") == 2
    assert link.now >= 1.5  # the fake clock: one default timeout passed


def test_link_dying_mid_upload_times_out_and_the_vehicle_keeps_its_old_plan(make_link):
    link = make_link()
    old = mission_plan(4)
    upload(link, old)
    link.drop_if = lambda d, m: len(link.sent_to_server) > 60
    failed = upload(link, mission_plan(200))
    assert isinstance(failed, TransferFailed) and failed.reason is FailReason.TIMEOUT
    assert isinstance(failed.error(), MissionTimeoutError)
    assert "silent" in str(failed.error())
    link.run_for(10.0)
    assert items_match(link.server.plan(0), old)
    assert not link.server.busy
    assert any(isinstance(e, UploadFailed) and e.result is None for e in link.server_events)


def test_no_space_is_a_named_error_and_keeps_the_old_plan(make_link):
    link = make_link(MissionTransferServer(max_items=10))
    old = mission_plan(3)
    upload(link, old)
    failed = upload(link, mission_plan(11))
    assert isinstance(failed.error(), MissionNoSpaceError)
    assert "MAV_MISSION_NO_SPACE" in str(failed.error())
    assert items_match(link.server.plan(0), old)


@pytest.mark.parametrize(("bad", "error"), [
    (MissionItem(5, 6, mavlink.MAV_CMD_NAV_WAYPOINT, x=950_000_000, y=85_000_000, z=10), MissionInvalidParam5XError),
    (MissionItem(5, 1, mavlink.MAV_CMD_NAV_WAYPOINT, x=1, y=1, z=10), MissionUnsupportedFrameError),
    (MissionItem(5, 6, mavlink.MAV_CMD_NAV_RALLY_POINT, x=473_977_420, y=85_455_940, z=10), MissionUnsupportedError),
])
def test_rejected_item_fails_with_its_result_and_keeps_the_old_plan(make_link, bad, error):
    link = make_link()
    old = mission_plan(2)
    upload(link, old)
    plan = mission_plan(8)
    plan[5] = bad
    failed = upload(link, plan)
    assert isinstance(failed.error(), error)
    assert items_match(link.server.plan(0), old)


def test_fence_polygon_with_wrong_vertex_count_is_rejected(make_link):
    link = make_link()
    fence = [MissionItem.at(i, mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, 47.39 + i * 1e-4, 8.54, 0,
                            frame=5, params=(4.0,), mission_type=1) for i in range(3)]
    failed = upload(link, fence)
    assert isinstance(failed.error(), MissionInvalidParam1Error)
    exclusion = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    fence = [MissionItem.at(i, exclusion, 47.39 + i * 1e-4, 8.54 + (i % 2) * 1e-4,
                            0, frame=5, params=(3.0,), mission_type=1) for i in range(3)]
    assert isinstance(upload(link, fence), TransferDone)


def test_transfers_addressed_to_another_system_are_ignored(make_link):
    link = make_link(MissionTransferServer(system_id=2))
    failed = upload(link, mission_plan(3))
    assert failed.reason is FailReason.TIMEOUT
    assert link.sent_to_client == []
    assert link.sent_to_server.count("MISSION_COUNT") == 6  # first try + 5 retries
    assert math.isclose(link.now, 6 * 1.5, abs_tol=0.1)


def test_empty_upload_and_clear_empty_the_plan(make_link):
    link = make_link()
    upload(link, mission_plan(3))
    assert isinstance(upload(link, [], mission_type=0), TransferDone)
    assert link.server.plan(0) == ()
    upload(link, mission_plan(3, 2))
    upload(link, mission_plan(3, 0))
    link.start(link.client.start_clear(2, link.now))
    assert isinstance(last(link.run()), TransferDone)
    assert link.server.plan(2) == () and len(link.server.plan(0)) == 3
    link.start(link.client.start_clear(255, link.now))
    assert isinstance(last(link.run()), TransferDone)
    assert link.server.plan(0) == ()
    assert {e.mission_type for e in link.server_events if isinstance(e, PlanCleared)} == {0, 1, 2}


def test_lost_clear_ack_is_resent(make_link):
    link = make_link()
    link.drop_if = lambda d, m: d == "down" and link.sent_to_client.count("MISSION_ACK") == 1
    link.start(link.client.start_clear(0, link.now))
    assert isinstance(last(link.run()), TransferDone)
    assert link.sent_to_server.count("MISSION_CLEAR_ALL") == 2


def test_client_cancel_tells_the_server_which_keeps_the_old_plan(make_link):
    link = make_link()
    old = mission_plan(2)
    upload(link, old)
    link.start(link.client.start_upload(mission_plan(50), link.now))
    for _ in range(20):
        link.advance()
    link.start(link.client.cancel(link.now))
    assert isinstance(last(link.client_events).error(), MissionCancelledError)
    link.run_for(0.1)
    assert not link.server.busy and items_match(link.server.plan(0), old)


# -- client alone, against hand-written vehicle messages ----------------------------------------

def vehicle(msg):
    return encode(msg, VEHICLE_IDS)


def test_client_answers_legacy_duplicate_and_out_of_order_requests():
    client = MissionClientTransfer(target_system=1)
    plan = mission_plan(3)
    client.start_upload(plan, 0.0)
    answers = []
    for t, (kind, seq) in enumerate([("int", 0), ("legacy", 0), ("int", 2), ("legacy", 1)]):
        cls = (mavlink.MAVLink_mission_request_int_message if kind == "int"
               else mavlink.MAVLink_mission_request_message)
        step = client.handle(vehicle(cls(255, 190, seq, 0)), 0.3 * t)
        answers += [(m.get_type(), m.seq) for m in step.messages]
    assert answers == [("MISSION_ITEM_INT", 0), ("MISSION_ITEM_INT", 0), ("MISSION_ITEM_INT", 2),
                       ("MISSION_ITEM_INT", 1)]
    step = client.handle(vehicle(mavlink.MAVLink_mission_ack_message(255, 190, 0, 0)), 1.0)
    assert isinstance(step.events[-1], TransferDone)
    client.start_upload(plan, 2.0)
    req = vehicle(mavlink.MAVLink_mission_request_int_message(255, 190, 0, 0))
    assert len(client.handle(req, 2.1).messages) == 1
    assert client.handle(req, 2.11).messages == []  # a copy of the same request, 10 ms later


def test_client_ignores_other_senders_other_targets_and_other_types():
    client = MissionClientTransfer(target_system=1)
    client.start_upload(mission_plan(2), 0.0)
    req = mavlink.MAVLink_mission_request_int_message
    assert client.handle(encode(req(255, 190, 0, 0), (7, 1)), 0.0).messages == []
    assert client.handle(vehicle(req(254, 190, 0, 0)), 0.0).messages == []
    assert client.handle(vehicle(req(255, 190, 0, 1)), 0.0).messages == []
    assert len(client.handle(vehicle(req(255, 190, 0, 0)), 0.0).messages) == 1


def test_early_accept_is_a_protocol_error_but_a_late_one_before_any_request_is_ignored():
    client = MissionClientTransfer(target_system=1)
    client.start_upload(mission_plan(3), 0.0)
    stale = client.handle(vehicle(mavlink.MAVLink_mission_ack_message(255, 190, 0, 0)), 0.0)
    assert stale.events == [] and client.busy
    client.handle(vehicle(mavlink.MAVLink_mission_request_int_message(255, 190, 0, 0)), 0.0)
    step = client.handle(vehicle(mavlink.MAVLink_mission_ack_message(255, 190, 0, 0)), 0.1)
    assert isinstance(step.events[-1].error(), MissionProtocolError)
    assert not client.busy


def test_client_download_accepts_legacy_float_items_and_sends_the_final_ack():
    client = MissionClientTransfer(target_system=1)
    step = client.start_download(0, 0.0)
    assert step.messages[0].get_type() == "MISSION_REQUEST_LIST"
    step = client.handle(vehicle(mavlink.MAVLink_mission_count_message(255, 190, 2, 0)), 0.0)
    assert [(m.get_type(), m.seq) for m in step.messages] == [("MISSION_REQUEST_INT", 0)]
    plan = mission_plan(2)
    step = client.handle(vehicle(plan[0].to_legacy_message(255, 190)), 0.01)
    step = client.handle(vehicle(plan[1].to_message(255, 190)), 0.02)
    assert step.messages[-1].get_type() == "MISSION_ACK" and step.messages[-1].type == mavlink.MAV_MISSION_ACCEPTED
    got = step.events[-1].items
    assert not items_match(got, plan)  # float32 degrees lose about 0.5 m: why MISSION_ITEM is deprecated
    assert items_match(got, plan, xy_tolerance=50)


def test_client_rerequests_a_missing_item_every_item_timeout():
    client = MissionClientTransfer(target_system=1)
    client.start_download(0, 0.0)
    client.handle(vehicle(mavlink.MAVLink_mission_count_message(255, 190, 2, 0)), 0.0)
    assert client.poll(0.2).messages == []
    again = client.poll(0.25).messages
    assert [(m.get_type(), m.seq) for m in again] == [("MISSION_REQUEST_INT", 0)]
    assert isinstance(client.poll(5.0).events[-1].error(), MissionTimeoutError)


def test_set_current_sends_the_command_and_completes_on_mission_current():
    client = MissionClientTransfer(target_system=1)
    step = client.start_set_current(4, 0.0)
    cmd = step.messages[0]
    assert cmd.get_type() == "COMMAND_LONG" and cmd.command == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT
    assert cmd.param1 == 4
    assert client.handle(vehicle(mavlink.MAVLink_mission_current_message(2)), 0.1).events == []
    done = client.handle(vehicle(mavlink.MAVLink_mission_current_message(4)), 0.2).events
    assert isinstance(done[-1], TransferDone) and done[-1].op is TransferOp.SET_CURRENT
    client.start_set_current(9, 1.0)
    ack = mavlink.MAVLink_command_ack_message(224, 2)
    assert client.handle(vehicle(ack), 1.1).events[-1].reason is FailReason.RESULT


def test_starting_while_busy_is_refused():
    client = MissionClientTransfer(target_system=1)
    client.start_download(0, 0.0)
    with pytest.raises(Exception, match="already running"):
        client.start_upload(mission_plan(1), 0.0)


# -- server alone ---------------------------------------------------------------------------------

def gcs(msg, ids=GCS_IDS):
    return encode(msg, ids)


def test_server_drops_out_of_sequence_items_and_asks_again():
    server = MissionTransferServer()
    plan = mission_plan(3)
    step = server.handle(gcs(mavlink.MAVLink_mission_count_message(1, 1, 3, 0)), 0.0)
    assert [(m.get_type(), m.seq, m.target_system) for m in step.messages] == [("MISSION_REQUEST_INT", 0, 255)]
    step = server.handle(gcs(plan[1].to_message(1, 1)), 0.1)
    assert [m.seq for m in step.messages] == [0]
    server.handle(gcs(plan[0].to_message(1, 1)), 0.2)
    assert server.handle(gcs(plan[0].to_message(1, 1)), 0.21).messages == []  # a network duplicate
    step = server.handle(gcs(plan[0].to_message(1, 1)), 0.33)  # the client resends: it missed our request
    assert [m.seq for m in step.messages] == [1]
    assert server.poll(0.5).messages == [] and [m.seq for m in server.poll(0.59).messages] == [1]


def test_server_gives_up_after_silence_and_denies_a_second_peer():
    server = MissionTransferServer()
    server.handle(gcs(mavlink.MAVLink_mission_count_message(1, 1, 3, 0)), 0.0)
    other = server.handle(gcs(mavlink.MAVLink_mission_count_message(1, 1, 3, 0), (244, 190)), 0.1)
    assert other.messages[0].get_type() == "MISSION_ACK" and other.messages[0].type == mavlink.MAV_MISSION_DENIED
    t, events = 0.0, []
    while server.busy and t < 10:
        t += 0.05
        events += server.poll(t).events
    assert isinstance(events[-1], UploadFailed) and 5.0 <= t < 5.1


def test_server_answers_legacy_requests_with_float_items_and_rejects_bad_seq():
    server = MissionTransferServer()
    plan = mission_plan(2)
    server.set_plan(plan)
    count = server.handle(gcs(mavlink.MAVLink_mission_request_list_message(1, 0, 0)), 0.0).messages[0]
    assert count.get_type() == "MISSION_COUNT" and count.count == 2
    item = server.handle(gcs(mavlink.MAVLink_mission_request_message(1, 1, 1, 0)), 0.0).messages[0]
    assert item.get_type() == "MISSION_ITEM" and math.isclose(item.x, plan[1].lat, abs_tol=1e-6)
    bad = server.handle(gcs(mavlink.MAVLink_mission_request_int_message(1, 1, 7, 0)), 0.0).messages[0]
    assert bad.get_type() == "MISSION_ACK" and bad.type == mavlink.MAV_MISSION_INVALID_SEQUENCE


def test_server_reports_set_current_for_valid_seqs_only():
    server = MissionTransferServer()
    server.set_plan(mission_plan(3))
    step = server.handle(gcs(mavlink.MAVLink_mission_set_current_message(1, 1, 2)), 0.0)
    assert step.events == [SetCurrentRequested(2, GCS_IDS)]
    step = server.handle(gcs(mavlink.MAVLink_mission_set_current_message(1, 1, 3)), 0.0)
    assert step.events == [] and step.messages[0].get_type() == "STATUSTEXT"


def test_server_unsupported_mission_type():
    server = MissionTransferServer(mission_types=(0,))
    step = server.handle(gcs(mavlink.MAVLink_mission_count_message(1, 1, 3, 1)), 0.0)
    assert step.messages[0].type == mavlink.MAV_MISSION_UNSUPPORTED
    assert step.messages[0].mission_type == mavlink.MAV_MISSION_TYPE_FENCE
