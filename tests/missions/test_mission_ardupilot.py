"""The mission client against ArduCopter on real UDP: verify by what ArduPilot stores, a vehicle that is
not ready yet, and flying a mission the way ArduCopter wants it, with its failsafes and fence breaches
seen at once.

Each behaviour is tested against the simulator's ArduCopter personality (``skyrelay sim --autopilot
ardupilot``, the ``ap_sim`` fixture) and against ``arducopter_peer``, a stand-in built from the SITL
recording that also plays what the simulator cannot be made to do on cue (a fence breach or an RTL at
a given item). The plan-type x size matrix against the simulator's personality is in
``test_mission_client_sim.py``, the flights in ``test_mission_flight.py``."""

from __future__ import annotations

import math
import socket

import pytest
from arducopter_peer import HOME, ArduCopterPeer
from missions_fixtures import mission_plan
from pymavlink.dialects.v20 import common as mavlink
from sim_fixtures import api_url, open_swarm

from missions.client import MissionClient
from missions.errors import MissionFlightError, MissionNotReadyError
from missions.items import MissionItem, items_match, renumber
from missions.modes import Meaning
from missions.plan_file import MissionPlan, write_plan
from missions.protocol import TransferTimeouts
from skyrelay.cli import main
from tests.waiting import wait_until


