"""Planned against flown: delivery operations over Helsinki, timed by fleet.timing, flown in the simulator.

    .venv/bin/python bench/timing.py                 # 6 operations of the demo's layout, ~1 min
    .venv/bin/python bench/timing.py --legs 12 --seed 3

The operations are the demo's (``fleet.world_instance`` over ``data/helsinki.json``, cells of 200 m,
the first home option of each operation): home station -> pickup (grab) -> drop-off (release) -> home,
planned around the buildings (``planner.plan``, clearance 2 m, as the dispatcher), built into the
delivery mission (``missions.delivery_mission``, 40 m cruise altitude, 10 m/s) and flown all at once by
one simulated vehicle each (``sim.Swarm`` in this process, 50 Hz, speed-up 30, over MAVLink). The
prediction reads each vehicle's parameters first (PARAM_REQUEST_READ). For each operation it prints
the straight-line time the GA optimised before (round trip / speed: the demo's ``EuclideanLegs``), the
timeline (``fleet.timing.delivery_timeline``), the flown time (mission start to disarm, from the
simulator's event log), their ratio, and planned vs used energy (the battery's joules). The wall time of
one timeline is measured too. The last line is one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from fleet import FleetWarning, world_instance  # noqa: E402
from fleet.timing import delivery_timeline, flight_energy_j  # noqa: E402
from missions import MissionClient, delivery_mission  # noqa: E402
from missions.builder import FlightSettings  # noqa: E402
from missions.param_read import read_kinematics  # noqa: E402
from planner import World, plan  # noqa: E402
from planner.cost import EnergyCost  # noqa: E402
from sim import Swarm, SwarmConfig  # noqa: E402
from sim.process import free_udp_base  # noqa: E402

HELSINKI = Path(__file__).resolve().parents[1] / "data" / "helsinki.json"
SPEED, CRUISE_ALT, CLEARANCE = 10.0, 40.0, 2.0
#: simulated seconds per wall second: at "max" the swarm thread starves the client of the GIL
SPEEDUP = 30.0


def operations(world: World, n: int, seed: int):
    """(home, pickup, drop-off) ENU ground points of the first ``n`` operations of a demo-like instance."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FleetWarning)  # stations moved out of buildings: expected here
        inst = world_instance(world, str(HELSINKI), 200.0, max(n, 4), 1, seed, speed_mps=SPEED)
        table = inst.table()
    out = []
    step = max(1, table.n_ops // n)  # spread over first, hand-off and last operations
    for op in table.operations[::step][:n]:
        home = inst.model.stations[op.options[0].station].position
        out.append((tuple(home), tuple(op.pickup), tuple(op.dropoff)))
    return out


def arm_and_start(client: MissionClient, system: int, tries: int = 3) -> None:
    """Arm and switch to the mission; an arming the vehicle denies (MAV_RESULT not ACCEPTED) is tried again."""
    for _ in range(tries):
        result = client.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1,), system=system)
        if result == mavlink.MAV_RESULT_ACCEPTED:
            client.start_mission(system=system)
            return
        time.sleep(0.5)
    print(f"vehicle {system}: arming denied (MAV_RESULT {result})", file=sys.stderr)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--legs", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    world = World.load(HELSINKI)
    cost = EnergyCost()
    ops = operations(world, args.legs, args.seed)
    missions = []
    for home, pickup, dropoff in ops:
        m = delivery_mission(world.origin, home, pickup, dropoff,
                             lambda a, b: plan(world, a, b, cost=cost, clearance=CLEARANCE).path,
                             cruise_alt_m=CRUISE_ALT, settings=FlightSettings(2.0, speed_mps=SPEED))
        missions.append(m)
    n = len(ops)
    base = free_udp_base(20 + 2 * n)
    homes = [tuple(float(v) for v in world.to_geodetic([h])[0]) for h, _, _ in ops]
    cfg = SwarmConfig(vehicles=n, homes=homes, world=world, speedup=SPEEDUP, gcs_remote_port=base,
                      api_remote_base=base + 1, gcs_port_base=base + 20, api_port_base=base + 20 + n)
    swarm = Swarm(cfg).start()
    rows = []
    try:
        with MissionClient(f"udpin:127.0.0.1:{base}") as client:
            for s in range(1, n + 1):
                client.wait_vehicle(s, timeout_s=20)
            kin = read_kinematics(client.conn, list(range(1, n + 1)))
            def predict():
                return [delivery_timeline(h, p, d, m.paths, kin[i + 1][0].at_speed(SPEED), cost=cost)[0]
                        for i, ((h, p, d), m) in enumerate(zip(ops, missions, strict=True))]

            timelines = predict()  # the first call loads (or compiles) the numba kernel
            t0 = time.perf_counter()
            predict()
            timeline_ms = 1000 * (time.perf_counter() - t0) / n
            for s, m in enumerate(missions, 1):
                client.upload(m.items, system=s)
            used0 = swarm.call(lambda: [swarm.batteries.report(i)["used_j"] for i in range(n)])
            wall0 = time.monotonic()
            for s in range(1, n + 1):
                arm_and_start(client, s)

            def all_disarmed() -> bool:
                return len({e.sysid for e in swarm.events if "disarmed" in e.text}) >= n

            swarm.wait_for(all_disarmed, timeout_s=120.0, poll_s=0.2)
            wall = time.monotonic() - wall0
            used = swarm.call(lambda: [swarm.batteries.report(i)["used_j"] for i in range(n)])
        events = list(swarm.events)
        for s in range(1, n + 1):
            if not any(e.sysid == s and "disarmed" in e.text for e in events):
                print(f"vehicle {s} did not finish:", swarm.event_log(s), file=sys.stderr)
    finally:
        swarm.stop()
    for i, ((home, pickup, dropoff), tl) in enumerate(zip(ops, timelines, strict=True)):
        sysid = i + 1
        start = next((e.t_s for e in events if e.sysid == sysid and "mode AUTO.MISSION" in e.text), math.nan)
        end = next((e.t_s for e in events if e.sysid == sysid and "disarmed" in e.text), math.nan)
        straight = (math.dist(home, pickup) + math.dist(pickup, dropoff) + math.dist(dropoff, home)) / SPEED
        k = kin[sysid][0].at_speed(SPEED)
        rows.append({"leg": i, "straight_s": round(straight, 2), "planned_s": round(tl.duration_s, 2),
                     "flown_s": round(end - start, 2), "ratio": round((end - start) / tl.duration_s, 4),
                     "planned_j": round(flight_energy_j(tl, k)), "used_j": round(used[i] - used0[i]),
                     "energy_ratio": round((used[i] - used0[i]) / flight_energy_j(tl, k), 4)})
    print(f"{'leg':>3} {'straight s':>10} {'planned s':>10} {'flown s':>9} {'flown/plan':>10} "
          f"{'planned kJ':>10} {'used kJ':>8} {'used/plan':>9}")
    for r in rows:
        print(f"{r['leg']:>3} {r['straight_s']:>10.1f} {r['planned_s']:>10.1f} {r['flown_s']:>9.1f} "
              f"{r['ratio']:>10.3f} {r['planned_j'] / 1000:>10.1f} {r['used_j'] / 1000:>8.1f} "
              f"{r['energy_ratio']:>9.3f}")
    flown = [r for r in rows if math.isfinite(r["flown_s"])]  # a leg that did not fly is listed, not averaged
    ratios = [r["ratio"] for r in flown] or [math.nan]
    summary = {"bench": "timing", "legs": rows, "seed": args.seed, "flown": len(flown),
               "ratio_mean": round(statistics.fmean(ratios), 4),
               "ratio_max_error": round(max(abs(r - 1) for r in ratios), 4),
               "energy_ratio_mean": round(statistics.fmean([r["energy_ratio"] for r in flown] or [math.nan]), 4),
               "straight_over_flown_mean": round(statistics.fmean([r["straight_s"] / r["flown_s"] for r in flown]
                                                                  or [math.nan]), 4),
               "timeline_ms_per_leg": round(timeline_ms, 3), "sim_wall_s": round(wall, 1)}
    print(f"{len(flown)} of {n} flown; flown/planned mean {summary['ratio_mean']:.3f}"
          f" (worst error {100 * summary['ratio_max_error']:.1f} %), "
          f"energy used/planned {summary['energy_ratio_mean']:.3f}; the straight-line model predicted "
          f"{100 * summary['straight_over_flown_mean']:.0f} % of the flown time; "
          f"{summary['timeline_ms_per_leg']:.2f} ms per timeline")
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
