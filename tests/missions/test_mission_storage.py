"""What each autopilot stores of a mission item (``missions.px4_storage``, ``missions.ardupilot_storage``
through ``AutopilotProfile``), and the verify step that compares by it.

The PX4 case is issue 22's: a real PX4 v1.15.4 reads a frame-3 item back in frame 6, and every
``--verify`` failed with "item 0 differs: sent (as stored) MissionItem(seq=0, frame=3, ...), vehicle
has MissionItem(seq=0, frame=6, ...)"."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from pymavlink import mavutil
from sim_fixtures import open_swarm

from missions.autopilot import ARDUPILOT, PX4
from missions.client import MissionClient
from missions.errors import MissionVerifyError
from missions.items import MissionItem, items_match, renumber

M = mavutil.mavlink
LAT, LON = 473977420, 85455940


def item(frame: int, command: int = M.MAV_CMD_NAV_WAYPOINT, params=(0.0, 2.0, 0.0, math.nan), z: float = 10.0,
         mission_type: int = 0) -> MissionItem:
    return MissionItem(0, frame, command, *params, LAT, LON, z, mission_type=mission_type)


@pytest.mark.parametrize(("sent", "px4", "ardupilot"), [
    (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL),
    (M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL),
    (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT),
    (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT),
])
def test_frames_that_are_one_frame_for_the_storage_read_back_as_the_one_frame(sent, px4, ardupilot):
    assert PX4.as_stored([item(sent)], 0)[0].frame == px4 == PX4.frames[sent]
    assert ARDUPILOT.as_stored([item(sent)], 0)[0].frame == ardupilot == ARDUPILOT.frames[sent]


@pytest.mark.parametrize("sent", [M.MAV_FRAME_GLOBAL_TERRAIN_ALT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT])
def test_terrain_frames_are_one_frame_for_ardupilot_and_refused_by_px4(sent):
    assert ARDUPILOT.as_stored([item(sent)], 0)[0].frame == M.MAV_FRAME_GLOBAL_TERRAIN_ALT == ARDUPILOT.frames[sent]
    assert sent not in PX4.frames and PX4.as_stored([item(sent)], 0)[0] == item(sent)  # nothing stored


def test_px4_keeps_its_fields_per_command_and_wraps_the_yaw():
    wp = PX4.as_stored([item(M.MAV_FRAME_GLOBAL_RELATIVE_ALT, params=(3.0, 2.0, 7.0, math.nan))], 0)[0]
    assert (wp.param1, wp.param2, wp.param3) == (3.0, 2.0, 0.0) and math.isnan(wp.param4)  # no param3
    takeoff = PX4.as_stored([item(6, M.MAV_CMD_NAV_TAKEOFF, params=(15.0, 0.0, 0.0, -90.0))], 0)[0]
    assert takeoff.params == (0.0, 0.0, 0.0, 270.0)  # pitch dropped, yaw in [0, 360)
    loiter = PX4.as_stored([item(6, M.MAV_CMD_NAV_LOITER_TIME, params=(5.0, 3.0, 10.0, 0.5))], 0)[0]
    assert loiter.params == (5.0, 1.0, 10.0, 1.0)  # heading and exit flags as 0 / 1
    grip = MissionItem(0, M.MAV_FRAME_MISSION, M.MAV_CMD_DO_GRIPPER, 1.0, 0.0)
    assert PX4.as_stored([grip], 0)[0] == grip  # frame 2 keeps everything
    terrain = item(M.MAV_FRAME_GLOBAL_TERRAIN_ALT)
    assert PX4.as_stored([terrain], 0)[0] == terrain  # refused (UNSUPPORTED_FRAME): nothing to compare
    land = PX4.as_stored([item(6, M.MAV_CMD_NAV_LAND, params=(30.0, 1.7, 0.0, 725.0))], 0)[0]
    assert (land.param1, land.param2, round(land.param4, 3)) == (0.0, 1.0, 5.0)  # uint16 mode, yaw wrapped
    jump = MissionItem(0, M.MAV_FRAME_MISSION, M.MAV_CMD_DO_JUMP, -1.0, 3.9)
    assert PX4.as_stored([jump], 0)[0].params[:2] == (-1.0, 3.0)  # int16 target, uint16 repeat count
    fence = item(M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
                 params=(25.0, 1.0, 0.0, 0.0), mission_type=1)
    got = PX4.as_stored([fence], 1)[0]
    assert got.frame == M.MAV_FRAME_GLOBAL_INT and got.params == (25.0, 0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def px4_swarm():
    s = open_swarm(1, autopilot="px4")
    yield s
    s.stop()


def test_verify_passes_for_frame_3_items_px4_reads_back_in_frame_6_and_fails_on_a_real_difference(px4_swarm):
    """Our PX4 personality stores as PX4 does (the items come back in frame 6): the upload of frame-3
    items verifies; a vehicle that then holds another altitude than sent fails the verify, naming it."""
    plan = list(renumber([MissionItem(0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_WAYPOINT, 0.0, 2.0, 0.0,
                                      math.nan, LAT + 10 * i, LON, 10.0 + i) for i in range(8)], 0))
    url = f"udpin:127.0.0.1:{px4_swarm.ports(0)['api_remote']}"
    with MissionClient(url) as client:
        client.wait_vehicle(1, timeout_s=10)
        client.upload(plan, verify=True)
        back = client.download(0)
        assert {i.frame for i in back} == {M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}
        assert items_match(back, PX4.as_stored(plan, 0))
        personality = px4_swarm.vehicles[0].personality

        def one_metre_up(v, mission_type, items):
            return tuple(replace(i, z=i.z + 1.0) for i in items)

        px4_swarm.call(lambda: setattr(personality, "stored_plan", one_metre_up))
        try:
            with pytest.raises(MissionVerifyError, match="mission item 0 differs"):
                client.upload(plan, verify=True)
        finally:
            px4_swarm.call(lambda: delattr(personality, "stored_plan"))
