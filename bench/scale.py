"""The leg matrix of a big generated city: serial against Ray with 1 and 2 workers, and on a local
two-node Ray cluster (``ray.cluster_utils.Cluster``), over one roadmap built once for the whole world.

    .venv/bin/python bench/scale.py                          # the issue's size: 50,000 buildings, 5,000 legs
    .venv/bin/python bench/scale.py --world /tmp/city50k.json   # the same city from a file (keeps its roadmap)
    .venv/bin/python bench/scale.py --buildings 5000 --legs 400 --cell-side 250   # a quick check

A city of ``--buildings`` (planner.citygen, ``--seed``) is generated, or ``--world`` loaded (a world
file keeps its roadmap beside it, so a second run does not build it again); ``--region S`` crops it to
the central S x S metres (default 0: the whole city). Cells of ``--cell-side`` are laid over it
(fleet.world_instance, 20 jobs) and the first ``--legs`` legs of its matrix (fleet.needed_legs: station
pairs first) are planned with ``planner.plan`` (through fleet.PathLegs, altitude 30 m) four times,
each into a fresh cache: serially in this process, on a local Ray with 1 CPU and with 2 CPUs, and on a
local cluster of two 1-CPU nodes.

The world's planning context (collision checker and the roadmap of the whole world, with the 30 m
plane the legs fly on) is built once before the runs and timed on its own (``roadmap_build_s``, and
the process's peak memory ``peak_rss_mb``). A run's time is the planning only: Ray's start-up and
warm-up tasks (which plan a few legs of a small city, compiling the planner's kernels) are excluded;
sharing the context (pickling it into the object store, each worker deserialising it once) is
included and also given on its own (``*_share_s``). Every run must give the same matrix
(``identical``; exit 1 otherwise). Each run sums the CPU seconds its tasks used: CPU over wall time
("cores busy") says how much of the machine the workers really got, which on a shared machine is
what bounds the speed-up. After the runs, the dispatcher's re-plan on the city (``replan_s``: the
longest leg again in the world plus a new no-fly zone across its path, its roadmap derived from the
city's; ``replan_again_s`` the same query once derived; issue 25's target is 100 ms). The last line is
one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import time
import warnings
from concurrent.futures import Future
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("PYTHONPATH", str(Path(__file__).resolve().parents[1]))  # for the Ray workers
# Ray starts its workers at niceness 15; on a shared machine they would then lose the CPU to everything
# else while the serial run (in this process) does not: run them at this process's priority
os.environ.setdefault("RAY_worker_niceness", "0")

from fleet import PathLegs, needed_legs, plan_legs, world_instance  # noqa: E402
from fleet.leg_matrix_context import prepare  # noqa: E402
from planner import World  # noqa: E402
from planner.citygen import generate_city  # noqa: E402
from planner.citygen_files import city_world_dict  # noqa: E402
from skyrelay.study import crop  # noqa: E402

SPEED_MPS, ALTITUDE_M = 10.0, 30.0


def _warm(x: int) -> int:
    """Start a worker, import what a leg needs and plan a few legs of a small city, so that the
    planner's numba kernels are compiled (or loaded from their cache) before the clock starts."""
    from fleet import PathLegs as Legs

    w = crop(World.from_dict(city_world_dict(generate_city(60, x))), [-300, -300, 300, 300])
    src = Legs(w, SPEED_MPS, ALTITUDE_M)
    for a, b in (((-250.0, -250.0, 0.0), (250.0, 250.0, 0.0)), ((250.0, -250.0, 0.0), (-250.0, 250.0, 0.0))):
        try:
            src.compute(a, b)
        except Exception:  # noqa: BLE001 - a point in a building: the kernels ran all the same
            pass
    return x


def _timed(fn, *args):
    """A task body that also returns the CPU seconds it used (in whichever process ran it)."""
    c0 = time.process_time()
    out = fn(*args)
    return out, time.process_time() - c0


class CpuCounting:
    """Wraps an executor: the same tasks, plus the sum of their CPU seconds in :attr:`cpu_s`. Wall time
    over CPU time says how many cores the tasks really got on a shared machine."""

    def __init__(self, ex) -> None:
        self.ex, self.cpu_s = ex, 0.0
        self.share = ex.share

    def submit(self, fn, *args) -> Future:
        outer: Future = Future()

        def done(f: Future) -> None:
            try:
                result, cpu = f.result()
            except Exception as exc:  # noqa: BLE001 - handed to the caller through the future
                outer.set_exception(exc)
                return
            self.cpu_s += cpu
            outer.set_result(result)

        self.ex.submit(_timed, fn, *args).add_done_callback(done)
        return outer


