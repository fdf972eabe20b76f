"""Benchmark of mission uploads: our client against MAVSDK-Python, on one simulated vehicle, with loss.

One run, one simulated vehicle (``sim.Swarm``, PX4-SITL-like, mission server on ``missions.transfer``)
in a process of its own (so that neither client shares an interpreter with the simulator's loop), both
clients over real UDP on 127.0.0.1: ours on the GCS link, MAVSDK's ``mission_raw.upload_mission``
on the API link. The simulator drops each datagram with probability p in both directions on both links
(telemetry and heartbeats included). For each (client, p, items) it uploads ``tries`` times and records
whether the client reported success, whether the vehicle really stored the plan (read from the vehicle
itself after each try), and the wall time of each successful upload. Before every try the vehicle's
mission is emptied and any transfer still running on the vehicle is allowed to end.

Baseline named by the issue: MAVSDK-Python. Targets: at least as fast as MAVSDK at 0 % loss, 100 %
success at 30 % loss.

Runs (the issue's full matrix takes hours at 30 % loss, where every item costs ~0.26 s by design of the
0.25 s protocol timer):

* default: 100 and 1,000 items at 0 % (20 tries each), 100 items at 10 % and 30 % (4 tries each);
* ``--quick``: 100 items at 0 %, 20 items at 30 %, 3 tries;
* ``--full``: 100 and 1,000 items at 0, 10 and 30 %, 20 tries each;
* or choose: ``--sizes 100,1000 --losses 0,0.1,0.3 --tries 20 --lossy-tries 20``;
* ``--fleet 100``: instead, 100 vehicles upload and verify a 100-item mission at once through one
  client on one UDP port (the "one process drives 100 vehicles" claim).

Reading the 0 % figures: the simulator answers once per physics tick (50 Hz of simulated time, so
2 ms of wall time at the default ``--speedup 10``), which bounds both clients at one item per tick. At
``--speedup 20`` (1 ms ticks, the simulator near saturation) MAVSDK's native turnaround makes more ticks
than our Python reader thread and wins at 1,000 items; say which speedup you quote.

Prints a table and ends with one JSON line.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing
import os
import random
import socket
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from missions.client import MissionClient  # noqa: E402
from missions.errors import MissionError  # noqa: E402
from missions.items import MissionItem, items_match, renumber  # noqa: E402
from sim import Swarm, SwarmConfig  # noqa: E402
from sim.errors import SimConfigError  # noqa: E402

FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z", "mission_type")


def plan_of(n: int, home: tuple[float, float, float]) -> tuple[MissionItem, ...]:
    lat0, lon0, _ = home
    return renumber(MissionItem.at(0, mavlink.MAV_CMD_NAV_WAYPOINT, lat0 + 1e-5 * (i % 97), lon0 + 1e-5 * (i // 97),
                                   10.0 + i % 40, params=(0.0, 2.0, 0.0, float("nan"))) for i in range(n))


def open_swarm(speedup: float, vehicles: int = 1) -> Swarm:
    rng = random.Random(os.getpid() ^ int(time.time()))
    for _ in range(50):
        base = rng.randrange(21000, 59000 - 2 * vehicles, 10)
        try:
            for p in range(base, base + 20 + 2 * vehicles):
                with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                    s.bind(("127.0.0.1", p))
            cfg = SwarmConfig(vehicles=vehicles, gcs_remote_port=base, api_remote_base=base + 1,
                              gcs_port_base=base + 20, api_port_base=base + 20 + vehicles, speedup=speedup,
                              params={"MIS_MAX_ITEMS": 2000})
            return Swarm(cfg).start()
        except (OSError, SimConfigError):
            continue
    raise RuntimeError("no free UDP port range")


def _serve_sim(conn, speedup: float, vehicles: int) -> None:
    """The simulator's process: a swarm, driven by requests on a pipe (so that neither client shares a
    Python interpreter, and its lock, with the simulator's loop)."""
    swarm = open_swarm(speedup, vehicles)
    cfg = swarm.config
    conn.send({"gcs_remote": cfg.gcs_remote_port, "api_remote": swarm.ports(0)["api_remote"],
               "homes": [tuple(swarm.vehicles[i].home_geo) for i in range(vehicles)]})
    try:
        while True:
            op, *args = conn.recv()
            if op == "stop":
                break
            try:
                if op == "faults":
                    swarm.set_link_faults(None, loss=args[0])
                    conn.send((True, None))
                elif op == "reset":
                    i = args[0]
                    deadline = time.monotonic() + 8.0  # let a transfer still running end (5 s silence)
                    while swarm.call(lambda i=i: swarm.vehicles[i].inbox.missions.busy) and time.monotonic() < deadline:
                        time.sleep(0.05)
                    swarm.call(lambda i=i: swarm.vehicles[i].inbox.missions.set_plan((), 0))
                    conn.send((True, None))
                elif op == "plan":
                    conn.send((True, tuple(swarm.call(lambda i=args[0]: swarm.vehicles[i].inbox.missions.plan(0)))))
                else:
                    conn.send((False, f"unknown op {op}"))
            except Exception as exc:  # noqa: BLE001 - reported to the parent
                conn.send((False, repr(exc)))
    finally:
        swarm.stop()
        conn.send((True, None))


