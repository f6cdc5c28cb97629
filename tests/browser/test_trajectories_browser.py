"""The tab "Joint trajectories" in a real headless Chromium: Figs. 3, 5, 6 and the stroboscope (Fig. 7).

Run with ``pytest tests/browser -k trajectories`` (marked ``browser``).
"""

from __future__ import annotations

import csv
import time
from typing import Any

from .helpers import click_button, open_folder, set_number, wait_meta

COUNT = """(kind) => { const p = window.__plot(kind); const out = {};
    for (const t of p.data) { if (!t.meta || !t.meta.quantity) continue;
        const key = (t.meta.solution || '') + '/' + t.meta.quantity; out[key] = (out[key] || 0) + 1; }
    return { counts: out, drawn: p.querySelectorAll('.scatterlayer .trace').length, traces: p.data.length }; }"""
"""Traces of a figure in the page by (solution, quantity), and how many trace groups plotly drew."""
MARKER_JS = """() => { const p = window.__plot('trajectories'); if (!p || !p._fullLayout) return null;
    const fl = p._fullLayout, lines = (fl.shapes || []).filter((s) => s.name === 'time marker');
    const ax = (s) => fl[s.xref === 'x' ? 'xaxis' : 'xaxis' + s.xref.slice(1)], left = p.getBoundingClientRect().left;
    const drawn = [...p.querySelectorAll('.shapelayer path')].map((e) => e.getBoundingClientRect())
        .filter((r) => r.width < 4 && r.height > 20).map((r) => r.left + r.width / 2 - left);
    const px = lines.map((s) => ax(s).l2p(s.x0) + ax(s)._offset);
    return { time: p.layout.meta.time, x: lines.map((s) => s.x0), px, drawn }; }"""
"""The time marker in the page: its t, its lines' x (data, and pixels from the plot's left), the thin vertical paths drawn."""


def _session(dashboard: Any) -> Any:
    return dashboard.sessions[max(dashboard.sessions)]  # the newest tab: this test's


def _open_tab(page: Any) -> None:
    page.get_by_role("tab", name="Joint trajectories").first.click()


def test_the_tab_draws_theta_theta_dot_and_p_of_both_solutions_and_the_arm_poses(page: Any, dashboard: Any) -> None:
    set_number(page, "μ₀", 5)  # solution B (class −1) beside the start-up search's A
    wait_meta(page, "sweep", "m.solutions.length >= 2 && m.mu0 === 5")
    session = _session(dashboard)
    state = session.engine.state
    a = next(f for f in state.solutions if f.solution.homotopy_class.value == 0)
    b = next(f for f in state.solutions if f.solution.homotopy_class.value == -1)
    session.engine.select(b.label)
    session.engine.set_compare(a.label)
    _open_tab(page)
    m = wait_meta(page, "trajectories", "m.valid === true && m.solutions.length === 2")
    assert [s["label"] for s in m["solutions"]] == [b.label, a.label]
    n = len(a.theta[0])
    page.wait_for_function("() => window.__plot('trajectories').querySelectorAll('.scatterlayer .trace').length >= 18")
    got = page.evaluate(COUNT, "trajectories")
    for label in (a.label, b.label):
        counts = {k.split("/", 1)[1]: v for k, v in got["counts"].items() if k.startswith(label + "/")}
        assert counts == {"theta": n, "theta_dot": n, "p": 1, "p_motion": 1, "p_potential": 1}, got
    assert got["drawn"] == got["traces"] == 2 * (2 * n + 3)  # plotly drew every trace
    for s in m["solutions"]:  # ∫p dt of the drawn p is the solution's r
        r = (a if s["label"] == a.label else b).result.shot.solution.r
        assert abs(s["r_trapezoid"] - r) < 1e-4 * r
    strobe = wait_meta(page, "stroboscope", "m.valid === true && Object.keys(m.poses).length === 2")
    assert strobe["poses"] == {a.label: 12, b.label: 12}
    page.wait_for_function("() => window.__plot('stroboscope').querySelectorAll('.scatterlayer .trace').length >= 24")
    got = page.evaluate(COUNT, "stroboscope")
    assert got["counts"][f"{a.label}/pose"] == 12 and got["counts"][f"{b.label}/pose"] == 12, got
    assert got["counts"][f"{b.label}/tip_path"] == 1 and got["counts"]["/base"] == 1
    assert got["drawn"] == got["traces"]
    page.get_by_text("stroboscope: also the compared solution", exact=True).first.click()
    strobe = wait_meta(page, "stroboscope", f"Object.keys(m.poses).length === 1 && m.poses['{b.label}'] === 12")
    session.engine.select(a.label)  # the selection moves: both figures follow
    wait_meta(page, "trajectories", f"m.solutions[0].label === '{a.label}'")
    wait_meta(page, "stroboscope", f"m.poses['{a.label}'] === 12")


