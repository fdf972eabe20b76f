"""Swarms past 254 vehicles: the network plan, and ``skyrelay sim --vehicles 300`` as two networks in two
child processes, with MAVSDK flying a vehicle of the second network and the fleet's telemetry telling
two vehicles with system id 2 apart by their network."""

from __future__ import annotations

import asyncio
import math
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from sim_harness import _rng

from fleet import CellModel, Instance, Job
from fleet.dispatch.options import DispatchError, assign_vehicles
from fleet.telemetry import VehicleLinks, VehicleSpec
from planner import World
from planner.geo import Origin, geodetic_to_enu
from sim import PX4_HOME, SwarmConfig, SwarmProcess
from sim.errors import SimConfigError
from sim.process import group_networks, plan_networks, ports_free
from tests.waiting import wait_until

mavsdk = pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402

PER_NET = 150  # 300 vehicles -> 2 networks of 150


def test_plan_shards_ports_sysids_and_homes():
    nets = plan_networks(1000, SwarmConfig(vehicles=1))
    assert [n.vehicles for n in nets] == [250] * 4 and [n.first for n in nets] == [0, 250, 500, 750]
    assert [(n.config.gcs_port(0), n.config.gcs_remote_port, n.config.api_port(0), n.config.api_remote_port(0))
            for n in nets[:2]] == [(18570, 14550, 14580, 14540), (19570, 15550, 15580, 15540)]
    assert all(n.config.sysid == 1 for n in nets)  # each network its own ids 1..250
    # homes continue over the networks: global vehicle 250 (network 1's first) is row 25 of the grid
    e, n, _ = geodetic_to_enu(*nets[1].config.homes[0], Origin(*PX4_HOME))
    assert abs(e) < 0.01 and abs(n - 125.0) < 0.01
    assert [[x.index for x in g] for g in group_networks(nets, 2)] == [[0, 1], [2, 3]]
    assert [[x.index for x in g] for g in group_networks(nets[:3], 5)] == [[0], [1], [2]]
    assert plan_networks(200, SwarmConfig(vehicles=1))[0].config.homes is None  # one network: as before
    with pytest.raises(SimConfigError, match="network 4's .* meet network 0's"):
        plan_networks(1100, SwarmConfig(vehicles=1))
    assert len(plan_networks(1100, SwarmConfig(vehicles=1), stride=500)) == 5
    tcp = plan_networks(300, SwarmConfig(vehicles=1, tcp_port_base=5760))
    assert tcp[1].config.tcp_port(0) == 5760 + 10 * PER_NET  # TCP keeps the global index


def test_fleet_refuses_one_vehicle_twice_on_a_network():
    a = VehicleSpec("a", "udpin:0.0.0.0:14550", 1, 0)
    with pytest.raises(ValueError, match="both system 1 on udpin:14550"):
        VehicleLinks([a, VehicleSpec("b", "udpin:127.0.0.1:14550", 1, 0)])
    with pytest.raises(ValueError, match="given twice"):
        VehicleLinks([a, VehicleSpec("a", "udpin:127.0.0.1:15550", 1, 0)])
    world = World.from_dict({"version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 5.0},
                             "bounds": [0, 0, 0, 400, 160, 120], "obstacles": [], "no_fly": []})
    instance = Instance(CellModel.for_world(world, 50.0, 1, depots=[[60, 80]]),
                        (Job("p1", (340.0, 80.0, 0.0), "depot"),), speed_mps=10.0, capacity_s=30.0)
    table = instance.table()
    stations = [int(table.drone_station[i]) for i in range(table.n_drones)]
    # system 2 on every network of its own: one vehicle each, all kept
    apart = [VehicleSpec(f"d{i}", f"udpin:127.0.0.1:{14550 + 1000 * i}", 2, s) for i, s in enumerate(stations)]
    assert sorted(v.id for v in assign_vehicles(instance, apart).values()) == sorted(v.id for v in apart)
    same = [VehicleSpec(f"d{i}", "udpin:0.0.0.0:14550" if i else "udpin:127.0.0.1:14550", 2, s)
            for i, s in enumerate(stations)]
    with pytest.raises(DispatchError, match="same system 2 on udpin:14550"):
        assign_vehicles(instance, same)


def _bases() -> int:
    """A base port such that base..base+20+2*PER_NET is free, and the same 1000 higher (network 1)."""
    for _ in range(100):
        base = _rng.randrange(21000, 57000, 10)
        span = 20 + 2 * PER_NET
        if ports_free(list(range(base, base + span))) and ports_free(list(range(base + 1000, base + 1000 + span))):
            return base
    raise RuntimeError("no free ports")


@pytest.fixture(scope="module")
def sharded():
    base = _bases()
    p = SwarmProcess(["--vehicles", str(2 * PER_NET), "--processes", "2", "--speedup", "10", "--quiet",
                      "--gcs-remote-port", str(base), "--api-remote-base", str(base + 1),
                      "--gcs-port-base", str(base + 20), "--api-port-base", str(base + 20 + PER_NET)],
                     startup_timeout_s=60)
    try:
        yield p
    finally:
        p.stop()


