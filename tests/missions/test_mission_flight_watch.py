"""missions.flight_watch on its own (sans-I/O): which reports end a followed mission and which do not."""

from __future__ import annotations

from missions_fixtures import encode
from pymavlink.dialects.v20 import common as mavlink

from missions.flight_watch import FlightWatch
from missions.modes import ARDUPILOT, PX4, Meaning, mode_command

VEHICLE = (1, 1)


def hb(family: str, mode: str, status: int = 4, armed: bool = True):
    cmd = mode_command(family, mode)
    autopilot = 3 if family == ARDUPILOT else 12
    return encode(mavlink.MAVLink_heartbeat_message(2, autopilot, cmd.base_mode | (128 if armed else 0),
                                                    cmd.custom_mode, status, 3), VEHICLE)


def feed(watch: FlightWatch, *msgs):
    return [watch.on_message(m) for m in msgs]


def test_the_plans_own_rtl_item_and_a_planned_landing_are_no_failure():
    w = FlightWatch(1, commands=(22, 16, 21, 22, 16, 20))  # take-off, wp, land (grab), take-off, wp, RTL
    assert feed(w, hb(PX4, "MISSION"), hb(PX4, "MISSION")) == [None, None]
    w.on_current(2)
    landed = encode(mavlink.MAVLink_extended_sys_state_message(0, 1), VEHICLE)
    assert feed(w, encode(mavlink.MAVLink_extended_sys_state_message(0, 2), VEHICLE), landed) == [None, None]
    w.on_current(5)
    assert feed(w, hb(PX4, "RTL")) == [None]  # PX4 switches to RTL for a mission's RTL item


def test_a_failsafe_rtl_a_landing_away_and_an_emergency_are_reported_once():
    w = FlightWatch(1, commands=(22, 16, 16, 16))
    w.on_current(1)
    assert feed(w, hb(ARDUPILOT, "AUTO"), encode(mavlink.MAVLink_statustext_message(2, b"Radio Failsafe"),
                                                VEHICLE)) == [None, None]
    problem = w.on_message(hb(ARDUPILOT, "RTL"))
    assert problem == ("system 1 switched to RTL by itself (a failsafe, at mission item 1) "
                       "(last message: Radio Failsafe)")
    assert w.on_message(hb(ARDUPILOT, "LAND")) is None  # once

    away = FlightWatch(2, commands=(22, 16, 16))
    away.on_current(1)
    assert feed(away, hb(ARDUPILOT, "AUTO", status=4))[0] is None
    assert "landed at mission item 1, before the end" in away.on_message(hb(ARDUPILOT, "AUTO", status=3))

    hurt = FlightWatch(3, commands=(22, 16))
    assert "reports MAV_STATE_EMERGENCY" in hurt.on_message(hb(PX4, "MISSION", status=6))


def test_our_own_mode_switch_and_an_untouched_geofence_are_no_failure():
    w = FlightWatch(1, commands=(22, 16, 16))
    feed(w, hb(PX4, "MISSION"))
    w.expect_mode(Meaning.HOLD)  # the client does this before its own DO_SET_MODE
    assert w.on_message(hb(PX4, "LOITER")) is None
    fence_ok = encode(mavlink.MAVLink_sys_status_message(0x100000, 0x100000, 0x100000, 0, 0, 0, 0, 0, 0, 0, 0,
                                                         0, 0), VEHICLE)
    assert w.on_message(fence_ok) is None
    breach = encode(mavlink.MAVLink_sys_status_message(0x100000, 0x100000, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0),
                    VEHICLE)
    assert "breached its geofence (SYS_STATUS" in w.on_message(breach)


def test_a_failsafe_land_during_the_guided_take_off_is_reported_but_not_one_before_arming():
    """ArduCopter starts a mission in GUIDED (arm, then AUTO): a battery failsafe that strikes while it
    is still armed in GUIDED is a failsafe all the same; a switch to LAND of a vehicle on the ground,
    disarmed, is none."""
    w = FlightWatch(1, commands=(22, 16, 16))
    assert feed(w, hb(ARDUPILOT, "GUIDED"))[0] is None
    assert w.on_message(hb(ARDUPILOT, "LAND")) == "system 1 switched to LAND by itself (a failsafe, at mission item 0)"
    idle = FlightWatch(2, commands=(22, 16, 16))
    assert feed(idle, hb(ARDUPILOT, "GUIDED", armed=False), hb(ARDUPILOT, "LAND", armed=False)) == [None, None]
