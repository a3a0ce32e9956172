"""Take the README's screenshots of ``petriflow view`` (run from the repository root).

Drives Debian's chromium with Playwright for Python, as the view's tests do, and keeps the
files small with Pillow (a palette of 128 colours)::

    python docs/view_screenshots.py
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from PIL import Image
from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from petriflow.view import Session, ViewServer  # noqa: E402

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def shoot(page, path: Path) -> None:
    page.screenshot(path=str(path))
    with Image.open(path) as shot:
        shot.convert("RGB").quantize(128).save(path, optimize=True)
    print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")


def main() -> None:
    docs = ROOT / "docs"
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as pw:
        browser = pw.chromium.launch_persistent_context(
            profile, executable_path="/usr/bin/chromium", headless=True, args=ARGS,
            viewport={"width": 1200, "height": 820})
        page = browser.new_page()
        server = ViewServer(Session(ROOT / "examples" / "figure_3_17.py", prune=["relay"]))
        server.start()
        try:
            page.goto(server.url)
            page.wait_for_selector("#graph-svg g.node")
            page.click("#graph-svg g.node[data-node=split]")
            page.click("#show-net")
            page.wait_for_selector("#net-svg svg")
            shoot(page, docs / "view-graph.png")
            page.click("button[data-tab=proof]")
            page.click("#check-run")
            page.wait_for_selector("#stepper:not([hidden])")
            page.wait_for_function("document.querySelector('#net-title').textContent"
                                   ".includes('dead')")
            shoot(page, docs / "view-proof.png")
        finally:
            server.stop()
        server = ViewServer(Session(ROOT / "examples" / "patsy_mission.py"))
        server.start()
        try:
            page.goto(server.url)
            page.wait_for_selector("#graph-svg g.node")
            page.click("button[data-tab=run]")
            page.click("#r-start")
            page.click("#r-conns tr[data-connection='odom.state->mission.state']")
            time.sleep(6)
            page.wait_for_selector("#tap-messages li")
            page.evaluate("window.scrollTo(0, 0)")
            shoot(page, docs / "view-run.png")
            page.click("#world-tab")
            time.sleep(2)
            shoot(page, docs / "view-world.png")
        finally:
            server.stop()
        browser.close()


if __name__ == "__main__":
    main()
