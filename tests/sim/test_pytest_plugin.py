"""The pytest plugin (``sim.process.pytest_plugin``) as another project uses it: run by pytest's ``pytester``
on a test file written the way that project would write it."""

from __future__ import annotations

from importlib.metadata import entry_points

pytest_plugins = ["pytester"]


def _plugin_args() -> list[str]:
    """``-p sim.process.pytest_plugin`` unless the installed project already registers it (entry point)."""
    installed = any(ep.value == "sim.process.pytest_plugin" for ep in entry_points(group="pytest11"))
    return [] if installed else ["-p", "sim.process.pytest_plugin"]


USER_TESTS = '''
import time

from pymavlink import mavutil


def _heartbeat(url, sysid, timeout_s=10):
    conn = mavutil.mavlink_connection(url)
    try:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            m = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
            if m is not None and m.get_srcSystem() == sysid:
                return m
    finally:
        conn.close()


def test_one_px4_vehicle(mock_autopilot):
    hb = _heartbeat(mock_autopilot.pymavlink_url, mock_autopilot.sysid)
    assert hb.autopilot == 12 and mock_autopilot.mavsdk_url.startswith("udpin://127.0.0.1:")
    mock_autopilot.control.faults(motor_failure=True)
    assert mock_autopilot.control.state()["faults"]["motor_failure"] is True
    assert any("motor failure" in e["text"] for e in mock_autopilot.control.events())


def test_a_swarm_of_ardupilots(mock_swarm):
    vehicles = mock_swarm(2, autopilot="ardupilot", speedup=5)
    assert [v.sysid for v in vehicles] == [1, 2]
    for v in vehicles:
        assert _heartbeat(v.pymavlink_url, v.sysid).autopilot == 3
    vehicles[1].control.add_parcel("p1", enu=[0, 0, 0])
    assert "p1" in vehicles[0].control.parcels()


def test_the_speedup_option(mock_autopilot, pytestconfig):
    assert mock_autopilot.swarm.config.speedup == pytestconfig.getoption("--skyrelay-speedup") == 7.0
'''


def test_plugin_fixtures_work_in_another_projects_tests(pytester):
    pytester.makepyfile(test_user=USER_TESTS)
    result = pytester.runpytest(*_plugin_args(), "--skyrelay-speedup", "7", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=3)


def test_plugin_tears_every_vehicle_down(pytester):
    pytester.makepyfile(test_user='''
import socket

PORTS = []

def test_uses_a_vehicle(mock_swarm):
    for v in mock_swarm(3):
        ports = v.swarm.ports(v.index)  # the UDP ports the vehicle binds
        PORTS.extend([ports["gcs"], ports["api"]])
    assert len(set(PORTS)) == 6

def test_the_ports_are_free_again():
    assert PORTS
    for p in PORTS:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("127.0.0.1", p))
''')
    result = pytester.runpytest(*_plugin_args(), "-p", "no:cacheprovider")
    result.assert_outcomes(passed=2)


README_EXAMPLE = '''
import asyncio
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

def test_takeoff(mock_autopilot):
    async def fly():
        async with Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION)) as m:
            await m.add_any_connection(mock_autopilot.mavsdk_url)
            drone = await m.first_autopilot(timeout_s=10.0)
            await ActionAsync(drone).arm()
            await ActionAsync(drone).takeoff()
            async for position in TelemetryAsync(drone).subscribe_position():
                if position.relative_altitude_m > 2.0:
                    break
    asyncio.run(asyncio.wait_for(fly(), 60))
'''


def test_the_readme_example_passes(pytester):
    import pytest

    pytest.importorskip("mavsdk.asyncio")
    pytester.makepyfile(test_readme=README_EXAMPLE)
    result = pytester.runpytest(*_plugin_args(), "-p", "no:cacheprovider")
    result.assert_outcomes(passed=1)
