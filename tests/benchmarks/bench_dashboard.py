"""Responsiveness of the dashboard in a real headless Chromium (a script, not a test).

Measures, at 1280×800:

* page load: from navigation to both plots (E(μ), phase portrait) showing results;
* slider → plot latency: R typed into its number box (in the page) until the E(μ)
  plot in the page's DOM shows the new R (≥ 1000 samples; Plotly draws it then), and
  until the next animation frame after that; median and 90th percentile (goal:
  median ≤ 300 ms);
* playback: rendered frames per second and arm poses per second while playing
  (goal: ≥ 20);
* with ``--followed N`` (only this): N solutions followed (searched from the catalog's
  roots), R typed ``--changes`` times; per change the time to E(μ) in the DOM and to
  E(μ) and the phase portrait showing all N solutions at the new R (goals: median
  ≤ 300 ms and ≤ 600 ms for N = 5);
* slider spam: R changed 50 times per second for 20 s from inside the page; the time
  from the last change until E(μ) shows it (goal: ≤ 1 s), the rate the page actually
  managed, and the server's memory before and after (bounded).

Usage::

    python tests/benchmarks/bench_dashboard.py            # starts its own server on a free port
    python tests/benchmarks/bench_dashboard.py --json     # machine-readable
    python tests/benchmarks/bench_dashboard.py --spam-seconds 5 --changes 11   # quicker
    python tests/benchmarks/bench_dashboard.py --followed 5 --changes 15      # R with five followed solutions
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

from tests.browser.helpers import SET_R, SPAM, click_button, open_dashboard, wait_meta

CHROMIUM = "/usr/bin/chromium"
VIEWPORT = {"width": 1280, "height": 800}

LATENCY = """(value) => new Promise((done) => {
    const el = window.__plot('sweep');
    const shown = () => { const m = window.__meta('sweep'); return m && m.R === value && m.valid === true; };
    let dom = null;
    const observer = new MutationObserver(() => { if (dom === null && shown()) dom = performance.now() - t0; });
    observer.observe(el, { childList: true, subtree: true, attributes: true });
    const t0 = performance.now();
    window.__setR(value);
    const poll = () => {
        if (shown()) {
            observer.disconnect();
            const frame = performance.now() - t0;
            done([dom === null ? frame : dom, frame]);
        } else requestAnimationFrame(poll);
    };
    requestAnimationFrame(poll);
})"""
"""Milliseconds from setting R to (the E(μ) plot updated in the DOM, the next animation frame after)."""

FPS = """(ms) => new Promise((done) => {
    const node = () => window.__viserMutable.nodeRefFromName['/arm_tip'];
    let frames = 0, poses = 0, last = null;
    const t0 = performance.now();
    const tick = () => {
        frames += 1;
        const p = node().position, key = p.x + ',' + p.y;
        if (key !== last) { poses += 1; last = key; }
        if (performance.now() - t0 < ms) requestAnimationFrame(tick);
        else done([frames * 1000 / ms, poses * 1000 / ms]);
    };
    requestAnimationFrame(tick);
})"""
"""(frames per second, arm poses per second) over ``ms``."""


FOLLOWED = """([value, count]) => new Promise((done) => {
    const t0 = performance.now();
    let sweep = null, last = null;
    const poll = () => {
        const s = window.__meta('sweep'), ph = window.__meta('phase');
        const now = performance.now() - t0;
        if (sweep === null && s && s.R === value && s.valid === true) sweep = now;
        const sDone = s && s.R === value && (s.solutions || []).length >= count;
        const pDone = ph && ph.R === value && Object.keys(ph.labels || {}).length >= count;
        if (sweep !== null && sDone && pDone) last = now;
        if (last !== null || now > 20000) done([sweep, last, s ? (s.solutions || []).length : 0]);
        else requestAnimationFrame(poll);
    };
    window.__setR(value);
    requestAnimationFrame(poll);
})"""
"""Milliseconds from setting R to E(μ) in the DOM showing it, and to E(μ) and the phase portrait showing
all ``count`` followed solutions at it (``null`` if not within 20 s)."""


def follow_solutions(page: Any, dash: Any, count: int) -> list[str]:
    """Make ``count`` solutions of different μ_f followed in the tab (searches from the catalog's roots)."""
    from redundancy_lab.app.dashboard._model import SearchParams
    from redundancy_lab.core import catalog

    session = next(iter(dash.sessions.values()))
    engine = session.engine
    assert engine.worker.wait_idle(120)
    roots = sorted(catalog(engine.state.problem).solutions, key=lambda s: abs(s.solution.mu[0]))
    engine.clear_solutions()
    for sol in roots[:count]:
        engine.run_search(SearchParams(mu0=float(sol.solution.mu[0]), method="newton"))
        assert engine.worker.wait_idle(120)
    labels = [f.label for f in engine.state.solutions]
    wait_meta(page, "sweep", f"(m.solutions || []).length >= {count}", timeout_ms=60_000)
    return labels


def measure_followed(page: Any, dash: Any, count: int, changes: int) -> dict[str, Any]:
    """R typed ``changes`` times with ``count`` solutions followed: ms to E(μ) and to the last solution."""
    labels = follow_solutions(page, dash, count)
    page.evaluate(SET_R)
    to_sweep, to_last, seen = [], [], []
    for i in range(changes):
        value = 1.01 if i % 2 == 0 else 1.0
        a, b, k = page.evaluate(FOLLOWED, [value, count])
        seen.append(k)
        if a is not None:
            to_sweep.append(a)
        if b is not None:
            to_last.append(b)
        time.sleep(0.6)  # let the re-run search of this change finish
    session = next(iter(dash.sessions.values()))

    def stats(v: list[float]) -> dict[str, float]:
        v = sorted(v)
        if not v:
            return {"n": 0}
        return {"median": round(statistics.median(v), 1), "max": round(v[-1], 1), "min": round(v[0], 1), "n": len(v)}

    return {
        "followed": count,
        "labels": labels,
        "changes": changes,
        "to_sweep_ms": stats(to_sweep),
        "to_last_solution_ms": stats(to_last),
        "lost": changes - len(to_last),
        "solutions_at_end": [f.label for f in session.engine.state.solutions],
    }


def rss_mb() -> float:
    """Resident memory of this process (the server runs in it) [MB]."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def spam_from_server(page: Any, session: Any, seconds: float) -> dict[str, Any]:
    """R changed 50 times per second through the session's own request path (as its GUI callbacks do).

    This reaches exactly 50/s whatever the page's speed; the page shows the results
    (rate-limited). Returns the time from the last change to E(μ) in the page showing it.
    """
    import dataclasses

    n = int(50 * seconds)
    base = session.inputs()
    rss0 = rss_mb()
    t0 = time.monotonic()
    for i in range(n):
        value = 1.37 if i == n - 1 else round(0.9 + 0.01 * (i % 30), 2)
        session.engine.set_inputs(dataclasses.replace(base, radius=value))
        time.sleep(max(0.0, t0 + (i + 1) / 50.0 - time.monotonic()))
    took = time.monotonic() - t0
    t_last = time.monotonic()
    wait_meta(page, "sweep", "m.R === 1.37 && m.valid === true", timeout_ms=30_000)
    return {
        "changes": n,
        "rate_per_s": round(n / took, 1),
        "last_change_to_plot_s": round(time.monotonic() - t_last, 3),
        "worker_batches": session.engine.worker.batches,
        "rss_mb_before": round(rss0, 1),
        "rss_mb_after": round(rss_mb(), 1),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--changes", type=int, default=21, help="slider changes timed for the latency (default 21)")
    parser.add_argument("--spam-seconds", type=float, default=20.0, help="duration of the 50/s slider spam (default 20)")
    parser.add_argument("--loads", type=int, default=3, help="page loads timed (default 3)")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument(
        "--followed", type=int, default=0, help="only measure R changes with this many followed solutions (e.g. 5)"
    )
    args = parser.parse_args(argv)

    from playwright.sync_api import sync_playwright

    from redundancy_lab.app.dashboard import WARMUP, start

    dash = start(host="127.0.0.1", port=0)
    tic = time.monotonic()
    WARMUP.wait(300)
    compile_s = time.monotonic() - tic
    out: dict[str, Any] = {"url": dash.url, "warmup_s": round(compile_s, 2)}
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-dev-shm-usage"])
            if args.followed:
                ctx = browser.new_context(viewport=VIEWPORT)
                page = ctx.new_page()
                open_dashboard(page, dash.url)
                out["followed"] = measure_followed(page, dash, args.followed, args.changes)
                ctx.close()
                browser.close()
                print(json.dumps(out, indent=1))
                return 0
            loads = []
            for _ in range(args.loads):
                ctx = browser.new_context(viewport=VIEWPORT)
                loads.append(open_dashboard(ctx.new_page(), dash.url))
                ctx.close()
            out["page_load_s"] = {"median": round(statistics.median(loads), 2), "all": [round(v, 2) for v in loads]}

            ctx = browser.new_context(viewport=VIEWPORT)
            page = ctx.new_page()
            open_dashboard(page, dash.url)
            page.evaluate(SET_R)
            time.sleep(1.0)
            samples = page.evaluate("() => window.__meta('sweep').samples")
            dom, frame = [], []
            for i in range(args.changes):
                value = round(1.0 + 0.01 * (i + 1), 2)
                a, b = page.evaluate(LATENCY, value)
                dom.append(a)
                frame.append(b)
                time.sleep(0.4)  # let the trailing renders of this change finish
            dom.sort()
            frame.sort()
            out["latency_ms"] = {
                "samples": samples,
                "median": round(statistics.median(dom), 1),
                "p90": round(dom[int(0.9 * (len(dom) - 1))], 1),
                "min": round(dom[0], 1),
                "max": round(dom[-1], 1),
                "median_next_frame": round(statistics.median(frame), 1),
                "n": len(dom),
            }

            click_button(page, "Play")
            time.sleep(1.0)
            frames, poses = page.evaluate(FPS, 5000)
            click_button(page, "Pause")
            out["playback"] = {"frames_per_s": round(frames, 1), "poses_per_s": round(poses, 1)}
            time.sleep(0.5)

            n = int(50 * args.spam_seconds)
            values = [round(0.9 + 0.01 * (i % 30), 2) for i in range(n)]
            values[-1] = 1.37  # a value the sequence never had
            rss0 = rss_mb()
            took = page.evaluate(SPAM, [values, 20]) / 1000.0
            t_last = time.monotonic()
            wait_meta(page, "sweep", "m.R === 1.37 && m.valid === true", timeout_ms=30_000)
            after_last = time.monotonic() - t_last
            session = next(iter(dash.sessions.values()))
            deadline = time.monotonic() + 5.0
            while not session.settled() and time.monotonic() < deadline:
                time.sleep(0.02)
            settled_s = time.monotonic() - t_last
            rss1 = rss_mb()
            server_spam = spam_from_server(page, session, args.spam_seconds)
            out["spam"] = {
                "changes": n,
                "seconds": round(took, 1),
                "page_rate_per_s": round(n / took, 1),
                "last_change_to_plot_s": round(after_last, 3),
                "server_settled_s": round(settled_s, 2),
                "rss_mb_before": round(rss0, 1),
                "rss_mb_after": round(rss1, 1),
            }
            out["server_spam"] = server_spam
            ctx.close()
            browser.close()
    finally:
        dash.stop()

    if args.json:
        print(json.dumps(out, indent=1))
    else:
        lat = out["latency_ms"]
        spam = out["spam"]
        print(f"dashboard benchmark ({VIEWPORT['width']}×{VIEWPORT['height']}, headless Chromium, {dash.url})")
        print(f"  solver warm-up                 {out['warmup_s']:.1f} s (compile on a cold cache, else load)")
        print(f"  page load → both plots         median {out['page_load_s']['median']:.2f} s  {out['page_load_s']['all']}")
        print(
            f"  R → E(μ) in page ({lat['samples']} samples)  median {lat['median']:.0f} ms, p90 {lat['p90']:.0f} ms, "
            f"range {lat['min']:.0f}–{lat['max']:.0f} ms, next frame {lat['median_next_frame']:.0f} ms "
            f"(n={lat['n']}; goal median ≤ 300 ms)"
        )
        print(
            f"  playback                       {out['playback']['frames_per_s']:.1f} frames/s, "
            f"{out['playback']['poses_per_s']:.1f} arm poses/s (goal ≥ 20)"
        )
        print(
            f"  spam {spam['changes']} changes in {spam['seconds']:.1f} s ({spam['page_rate_per_s']:.0f}/s reached in the page): "
            f"last change → plot {spam['last_change_to_plot_s']:.2f} s (goal ≤ 1 s), "
            f"all renders sent {spam['server_settled_s']:.2f} s after it, "
            f"RSS {spam['rss_mb_before']:.0f} → {spam['rss_mb_after']:.0f} MB"
        )
        ss = out["server_spam"]
        print(
            f"  spam {ss['changes']} changes at {ss['rate_per_s']:.0f}/s through the session: last change → plot in the page "
            f"{ss['last_change_to_plot_s']:.2f} s (goal ≤ 1 s), RSS {ss['rss_mb_before']:.0f} → {ss['rss_mb_after']:.0f} MB"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
