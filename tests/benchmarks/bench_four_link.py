"""How fast the 4-link heat map answers a slider (a script, not a test).

Measures in the same run, so the numbers compare on a busy machine:

* grid: the time to shoot the μ-plane of the 4-link arm (l = 3, 2.5, 2, 1; Task 1; θ₁, θ₂ = π/4, −0.8)
  on S × S grids of the catalog's box, the reason for the coarse grid's size;
* in a real headless Chromium at 1280×800: R typed into its number box until the page's DOM
  shows (a) the coarse heat map for the new R, (b) the catalog's heat map with its roots,
  and, as the baseline, (c) the 3-link E(μ) plot for the new R; medians and the ratio a/c.

Usage::

    python tests/benchmarks/bench_four_link.py [--changes 7] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from tests.browser.helpers import SET_R, open_dashboard, wait_meta

CHROMIUM = "/usr/bin/chromium"
VIEWPORT = {"width": 1280, "height": 800}

LATENCY = """([kind, value, extra]) => new Promise((done) => {
    const t0 = performance.now();
    window.__setR(value);
    const poll = () => {
        const m = window.__meta(kind);
        if (m && m.R === value && m.valid === true && eval(extra)) done(performance.now() - t0);
        else requestAnimationFrame(poll);
    };
    requestAnimationFrame(poll);
})"""
"""Milliseconds from setting R until the figure of ``kind`` shows it (and the JS condition ``extra`` on ``m``)."""


def grid_times(samples: tuple[int, ...]) -> dict[int, float]:
    from redundancy_lab.app.dashboard import Inputs
    from redundancy_lab.app.dashboard import _four_link as four_link

    problem, _ = four_link.build_problem(Inputs(lengths=(3.0, 2.5, 2.0, 1.0), masses=(1.0,) * 4))
    four_link.coarse_plane(problem, samples=5)  # compiled
    out = {}
    for s in samples:
        runs = []
        for _ in range(3):
            tic = time.perf_counter()
            four_link.coarse_plane(problem, samples=s)
            runs.append(time.perf_counter() - tic)
        out[s] = min(runs)
    return out


def choose(pg: Any, label: str, option: str) -> None:
    box = pg.locator(
        f"xpath=//label[normalize-space()={json.dumps(label)}]/ancestor::div[contains(@class,'mantine-Flex-root')][1]//input"
    ).first
    box.click()
    pg.get_by_role("option", name=option, exact=True).first.click()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=7, help="R values typed per measurement")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    from redundancy_lab.app.dashboard import WARMUP, start

    dash = start(host="127.0.0.1", port=0)
    WARMUP.wait(600)
    grids = grid_times((21, 31, 41, 51))
    values = [round(1.0 + 0.01 * (k + 1) * (-1) ** k, 2) for k in range(args.changes)]
    result: dict[str, Any] = {"grid_s": grids}
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-dev-shm-usage"])
        page = browser.new_context(viewport=VIEWPORT).new_page()
        open_dashboard(page, dash.url)
        page.evaluate(SET_R)
        three = []
        for v in values:
            three.append(page.evaluate(LATENCY, ["sweep", v, "true"]))
            time.sleep(0.3)
            wait_meta(page, "sweep", f"m.R === {v}")
        page.evaluate("() => window.__setR(1)")
        wait_meta(page, "sweep", "m.R === 1 && m.valid === true")
        choose(page, "links", "4")
        wait_meta(page, "plane", "m.coarse === false", timeout_ms=60_000)
        page.evaluate(SET_R)
        coarse, fine = [], []
        for v in values:
            coarse.append(page.evaluate(LATENCY, ["plane", v, "true"]))
            t = time.perf_counter()
            wait_meta(page, "plane", f"m.R === {v} && m.coarse === false", timeout_ms=60_000)
            fine.append(coarse[-1] + 1000 * (time.perf_counter() - t))
            time.sleep(0.3)
        browser.close()
    dash.stop()
    med = {k: statistics.median(v) for k, v in (("three_link_sweep_ms", three), ("coarse_ms", coarse), ("catalog_ms", fine))}
    result.update(med)
    result["ratio_coarse_to_three_link"] = med["coarse_ms"] / med["three_link_sweep_ms"]
    result["runs"] = {"three": three, "coarse": coarse, "catalog": fine}
    if args.json:
        print(json.dumps(result, indent=1))
        return 0
    print("μ-plane grid of the 4-link arm (shots only, best of 3):")
    for s, t in grids.items():
        print(f"  {s:3d} × {s:<3d} = {s * s:5d} shots  {1000 * t:7.1f} ms")
    print(f"R typed in the page → plot in the DOM, median of {len(values)}:")
    print(f"  3 links, E(μ) sweep (baseline)      {med['three_link_sweep_ms']:7.0f} ms")
    ratio = result["ratio_coarse_to_three_link"]
    print(f"  4 links, coarse 31² heat map         {med['coarse_ms']:7.0f} ms  ({ratio:.2f}× baseline)")
    print(f"  4 links, catalog's 51² map + roots   {med['catalog_ms']:7.0f} ms")
    return 0 if all(math.isfinite(v) for v in med.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
