"""The dispatcher's windowed no-fly zones (fleet.dispatch.zone_windows) on a fake clock."""

from __future__ import annotations

from fleet.dispatch.zone_windows import ZoneWindows, world_at
from planner import Prism, World
from planner.time_windows import parse_rfc3339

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
