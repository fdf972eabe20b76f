"""The live page in a real browser (Debian's chromium through selenium and chromedriver) against a real
service and simulator: the map draws the vehicles, an order submitted through the page's form is
flown, a vehicle marker moves, the Remote ID layer (fed by ``/rid/v2/uss/flights``) shows the flight, and
the order's row reaches "delivered". The map is a canvas: what it drew is read from the page's
``window.skyrelayLive`` (the counts and positions its draw loop recorded in its last drawing), and a
drawn vehicle's pixel is checked to be a drone's colour. The screenshot goes to
``$SKYRELAY_SCREENSHOT`` if set (README's ``docs/live-page.png`` was made so), else the test's folder."""

from __future__ import annotations

import math
import os
import shutil

import pytest
from service_fixtures import NEAR, TOKEN, running_service

from tests.waiting import wait_until

pytestmark = pytest.mark.timeout(240)
CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")


@pytest.fixture()
def browser():
    if CHROMIUM is None or DRIVER is None:
        pytest.skip("no browser: chromium and chromium-driver are not installed, and .ci/run could not install them "
                    "(apt-get install chromium chromium-driver)")
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service as DriverService

    options = Options()
    options.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,900",
              "--no-first-run", "--disable-extensions", "--disable-background-networking"):
        options.add_argument(a)
    driver = webdriver.Chrome(service=DriverService(DRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()


def _positions(driver) -> dict[str, tuple[float, float]]:
    return driver.execute_script("return window.skyrelayLive.positions();")


def _drawn(driver) -> dict[str, int]:
    return driver.execute_script("return window.skyrelayLive.drawn;")


#: the colours of a drone on the map (on the ground, in the air, its parcel), RGB
DRONE_RGB = ((0x22, 0x44, 0x66), (0x00, 0x77, 0xff), (0xdd, 0x66, 0x00))


def drones_on_canvas(driver) -> tuple[int, int]:
    """(vehicles the last frame drew, how many of them show a drone's colour at their centre on the
    canvas); read in one script, so that no frame is drawn in between."""
    drawn = driver.execute_script(
        "const L = window.skyrelayLive, p = L.positions();"
        " return Object.values(p).map(([x, y]) => L.pixelAt(x, y));")
    return len(drawn), sum(1 for r, g, b, _a in drawn if (r, g, b) in DRONE_RGB)


def test_an_order_from_the_page_is_flown_and_shown_delivered(tmp_path, browser):
    from selenium.webdriver.common.by import By

    with running_service(tmp_path) as (svc, _sim):
        browser.get(f"{svc.url}/#token={TOKEN}")
        assert wait_until(lambda: len(_positions(browser)) == 18, 20), "the page drew no vehicles"
        assert drones_on_canvas(browser) == (18, 18)
        drawn = _drawn(browser)
        assert drawn["buildings"] > 0 and drawn["cells"] > 0 and drawn["stations"] > 0, drawn
        before = _positions(browser)
        browser.find_element(By.ID, "order-x").send_keys(str(NEAR[3][0]))
        browser.find_element(By.ID, "order-y").send_keys(str(NEAR[3][1]))
        browser.find_element(By.ID, "order-submit").click()
        oid = wait_until(lambda: browser.find_element(By.ID, "order-result").get_attribute("data-id"), 30)
        assert oid, browser.find_element(By.ID, "order-result").text
        seen = {"moved": False, "shot": False, "rid": False}

        def delivered_on_the_page() -> bool:
            now = _positions(browser)
            seen["moved"] |= any(math.dist(now[k], before[k]) > 5.0 for k in before if k in now)
            rows = browser.find_elements(By.CSS_SELECTOR, f'#orders tr[data-id="{oid}"] td.status')
            seen["rid"] |= _drawn(browser)["remoteId"] > 0  # F3411's view
            if not seen["shot"] and browser.execute_script("return window.skyrelayLive.carrying().length"):
                seen["shot"] = browser.save_screenshot(os.environ.get("SKYRELAY_SCREENSHOT")
                                                       or str(tmp_path / "live.png"))
            return bool(rows) and rows[0].text == "delivered"

        delivered = wait_until(delivered_on_the_page, 150.0, interval_s=0.25)
        assert seen["moved"], "no vehicle marker moved"
        assert delivered
        assert seen["shot"], "no marker was ever shown carrying the parcel"
        assert seen["rid"], "the Remote ID layer never showed the flight"
        assert not [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]


def _p95(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))]


