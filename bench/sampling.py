"""Benchmark of the sampling planners against thesis chapter 5 (Table 2, 5.4.2) and Table 7.

    .venv/bin/python bench/sampling.py            # --quick (the default): about two minutes
    .venv/bin/python bench/sampling.py --full     # 20 repetitions in 2D, every 3D family and Table 7 size

2D (5.4.1): E1 simple (40 rectangles), E2 cluttered (250), E3 complex (long walls) in 500 x 500, every
obstacle from floor to ceiling and the planners sampling at the start's altitude (``dims=2``). As in
the thesis: gamma = 200, termination 15,000 nodes after the first path for RRT* and IB-RRT*, 1,500 for
RRT*-AB (m = 8, the best of Figure 16), RRT stops at its first path; all pruned. eta is not given for
the 2D runs; we use 25 m. The optimum is the visibility-graph path of :mod:`planner.reference`.

3D (5.4.2, Table 7): :func:`planner.environments.thesis_boxes` (1500 x 1500 x 100, boxes 5-20 m wide,
1-80 m tall; Table 7 sizes up to 10,000 boxes in 5500 x 5500), start and goal at opposite corners at
10 m, Table 6 termination (x + 50,000 / 15,000 / 2,000 / 2,000 samples), eta = l(p_init, p_dest), and
the layered graph on the same problems. ``--quick`` divides the RRT* and IB-RRT* extra samples (and
the 2D node counts) by 33 and runs them once per world, 3 repetitions otherwise, 100, 550 and 1000
boxes and Table 7's 2000 and 4000; the tables say so. Times depend on the machine's load: compare
ratios within one run. The layered planner is anytime (it may spend up to half its budget improving a
found path), so its time grows with the budget given (30 s here, 300 s with ``--full``).
``--full``: 20 repetitions in 2D; 2 worlds per family x 5 repetitions; every Table 7 size once x 3.

Cost: path length (``LENGTH_ONLY``, the thesis' metric). Margin: 0.5 m (drone radius), no clearance.
Time: wall clock of ``solve``. Memory: every planner reports the same measure, peak resident memory above
the level at entry (:class:`planner.problem.PeakMemory`, Linux VmHWM); before each run the bench
collects garbage and calls glibc ``malloc_trim(0)`` so memory freed by earlier runs is returned to the
system and not silently reused. Nodes: tree vertices (sampling) or A* expansions (layered). Every path
is verified with the exact collision checker; an invalid one counts as a failure.

The run ends with one JSON line holding every figure.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from planner.cost import LENGTH_ONLY  # noqa: E402
from planner.environments import TABLE7, thesis_boxes  # noqa: E402
from planner.errors import NoPathError  # noqa: E402
from planner.geo import Origin  # noqa: E402
from planner.plan import resolve  # noqa: E402
from planner.problem import Budget, PlanningProblem  # noqa: E402
from planner.world import Bounds, Prism, World  # noqa: E402

ORIGIN = Origin(47.397742, 8.545594, 488.0)
MARGIN = dict(clearance_m=0.0, drone_radius_m=0.5)

#: thesis Table 2: (sigma min, max, avg, t min, max, avg, |V| min, max, avg)
TABLE2 = {
    ("E1", "rrt"): (836.7, 1128.7, 969.6, 0.1, 1.0, 0.3, 699, 11439, 4915.1),
    ("E1", "rrt-star"): (821.3, 959.8, 835.8, 2.9, 3.2, 3.0, 15141, 16096, 15432.3),
    ("E1", "ib-rrt-star"): (819.1, 835.9, 827.6, 2.0, 2.2, 2.1, 15006, 15226, 15060.2),
    ("E1", "rrt-star-ab"): (826.4, 1061.7, 865.0, 3.2, 5.0, 4.2, 3851, 9826, 6690.0),
    ("E2", "rrt"): (1111.4, 1417.0, 1243.3, 0.4, 4.0, 1.6, 1975, 17767, 9136.6),
    ("E2", "rrt-star"): (1028.5, 1073.8, 1047.1, 17.5, 33.9, 23.4, 6017, 10372, 8175.0),
    ("E2", "ib-rrt-star"): (1038.5, 1077.1, 1053.2, 8.2, 9.2, 8.7, 5063, 5582, 5232.3),
    ("E2", "rrt-star-ab"): (1010.1, 1059.3, 1034.7, 6.2, 13.1, 10.1, 1116, 2428, 1670.1),
    ("E3", "rrt"): (1622.1, 2170.7, 1738.6, 11.9, 68.3, 35.8, 28780, 57377, 42566.2),
    ("E3", "rrt-star"): (1552.8, 1654.7, 1583.8, 17.5, 36.0, 27.1, 38651, 69213, 54794.0),
    ("E3", "ib-rrt-star"): (1558.8, 1596.9, 1574.6, 4.2, 7.3, 5.2, 17277, 27672, 20613.9),
    ("E3", "rrt-star-ab"): (1550.5, 1650.0, 1588.2, 27.0, 45.8, 36.0, 44355, 74453, 57643.5),
}
#: thesis Table 7: obstacles -> (time BiRRT*-AB, time layered, length Bi, length layered, MB Bi, MB layered)
TABLE7_THESIS = {
    2000: (5.08, 0.77, 2209.58, 2180.78, 1505.02, 359.24),
    4000: (9.94, 1.90, 4308.97, 4279.63, 2684.69, 140.67),
    6000: (18.31, 2.96, 5717.38, 5699.14, 4165.79, 258.28),
    8000: (36.42, 3.60, 5750.33, 5711.53, 6012.87, 276.04),
    10000: (40.84, 5.54, 7847.80, 7813.73, 7678.98, 512.16),
}
ALGS_2D = ("rrt", "rrt-star", "ib-rrt-star", "rrt-star-ab")
ALGS_3D = ("rrt", "rrt-star", "ib-rrt-star", "rrt-star-ab", "birrt-star-ab", "layered")
SLOW = ("rrt-star", "ib-rrt-star")

try:
    _LIBC = ctypes.CDLL("libc.so.6")
except OSError:  # not glibc: memory figures are then upper-bounded by reuse, say so in the output
    _LIBC = None


def release_memory() -> None:
    gc.collect()
    if _LIBC is not None:
        _LIBC.malloc_trim(0)


# ---- 2D environments of 5.4.1 -------------------------------------------------------------------
def env_2d(kind: str, seed: int) -> tuple[World, tuple, tuple]:
    """E1 / E2 / E3 in 500 x 500 (obstacles floor to ceiling, 10 m), start and goal at z = 5."""
    rng = np.random.default_rng(seed)
    start, goal = (10.0, 10.0, 5.0), (490.0, 490.0, 5.0)
    boxes: list[Prism] = []

    def random_rects(n: int, lo: int, hi: int) -> None:
        while len(boxes) < n:
            x, y = rng.uniform(0, 500 - hi, 2)
            w, d = rng.integers(lo, hi + 1, 2)
            r = (x, y, x + w, y + d)
            if any(np.hypot(px - np.clip(px, r[0], r[2]), py - np.clip(py, r[1], r[3])) < 8
                   for px, py, _ in (start, goal)):
                continue
            boxes.append(Prism.box(r[0], r[1], 0.0, r[2], r[3], 10.0))

    if kind == "E1":
        random_rects(40, 15, 45)
    elif kind == "E2":
        random_rects(250, 5, 25)
    else:  # E3: long walls with gaps at alternating ends, a few blocks between
        for k, y in enumerate((100.0, 200.0, 300.0, 400.0)):
            x0, x1 = (0.0, 430.0) if k % 2 == 0 else (70.0, 500.0)
            boxes.append(Prism.box(x0, y, 0.0, x1, y + 6.0, 10.0))
        boxes.append(Prism.box(250.0, 0.0, 0.0, 256.0, 60.0, 10.0))
        boxes.append(Prism.box(200.0, 440.0, 0.0, 206.0, 500.0, 10.0))
        random_rects(len(boxes) + 12, 10, 30)
    return World(ORIGIN, Bounds(0.0, 0.0, 0.0, 500.0, 500.0, 10.0), tuple(boxes)), start, goal


# ---- one run ----------------------------------------------------------------------------------
def run(algorithm: str, world: World, start, goal, seed: int, time_s: float, **options) -> dict:
    """Solve once; figures of the run (ok False with the reason on failure or an invalid path)."""
    problem = PlanningProblem.create(world, start, goal, LENGTH_ONLY, seed=seed, **MARGIN, **options)
    _ = problem.checker  # built before timing: the same shared cost for every algorithm
    _, solve = resolve(algorithm)
    release_memory()
    t0 = time.perf_counter()
    try:
        r = solve(problem, Budget(time_s=time_s))
    except NoPathError as e:
        return {"ok": False, "why": str(e), "t": time.perf_counter() - t0}
    t = time.perf_counter() - t0
    valid = problem.checker.path_free(r.path)
    nodes = r.stats.get("tree_nodes", r.stats.get("expanded"))
    return {"ok": bool(valid), "why": None if valid else "invalid path (collides)", "t": t, "cost": r.length,
            "nodes": nodes, "mem": r.stats.get("peak_mem_mb"), "first": r.stats.get("first_path_sample")}


def summary(rows: list[dict]) -> dict:
    ok = [r for r in rows if r["ok"]]
    out = {"runs": len(rows), "ok": len(ok), "fail": [r["why"] for r in rows if not r["ok"]][:1]}
    for k in ("cost", "t", "nodes", "mem"):
        v = np.array([r[k] for r in ok if r.get(k) is not None], dtype=float)
        out[k] = (float(v.min()), float(v.max()), float(v.mean()), float(v.std())) if len(v) else None
    return out


def fmt(v, nd=1) -> str:
    return "-" if v is None else f"{v:.{nd}f}"


# ---- 2D ---------------------------------------------------------------------------------------
def bench_2d(reps: int, scale: float, time_s: float) -> dict:
    extra = {"rrt": None, "rrt-star": 15_000, "ib-rrt-star": 15_000, "rrt-star-ab": 1_500}
    print(f"\n== 2D, 500 x 500, thesis 5.4.1 / Table 2 ({reps} repetitions, node counts x {scale:g}) ==")
    head = (f"{'env':3} {'algorithm':12} {'ok':>5} | {'s_min':>7} {'s_max':>7} {'s_avg':>7} | {'t_min':>6} "
            f"{'t_max':>6} {'t_avg':>6} | {'V_min':>6} {'V_max':>6} {'V_avg':>7} | optimum | thesis s_avg t_avg V_avg")
    print(head)
    results = {}
    for kind in ("E1", "E2", "E3"):
        world, start, goal = env_2d(kind, seed=1)
        opt = reference_length(world, start, goal)
        for alg in ALGS_2D:
            opts = dict(dims=2, gamma=200.0, eta_m=25.0, extra_counts="nodes", max_samples=400_000)
            if extra[alg] is not None:
                opts["extra_after_first"] = max(1, int(extra[alg] * scale))
            if alg == "rrt-star-ab":
                opts["region_m"] = 8.0
            rows = [run(alg, world, start, goal, seed, time_s, **opts) for seed in range(reps)]
            s = summary(rows)
            results[f"{kind}/{alg}"] = {**s, "optimum": opt}
            th = TABLE2[(kind, alg)]
            c, t, n = s["cost"] or (None,) * 4, s["t"] or (None,) * 4, s["nodes"] or (None,) * 4
            print(f"{kind:3} {alg:12} {s['ok']:>2}/{s['runs']:<2} | {fmt(c[0]):>7} {fmt(c[1]):>7} {fmt(c[2]):>7} | "
                  f"{fmt(t[0], 2):>6} {fmt(t[1], 2):>6} {fmt(t[2], 2):>6} | {fmt(n[0], 0):>6} {fmt(n[1], 0):>6} "
                  f"{fmt(n[2], 0):>7} | {fmt(opt):>7} | {th[2]:>7.1f} {th[5]:>5.1f} {th[8]:>7.0f}")
    return results


def reference_length(world: World, start, goal) -> float | None:
    try:
        from planner.reference import reference_path
    except ImportError:
        return None
    problem = PlanningProblem.create(world, start, goal, LENGTH_ONLY, **MARGIN)
    try:
        return float(reference_path(problem).length)
    except Exception:  # the judge is optional; a failure leaves the column empty
        return None


# ---- 3D ---------------------------------------------------------------------------------------
def bench_3d(cases: list[tuple[int, float, int]], reps: int, scale: float, time_s: float, title: str,
             algorithms=ALGS_3D, slow_reps: int | None = None) -> dict:
    extra = {"rrt-star": 50_000, "ib-rrt-star": 15_000, "rrt-star-ab": 2_000, "birrt-star-ab": 2_000}
    slow = f", RRT*/IB-RRT* {slow_reps}" if slow_reps else ""
    print(f"\n== 3D {title} ({reps} repetitions per world{slow}, layered 1 (deterministic); "
          f"RRT*/IB-RRT* extra samples x {scale:g}) ==")
    print(f"{'boxes':>6} {'size':>5} {'algorithm':14} {'ok':>5} | {'len_avg':>8} {'len_std':>7} | {'t_avg':>7} "
          f"{'t_std':>6} | {'mem_avg':>7} | {'nodes_avg':>9}")
    results = {}
    for n, size, n_worlds in cases:
        envs = [thesis_boxes(n, size, seed=w) for w in range(n_worlds)]
        for alg in algorithms:
            rows = []
            for env in envs:
                n_reps = 1 if alg == "layered" else (slow_reps or reps) if alg in SLOW else reps
                for seed in range(n_reps):
                    opts = {}
                    if alg in extra:
                        k = extra[alg] * (scale if alg in ("rrt-star", "ib-rrt-star") else 1.0)
                        opts["extra_after_first"] = max(1, int(k))
                    rows.append(run(alg, env.world, env.start, env.goal, seed, time_s, **opts))
            s = summary(rows)
            results[f"{n}@{int(size)}/{alg}"] = s
            c, t, m, v = (s[k] or (None,) * 4 for k in ("cost", "t", "mem", "nodes"))
            print(f"{n:>6} {int(size):>5} {alg:14} {s['ok']:>2}/{s['runs']:<2} | {fmt(c[2]):>8} {fmt(c[3], 2):>7} | "
                  f"{fmt(t[2], 2):>7} {fmt(t[3], 2):>6} | {fmt(m[2]):>7} | {fmt(v[2], 0):>9}"
                  + (f"   ({s['fail'][0][:70]})" if s["fail"] else ""))
    return results


def check_claims(fam: dict, t7: dict) -> list[dict]:
    """The thesis' claims, evaluated on our figures."""
    claims = []

    def get(res, key, field, i):
        s = res.get(key)
        return None if not s or not s[field] else s[field][i]

    for key in sorted({k.split("/")[0] for k in fam}, key=lambda k: int(k.split("@")[0])):
        n = int(key.split("@")[0])
        bi_std, ab_std = get(fam, f"{key}/birrt-star-ab", "cost", 3), get(fam, f"{key}/rrt-star-ab", "cost", 3)
        if bi_std is not None and ab_std is not None:
            claims.append({"claim": "BiRRT*-AB path length varies less than RRT*-AB's", "case": key,
                           "ours": f"std {bi_std:.2f} vs {ab_std:.2f}", "holds": bi_std < ab_std})
        bi_t, ab_t = get(fam, f"{key}/birrt-star-ab", "t", 2), get(fam, f"{key}/rrt-star-ab", "t", 2)
        if n > 400 and bi_t is not None and ab_t is not None:
            claims.append({"claim": "BiRRT*-AB faster than RRT*-AB above 400 obstacles (thesis: ~30 %)",
                           "case": key, "ours": f"{bi_t:.2f} s vs {ab_t:.2f} s ({100 * (1 - bi_t / ab_t):+.0f} %)",
                           "holds": bi_t < ab_t})
    for res in (fam, t7):
        for key in sorted({k.split("/")[0] for k in res}, key=lambda k: int(k.split("@")[0])):
            lt, bt = get(res, f"{key}/layered", "t", 2), get(res, f"{key}/birrt-star-ab", "t", 2)
            lm, bm = get(res, f"{key}/layered", "mem", 2), get(res, f"{key}/birrt-star-ab", "mem", 2)
            lc, bc = get(res, f"{key}/layered", "cost", 2), get(res, f"{key}/birrt-star-ab", "cost", 2)
            if None in (lt, bt, lc, bc):
                if res.get(f"{key}/layered"):
                    claims.append({"claim": "layered graph vs BiRRT*-AB", "case": key,
                                   "ours": "layered failed: " + str(res[f"{key}/layered"]["fail"][:1]), "holds": False})
                continue
            claims.append({"claim": "layered graph at least 2x faster than BiRRT*-AB", "case": key,
                           "ours": f"{bt / lt:.2f}x", "holds": bt >= 2 * lt})
            if lm is not None and bm:
                claims.append({"claim": "layered graph under 1/3 of BiRRT*-AB's memory", "case": key,
                               "ours": f"{lm:.1f} MB vs {bm:.1f} MB", "holds": lm < bm / 3})
            claims.append({"claim": "layered path no more than 1 % longer than BiRRT*-AB's", "case": key,
                           "ours": f"{100 * (lc / bc - 1):+.2f} %", "holds": lc <= 1.01 * bc})
    return claims


