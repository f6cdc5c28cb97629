"""Page-side helpers for the obstacle discs (shared by the browser test and the benchmark).

A disc's transform gizmo is driven through the client's own message path: the page
sends what viser's gizmo sends while it is dragged (``TransformControlsDragStartMessage``,
``TransformControlsUpdateMessage`` with the new pose, ``TransformControlsDragEndMessage``)
through ``window.__viserMutable.sendMessage``, the function the gizmo's ``onDrag`` uses.
A pointer drag on the gizmo itself is not scripted: its handles are WebGL geometry
without DOM elements, at screen positions that depend on the camera.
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
