"""Issue 11 item 5: the simulator sees vehicles meet - a collision crashes both, a near miss is
counted (event log, control channel status) - and the monitor's exact tests, over many pairs."""

from __future__ import annotations

import numpy as np
from sim_harness import mission, run_until, start_mission

from sim.swarm import ControlChannel, ControlClient, ProximityMonitor


def _fly_to(s, i: int, east: float, north: float, alt: float) -> None:
    """Vehicle ``i`` flies to a point given from vehicle 1's home (a point shared in space)."""
    s.vehicle(i).inbox.load_plan(mission(s.vehicle(0).home_geo, [(16, east, north, alt, ())]))
    start_mission(s, i)


def test_two_vehicles_flown_into_each_other_both_crash_and_are_reported(swarms):
    s = swarms(2, spacing_m=40.0)  # vehicle 2 starts 40 m east of vehicle 1
    channel = ControlChannel(s, 0)
    _fly_to(s, 0, 20.0, 0.0, 15.0)  # both to the same point, 20 m east of vehicle 1, at 15 m
    _fly_to(s, 1, 20.0, 0.0, 15.0)
    assert run_until(s, lambda: s.vehicle(0).crashed and s.vehicle(1).crashed, 60)
    log = s.event_log()
    assert any("vehicle 1: crashed: collided with vehicle 2" in line for line in log)
    assert any("vehicle 2: crashed: collided with vehicle 1" in line for line in log)
    s.start()
    with ControlClient(channel.port) as c:
        status = c.request("status")
        encounters = c.request("encounters")
    assert status["collisions"] == 1 and status["near_misses"] == 0
    assert [e["kind"] for e in encounters] == ["collision"] and encounters[0]["vehicles"] == [1, 2]
    assert encounters[0]["min_3d_m"] < 1.0


def test_a_near_miss_is_counted_and_both_fly_on(swarms):
    s = swarms(2, spacing_m=40.0)
    _fly_to(s, 0, 20.0, -3.0, 15.0)  # 6 m apart horizontally at the same height: inside 10 m / 5 m
    _fly_to(s, 1, 20.0, 3.0, 15.0)
    assert run_until(s, lambda: s.vehicle(0).nav.state == 5 and s.vehicle(1).nav.state == 5, 60)
    s.run_for(1.0)
    assert not s.vehicle(0).crashed and not s.vehicle(1).crashed
    [e] = s.encounters()
    assert e["kind"] == "near-miss" and e["vehicles"] == [1, 2]
    assert 5.9 < e["min_horizontal_m"] < 6.1 and e["min_vertical_m"] < 0.5
    assert sum("near miss with vehicle" in line for line in s.event_log()) == 2  # one line per vehicle
    assert s.proximity.near_misses == 1


def test_monitor_exact_tests_and_encounter_lifetimes():
    m = ProximityMonitor(6, radius_m=0.5, horizontal_m=10.0, vertical_m=5.0)
    pos = np.array([[0, 0, 20], [9.9, 0, 20], [0, 0, 25.5], [100, 0, 20], [100.6, 0.3, 20.2], [50, 50, 20]], float)
    began, hit = m.step(0.0, pos, np.ones(6, bool))
    # 0-1 near (9.9 m), 0-2 not (5.5 m vertical), 3-4 collide (0.7 m < 1 m), 5 alone
    assert sorted((e.a, e.b, e.kind) for e in began) == [(0, 1, "near-miss"), (3, 4, "collision")]
    assert [(e.a, e.b) for e in hit] == [(3, 4)]
    pos[1, 0] = 7.0
    began, hit = m.step(0.02, pos, np.ones(6, bool))
    assert began == [] and hit == []  # the same encounters go on
    pos[1, 0] = 30.0
    m.step(0.04, pos, np.ones(6, bool))
    pos[1, 0] = 8.0
    began, _ = m.step(0.06, pos, np.ones(6, bool))
    assert [(e.a, e.b) for e in began] == [(0, 1)]  # separation regained, then lost again: a new one
    first = m.records()[0]
    assert (first.a, first.b) == (0, 1) and abs(first.min_horizontal_m - 7.0) < 1e-9
    assert m.near_misses == 2 and m.collisions == 1
    began, _ = m.step(0.08, pos, np.array([True, False, True, True, True, True]))
    assert began == []  # a vehicle on the ground (not in the mask) meets nobody


def test_monitor_matches_brute_force_on_a_crowd():
    rng = np.random.default_rng(11)
    pos = rng.uniform([0, 0, 0], [200, 200, 40], size=(400, 3))
    m = ProximityMonitor(400)
    began, _ = m.step(0.0, pos, np.ones(400, bool))
    d = pos[:, None, :] - pos[None, :, :]
    dh, dv = np.hypot(d[..., 0], d[..., 1]), np.abs(d[..., 2])
    want = {(a, b) for a, b in zip(*np.nonzero((dh < 10) & (dv < 5)), strict=True) if a < b}
    assert {(e.a, e.b) for e in began} == want and len(want) > 50


def test_monitor_never_misses_a_pair_as_vehicles_move():
    rng = np.random.default_rng(5)
    n = 150
    pos = rng.uniform([0, 0, 10], [150, 150, 40], size=(n, 3))
    vel = rng.uniform(-15, 15, size=(n, 3)) + [8.0, 0.0, 0.0]  # a shared drift and each its own motion
    m = ProximityMonitor(n)
    for k in range(150):
        m.step(k * 0.02, pos, np.ones(n, bool))
        d = pos[:, None, :] - pos[None, :, :]
        near = (np.hypot(d[..., 0], d[..., 1]) < 10) & (np.abs(d[..., 2]) < 5)
        want = {(a, b) for a, b in zip(*np.nonzero(near), strict=True) if a < b}
        got = {(int(a), int(b)) for a, b in zip(m._a[m._active], m._b[m._active], strict=True)}
        assert got == want, k
        pos += vel * 0.02