def check_claims_2d(res: dict) -> list[dict]:
    """The 2D claims of 5.4.1 (read off Table 2 and its discussion), on our figures."""
    def g(env, alg, field, i):
        s = res.get(f"{env}/{alg}")
        return None if not s or not s[field] else s[field][i]

    stars = ("rrt-star", "ib-rrt-star", "rrt-star-ab")
    claims = []

    def add(claim, case, values, holds):
        if None not in values:
            claims.append({"claim": claim, "case": case, "ours": ", ".join(f"{a}={v:.2f}" for a, v in
                                                                          zip(stars, values, strict=False)),
                           "holds": holds(values)})

    add("IB-RRT* beats RRT*-AB on time and cost in the simple environment", "E1/t_avg",
        [g("E1", a, "t", 2) for a in stars], lambda v: v[1] < v[2])
    add("IB-RRT* beats RRT*-AB on time and cost in the simple environment", "E1/cost_avg",
        [g("E1", a, "cost", 2) for a in stars], lambda v: v[1] < v[2])
    add("RRT*-AB best path in the cluttered environment", "E2/cost_avg",
        [g("E2", a, "cost", 2) for a in stars], lambda v: v[2] <= min(v))
    add("RRT*-AB fewest nodes in the cluttered environment", "E2/nodes_avg",
        [g("E2", a, "nodes", 2) for a in stars], lambda v: v[2] <= min(v))
    add("IB-RRT* smallest cost variance in the complex environment", "E3/cost_std",
        [g("E3", a, "cost", 3) for a in stars], lambda v: v[1] <= min(v))
    add("IB-RRT* fastest in the complex environment", "E3/t_avg",
        [g("E3", a, "t", 2) for a in stars], lambda v: v[1] <= min(v))
    return claims


