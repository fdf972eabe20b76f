"""Conformance: each exchange the recordings of the real autopilots show, replayed against our simulator's
personality over real UDP, compared message by message (what is sent, in which order, which fields).

The recordings are ``shared/reference/px4-v1.15.4-sitl-wire.md`` (PX4 v1.15.4 SITL, SIH quadrotor) and
``shared/reference/ardupilot-copter-4.5.7-wire.md`` (ArduCopter 4.5.7 SITL). Each test names the part it
replays; where a recording says less than a message-by-message account (an order it does not give, a
value it does not print), the test says so and what it relies on instead (the autopilot's source).
"""

from __future__ import annotations

import math

import pytest
from pymavlink import mavutil
from sim_harness import NET_SPEEDUP
from wire_replay import NAN, Text, WireRecorder, assert_sequence, messages

from missions.items import MissionItem
from planner.geo import Origin, enu_to_geodetic

M = mavutil.mavlink
PX4_RECORDING = "px4-v1.15.4-sitl-wire.md"
ARDUPILOT_RECORDING = "ardupilot-copter-4.5.7-wire.md"
PX4_LOITER, PX4_MISSION = 0x03040000, 0x04040000  # AUTO.LOITER, AUTO.MISSION (px4_custom_mode.h)


def _at(home, east_m: float, north_m: float) -> tuple[float, float]:
    lat, lon, _ = enu_to_geodetic(east_m, north_m, 0.0, Origin(*home))
    return float(lat), float(lon)


def _eight_items(home, frame: int, leg_m: float = 80.0) -> list[MissionItem]:
    """Take-off, six waypoints ``leg_m`` apart, land: the recordings' eight-item plan."""
    lat, lon = _at(home, 0.0, 0.0)
    items = [MissionItem.at(0, M.MAV_CMD_NAV_TAKEOFF, lat, lon, 10.0, frame=frame,
                            params=(0, 0, 0, math.nan), current=1)]
    for k in range(1, 7):
        lat, lon = _at(home, 0.0, leg_m * k)
        items.append(MissionItem.at(k, M.MAV_CMD_NAV_WAYPOINT, lat, lon, 10.0, frame=frame,
                                    params=(0, 0, 0, math.nan)))
    items.append(MissionItem.at(7, M.MAV_CMD_NAV_LAND, lat, lon, 0.0, frame=frame, params=(0, 0, 0, math.nan)))
    return items


@pytest.fixture
def recorder(swarms, request):
    """A started swarm of one vehicle (``autopilot`` from the test's parametrisation, PX4 by default)
    and a recording ground station on its GCS link."""
    autopilot = getattr(request, "param", "px4")
    s = swarms(1, autopilot=autopilot, speedup=NET_SPEEDUP).start()
    r = WireRecorder(s)
    assert r.wait("HEARTBEAT", timeout_s=10) is not None
    yield r
    r.close()


def test_px4_reads_items_back_in_the_int_frames(recorder):
    """PX4, "Mission storage: what is read back": eight items uploaded in frame 3 with MISSION_ITEM_INT
    read back in frame 6, x / y / z identical, a NaN param4 NaN, the take-off item with current 1."""
    plan = _eight_items(recorder.swarm.config.home, M.MAV_FRAME_GLOBAL_RELATIVE_ALT)
    start = recorder.mark()
    assert recorder.upload(plan).type == M.MAV_MISSION_ACCEPTED
    assert recorder.download() is not None
    got = messages(recorder.since(start), {
        "MISSION_REQUEST_INT": ("seq",), "MISSION_REQUEST": ("seq",), "MISSION_ACK": ("type",),
        "MISSION_COUNT": ("count",),
        "MISSION_ITEM_INT": ("seq", "frame", "command", "x", "y", "z", "param4", "current"),
    })
    recorded = [("MISSION_REQUEST_INT", {"seq": k}) for k in range(8)] + [
        ("MISSION_ACK", {"type": 0}), ("MISSION_COUNT", {"count": 8})] + [
        ("MISSION_ITEM_INT", {"seq": it.seq, "frame": M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, "command": it.command,
                              "x": it.x, "y": it.y, "z": it.z, "param4": NAN, "current": int(it.seq == 0)})
        for it in plan]
    assert_sequence(got, recorded, f"{PX4_RECORDING}, mission storage")


