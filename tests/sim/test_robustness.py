"""Issue 16 item 1: a vehicle survives any valid message; one vehicle's failure is that vehicle's;
the control channel bounds what a request may be; the command line refuses impossible inputs."""

from __future__ import annotations

import json
import math
import socket

import pytest
from sim_harness import NET_SPEEDUP, command, connect, recv

from sim.swarm.control import MAX_LINE, ControlChannel, ControlClient
from skyrelay.cli import main


def _param(conn, name: str, value: float):
    conn.mav.param_set_send(1, 1, name.encode(), value, 9)
    return recv(conn, "PARAM_VALUE", 5.0, where=lambda m: m.param_id == name)


def test_nan_takeoff_altitude_parameter_arm_takeoff_does_not_kill_the_swarm(swarms):
    # the three messages of issue 16: PARAM_SET MIS_TAKEOFF_ALT = NaN, arm, NAV_TAKEOFF with NaN altitude
    s = swarms(2, speedup=NET_SPEEDUP)
    s.start()
    conn = connect(s, 0)
    try:
        answer = _param(conn, "MIS_TAKEOFF_ALT", math.nan)
        assert answer is not None and answer.param_value == 2.5  # refused: the old value comes back
        assert command(conn, 400, 1).result == 0
        assert command(conn, 22, *[math.nan] * 7).result == 0
        assert s.wait_for(lambda: s.vehicle(0).mode.name == "AUTO.LOITER"
                          and abs(s.state(0)["relative_alt"] - 2.5) < 0.6, timeout_s=20)
        assert recv(conn, "GLOBAL_POSITION_INT", 3.0) is not None and s.error is None
    finally:
        conn.close()


@pytest.mark.parametrize("value", [-5.0, 1e30, math.inf, math.nan])
def test_out_of_range_param_set_is_refused_with_the_old_value(swarms, value):
    s = swarms(1, speedup=NET_SPEEDUP)
    s.start()
    conn = connect(s, 0)
    try:
        answer = _param(conn, "MPC_XY_CRUISE", value)
        assert answer is not None and answer.param_value == 5.0
        assert s.call(lambda: s.vehicle(0).params["MPC_XY_CRUISE"]) == 5.0
        assert any("param rejected: MPC_XY_CRUISE" in line for line in s.event_log(1))
        assert _param(conn, "MPC_XY_CRUISE", 7.0).param_value == 7.0  # a good value still goes in
    finally:
        conn.close()


def test_one_vehicles_failure_faults_only_that_vehicle(swarms, capsys):
    s = swarms(2)
    for v in s.vehicles:
        assert v.arm() is None
    s.run_for(1.0)

    def broken() -> None:
        raise RuntimeError("planted bug")

    s.vehicles[0].slow_tick = broken   # fails in the per-tick work of vehicle 1 (sysid 1)
    s.kin.target[1] = math.nan        # a NaN that reached the shared arrays: vehicle 2
    s.run_for(3.0)
    assert s.vehicles[0].crashed and s.vehicles[1].crashed
    log = "\n".join(s.event_log())
    assert "vehicle 1: simulator error in slow tick: RuntimeError" in log
    assert "vehicle 2: simulator error in position controller" in log
    assert "planted bug" in capsys.readouterr().err  # the traceback is logged


def test_a_nan_from_one_vehicle_never_reaches_the_others_telemetry(swarms):
    s = swarms(3, speedup=NET_SPEEDUP)
    s.call(lambda: s.kin.target.__setitem__(0, math.nan))  # before the loop: vehicle 1 goes bad
    s.start()
    conn = connect(s, 2)
    try:
        got = recv(conn, "GLOBAL_POSITION_INT", 5.0, where=lambda m: m.get_srcSystem() == 3)
        assert got is not None and s.error is None
        assert s.wait_for(lambda: s.vehicle(0).crashed and not s.vehicle(2).crashed, timeout_s=5)
    finally:
        conn.close()


def test_control_channel_bounds_nesting_and_line_length(swarms):
    s = swarms(1, speedup=NET_SPEEDUP)
    channel = ControlChannel(s, 0)
    s.start()
    with socket.create_connection(("127.0.0.1", channel.port), timeout=5) as raw:
        f = raw.makefile("rwb")
        f.write(b"[" * 50_000 + b"\n")  # the RecursionError of issue 16
        f.flush()
        assert "nested deeper" in json.loads(f.readline())["error"]
        f.write(b'{"op": "state", "vehicle": 1e400}\n')  # an infinity where an index is meant
        f.flush()
        assert json.loads(f.readline())["ok"] is False
        f.write(b'{"op": "status", "pad": "' + b"x" * (MAX_LINE + 10))  # no newline: too long
        f.flush()
        assert "longer than" in json.loads(f.readline())["error"]
        assert f.readline() == b""  # then the connection is closed
    with ControlClient(channel.port) as c:  # and the channel still serves
        assert c.request("status")["vehicles"] == 1
    assert s.error is None


@pytest.mark.parametrize("args, needle", [
    (["--gcs-port-base", "70000"], "--gcs-port-base"), (["--wind", "nan,inf"], "--wind"),
    (["--latency", "nan"], "--latency"), (["--duration", "-1"], "--duration"),
    (["--sysid", "300"], "--sysid"), (["--sysid", "-1"], "--sysid"),
    (["--api-port-base", "65535", "--vehicles", "2"], "--api-port-base"),
])
def test_cli_refuses_impossible_inputs_in_one_line(capsys, args, needle):
    assert main(["sim", *args]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("skyrelay: error:") and needle in lines[0], lines
