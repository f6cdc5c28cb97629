"""Responsiveness of the dashboard while an obstacle disc is dragged, in a real headless Chromium (a script).

The disc is moved from inside the page through the client's own gizmo message path
(``window.__viserMutable.sendMessage`` with the messages viser's transform gizmo
sends while dragged; see ``tests/browser/obstacles_js.py``), and with the mouse on the
gizmo's x arrow. Measures at 1280×800, potential ``obstacles``, ρ = 1, one disc:

* baseline in the same run: R typed into its number box → E(μ) in the page (the
  velocity cost, as ``bench_dashboard.py`` measures it);
* drag update → E(μ): one gizmo update (the disc held, mid-drag) until the E(μ) plot
  in the DOM shows the disc at its new place (a preview sweep of at most
  ``DRAG_SAMPLES`` samples while dragging); median and p90 (goal: median ≤ 300 ms);
  then until the phase portrait shows it, and until E(μ) lists the followed solutions;
* release → full sweep: the drag's end until E(μ) shows the chosen 1001 samples;
* the mouse: the gizmo's x arrow held, moved 4 px a step; each step until E(μ) shows
  the disc's new x (through the gizmo's own 50 ms message throttle);
* continuous drag: updates at the gizmo's own rate (20/s, its message throttle) for
  a few seconds; the time from the last update to E(μ) showing it;
* the kernel alone: a 1001-sample sweep with and without the disc potential (the
  ratio says what the potential term costs, whatever the load).

Usage::

    python tests/benchmarks/bench_obstacles.py            # starts its own server on a free port
    python tests/benchmarks/bench_obstacles.py --json
    python tests/benchmarks/bench_obstacles.py --changes 9 --drag-seconds 2   # quicker
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from tests.benchmarks.bench_dashboard import LATENCY
from tests.browser.helpers import SET_R, click_button, open_dashboard, open_folder, set_number, wait_meta
from tests.browser.obstacles_js import DRAG_JS, DRAG_LATENCY_JS, GIZMO_SCALE, SCREEN_OF_JS, choose

CHROMIUM = "/usr/bin/chromium"
VIEWPORT = {"width": 1280, "height": 800}
DISC = "/obstacles/disc0"

SHOWN_JS = """([kind, x, y, extra]) => { const m = window.__meta(kind);
    return !!(m && m.valid === true && m.obstacles && m.obstacles.length > 0 && Math.abs(m.obstacles[0][0] - x) < 1e-9
        && Math.abs(m.obstacles[0][1] - y) < 1e-9 && eval(extra)); }"""


def _stats(values: list[float]) -> dict[str, float]:
    v = sorted(values)
    return {
        "median": round(statistics.median(v), 1),
        "p90": round(v[int(0.9 * (len(v) - 1))], 1),
        "min": round(v[0], 1),
        "max": round(v[-1], 1),
        "n": len(v),
    }


def _wait(page: Any, kind: str, x: float, y: float, extra: str = "true", timeout_s: float = 60.0) -> float:
    """Seconds until the figure ``kind`` shows the disc at (x, y) (and ``extra``, JS on ``m``)."""
    tic = time.monotonic()
    page.wait_for_function(SHOWN_JS, arg=[kind, x, y, extra], timeout=timeout_s * 1000)
    return time.monotonic() - tic


def kernel_ratio() -> dict[str, float]:
    """A 1001-sample sweep of Task 1 with and without the disc potential (same process, same load)."""
    from redundancy_lab.core import PAPER, Arm, CircleTask, Problem, start_configuration, sweep

    arm = Arm.create(PAPER.lengths, PAPER.masses)
    task = CircleTask.create(1.0, 6.0)
    theta0 = start_configuration(arm, task, PAPER.theta1_ab, elbow="up")
    plain = Problem.create(arm, task, theta0)
    disc = Problem.create(arm, task, theta0, rho=1.0, potential="obstacles", obstacles=[(4.5, -1.5, 0.5)])
    out: dict[str, list[float]] = {"velocity": [], "obstacles": []}
    for _ in range(3):
        for name, problem in (("velocity", plain), ("obstacles", disc)):
            tic = time.perf_counter()
            sweep(problem, samples=1001)
            out[name].append(time.perf_counter() - tic)
    v, o = min(out["velocity"]), min(out["obstacles"])
    return {"velocity_s": round(v, 3), "obstacles_s": round(o, 3), "ratio": round(o / v, 2)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--changes", type=int, default=21, help="drag updates timed (default 21)")
    parser.add_argument("--releases", type=int, default=5, help="drag releases timed (default 5)")
    parser.add_argument("--drag-seconds", type=float, default=5.0, help="duration of the continuous drag (default 5)")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    args = parser.parse_args(argv)

    from playwright.sync_api import sync_playwright

    from redundancy_lab.app.dashboard import WARMUP, start
    from redundancy_lab.app.dashboard._obstacles import DRAG_SAMPLES

    dash = start(host="127.0.0.1", port=0)
    WARMUP.wait(300)
    out: dict[str, Any] = {"url": dash.url, "drag_samples": DRAG_SAMPLES}
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-dev-shm-usage"])
            ctx = browser.new_context(viewport=VIEWPORT)
            page = ctx.new_page()
            open_dashboard(page, dash.url)
            wait_meta(page, "sweep", "m.solutions.length >= 1")
            page.evaluate(SET_R)
            time.sleep(1.0)
            base = []
            for i in range(args.changes):
                dom, _ = page.evaluate(LATENCY, round(1.0 + 0.01 * (i + 1), 2))
                base.append(dom)
                time.sleep(0.4)
            out["baseline_r_ms"] = _stats(base)
            page.evaluate(SET_R)
            page.evaluate("() => window.__setR(1)")
            wait_meta(page, "sweep", "m.R === 1 && m.valid === true && m.solutions.length >= 1")

            choose(page, "potential", "obstacles")
            set_number(page, "ρ", 1)
            open_folder(page, "Obstacles (discs)")
            click_button(page, "Add disc")
            wait_meta(
                page, "sweep", "m.valid === true && m.obstacles.length === 1 && m.rho === 1 && m.solutions.length >= 1", 120_000
            )
            page.evaluate(DRAG_JS)
            time.sleep(1.0)

            dom, phase, followed = [], [], []
            page.evaluate(f"() => window.__dragDisc('{DISC}', 'start', 0, 0)")
            for i in range(args.changes):
                x, y = round(4.5 - 0.02 * (i + 1), 4), round(-1.5 - 0.01 * (i + 1), 4)
                tic = time.monotonic()
                ms, _ = page.evaluate(DRAG_LATENCY_JS, [DISC, x, y])
                dom.append(ms)
                _wait(page, "phase", x, y)
                phase.append(1000.0 * (time.monotonic() - tic))
                _wait(page, "sweep", x, y, "m.solutions.length >= 1")
                followed.append(1000.0 * (time.monotonic() - tic))
                time.sleep(0.4)
            out["drag_update_to_e_ms"] = _stats(dom)
            out["drag_update_to_phase_ms"] = _stats(phase)
            out["drag_update_to_followed_ms"] = _stats(followed)
            page.evaluate(f"() => window.__dragDisc('{DISC}', 'end', 0, 0)")
            wait_meta(page, "sweep", "m.samples >= 1000 && m.valid === true", 60_000)
            time.sleep(0.5)

            release = []
            for i in range(args.releases):
                x, y = round(4.0 + 0.05 * i, 4), -2.0
                page.evaluate(f"() => window.__dragDisc('{DISC}', 'start', 0, 0)")
                page.evaluate(f"() => window.__dragDisc('{DISC}', 'update', {x}, {y})")
                _wait(page, "sweep", x, y)
                tic = time.monotonic()
                page.evaluate(f"() => window.__dragDisc('{DISC}', 'end', 0, 0)")
                _wait(page, "sweep", x, y, "m.samples >= 1000")
                release.append(1000.0 * (time.monotonic() - tic))
                time.sleep(0.5)
            out["release_to_full_sweep_ms"] = _stats(release)

            # the mouse on the gizmo's x arrow: held down, moved in steps; each step until E(μ) shows a new x
            pointer = []
            start_x = page.evaluate("() => window.__meta('sweep').obstacles[0][0]")
            sx, sy = page.evaluate(SCREEN_OF_JS, [DISC, 0.6 * GIZMO_SCALE, 0.0, 0.0])
            page.mouse.move(sx, sy)
            page.mouse.down()
            shown = start_x
            for i in range(args.changes):
                tic = time.monotonic()
                page.mouse.move(sx + 4.0 * (i + 1), sy)
                try:
                    page.wait_for_function(
                        "(x) => { const m = window.__meta('sweep'); return m && m.valid === true && m.obstacles[0][0] !== x; }",
                        arg=shown,
                        timeout=30_000,
                    )
                except Exception:  # the step did not move the disc (e.g. below the gizmo's resolution)
                    continue
                pointer.append(1000.0 * (time.monotonic() - tic))
                shown = page.evaluate("() => window.__meta('sweep').obstacles[0][0]")
                time.sleep(0.4)
            page.mouse.up()
            out["pointer_drag_step_to_e_ms"] = _stats(pointer) if pointer else None
            out["pointer_drag_moved_x"] = [start_x, shown]
            wait_meta(page, "sweep", "m.samples >= 1000 && m.valid === true", 60_000)
            time.sleep(0.5)

            n = int(20 * args.drag_seconds)
            page.evaluate(f"() => window.__dragDisc('{DISC}', 'start', 0, 0)")
            tic = time.monotonic()
            for i in range(n):
                x, y = round(3.5 + 0.01 * (i % 50), 4), round(-2.5 + 0.005 * (i % 50), 4)
                if i == n - 1:
                    x, y = 3.3333, -2.2222  # a place the sequence never had
                page.evaluate(f"() => window.__dragDisc('{DISC}', 'update', {x}, {y})")
                time.sleep(max(0.0, tic + (i + 1) / 20.0 - time.monotonic()))
            rate = n / (time.monotonic() - tic)
            last = _wait(page, "sweep", 3.3333, -2.2222)
            page.evaluate(f"() => window.__dragDisc('{DISC}', 'end', 0, 0)")
            session = next(iter(dash.sessions.values()))
            out["continuous_drag"] = {
                "updates": n,
                "rate_per_s": round(rate, 1),
                "last_update_to_e_s": round(last, 3),
                "worker_batches": session.engine.worker.batches,
            }
            ctx.close()
            browser.close()
    finally:
        dash.stop()
    out["kernel_sweep_1001"] = kernel_ratio()

    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    b, d = out["baseline_r_ms"], out["drag_update_to_e_ms"]
    ph, fo, rel, cd, k = (
        out["drag_update_to_phase_ms"],
        out["drag_update_to_followed_ms"],
        out["release_to_full_sweep_ms"],
        out["continuous_drag"],
        out["kernel_sweep_1001"],
    )
    print(f"obstacle benchmark ({VIEWPORT['width']}×{VIEWPORT['height']}, headless Chromium, {dash.url})")
    print(f"  baseline: R → E(μ), velocity cost       median {b['median']:.0f} ms, p90 {b['p90']:.0f} ms (n={b['n']})")
    print(
        f"  drag update → E(μ) ({DRAG_SAMPLES}-sample preview)  median {d['median']:.0f} ms, p90 {d['p90']:.0f} ms, "
        f"range {d['min']:.0f}–{d['max']:.0f} ms (n={d['n']}; goal median ≤ 300 ms); "
        f"{d['median'] / b['median']:.2f}x the R baseline"
    )
    pd = out["pointer_drag_step_to_e_ms"]
    if pd:
        print(
            f"  mouse on the gizmo, 4 px step → E(μ)     median {pd['median']:.0f} ms, p90 {pd['p90']:.0f} ms "
            f"(n={pd['n']}; x {out['pointer_drag_moved_x'][0]:.3f} → {out['pointer_drag_moved_x'][1]:.3f})"
        )
    print(f"  drag update → phase portrait            median {ph['median']:.0f} ms, p90 {ph['p90']:.0f} ms")
    print(f"  drag update → followed solutions        median {fo['median']:.0f} ms, p90 {fo['p90']:.0f} ms")
    print(f"  release → full 1001-sample E(μ)         median {rel['median']:.0f} ms, p90 {rel['p90']:.0f} ms (n={rel['n']})")
    print(
        f"  continuous drag {cd['updates']} updates at {cd['rate_per_s']:.0f}/s: last update → E(μ) "
        f"{cd['last_update_to_e_s']:.2f} s"
    )
    print(
        f"  kernel: 1001-sample sweep {k['velocity_s']:.3f} s velocity, {k['obstacles_s']:.3f} s with the disc "
        f"({k['ratio']:.1f}x)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
