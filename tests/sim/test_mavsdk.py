"""MAVSDK-Python (the native v4 binding) as a real client of the simulator, with no configuration
beyond the URL: ``udpin://127.0.0.1:<API remote port>`` as a companion computer listens on 14540."""

from __future__ import annotations

import asyncio
import math

import pytest
from sim_harness import open_swarm

mavsdk = pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.mission import MissionAsync, MissionItem, MissionPlan  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw import MissionItem as RawItem  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402

from sim.process import ports_free  # noqa: E402

SPEEDUP = 20.0


async def _first(gen, pred, timeout_s: float):
    async def run():
        async for value in gen:
            if pred(value):
                return value
    return await asyncio.wait_for(run(), timeout_s)


async def _session(url: str, body):
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as m:
        await m.add_any_connection(url)
        system = await m.first_autopilot(timeout_s=10.0)
        assert system is not None
        return await body(system)


def _run(swarm, body, timeout_s: float = 60.0, vehicle: int = 0):
    url = f"udpin://127.0.0.1:{swarm.ports(vehicle)['api_remote']}"
    return asyncio.run(asyncio.wait_for(_session(url, body), timeout_s))


@pytest.fixture
def swarm():
    s = open_swarm(1, speedup=SPEEDUP).start()
    yield s
    s.stop()


def test_mission_plugin_round_trip_flight_and_telemetry(swarm):
    lat0, lon0, _ = swarm.config.home

    async def body(system):
        tel, mis, act = TelemetryAsync(system), MissionAsync(system), ActionAsync(system)
        health = await _first(tel.subscribe_health(), lambda h: h.is_global_position_ok and h.is_home_position_ok, 20)
        assert health.is_armable
        pos = await _first(tel.subscribe_position(), lambda p: not math.isnan(p.latitude_deg), 10)
        assert abs(pos.latitude_deg - lat0) < 1e-6 and abs(pos.relative_altitude_m) < 0.1
        battery = await _first(tel.subscribe_battery(), lambda b: b.remaining_percent > 0, 10)
        assert battery.remaining_percent > 95 and battery.voltage_v > 15
        assert (await _first(tel.subscribe_flight_mode(), lambda m: True, 10)).name == "HOLD"
        items = [MissionItem(latitude_deg=lat0 + k * 2e-4, longitude_deg=lon0 + 1e-4, relative_altitude_m=15,
                             speed_m_s=6 + k, is_fly_through=True, acceptance_radius_m=2.0) for k in range(3)]
        await mis.upload_mission(MissionPlan(items))
        back = (await mis.download_mission()).mission_items
        assert len(back) == 3
        for a, b in zip(items, back, strict=True):
            assert abs(a.latitude_deg - b.latitude_deg) < 1e-7 and abs(a.longitude_deg - b.longitude_deg) < 1e-7
            assert abs(a.relative_altitude_m - b.relative_altitude_m) < 1e-3 and abs(a.speed_m_s - b.speed_m_s) < 1e-3
        await act.arm()
        assert await _first(tel.subscribe_armed(), bool, 10)
        await mis.start_mission()
        assert await _first(tel.subscribe_in_air(), bool, 20)
        progress = await _first(mis.subscribe_mission_progress(), lambda p: p.current == p.total, 40)
        assert progress.total == 3
        assert await mis.is_mission_finished()
        await act.land()
        await _first(tel.subscribe_in_air(), lambda a: not a, 40)
        await _first(tel.subscribe_armed(), lambda a: not a, 20)
        return True

    assert _run(swarm, body, 90)
    st = swarm.state(0)
    assert not st["armed"] and st["mission"]["state"] == 5
    assert st["lat"] > lat0 + 3e-4  # it really flew north to the last waypoint
    assert any("mission finished" in e for e in swarm.event_log())


