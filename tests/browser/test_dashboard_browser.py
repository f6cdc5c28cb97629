"""The dashboard in a real headless Chromium: what a user sees and does.

Run with ``pytest tests/browser`` (marked ``browser``). Each test opens its own tab
on one in-process server.
"""

from __future__ import annotations

import contextlib
import io
import json
import time
import urllib.request
from typing import Any

from redundancy_lab.app import cli, figures
from redundancy_lab.app.dashboard._model import SESSION_FORMAT, SESSION_VERSION

from .helpers import (
    RECORD_SWEEPS,
    SET_R,
    SPAM,
    click_button,
    meta,
    open_dashboard,
    open_folder,
    pixel_counts,
    set_number,
    tip_position,
    wait_meta,
)


def test_page_shows_arm_circle_and_both_plots(page: Any, dashboard: Any) -> None:
    sweep = wait_meta(page, "sweep", "m.solutions.length >= 1")  # the start-up search's solution comes just after the sweep
    assert sweep["R"] == 1.0 and sweep["C"] == 6.0 and sweep["samples"] >= 1000
    first = page.evaluate("() => document.querySelector('.js-plotly-plot').layout.meta.kind")
    assert first == "sweep"
    canvas = page.locator("canvas").first.bounding_box()
    shot = page.screenshot(clip=canvas)
    klass = sweep["solutions"][0]["class"]
    r, g, b = figures.class_rgb(klass)
    counts = pixel_counts(page, shot, {"circle": (30, 30, 30, 30), "arm": (r, g, b, 45), "joints": (60, 60, 60, 25)})
    assert counts["circle"] > 150, counts
    assert counts["arm"] > 300, counts
    assert counts["joints"] > 50, counts
    for kind, ink in (("sweep", (34, 34, 34, 40)), ("phase", (154, 160, 166, 30))):
        box = page.evaluate(
            f"() => {{ const r = window.__plot('{kind}').getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; }}"
        )
        png = page.screenshot(clip={"x": box[0], "y": box[1], "width": box[2], "height": min(box[3], 800 - box[1])})
        counts = pixel_counts(page, png, {"ink": ink})
        assert counts["ink"] > 300, (kind, counts)


def test_typing_r_updates_e_of_mu(page: Any) -> None:
    before = page.evaluate("() => JSON.stringify(window.__plot('sweep').data[0].y)")
    set_number(page, "R", 1.2)
    m = wait_meta(page, "sweep", "m.R === 1.2 && m.valid === true")
    after = page.evaluate("() => JSON.stringify(window.__plot('sweep').data[0].y)")
    assert m["samples"] >= 1000
    assert before != after
    phase = wait_meta(page, "phase", "m.R === 1.2")
    assert phase["valid"] is True


def test_search_button_gives_the_clis_mu_f(page: Any) -> None:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):  # `redundancy-lab solve --json --mu0 5`, in-process (the kernel is compiled)
        assert cli.main(["solve", "--json", "--mu0", "5"]) == 0
    expected = json.loads(out.getvalue())["mu_f"][0]
    wait_meta(page, "sweep", "m.mu0 === 0")  # the start-up search
    set_number(page, "μ₀", 5)  # runs the search at once (live); the button runs it again
    click_button(page, "Search from μ₀")
    m = wait_meta(page, "sweep", "m.mu0 === 5 && m.search_mu_f !== null && Math.abs(m.search_mu_f - 4.88) < 0.01")
    assert abs(m["search_mu_f"] - expected) < 1e-9
    page.get_by_text("μ_f = 4.88272").first.wait_for(timeout=10_000)  # the result line is its own part, sent beside the figure
    assert "4.88272" in page.get_by_text("μ_f =").first.inner_text()


def test_playback_moves_the_arm(page: Any) -> None:
    start = tip_position(page)
    click_button(page, "Play")
    time.sleep(1.5)
    moved = tip_position(page)
    time.sleep(0.5)
    moved_again = tip_position(page)
    click_button(page, "Pause")
    assert abs(moved[0] - start[0]) + abs(moved[1] - start[1]) > 0.05
    assert moved_again != moved
    # The tip stays on the task circle (R = 1 about (6, 0)).
    assert abs(((moved[0] - 6.0) ** 2 + moved[1] ** 2) ** 0.5 - 1.0) < 0.02


