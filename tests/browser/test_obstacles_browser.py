"""Obstacle discs in a real headless Chromium: add a disc, see the red links and the shading, move it, delete it.

The disc is moved by its x/y boxes (as a user types them), by the client's own gizmo
message path and by the mouse on the gizmo's x arrow (see :mod:`tests.browser.obstacles_js`).
"""

from __future__ import annotations

import time
from typing import Any

from .helpers import click_button, meta, number_box, open_folder, pixel_counts, set_number, wait_meta
from .obstacles_js import DRAG_JS, choose, node_exists, node_visible, pointer_drag_x

RED = (255, 0, 0, 40)
"""The red of the link parts inside a disc (on screen)."""
SHADE = (243, 195, 195, 12)
"""The phase portrait's shading, rgba(214, 39, 40, 0.28) on white."""


def _canvas_counts(page: Any, colors: dict[str, tuple[int, int, int, int]]) -> dict[str, int]:
    box = page.locator("canvas").first.bounding_box()
    return pixel_counts(page, page.screenshot(clip=box), colors)


def _phase_counts(page: Any, colors: dict[str, tuple[int, int, int, int]]) -> dict[str, int]:
    b = page.evaluate("() => { const r = window.__plot('phase').getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; }")
    png = page.screenshot(clip={"x": b[0], "y": b[1], "width": b[2], "height": min(b[3], 800 - b[1])})
    return pixel_counts(page, png, colors)


def test_a_disc_turns_links_red_shades_the_portrait_moves_e_of_mu_and_is_deleted(page: Any, dashboard: Any) -> None:
    wait_meta(page, "sweep", "m.solutions.length >= 1")
    assert _canvas_counts(page, {"red": RED})["red"] < 20
    assert meta(page, "phase")["obstacle_shaded"] is None
    choose(page, "potential", "obstacles")
    set_number(page, "ρ", 2)
    open_folder(page, "Obstacles (discs)")
    click_button(page, "Add disc")
    wait_meta(page, "sweep", "m.valid === true && m.obstacles.length === 1 && m.rho === 2 && m.potential === 'obstacles'")
    assert node_exists(page, "/obstacles/disc0/disc")
    # over link 1 of the start configuration θ(t₀) = (π/4, …): the panel says so, the link turns red
    set_number(page, "disc x", 1)
    set_number(page, "disc y", 1)
    m = wait_meta(
        page, "sweep", "m.valid === true && m.obstacles.length === 1 && m.obstacles[0][0] === 1 && m.obstacles[0][1] === 1"
    )
    assert m["obstacles"][0][2] == 0.5 and m["samples"] >= 1000
    page.get_by_text("Disc 1 covers the start configuration").first.wait_for(timeout=20_000)
    page.wait_for_function(
        "() => { const n = window.__viserMutable.nodeRefFromName['/obstacles/arm_inside']; return !!(n && n.visible); }",
        timeout=20_000,
    )
    time.sleep(0.5)
    assert _canvas_counts(page, {"red": RED})["red"] > 100
    phase = wait_meta(page, "phase", "m.obstacle_shaded > 0")
    assert phase["obstacle_grid"] == 121
    assert _phase_counts(page, {"shade": SHADE})["shade"] > 300
    before = page.evaluate("() => JSON.stringify(window.__plot('sweep').data[0].y)")
    # drag the disc (the gizmo's messages) off the arm: E(μ) changes, the boxes follow
    page.evaluate(DRAG_JS)
    owner = page.evaluate("() => window.__dragDisc('/obstacles/disc0', 'start', 0, 0)")
    assert owner not in (None, "")  # a tab's own scene node
    for k in range(1, 6):
        page.evaluate(f"() => window.__dragDisc('/obstacles/disc0', 'update', {1 + 0.5 * k}, {1 - 0.6 * k})")
        time.sleep(0.05)
    page.evaluate("() => window.__dragDisc('/obstacles/disc0', 'end', 0, 0)")
    wait_meta(
        page,
        "sweep",
        "m.valid === true && m.obstacles[0][0] === 3.5 && Math.abs(m.obstacles[0][1] + 2) < 1e-9 && m.samples >= 1000",
        60_000,
    )
    after = page.evaluate("() => JSON.stringify(window.__plot('sweep').data[0].y)")
    assert before != after
    assert float(number_box(page, "disc x").input_value()) == 3.5  # the boxes follow the dragged disc
    # the solutions are followed to the moved disc (after its sweep)
    wait_meta(page, "sweep", "m.obstacles[0][0] === 3.5 && m.solutions.length >= 1", 60_000)
    wait_meta(page, "phase", "m.obstacles[0][0] === 3.5")
    # delete it: no red, no shading, no disc
    click_button(page, "Delete disc")
    wait_meta(page, "sweep", "m.valid === true && m.obstacles.length === 0")
    page.get_by_text("Potential obstacles but no disc yet").first.wait_for(timeout=20_000)
    wait_meta(page, "phase", "m.obstacle_shaded === null")
    page.wait_for_function("() => !window.__viserMutable.nodeRefFromName['/obstacles/disc0']", timeout=20_000)
    assert not node_visible(page, "/obstacles/arm_inside")
    assert _canvas_counts(page, {"red": RED})["red"] < 20


def test_dragging_the_gizmo_with_the_mouse_moves_the_disc_along_x_and_e_of_mu_follows(page: Any, dashboard: Any) -> None:
    choose(page, "potential", "obstacles")
    set_number(page, "ρ", 1)
    open_folder(page, "Obstacles (discs)")
    click_button(page, "Add disc")
    wait_meta(page, "sweep", "m.valid === true && m.obstacles.length === 1 && m.obstacles[0][0] === 4.5 && m.samples >= 1000")
    page.wait_for_function("() => !!window.__viserMutable.nodeRefFromName['/obstacles/disc0']", timeout=20_000)
    time.sleep(1.0)  # the gizmo is drawn
    before = page.evaluate("() => JSON.stringify(window.__plot('sweep').data[0].y)")
    pointer_drag_x(page, "/obstacles/disc0", 60)
    m = wait_meta(page, "sweep", "m.valid === true && m.obstacles[0][0] > 4.6 && m.samples >= 1000", 60_000)
    x, y, r = m["obstacles"][0]
    assert abs(y + 1.5) < 1e-9 and r == 0.5  # only x moved: the gizmo is held to its arrow and the plane
    assert page.evaluate("() => JSON.stringify(window.__plot('sweep').data[0].y)") != before
    assert abs(float(number_box(page, "disc x").input_value()) - x) <= 0.005 + 1e-9  # shown to its step, 0.01


def test_a_bad_disc_radius_gives_its_message_and_the_page_recovers(page: Any) -> None:
    open_folder(page, "Obstacles (discs)")
    click_button(page, "Add disc")
    wait_meta(page, "phase", "m.obstacle_shaded !== null")
    set_number(page, "disc radius", 9)
    m = wait_meta(page, "sweep", "m.valid === false")
    assert "disc 1: radius = 9 is outside [0.05, 4]" in m["message"]
    page.get_by_text("Invalid input").first.wait_for(timeout=10_000)
    set_number(page, "disc radius", 0.5)
    wait_meta(page, "sweep", "m.valid === true")