def _first_waypoint_at(home, north_m: float) -> list[MissionItem]:
    """A waypoint ``north_m`` north of home, then a landing there (frame 3, as recorded)."""
    lat, lon = _at(home, 0.0, north_m)
    return [MissionItem.at(0, M.MAV_CMD_NAV_WAYPOINT, lat, lon, 20.0, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                           current=1),
            MissionItem.at(1, M.MAV_CMD_NAV_LAND, lat, lon, 0.0, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT)]


def test_px4_denies_mission_start_when_the_first_waypoint_is_too_far(recorder):
    """PX4, "Mission feasibility is checked on upload ...": a first waypoint more than MIS_DIST_1WP
    (900 m) away is accepted by the upload (MISSION_ACK 0) and then warned of, "First waypoint too far
    away", and MISSION_START is answered COMMAND_ACK result 2 with "Mission start denied! No valid
    mission". The recording names the texts as console lines; that both go out as STATUSTEXT (severity 2,
    ``mavlink_log_critical``, PX4's marker tab at the end), and the warning after the ACK, is PX4's
    source (``FeasibilityChecker.cpp``, ``Commander.cpp``). The recording gives no order for the denial's
    ACK and text, so those two are compared as a set. A first waypoint at 850 m is feasible."""
    home = recorder.swarm.config.home
    start = recorder.mark()
    assert recorder.upload(_first_waypoint_at(home, 1200.0)).type == M.MAV_MISSION_ACCEPTED
    assert recorder.wait("STATUSTEXT", timeout_s=5) is not None
    got = messages(recorder.since(start), {"MISSION_REQUEST_INT": ("seq",), "MISSION_ACK": ("type",),
                                           "STATUSTEXT": ("severity", "text")})
    too_far = Text(r"First waypoint too far away: 1(19[5-9]|20[0-5])m, 900 max\t")
    assert_sequence(got, [("MISSION_REQUEST_INT", {"seq": 0}), ("MISSION_REQUEST_INT", {"seq": 1}),
                          ("MISSION_ACK", {"type": 0}), ("STATUSTEXT", {"severity": 2, "text": too_far})],
                    f"{PX4_RECORDING}, first waypoint too far")
    start = recorder.mark()
    assert recorder.command(M.MAV_CMD_MISSION_START, 0, 0).result == M.MAV_RESULT_DENIED
    assert recorder.wait_sim(1.5)  # a HEARTBEAT at least
    got = messages(recorder.since(start), {"COMMAND_ACK": ("command", "result"), "STATUSTEXT": ("severity", "text"),
                                           "HEARTBEAT": ("custom_mode", "armed")})
    assert sorted(got, key=repr) == sorted([
        ("COMMAND_ACK", {"command": 300, "result": 2}),
        ("STATUSTEXT", {"severity": 2, "text": "Mission start denied! No valid mission\t"}),
        ("HEARTBEAT", {"custom_mode": PX4_LOITER, "armed": False})], key=repr), got  # nothing else happens
    # the mission mode is "currently not available" (TEMPORARILY_REJECTED), as PX4 v1.15.4 SITL answered
    # a ground station's DO_SET_MODE before its navigator had a valid mission
    start = recorder.mark()
    assert recorder.command(M.MAV_CMD_DO_SET_MODE, 1, 4, 4).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert recorder.wait_sim(0.5)  # the text and the ACK in either order (the recording gives none)
    texts = [r.msg.text for r in recorder.since(start) if r.type == "STATUSTEXT"]
    assert texts == ["Switching to Mission is currently not available\t"], texts
    start = recorder.mark()
    assert recorder.upload(_first_waypoint_at(home, 850.0)).type == M.MAV_MISSION_ACCEPTED
    assert recorder.command(M.MAV_CMD_MISSION_START, 0, 0).result == M.MAV_RESULT_ACCEPTED
    assert not [r for r in recorder.since(start) if r.type == "STATUSTEXT" and "too far" in r.msg.text]


