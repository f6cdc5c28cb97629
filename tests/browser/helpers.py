"""Helpers that drive the dashboard in a page the way a user does.

A slider is driven through its number box (arrow keys would also rotate the
camera), a button by its text; figures are found by ``layout.meta.kind``.
"""

from __future__ import annotations

import base64
import json
import time
from typing import Any

LOAD_TIMEOUT_MS = 90_000
"""Time allowed for a page to show results (includes compiling the solver on a cold cache)."""


def open_dashboard(pg: Any, url: str) -> float:
    """Load the page and wait for both plots with results; the seconds it took."""
    tic = time.monotonic()
    pg.add_init_script(HELPERS)
    pg.goto(url)
    pg.wait_for_function(READY, timeout=LOAD_TIMEOUT_MS)
    return time.monotonic() - tic


READY = """() => { const s = window.__plot('sweep'), p = window.__plot('phase');
    return !!(s && p && s.layout.meta.valid === true && p.layout.meta.valid === true); }"""
"""True once E(μ) and the phase portrait both show a result."""
HELPERS = """
window.__plot = (kind) => [...document.querySelectorAll('.js-plotly-plot')].find(
    (e) => e.layout && e.layout.meta && e.layout.meta.kind === kind);
window.__meta = (kind) => { const e = window.__plot(kind); return e ? e.layout.meta : null; };
"""


def meta(pg: Any, kind: str) -> dict[str, Any] | None:
    """``layout.meta`` of the figure of ``kind`` in the page."""
    return pg.evaluate(f"() => window.__meta({json.dumps(kind)})")


def number_box(pg: Any, label: str) -> Any:
    """The number box of the slider or number input labelled ``label``."""
    text = json.dumps(label, ensure_ascii=False)
    return pg.locator(
        f"xpath=//label[normalize-space()={text}]/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
        "//input[contains(@class,'mantine-NumberInput-input')]"
    ).first


def set_number(pg: Any, label: str, value: float) -> None:
    """Type ``value`` into the number box of ``label`` and commit it."""
    box = number_box(pg, label)
    box.fill(f"{value:g}")
    box.press("Enter")


def click_button(pg: Any, text: str) -> None:
    """Click the button whose text is ``text``."""
    pg.get_by_role("button", name=text, exact=True).first.click()


def open_folder(pg: Any, title: str) -> None:
    """Expand a collapsed folder of the control panel."""
    pg.get_by_text(title, exact=True).first.click()


def wait_meta(pg: Any, kind: str, condition: str, timeout_ms: int = 20_000) -> dict[str, Any]:
    """Wait until ``condition`` (JS, on ``m`` = the figure's meta) holds; the meta."""
    pg.wait_for_function(
        f"() => {{ const m = window.__meta({json.dumps(kind)}); return m && ({condition}); }}", timeout=timeout_ms
    )
    return meta(pg, kind)  # type: ignore[return-value]


def tip_position(pg: Any) -> list[float]:
    """Position of the arm's tip marker in the page's scene."""
    return pg.evaluate("() => { const p = window.__viserMutable.nodeRefFromName['/arm_tip'].position; return [p.x, p.y, p.z]; }")


PIXEL_JS = """async ([url, preds]) => {
    const img = new Image();
    await new Promise((ok, bad) => { img.onload = ok; img.onerror = bad; img.src = url; });
    const c = document.createElement('canvas');
    c.width = img.width; c.height = img.height;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, img.width, img.height).data;
    const out = {};
    for (const [name, [r, gg, b, tol]] of Object.entries(preds)) out[name] = 0;
    for (let i = 0; i < d.length; i += 4) {
        for (const [name, [r, gg, b, tol]] of Object.entries(preds)) {
            if (Math.abs(d[i] - r) <= tol && Math.abs(d[i + 1] - gg) <= tol && Math.abs(d[i + 2] - b) <= tol) out[name] += 1;
        }
    }
    return out;
}"""


def pixel_counts(pg: Any, png: bytes, colors: dict[str, tuple[int, int, int, int]]) -> dict[str, int]:
    """How many pixels of a screenshot lie within ``tol`` of each (r, g, b, tol) (decoded by the browser)."""
    url = "data:image/png;base64," + base64.b64encode(png).decode()
    return pg.evaluate(PIXEL_JS, [url, {k: list(v) for k, v in colors.items()}])


SET_R = """() => {
    const label = [...document.querySelectorAll('label')].find((e) => e.textContent.trim() === 'R');
    let row = label;
    while (row && !(row.classList && row.classList.contains('mantine-Flex-root'))) row = row.parentElement;
    const input = row.querySelector('input.mantine-NumberInput-input');
    const setter = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set;
    window.__setR = (v) => { setter.call(input, String(v)); input.dispatchEvent(new Event('input', { bubbles: true })); };
    return true;
}"""
"""Defines ``window.__setR(v)``, which does what typing v into R's number box does (from inside the page)."""

SPAM = """([values, interval]) => new Promise((done) => {
    let i = 0;
    const t0 = performance.now();
    window.__sent = 0;
    const id = setInterval(() => {
        window.__setR(values[i]);
        i += 1;
        window.__sent = i;
        if (i >= values.length) { clearInterval(id); done(performance.now() - t0); }
    }, interval);
})"""
"""Sets R to each value in turn every ``interval`` ms (needs :data:`SET_R`); the milliseconds it took.

``window.__sent`` counts the values set so far."""

RECORD_SWEEPS = """() => {
    window.__sweeps = [];
    let last = null;
    const tick = () => {
        const m = window.__meta('sweep');
        if (m && m.request !== last) {
            last = m.request;
            window.__sweeps.push({ R: m.R, valid: m.valid, request: m.request, sent: window.__sent || 0 });
        }
        requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
    return true;
}"""
"""Logs every E(μ) figure the page shows into ``window.__sweeps``: its R, validity, request serial and
how many values :data:`SPAM` had set when it appeared (looked at once per animation frame)."""
