"""Mission execution, modes and the gripper's chain of custody, in-process at ``speedup = max``."""

from __future__ import annotations

import numpy as np
import pytest
from sim_harness import NET_SPEEDUP, connect, mission, recv, run_until, start_mission

from sim.wire import modes


def test_waypoints_hold_jump_speed_and_item_reached_as_px4(swarms):
    s = swarms(1)
    v = s.vehicle(0)
    rows = [(22, 0, 0, 10, ()), (16, 40, 0, 10, (3.0,)), (178, None, None, None, (1, 9.0)),
            (16, 40, 60, 10, ()), (177, None, None, None, (1, 1)), (19, 0, 0, 10, (4.0,))]
    v.inbox.load_plan(mission(s.config.home, rows))
    reached, speeds, t_reached = [], [], {}
    s.listeners.append(lambda ev: None)
    orig = v.item_reached

    def spy(seq):
        reached.append(seq)
        t_reached.setdefault(seq, []).append(s.t)
        orig(seq)

    v.item_reached = spy
    start_mission(s)
    assert run_until(s, lambda: (speeds.append(float(np.hypot(*s.kin.vel[0, :2]))) or v.nav.state == 5), 200)
    # DO_JUMP (item 4, not reported: control flow) back to item 1 once: 1..3 twice, then 5
    assert reached == [0, 1, 2, 3, 1, 2, 3, 5]
    assert max(speeds) > 8.5 and max(speeds) <= 9.0 + 1e-6  # DO_CHANGE_SPEED 9 m/s
    arrive_1 = t_reached[0][0]
    assert t_reached[1][0] - arrive_1 >= 3.0  # hold 3 s at item 1 (plus the flight there)
    assert v.mode == modes.AUTO_LOITER and v.airborne  # no land item: PX4 holds