def _fly_px4_mission(recorder) -> tuple[int, int]:
    """Upload the eight items, arm from LOITER on the ground, MISSION_START (params 0, 0), and receive
    until the last item has been reached and its repeats are over; the marks after the upload and after
    the arming."""
    plan = _eight_items(recorder.swarm.config.home, M.MAV_FRAME_GLOBAL_RELATIVE_ALT)
    assert recorder.upload(plan).type == M.MAV_MISSION_ACCEPTED
    uploaded = recorder.mark()
    assert recorder.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED
    armed_at = recorder.mark()
    assert recorder.command(M.MAV_CMD_MISSION_START, 0, 0).result == M.MAV_RESULT_ACCEPTED
    assert recorder.wait("MISSION_ITEM_REACHED", lambda m: m.seq == 7, timeout_s=60) is not None
    assert recorder.wait_sim(12.0)
    return uploaded, armed_at


def test_px4_flies_a_mission_as_recorded(recorder):
    """PX4, "Flying a mission (arm, then MISSION_START)": the ACKs, the vehicle switching itself to
    AUTO.MISSION with system_status 4, EXTENDED_SYS_STATE's landed_state 1 (ON_GROUND) armed on the
    ground, 3 (TAKEOFF), then 2 (IN_AIR), MISSION_CURRENT with ``mission_state`` 0 and ``total`` 8 and its
    seq advancing item by item, and MISSION_ITEM_REACHED once when an item is reached and then about once
    a second for the next ~10 s with the same seq (PX4's ``MavlinkMissionManager::send``: "send the
    reached message another 10 times", at its 1 Hz rate)."""
    uploaded, _ = _fly_px4_mission(recorder)
    flight = recorder.since(uploaded)
    acks = messages(flight, {"COMMAND_ACK": ("command", "result")})
    assert_sequence(acks, [("COMMAND_ACK", {"command": 400, "result": 0}),
                           ("COMMAND_ACK", {"command": 300, "result": 0})], f"{PX4_RECORDING}, arming")
    modes = messages(recorder.received, {"HEARTBEAT": ("custom_mode", "system_status")})  # from boot
    assert_sequence(modes[:3], [("HEARTBEAT", {"custom_mode": PX4_LOITER, "system_status": 3}),
                                ("HEARTBEAT", {"custom_mode": PX4_LOITER, "system_status": 4}),
                                ("HEARTBEAT", {"custom_mode": PX4_MISSION, "system_status": 4})],
                    f"{PX4_RECORDING}, MISSION_START switches to AUTO.MISSION")
    # from boot: our vehicle lifts off as soon as MISSION_START is taken, so "armed on the ground" may
    # fall between two 1 Hz messages (PX4 spools its motors up first)
    landed = messages(recorder.received, {"EXTENDED_SYS_STATE": ("landed_state",)})
    assert_sequence(landed[:3], [("EXTENDED_SYS_STATE", {"landed_state": k}) for k in (1, 3, 2)],
                    f"{PX4_RECORDING}, EXTENDED_SYS_STATE")
    current = messages(flight, {"MISSION_CURRENT": ("seq", "total", "mission_state")})
    assert_sequence(current, [("MISSION_CURRENT", {"seq": k, "total": 8, "mission_state": 0}) for k in range(8)],
                    f"{PX4_RECORDING}, MISSION_CURRENT")
    reached = [r for r in flight if r.type == "MISSION_ITEM_REACHED"]
    assert [seq for k, seq in enumerate(r.msg.seq for r in reached)
            if k == 0 or seq != reached[k - 1].msg.seq] == list(range(8))
    for seq in range(8):
        times = [r.t_s for r in reached if r.msg.seq == seq]
        gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
        assert len(times) == 11, (seq, times)  # once, then another 10 times
        # the repeats go out at the 1 Hz rate limiter of PX4's MavlinkMissionManager::send, whose phase
        # does not depend on the reach, never in the cycle that sent the first: 0-1 s after it (once
        # the same instant here, 3.98, 3.98, 4.979, ..., before the simulator kept that rule), then a
        # second apart
        assert 0.0 < gaps[0] <= 1.05 and all(0.95 <= g <= 1.2 for g in gaps[1:]), (seq, times)


