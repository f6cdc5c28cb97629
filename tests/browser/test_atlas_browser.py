"""The dashboard's Atlas tab in a real headless Chromium: open it, see the map, choose a point, go there.

Run with ``pytest tests/browser -k atlas``. The tab shows the bundled atlas of Task 1's
neighbourhood (read from its JSON form).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from redundancy_lab.app.dashboard._atlas_tab import TASK_COLOR

from .conftest import VIEWPORT
from .helpers import click_button, number_box, open_dashboard, pixel_counts, set_number, wait_meta

TRACE_KINDS = "() => window.__plot('atlas-count').data.map((t) => (t.meta && t.meta.kind) || t.type)"


def _open_atlas_tab(page: Any) -> dict[str, Any]:
    page.get_by_role("tab", name="Atlas").click()
    return wait_meta(page, "atlas-count", "m.task[0] === 1 && m.task[1] === 6 && m.points === 30")


def _star_pixels(page: Any) -> int:
    box = page.evaluate(
        "() => { const r = window.__plot('atlas-count').getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; }"
    )
    png = page.screenshot(clip={"x": box[0], "y": box[1], "width": box[2], "height": min(box[3], 800 - box[1])})
    h = TASK_COLOR.lstrip("#")
    return pixel_counts(page, png, {"star": (int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16), 30)})["star"]


def test_atlas_tab_shows_the_heat_map_and_goes_to_a_chosen_point(page: Any) -> None:
    m = _open_atlas_tab(page)
    assert m["chosen"] == [1, 6] and m["differences"] == [] and m["folds"] == 0
    kinds = page.evaluate(TRACE_KINDS)
    assert kinds[0] == "heatmap" and "task" in kinds and "chosen" in kinds
    assert kinds.count("folds") == m["folds"]  # one white fold trace per class with folds (the bundled grid has none)
    assert page.evaluate("() => window.__plot('atlas-count').querySelectorAll('.heatmaplayer image').length") >= 1
    assert _star_pixels(page) > 40  # the current task's orange star is drawn

    set_number(page, "atlas R", 1.27)  # snaps to the grid: 1.25
    set_number(page, "atlas C", 5.4)  # 5.5
    wait_meta(page, "atlas-count", "m.chosen[0] === 1.25 && m.chosen[1] === 5.5")
    assert number_box(page, "atlas R").input_value() == "1.25"
    click_button(page, "Go to (R, C)")
    wait_meta(page, "atlas-count", "m.task[0] === 1.25 && m.task[1] === 5.5", 60_000)  # the star follows the task

    page.get_by_role("tab", name="Fig. 2 · Fig. 4").click()
    sweep = wait_meta(page, "sweep", "m.R === 1.25 && m.C === 5.5 && m.valid === true", 120_000)
    assert sweep["samples"] >= 1000
    assert number_box(page, "R").input_value() == "1.25" and number_box(page, "C").input_value() == "5.5"


def test_atlas_tab_refuses_a_point_outside_the_workspace(page: Any) -> None:
    _open_atlas_tab(page)
    set_number(page, "atlas R", 1.5)
    set_number(page, "atlas C", 7)
    wait_meta(page, "atlas-count", "m.chosen[0] === 1.5 && m.chosen[1] === 7")
    click_button(page, "Go to (R, C)")
    page.get_by_text("outside the workspace").first.wait_for(timeout=20_000)
    assert "Not moved" in page.get_by_text("outside the workspace").first.inner_text()
    assert wait_meta(page, "atlas-count", "true")["task"] == [1, 6]


# ----------------------------------------------------------------------------- a user's dataset with a fold

FOLD_DATA = Path(__file__).resolve().parents[1] / "data" / "atlas_fold.parquet"
"""A 1 × 2 atlas with one located fold of class 0 at C = 4.98170 (R = 1.716), made by
``redundancy-lab atlas --links 2.21,2.87,2.14 --masses 0.24,1.71,0.38 --cost kinetic
--start theta1:-0.735 --elbow down --radius 1.716 --center 4.95:5.0:2 --workers 1 --chunk 2
--dataset tests/data/atlas_fold.parquet`` (tests/test_atlas_figures.py recomputes it)."""


@pytest.fixture(scope="module")
def fold_dashboard() -> Iterator[Any]:
    """A second dashboard, started as ``redundancy-lab dashboard --atlas tests/data/atlas_fold.parquet`` does."""
    pytest.importorskip("pyarrow")
    from redundancy_lab.app.dashboard import WARMUP, start

    dash = start(host="127.0.0.1", port=0, atlas=FOLD_DATA)
    assert WARMUP.wait(120)
    yield dash
    dash.stop()


def test_a_users_atlas_draws_its_fold_curve_and_says_what_differs(browser: Any, fold_dashboard: Any) -> None:
    context = browser.new_context(viewport=VIEWPORT)
    try:
        pg = context.new_page()
        open_dashboard(pg, fold_dashboard.url)
        _open_atlas_tab(pg)
        pg.get_by_role("combobox", name="atlas", exact=True).click()  # the dataset chooser
        pg.get_by_role("option", name=str(FOLD_DATA), exact=True).click()
        m = wait_meta(pg, "atlas-count", f"m.dataset === {json.dumps(str(FOLD_DATA))} && m.points === 2")
        assert m["folds"] == 1 and any("cost velocity here, kinetic in the atlas" in d for d in m["differences"])
        kinds = pg.evaluate(TRACE_KINDS)
        assert kinds.count("folds") == 1 and "task" in kinds and "chosen" in kinds
        fold = pg.evaluate("() => window.__plot('atlas-count').data.find((t) => t.meta && t.meta.kind === 'folds')")
        assert fold["y"][0] == 1.716 and abs(fold["x"][0] - 4.9817033) < 2e-6
        assert "fold of class 0" in fold["text"][0]
        pg.get_by_text("Differs from this session").first.wait_for(timeout=20_000)
        assert pg.get_by_role("button", name="Use the atlas's arm, cost and start").first.is_visible()
    finally:
        context.close()