def test_two_tabs_stay_independent_and_closing_one_stops_its_work(page: Any, browser: Any, dashboard: Any) -> None:
    other_context = browser.new_context(viewport={"width": 1280, "height": 800})
    other = other_context.new_page()
    before = set(dashboard.sessions)
    try:
        open_dashboard(other, dashboard.url)
        set_number(page, "R", 0.8)
        wait_meta(page, "sweep", "m.R === 0.8")
        set_number(other, "C", 5.5)
        wait_meta(other, "sweep", "m.C === 5.5")
        time.sleep(0.5)
        assert meta(other, "sweep")["R"] == 1.0
        assert meta(page, "sweep")["C"] == 6.0 and meta(page, "sweep")["R"] == 0.8
        (new_id,) = set(dashboard.sessions) - before
        session = dashboard.sessions[new_id]
    finally:
        other_context.close()
    deadline = time.monotonic() + 10
    while new_id in dashboard.sessions and time.monotonic() < deadline:
        time.sleep(0.1)
    assert new_id not in dashboard.sessions
    assert session.engine.worker.closed and not session.playback.playing
    assert meta(page, "sweep")["R"] == 0.8  # the remaining tab is unaffected


def test_unreachable_circle_shows_its_message_and_the_server_keeps_serving(page: Any, dashboard: Any) -> None:
    set_number(page, "R", 3)
    m = wait_meta(page, "sweep", "m.valid === false")
    assert "leaves the workspace" in m["message"]
    assert page.get_by_text("Invalid input").first.is_visible()
    assert wait_meta(page, "phase", "m.valid === false")["valid"] is False
    with urllib.request.urlopen(dashboard.url, timeout=10) as resp:
        assert resp.status == 200
    set_number(page, "R", 1)
    assert wait_meta(page, "sweep", "m.valid === true && m.R === 1")["valid"] is True


def test_export_downloads_a_valid_session_json_that_loads_back(page: Any) -> None:
    open_folder(page, "Export")
    with page.expect_download(timeout=20_000) as info:
        click_button(page, "Session JSON")
    path = info.value.path()
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    assert doc["format"] == SESSION_FORMAT and doc["version"] == SESSION_VERSION
    assert doc["inputs"]["radius"] == 1.0 and doc["solutions"][0]["label"] == "S1"
    assert abs(doc["solutions"][0]["mu_f"][0] - (-0.0345)) < 1e-4
    assert doc["solutions"][0]["homotopy_class"] == 0 and doc["solutions"][0]["history"]
    set_number(page, "R", 1.3)
    wait_meta(page, "sweep", "m.R === 1.3")
    page.locator("input[type=file]").first.set_input_files(path)
    m = wait_meta(page, "sweep", "m.R === 1 && m.solutions.length >= 1")
    assert abs(m["solutions"][0]["mu"] - (-0.0345)) < 1e-4


def test_find_all_classes_colours_every_class(page: Any) -> None:
    click_button(page, "Find all classes (catalog)")
    m = wait_meta(page, "sweep", "m.solutions.length >= 5", timeout_ms=60_000)
    classes = sorted(s["class"] for s in m["solutions"])
    assert classes[:5] == [-2, -1, 0, 1, 2]
    colours = page.evaluate(
        "() => window.__plot('sweep').data.filter((t) => t.text && t.text.length === 1).map((t) => [t.text[0], t.marker.color])"
    )
    by_label = {s["label"]: s["class"] for s in m["solutions"]}
    for label, colour in colours:
        assert colour == figures.class_color(by_label[label])