def test_two_networks_in_two_processes(sharded):
    assert sharded.vehicles == 300 and [n.vehicles for n in sharded.networks] == [PER_NET, PER_NET]
    net0, net1 = sharded.networks
    assert (net1.gcs_port_base - net0.gcs_port_base, net1.api_remote_base - net0.api_remote_base) == (1000, 1000)
    s0, s1 = sharded.request("status", network=0), sharded.request("status", network=1)
    assert s0["vehicles"] == s1["vehicles"] == PER_NET
    assert s1["ports"][0]["api_remote"] == net1.api_remote_base
    assert sharded.request("state", network=0, vehicle=0)["sysid"] == sharded.request("state", network=1,
                                                                                       vehicle=0)["sysid"] == 1


async def _first(gen, pred):
    async for value in gen:
        if pred(value):
            return value


async def _fly_network_1_vehicle_0(url: str) -> tuple[float, float]:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as m:
        await m.add_any_connection(url)
        system = await m.first_autopilot(timeout_s=15.0)
        assert system is not None
        tel, act = TelemetryAsync(system), ActionAsync(system)
        await _first(tel.subscribe_health(), lambda h: h.is_global_position_ok and h.is_home_position_ok)
        pos = await _first(tel.subscribe_position(), lambda p: True)
        await act.set_takeoff_altitude(10.0)
        await act.arm()
        await act.takeoff()
        await _first(tel.subscribe_position(), lambda p: p.relative_altitude_m > 8.0)
        return pos.latitude_deg, pos.longitude_deg


def test_mavsdk_flies_a_vehicle_of_the_second_network(sharded):
    url = f"udpin://127.0.0.1:{sharded.networks[1].api_remote_base}"  # network 1's vehicle 0 streams here
    lat, lon = asyncio.run(asyncio.wait_for(_fly_network_1_vehicle_0(url), 60.0))
    e, n, _ = geodetic_to_enu(lat, lon, PX4_HOME[2], Origin(*PX4_HOME))
    assert abs(e) < 1.0 and abs(n - 5.0 * PER_NET / 10) < 1.0  # global vehicle 150's home: row 15, 75 m north
    one = sharded.request("state", network=1, vehicle=0)
    assert one["armed"] and one["airborne"]
    zero = sharded.request("state", network=0, vehicle=0)  # also system 1, on the other network: untouched
    assert not zero["armed"] and not zero["airborne"]


def test_fleet_telemetry_keeps_equal_sysids_of_two_networks_apart(sharded):
    # vehicle 1 (system 2) of each network streams its API link to its network's api_remote_base + 1
    specs = [VehicleSpec(f"net{k}", f"udpin:127.0.0.1:{net.api_remote_base + 1}", 2, 0)
             for k, net in enumerate(sharded.networks)]
    links = VehicleLinks(specs)
    try:
        wait_until(lambda: all(links.state(s.id).lat is not None for s in specs), 20.0)
        a, b = links.state("net0"), links.state("net1")
        assert a.lat is not None and b.lat is not None
        o = Origin(*PX4_HOME)
        ea, na, _ = geodetic_to_enu(a.lat, a.lon, PX4_HOME[2], o)
        eb, nb, _ = geodetic_to_enu(b.lat, b.lon, PX4_HOME[2], o)
        assert math.hypot(ea - 5.0, na) < 1.0  # global vehicle 1
        assert math.hypot(eb - 5.0, nb - 75.0) < 1.0  # global vehicle 151
    finally:
        links.close()


def test_cli_refuses_too_many_networks_and_ends_the_run_when_one_child_fails(capsys):
    from skyrelay.cli import main

    assert main(["sim", "--vehicles", "1100"]) == 2
    assert "network 4's API ports 18580..18799 meet network 0's GCS ports" in capsys.readouterr().err
    assert main(["sim", "--vehicles", "300", "--fault", '{"vehicle": 300, "gps_loss": true}']) == 2
    assert "vehicle 300 is not in 0..299" in capsys.readouterr().err
    # a port of network 1 taken: its child cannot bind, the run ends (network 0's child too) with its error
    base = _bases()
    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    taken.bind(("127.0.0.1", base + 1000 + 20))  # network 1, vehicle 0's GCS link
    try:
        run = subprocess.run([sys.executable, "-P", "-m", "skyrelay.cli", "sim", "--vehicles", "300", "--quiet",
                              "--processes", "2", "--gcs-remote-port", str(base), "--api-remote-base", str(base + 1),
                              "--gcs-port-base", str(base + 20), "--api-port-base", str(base + 20 + PER_NET)],
                             capture_output=True, text=True, timeout=60, env=_env())
    finally:
        taken.close()
    assert run.returncode == 2, run.stderr
    assert f"cannot bind UDP 127.0.0.1:{base + 1020}" in run.stderr


def _env() -> dict[str, str]:
    root = str(Path(__file__).resolve().parents[2])
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH", "")) if p)}
