"""The dispatcher's windowed no-fly zones (fleet.dispatch.zone_windows) on a fake clock."""

from __future__ import annotations

from core_harness import ToyFleet, city, run

from fleet.dispatch import DispatchCore, DispatchOptions, DispatchStore
from fleet.dispatch.zone_windows import ZoneWindows, world_at
from fleet.schedulers import solve
from planner import Prism, World
from planner.time_windows import parse_rfc3339, rfc3339

BASE = {"version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 0.0}, "bounds": [-100, -100, 0, 100, 100, 120],
        "obstacles": [], "no_fly": []}


def test_zone_windows_add_before_the_window_and_lift_after_it():
    t0 = parse_rfc3339("2027-06-05T10:00:00Z", "t")
    zone = Prism.polygon([(0, 0), (10, 0), (10, 10)], 0, 50, id="z")
    timed = Prism(zone.footprint, 0.0, 50.0, "z", "polygon", None, {}, ((t0 + 100.0, t0 + 200.0),))
    zw = ZoneWindows([timed], lead_s=30.0)
    assert zw.changes(0.0, []) == ([], [])  # no epoch, no clock: nothing yet
    zw.epoch_unix_s = t0 - 1000.0  # the vehicles' clock read 1000 s at t0
    assert zw.changes(1000.0 + 60.0, []) == ([], [])
    assert zw.changes(1000.0 + 70.0, []) == ([timed], [])  # 30 s ahead of the window
    assert zw.changes(1000.0 + 150.0, ["z"]) == ([], [])
    assert zw.changes(1000.0 + 200.0, ["z"]) == ([], [timed])  # the window is over
    world = World.from_dict({**BASE, "no_fly": [timed.to_dict(), zone.to_dict() | {"id": "always"}]})
    assert [z.id for z in world_at(world, t0).no_fly] == ["always"]
    assert [z.id for z in world_at(world, t0 + 80.0).no_fly] == ["z", "always"]


def test_the_core_adds_and_lifts_a_windowed_world_zone_on_the_vehicles_clock(tmp_path):
    world, instance, specs = city()
    t0 = parse_rfc3339("2027-06-05T10:00:00Z", "t")
    zone = {"polygon": [[125, 62], [165, 62], [165, 98], [125, 98]], "zmin": 0, "zmax": 120, "id": "event",
            "windows": [{"start": rfc3339(t0 + 20.0), "end": rfc3339(t0 + 60.0)}]}
    zoned = World.from_dict({**world.to_dict(), "no_fly": [zone]})
    core = DispatchCore.create(tmp_path / "run.sqlite", zoned, instance, specs,
                               DispatchOptions(upload_fence=False, zone_lead_s=10.0), solve(instance, "fjf", seed=0))
    assert core.world.no_fly == () and [z.id for z in core.zone_windows.zones] == ["event"]
    fleet = ToyFleet(core)
    assert core.apply_zone_windows(0.0) == []  # no epoch yet: nothing is known of the clock
    fleet.apply(core.begin_zone_windows(t0 - 5.0, 5.0), 5.0)  # the vehicles' clock reads 5 s at t0
    assert core.world.no_fly == ()
    seen: dict[str, bool] = {}

    def hook(now_s: float) -> None:
        seen[f"{now_s:.1f}"] = any(z.id == "event" for z in core.world.no_fly)

    run(core, fleet, t0=5.0, until_s=3000.0, hook=hook)
    assert core.done
    added, lifted = core.store.events("no-fly-added"), core.store.events("no-fly-lifted")
    assert [(e.data["zone"]["id"], e.t_s) for e in added] == [("event", 15.0)]  # 25 s on its clock, less the lead
    assert [(e.data["zone"], e.t_s) for e in lifted] == [("event", 65.0)]
    assert not seen["14.5"] and seen["15.0"] and seen["64.5"] and not seen["65.0"]
    # a resume reads the same zones on the same clock
    again = DispatchCore.open(DispatchStore.open(tmp_path / "run.sqlite"))
    assert [z.to_dict() for z in again.zone_windows.zones] == [z.to_dict() for z in core.zone_windows.zones]
    assert again.zone_windows.epoch_unix_s == t0 - 5.0
