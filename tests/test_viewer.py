"""visiwalk view: the page loads in headless Chromium, offline, and shows the walk at the slider's time."""

from __future__ import annotations

import io
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from walk_factory import synthetic_walk, write_walk

from visiwalk.cli.main import main

CHROMIUM = os.environ.get("VISIWALK_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


def _browser_or_skip():
    """Playwright driving the system Chromium; skip locally without them, fail on CI."""
    missing = []
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing.append("the playwright package (pip install -e '.[test]')")
        sync_playwright = None
    if not Path(CHROMIUM).is_file():
        missing.append(f"Chromium at {CHROMIUM} (apt-get install chromium)")
    if missing:
        message = "browser test needs " + " and ".join(missing)
        if os.environ.get("CI") or os.environ.get("VISIWALK_REQUIRE_BROWSER"):
            pytest.fail(message + "; .ci/run installs both")
        pytest.skip(message)
    return sync_playwright


@pytest.fixture(scope="module")
def browser():
    sync_playwright = _browser_or_skip()
    with sync_playwright() as playwright:
        instance = playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield instance
        instance.close()


@pytest.fixture
def page_of(browser, tmp_path):
    """Open a page file, recording console messages, page errors and requests."""
    opened = []

    def open_page(html_path: Path):
        page = browser.new_page(viewport={"width": 1100, "height": 700})
        log = {"console": [], "errors": [], "requests": []}
        page.on("console", lambda message: log["console"].append((message.type, message.text)))
        page.on("pageerror", lambda error: log["errors"].append(str(error)))
        page.on("request", lambda request: log["requests"].append(request.url))
        page.goto(html_path.resolve().as_uri())
        assert page.evaluate("typeof window.visiwalkViewer") == "object"
        opened.append(page)
        return page, log

    yield open_page
    for page in opened:
        page.close()


@pytest.fixture
def walk_page(tmp_path, examples_dir):
    document = synthetic_walk(str(examples_dir / "office_from_grid.yaml"), duration=12.0)
    walk_path = write_walk(tmp_path / "walk.json", document)
    html_path = tmp_path / "walk.html"
    assert main(["view", walk_path, "-o", str(html_path)]) == 0
    return document, html_path


def _interpolated(document: dict, t: float) -> tuple[float, float, float]:
    com = np.array(document["com"])
    trunk = np.array(document["trunk_yaw"])
    return (float(np.interp(t, com[:, 0], com[:, 1])), float(np.interp(t, com[:, 0], com[:, 2])),
            float(np.interp(t, trunk[:, 0], np.unwrap(trunk[:, 1]))))


def test_page_is_self_contained(walk_page):
    _, html_path = walk_page
    text = html_path.read_text()
    assert "http://" not in text and "https://" not in text.replace("https://visiwalk.invalid", "")
    assert "<script src" not in text and "<link" not in text
    assert "default-src 'none'" in text


def test_slider_moves_the_robot_to_the_pose_of_the_walk(walk_page, page_of):
    document, html_path = walk_page
    page, log = page_of(html_path)
    slider = page.locator("#time")
    steps = document["footsteps"]
    for t in (0.0, 2.35, 5.0, 7.77, 12.0):
        slider.evaluate("(element, t) => { element.value = String(t);"
                        " element.dispatchEvent(new Event('input', {bubbles: true})); }", t)
        state = page.evaluate("window.visiwalkViewer.state")
        x, y, yaw = _interpolated(document, t)
        assert state["t"] == pytest.approx(t, abs=1e-9)
        assert state["x"] == pytest.approx(x, abs=2e-4) and state["y"] == pytest.approx(y, abs=2e-4)
        assert state["yaw"] == pytest.approx(yaw, abs=2e-4)
        assert state["soles"] == sum(step["t_start"] <= t + 1e-9 for step in steps)
        k = max(i for i, row in enumerate(document["com"]) if row[0] <= t + 1e-9)
        expected_landmark = document["segments"][document["com_segment"][k]]["landmark"]
        assert state["landmark"] == ["poster", "door_sign"].index(expected_landmark)
        assert page.locator("#clock").inner_text() == f"{t:.2f} s"
    assert log["errors"] == [] and [m for m in log["console"] if m[0] in ("error", "warning")] == []
    assert log["requests"] == [html_path.resolve().as_uri()]


def test_in_view_flag_and_colour_follow_the_bearing(walk_page, page_of, examples_dir):
    document, html_path = walk_page
    page, _ = page_of(html_path)
    positions = {"poster": (2.0, 6.5), "door_sign": (10.0, 1.5)}
    seen = set()
    for (t, x, y), (_, yaw), segment in zip(document["com"], document["trunk_yaw"], document["com_segment"],
                                             strict=True):
        lx, ly = positions[document["segments"][segment]["landmark"]]
        visible = abs(math.remainder(math.atan2(ly - y, lx - x) - yaw, 2 * math.pi)) <= math.radians(45)
        page.evaluate("t => window.visiwalkViewer.setTime(t)", t)
        assert page.evaluate("window.visiwalkViewer.state.in_view") == visible, t
        status = page.locator("#status").inner_text()
        assert status.endswith("in view" if visible else "out of view")
        seen.add(visible)
    assert seen == {True, False}


def test_screenshot_shows_the_walk_and_play_advances_time(walk_page, page_of, tmp_path):
    from PIL import Image

    _, html_path = walk_page
    page, log = page_of(html_path)
    page.evaluate("window.visiwalkViewer.setTime(9.0)")
    shot = page.locator("#scene").screenshot()
    pixels = np.asarray(Image.open(io.BytesIO(shot)).convert("RGB"), dtype=float)
    (tmp_path / "scene.png").write_bytes(shot)
    assert pixels.std() > 20.0                                      # not blank
    red = (pixels[..., 0] > 180) & (pixels[..., 1] < 90) & (pixels[..., 2] < 90)
    blue = (pixels[..., 2] > 180) & (pixels[..., 0] < 90) & (pixels[..., 1] < 130)
    grey = (np.abs(pixels - 85).max(axis=2) < 8)
    assert red.sum() > 50 and blue.sum() > 50 and grey.sum() > 2000   # soles of both sides, obstacles
    page.evaluate("window.visiwalkViewer.setTime(0)")
    page.locator("#play").click()
    for _ in range(200):        # the page's CSP forbids eval, so poll from here
        if page.evaluate("window.visiwalkViewer.state.t") > 1.0:
            break
        page.wait_for_timeout(50)
    assert page.evaluate("window.visiwalkViewer.state.t") > 1.0
    page.locator("#play").click()
    assert not page.evaluate("window.visiwalkViewer.playing")
    assert page.evaluate("window.visiwalkViewer.frames") > 5
    assert log["errors"] == []


def test_metrics_and_outcome_are_listed(tmp_path, page_of, examples_dir):
    document = synthetic_walk(str(examples_dir / "office_from_grid.yaml"))
    document["outcome"], document["outcome_reasons"] = "lost_view", ["landmark out of view 40 % of the time"]
    walk_path = write_walk(tmp_path / "walk.json", document)
    assert main(["view", walk_path, "-o", str(tmp_path / "walk.html")]) == 0
    page, _ = page_of(tmp_path / "walk.html")
    rows = page.locator("#metrics tr").all_inner_texts()
    assert rows[0].split("\t") == ["outcome", "lost_view (landmark out of view 40 % of the time)"]
    assert ["steps", str(len(document["footsteps"]))] in [row.split("\t") for row in rows]


def test_walk_without_map(tmp_path, page_of):
    document = synthetic_walk("nowhere.yaml")
    for key in ("map", "segments", "com_segment", "metrics"):
        document.pop(key)
    walk_path = write_walk(tmp_path / "walk.json", document)
    html_path = tmp_path / "walk.html"
    assert main(["view", walk_path, "-o", str(html_path)]) == 0
    page, log = page_of(html_path)
    page.evaluate("window.visiwalkViewer.setTime(4.0)")
    assert page.evaluate("window.visiwalkViewer.state.landmark") == -1
    assert log["errors"] == []


def test_bad_walk_and_output(tmp_path, capsys):
    assert main(["view", str(tmp_path / "missing.json"), "-o", str(tmp_path / "w.html")]) == 2
    walk_path = write_walk(tmp_path / "walk.json", synthetic_walk("nowhere.yaml"))
    assert main(["view", walk_path, "-o", str(tmp_path / "w.png")]) == 2
    (tmp_path / "broken.json").write_text(json.dumps({"footsteps": [], "com": "x"}))
    assert main(["view", str(tmp_path / "broken.json"), "-o", str(tmp_path / "w.html")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and "walk file not found" in err[0] and ".html" in err[1] and "com" in err[2]
    assert not (tmp_path / "w.html").exists()
