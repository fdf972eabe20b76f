"""Benchmark of ``skyrelay serve`` under load: orders posted at a fixed rate while the WebSocket is read.

Starts the simulator on the demo's city (Helsinki buildings, ``--k`` drones per station: 84 drones with
the default 2) and the service (:class:`skyrelay.service.Service`, real HTTP on 127.0.0.1), then, from a
client process of its own, subscribes one WebSocket client and posts ``--orders`` orders (default 200)
at ``--rate`` per second (default 20), open loop: each request leaves at its time whether or not the
ones before have been answered. The destinations are the demo's (seeded, clear of buildings; relayed
across stations). It prints

* every answer's status (201, or 429/503 with a reason: counted by reason), and none lost: the ids of
  the 201s against the jobs in the SQLite file;
* API latency of ``POST /orders`` (p50, p95, max; the issue's target is p95 under 100 ms) and of
  ``GET /vehicles`` sampled twice a second during the load;
* the WebSocket's vehicle updates per second during the load;
* how many accepted orders were delivered within ``--wait`` wall seconds after the last post (default
  1500; it stops as soon as every one is delivered or lost, and says how long that took in wall and
  simulated seconds: the deliveries take as long as the fleet needs, relays of several legs).

One JSON line last.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing
import sqlite3
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import httpx  # noqa: E402
import numpy as np  # noqa: E402
from websockets.asyncio.client import connect  # noqa: E402

from fleet.dispatch import Dispatcher, DispatchOptions, charging_pads, fleet_homes  # noqa: E402  # noqa: E402
from fleet.telemetry import VehicleSpec  # noqa: E402
from planner import World  # noqa: E402
from skyrelay.demo import HELSINKI, demo_instance  # noqa: E402
from skyrelay.service import Service  # noqa: E402
from skyrelay.sim_process import SimProcess  # noqa: E402

TOKEN = "bench-token-0123456789abcdef"


async def _load(url: str, destinations: list[tuple[float, float]], rate: float) -> dict:
    auth = {"Authorization": f"Bearer {TOKEN}"}
    ws_frames: list[float] = []
    stop = asyncio.Event()

    async def subscribe() -> None:
        async with connect(url.replace("http://", "ws://") + "/ws", subprotocols=["bearer", TOKEN]) as ws:
            while not stop.is_set():
                try:
                    frame = json.loads(await asyncio.wait_for(ws.recv(), 1.0))
                except TimeoutError:
                    continue
                if frame["type"] == "vehicles":
                    ws_frames.append(time.monotonic())

    async with httpx.AsyncClient(base_url=url, headers=auth, timeout=60.0,
                                 limits=httpx.Limits(max_connections=200)) as client:
        sub = asyncio.create_task(subscribe())
        await asyncio.sleep(2.0)
        answers: list[tuple[int, float, dict]] = []
        gets: list[float] = []

        async def post(i: int, x: float, y: float) -> None:
            t = time.perf_counter()
            r = await client.post("/orders", json={"destination": {"x": x, "y": y}})
            answers.append((r.status_code, time.perf_counter() - t, r.json()))

        async def sample_gets() -> None:
            while not stop.is_set():
                t = time.perf_counter()
                await client.get("/vehicles")
                gets.append(time.perf_counter() - t)
                await asyncio.sleep(0.5)

        sampler = asyncio.create_task(sample_gets())
        t0 = time.monotonic()
        tasks = []
        for i, (x, y) in enumerate(destinations):
            await asyncio.sleep(max(0.0, t0 + i / rate - time.monotonic()))
            tasks.append(asyncio.create_task(post(i, x, y)))
        await asyncio.gather(*tasks)
        load_s = time.monotonic() - t0
        stop.set()
        await asyncio.gather(sub, sampler, return_exceptions=True)
    in_load = [t for t in ws_frames if t0 <= t <= t0 + load_s]
    return {"answers": answers, "gets": gets, "load_s": load_s, "ws_hz": len(in_load) / load_s if load_s else 0.0}


def _client(url: str, destinations: list[tuple[float, float]], rate: float, out) -> None:
    """The load in a process of its own, as a real client is: in the service's process its requests
    and the service's threads would share one interpreter lock, and each latency would count both."""
    out.put(asyncio.run(_load(url, destinations, rate)))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--orders", type=int, default=200)
    ap.add_argument("--rate", type=float, default=20.0, help="orders per second")
    ap.add_argument("--k", type=int, default=2, help="drones per station (2: 84 drones over Helsinki)")
    ap.add_argument("--speedup", type=float, default=20.0)
    ap.add_argument("--wait", type=float, default=1500.0,
                    help="wall seconds to wait for the deliveries at most (it ends once all are delivered or lost)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--keep", metavar="DIR", help="keep the run's SQLite file in DIR (default: a temporary folder)")
    args = ap.parse_args()
    world = World.load(HELSINKI)
    instance = demo_instance(world, str(HELSINKI), args.orders, args.k, args.seed, 200.0)
    destinations = [(j.destination[0], j.destination[1]) for j in instance.jobs]
    base = replace(instance, jobs=(), _table=None)  # every parcel comes as an order
    homes, specs = fleet_homes(world, base)
    stations = charging_pads(homes)
    work = tempfile.TemporaryDirectory(prefix="bench-serve-")
    db = Path(args.keep or work.name) / "run.sqlite"
    db.parent.mkdir(parents=True, exist_ok=True)
    print(f"serve bench: {len(destinations)} orders at {args.rate:g}/s, {len(specs)} drones, speed-up {args.speedup:g}",
          flush=True)
    with SimProcess.start(homes, speedup=args.speedup, world_path=str(HELSINKI), stations=stations,
                          seed=args.seed) as sim:
        specs = [VehicleSpec(s.id, f"udpin:127.0.0.1:{sim.gcs_remote_port}", s.sysid, s.station) for s in specs]
        d = Dispatcher(world, base, specs, db, DispatchOptions(algorithm="fjf", serve=True, seed=args.seed))
        d.plan_schedule()
        with Service(d, TOKEN, port=0, place_parcel=lambda oid, enu: sim.request("add_parcel", parcel=oid, enu=enu)
                     ) as svc:
            time.sleep(3.0)  # the vehicles heard and their telemetry rates set
            ctx = multiprocessing.get_context("spawn")
            results = ctx.Queue()
            client = ctx.Process(target=_client, args=(svc.url, destinations, args.rate, results), daemon=True)
            client.start()
            res = results.get(timeout=600)
            client.join(30)
            accepted = [a[2]["id"] for a in res["answers"] if a[0] == 201]
            t_wait, delivered = time.monotonic(), 0
            t_end = t_wait + args.wait
            with httpx.Client(base_url=svc.url, headers={"Authorization": f"Bearer {TOKEN}"}, timeout=30) as c:
                while time.monotonic() < t_end:
                    st = {o["id"]: o["status"] for o in c.get("/orders").json()["orders"]}
                    delivered = sum(st.get(i) == "delivered" for i in accepted)
                    if all(st.get(i) in ("delivered", "lost") for i in accepted):
                        break
                    time.sleep(2.0)
                lost = sum(st.get(i) == "lost" for i in accepted)
                waited_s = time.monotonic() - t_wait
            con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
            in_db = {r[0] for r in con.execute("SELECT id FROM jobs")}
            last_delivery = con.execute("SELECT max(t_s) FROM events WHERE kind = 'delivered'").fetchone()[0]
            con.close()
    work.cleanup()
    lat = np.array([a[1] for a in res["answers"] if a[0] == 201]) * 1000
    gets = np.array(res["gets"]) * 1000
    refused: dict[str, int] = {}
    for code, _, body in res["answers"]:
        if code != 201:
            key = f"{code} {body.get('detail', '')}"
            refused[key] = refused.get(key, 0) + 1
    out = {"orders": len(destinations), "rate_per_s": args.rate, "drones": len(specs), "speedup": args.speedup,
           "accepted": len(accepted), "refused": refused, "missing_from_db": len(set(accepted) - in_db),
           "post_p50_ms": round(float(np.percentile(lat, 50)), 1) if len(lat) else None,
           "post_p95_ms": round(float(np.percentile(lat, 95)), 1) if len(lat) else None,
           "post_max_ms": round(float(lat.max()), 1) if len(lat) else None,
           "get_vehicles_p50_ms": round(float(np.percentile(gets, 50)), 1) if len(gets) else None,
           "get_vehicles_p95_ms": round(float(np.percentile(gets, 95)), 1) if len(gets) else None,
           "load_s": round(res["load_s"], 1), "ws_vehicle_updates_per_s": round(res["ws_hz"], 2),
           "delivered": delivered, "lost": lost, "wait_s": args.wait, "waited_s": round(waited_s, 1),
           "last_delivery_sim_s": last_delivery}
    print(f"answers: {len(accepted)} x 201, refused {refused or 'none'}; "
          f"{out['missing_from_db']} accepted orders missing from SQLite")
    print(f"POST /orders latency: p50 {out['post_p50_ms']} ms, p95 {out['post_p95_ms']} ms, max {out['post_max_ms']} ms"
          f" (the load took {out['load_s']} s)")
    print(f"GET /vehicles latency under load: p50 {out['get_vehicles_p50_ms']} ms, p95 {out['get_vehicles_p95_ms']} ms")
    print(f"WebSocket: {out['ws_vehicle_updates_per_s']} vehicle updates per second")
    print(f"delivered {delivered}/{len(accepted)} accepted, lost {lost}, after {waited_s:.0f} s of waiting (at most "
          f"{args.wait:g} s); the last delivery at {last_delivery or 0:.0f} s of the simulator's clock")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