class SimProcess:
    """A swarm in a child process; ``call(op, *args)`` runs one request there."""

    def __init__(self, speedup: float, vehicles: int = 1) -> None:
        ctx = multiprocessing.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_serve_sim, args=(child, speedup, vehicles), daemon=True)
        self.proc.start()
        self.info = self.conn.recv()

    def call(self, op: str, *args):
        self.conn.send((op, *args))
        ok, value = self.conn.recv()
        if not ok:
            raise RuntimeError(value)
        return value

    def close(self) -> None:
        try:
            self.conn.send(("stop",))
            self.conn.recv()
        except (OSError, EOFError):
            pass
        self.proc.join(timeout=10)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(timeout=5)


def reset_vehicle(sim: SimProcess, i: int = 0) -> None:
    sim.call("reset", i)


def stored_ok(sim: SimProcess, plan, i: int = 0) -> bool:
    return items_match(sim.call("plan", i), plan)


def run_ours(swarm: SimProcess, plan, tries: int) -> list[dict]:
    out = []
    client = MissionClient(f"udpin:127.0.0.1:{swarm.info['api_remote']}")
    try:
        client.wait_vehicle(1, timeout_s=30)
    except MissionError:
        client.close()
        return [{"ok": False, "time_s": 0.0, "stored": False, "error": "no vehicle"}] * tries
    for _ in range(tries):
        reset_vehicle(swarm)
        t0 = time.perf_counter()
        try:
            client.upload(plan, system=1)
            ok, error = True, None
        except MissionError as exc:
            ok, error = False, type(exc).__name__
        out.append({"ok": ok, "time_s": time.perf_counter() - t0, "stored": stored_ok(swarm, plan), "error": error})
    client.close()
    return out


def run_mavsdk(swarm: SimProcess, plan, tries: int) -> list[dict]:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionItem as RawItem
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    raw = [RawItem(**{f: getattr(i, f) for f in FIELDS}) for i in plan]

    async def session() -> list[dict]:
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        out = []
        async with Mavsdk(config) as m:
            await m.add_any_connection(f"udpin://127.0.0.1:{swarm.info['api_remote']}")
            system = await m.first_autopilot(timeout_s=30.0)
            if system is None:
                return [{"ok": False, "time_s": 0.0, "stored": False, "error": "no autopilot"}] * tries
            mr = MissionRawAsync(system)
            for _ in range(tries):
                await asyncio.to_thread(reset_vehicle, swarm)
                t0 = time.perf_counter()
                try:
                    await asyncio.wait_for(mr.upload_mission(raw), 900)
                    ok, error = True, None
                except Exception as exc:  # noqa: BLE001 - MAVSDK raises its own result types
                    ok, error = False, type(exc).__name__
                dt = time.perf_counter() - t0
                out.append({"ok": ok, "time_s": dt, "stored": stored_ok(swarm, plan), "error": error})
        return out

    return asyncio.run(session())


def run_fleet(vehicles: int, items: int, speedup: float) -> dict:
    """All vehicles of a swarm upload (and verify) a mission at once through one client on one port."""
    sim = SimProcess(speedup, vehicles)
    try:
        with MissionClient(f"udpin:127.0.0.1:{sim.info['gcs_remote']}") as client:
            for sysid in range(1, vehicles + 1):
                client.wait_vehicle(sysid, timeout_s=30)
            plans = {s: plan_of(items, sim.info["homes"][s - 1]) for s in range(1, vehicles + 1)}
            t0 = time.perf_counter()
            futures = {s: client.upload_async(p, system=s, verify=True) for s, p in plans.items()}
            ok = sum(f.exception(timeout=600) is None for f in futures.values())
            dt = time.perf_counter() - t0
        stored = sum(stored_ok(sim, p, s - 1) for s, p in plans.items())
    finally:
        sim.close()
    return {"vehicles": vehicles, "items": items, "uploaded_ok": ok, "stored_ok": stored, "time_s": dt}


