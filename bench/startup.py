"""Benchmark of start-up: how long ``skyrelay`` takes before and while it answers (issue 25 item 3).

Each figure is the median of ``--runs`` (default 3) fresh interpreters, after one warm-up run that is
not counted (it writes the bytecode and, for ``plan``, checks the compiled kernels' cache and the
roadmap cache beside the world are there):

* wall time of ``skyrelay --version``, ``skyrelay --help``, ``skyrelay plan`` on Helsinki with its
  roadmap cached (``data/helsinki.json.roadmap-*.npz``, the diagonal of ``bench/planner.py``), and
  ``skyrelay plan`` to a walled goal (a generated world: 1,000 boxes and a goal enclosed by four walls
  from the floor to the ceiling; exit 3 from the enclosure proof, no search);
* the CPU time (user + system) of the same runs, which moves less than the wall time with the load of
  a shared machine;
* for the same commands, from one more run, the imports ``python -X importtime`` reports (the sum of
  the top-level imports' cumulative times, so an import nested in another is counted once) and whether
  numpy, numba, scipy or our packages were imported at all;
* the import time of each top-level package (``import planner``, ...), from ``-X importtime``, and the
  CPU time of the interpreter that imported it.

The children run the console script's two lines (``from skyrelay.cli import main; sys.exit(main())``)
with ``PYTHONPATH`` set to the tree timed, and with bytecode written (``PYTHONDONTWRITEBYTECODE`` is
dropped from their environment: a user's interpreter caches the bytecode, and compiling our 200
modules on every start would be timed otherwise). ``--baseline DIR`` times a second tree (e.g. an
export of an older commit with the roadmap cache copied into its ``data/``) in the same run, the two
trees taking turns run by run, so both columns see the same load of a shared machine.

Targets (issue 25): ``--version`` and ``--help`` under 0.2 s, ``plan`` on a cached roadmap and the
walled goal's exit 3 under 0.5 s. Prints a table and ends with one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAIN = "import sys; from skyrelay.cli import main; sys.exit(main())"
PACKAGES = ("skyrelay.cli", "planner", "missions", "fleet", "sim")
HEAVY = ("numpy", "scipy", "numba", "shapely", "pymavlink", "matplotlib", "planner", "missions", "fleet", "sim")
HELSINKI_DIAGONAL = ("--start=-500,-800,10", "--goal=500,800,10")
TIMEOUT_S = 300.0
TARGETS_S = {"version": 0.2, "help": 0.2, "plan-helsinki": 0.5, "plan-walled": 0.5}
_IMPORT_LINE = re.compile(r"import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)")


def walled_world(path: Path, boxes: int = 1000, seed: int = 3) -> Path:
    """A 1 km square world, 100 m high: ``boxes`` random boxes in its south-west and a goal at (800, 800)
    inside four walls (10 m thick, up to 120 m: above the ceiling) from the floor; written to ``path``."""
    rng = random.Random(seed)
    walls = [[700, 700, 0, 900, 710, 120], [700, 890, 0, 900, 900, 120],
             [700, 700, 0, 710, 900, 120], [890, 700, 0, 900, 900, 120]]
    obstacles = [{"box": box, "id": f"wall{i}"} for i, box in enumerate(walls)]
    for i in range(boxes):
        x, y = rng.uniform(0, 650), rng.uniform(0, 650)
        w, d, h = rng.uniform(5, 20), rng.uniform(5, 20), rng.uniform(10, 90)
        obstacles.append({"box": [x, y, 0, x + w, y + d, h], "id": f"b{i}"})
    world = {"version": 1, "origin": {"lat": 60.17, "lon": 24.94, "alt": 0.0}, "bounds": [0, 0, 0, 1000, 1000, 100],
             "obstacles": obstacles}
    path.write_text(json.dumps(world), encoding="utf-8")
    return path


def commands(walled: Path) -> dict[str, tuple[list[str], int]]:
    """name -> (skyrelay's arguments, the exit code it must end with)."""
    return {
        "version": (["--version"], 0),
        "help": (["--help"], 0),
        "plan-helsinki": (["plan", "data/helsinki.json", *HELSINKI_DIAGONAL, "--json"], 0),
        "plan-walled": (["plan", str(walled), "--start=20,980,20", "--goal=800,800,20", "--json"], 3),
    }


def child_env(tree: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = str(tree)
    return env


def run(tree: Path, argv: list[str], flags: tuple[str, ...] = ()) -> tuple[float, float, subprocess.CompletedProcess]:
    """One fresh interpreter running ``argv`` in ``tree``: (wall seconds, CPU seconds (user + system) of
    the child, the finished process). On a shared machine the CPU time moves less with the load."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *flags, *argv], cwd=tree, env=child_env(tree), capture_output=True,
                          text=True, timeout=TIMEOUT_S)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), done


def import_report(stderr: str) -> tuple[float, set[str], dict[str, float]]:
    """From ``-X importtime`` output: the seconds of the top-level imports (summed), the root packages
    imported, and each module's cumulative seconds."""
    top_us, roots, cumulative = 0, set(), {}
    for line in stderr.splitlines():
        m = _IMPORT_LINE.match(line)
        if m is None:
            continue
        cum_us, depth, name = int(m[2]), len(m[3]), m[4]
        if depth == 1:
            top_us += cum_us
        roots.add(name.split(".")[0])
        cumulative[name] = cum_us / 1e6
    return top_us / 1e6, roots, cumulative


def time_command(trees: list[Path], argv: list[str], code: int, runs: int) -> list[dict]:
    """``skyrelay ARGV`` timed in each tree, the trees taking turns run by run (so a change in the
    machine's load falls on all of them alike); one result per tree."""
    cli = ["-c", MAIN, *argv]
    for tree in trees:
        *_, warm = run(tree, cli)  # bytecode, the kernels' cache, the roadmap cache: not timed
        if warm.returncode != code:
            raise SystemExit(f"bench/startup.py: skyrelay {' '.join(argv)} in {tree} exited {warm.returncode}, "
                             f"not {code}: {warm.stderr.strip()[-400:]}")
    timed = {tree: [] for tree in trees}
    for _ in range(runs):
        for tree in trees:
            timed[tree].append(run(tree, cli)[:2])
    out = []
    for tree in trees:
        walls, cpus = [w for w, _ in timed[tree]], [c for _, c in timed[tree]]
        *_, done = run(tree, cli, ("-X", "importtime"))  # once: the wall figures are the medians
        imports, roots, _ = import_report(done.stderr)
        out.append({"wall_s": statistics.median(walls), "walls_s": walls, "cpu_s": statistics.median(cpus),
                    "imports_s": imports, "imported": sorted(roots & set(HEAVY))})
    return out


def time_package(trees: list[Path], package: str, runs: int) -> list[dict]:
    """Per tree, the median of ``-X importtime``'s cumulative seconds for ``import package`` and of the
    CPU seconds of the interpreter that ran it (start-up included); the trees take turns."""
    seconds = {tree: [] for tree in trees}
    cpus = {tree: [] for tree in trees}
    for i in range(runs + 1):
        for tree in trees:
            _, cpu, done = run(tree, ["-c", f"import {package}"], ("-X", "importtime"))
            if done.returncode != 0:
                raise SystemExit(f"bench/startup.py: import {package} failed in {tree}: {done.stderr.strip()[-400:]}")
            if i:  # the first run wrote the bytecode
                seconds[tree].append(import_report(done.stderr)[2].get(package, 0.0))
                cpus[tree].append(cpu)
    return [{"import_s": statistics.median(seconds[t]), "cpu_s": statistics.median(cpus[t])} for t in trees]


def measure(trees: list[Path], walled: Path, runs: int) -> list[dict]:
    out = [{"tree": str(tree), "commands": {}, "packages": {}} for tree in trees]
    for name, (argv, code) in commands(walled).items():
        for result, figures in zip(out, time_command(trees, argv, code, runs), strict=True):
            result["commands"][name] = figures
    for package in PACKAGES:
        for result, figures in zip(out, time_package(trees, package, runs), strict=True):
            result["packages"][package] = figures
    return out


def show(results: list[dict]) -> None:
    head = "".join(f" | {Path(r['tree']).name or r['tree']:>24}" for r in results)
    print(f"| {'median s: wall, CPU, (imports)':32}{head} | target wall |")
    print("|" + "-" * 34 + "|" + "|".join("-" * 26 for _ in results) + "|-------------|")
    for name in results[0]["commands"]:
        cells = "".join(f" | {c['wall_s']:7.3f} {c['cpu_s']:7.3f} ({c['imports_s']:6.3f})"
                        for c in (r["commands"][name] for r in results))
        print(f"| {name:32}{cells} | < {TARGETS_S[name]:<9g} |")
    for package in PACKAGES:
        cells = "".join(f" | {'':7} {r['packages'][package]['cpu_s']:7.3f} ({r['packages'][package]['import_s']:6.3f})"
                        for r in results)
        print(f"| {'import ' + package:32}{cells} |             |")
    for r in results:
        print(f"{r['tree']}:")
        for name, c in r["commands"].items():
            print(f"  {name}: imported {', '.join(c['imported']) or 'none of ' + '/'.join(HEAVY)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3, help="timed runs per figure, median quoted (default 3, 1..20)")
    ap.add_argument("--tree", type=Path, default=ROOT, help="source tree timed (default this checkout)")
    ap.add_argument("--baseline", type=Path, help="a second tree timed in the same run (e.g. an older commit)")
    args = ap.parse_args()
    if not 1 <= args.runs <= 20:
        ap.error("--runs must be 1..20")
    trees = [args.tree.resolve()] + ([args.baseline.resolve()] if args.baseline else [])
    for tree in trees:
        if not any((tree / "data").glob("helsinki.json.roadmap-*.npz")):
            print(f"{tree}: no roadmap cached beside data/helsinki.json; the warm-up run builds it", file=sys.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        walled = walled_world(Path(tmp) / "walled.json")
        results = measure(trees, walled, args.runs)
    show(results)
    mine = results[0]["commands"]
    met = {name: mine[name]["wall_s"] < target for name, target in TARGETS_S.items()}
    print(json.dumps({"bench": "startup", "runs": args.runs, "targets_s": TARGETS_S, "met": met,
                      "results": results}))


if __name__ == "__main__":
    main()
