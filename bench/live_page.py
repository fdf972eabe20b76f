"""Benchmark of the live page with hundreds of moving vehicles: its frame time in headless Chromium and
the size of the WebSocket's frames.

Serves the real app (``skyrelay.service.api.create_app``: its routes, the live feed, uvicorn's
WebSocket on 127.0.0.1) over ``tests/service/synthetic_fleet.SyntheticFleet`` (``--vehicles`` flying
circles; a formula stands in for the dispatcher and the simulator), opens the page in Debian's
chromium through selenium and, for ``--seconds`` wall seconds, records in the page

* the intervals between ``requestAnimationFrame`` callbacks (any page: what the user sees; the SVG page
  this replaced spent its time in the DOM, style and layout between frames, which only these show);
* the draw time (``performance.now()`` around the canvas draw, from ``window.skyrelayLive`` where the
  page has it);
* the renderer's main-thread time per wall second, from Chromium's DevTools ``Performance.getMetrics``
  (``TaskDuration`` in all, and its ``ScriptDuration``, ``RecalcStyleDuration``, ``LayoutDuration``):
  what any page costs, also where both keep 60 frames a second.

A WebSocket client of its own then reads ``--frames`` frames with every vehicle moving and again with
only ``--few`` moving, and prints their sizes (the first is the full frame of a new subscriber). Run it
with ``PYTHONPATH`` at an older checkout to measure that one's page and feed the same way. Prints a
table and one JSON line last. Wall-clock figures from a loaded 2-core machine: compare runs of one
sitting only.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "service"))
sys.path.insert(0, str(ROOT))  # before bench/, whose planner.py would hide the package

from synthetic_fleet import SyntheticFleet, serving  # noqa: E402
from websockets.sync.client import connect  # noqa: E402

TOKEN = "bench-token-0123456789abcdef"

#: injected into any page: rAF intervals, whatever the page draws with
RAF_PROBE = """
window.__benchIntervals = [];
let last = null;
function tick(t) { if (last !== null) window.__benchIntervals.push(t - last); last = t; requestAnimationFrame(tick); }
requestAnimationFrame(tick);
"""
#: vehicles the page shows: the canvas page's own count, else the SVG page's markers
DRAWN = """
if (window.skyrelayLive) return window.skyrelayLive.drawn.vehicles;
return document.querySelectorAll('#vehicles g.vehicle').length;
"""


def percentile(values: list[float], q: float) -> float | None:
    """The ``q`` quantile of ``values`` (milliseconds), rounded to 0.01 ms; None for no values."""
    if not values:
        return None
    ordered = sorted(values)
    return round(ordered[min(len(ordered) - 1, int(q * len(ordered)))], 2)


def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service as DriverService

    options = Options()
    options.binary_location = shutil.which("chromium")
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,900",
              "--no-first-run", "--disable-extensions", "--disable-background-networking"):
        options.add_argument(a)
    return webdriver.Chrome(service=DriverService(shutil.which("chromedriver")), options=options)


def frame_sizes(url: str, frames: int) -> list[tuple[bool, int, int]]:
    """(full, bytes, vehicles) of the first ``frames`` vehicle frames a new subscriber gets."""
    out = []
    with connect(url.replace("http://", "ws://") + "/ws", subprotocols=["bearer", TOKEN], open_timeout=5,
                 max_size=None) as ws:
        while len(out) < frames:
            text = ws.recv(timeout=10.0)
            f = json.loads(text)
            if f["type"] == "vehicles":
                out.append((bool(f.get("full", True)), len(text.encode()), len(f["vehicles"])))
    return out


def measure_page(url: str, vehicles: int, seconds: float) -> dict:
    driver = browser()
    try:
        driver.get(f"{url}/#token={TOKEN}")
        end = time.monotonic() + 60
        while time.monotonic() < end and driver.execute_script(DRAWN) < vehicles:
            time.sleep(0.25)
        drawn = driver.execute_script(DRAWN)
        driver.execute_cdp_cmd("Performance.enable", {})
        before = cdp_metrics(driver)
        driver.execute_script(RAF_PROBE)
        time.sleep(seconds)
        after = cdp_metrics(driver)
        intervals = driver.execute_script("return window.__benchIntervals;")
        draw = driver.execute_script("return window.skyrelayLive ? window.skyrelayLive.stats.drawMs : [];")
    finally:
        driver.quit()
    return {"drawn": drawn, "frames": len(intervals), "frame_interval_ms_p50": percentile(intervals, 0.5),
            "frame_interval_ms_p95": percentile(intervals, 0.95), "frame_interval_ms_max": percentile(intervals, 1.0),
            "fps": round(len(intervals) / seconds, 1), "draw_ms_p50": percentile(draw, 0.5),
            "draw_ms_p95": percentile(draw, 0.95),
            **{f"main_thread_{name}_ms_per_s": round(1000.0 * (after[key] - before[key]) / seconds, 1)
               for name, key in CDP_DURATIONS.items()}}


#: the DevTools metrics (seconds, cumulative) the benchmark reports, by the name it gives them
CDP_DURATIONS = {"busy": "TaskDuration", "script": "ScriptDuration", "style": "RecalcStyleDuration",
                 "layout": "LayoutDuration"}


def cdp_metrics(driver) -> dict[str, float]:
    return {m["name"]: m["value"] for m in driver.execute_cdp_cmd("Performance.getMetrics", {})["metrics"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vehicles", type=int, default=500)
    ap.add_argument("--seconds", type=float, default=8.0, help="wall seconds the page is measured")
    ap.add_argument("--frames", type=int, default=6, help="WebSocket frames read in each state")
    ap.add_argument("--few", type=int, default=10, help="vehicles moving in the second WebSocket reading")
    args = ap.parse_args()
    if shutil.which("chromium") is None or shutil.which("chromedriver") is None:
        print("no browser: chromium and chromium-driver are not installed (apt-get install chromium chromium-driver)")
        print(json.dumps({"vehicles": args.vehicles, "skipped": "no chromium"}))
        return
    fleet = SyntheticFleet(args.vehicles)
    with serving(fleet, TOKEN) as url:
        page = measure_page(url, args.vehicles, args.seconds)
        all_moving = frame_sizes(url, args.frames)
        fleet.set_moving(args.few)
        time.sleep(1.5)  # two feed turns: the stop of the others is sent
        few_moving = frame_sizes(url, args.frames)
    later_all = [b for _full, b, _n in all_moving[1:]]
    later_few = [b for _full, b, _n in few_moving[1:]]
    result = {"vehicles": args.vehicles, **page, "ws_first_frame_bytes": all_moving[0][1],
              "ws_later_frame_bytes_all_moving": statistics.median(later_all),
              "ws_later_frame_bytes_few_moving": statistics.median(later_few),
              "ws_later_frames_full": any(full for full, _b, _n in all_moving[1:] + few_moving[1:]), "few": args.few}
    print(f"live page, {args.vehicles} vehicles moving, {args.seconds:.0f} s in headless chromium:")
    print(f"  drawn: {page['drawn']}, frames {page['frames']} ({page['fps']:.1f} per s)")
    print(f"  frame interval p50 / p95 / max: {page['frame_interval_ms_p50']} / {page['frame_interval_ms_p95']} / "
          f"{page['frame_interval_ms_max']} ms")
    print(f"  draw p50 / p95: {page['draw_ms_p50']} / {page['draw_ms_p95']} ms (canvas page only)")
    print("  renderer main thread, ms per s: " + ", ".join(f"{name} {page[f'main_thread_{name}_ms_per_s']}"
                                                       for name in CDP_DURATIONS))
    print("WebSocket frames (bytes; full, vehicles):")
    print(f"  all moving: {all_moving}")
    print(f"  {args.few} moving: {few_moving}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