def test_the_time_marker_follows_the_t_slider_and_playback(page: Any, dashboard: Any) -> None:
    wait_meta(page, "sweep", "m.solutions.length >= 1")
    _open_tab(page)
    wait_meta(page, "trajectories", "m.valid === true && m.solutions.length === 1 && m.time !== undefined")
    set_number(page, "t", 0.6)  # the Playback folder's t slider
    wait_meta(page, "trajectories", "m.time === 0.6")
    page.wait_for_function(f"() => {{ const m = ({MARKER_JS})(); return m && m.drawn.length >= 3; }}")
    got = page.evaluate(MARKER_JS)
    assert got["x"] == [0.6, 0.6, 0.6]  # one line per row (θ, θ̇, p)
    assert max(got["px"]) - min(got["px"]) < 0.5  # the rows share the time axis
    assert all(abs(d - got["px"][0]) < 2.0 for d in got["drawn"][:3]), got  # drawn where t = 0.6 is
    set_number(page, "t", 0.25)
    wait_meta(page, "trajectories", "m.time === 0.25")
    before = page.evaluate(MARKER_JS)
    assert before["px"][0] < got["px"][0] - 20  # it moved left with t
    click_button(page, "Play")
    seen = set()
    tic = time.monotonic()
    while (time.monotonic() - tic < 2.5 or len(seen) < 4) and time.monotonic() - tic < 30.0:  # slow machines: longer
        seen.add(page.evaluate("() => window.__meta('trajectories').time"))
        time.sleep(0.05)
    click_button(page, "Pause")
    assert len(seen) >= 4, seen  # the marker moves while playing
    session = _session(dashboard)
    deadline = time.monotonic() + 10.0
    while session.playback.playing and time.monotonic() < deadline:  # the click reaches the server asynchronously
        time.sleep(0.02)
    assert not session.playback.playing, "Pause did not stop the playback"
    wait_meta(page, "trajectories", f"Math.abs(m.time - {session.playback.time}) < 1e-9", 5_000)  # and stops where t stopped


def test_the_exports_download_csvs_of_numbers_with_a_header(page: Any, dashboard: Any) -> None:
    wait_meta(page, "sweep", "m.solutions.length >= 1")
    _open_tab(page)
    wait_meta(page, "trajectories", "m.valid === true && m.solutions.length === 1")
    session = _session(dashboard)
    sel = session.engine.state.solution(session.engine.state.selected)
    open_folder(page, "Export")
    with page.expect_download(timeout=20_000) as info:
        click_button(page, "Joint trajectories CSV")
    download = info.value
    assert download.suggested_filename == f"joint_trajectories_{sel.label}.csv"
    with open(download.path(), encoding="utf-8", newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    assert header[:4] == ["label", "homotopy_class", "mu_f", "t"] and header[-3:] == ["p", "p_motion", "p_potential"]
    assert all(not _is_number(h) for h in header)
    assert len(rows) - 1 == len(sel.t)
    numbers = [[float(c) for c in r[1:]] for r in rows[1:]]  # every cell after the label parses
    assert all(len(r) == len(header) - 1 for r in numbers)
    assert abs(numbers[-1][2] - numbers[0][2] - 1.0) < 1e-12  # t runs over one period
    assert all(abs(r[-3] - r[-2] - r[-1]) < 1e-9 for r in numbers)  # p = its two parts
    time.sleep(0.2)
    with page.expect_download(timeout=20_000) as info:
        click_button(page, "Stroboscope CSV")
    download = info.value
    assert download.suggested_filename == f"stroboscope_{sel.label}.csv"
    with open(download.path(), encoding="utf-8", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:4] == ["label", "homotopy_class", "pose", "t"] and rows[0][-2:] == ["tip_x", "tip_y"]
    assert len(rows) == 1 + 12
    assert all(float(c) == float(c) for r in rows[1:] for c in r[1:])


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