def test_mission_current_and_item_reached_on_the_wire(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    v = s.vehicle(0)
    plan = mission(s.config.home, [(16, 0, 0, 5, ()), (16, 10, 0, 5, ()), (21, 10, 0, 0, ())])
    s.call(lambda: v.inbox.load_plan(plan))
    conn = connect(s)
    assert recv(conn, "MISSION_CURRENT", where=lambda m: m.mission_state == 0 and m.total == 3)  # PX4: no state
    s.call(lambda: start_mission(s))
    seen = []
    for _ in range(3):
        m = recv(conn, "MISSION_ITEM_REACHED", 20, where=lambda m: m.seq not in seen)
        assert m is not None
        seen.append(m.seq)
    assert seen == [0, 1, 2]
    assert recv(conn, "MISSION_CURRENT", 20, where=lambda m: (m.seq, m.mission_state) == (2, 0)) is not None
    assert s.wait_for(lambda: not v.armed, 20)
    conn.close()


def test_gripper_relay_keeps_the_chain_of_custody(swarms):
    s = swarms(2)
    s.add_parcel("p7", enu=(0.0, 0.0, 0.0))
    a, b = s.vehicle(0), s.vehicle(1)
    drop = (30.0, 0.0)
    # vehicle 1 grabs at its home, flies to the relay point, lands, releases
    a.inbox.load_plan(mission(s.config.home, [(211, None, None, None, (1, 1)), (16, 30, 0, 10, ()),
                                        (21, 30, 0, 0, ()), (211, None, None, None, (1, 0))]))
    start_mission(s, 0)
    assert run_until(s, lambda: a.nav.state == 5, 120)
    assert a.gripper.parcel is None
    assert s.parcels()["p7"]["holder"] is None
    assert np.allclose(s.parcels()["p7"]["position"][:2], drop, atol=2.5)
    # vehicle 2 (home 5 m east of vehicle 1's) picks it up there and releases it in flight over home
    home_b = b.home_enu
    b.inbox.load_plan(mission(s.config.home, [(16, 30, 0, 2, ()), (21, 30, 0, 0, ()), (211, None, None, None, (1, 1)),
                                        (16, home_b[0], 0, 8, ()), (211, None, None, None, (1, 0))]))
    start_mission(s, 1)
    assert run_until(s, lambda: b.nav.state == 5, 120)
    chain = s.custody("p7")
    assert [(e["action"], e["vehicle"]) for e in chain] == [("placed", None), ("grabbed", 1), ("released", 1),
                                                           ("grabbed", 2), ("released", 2)]
    assert chain[-1]["release_alt_m"] > 7 and abs(chain[-1]["x"] - home_b[0]) < 2.5
    assert abs(chain[2]["lat"] - chain[3]["lat"]) < 3e-5  # picked up where it was dropped


def test_grab_with_nothing_in_reach_fails_and_says_so(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    s.add_parcel("far", enu=(100.0, 0.0, 0.0))
    conn = connect(s)
    conn.mav.command_long_send(1, 1, 211, 0, 1, 1, 0, 0, 0, 0, 0)
    texts, ack = [], None
    for _ in range(100):
        m = recv(conn, ["COMMAND_ACK", "STATUSTEXT"], 5)
        assert m is not None
        if m.get_type() == "STATUSTEXT":
            texts.append(m.text)
        elif m.command == 211:
            ack = m
            break
    assert ack.result == 4  # FAILED
    assert any("no parcel in reach" in t for t in texts)  # the STATUSTEXT that says why comes first
    assert s.parcels()["far"]["holder"] is None
    conn.close()


def test_mission_mode_without_mission_is_not_available_and_param_changes_behaviour(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s)
    conn.mav.command_long_send(1, 1, 176, 0, 1, 4, 4, 0, 0, 0, 0)  # PX4: TEMPORARILY_REJECTED, not DENIED
    assert recv(conn, "COMMAND_ACK", where=lambda m: m.command == 176).result == 1
    conn.mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", 6.0, 9)
    pv = recv(conn, "PARAM_VALUE", where=lambda m: m.param_id == "MIS_TAKEOFF_ALT")
    assert abs(pv.param_value - 6.0) < 1e-6
    conn.mav.param_request_read_send(1, 1, b"RTL_RETURN_ALT", -1)
    assert recv(conn, "PARAM_VALUE", where=lambda m: m.param_id == "RTL_RETURN_ALT").param_value == 60.0
    conn.mav.param_request_list_send(1, 1)
    names = set()
    for _ in range(200):
        m = recv(conn, "PARAM_VALUE", 2.0)
        if m is None:
            break
        names.add(m.param_id)
        if len(names) == m.param_count:
            break
    assert {"MIS_TAKEOFF_ALT", "MPC_XY_CRUISE", "RTL_RETURN_ALT", "COM_DISARM_LAND", "BAT_CRIT_THR"} <= names
    conn.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    conn.mav.command_long_send(1, 1, 22, 0, 0, 0, 0, float("nan"), 0, 0, float("nan"))
    assert s.wait_for(lambda: s.vehicle(0).mode == modes.AUTO_LOITER and s.vehicle(0).airborne
                      and s.vehicle(0).nav.v.kin.pos[0, 2] > 5.5, 20)
    assert abs(s.state(0)["relative_alt"] - 6.0) < 0.5
    conn.close()


def test_set_message_interval_really_changes_the_rate(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s)

    def rate(name, window_ms=4000):
        first = recv(conn, name, 5)
        n, last = 0, first
        while last is not None and last.time_boot_ms - first.time_boot_ms < window_ms:
            last = recv(conn, name, 5)
            n += 1
        return n / ((last.time_boot_ms - first.time_boot_ms) / 1000.0)

    assert 4.0 <= rate("GLOBAL_POSITION_INT") <= 6.0  # PX4 default 5 Hz
    conn.mav.command_long_send(1, 1, 511, 0, 33, 50000, 0, 0, 0, 0, 0)  # 20 Hz
    assert recv(conn, "COMMAND_ACK", where=lambda m: m.command == 511).result == 0
    assert 18.0 <= rate("GLOBAL_POSITION_INT") <= 22.0
    conn.mav.command_long_send(1, 1, 511, 0, 33, -1, 0, 0, 0, 0, 0)  # off
    recv(conn, "COMMAND_ACK", where=lambda m: m.command == 511)
    conn.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.2)
    while conn.recv_match(blocking=False) is not None:
        pass
    assert recv(conn, "GLOBAL_POSITION_INT", 1.0) is None
    conn.close()


def test_do_set_mission_current_jumps_and_offboard_follows_setpoints(swarms):
    s = swarms(1, speedup=5).start()  # OFFBOARD wants setpoints within 1 s of simulated time
    v = s.vehicle(0)
    plan = mission(s.config.home, [(16, 0, 0, 5, ()), (16, 30, 0, 5, ()), (16, 0, 30, 5, ())])
    s.call(lambda: v.inbox.load_plan(plan))
    conn = connect(s)
    conn.mav.command_long_send(1, 1, 224, 0, 2, 0, 0, 0, 0, 0, 0)
    assert recv(conn, "COMMAND_ACK", where=lambda m: m.command == 224).result == 0
    assert recv(conn, "MISSION_CURRENT", where=lambda m: m.seq == 2) is not None
    conn.mav.command_long_send(1, 1, 224, 0, 7, 0, 0, 0, 0, 0, 0)
    assert recv(conn, "COMMAND_ACK", where=lambda m: m.command == 224).result == 2
    s.call(lambda: start_mission(s))
    assert s.wait_for(lambda: v.nav.state == 5, 30)
    assert v.nav.reached == 2 and abs(s.state(0)["enu"][1] - 30) < 2.5  # items 0 and 1 skipped
    # OFFBOARD: refused without setpoints, then follows LOCAL_NED position setpoints (x north, z down)
    conn.mav.command_long_send(1, 1, 176, 0, 1, 6, 0, 0, 0, 0, 0)
    assert recv(conn, "COMMAND_ACK", where=lambda m: m.command == 176).result == 2
    for _ in range(5):
        conn.mav.set_position_target_local_ned_send(0, 1, 1, 1, 0b110111111000, 10, -5, -8, 0, 0, 0, 0, 0, 0, 0, 0)
    assert s.wait_for(lambda: s.vehicle(0).offboard_seen_s > 0, 5)
    conn.mav.command_long_send(1, 1, 176, 0, 1, 6, 0, 0, 0, 0, 0)
    assert recv(conn, "COMMAND_ACK", where=lambda m: m.command == 176).result == 0
    conn.mav.set_position_target_local_ned_send(0, 1, 1, 1, 0b110111111000, 10, -5, -8, 0, 0, 0, 0, 0, 0, 0, 0)
    assert s.wait_for(lambda: np.linalg.norm(v.kin.pos[0] - (v.home_enu + [-5, 10, 8])) < 0.5, 30)
    conn.close()


def test_headwind_costs_more_energy_than_tailwind(swarms):
    used = {}
    for wind in (-5.0, 5.0):  # east wind component; the flight goes east
        s = swarms(1, wind_en=(wind, 0.0))
        v = s.vehicle(0)
        v.inbox.load_plan(mission(s.config.home, [(16, 0, 0, 10, ()), (16, 150, 0, 10, ())]))
        start_mission(s)
        assert run_until(s, lambda v=v: v.nav.state == 5, 200)
        used[wind] = s.energy(0)["move_j"]
    assert used[-5.0] > used[5.0] * 1.3


@pytest.mark.parametrize("grab", ["hover", "land"])
def test_a_delivery_leg_built_by_missions_moves_the_parcel(swarms, grab):
    """``missions.builder.delivery_mission`` flown by the simulator: the parcel goes pickup -> drop-off."""
    from missions.builder import delivery_mission
    from planner.geo import Origin

    s = swarms(1)
    v = s.vehicle(0)
    origin = Origin(*s.config.home)
    s.add_parcel("leg-1", enu=(30.0, 0.0, 0.0))
    leg = delivery_mission(origin, (0.0, 0.0), (30.0, 0.0), (30.0, 40.0), lambda a, b: np.array([a, b]),
                           cruise_alt_m=10.0, grab=grab)
    v.inbox.load_plan(list(leg.items))
    start_mission(s)
    assert run_until(s, lambda: v.nav.state == 5 and not v.armed, 400)
    chain = s.custody("leg-1")
    assert [(e["action"], e["vehicle"]) for e in chain] == [("placed", None), ("grabbed", 1), ("released", 1)]
    assert abs(chain[-1]["x"] - 30.0) < 2.5 and abs(chain[-1]["y"] - 40.0) < 2.5
    assert np.hypot(*v.kin.pos[0, :2]) < 2.5  # back home, landed


def test_pymavlink_mavutil_helpers_drive_the_px4_modes(swarms):
    s = swarms(1, speedup=NET_SPEEDUP, params={"RTL_RETURN_ALT": 8.0}).start()
    m = connect(s)
    assert m.wait_heartbeat(timeout=5) is not None and m.flightmode == "LOITER"

    def mode_becomes(name):
        hb = recv(m, "HEARTBEAT", 5, where=lambda h: mavutil_mode(h) == name)
        return hb is not None

    def mavutil_mode(hb):
        from pymavlink import mavutil
        return mavutil.interpret_px4_mode(hb.base_mode, hb.custom_mode)

    m.arducopter_arm()
    assert m.motors_armed_wait() is None and s.state(0)["armed"]
    m.set_mode_px4("TAKEOFF", None, None)
    assert mode_becomes("TAKEOFF") and mode_becomes("LOITER")  # takeoff completes into Hold
    s.call(lambda: s.vehicle(0).inbox.load_plan(mission(s.config.home, [(16, 0, 0, 5, ()), (16, 20, 0, 5, ())])))
    m.set_mode_auto()  # MISSION_START
    assert mode_becomes("MISSION")
    m.set_mode_loiter()  # NAV_LOITER_UNLIM as a command
    assert mode_becomes("LOITER")
    m.set_mode_rtl()
    assert mode_becomes("RTL")
    assert s.wait_for(lambda: not s.vehicle(0).armed, 30)
    m.close()
