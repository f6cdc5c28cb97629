"""Cold start of the dashboard in a real headless Chromium (a script, not a test).

Empties the compiled cache (a fresh temporary ``NUMBA_CACHE_DIR``), starts the dashboard
in this process and opens it in headless Chromium (/usr/bin/chromium, as the browser
tests do), then measures, from the launch (before the dashboard is imported):

* launch → the first E(μ) plot with data in the page's DOM (goal ≤ 15 s; during a cold
  start this is the numpy preview, said in its title and ``layout.meta.preview``);
* launch → the compiled solver's E(μ) with a solution (the preview replaced);
* the progress bar's value over time (sampled every 50 ms in the page) and its largest
  stall: the longest time it stood at one value while shown (goal ≤ 3 s);
* the status line's first "≈ N s left" against the time it really took;
* the wall and CPU seconds of each compile stage (CPU is nearly independent of the
  machine's load; wall is not), and the CPU of the whole helper process once the
  background stages are done too (``--background``).

Usage::

    python tests/benchmarks/bench_cold_start.py            # one cold start
    python tests/benchmarks/bench_cold_start.py --json --background
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

CHROMIUM = "/usr/bin/chromium"
VIEWPORT = {"width": 1280, "height": 800}

RECORDER = """
window.__plot = (kind) => [...document.querySelectorAll('.js-plotly-plot')].find(
    (e) => e.layout && e.layout.meta && e.layout.meta.kind === kind);
