"""The replay player in headless Chromium (Debian's chromium and chromedriver).

Run by scripts/browser-test.sh, which writes the page and the harness's own records of
the same episodes (`cargo xtask replay --trajectories`). Every expected position comes
from those records and from where the browser drew the map's bounds, never from the
page's script: the test checks what is on the screen against what the harness recorded.
"""

import json
import os
import pathlib
import re
import tempfile
import time

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait

HTML = pathlib.Path(os.environ["REPLAY_HTML"]).resolve()
RECORDS = json.loads(pathlib.Path(os.environ["REPLAY_TRAJECTORIES"]).read_text())
SCREENSHOT = os.environ.get("REPLAY_SCREENSHOT")


@pytest.fixture(scope="module")
def driver():
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    # Without the background-networking flags Chromium keeps calling hosts this closed
    # network refuses; none of them is needed for a file:// page.
    for flag in [
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1300,1700",
        f"--user-data-dir={tempfile.mkdtemp()}",
    ]:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    yield d
    d.quit()


def open_at(driver, fragment):
    # about:blank first, so that only the fragment changing is a fresh load all the same.
    driver.get("about:blank")
    driver.get(HTML.as_uri() + fragment)
    WebDriverWait(driver, 10).until(
        lambda d: d.execute_script("return document.body.dataset.ready") == "1"
    )


def box(driver, selector):
    return driver.execute_script(
        "const r = document.querySelector(arguments[0]).getBoundingClientRect();"
        "return [r.left, r.top, r.width, r.height];",
        selector,
    )


def centre(driver, selector):
    x, y, w, h = box(driver, selector)
    return x + w / 2, y + h / 2


def to_screen(driver, x, y):
    """World metres to page pixels, from where the browser drew the map's bounds."""
    b = RECORDS[0]["scenario"]["bounds"]
    (x0, y0), (x1, y1) = b["min"], b["max"]
    left, top, width, height = box(driver, "#bounds")
    return left + (x - x0) / (x1 - x0) * width, top + (y1 - y) / (y1 - y0) * height


def pose_at(track, step):
    """The recorded pose after `step` control steps (the start at 0; the last pose once
    the episode ended)."""
    if step == 0:
        s = RECORDS[track]["scenario"]["start"]
        return s["x"], s["y"], s["theta"]
    p = RECORDS[track]["steps"][min(step, len(RECORDS[track]["steps"])) - 1]["pose"]
    return p["x"], p["y"], p["theta"]


def severe(driver):
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def test_the_page_loads_from_file_without_console_errors(driver):
    open_at(driver, "")
    assert severe(driver) == []
    # Nothing was fetched: the only resource is the page itself.
    names = driver.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name)"
    )
    assert names == []


@pytest.mark.parametrize("step", [0, 120, 10_000])
def test_each_robot_is_drawn_at_its_recorded_pose(driver, step):
    open_at(driver, f"#step={step}")
    longest = max(len(r["steps"]) for r in RECORDS)
    shown = min(step, longest)
    assert driver.execute_script("return document.body.dataset.step") == str(shown)
    for k in range(len(RECORDS)):
        x, y, theta = pose_at(k, shown)
        ex, ey = to_screen(driver, x, y)
        cx, cy = centre(driver, f"#robot-{k} .body")
        assert abs(cx - ex) <= 1.0 and abs(cy - ey) <= 1.0, (
            f"track {k} at step {shown}: drawn at ({cx:.2f}, {cy:.2f}), "
            f"recorded pose maps to ({ex:.2f}, {ey:.2f})"
        )
        rotate = re.search(
            r"rotate\(([-\d.]+)\)",
            driver.find_element(By.ID, f"robot-{k}").get_attribute("transform"),
        )
        assert abs(float(rotate.group(1)) - theta * 180 / 3.141592653589793) < 0.01
    assert severe(driver) == []


def test_the_movers_are_drawn_where_the_harness_moved_them(driver):
    open_at(driver, "#step=120")
    steps = max(RECORDS, key=lambda r: len(r["steps"]))["steps"]
    for i, m in enumerate(steps[119]["movers"]):
        ex, ey = to_screen(driver, m[0], m[1])
        cx, cy = centre(driver, f"#mover-{i}")
        assert abs(cx - ex) <= 1.0 and abs(cy - ey) <= 1.0, (i, cx, cy, ex, ey)


def test_keys_step_play_and_remember_the_step_in_the_url(driver):
    open_at(driver, "#step=50")
    body = driver.find_element(By.TAG_NAME, "body")
    body.send_keys(Keys.ARROW_RIGHT)
    assert driver.execute_script("return document.body.dataset.step") == "51"
    body.send_keys(Keys.SHIFT + Keys.ARROW_LEFT)
    assert driver.execute_script("return document.body.dataset.step") == "41"
    assert driver.execute_script("return location.hash").startswith("#step=41")
    body.send_keys(Keys.SPACE)
    time.sleep(0.6)
    body.send_keys(Keys.SPACE)
    played = int(driver.execute_script("return document.body.dataset.step"))
    assert played > 41, "playing advanced the step"
    assert driver.execute_script("return location.hash").startswith(f"#step={played}")
    assert severe(driver) == []


def test_follow_zooms_in_on_the_chosen_track_and_keeps_it_in_place(driver):
    open_at(driver, "#step=120")
    body = driver.find_element(By.TAG_NAME, "body")
    before = box(driver, "#bounds")
    body.send_keys("2")
    body.send_keys("f")
    after = box(driver, "#bounds")
    assert after[2] > 3 * before[2], "the map is drawn larger"
    mx, my, mw, mh = box(driver, "#map")
    cx, cy = centre(driver, "#robot-1 .body")
    assert abs(cx - (mx + mw / 2)) < 2 and abs(cy - (my + mh / 2)) < 2, "track 2 is centred"
    x, y, _ = pose_at(1, 120)
    ex, ey = to_screen(driver, x, y)
    assert abs(cx - ex) <= 1.0 and abs(cy - ey) <= 1.0
    body.send_keys("0")
    assert abs(box(driver, "#bounds")[2] - before[2]) < 0.5
    assert severe(driver) == []


def test_a_screenshot(driver):
    open_at(driver, "#step=120")
    if SCREENSHOT:
        driver.save_screenshot(SCREENSHOT)
        assert pathlib.Path(SCREENSHOT).stat().st_size > 10_000
