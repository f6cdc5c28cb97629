"""The task chooser in a real headless Chromium: an ellipse chosen in the dropdown, a csv path uploaded.

Run with ``pytest tests/browser -k task_browser`` (marked ``browser``). The seconds from
choosing a family to its E(μ) in the page are printed (``-s``), never asserted.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from redundancy_lab.core import Task

from .helpers import set_number, wait_meta
from .test_four_link_browser import choose

PATH_JS = """() => {
    const m = window.__viserMutable.nodeRefFromName['/task/circle'];
    const s = window.__viserMutable.nodeRefFromName['/task/start'];
    if (!m || !s) return null;
    let g = null;
    m.traverse((o) => { if (!g && o.geometry) g = o.geometry; });
    if (!g) return null;
    const a = g.attributes.position.array;
    const out = [];
    for (let i = 0; i + 5 < a.length; i += 6) out.push([(a[i] + a[i + 3]) / 2, (a[i + 1] + a[i + 4]) / 2]);
    return {path: out, start: [s.position.x, s.position.y]};
}"""
"""The task path drawn in the scene (the ribbon's centre line) and its start marker."""
CRITICAL_JS = """() => { const nodes = window.__viserMutable.nodeRefFromName;
    return !!nodes['/critical'] && ['/critical_label0', '/critical_label1', '/critical_label2'].every((n) => n in nodes)
        && !('/critical_label3' in nodes); }"""
"""The critical-radii circles 3.5, 2.5 and 1.5 of the paper's arm are in the scene, each with its label."""


def _session(dashboard: Any) -> Any:
    return max(dashboard.sessions.values(), key=lambda s: s.client.client_id)


def test_choosing_an_ellipse_updates_e_mu_and_draws_its_path_in_the_scene(page: Any, dashboard: Any) -> None:
    page.wait_for_function(CRITICAL_JS, timeout=10_000)  # the critical radii about the base, labelled
    files = page.locator("input[type=file]").count()
    tic = time.monotonic()
    set_number(page, "R", 1.1)  # the baseline of the same run: R typed to its E(μ)
    wait_meta(page, "sweep", "m.valid && m.R === 1.1", timeout_ms=60_000)
    baseline = time.monotonic() - tic
    page.wait_for_timeout(1500)  # the followed solutions settle
    tic = time.monotonic()
    choose(page, "task", "ellipse")
    m = wait_meta(page, "sweep", "m.valid && m.task && m.task.startsWith('ellipse:')", timeout_ms=60_000)
    elapsed = time.monotonic() - tic
    print(f"\nchoosing the ellipse → its E(μ) in the page: {elapsed:.2f} s; R typed → E(μ): {baseline:.2f} s")
    task = Task.from_spec(m["task"])
    assert task.family == "ellipse"
    assert page.locator("input[type=file]").count() == files  # the csv upload stays hidden (and out of the page)
    wait_meta(page, "phase", "m.valid && m.task.startsWith('ellipse:')", timeout_ms=60_000)
    page.wait_for_function(
        "([x, y]) => { const s = window.__viserMutable.nodeRefFromName['/task/start'];"
        " return s && Math.abs(s.position.x - x) < 1e-4 && Math.abs(s.position.y - y) < 1e-4; }",
        arg=[float(v) for v in task.start_point],
        timeout=30_000,
    )
    drawn = page.evaluate(PATH_JS)
    pts = np.asarray(drawn["path"])
    exact = task.position(np.linspace(0.0, 1.0, len(pts)))
    assert float(np.max(np.linalg.norm(pts - exact, axis=1))) < 1e-4  # the scene draws x(t) of the ellipse
    assert _session(dashboard).engine.state.problem.task.spec() == m["task"]


def test_a_csv_path_uploads_through_the_real_file_input(page: Any, dashboard: Any, tmp_path: Path) -> None:
    files = page.locator("input[type=file]").count()
    choose(page, "task", "csv file")
    page.wait_for_function(f"() => document.querySelectorAll('input[type=file]').length === {files + 1}", timeout=10_000)
    page.wait_for_function("() => document.body.innerText.includes('no path file uploaded yet')", timeout=30_000)
    bad = tmp_path / "open.csv"
    bad.write_text("x,y\n" + "\n".join(f"{5 + math.cos(a)!r},{math.sin(a)!r}" for a in np.linspace(0.0, 6.0, 40).tolist()))
    page.locator("input[type=file]").first.set_input_files(str(bad))
    page.wait_for_function("() => document.body.innerText.includes('does not close')", timeout=30_000)
    good = tmp_path / "ellipse.csv"
    ellipse = Task.ellipse(5.5, 0.0, 1.2, 0.6)
    pts = ellipse.path(np.linspace(0.0, 1.0, 129))
    good.write_text("x,y\n" + "\n".join(f"{float(x)!r},{float(y)!r}" for x, y in pts))
    page.locator("input[type=file]").first.set_input_files(str(good))
    m = wait_meta(page, "sweep", "m.valid && m.task === 'csv:ellipse.csv'", timeout_ms=60_000)
    assert m["task"] == "csv:ellipse.csv"
    page.wait_for_function("() => document.body.innerText.includes('fitted by 1 harmonic')", timeout=30_000)
    task = _session(dashboard).engine.state.problem.task
    t = np.linspace(0.0, 1.0, 40)
    assert task.family == "csv" and float(np.max(np.abs(task.position(t) - ellipse.position(t)))) < 1e-9


def test_a_path_across_a_critical_radius_shows_a_dash_and_its_reason_in_the_solutions_table(page: Any, dashboard: Any) -> None:
    choose(page, "task", "ellipse")
    wait_meta(page, "sweep", "m.valid && m.task && m.task.startsWith('ellipse:')", timeout_ms=60_000)
    boxes = page.locator(
        "xpath=//label[normalize-space()='CX']/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
        "//input[contains(@class,'mantine-NumberInput-input')]"
    )
    box = next(boxes.nth(i) for i in range(boxes.count()) if boxes.nth(i).is_visible())  # the ellipse's CX
    box.fill("4.6")  # |x(t)| now dips to 3.4, below the critical radius 3.5
    box.press("Enter")
    wait_meta(page, "sweep", "m.valid && m.task && m.task.startsWith('ellipse:4.6,')", timeout_ms=60_000)
    cell = page.locator("td abbr[title^='the path crosses the critical radius 3.5 at t = ']").first
    cell.wait_for(timeout=120_000)
    assert cell.inner_text().startswith("crosses the critical radius 3.5 at t = ")
    row = cell.locator("xpath=ancestor::td[1]").inner_text()
    assert row.startswith("— (") and "?" not in row  # as the CLI writes a missing class
    page.wait_for_function("() => document.body.innerText.includes('— no homotopy class: the path crosses')", timeout=30_000)