def test_slider_spam_leaves_no_backlog(page: Any) -> None:
    page.evaluate(SET_R)
    page.evaluate(RECORD_SWEEPS)
    values = [round(0.9 + 0.01 * (i % 30), 2) for i in range(60)]
    values[-1] = 1.37
    page.evaluate(SPAM, [values, 20])  # as fast as the page takes them (goal 50/s), for about 2–8 s
    wait_meta(page, "sweep", "m.R === 1.37 && m.valid === true", timeout_ms=20_000)
    page.wait_for_timeout(1000)  # anything still queued would show up now
    shown = page.evaluate("() => window.__sweeps")
    # the newest value wins: far fewer figures than values, and once the last value was set at most the
    # figures then in flight (in the worker, on the wire) come before the last value's: a backlog would
    # replay the stale values one by one
    assert len(shown) < len(values) // 2, shown
    after = [s for s in shown if s["sent"] == len(values)]
    assert after and after[-1]["R"] == 1.37 and after[-1]["valid"] is True, shown
    stale = [s for s in after if s["R"] != 1.37]
    assert len(stale) <= 2, shown
    assert meta(page, "sweep")["R"] == 1.37  # and nothing stale replaced it afterwards


def test_loading_a_bad_session_file_says_why(page: Any, tmp_path: Any) -> None:
    bad = tmp_path / "broken.json"
    bad.write_text('{"format": "redundancy-lab-session", "version": 1, "inputs": {"radius": "big", "center": 6}}')
    open_folder(page, "Export")
    page.locator("input[type=file]").first.set_input_files(str(bad))
    page.get_by_text("inputs.radius must be a number").first.wait_for(timeout=10_000)
    assert meta(page, "sweep")["valid"] is True  # the session is untouched


def test_fiber_slider_moves_the_arm_with_the_tip_held(page: Any) -> None:
    rot = "() => { const q = window.__viserMutable.nodeRefFromName['/arm/j1'].quaternion; return [q.w, q.x, q.y, q.z]; }"
    before = page.evaluate(rot)
    set_number(page, "fiber s", -2.0)
    wait_meta(page, "sweep", "Math.abs(m.theta0[0] - 0.7854) > 0.05")
    time.sleep(0.3)
    after = page.evaluate(rot)
    tip = tip_position(page)
    assert max(abs(a - b) for a, b in zip(before, after, strict=True)) > 0.01
    assert abs(tip[0] - 5.0) < 1e-6 and abs(tip[1]) < 1e-6


def test_optimal_start_preset_moves_to_the_truly_periodic_optimum(page: Any, dashboard: Any) -> None:
    click_button(page, "optimal")
    m = wait_meta(page, "sweep", "Math.abs(m.theta0[0] - 0.8297) < 1e-3 && m.solutions.length >= 1", timeout_ms=60_000)
    assert abs(m["theta0"][1] - (-0.9396)) < 1e-3
    session = next(s for s in dashboard.sessions.values() if s.engine.state.inputs.start.mode == "fiber")
    best = session.engine.state.solution(session.engine.state.selected)
    assert best is not None and best.solution.homotopy_class.value == 0 and best.result.shot.solution.velocity_mismatch < 1e-6


def test_phase_portrait_shows_direction_winding_and_the_count(page: Any) -> None:
    m = wait_meta(page, "phase", "m.labels && Object.keys(m.labels).length >= 1")
    label, text = next(iter(m["labels"].items()))
    assert m["arrows"][label] >= 3 and "class" in text
    # plotly draws the annotations after the figure's data, and playback redraws the figure: wait for
    # one drawn state (read in one go) that has every arrow, the winding label and the stretched mark
    drawn = page.wait_for_function(
        "([n, label]) => { const p = window.__plot('phase');"
        " const texts = [...p.querySelectorAll('.annotation-text')].map((e) => e.textContent);"
        " const arrows = p.querySelectorAll('.annotation-arrow-g path').length;"
        " const ok = arrows >= n && texts.some((t) => t.includes('class') && t.includes(label))"
        " && texts.includes('stretched');"
        " return ok ? { texts, arrows } : null; }",
        arg=[m["arrows"][label], label],
        timeout=15_000,
    ).json_value()
    assert any("class" in t and label in t for t in drawn["texts"]), drawn
    assert any(t == "stretched" for t in drawn["texts"]), drawn
    assert drawn["arrows"] >= m["arrows"][label], drawn
    page.get_by_text("count the winding", exact=True).first.click()
    w = wait_meta(page, "winding", f"m.ends && m.ends[{json.dumps(label)}] !== undefined")
    sweep = meta(page, "sweep")
    assert sweep is not None
    klass = next(s["class"] for s in sweep["solutions"] if s["label"] == label)
    assert klass is not None and round(w["ends"][label]) == klass


