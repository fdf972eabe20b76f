"""Every fault switch shows its effect: link loss, delay, duplication, reordering, outage windows;
battery failure, motor failure and GPS loss."""

from __future__ import annotations

import time

from sim_harness import NET_SPEEDUP, connect, mission, recv, run_until, start_mission

from sim.wire import modes
from tests.waiting import wait_until


def pings(conn, n: int, first_seq: int = 0, wait_s: float = 2.0) -> dict[int, int]:
    """Send ``n`` PINGs and count the replies to each sequence number."""
    for k in range(n):
        conn.mav.ping_send(k, first_seq + k, 0, 0)
        time.sleep(0.001)
    got: dict[int, int] = {}
    end = time.monotonic() + wait_s
    while time.monotonic() < end:
        m = conn.recv_match(type="PING", blocking=True, timeout=0.1)
        if m is not None:
            got[m.seq] = got.get(m.seq, 0) + 1
    return got


def test_loss_drops_datagrams_both_ways(swarms):
    s = swarms(1, speedup=20, seed=3).start()
    conn = connect(s)
    assert len(pings(conn, 50, 0, 1.0)) == 50
    s.set_link_faults(0, "gcs", loss=0.5)
    answered = len(pings(conn, 200, 1000, 1.0))
    assert 15 <= answered <= 90  # about a quarter (half each way)
    s.set_link_faults(0, "gcs", loss=1.0)
    t_lost = s.time_s()  # what was sent before has arrived once the vehicles' clock has moved on
    assert wait_until(lambda: s.time_s() >= t_lost + 4.0, 10.0), "the simulator's clock stopped"
    while conn.recv_match(blocking=False) is not None:
        pass
    assert recv(conn, ["HEARTBEAT", "ATTITUDE", "PING"], 1.0) is None
    conn.close()


def test_delay_adds_latency_in_simulated_time(swarms):
    s = swarms(1, speedup=5).start()
    conn = connect(s)

    def round_trip(seq):
        t0 = s.time_s()
        conn.mav.ping_send(0, seq, 0, 0)
        assert recv(conn, "PING", 10, where=lambda m: m.seq == seq) is not None
        return s.time_s() - t0

    base = min(round_trip(k) for k in range(3))
    s.set_link_faults(0, "gcs", delay_s=1.0)
    delayed = round_trip(10)
    assert delayed >= 2.0 - 0.05 and delayed - base >= 1.5  # one second each way, on top of the base
    conn.close()


def test_duplication_delivers_twice(swarms):
    s = swarms(1, speedup=20).start()
    conn = connect(s)
    assert set(pings(conn, 20, 0, 1.0).values()) == {1}
    s.set_link_faults(0, "gcs", duplicate=1.0)
    counts = pings(conn, 20, 100, 1.0)
    assert len(counts) == 20 and min(counts.values()) >= 2  # request doubled, replies doubled
    conn.close()


def test_reordering_swaps_datagrams(swarms):
    s = swarms(1, speedup=10, seed=1).start()
    conn = connect(s)

    def inversions(n=120):
        times = []
        for _ in range(n):
            m = recv(conn, "ATTITUDE", 5)
            if m is None:
                break
            times.append(m.time_boot_ms)
        return sum(b < a for a, b in zip(times, times[1:], strict=False))

    assert inversions() == 0
    s.set_link_faults(0, "gcs", reorder=0.5)
    assert inversions() >= 3
    conn.close()


def test_outage_window_silences_the_link_then_it_comes_back(swarms):
    s = swarms(1, speedup=10).start()
    conn = connect(s)
    t0 = s.time_s()
    s.set_link_faults(0, "gcs", outages=[(t0 + 2.0, t0 + 6.0)])
    stamps = []

    def past_the_window() -> bool:
        m = recv(conn, "GLOBAL_POSITION_INT", 2)
        if m is not None:
            stamps.append(m.time_boot_ms)
        return bool(stamps) and stamps[-1] >= (t0 + 8.0) * 1000

    wait_until(past_the_window, 5.0, interval_s=0)
    inside = [t for t in stamps if (t0 + 2.1) * 1000 <= t <= (t0 + 5.9) * 1000]
    assert not inside
    assert any(t > (t0 + 6.0) * 1000 for t in stamps) and any(t < (t0 + 2.0) * 1000 for t in stamps)
    conn.close()


def _flying(s, alt=20.0):
    v = s.vehicle(0)
    v.inbox.load_plan(mission(s.config.home, [(16, 0, 0, alt, ()), (16, 200, 0, alt, ())]))
    start_mission(s)
    assert run_until(s, lambda: v.kin.pos[0, 2] > alt - 1, 60)
    return v


def test_battery_failure_lands_the_vehicle(swarms):
    s = swarms(1)
    v = _flying(s)
    s.set_vehicle_faults(0, battery_failure=True)
    assert run_until(s, lambda: v.mode == modes.AUTO_LAND, 2)
    assert run_until(s, lambda: not v.airborne, 120)
    assert not v.crashed
    log = s.event_log()
    assert any("battery failure" in e for e in log) and any("battery emergency" in e for e in log)
    assert run_until(s, lambda: not v.armed, 10)
    assert v.arm() == "battery critical"  # arming denied


def test_motor_failure_brings_it_down(swarms):
    s = swarms(1)
    v = _flying(s)
    s.set_vehicle_faults(0, motor_failure=True)
    assert run_until(s, lambda: v.crashed, 10)
    assert v.kin.pos[0, 2] <= v.kin.ground[0] + 1e-6
    assert any("crashed: hit the ground" in e for e in s.event_log())
    assert s.state(0)["crashed"] and not s.state(0)["armed"]


def test_gps_loss_lands_and_blocks_arming(swarms):
    s = swarms(1, speedup=NET_SPEEDUP).start()
    conn = connect(s)
    s.call(lambda: _flying_started(s))
    assert s.wait_for(lambda: s.vehicle(0).kin.pos[0, 2] > 10, 30)
    s.set_vehicle_faults(0, gps_loss=True)
    assert recv(conn, "GPS_RAW_INT", 5, where=lambda m: m.fix_type == 0) is not None
    assert s.wait_for(lambda: s.vehicle(0).mode == modes.AUTO_LAND, 5)
    assert s.wait_for(lambda: not s.vehicle(0).armed, 60)
    while conn.recv_match(blocking=False) is not None:  # a loaded machine leaves a backlog of telemetry
        pass
    conn.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    ack = recv(conn, "COMMAND_ACK", 15.0, where=lambda m: m.command == 400)
    assert ack is not None and ack.result == 2
    while conn.recv_match(blocking=False) is not None:
        pass
    assert recv(conn, "GLOBAL_POSITION_INT", 1.0) is None  # no fix, no position
    s.set_vehicle_faults(0, gps_loss=False)
    assert recv(conn, "GLOBAL_POSITION_INT", 5) is not None
    conn.close()


def _flying_started(s):
    v = s.vehicle(0)
    v.inbox.load_plan(mission(s.config.home, [(16, 0, 0, 20, ()), (16, 200, 0, 20, ())]))
    start_mission(s)
