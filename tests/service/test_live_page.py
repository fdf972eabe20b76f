"""The live page in a real browser (Debian's chromium through selenium and chromedriver) against a real
service and simulator: the map draws the vehicles, an order submitted through the page's form is
flown, a vehicle marker moves, the Remote ID layer (fed by ``/rid/v2/uss/flights``) shows the flight, and
the order's row reaches "delivered". The screenshot goes to
``$SKYRELAY_SCREENSHOT`` if set (README's ``docs/live-page.png`` was made so), else the test's folder."""

from __future__ import annotations

import math
import os
import shutil
import time

import pytest
from service_fixtures import NEAR, TOKEN, running_service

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
    return driver.execute_script(
        "const o = {}; for (const g of document.querySelectorAll('#vehicles g.vehicle'))"
        " o[g.id] = [Number(g.dataset.x), Number(g.dataset.y)]; return o;")


def _wait(predicate, timeout_s: float, step_s: float = 0.25):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(step_s)
    return predicate()


def test_an_order_from_the_page_is_flown_and_shown_delivered(tmp_path, browser):
    from selenium.webdriver.common.by import By

    with running_service(tmp_path) as (svc, _sim):
        browser.get(f"{svc.url}/#token={TOKEN}")
        assert _wait(lambda: len(_positions(browser)) == 18, 20), "the page drew no vehicles"
        assert browser.find_elements(By.CSS_SELECTOR, "#buildings polygon") and \
            browser.find_elements(By.CSS_SELECTOR, "#cells polygon")
        before = _positions(browser)
        browser.find_element(By.ID, "order-x").send_keys(str(NEAR[3][0]))
        browser.find_element(By.ID, "order-y").send_keys(str(NEAR[3][1]))
        browser.find_element(By.ID, "order-submit").click()
        oid = _wait(lambda: browser.find_element(By.ID, "order-result").get_attribute("data-id"), 30)
        assert oid, browser.find_element(By.ID, "order-result").text
        moved = shot = rid_seen = False
        status = ""
        end = time.monotonic() + 150
        while time.monotonic() < end and status != "delivered":
            now = _positions(browser)
            moved |= any(math.dist(now[k], before[k]) > 5.0 for k in before if k in now)
            rows = browser.find_elements(By.CSS_SELECTOR, f'#orders tr[data-id="{oid}"] td.status')
            status = rows[0].text if rows else ""
            rid_seen |= bool(browser.find_elements(By.CSS_SELECTOR, "#remote-id circle.rid"))  # F3411's view
            if not shot and any(g.get_attribute("data-parcel") for g in
                                browser.find_elements(By.CSS_SELECTOR, "#vehicles g.vehicle")):
                shot = browser.save_screenshot(os.environ.get("SKYRELAY_SCREENSHOT") or str(tmp_path / "live.png"))
            time.sleep(0.25)
        assert moved, "no vehicle marker moved"
        assert status == "delivered"
        assert shot, "no marker was ever shown carrying the parcel"
        assert rid_seen, "the Remote ID layer never showed the flight"
        assert not [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
