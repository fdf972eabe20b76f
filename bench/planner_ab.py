"""The planner's three latency figures with the code of another checkout, for ratios under one load.

On a shared machine absolute times move with the load; running this for the main checkout and for a
branch one after the other (alternating, twice) gives ratios measured under the same load. Each run
uses that checkout's own ``bench/planner.py`` functions: the 2,000-box roadmap build (best of two), the
median of 40 Helsinki station-to-station queries at 15 m, and the in-flight re-plan under a new no-fly
zone. Prints one JSON line (seconds; the load average at the start and at the end).

    PYTHONPATH=/path/to/checkout .venv/bin/python bench/planner_ab.py /path/to/checkout
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import os
import sys


def main() -> int:
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))
    sys.path.insert(0, root)
    spec = importlib.util.spec_from_file_location("planner_bench", os.path.join(root, "bench", "planner.py"))
    pb = importlib.util.module_from_spec(spec)
    sys.argv = sys.argv[:1]
    spec.loader.exec_module(pb)
    from planner import World

    out = {"root": root, "load_start": os.getloadavg()[0]}
    pb.warm_up()
    with contextlib.redirect_stdout(io.StringIO()):
        out["build_2000_s"] = min(pb.big_roadmap(2000, 1500.0)["build_s"] for _ in range(2))
        w = World.load(pb.HELSINKI)
        out["station_median_s"] = pb.station_queries("helsinki", w, 15.0, 20, 40)["median_query_s"]
        out["replan_s"] = pb.replan_under_new_zone(w)["replan_s"]
    out["load_end"] = os.getloadavg()[0]
    print(json.dumps(out), flush=True)
    os._exit(0)


if __name__ == "__main__":
    sys.exit(main())
