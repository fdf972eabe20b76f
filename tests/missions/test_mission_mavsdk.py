"""Interop with MAVSDK-Python (mission_raw) through the real simulator, both ways, for the three plan
types; and a ``.plan`` we write loaded by MAVSDK's own QGroundControl importer.

MAVSDK listens on the vehicle's API link (``udpin://`` its remote port), our client on the GCS link's
remote port: both talk to the same vehicle and its one set of plans."""

from __future__ import annotations

import asyncio

import pytest
from missions_fixtures import mission_plan
from sim_fixtures import open_swarm

from missions.autopilot import PX4
from missions.client import MissionClient
from missions.fence import Fence, FenceCircle, FencePolygon
from missions.items import MissionItem, items_match, renumber
from missions.plan_file import MissionPlan, write_plan
from missions.wpl_file import WaypointFile, write_wpl

mavsdk = pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw import MissionItem as RawItem  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync  # noqa: E402

FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z", "mission_type")


def to_raw(item: MissionItem) -> RawItem:
    return RawItem(**{f: getattr(item, f) for f in FIELDS})


def from_raw(raw: RawItem) -> MissionItem:
    return MissionItem(**{f: getattr(raw, f) for f in FIELDS})


async def _session(url: str, body):
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as m:
        await m.add_any_connection(url)
        system = await m.first_autopilot(timeout_s=10.0)
        assert system is not None
        return await body(MissionRawAsync(system))


def with_mavsdk(swarm, body, timeout_s: float = 60.0):
    url = f"udpin://127.0.0.1:{swarm.ports(0)['api_remote']}"
    return asyncio.run(asyncio.wait_for(_session(url, body), timeout_s))


@pytest.fixture(scope="module")
def swarm():
    s = open_swarm(1, speedup=20.0)
    yield s
    s.stop()


@pytest.fixture
def client(swarm):
    with MissionClient(f"udpin:127.0.0.1:{swarm.config.gcs_remote_port}") as c:
        c.wait_vehicle(1, timeout_s=10)
        yield c


PLANS = {0: mission_plan(120, 0), 1: mission_plan(40, 1), 2: mission_plan(7, 2)}
DOWNLOAD = {0: "download_mission", 1: "download_geofence", 2: "download_rallypoints"}
UPLOAD = {0: "upload_mission", 1: "upload_geofence", 2: "upload_rally_points"}


def test_what_we_upload_mavsdk_downloads_identical(client, swarm):
    for plan in PLANS.values():
        client.upload(plan, verify=True)

    async def body(mr):
        return {t: [from_raw(r) for r in await getattr(mr, DOWNLOAD[t])()] for t in PLANS}

    got = with_mavsdk(swarm, body)
    for mtype, plan in PLANS.items():  # as PX4 stores them: frame 3 reads back as 6 (missions.px4_storage)
        assert items_match(got[mtype], PX4.as_stored(plan, mtype)), mtype


def test_what_mavsdk_uploads_we_download_identical(client, swarm):
    plans = {0: mission_plan(90, 0)[::-1], 1: mission_plan(33, 1), 2: mission_plan(5, 2)}
    plans = {t: [p.with_seq(i, current=int(i == 0)) for i, p in enumerate(items)] for t, items in plans.items()}

    async def body(mr):
        for t, items in plans.items():
            await getattr(mr, UPLOAD[t])([to_raw(i) for i in items])
        return True

    assert with_mavsdk(swarm, body)
    for t, items in plans.items():
        assert items_match(client.download(t), PX4.as_stored(items, t)), t


def test_a_plan_we_write_loads_in_mavsdk_importer(tmp_path, swarm):
    fence = Fence((FencePolygon(((473980000, 85450000), (473980000, 85460000), (473975000, 85460000),
                                 (473975000, 85450000)), False),),
                  (FenceCircle((473990000, 85440000), 25.0, False),))
    rally = mission_plan(2, 2)
    plan = MissionPlan(mission=tuple(mission_plan(15)), fence=fence.items(), rally=tuple(rally),
                       home=(47.397742, 8.545594, 488.0))
    path = tmp_path / "ours.plan"
    write_plan(plan, path)

    async def body(mr):
        return await mr.import_qgroundcontrol_mission(str(path))

    data = with_mavsdk(swarm, body)
    mission = [from_raw(r) for r in data.mission_items]
    assert items_match(mission, plan.mission)
    fence_got = [from_raw(r) for r in data.geofence_items]
    assert [(i.command, i.param1, i.x, i.y) for i in fence_got] == \
        [(i.command, i.param1, i.x, i.y) for i in plan.fence]
    rally_got = [from_raw(r) for r in data.rally_items]
    assert [(i.command, i.x, i.y, i.z) for i in rally_got] == [(i.command, i.x, i.y, i.z) for i in rally]


def test_a_wpl_file_we_write_loads_in_mavsdk_mission_planner_importer(tmp_path, swarm):
    plan = tuple(mission_plan(12))
    path = tmp_path / "ours.waypoints"
    write_wpl(WaypointFile(plan, home=(47.397742, 8.545594, 488.0)), path)

    async def body(mr):
        return await mr.import_mission_planner_mission(str(path))

    got = [from_raw(r) for r in with_mavsdk(swarm, body).mission_items]
    # For a PX4 vehicle MAVSDK keeps line 0 (our home line) as a mission item; the rest is ours.
    assert (got[0].frame, got[0].x, got[0].y, got[0].z) == (0, 473977420, 85455940, 488.0)
    assert items_match(renumber(got[1:]), plan)
