"""Page-side helpers for the obstacle discs (shared by the browser test and the benchmark).

A disc's transform gizmo is driven through the client's own message path: the page
sends what viser's gizmo sends while it is dragged (``TransformControlsDragStartMessage``,
``TransformControlsUpdateMessage`` with the new pose, ``TransformControlsDragEndMessage``)
through ``window.__viserMutable.sendMessage``, the function the gizmo's ``onDrag`` uses.
:func:`pointer_drag_x` drags the gizmo itself with the mouse: it projects a point of
the gizmo's x arrow to the screen with the page's camera and drags from there.
"""

from __future__ import annotations

import json
from typing import Any

DRAG_JS = """
window.__discOwner = (name) => {
    const node = window.__viserSceneTree.getState()[name];
    return node && node.message ? (node.message.owner ?? '') : null;
};
window.__dragDisc = (name, phase, x, y) => {
    const owner = window.__discOwner(name);
    const send = window.__viserMutable.sendMessage;
    if (phase === 'start') send({ type: 'TransformControlsDragStartMessage', name, owner });
    else if (phase === 'end') send({ type: 'TransformControlsDragEndMessage', name, owner });
    else send({ type: 'TransformControlsUpdateMessage', name, wxyz: [1, 0, 0, 0], position: [x, y, 0], owner });
    return owner;
};
true
"""
"""Defines ``window.__dragDisc(name, phase, x, y)`` (phase ``start``, ``update`` or ``end``)."""

DRAG_LATENCY_JS = """([name, x, y]) => new Promise((done) => {
    const el = window.__plot('sweep');
    const near = (a, b) => Math.abs(a - b) < 1e-9;
    const shown = () => { const m = window.__meta('sweep');
        return m && m.valid === true && m.obstacles.length > 0 && near(m.obstacles[0][0], x) && near(m.obstacles[0][1], y); };
    let dom = null;
    const observer = new MutationObserver(() => { if (dom === null && shown()) dom = performance.now() - t0; });
    observer.observe(el, { childList: true, subtree: true, attributes: true });
    const t0 = performance.now();
    window.__dragDisc(name, 'update', x, y);
    const poll = () => {
        if (shown()) { observer.disconnect(); const frame = performance.now() - t0; done([dom === null ? frame : dom, frame]); }
        else if (performance.now() - t0 > 60000) { observer.disconnect(); done([NaN, NaN]); }
        else requestAnimationFrame(poll);
    };
    requestAnimationFrame(poll);
})"""
"""Milliseconds from one drag update of disc ``name`` to (E(μ) in the DOM showing it, the next frame after)."""


def node_exists(pg: Any, name: str) -> bool:
    """Whether the page's scene has a node ``name``."""
    return bool(pg.evaluate(f"() => !!window.__viserMutable.nodeRefFromName[{json.dumps(name)}]"))


def node_visible(pg: Any, name: str) -> bool:
    """Whether scene node ``name`` exists and is drawn."""
    js = f"() => {{ const n = window.__viserMutable.nodeRefFromName[{json.dumps(name)}]; return !!(n && n.visible); }}"
    return bool(pg.evaluate(js))


def choose(pg: Any, label: str, option: str) -> None:
    """Pick ``option`` in the dropdown labelled ``label``."""
    text = json.dumps(label, ensure_ascii=False)
    pg.locator(
        f"xpath=//label[normalize-space()={text}]/ancestor::div[contains(@class,'mantine-Flex-root')][1]//input"
    ).first.click()
    pg.get_by_role("option", name=option, exact=True).first.click()


SCREEN_OF_JS = """([name, lx, ly, lz]) => {
    const n = window.__viserMutable.nodeRefFromName[name];
    const cam = window.__viserMutable.camera;
    n.updateMatrixWorld();
    cam.updateMatrixWorld();
    const mul = (m, a) => [0, 1, 2, 3].map((r) => m[r] * a[0] + m[4 + r] * a[1] + m[8 + r] * a[2] + m[12 + r] * a[3]);
    const world = mul(n.matrixWorld.elements, [lx, ly, lz, 1]);
    const c = mul(cam.projectionMatrix.elements, mul(cam.matrixWorldInverse.elements, world));
    const r = document.querySelector('canvas').getBoundingClientRect();
    return [r.x + (c[0] / c[3] + 1) / 2 * r.width, r.y + (1 - c[1] / c[3]) / 2 * r.height];
}"""
"""Screen position of the point (lx, ly, lz) in the frame of scene node ``name``."""
GIZMO_SCALE = 0.9
"""The gizmos' scale (as ``_obstacles`` makes them): their arrows are about this long."""


def pointer_drag_x(pg: Any, name: str, pixels: float, *, steps: int = 10) -> None:
    """Drag gizmo ``name`` by its x arrow (grabbed at 60 % of its length) ``pixels`` to the right, with the mouse."""
    x, y = pg.evaluate(SCREEN_OF_JS, [name, 0.6 * GIZMO_SCALE, 0.0, 0.0])
    pg.mouse.move(x, y)
    pg.mouse.down()
    for k in range(1, steps + 1):
        pg.mouse.move(x + pixels * k / steps, y)
        pg.wait_for_timeout(30)
    pg.mouse.up()