def test_mission_raw_round_trip_and_progress(swarm):
    lat0, lon0, _ = swarm.config.home
    e7 = round

    def raw(seq, cmd, frame, lat, lon, z, p1=0.0, p2=0.0):
        return RawItem(seq=seq, frame=frame, command=cmd, current=int(seq == 0), autocontinue=1, param1=p1,
                       param2=p2, param3=0.0, param4=float("nan"), x=e7(lat * 1e7), y=e7(lon * 1e7), z=z,
                       mission_type=0)

    items = [raw(0, 22, 6, lat0, lon0, 10.0), raw(1, 16, 6, lat0 + 1e-4, lon0, 12.0, p2=2.0),
             raw(2, 178, 2, 0, 0, 0.0, p1=1, p2=8.0), raw(3, 16, 6, lat0 + 2e-4, lon0, 12.0),
             raw(4, 21, 6, lat0 + 2e-4, lon0, 0.0)]

    async def body(system):
        mr, act, tel = MissionRawAsync(system), ActionAsync(system), TelemetryAsync(system)
        await _first(tel.subscribe_health(), lambda h: h.is_global_position_ok, 20)
        await mr.upload_mission(items)
        back = await mr.download_mission()
        assert [(b.seq, b.frame, b.command, b.x, b.y) for b in back] == \
            [(a.seq, a.frame, a.command, a.x, a.y) for a in items]
        assert all(abs(a.z - b.z) < 1e-4 for a, b in zip(items, back, strict=True))
        await act.arm()
        await mr.start_mission()
        await _first(tel.subscribe_in_air(), bool, 20)
        await _first(mr.subscribe_mission_progress(), lambda p: p.current == p.total == 5, 40)
        await _first(tel.subscribe_armed(), lambda a: not a, 40)  # NAV_LAND at the end: lands, disarms
        return True

    assert _run(swarm, body, 90)
    st = swarm.state(0)
    assert st["mission"]["reached"] == 4 and st["mission"]["state"] == 5
    assert abs(st["lat"] - (lat0 + 2e-4)) < 2e-5  # landed at the NAV_LAND item


def test_action_takeoff_land_and_return_to_launch(swarm):
    async def body(system):
        act, tel = ActionAsync(system), TelemetryAsync(system)
        await _first(tel.subscribe_health(), lambda h: h.is_global_position_ok and h.is_home_position_ok, 20)
        await act.arm()
        await act.takeoff()
        assert await _first(tel.subscribe_in_air(), bool, 20)
        pos = await _first(tel.subscribe_position(), lambda p: p.relative_altitude_m > 2.3, 20)
        assert pos.relative_altitude_m < 3.0  # MIS_TAKEOFF_ALT = 2.5 m
        assert (await _first(tel.subscribe_flight_mode(), lambda m: m.name == "HOLD", 20)).name == "HOLD"
        await act.land()
        await _first(tel.subscribe_in_air(), lambda a: not a, 40)
        await _first(tel.subscribe_armed(), lambda a: not a, 20)
        await act.arm()
        await act.takeoff()
        await _first(tel.subscribe_position(), lambda p: p.relative_altitude_m > 2.3, 20)
        await act.return_to_launch()
        mode = await _first(tel.subscribe_flight_mode(), lambda m: m.name == "RETURN_TO_LAUNCH", 10)
        assert mode.name == "RETURN_TO_LAUNCH"
        await _first(tel.subscribe_position(), lambda p: p.relative_altitude_m > 55, 60)  # RTL_RETURN_ALT
        await _first(tel.subscribe_armed(), lambda a: not a, 90)
        return True

    assert _run(swarm, body, 120)
    log = swarm.event_log()
    assert any("mode AUTO.RTL" in e for e in log)
    assert sum(e.endswith(": landed") for e in log) == 2 and sum("disarmed (landed)" in e for e in log) == 2
    st = swarm.state(0)
    assert abs(st["enu"][0]) < 2.5 and abs(st["enu"][1]) < 2.5  # back home