def test_no_mode_bar_over_titles_subscripts_rendered_and_failure_detail_folded(page: Any) -> None:
    wait_meta(page, "sweep", "m.solutions.length >= 1")
    boxes = page.evaluate(
        "() => [...document.querySelectorAll('.js-plotly-plot')].filter((e) => e.offsetParent !== null).map((e) => {"
        " const bar = e.querySelector('.modebar'), title = e.querySelector('.gtitle');"
        " const b = bar && bar.getBoundingClientRect(), t = title && title.getBoundingClientRect();"
        " const visible = !!(b && b.width > 0 && b.height > 0 && getComputedStyle(bar).display !== 'none');"
        " return { kind: e.layout.meta.kind, visible, overlap: !!(visible && t && b.left < t.right && t.left < b.right"
        "   && b.top < t.bottom && t.top < b.bottom) }; })"
    )
    assert len(boxes) >= 2 and not any(b["overlap"] for b in boxes), boxes
    page.get_by_text("Search history", exact=True).first.click()
    wait_meta(page, "history", "m.valid === true")
    texts = page.evaluate("() => [...window.__plot('history').querySelectorAll('text')].map((t) => t.textContent).join(' ')")
    assert "_" not in texts and "H\u200bk\u200b" in texts, texts  # no literal underscore; k drawn as a subscript
    shifted = page.evaluate(
        "() => [...window.__plot('history').querySelectorAll('.ytitle tspan')].filter((t) => t.getAttribute('dy')).length"
    )
    assert shifted >= 1  # the subscript is a shifted tspan
    set_number(page, "R", 3)
    wait_meta(page, "sweep", "m.valid === false")
    page.get_by_text("smaller radius R").first.wait_for(timeout=10_000)
    detail = page.locator("details").filter(has_text="leaves the workspace").first
    assert detail.count() == 1 and not detail.evaluate("(d) => d.open")
    m = meta(page, "sweep")
    assert m is not None and "leaves the workspace" in m["message"]  # the figure says it in plain words, detail on hover
    note = page.evaluate("() => window.__plot('sweep').layout.annotations[0]")
    assert "smaller radius" in note["text"] and "leaves the workspace" in note["hovertext"]


def test_every_legend_entry_lies_inside_its_figure(page: Any) -> None:
    click_button(page, "Find all classes (catalog)")
    wait_meta(page, "sweep", "m.solutions.length >= 5", timeout_ms=60_000)
    page.get_by_text("count the winding", exact=True).first.click()
    wait_meta(page, "winding", "m.ends && Object.keys(m.ends).length >= 5")  # a redraw may show it without ends
    time.sleep(0.5)
    out = page.evaluate(
        "() => [...document.querySelectorAll('.js-plotly-plot')].filter((e) => e.offsetParent !== null).map((e) => {"
        " const f = e.getBoundingClientRect();"
        " const bad = [...e.querySelectorAll('.legendtext')].map((t) => [t.textContent, t.getBoundingClientRect()])"
        "   .filter(([, b]) => b.left < f.left - 1 || b.right > f.right + 1 || b.top < f.top - 1 || b.bottom > f.bottom + 1)"
        "   .map(([t]) => t);"
        " return { kind: e.layout.meta.kind, entries: e.querySelectorAll('.legendtext').length, bad }; })"
    )
    kinds = {o["kind"] for o in out}
    assert {"sweep", "phase", "winding"} <= kinds, out
    assert all(o["entries"] >= 1 and not o["bad"] for o in out), out
