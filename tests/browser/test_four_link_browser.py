"""A 4-link arm in a real headless Chromium: the μ-plane heat map, the ranked table, playback, export.

Run with ``pytest tests/browser -k four_link`` (marked ``browser``).
"""

from __future__ import annotations

import json
import time
from typing import Any

from .helpers import click_button, open_folder, tip_position, wait_meta


def choose(pg: Any, label: str, option: str) -> None:
    """Pick ``option`` in the dropdown labelled ``label`` (a Mantine select: open it, click the option)."""
    text = json.dumps(label, ensure_ascii=False)
    box = pg.locator(
        f"xpath=//label[normalize-space()={text}]/ancestor::div[contains(@class,'mantine-Flex-root')][1]//input"
    ).first
    box.click()
    pg.get_by_role("option", name=option, exact=True).first.click()


TABLE_JS = """() => {
    const t = [...document.querySelectorAll('table')].find((e) => e.innerText.includes('μ_f = (μ₁, μ₂)'));
    if (!t) return null;
    return [...t.querySelectorAll('tbody tr')].map((r) => [...r.querySelectorAll('td')].map((c) => c.innerText.trim()));
}"""


def test_four_links_heat_map_ranked_table_select_play_export(page: Any, dashboard: Any) -> None:
    choose(page, "links", "4")
    m = wait_meta(page, "plane", "m.coarse === false && m.roots.length > 3", timeout_ms=60_000)
    assert m["valid"] and m["lengths"] == [3.0, 2.5, 2.0, 1.0] and m["samples"] == [51, 51]
    drawn = page.evaluate(
        "() => { const p = window.__plot('plane'); return { heat: p.data.filter((t) => t.type === 'heatmap').length,"
        " roots: p.data.filter((t) => t.text && t.text.length === 1).length,"
        " image: p.querySelectorAll('.hm image').length }; }"
    )
    assert drawn["heat"] == 1 and drawn["image"] == 1 and drawn["roots"] == len(m["roots"])  # the heat map is drawn
    ranks = [q["rank"] for q in m["roots"]]
    assert ranks == sorted(ranks) and ranks[0] == 1
    loops = wait_meta(page, "loops", "m.valid === true")
    assert loops["pairs"] == [["theta3", "theta2"], ["theta4", "theta3"]]
    page.wait_for_function(f"() => {{ const t = ({TABLE_JS})(); return t && t.length > 3; }}", timeout=20_000)
    rows = page.evaluate(TABLE_JS)
    assert [int(r[0]) for r in rows] == list(range(1, len(rows) + 1))
    rs = [float(r[3]) for r in rows]
    assert rs == sorted(rs)  # ranked by r
    # select the second root
    second = rows[1][1].lstrip("▶").strip()
    option = second  # the dropdown entries start with the label ("S3: μ_f=(…), r=…")
    box = page.locator(
        "xpath=//label[normalize-space()='show']/ancestor::div[contains(@class,'mantine-Flex-root')][1]//input"
    ).first
    box.click()
    page.get_by_role("option").filter(has_text=f"{option}:").first.click()
    assert wait_meta(page, "plane", f"m.selected === {json.dumps(second)}")["selected"] == second
    wait_meta(page, "loops", f"m.selected === {json.dumps(second)}")
    session = next(s for s in dashboard.sessions.values() if s.engine.state.selected == second)
    assert session.engine.state.problem.arm.n == 4
    # play it: the tip runs round the task circle
    start = tip_position(page)
    click_button(page, "Play")
    time.sleep(1.5)
    moved = tip_position(page)
    click_button(page, "Pause")
    assert abs(moved[0] - start[0]) + abs(moved[1] - start[1]) > 0.05
    assert abs(((moved[0] - 6.0) ** 2 + moved[1] ** 2) ** 0.5 - 1.0) < 0.02
    wait_meta(page, "loops", "m.point !== null && m.time !== null")
    # export it
    open_folder(page, "Export")
    with page.expect_download(timeout=20_000) as info:
        click_button(page, "Session JSON")
    with open(info.value.path(), encoding="utf-8") as fh:
        doc = json.load(fh)
    assert doc["inputs"]["lengths"] == [3.0, 2.5, 2.0, 1.0] and doc["selected"] == second
    assert len(doc["search"]["mu0"]) == 2 and all(len(s["mu_f"]) == 2 for s in doc["solutions"])
    with page.expect_download(timeout=20_000) as info:
        click_button(page, "Sweep CSV")
    with open(info.value.path(), encoding="utf-8") as fh:
        lines = fh.read().splitlines()
    assert lines[0] == "mu1,mu2,E,r" and len(lines) == 1 + 51 * 51
    with page.expect_download(timeout=20_000) as info:
        click_button(page, "Trajectories CSV")
    with open(info.value.path(), encoding="utf-8") as fh:
        header = fh.readline().replace('"', "").strip()
    assert header.endswith("theta1,theta2,theta3,theta4") and "mu_f2" in header
