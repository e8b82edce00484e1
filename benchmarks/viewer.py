"""Walk viewer benchmark (issue 14): page size and playback frame rate in headless Chromium.

Target: ``visiwalk view`` on a 40 s walk gives an HTML file <= 2 MB that plays at
>= 30 frames/s in headless Chromium.

Walks: ``visiwalk walk`` on garcia2013 (query paper, 36 s) and office_from_grid
(query across, 69 s; obstacles from the occupancy grid, so the most map
geometry). Frame rate: the page plays at 1x for 5 s while
``requestAnimationFrame`` callbacks are counted (the page's own ``frames``
counter and a separate rAF counter), divided by the page's elapsed
``performance.now()``. Draw cost: 500 ``setTime`` calls spread over the walk,
each a full redraw, timed inside the page.

Run: python benchmarks/viewer.py   (needs /usr/bin/chromium and playwright)
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
WALKS = [("garcia2013", "paper"), ("office_from_grid", "across")]

MEASURE = """async () => {
  const viewer = window.visiwalkViewer;
  viewer.setTime(0);
  document.querySelector('#speed').value = '1';
  let ticks = 0, running = true;
  const count = () => { ticks += 1; if (running) requestAnimationFrame(count); };
  const framesBefore = viewer.frames, start = performance.now();
  requestAnimationFrame(count);
  viewer.play();
  await new Promise((resolve) => setTimeout(resolve, 5000));
  running = false;
  viewer.pause();
  const elapsed = (performance.now() - start) / 1000;
  const drawn = viewer.frames - framesBefore, reached = viewer.state.t;
  const drawStart = performance.now();
  for (let k = 0; k < 500; k += 1) viewer.setTime(viewer.duration * k / 499);
  const drawMs = (performance.now() - drawStart) / 500;
  return {fps: drawn / elapsed, raf: ticks / elapsed, elapsed, drawMs, t: reached};
}"""


def main() -> None:
    with tempfile.TemporaryDirectory() as folder, sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        for map_name, query in WALKS:
            walk = Path(folder) / f"{map_name}.json"
            page_path = Path(folder) / f"{map_name}.html"
            subprocess.run([sys.executable, "-m", "visiwalk.cli.main", "--quiet", "walk",
                            str(ROOT / "maps" / "examples" / f"{map_name}.yaml"), "--query", query,
                            "-o", str(walk)], check=True, stdout=subprocess.DEVNULL)
            subprocess.run([sys.executable, "-m", "visiwalk.cli.main", "view", str(walk),
                            "-o", str(page_path)], check=True, stdout=subprocess.DEVNULL)
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            errors = []
            page.on("pageerror", lambda error, errors=errors: errors.append(str(error)))
            page.goto(page_path.as_uri())
            result = page.evaluate(MEASURE)
            duration = page.evaluate("window.visiwalkViewer.duration")
            print(f"{map_name}/{query}: {duration:.1f} s walk, page {page_path.stat().st_size / 1e6:.3f} MB "
                  f"(target <= 2 MB); playing at 1x: {result['fps']:.1f} frames/s drawn, rAF "
                  f"{result['raf']:.1f}/s over {result['elapsed']:.2f} s, walk time at {result['t']:.2f} s "
                  f"(target >= 30 frames/s); "
                  f"one full redraw {result['drawMs']:.2f} ms; page errors {len(errors)}")
            page.close()
        browser.close()


if __name__ == "__main__":
    main()