@pytest.mark.parametrize("recorder", ["ardupilot"], indirect=True)
def test_ardupilot_changes_mode_without_a_statustext(recorder):
    """ArduCopter, "Set GUIDED: COMMAND_LONG 176 (DO_SET_MODE) param1 1, param2 4 -> ACK 0, HEARTBEAT
    custom_mode 4": no STATUSTEXT (``Copter::set_mode`` announces only a refusal). The recording puts the
    ACK first; ours is sent after the HEARTBEAT the change causes, so the two are compared apart."""
    start = recorder.mark()
    assert recorder.command(M.MAV_CMD_DO_SET_MODE, 1, 4).result == 0
    assert recorder.wait_sim(1.5)
    window = recorder.since(start)
    assert_sequence(messages(window, {"COMMAND_ACK": ("command", "result"), "STATUSTEXT": ("text",)}),
                    [("COMMAND_ACK", {"command": 176, "result": 0})], f"{ARDUPILOT_RECORDING}, set GUIDED")
    assert messages(window, {"HEARTBEAT": ("custom_mode",)})[-1] == ("HEARTBEAT", {"custom_mode": 4})


def _ardupilot_plan(home, last: int, waypoints: int = 5, leg_m: float = 50.0) -> list[MissionItem]:
    """Seq 0 the home (replaced by the vehicle's), a take-off to 20 m, ``waypoints`` waypoints ``leg_m``
    apart, then ``last`` (RTL or LAND) where the last waypoint is."""
    lat, lon = _at(home, 0.0, 0.0)
    items = [MissionItem.at(0, M.MAV_CMD_NAV_WAYPOINT, lat, lon, home[2], frame=M.MAV_FRAME_GLOBAL_INT, current=1),
             MissionItem.at(1, M.MAV_CMD_NAV_TAKEOFF, lat, lon, 20.0, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)]
    for k in range(2, 2 + waypoints):
        lat, lon = _at(home, 0.0, leg_m * (k - 1))
        items.append(MissionItem.at(k, M.MAV_CMD_NAV_WAYPOINT, lat, lon, 20.0,
                                    frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT))
    items.append(MissionItem.at(2 + waypoints, last, lat, lon, 0.0, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT))
    return items


def _ardupilot_takeoff_then_auto(recorder, plan) -> int:
    """As recorded: upload, GUIDED, arm, take off to 20 m, AUTO; the mark before AUTO is sent."""
    assert recorder.wait_sim(3.0)  # "ArduPilot Ready" (mission storage up) at 2.2 s
    assert recorder.upload(plan).type == M.MAV_MISSION_ACCEPTED
    assert recorder.command(M.MAV_CMD_DO_SET_MODE, 1, 4).result == 0  # GUIDED
    assert recorder.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    assert recorder.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 20).result == 0
    assert recorder.wait("GLOBAL_POSITION_INT", lambda m: m.relative_alt > 19_500, timeout_s=30) is not None
    auto = recorder.mark()
    assert recorder.command(M.MAV_CMD_DO_SET_MODE, 1, 3).result == 0  # AUTO
    return auto