def test_the_page_draws_500_moving_vehicles_from_the_feeds_changes(browser, capsys):
    """500 vehicles flying circles through the real live-page server code: the real app
    (``create_app``: routes, :class:`~skyrelay.service.live.LiveFeed`, uvicorn's WebSocket on 127.0.0.1)
    and the real page in Chromium; only the source of the vehicle states is a formula
    (``synthetic_fleet.SyntheticFleet``, standing in for ``Operations``: no 500-vehicle simulator). The
    page draws all 500 (its draw loop's count, and a drone's colour on the canvas at each one's centre),
    and the feed's frames after the first are changes: with 10 of the 500 moving, each is a fraction of
    the full frame. The frame time is printed, not asserted (``bench/live_page.py`` measures it)."""
    import json

    from synthetic_fleet import SyntheticFleet, serving
    from websockets.sync.client import connect

    fleet = SyntheticFleet(500)
    with serving(fleet, TOKEN) as url:
        browser.get(f"{url}/#token={TOKEN}")
        assert wait_until(lambda: _drawn(browser)["vehicles"] == 500, 30), _drawn(browser)
        start = _drawn(browser)
        assert wait_until(lambda: _drawn(browser)["frames"] >= start["frames"] + 120 and
                     _drawn(browser)["draws"] >= start["draws"] + 8, 60), "the draw loop stalled"
        drawn, coloured = drones_on_canvas(browser)
        stats = browser.execute_script("return window.skyrelayLive.stats;")
        assert drawn == 500 and coloured >= 490, (drawn, coloured)
        moving = [m for m in stats["messages"][1:] if not m["full"]]
        assert stats["messages"][0]["full"] and stats["messages"][0]["vehicles"] == 500
        assert moving and all(m["vehicles"] == 500 for m in moving)  # every one moved, so every one is sent
        with capsys.disabled():
            print(f"\nlive page, 500 moving vehicles: draw p95 {_p95(stats['drawMs']):.2f} ms, "
                  f"frame interval p95 {_p95(stats['frameIntervalMs']):.1f} ms ({len(stats['drawMs'])} drawings, "
                  f"{len(stats['frameIntervalMs'])} frames); "
                  f"full frame {stats['messages'][0]['bytes']} B, a frame of changes {moving[-1]['bytes']} B")

        fleet.set_moving(10)
        frames: list[tuple[dict, int]] = []
        with connect(url.replace("http://", "ws://") + "/ws", subprotocols=["bearer", TOKEN], open_timeout=5) as ws:
            while len(frames) < 5:
                text = ws.recv(timeout=5.0)
                frames.append((json.loads(text), len(text)))
        first, first_bytes = frames[0]
        assert first["full"] and len(first["vehicles"]) == 500
        later = frames[2:]  # the one after the snapshot may still carry the stop of the 490
        assert all(not f["full"] and len(f["vehicles"]) <= 10 and f["removed"] == [] for f, _n in later)
        assert all(n < first_bytes / 20 for _f, n in later), [n for _f, n in later]
        assert wait_until(lambda: browser.execute_script(
            "const m = window.skyrelayLive.stats.messages; return m[m.length - 1].vehicles;") <= 10, 10)
        assert _drawn(browser)["vehicles"] == 500  # the ones not resent are still drawn
    assert not [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