def _plan() -> list[MissionItem]:
    """What QGroundControl and our builder write: a take-off with a NaN yaw, waypoints with an
    acceptance radius (param2, which a copter does not store), a speed change and an RTL in frame 6."""
    wps = mission_plan(5)
    takeoff = MissionItem.at(0, mavlink.MAV_CMD_NAV_TAKEOFF, wps[0].lat, wps[0].lon, 20.0, params=(0, 0, 0, math.nan))
    speed = MissionItem(0, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_CHANGE_SPEED, 1.0, 8.0, -1.0, 0.0)
    rtl = MissionItem(0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    return list(renumber([takeoff, speed, *wps, rtl], 0))


def _ephemeral_udp_port() -> int:
    """A port the OS picks (not the 14540+ / 20000+ ranges the other tests' simulators use)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def peer_and_client(request):
    kwargs = getattr(request, "param", {})
    port = _ephemeral_udp_port()
    client = MissionClient(f"udpin:127.0.0.1:{port}", timeouts=TransferTimeouts(silence_s=1.0))
    peer = ArduCopterPeer(port, **kwargs)
    try:
        client.wait_vehicle(1, timeout_s=5)
        yield peer, client
    finally:
        client.close()
        peer.close()


def test_verify_compares_what_arducopter_stores_nan_and_unused_params_read_back_as_zero(peer_and_client):
    peer, client = peer_and_client
    assert client.profile().name == "ArduPilot"
    plan = _plan()
    client.upload(plan, verify=True, home=(47.39, 8.54, 500.0))  # failed on main: param4=nan vs 0.0
    stored = peer.server.plan(0)
    assert stored[0].frame == 0 and stored[0].z == pytest.approx(HOME[2])  # the vehicle's own home
    assert set(peer.requests) == {"MISSION_REQUEST"}  # 4.5 asks with the deprecated request
    back = client.download(0)
    assert not items_match(back, plan)  # what it holds is not what was sent ...
    assert back[0].param4 == 0.0 and back[2].param2 == 0.0 and back[2].frame == 3  # NaN yaw, radius, 6 -> 3
    assert (back[-1].frame, back[-1].x, back[-1].z) == (0, 0, 0.0)  # RTL keeps no position
    assert back[1].params == (1.0, 8.0, -1.0, 0.0)  # ... but every value it keeps is there


@pytest.mark.parametrize("n", [1, 100, 1000])
def test_upload_verify_download_clear_of_every_plan_type_at_1_100_1000_items(peer_and_client, n):
    peer, client = peer_and_client
    for mtype in (0, 1, 2):
        plan = mission_plan(n, mtype)
        client.upload(plan, mission_type=mtype, verify=True)
        expected = client.profile().as_stored(plan, mtype)
        assert items_match(client.download(mtype), expected, xy_tolerance=1, z_tolerance_m=0.01)
    client.clear(255)
    assert [len(peer.server.plan(t)) for t in (0, 1, 2)] == [0, 0, 0]


@pytest.mark.parametrize("peer_and_client", [{"boot_s": 2.5}], indirect=True)
def test_a_booting_vehicle_is_waited_for_with_progress(peer_and_client):
    peer, client = peer_and_client
    waits = []
    client.upload(_plan(), verify=True, ready_timeout_s=10, ready_retry_s=0.3,
                  waiting=lambda text, left: waits.append(text))
    assert waits and set(waits) == {"Only 0 items are supported"}
    assert len(peer.server.plan(0)) == len(_plan()) + 1


@pytest.mark.parametrize("peer_and_client", [{"boot_s": 4.0}], indirect=True)  # outlasts the fixture's setup
def test_mission_upload_command_says_it_waits_for_a_booting_vehicle(peer_and_client, tmp_path, capsys):
    peer, client = peer_and_client
    url = client.conn.url
    client.close()
    plan = tmp_path / "m.plan"
    write_plan(MissionPlan(mission=tuple(_plan())), plan)
    assert main(["mission", "upload", str(plan), "--connect", url, "--sysid", "1", "--verify"]) == 0
    err = capsys.readouterr().err  # on main: "vehicle answered MAV_MISSION_NO_SPACE", exit 4
    assert "system 1 not ready (Only 0 items are supported): retrying" in err


@pytest.mark.parametrize("peer_and_client", [{"boot_s": 30}], indirect=True)
def test_a_vehicle_that_never_gets_ready_says_so_with_its_text(peer_and_client):
    peer, client = peer_and_client
    with pytest.raises(MissionNotReadyError, match="vehicle not ready: Only 0 items are supported") as err:
        client.upload(_plan(), ready_timeout_s=1.0, ready_retry_s=0.3)
    assert err.value.exit_code == 4


def test_fences_have_no_home_item_modes_are_arducopter_numbers_and_seqs_skip_the_home(peer_and_client):
    peer, client = peer_and_client
    fence = mission_plan(3, 1)
    client.upload(fence, verify=True)
    assert items_match(peer.server.plan(1), client.profile().as_stored(fence, 1))  # frame 0, as ArduPilot keeps it
    client.start_mission()
    client.pause_mission()
    assert [c for c in peer.commands[-2:]] == [(176, 1.0, 3.0), (176, 1.0, 5.0)]  # AUTO, LOITER
    peer.send(mavlink.MAVLink_mission_current_message(3, 6, 3))  # vehicle seq 3 = planned item 2
    wait_until(lambda: client.mission_progress().total != 0 and client.mode().name == "LOITER", 5.0, interval_s=0.02)
    assert client.mode().meaning is Meaning.HOLD
    assert (client.mission_progress().current, client.mission_progress().total) == (2, 6)


def test_fly_starts_arducopter_in_guided_arms_then_auto_and_mission_start(peer_and_client):
    peer, client = peer_and_client
    client.upload(_plan(), verify=True)
    client.start_flight()
    assert [c[0] for c in peer.commands] == [511, 176, 400, 176, 300]
    assert [c[2] for c in peer.commands if c[0] == 176] == [4.0, 3.0]  # GUIDED, then AUTO
    final = client.follow(timeout_s=10)
    assert final.finished and final.total == len(_plan())


def test_arming_in_auto_is_refused_as_arducopter_does(peer_and_client):
    peer, client = peer_and_client
    client.upload(_plan())
    client.start_mission()
    # the refusal names the command, the result and the vehicle's own words
    with pytest.raises(Exception, match=r"refused command 400 \(MAV_CMD_COMPONENT_ARM_DISARM\): MAV_RESULT \d+ "
                                        r"\(MAV_RESULT_\w+\): Arm: Mode not armable"):
        client.arm()


@pytest.mark.parametrize("peer_and_client,reason", [
    ({"rtl_at": 3}, r"switched to RTL by itself \(a failsafe, at mission item 2\)"),
    ({"fence_breach_at": 2}, "breached its geofence"),
], indirect=["peer_and_client"])
def test_failsafes_end_the_follow_at_once_with_exit_code_4(peer_and_client, reason):
    peer, client = peer_and_client
    client.upload(_plan())
    client.start_flight()
    with pytest.raises(MissionFlightError, match=reason) as err:
        client.follow(timeout_s=10)
    assert err.value.exit_code == 4


@pytest.mark.parametrize("peer_and_client", [{"fence_breach_at": 1}], indirect=True)
def test_mission_fly_command_reports_the_fence_breach_and_exits_4(peer_and_client, tmp_path, capsys):
    peer, client = peer_and_client
    url = client.conn.url
    client.close()  # the command opens its own connection on the same port
    plan = tmp_path / "m.plan"
    write_plan(MissionPlan(mission=tuple(_plan())), plan)
    argv = ["mission", "fly", str(plan), "--connect", url, "--sysid", "1", "--timeout", "5", "--max-time", "20"]
    assert main(argv) == 4  # on main: "flying 0/8" until --max-time, then exit 4 for the timeout
    err = capsys.readouterr().err
    assert "error: system 1 breached its geofence" in err


# ---- the same against the simulator's ArduCopter personality --------------------------------------

@pytest.fixture
def ap_sim(request):
    """A simulated ArduCopter (``speedup`` from the test's param, default 50) and a client on its API link."""
    swarm = open_swarm(1, autopilot="ardupilot", **getattr(request, "param", {"speedup": 50.0}))
    client = MissionClient(api_url(swarm), timeouts=TransferTimeouts(silence_s=1.0))
    try:
        client.wait_vehicle(1, timeout_s=10)
        yield swarm, client
    finally:
        client.close()
        swarm.stop()


def _sim_plan(swarm) -> list[MissionItem]:
    """:func:`_plan` near the simulated vehicle's home."""
    lat, lon, _alt = swarm.vehicle(0).home_geo
    return [MissionItem.at(it.seq, it.command, lat + (it.lat - 47.3977) if it.is_global else 0,
                           lon + (it.lon - 8.5456) if it.is_global else 0, it.z, frame=it.frame, params=it.params)
            if it.is_global else it for it in _plan()]


def test_sim_verify_compares_what_arducopter_stores(ap_sim):
    swarm, client = ap_sim
    assert client.profile().name == "ArduPilot"
    plan = _sim_plan(swarm)
    client.upload(plan, verify=True)  # NaN yaw and acceptance radii read back as 0.0
    stored = swarm.call(lambda: swarm.vehicles[0].inbox.missions.plan(0))
    home = swarm.vehicle(0).home_geo
    assert (stored[0].frame, stored[0].z) == (0, pytest.approx(home[2]))  # the vehicle's own home at seq 0
    back = client.download(0)
    assert back[0].param4 == 0.0 and back[2].param2 == 0.0 and back[2].frame == 3
    assert (back[-1].frame, back[-1].x, back[-1].z) == (0, 0, 0.0)
    assert back[1].params == (1.0, 8.0, -1.0, 0.0)


@pytest.mark.parametrize("ap_sim", [{"speedup": 1.0}], indirect=True)  # its boot takes 2.2 s of wall time
def test_sim_a_booting_vehicle_is_waited_for(ap_sim):
    swarm, client = ap_sim
    waits = []
    client.upload(_sim_plan(swarm), verify=True, ready_timeout_s=10, ready_retry_s=0.3,
                  waiting=lambda text, left: waits.append(text))
    assert waits and set(waits) == {"Only 0 items are supported"}


def test_sim_arming_in_auto_is_refused_and_fly_starts_in_guided(ap_sim):
    swarm, client = ap_sim
    plan = _sim_plan(swarm)
    client.upload(plan, verify=True)
    client.start_mission()
    with pytest.raises(Exception, match="refused command 400"):
        client.arm()
    assert any("AUTO mode not armable" in e for e in swarm.event_log(1))
    client.start_flight()
    final = client.follow(timeout_s=60)
    assert final.finished and final.total == len(plan)


def test_sim_battery_failsafe_ends_the_follow_with_exit_code_4(ap_sim):
    swarm, client = ap_sim
    client.upload(_sim_plan(swarm), verify=True)
    client.start_flight()
    followed = client.follow_async()
    assert swarm.wait_for(lambda: swarm.vehicle(0).airborne, timeout_s=20)
    swarm.set_vehicle_faults(0, battery_failure=True)  # ArduCopter's FS_BATT_ACTION: LAND
    with pytest.raises(MissionFlightError, match="switched to LAND by itself") as err:
        followed.result(timeout=30)
    assert err.value.exit_code == 4