window.__log = [];
window.__first = null;
setInterval(() => {
    const bar = document.querySelector('.mantine-Progress-section');
    const status = [...document.querySelectorAll('p, div')].find(
        (e) => e.childElementCount < 4 && e.textContent.startsWith('Status:'));
    const e = window.__plot('sweep');
    const plotted = !!(e && e.layout.meta.valid === true && e.calcdata && e.calcdata[0] && e.calcdata[0].length > 1);
    if (plotted && window.__first === null) window.__first = Date.now();
    window.__log.push([Date.now(), bar ? parseFloat(bar.getAttribute('aria-valuenow')) : null,
                       status ? status.textContent.slice(0, 300) : null, plotted]);
}, 50);
"""
"""Samples (ms since the epoch, the bar's value or null, the status text, whether E(μ) has data) every 50 ms."""

FIRST_PLOT = "() => window.__first !== null"
SOLVED = """() => { const e = window.__plot('sweep'); const m = e && e.layout.meta;
    return !!(m && m.valid === true && !m.preview && m.solutions && m.solutions.length > 0); }"""


def largest_stall(log: list[list[Any]]) -> tuple[float, float | None]:
    """(longest time [s] the bar stood at one value while shown, when that began [s since the first sample])."""
    worst, at = 0.0, None
    run_t, run_v = None, None
    t_first = log[0][0] if log else 0
    for t, value, _, _ in log:
        if value is None:
            run_t, run_v = None, None
            continue
        if run_v is None or value != run_v:
            run_t, run_v = t, value
        elif (t - run_t) / 1000.0 > worst:
            worst, at = (t - run_t) / 1000.0, (run_t - t_first) / 1000.0
    return worst, at


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--background", action="store_true", help="also wait for the background stages (4 and n links)")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds allowed for each wait (default 600)")
    args = parser.parse_args(argv)

    cache = tempfile.mkdtemp(prefix="redundancy-lab-cold-")
    os.environ["NUMBA_CACHE_DIR"] = cache  # before numba is imported: the compiled cache starts empty
    from playwright.sync_api import sync_playwright

    out: dict[str, Any] = {"numba_cache_dir": cache, "cpus": os.cpu_count(), "load_avg_before": os.getloadavg()}
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-dev-shm-usage"])
            page = browser.new_context(viewport=VIEWPORT).new_page()
            page.add_init_script(RECORDER)
            t_launch = time.time()
            cpu0 = resource.getrusage(resource.RUSAGE_SELF)
            from redundancy_lab.app.dashboard import WARMUP, start

            out["estimates_from_this_machine"] = WARMUP.status().measured
            dash = start(host="127.0.0.1", port=0)
            out["server_up_s"] = round(time.time() - t_launch, 2)
            try:
                page.goto(dash.url)
                page.wait_for_function(FIRST_PLOT, timeout=args.timeout * 1000, polling=50)
                first = page.evaluate("window.__first") / 1000.0
                out["first_plot_s"] = round(first - t_launch, 2)
                out["first_plot_is_preview"] = bool(page.evaluate("() => !!window.__plot('sweep').layout.meta.preview"))
                cpu1 = resource.getrusage(resource.RUSAGE_SELF)
                out["server_cpu_to_first_plot_s"] = round(cpu1.ru_utime + cpu1.ru_stime - cpu0.ru_utime - cpu0.ru_stime, 2)
                WARMUP.wait(args.timeout)
                out["solver_ready_s"] = round(time.time() - t_launch, 2)
                page.wait_for_function(SOLVED, timeout=args.timeout * 1000, polling=50)
                out["solved_plot_s"] = round(time.time() - t_launch, 2)
                time.sleep(0.5)
                log = page.evaluate("window.__log")
                stall, at = largest_stall(log)
                shown = [row for row in log if row[1] is not None]
                out["progress"] = {
                    "samples": len(log),
                    "shown_s": round((shown[-1][0] - shown[0][0]) / 1000.0, 2) if shown else 0.0,
                    "largest_stall_s": round(stall, 2),
                    "stall_began_s": None if at is None else round(at + (log[0][0] / 1000.0 - t_launch), 2),
                    "values": [[round(r[0] / 1000.0 - t_launch, 2), r[1]] for r in shown[:: max(1, len(shown) // 40)]],
                }
                estimates, next_t = [], 0.0
                for t, _, text, _ in log:
                    m = re.search(r"≈ (\d+) s left", text or "")
                    if m and t / 1000.0 >= next_t:
                        at = t / 1000.0 - t_launch
                        estimates.append([round(at, 1), int(m.group(1)), round(out["solver_ready_s"] - at, 1)])
                        next_t = t / 1000.0 + 20.0
                out["estimates_said_vs_real_s"] = estimates  # [time since launch, said left, really left]
                texts = [r[2] for r in log if r[2] and "s left" in r[2]]
                if texts:
                    m = re.search(r"≈ (\d+) s left", texts[0])
                    t_said = next(r[0] for r in log if r[2] == texts[0]) / 1000.0
                    out["first_estimate"] = {
                        "said_at_s": round(t_said - t_launch, 2),
                        "said_left_s": int(m.group(1)) if m else None,
                        "really_left_s": round(out["solver_ready_s"] - (t_said - t_launch), 2),
                        "text": texts[0],
                    }
                if args.background:
                    deadline = time.monotonic() + args.timeout
                    while WARMUP.status().background is not None and time.monotonic() < deadline:
                        time.sleep(0.5)
                    time.sleep(1.0)
                    out["background_done_s"] = round(time.time() - t_launch, 2)
                    child = resource.getrusage(resource.RUSAGE_CHILDREN)
                    out["helper_process_cpu_s"] = round(child.ru_utime + child.ru_stime, 1)
                out["stages"] = {
                    name: {"wall_s": round(WARMUP.timings[name], 2), "cpu_s": round(WARMUP.cpu.get(name, float("nan")), 2)}
                    for name in WARMUP.timings
                }
            finally:
                dash.stop()
                browser.close()
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    out["load_avg_after"] = os.getloadavg()

    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"dashboard cold start (empty NUMBA_CACHE_DIR, headless Chromium {VIEWPORT['width']}×{VIEWPORT['height']})")
    print(f"  load average before/after       {out['load_avg_before']} / {out['load_avg_after']} on {out['cpus']} CPUs")
    kind = "numpy preview" if out["first_plot_is_preview"] else "compiled solver"
    print(f"  launch → first E(μ) in the DOM  {out['first_plot_s']:.1f} s ({kind}; goal ≤ 15 s)")
    print(f"  launch → solver ready           {out['solver_ready_s']:.1f} s")
    print(f"  launch → solved E(μ) in the DOM {out['solved_plot_s']:.1f} s")
    pr = out["progress"]
    print(f"  progress bar shown {pr['shown_s']:.1f} s, largest stall {pr['largest_stall_s']:.2f} s (goal ≤ 3 s)")
    if "first_estimate" in out:
        fe = out["first_estimate"]
        print(f"  first estimate at {fe['said_at_s']:.1f} s: ≈ {fe['said_left_s']} s left, really {fe['really_left_s']:.1f} s")
    for at, said, real in out["estimates_said_vs_real_s"]:
        print(f"  at {at:6.1f} s the status said ≈ {said} s left; it was {real:.1f} s")
    for name, st in out["stages"].items():
        print(f"  stage {name:28s} wall {st['wall_s']:6.1f} s, cpu {st['cpu_s']:6.1f} s")
    if "helper_process_cpu_s" in out:
        cpu, done = out["helper_process_cpu_s"], out["background_done_s"]
        print(f"  helper process CPU (all stages) {cpu:.1f} s; background done at {done:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