def run(pairs, world, executor=None) -> tuple[float, float, float, dict]:
    """(wall s, CPU s of the tasks, s spent sharing the context, every leg's answer) of planning
    ``pairs`` into a fresh cache."""
    source = PathLegs(world, SPEED_MPS, ALTITUDE_M)
    counting = CpuCounting(executor) if executor is not None else None
    t0, c0 = time.perf_counter(), time.process_time()
    report = plan_legs(source, pairs, counting)
    dt = time.perf_counter() - t0
    cpu = counting.cpu_s if counting is not None else time.process_time() - c0
    answers = {}
    for a, b in pairs:
        try:
            answers[(a, b)] = source.leg(a, b)
        except ValueError as exc:
            answers[(a, b)] = str(exc)
    print(f"  {report.summary()}; {cpu:.1f} CPU-s in the tasks, {cpu / dt:.2f} cores busy", flush=True)
    return dt, cpu, report.share_s, answers


def replan_under_new_zone(pairs, world) -> dict:
    """The dispatcher's re-plan on the city (issue 25 item 4: under 100 ms): the longest of ``pairs``
    planned at the legs' altitude on the prepared context, then again in the world plus one 160 m
    square no-fly zone centred half-way along that path (the dispatcher's ``replace(world,
    no_fly=...)``, whose roadmap is derived from the city's, :mod:`planner.roadmap.derivation`), twice:
    the first re-plan derives the roadmap, the second finds it. Seconds of each and of the derivation."""
    from dataclasses import replace

    from planner import plan
    from planner.prism import Prism

    source = PathLegs(world, SPEED_MPS, ALTITUDE_M)
    a, b = max(pairs, key=lambda ab: (ab[0][0] - ab[1][0]) ** 2 + (ab[0][1] - ab[1][1]) ** 2)
    a, b = (a[0], a[1], ALTITUDE_M), (b[0], b[1], ALTITUDE_M)
    first = plan(world, a, b, cost=source.cost, **source.plan_options)
    x, y = _halfway(first.path)
    zone = Prism.polygon([(x - 80, y - 80), (x + 80, y - 80), (x + 80, y + 80), (x - 80, y + 80)], 0, 1000,
                         id="new-nfz")
    zoned = replace(world, no_fly=world.no_fly + (zone,))
    times, results = [], []
    for _ in range(2):
        t0 = time.perf_counter()
        results.append(plan(zoned, a, b, cost=source.cost, **source.plan_options))
        times.append(time.perf_counter() - t0)
    rm = results[0].stats.get("roadmap", {})
    d = {"replan_s": times[0], "replan_again_s": times[1], "replan_derive_s": rm.get("build_s"),
         "replan_roadmap": rm.get("loaded_from"), "replan_leg_m": math.hypot(b[0] - a[0], b[1] - a[1])}
    print(f"re-plan under a new no-fly zone ({d['replan_leg_m']:.0f} m leg): {times[0]:.3f} s (roadmap "
          f"{d['replan_roadmap']} in {d['replan_derive_s'] or 0:.3f} s), again {times[1]:.3f} s", flush=True)
    return d


def _halfway(path) -> tuple[float, float]:
    """x, y (metres) of the point half-way along ``path`` (n, 3)."""
    seg = [math.dist(p, q) for p, q in zip(path[:-1], path[1:], strict=True)]
    left = sum(seg) / 2
    for (p, q), d in zip(zip(path[:-1], path[1:], strict=True), seg, strict=True):
        if d >= left and d > 0:
            t = left / d
            return float(p[0] + t * (q[0] - p[0])), float(p[1] + t * (q[1] - p[1]))
        left -= d
    return float(path[-1][0]), float(path[-1][1])


