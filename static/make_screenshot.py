"""Make ``static/dashboard.png``, the README's screenshot of the dashboard.

Starts the dashboard in this process on a free port, opens it in headless Chromium
at 1280×800, finds every homotopy class (catalog), shows solution A with its
stroboscopic ghosts (the paper's Fig. 7) beside solution B, and saves the page: the
panel from its top (the Task folder with its task chooser on the paper's circle), the
3D scene with the critical radii about the base, E(μ)/r(μ) and the phase portrait.

Usage::

    python static/make_screenshot.py [--out static/dashboard.png]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.browser.helpers import click_button, open_dashboard, wait_meta  # noqa: E402

CHROMIUM = "/usr/bin/chromium"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "static" / "dashboard.png", help="where to write the PNG")
    args = parser.parse_args(argv)

    from playwright.sync_api import sync_playwright

    from redundancy_lab.app.dashboard import WARMUP, start

    dash = start(host="127.0.0.1", port=0)
    WARMUP.wait(300)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-dev-shm-usage"])
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            open_dashboard(page, dash.url)
            session = next(iter(dash.sessions.values()))
            click_button(page, "Find all classes (catalog)")
            meta = wait_meta(page, "sweep", "m.solutions.length >= 5", timeout_ms=60_000)
            labels = {s["class"]: s["label"] for s in meta["solutions"]}
            session.engine.select(labels[0])  # solution A (class 0)
            session.engine.set_compare(labels[-1])  # solution B (class −1)
            session.ui.playback.ghosts.value = True
            session.ui.playback.time.value = 0.3
            session.playback.seek(0.3)
            deadline = time.monotonic() + 10
            while not session.settled() and time.monotonic() < deadline:
                time.sleep(0.05)
            close = page.locator(".mantine-Notification-closeButton")
            for i in range(close.count()):
                close.nth(i).click()
            page.evaluate("() => document.querySelectorAll('*').forEach((e) => { if (e.scrollTop) e.scrollTop = 0; })")
            time.sleep(1.5)  # let the software renderer finish the 3D frame
            args.out.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(args.out))
            browser.close()
    finally:
        dash.stop()
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