@pytest.mark.parametrize("recorder", ["ardupilot"], indirect=True)
def test_ardupilot_reports_each_item_once_in_the_recorded_order(recorder):
    """ArduCopter, "Flying a mission": per item MISSION_ITEM_REACHED seq (once: ArduPilot does not repeat
    it), STATUSTEXT "Reached command #N" and "Mission: N+1 WP" (or "RTL"), and MISSION_CURRENT with the
    new seq. The take-off item is done at once (the vehicle is at its altitude already). The recording
    places "Mission: 1 Takeoff" after AUTO's ACK; the COMMAND_ACK is not compared (our simulator
    acknowledges a command after its effects)."""
    plan = _ardupilot_plan(recorder.swarm.config.home, M.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    auto = _ardupilot_takeoff_then_auto(recorder, plan)
    assert recorder.wait("MISSION_CURRENT", lambda m: m.seq == 7, timeout_s=60) is not None
    assert recorder.wait_sim(2.0)  # nothing more of item 6
    got = messages(recorder.since(auto), {"MISSION_ITEM_REACHED": ("seq",), "STATUSTEXT": ("text",),
                                          "MISSION_CURRENT": ("seq", "mission_state")})
    if got[0] == ("MISSION_CURRENT", {"seq": 1, "mission_state": 2}):
        got = got[1:]  # streamed before AUTO: not started yet
    recorded = [("STATUSTEXT", {"text": "Mission: 1 Takeoff"}), ("MISSION_CURRENT", {"seq": 1, "mission_state": 3})]
    for n in range(1, 7):
        after = "RTL" if n == 6 else "WP"
        recorded += [("MISSION_ITEM_REACHED", {"seq": n}), ("STATUSTEXT", {"text": f"Reached command #{n}"}),
                     ("STATUSTEXT", {"text": f"Mission: {n + 1} {after}"}),
                     ("MISSION_CURRENT", {"seq": n + 1, "mission_state": 3})]
    assert_sequence(got, recorded, f"{ARDUPILOT_RECORDING}, flying a mission")


@pytest.mark.parametrize("recorder", ["ardupilot"], indirect=True)
def test_ardupilot_resets_the_mission_after_a_nav_land_end(recorder):
    """ArduCopter, "A mission that ends with NAV_LAND (21)" (take-off, 6 WP, LAND): "Mission: 8 Land" with
    MISSION_CURRENT seq 8; no MISSION_ITEM_REACHED for the LAND item; "SIM Hit ground at 0.48 m/s";
    system_status 4 -> 3; "Disarming motors" (base_mode's armed bit cleared) about 0.5 s later; then at
    once "Mission: 1 Takeoff" and MISSION_CURRENT seq 1 with mission_state 3 (ACTIVE), disarmed."""
    plan = _ardupilot_plan(recorder.swarm.config.home, M.MAV_CMD_NAV_LAND, waypoints=6)
    auto = _ardupilot_takeoff_then_auto(recorder, plan)
    assert recorder.wait("STATUSTEXT", lambda m: m.text == "Disarming motors", timeout_s=60) is not None
    assert recorder.wait_sim(3.0)
    assert [r.msg.text for r in recorder.since(auto) if r.type == "STATUSTEXT"].count("Mission: 1 Takeoff") == 2
    got = messages(recorder.received, {"STATUSTEXT": ("text",), "MISSION_ITEM_REACHED": ("seq",),
                                       "MISSION_CURRENT": ("seq", "mission_state"),
                                       "HEARTBEAT": ("system_status", "armed")})
    land = got.index(("STATUSTEXT", {"text": "Mission: 8 Land"}))
    recorded = [("STATUSTEXT", {"text": "Mission: 8 Land"}), ("MISSION_CURRENT", {"seq": 8, "mission_state": 3}),
                ("STATUSTEXT", {"text": Text(r"SIM Hit ground at \d+\.\d{6} m/s")}),
                ("HEARTBEAT", {"system_status": 3, "armed": True}), ("STATUSTEXT", {"text": "Disarming motors"}),
                ("HEARTBEAT", {"system_status": 3, "armed": False}), ("STATUSTEXT", {"text": "Mission: 1 Takeoff"}),
                ("MISSION_CURRENT", {"seq": 1, "mission_state": 3})]
    assert_sequence(got[land:], recorded, f"{ARDUPILOT_RECORDING}, a mission that ends with NAV_LAND")
    texts = {r.msg.text: r.t_s for r in recorder.received if r.type == "STATUSTEXT"}
    hit_ground = next(t for text, t in texts.items() if text.startswith("SIM Hit ground"))
    assert 0.3 <= texts["Disarming motors"] - hit_ground <= 0.8


@pytest.mark.parametrize("recorder", ["ardupilot"], indirect=True)
def test_ardupilot_streams_ekf_status_report_and_extended_sys_state_only_when_asked(recorder):
    """ArduCopter, "Telemetry it sends (REQUEST_DATA_STREAM all at 4 Hz)": EKF_STATUS_REPORT about 4 Hz
    among the rest (its flags are not in the recording: 831, EKF3 navigating on GPS, from the source);
    "No EXTENDED_SYS_STATE unless asked for with MAV_CMD_SET_MESSAGE_INTERVAL (511) for message 245".
    We do not read REQUEST_DATA_STREAM: the 4 Hz is our default."""
    recorder.conn.mav.request_data_stream_send(recorder.sysid, 1, M.MAV_DATA_STREAM_ALL, 4, 1)
    start = recorder.mark()
    assert recorder.wait_sim(10.0)
    window = recorder.since(start)
    ekf = [r for r in window if r.type == "EKF_STATUS_REPORT"]
    assert 36 <= len(ekf) <= 44, len(ekf)  # 10 s at about 4 Hz
    assert messages(window, {"EKF_STATUS_REPORT": ("flags",), "EXTENDED_SYS_STATE": ("landed_state",)}) == [
        ("EKF_STATUS_REPORT", {"flags": 831})]
    assert recorder.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, 245, 1e6).result == 0
    assert recorder.wait("EXTENDED_SYS_STATE", timeout_s=5) is not None