def summary(name: str, loss: float, n: int, runs: list[dict]) -> dict:
    times = [r["time_s"] for r in runs if r["ok"]]
    return {"client": name, "loss": loss, "items": n, "tries": len(runs),
            "reported_ok": sum(r["ok"] for r in runs), "stored_ok": sum(r["stored"] for r in runs),
            "false_failures": sum((not r["ok"]) and r["stored"] for r in runs),
            "median_s": statistics.median(times) if times else None,
            "errors": sorted({r["error"] for r in runs if r["error"]})}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--sizes", type=lambda s: [int(v) for v in s.split(",")])
    ap.add_argument("--losses", type=lambda s: [float(v) for v in s.split(",")])
    ap.add_argument("--tries", type=int, help="tries at 0 %% loss (default 20)")
    ap.add_argument("--lossy-tries", type=int, help="tries with loss (default 4, --full 20)")
    ap.add_argument("--lossy-sizes", type=lambda s: [int(v) for v in s.split(",")],
                    help="item counts tried with loss (default 100; --full: the sizes)")
    ap.add_argument("--speedup", type=float, default=10.0,
                    help="simulator clock (default 10: a 2 ms tick, which the simulator holds on a shared core)")
    ap.add_argument("--fleet", type=int, metavar="N",
                    help="instead: N vehicles upload and verify a 100-item mission at once over one port")
    args = ap.parse_args(argv)
    if args.fleet:
        row = run_fleet(args.fleet, 100, args.speedup)
        print(f"fleet: {row['vehicles']} vehicles x {row['items']} items uploaded+verified in {row['time_s']:.2f} s,"
              f" {row['uploaded_ok']} reported ok, {row['stored_ok']} stored")
        print(json.dumps({"bench": "missions-fleet", **row}))
        return 0
    if args.quick:
        sizes, losses, tries, lossy_tries, lossy_sizes = [100], [0.0, 0.3], 3, 3, [20]
    elif args.full:
        sizes, losses, tries, lossy_tries, lossy_sizes = [100, 1000], [0.0, 0.1, 0.3], 20, 20, [100, 1000]
    else:
        sizes, losses, tries, lossy_tries, lossy_sizes = [100, 1000], [0.0, 0.1, 0.3], 20, 4, [100]
    sizes, losses = args.sizes or sizes, args.losses if args.losses is not None else losses
    tries, lossy_tries = args.tries or tries, args.lossy_tries or lossy_tries
    lossy_sizes = args.lossy_sizes or lossy_sizes
    sim = SimProcess(args.speedup)
    rows = []
    try:
        home = sim.info["homes"][0]
        for loss in losses:
            sim.call("faults", loss)
            for n in sizes if loss == 0 else lossy_sizes:
                plan = plan_of(n, home)
                k = tries if loss == 0 else lossy_tries
                for name, runner in (("skyrelay", lambda p=plan, k=k: run_ours(sim, p, k)),
                                     ("mavsdk", lambda p=plan, k=k: run_mavsdk(sim, p, k))):
                    row = summary(name, loss, n, runner())
                    rows.append(row)
                    med = f"{row['median_s']:.3f}" if row["median_s"] is not None else "-"
                    print(f"{name:9s} loss {loss:4.0%} items {n:5d}"
                          f"  reported {row['reported_ok']:2d}/{row['tries']}"
                          f"  stored {row['stored_ok']:2d}/{row['tries']}  median {med:>7s} s"
                          f"  {','.join(row['errors'])}", flush=True)
    finally:
        sim.close()
    ratios = {}
    for n in sizes:
        a = next((r for r in rows if r["client"] == "skyrelay" and r["loss"] == 0 and r["items"] == n), None)
        b = next((r for r in rows if r["client"] == "mavsdk" and r["loss"] == 0 and r["items"] == n), None)
        if a and b and a["median_s"] and b["median_s"]:
            ratios[str(n)] = round(b["median_s"] / a["median_s"], 2)
    print("speed ratio MAVSDK/ours at 0 % loss (>1: ours faster):", ratios)
    print(json.dumps({"bench": "missions", "speedup": args.speedup, "speed_ratio_mavsdk_over_ours_0loss": ratios,
                      "rows": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