def on_ray(pairs, world, cpus: int | None = None, cluster_nodes: int = 0, store_mb: int = 1024):
    import ray

    from skyrelay.study.ray_executor import RayExecutor

    cluster = None
    if cluster_nodes:
        from ray.cluster_utils import Cluster

        store = store_mb * 1024 * 1024
        cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False,
                                                                "object_store_memory": store})
        for _ in range(cluster_nodes - 1):
            cluster.add_node(num_cpus=1, object_store_memory=store)
        ray.init(address=cluster.address, logging_level="ERROR", log_to_driver=False)
    try:
        with RayExecutor(num_cpus=cpus) as ex:
            ex.map(_warm, range(ex.workers * 4))  # start the workers and their imports before the clock
            print(f"  ray: {ex.workers} CPUs on {len([n for n in ray.nodes() if n['Alive']])} node(s)", flush=True)
            return run(pairs, world, ex)
    finally:
        if cluster is not None:
            ray.shutdown()
            cluster.shutdown()


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--buildings", type=int, default=50000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--world", metavar="FILE", help="a world file instead of generating the city")
    ap.add_argument("--region", type=float, default=0.0, metavar="M",
                    help="crop to the central M x M metres (default 0: the whole city)")
    ap.add_argument("--cell-side", type=float, default=400.0, metavar="M")
    ap.add_argument("--legs", type=int, default=5000, help="legs to plan (the first of the matrix)")
    ap.add_argument("--no-cluster", action="store_true", help="skip the two-node cluster run")
    ap.add_argument("--runs", default="ray_1,ray_2,cluster_2_nodes",
                    help="Ray runs after the serial one (comma-separated; default all three)")
    ap.add_argument("--store-mb", type=int, default=1024, help="object store per cluster node, MB")
    args = ap.parse_args()

    t0 = time.perf_counter()
    if args.world:
        world = World.load(args.world)
    else:
        world = World.from_dict(city_world_dict(generate_city(args.buildings, args.seed)))
    if args.region > 0:
        h = args.region / 2
        world = crop(world, [-h, -h, h, h])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        inst = world_instance(world, None, args.cell_side, 20, 1, args.seed, SPEED_MPS, altitude_m=ALTITUDE_M)
    matrix = needed_legs(inst)
    pairs = matrix[:args.legs]
    print(f"world {len(world.obstacles)} buildings / {len(world.no_fly)} zones, {len(inst.model.stations)} "
          f"stations, matrix {len(matrix)} legs, planning {len(pairs)} ({time.perf_counter() - t0:.1f} s to "
          f"set up)", flush=True)
    t1, c1 = time.perf_counter(), time.process_time()
    ctx = prepare(PathLegs(world, SPEED_MPS, ALTITUDE_M), pairs)
    build_s, build_cpu = time.perf_counter() - t1, time.process_time() - c1
    rm = ctx.roadmap.summary()
    print(f"planning context: {build_s:.1f} s ({build_cpu:.1f} CPU-s, {ctx.loaded_from or 'built'}), roadmap "
          f"{rm['vertices']} vertices, {rm['edges']} edges, {rm['megabytes']:.0f} MB; peak RSS {_rss_mb():.0f} MB",
          flush=True)
    figures: dict = {"buildings": len(world.obstacles), "region_m": args.region, "cell_side_m": args.cell_side,
                     "stations": len(inst.model.stations), "matrix_legs": len(matrix), "legs": len(pairs),
                     "cpus": os.cpu_count(), "roadmap_build_s": build_s, "roadmap_build_cpu_s": build_cpu,
                     "roadmap_loaded": ctx.loaded_from is not None, "roadmap_vertices": rm["vertices"],
                     "roadmap_edges": rm["edges"], "roadmap_mb": rm["megabytes"]}
    print("serial", flush=True)
    figures["serial_s"], cpu, _, ref = run(pairs, world)
    figures["serial_cores_busy"] = cpu / figures["serial_s"]
    figures["peak_rss_mb"] = _rss_mb()
    figures.update(replan_under_new_zone(pairs, world))
    same = True
    for name, kw in (("ray_1_s", {"cpus": 1}), ("ray_2_s", {"cpus": 2}),
                     ("cluster_2_nodes_s", {"cluster_nodes": 2, "store_mb": args.store_mb})):
        if (name.startswith("cluster") and args.no_cluster) or name[:-2] not in args.runs.split(","):
            continue
        print(name[:-2], flush=True)
        figures[name], cpu, share_s, got = on_ray(pairs, world, **kw)
        figures[name[:-2] + "_cores_busy"] = cpu / figures[name]
        figures[name[:-2] + "_share_s"] = share_s
        same &= got == ref
    if "ray_1_s" in figures and "ray_2_s" in figures:
        figures["ray_speedup_2_workers"] = figures["ray_1_s"] / figures["ray_2_s"]
    figures["serial_legs_per_s"] = len(pairs) / figures["serial_s"]
    figures["identical"] = bool(same)
    figures["total_s"] = time.perf_counter() - t0
    for k in ("serial_s", "ray_1_s", "ray_2_s", "cluster_2_nodes_s"):
        if k in figures:
            print(f"{k:18s} {figures[k]:8.1f} s   ({len(pairs) / figures[k]:.2f} legs/s)")
    print(f"ray speed-up, 2 workers over 1: {figures.get('ray_speedup_2_workers', float('nan')):.2f}x; "
          f"identical matrices: {same}; load average {os.getloadavg()[0]:.2f}")
    figures["load_average_1min"] = os.getloadavg()[0]
    print(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in figures.items()}))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
