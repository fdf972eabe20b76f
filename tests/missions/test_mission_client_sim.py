"""Our pymavlink client against the real simulator (sim.Swarm) over UDP on 127.0.0.1, as PX4 and as
ArduCopter (``autopilot`` parametrised): the three plan types at 1, 100 and 1,000 items, lossy links, a
link that dies mid-upload, named errors, set-current, and ten vehicles driven at once over one port.

ArduCopter asks for one item per MISSION_REQUEST (no pipelining): its lossy-link case runs at 10 % loss
only, and its 1,000-item plans are in ``test_mission_cli_autopilots.py``."""

from __future__ import annotations

import threading
from concurrent.futures import wait

import pytest
from missions_fixtures import mission_plan
from sim_fixtures import MAX_ITEMS, open_swarm

from missions.autopilot import ARDUPILOT, PX4
from missions.client import MissionClient
from missions.errors import MissionNoSpaceError, MissionTimeoutError, MissionUnsupportedError
from missions.items import MissionItem, items_match
from missions.protocol import TransferTimeouts


@pytest.fixture(scope="module", params=["px4", "ardupilot"])
def swarm(request):
    s = open_swarm(1, autopilot=request.param)
    yield s
    s.stop()


@pytest.fixture
def client(swarm):
    swarm.set_link_faults(0, loss=0.0)
    with MissionClient(f"udpin:127.0.0.1:{swarm.ports(0)['api_remote']}") as c:
        c.wait_vehicle(1, timeout_s=10)
        yield c


def stored(swarm, mission_type=0):
    """The plan the vehicle holds, as planned (ArduPilot's home at seq 0 left out)."""
    items = swarm.call(lambda: swarm.vehicles[0].inbox.missions.plan(mission_type))
    return profile_of(swarm).from_vehicle(items, mission_type)


def profile_of(swarm):
    return ARDUPILOT if swarm.config.autopilot == "ardupilot" else PX4


def kept(swarm, plan, mission_type=0):
    """What the vehicle keeps of ``plan`` (ArduPilot: unused parameters 0, frames rewritten, cm)."""
    return profile_of(swarm).as_stored(plan, mission_type)


@pytest.mark.parametrize("mission_type", [0, 1, 2])
@pytest.mark.parametrize("n", [1, 100, 1000])
def test_upload_verify_download(client, swarm, n, mission_type):
    if n == 1000 and swarm.config.autopilot == "ardupilot":
        pytest.skip("ArduCopter's 1,000-item plans: test_mission_cli_autopilots.py")
    plan = mission_plan(n, mission_type)
    seen = []
    client.upload(plan, verify=True, progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (n, n) and len(seen) == n
    assert items_match(stored(swarm, mission_type), kept(swarm, plan, mission_type))
    assert items_match(client.download(mission_type), kept(swarm, plan, mission_type))


@pytest.mark.parametrize("loss", [0.1, 0.3])
def test_lossy_link_uploads_complete_and_verify(client, swarm, loss):
    if loss > 0.1 and swarm.config.autopilot == "ardupilot":
        pytest.skip("one item per request: the 30 % case costs 15 s on ArduCopter; 10 % shows the retries")
    plan = mission_plan(30)
    swarm.set_link_faults(0, loss=loss)
    try:
        client.upload(plan, verify=True)
    finally:
        swarm.set_link_faults(0, loss=0.0)
    assert items_match(stored(swarm), kept(swarm, plan))


def test_link_dying_mid_upload_fails_with_timeout_and_keeps_the_old_mission(swarm):
    swarm.set_link_faults(0, loss=0.0)
    quick = TransferTimeouts(silence_s=1.0)
    with MissionClient(f"udpin:127.0.0.1:{swarm.ports(0)['api_remote']}", timeouts=quick) as c:
        c.wait_vehicle(1)
        old = mission_plan(5)
        c.upload(old)
        halfway = threading.Event()
        fut = c.upload_async(mission_plan(400), progress=lambda d, t: d >= 100 and halfway.set())
        assert halfway.wait(20)
        swarm.set_link_faults(0, loss=1.0)
        with pytest.raises(MissionTimeoutError, match="silent"):
            fut.result(timeout=30)
        swarm.set_link_faults(0, loss=0.0)
        assert items_match(stored(swarm), kept(swarm, old))
        assert items_match(c.download(0), kept(swarm, old))


def test_vehicle_errors_are_named(client, swarm):
    with pytest.raises(MissionNoSpaceError):
        client.upload(mission_plan(MAX_ITEMS + 1))
    plan = mission_plan(4)
    plan[2] = MissionItem(2, 6, 31000, x=plan[2].x, y=plan[2].y, z=5)
    with pytest.raises(MissionUnsupportedError, match="item 2|UNSUPPORTED"):
        client.upload(plan)


def test_clear_and_set_current(client, swarm):
    plan = mission_plan(6)
    client.upload(plan)
    client.set_current(3)  # planned item 3: ArduPilot's seq 4, its home being seq 0
    assert swarm.call(lambda: swarm.vehicles[0].nav.current) == profile_of(swarm).vehicle_seq(3)
    client.clear(0)
    assert stored(swarm) == () and client.download(0) == ()


def test_ten_vehicles_upload_at_once_over_one_port():
    swarm = open_swarm(10)
    try:
        with MissionClient(f"udpin:127.0.0.1:{swarm.config.gcs_remote_port}") as c:
            for sysid in range(1, 11):
                c.wait_vehicle(sysid, timeout_s=10)
            plans = {s: mission_plan(20 + s) for s in range(1, 11)}
            futures = [c.upload_async(plans[s], system=s, verify=True) for s in plans]
            done, _ = wait(futures, timeout=60)
            assert len(done) == 10 and all(f.exception() is None for f in futures)
            for s, plan in plans.items():
                assert items_match(swarm.call(lambda s=s: swarm.vehicles[s - 1].inbox.missions.plan(0)), plan)
    finally:
        swarm.stop()


def test_udpout_connection_to_the_vehicle_port(swarm):
    swarm.set_link_faults(0, loss=0.0)
    with MissionClient(f"udpout:127.0.0.1:{swarm.ports(0)['gcs']}") as c:
        assert c.wait_vehicle(timeout_s=10) == 1  # our heartbeat opens the link
        plan = mission_plan(50, 2)
        c.upload(plan, verify=True)
        assert items_match(stored(swarm, 2), kept(swarm, plan, 2))