def print_claims(claims: list[dict]) -> None:
    for c in claims:
        print(f"[{'agrees' if c['holds'] else 'DISAGREES'}] {c['claim']} ({c['case']}): {c['ours']}")


def print_table7(t7: dict) -> None:
    print("\n== Table 7 next to the thesis (ours | thesis) ==")
    print(f"{'boxes':>6} | {'t Bi':>6} {'t lay':>6} | {'len Bi':>8} {'len lay':>8} | {'MB Bi':>7} {'MB lay':>7} || "
          f"{'t Bi':>6} {'t lay':>6} | {'len Bi':>8} {'len lay':>8} | {'MB Bi':>8} {'MB lay':>7}")
    for n, size in TABLE7:
        key = f"{n}@{int(size)}"
        b, lay = t7.get(f"{key}/birrt-star-ab"), t7.get(f"{key}/layered")
        if b is None:
            continue
        th = TABLE7_THESIS[n]

        def g(s, f):
            return None if not s or not s[f] else s[f][2]

        print(f"{n:>6} | {fmt(g(b, 't'), 2):>6} {fmt(g(lay, 't'), 2):>6} | {fmt(g(b, 'cost')):>8} "
              f"{fmt(g(lay, 'cost')):>8} | {fmt(g(b, 'mem')):>7} {fmt(g(lay, 'mem')):>7} || "
              f"{th[0]:>6.2f} {th[1]:>6.2f} | {th[2]:>8.1f} {th[3]:>8.1f} | {th[4]:>8.1f} {th[5]:>7.1f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="the default: about two minutes")
    mode.add_argument("--full", action="store_true", help="20 repetitions in 2D, every family and Table 7 size")
    ap.add_argument("--only", choices=("2d", "3d"), help="run one part only")
    ap.add_argument("--reps", type=int, metavar="N", help="override the repetitions (2D and 3D)")
    ap.add_argument("--scale", type=float, metavar="F", help="override the RRT*/IB-RRT* termination factor")
    ap.add_argument("--counts", metavar="N,N", help="3D family counts (one world each; '' none)")
    ap.add_argument("--table7", metavar="N,N", help="override the Table 7 obstacle counts ('' for none)")
    ap.add_argument("--table7-algorithms", metavar="A,B", help="override the algorithms of the Table 7 part")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    out: dict = {"mode": "full" if args.full else "quick"}
    if args.full:
        reps2, scale2, reps3, scale3, t_lim = 20, 1.0, 5, 1.0, 300.0
        fam_cases = [(n, 1500.0, 2) for n in (100, 250, 400, 550, 700, 850, 1000)]
        t7_cases = [(n, s, 1) for n, s in TABLE7]
        t7_reps = 3
    else:
        reps2, scale2, reps3, scale3, t_lim = 3, 0.03, 3, 0.03, 30.0
        fam_cases = [(100, 1500.0, 1), (550, 1500.0, 1), (1000, 1500.0, 1)]
        t7_cases = [(2000, 1500.0, 1), (4000, 3000.0, 1)]
        t7_reps = 3
    if args.reps:
        reps2 = reps3 = t7_reps = args.reps
    if args.scale:
        scale2 = scale3 = args.scale
    if args.counts is not None:
        fam_cases = [(int(n), 1500.0, 1) for n in args.counts.split(",") if n]
    if args.table7 is not None:
        sizes = dict(TABLE7)
        t7_cases = [(int(n), sizes[int(n)], 1) for n in args.table7.split(",") if n]
    if args.only != "3d":
        out["2d"] = bench_2d(reps2, scale2, t_lim)
        out["claims_2d"] = check_claims_2d(out["2d"])
        print("\n== The thesis' 2D claims (5.4.1) on our figures ==")
        print_claims(out["claims_2d"])
    fam, t7 = {}, {}
    if args.only != "2d":
        fam = bench_3d(fam_cases, reps3, scale3, t_lim, "thesis families, 1500 x 1500 x 100 (5.4.2)",
                       slow_reps=None if args.full else 1)
        t7_algs = ALGS_3D if args.full else ("birrt-star-ab", "layered")
        if args.table7_algorithms:
            t7_algs = tuple(args.table7_algorithms.split(","))
        t7 = bench_3d(t7_cases, t7_reps, scale3, t_lim, "Table 7 sizes", t7_algs)
        print_table7(t7)
        out["3d"], out["table7"] = fam, t7
        claims = check_claims(fam, t7)
        out["claims"] = claims
        print("\n== The thesis' 3D claims (5.4.2, 6.2) on our figures ==")
        print_claims(claims)
    out["wall_s"] = time.perf_counter() - t_start
    print(f"\nwall time {out['wall_s']:.0f} s")
    print(json.dumps(out, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