def _default_ports_free() -> bool:
    return ports_free([18570, 14580, 14540, 14550])


def test_default_ports_connect_with_the_stock_url():
    """``udpin://0.0.0.0:14540`` with PX4's default ports, as a user would type it."""
    if not _default_ports_free():
        pytest.skip("PX4's default ports are in use on this machine")
    from sim import Swarm, SwarmConfig

    s = Swarm(SwarmConfig(vehicles=1, speedup=SPEEDUP)).start()
    try:
        async def body(system):
            tel = TelemetryAsync(system)
            await _first(tel.subscribe_health(), lambda h: h.is_global_position_ok, 20)
            return True

        assert asyncio.run(asyncio.wait_for(_session("udpin://0.0.0.0:14540", body), 30))
    finally:
        s.stop()


def test_mission_transfer_survives_five_percent_loss_each_way():
    """MAVSDK's own lossy system test (5 % of datagrams dropped), against the simulator: its retries and
    ours meet."""
    s = open_swarm(1, speedup=SPEEDUP, seed=11).start()
    s.set_link_faults(0, "api", loss=0.05)
    lat0, lon0, _ = s.config.home
    items = [MissionItem(latitude_deg=lat0 + k * 1e-4, longitude_deg=lon0, relative_altitude_m=10 + k,
                         speed_m_s=5, is_fly_through=True) for k in range(10)]

    async def body(system):
        mis = MissionAsync(system)
        for attempt in range(3):  # a transfer may still fail outright under loss; MAVSDK users retry
            try:
                await mis.upload_mission(MissionPlan(items))
                back = (await mis.download_mission()).mission_items
                return [round(b.relative_altitude_m, 3) for b in back]
            except Exception:  # noqa: BLE001
                if attempt == 2:
                    raise
        return None

    try:
        alts = _run(s, body, 90)
    finally:
        s.stop()
    assert alts == [10.0 + k for k in range(10)]
    assert s.vehicles[0].links[1].inbound.dropped + s.vehicles[0].links[1].outbound.dropped > 0


def test_param_plugin_reads_and_writes_float_and_int_parameters(swarm):
    from mavsdk.asyncio.plugins.param import ParamAsync

    async def body(system):
        p, act = ParamAsync(system), ActionAsync(system)
        assert abs(await p.get_param_float("MIS_TAKEOFF_ALT") - 2.5) < 1e-6
        await p.set_param_float("MIS_TAKEOFF_ALT", 7.5)
        assert abs(await act.get_takeoff_altitude() - 7.5) < 1e-6
        assert await p.get_param_int("COM_LOW_BAT_ACT") == 3  # INT32 byte-wise, as PX4
        await p.set_param_int("GF_ACTION", 3)
        return await p.get_param_int("GF_ACTION")

    assert _run(swarm, body, 60) == 3
    assert swarm.call(lambda: swarm.vehicle(0).params["GF_ACTION"]) == 3.0


def test_goto_location_flies_there_and_holds(swarm):
    lat0, lon0, alt0 = swarm.config.home

    async def body(system):
        act, tel = ActionAsync(system), TelemetryAsync(system)
        await _first(tel.subscribe_health(), lambda h: h.is_global_position_ok, 20)
        await act.arm()
        await act.takeoff()
        await _first(tel.subscribe_position(), lambda p: p.relative_altitude_m > 2.3, 20)
        await act.goto_location(lat0 + 3e-4, lon0 + 2e-4, alt0 + 12.0, float("nan"))
        pos = await _first(tel.subscribe_position(), lambda p: abs(p.latitude_deg - (lat0 + 3e-4)) < 1e-5
                           and abs(p.relative_altitude_m - 12.0) < 0.5, 60)
        assert abs(pos.longitude_deg - (lon0 + 2e-4)) < 2e-5
        return (await _first(tel.subscribe_flight_mode(), lambda m: True, 10)).name

    assert _run(swarm, body, 90) == "HOLD"
