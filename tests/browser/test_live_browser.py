"""Live in a real headless Chromium: the layout on a wide page, and a typed R with followed solutions.

Run with ``pytest tests/browser -k live`` (marked ``browser``).
"""

from __future__ import annotations

from typing import Any

from .helpers import SET_R, open_dashboard, wait_meta

WIDE = {"width": 1920, "height": 1080}

BOXES = """() => {
    const box = (e) => { const r = e.getBoundingClientRect(); return [r.x, r.width]; };
    const plot = window.__plot('sweep');
    return { plot: box(plot), canvas: box(document.querySelector('canvas')), page: window.innerWidth };
}"""

ORDER = """([value, count]) => new Promise((done) => {
    const t0 = performance.now();
    let sweepAlone = null, sweepWith = null, phaseWith = null;
    const poll = () => {
        const now = performance.now() - t0;
        const s = window.__meta('sweep'), p = window.__meta('phase');
        if (s && s.R === value && s.valid === true) {
            const n = (s.solutions || []).length;
            if (n === 0 && sweepAlone === null) sweepAlone = now;
            if (n >= count && sweepWith === null) sweepWith = now;
        }
        if (p && p.R === value && Object.keys(p.labels || {}).length >= count && phaseWith === null) phaseWith = now;
        if ((sweepWith !== null && phaseWith !== null) || now > 60000) done([sweepAlone, sweepWith, phaseWith]);
        else requestAnimationFrame(poll);
    };
    window.__setR(value);
    requestAnimationFrame(poll);
})"""
"""After setting R: ms until E(μ) shows it without solutions, with ``count`` solutions, and the phase portrait with them."""


def test_at_1920_the_plot_panel_takes_at_least_45_percent_of_the_width(browser: Any, dashboard: Any) -> None:
    context = browser.new_context(viewport=WIDE)
    try:
        pg = context.new_page()
        open_dashboard(pg, dashboard.url)
        # the panel's width is found by probing the canvas (app/dashboard/_layout.py): a probe measured
        # mid-resize can overshoot once and is corrected by the next probe, so wait for the settled layout
        pg.wait_for_function(
            "() => { const w = window.innerWidth, r = window.__plot('sweep').getBoundingClientRect();"
            " const c = document.querySelector('canvas').getBoundingClientRect();"
            " return r.width >= 0.45 * w && r.x + r.width <= w + 1 && c.width >= 0.2 * w; }",
            timeout=30_000,
        )
        boxes = pg.evaluate(BOXES)
        x, width = boxes["plot"]
        assert width >= 0.45 * 1920, boxes
        assert x + width <= 1920 + 1, boxes  # inside the page
        assert boxes["canvas"][1] >= 0.2 * 1920, boxes  # the 3D view keeps a fair share
    finally:
        context.close()


def test_at_1280_the_plot_panel_keeps_its_width(page: Any) -> None:
    page.wait_for_timeout(1500)  # the page is measured once the 3D canvas reports its size
    boxes = page.evaluate(BOXES)
    assert 400 <= boxes["plot"][1] <= 0.4 * 1280, boxes
    assert boxes["canvas"][1] >= 300, boxes


class _Sent(dict):  # type: ignore[type-arg]
    """The session's drawn figures, also logged in the order they were sent: (kind, R, solutions)."""

    def __init__(self) -> None:
        super().__init__()
        self.log: list[tuple[str, float | None, int]] = []

    def __setitem__(self, key: str, fig: Any) -> None:
        m = fig.layout.meta or {}
        self.log.append((key, m.get("R"), len(m.get("solutions") or m.get("labels") or ())))
        super().__setitem__(key, fig)


def test_a_typed_r_updates_e_of_mu_first_and_then_the_followed_solutions(page: Any, dashboard: Any) -> None:
    from redundancy_lab.app.dashboard import SearchParams
    from redundancy_lab.core import catalog

    session = dashboard.sessions[max(dashboard.sessions)]
    engine = session.engine
    assert engine.worker.wait_idle(120)
    roots = sorted(catalog(engine.state.problem).solutions, key=lambda s: abs(s.solution.mu[0]))[:3]
    assert len(roots) == 3
    engine.clear_solutions()
    for sol in roots:
        engine.run_search(SearchParams(mu0=float(sol.solution.mu[0]), method="newton"))
        assert engine.worker.wait_idle(120)
    labels = sorted(f.label for f in engine.state.solutions)
    count = len(labels)
    assert count >= 3
    wait_meta(page, "sweep", f"(m.solutions || []).length >= {count}", timeout_ms=30_000)
    sent = _Sent()
    session.ctx.figures = sent
    page.evaluate(SET_R)
    alone, with_solutions, phase = page.evaluate(ORDER, [1.01, count])
    # message order: E(μ) at the new R went out without the solutions, before any figure with them
    at_r = [(kind, n) for kind, r, n in sent.log if r == 1.01]
    first_sweep = next(i for i, (kind, _) in enumerate(at_r) if kind == "sweep")
    assert at_r[first_sweep][1] == 0, at_r
    first_full = next(i for i, (kind, n) in enumerate(at_r) if n >= count)
    assert first_sweep < first_full, at_r
    # in the page: E(μ) showed the new R no later than the solutions did (alone, if the page drew it by itself)
    assert with_solutions is not None and phase is not None, "the followed solutions never reached the page"
    assert alone is None or (alone < with_solutions and alone < phase)
    state = engine.state
    assert state.inputs.radius == 1.01 and sorted(f.label for f in state.solutions)[:count] == labels
    table = session.ui.solutions.table.content
    assert all(f" {lbl} |" in table for lbl in labels), table
