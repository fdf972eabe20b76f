"""Benchmark of the simulator: vehicle-seconds simulated per CPU-second, vehicles flying missions.

Every vehicle flies a 4-waypoint square (80 m sides, 20 m up, DO_JUMP forever) with full telemetry at
PX4's GCS-link rates on both of its links (31 messages per simulated second per link, see
``sim.vehicle.telemetry.DEFAULT_RATES_HZ``), sent over real UDP to bound sockets that never read (the kernel
drops what overflows, as with a ground station that is not listening). The swarm runs at
``speedup = max`` in this process; CPU time is this process's (``time.process_time``), so the
figure is per core.

Baseline named by the issue: PX4 SITL needs about one core per vehicle at 1x real time, i.e. about
1 vehicle-second per CPU-second. The target is 1,000 at 100 vehicles.

Prints a table (best of 3 runs up to 100 vehicles: other processes only ever add CPU time), the
largest swarm that holds 10x real time on one core (bisection), and one JSON line.
``--quick`` measures fewer simulated seconds and skips 500 vehicles.

``--vehicles N [--processes P]`` measures one sharded swarm instead (:mod:`sim.process.shards`: networks of
at most 254, network n on network 0's ports + n*1000, grouped into P child processes, default 2): each
child opens its networks' swarms, every vehicle flying the square, and after a common start steps
them in turns (0.5 simulated s each) for ``--sim-s`` seconds at ``speedup = max``. The JSON line's
``"realtime_factor"`` is simulated seconds per CPU-second of the slowest child (each child is one
thread, so one core: the factor the swarm holds when each child has a core of its own);
``"realtime_factor_wall"`` is per wall second of the slowest child, which the other users of a shared
machine lower (the load average before the run is in the line).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import socket
import subprocess
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from missions.items import MissionItem  # noqa: E402
from planner.geo import Origin, enu_to_geodetic  # noqa: E402
from sim import Swarm, SwarmConfig  # noqa: E402
from sim.errors import SimConfigError  # noqa: E402
from sim.process import (  # noqa: E402
    group_networks,
    plan_networks,
    ports_free,  # noqa: E402
)


def square_mission(home: tuple[float, float, float]) -> list[MissionItem]:
    o = Origin(*home)
    items = []
    for k, (e, n) in enumerate([(80, 0), (80, 80), (0, 80), (0, 0)]):
        lat, lon, _ = enu_to_geodetic(e, n, 0.0, o)
        items.append(MissionItem.at(k, mavlink.MAV_CMD_NAV_WAYPOINT, float(lat), float(lon), 20.0, current=int(k == 0)))
    items.append(MissionItem(4, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_JUMP, param1=0, param2=-1))  # forever
    return items


def _sinks(base: int, count: int) -> list[socket.socket]:
    out = []
    for p in range(base, base + count):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", p))
        out.append(s)
    return out


def open_swarm(n: int, seed: int) -> tuple[Swarm, list[socket.socket]]:
    """A swarm of ``n`` on free ports (random bases, retried)."""
    rng = random.Random(seed)
    for _ in range(20):
        base = rng.randrange(20000, 60000 - 2 * n - 40, 10)
        sinks: list[socket.socket] = []
        try:
            sinks = _sinks(base, 11)
            with warnings.catch_warnings():  # > 254 vehicles share system ids: fine for throughput
                warnings.simplefilter("ignore")
                cfg = SwarmConfig(vehicles=n, speedup=float("inf"), gcs_remote_port=base, api_remote_base=base + 1,
                                  gcs_port_base=base + 20, api_port_base=base + 20 + n, seed=seed)
            return Swarm(cfg), sinks
        except (OSError, SimConfigError):
            for s in sinks:
                s.close()
    raise RuntimeError("no free port range found")


def measure(n: int, sim_s: float, seed: int = 1) -> dict:
    swarm, sinks = open_swarm(n, seed)
    try:
        for v in swarm.vehicles:
            v.inbox.load_plan(square_mission(v.home_geo))
            v.arm()
            from sim.wire import modes

            v.set_mode(modes.AUTO_MISSION)
        swarm.run_for(2.0)  # warm-up: take-off transients, first conversions
        sent0 = sum(ln.sent_datagrams for v in swarm.vehicles for ln in v.links)
        c0, w0 = time.process_time(), time.perf_counter()
        swarm.run_for(sim_s)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        sent = sum(ln.sent_datagrams for v in swarm.vehicles for ln in v.links) - sent0
        flying = int(swarm.airborne.sum())
    finally:
        swarm.close()
        for s in sinks:
            s.close()
    return {"vehicles": n, "sim_s": sim_s, "cpu_s": round(cpu, 3), "wall_s": round(wall, 3),
            "vehicle_s_per_cpu_s": round(n * sim_s / cpu, 1), "realtime_factor": round(sim_s / cpu, 2),
            "datagrams_per_sim_s": round(sent / sim_s, 1), "airborne": flying}


def largest_holding_10x(rows: list[dict], sim_s: float) -> tuple[int, list[tuple[int, float]]]:
    """Bisect (to 10 vehicles) between the largest measured size that holds 10x and the next that does not."""
    ok = [r["vehicles"] for r in rows if r["realtime_factor"] >= 10.0]
    bad = [r["vehicles"] for r in rows if r["realtime_factor"] < 10.0]
    lo = max(ok) if ok else 1
    hi = min([n for n in bad if n > lo], default=lo * 4)
    probes: list[tuple[int, float]] = []
    while hi - lo > 10:
        mid = (lo + hi) // 20 * 10 or lo + 1
        if mid <= lo:
            break
        factor = measure(mid, sim_s)["realtime_factor"]
        probes.append((mid, factor))
        lo, hi = (mid, hi) if factor >= 10.0 else (lo, mid)
    return lo, probes


def _fly(swarm: Swarm) -> None:
    from sim.wire import modes

    for v in swarm.vehicles:
        v.inbox.load_plan(square_mission(v.home_geo))
        v.arm()
        v.set_mode(modes.AUTO_MISSION)


def _shard_plan(total: int, base: int, processes: int):
    """The networks of a ``total`` swarm whose network 0 streams to ``base`` .. ``base + 10`` and binds
    from ``base + 20``, grouped for ``processes`` children."""
    per = -(-total // -(-total // 254))  # the vehicles of the largest network
    cfg = SwarmConfig(vehicles=1, speedup=float("inf"), gcs_remote_port=base, api_remote_base=base + 1,
                      gcs_port_base=base + 20, api_port_base=base + 20 + per)
    return group_networks(plan_networks(total, cfg), processes)


def shard_worker(total: int, base: int, processes: int, k: int, sim_s: float) -> int:
    """Child ``k``: open its networks, fly, say ``ready``, wait for ``go`` on stdin, measure, print JSON."""
    group = _shard_plan(total, base, processes)[k]
    swarms, sinks = [], []
    try:
        for net in group:
            sinks += _sinks(net.config.gcs_remote_port, 11)
            swarms.append(Swarm(net.config))
            _fly(swarms[-1])
        for s in swarms:
            s.run_for(2.0)  # warm-up: take-off transients, first conversions
        print("ready", flush=True)
        sys.stdin.readline()
        sent0 = sum(ln.sent_datagrams for s in swarms for v in s.vehicles for ln in v.links)
        c0, w0 = time.process_time(), time.perf_counter()
        done = 0.0
        while done < sim_s - 1e-9:
            step = min(0.5, sim_s - done)
            for s in swarms:
                s.run_for(step)
            done += step
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        sent = sum(ln.sent_datagrams for s in swarms for v in s.vehicles for ln in v.links) - sent0
        print(json.dumps({"process": k, "networks": [n.index for n in group],
                          "vehicles": sum(n.vehicles for n in group), "cpu_s": round(cpu, 3), "wall_s": round(wall, 3),
                          "datagrams_per_sim_s": round(sent / sim_s, 1),
                          "airborne": int(sum(s.airborne.sum() for s in swarms))}), flush=True)
    finally:
        for s in swarms:
            s.close()
        for sock in sinks:
            sock.close()
    return 0


def _free_base(networks: int) -> int:
    rng = random.Random()
    span = 20 + 2 * 254
    for _ in range(200):
        base = rng.randrange(20000, 64000 - 1000 * networks, 10)
        if all(ports_free(list(range(base + 1000 * n, base + 1000 * n + span))) for n in range(networks)):
            return base
    raise RuntimeError("no free port ranges found")


def measure_sharded(total: int, processes: int, sim_s: float) -> dict:
    """One sharded swarm of ``total`` over ``processes`` children (see the module docstring)."""
    load = os.getloadavg()
    networks = sum(len(g) for g in _shard_plan(total, 20000, processes))
    base = _free_base(networks)
    groups = _shard_plan(total, base, processes)
    procs = [subprocess.Popen([sys.executable, "-P", __file__, "--worker", str(k), "--vehicles", str(total),
                               "--processes", str(processes), "--base", str(base), "--sim-s", str(sim_s)],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
             for k in range(len(groups))]
    try:
        for p in procs:
            if p.stdout.readline().strip() != "ready":
                raise RuntimeError(f"a shard worker did not start (exit code {p.wait(timeout=30)})")
        for p in procs:
            p.stdin.write("go\n")
            p.stdin.flush()
        results = [json.loads(p.stdout.readline()) for p in procs]
    finally:
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
    cpu, wall = max(r["cpu_s"] for r in results), max(r["wall_s"] for r in results)
    return {"bench": "sim-sharded", "vehicles": total, "networks": networks, "processes": len(groups),
            "sim_s": sim_s, "realtime_factor": round(sim_s / cpu, 2), "realtime_factor_wall": round(sim_s / wall, 2),
            "vehicle_s_per_cpu_s": round(total * sim_s / sum(r["cpu_s"] for r in results), 1),
            "airborne": sum(r["airborne"] for r in results), "loadavg_before": [round(x, 2) for x in load],
            "cpus": os.cpu_count(), "shards": results}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs, no 500-vehicle swarm")
    ap.add_argument("--vehicles", type=int, default=None, help="measure one sharded swarm of this many instead")
    ap.add_argument("--processes", type=int, default=2, help="child processes of the sharded swarm (default 2)")
    ap.add_argument("--sim-s", type=float, default=20.0, help="simulated seconds of the sharded run (default 20)")
    ap.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--base", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker is not None:
        return shard_worker(args.vehicles, args.base, args.processes, args.worker, args.sim_s)
    if args.vehicles is not None:
        r = measure_sharded(args.vehicles, args.processes, args.sim_s)
        for sh in r["shards"]:
            print(f"process {sh['process']}: networks {sh['networks']}, {sh['vehicles']} vehicles, "
                  f"{sh['airborne']} airborne, {sh['cpu_s']:.2f} CPU s, {sh['wall_s']:.2f} wall s "
                  f"for {r['sim_s']:g} simulated s")
        print(f"{r['vehicles']} vehicles in {r['networks']} networks over {r['processes']} processes: "
              f"{r['realtime_factor']:.2f}x real time per CPU-second of the slowest process, "
              f"{r['realtime_factor_wall']:.2f}x per wall second (load average before: {r['loadavg_before'][0]}, "
              f"{r['cpus']} CPUs)")
        print(json.dumps(r))
        return 0
    sizes = [1, 10, 100] if args.quick else [1, 10, 100, 500]
    rows = []
    for n in sizes:
        sim_s = (20.0 if args.quick else 60.0) if n <= 10 else (5.0 if args.quick else 20.0)
        if n >= 500:
            sim_s = 10.0
        repeats = 3 if n <= 100 else 1  # best of 3 where cheap: the machine is shared, noise only adds
        rows.append(min((measure(n, sim_s, seed=k + 1) for k in range(repeats)), key=lambda r: r["cpu_s"]))
    print(f"{'vehicles':>8} {'sim s':>6} {'cpu s':>7} {'veh-s/cpu-s':>12} {'x realtime':>11} {'datagrams/s':>12}")
    for r in rows:
        print(f"{r['vehicles']:>8} {r['sim_s']:>6.0f} {r['cpu_s']:>7.2f} {r['vehicle_s_per_cpu_s']:>12.1f} "
              f"{r['realtime_factor']:>11.2f} {r['datagrams_per_sim_s']:>12.1f}")
    at100 = next((r["vehicle_s_per_cpu_s"] for r in rows if r["vehicles"] == 100), None)
    largest, probes = largest_holding_10x(rows, 5.0 if args.quick else 10.0)
    print(f"largest swarm holding 10x real time on one core: {largest} vehicles "
          f"(bisection: {', '.join(f'{n}: {x:.1f}x' for n, x in probes)})")
    if at100 is not None:
        print(f"at 100 vehicles: {at100:.0f} vehicle-s per CPU-s = {at100:.0f}x PX4 SITL (~1 per core at 1x); "
              f"target 1000")
    print(json.dumps({"bench": "sim", "rows": rows, "largest_10x": largest, "bisection": probes,
                      "vehicle_s_per_cpu_s_at_100": at100, "baseline_px4_sitl_vehicle_s_per_cpu_s": 1.0}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
