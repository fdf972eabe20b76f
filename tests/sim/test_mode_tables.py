"""Both personalities' HEARTBEATs decode, through pymavlink's own tables (``mode_string_v10``), to the
mode the vehicle is in: the simulator's mode numbers are pymavlink's, not a copy that could drift."""

from __future__ import annotations

from pymavlink import mavutil

from sim.vehicle import build_message
from sim.vehicle.ardupilot import COPTER_MODES
from sim.wire import modes


def test_px4_heartbeats_decode_to_pymavlinks_names(swarms):
    v = swarms(1).vehicle(0)
    for mode in modes.MODES:
        v.mode = mode
        hb = build_message("HEARTBEAT", v)
        assert mavutil.mode_string_v10(hb) == (mode.wire or "UNKNOWN"), mode
        assert modes.mode_from_custom(hb.custom_mode) == mode


def test_arducopter_heartbeats_decode_to_pymavlinks_names(swarms):
    v = swarms(1, autopilot="ardupilot").vehicle(0)
    for number in (0, 2, 3, 4, 5, 6, 9, 16, 17):
        v.wire_mode = number
        hb = build_message("HEARTBEAT", v)
        assert hb.autopilot == 3 and mavutil.mode_string_v10(hb) == COPTER_MODES[number]
