"""The plot panel's width follows the page's: wider on a wide screen (e.g. a projector).

viser sets a docked panel's width in pixels and never tells the server how wide the page
is. What a tab does send is its 3D canvas's size in device pixels with every camera
update (also when the canvas is resized); the ratio width/height is independent of the
device pixel ratio. The canvas fills the page's height between the two docked panels, so
with the plot panel at width P its ratio is a = (V − L − P)/H for a page V × H and a
control panel of width L. :class:`PanelFit` sets P once more (a probe of
:data:`PROBE_PX`), which gives H = ΔP/Δa and V − L = a·H + P, and then sets
P = :data:`PLOT_SHARE`·V on pages at least :data:`WIDE_FROM_PX` wide (else it keeps
the default width). When the ratio later changes on its own, the page was resized and
the probe is made again. A canvas narrower than :data:`PROBE_FROM_RATIO` times its height
(a page of usual aspect under 1600 px) is not probed at all, so such pages never see a resize.

A size is acted on once it has settled (no new report for :data:`SETTLE_S`): viser eases a
docked region's width over 160 ms (``regionWidthAnim`` in its client's dock styles), the canvas
reports sizes on the way, and a probe measured mid-way once made the plot panel 1525 px wide on
a 1920 px page (the canvas kept 121 px).
"""

from __future__ import annotations

import threading
from typing import Any

PLOT_SHARE = 0.47
"""Share of the page's width the plot panel takes on a wide page."""
WIDE_FROM_PX = 1600
"""Pages narrower than this [CSS px] keep the default plot panel width (the 3D view needs the room)."""
PROBE_PX = 40
"""Width change [px] of the probe that measures the page."""
SAME_RATIO = 0.004
"""Relative change of the canvas's ratio below which it counts as unchanged."""
PROBE_FROM_RATIO = 0.8
"""Only a canvas wider than this times its height is probed: at the default widths a page narrower
than 1600 px at a usual aspect (e.g. 1280 × 800: 0.59) gives less, so it is left alone (no resize)."""
SETTLE_S = 0.3
"""Seconds without a new canvas size before the last one is measured (viser's width ease takes 0.16 s)."""
MAX_PROBES = 20
"""Probes per tab at most (a page resized more often keeps its last width)."""


def plot_width(page_width: float, *, default: float) -> float:
    """The plot panel's width on a page ``page_width`` CSS px wide."""
    if page_width < WIDE_FROM_PX:
        return float(default)
    return float(max(default, round(PLOT_SHARE * page_width)))


class PanelFit:
    """Keeps ``panel``'s width at :func:`plot_width` of the page of ``client`` (see the module docstring).

    Args:
        client: The tab's viser client (its camera updates carry the canvas size).
        panel: The docked plot panel (``set_width`` in px).
        control_width: Width of the docked control panel [px].
        default: The plot panel's width on narrow pages, and before the page is measured [px].
        settle_s: Seconds a canvas size must stand before it is measured (0: at once).
    """

    def __init__(self, client: Any, panel: Any, *, control_width: float, default: float, settle_s: float = SETTLE_S) -> None:
        self._panel = panel
        self._control = float(control_width)
        self._default = float(default)
        self._lock = threading.Lock()
        self._width = float(default)
        self._probe: tuple[float, float] | None = None
        """(ratio, width) before the probe, while it is being measured."""
        self._probes = 0
        self._expect: float | None = None
        """The canvas ratio expected at the width set last (``None``: not measured yet)."""
        self.page_width: float | None = None
        """The page's measured width [CSS px] (for tests)."""
        self._settle_s = float(settle_s)
        self._ratio: float | None = None
        """The last canvas ratio reported, not yet measured."""
        self._timer: threading.Timer | None = None
        client.camera.on_update(self._camera)

    @property
    def width(self) -> float:
        """The width last set [px]."""
        return self._width

    def _camera(self, camera: Any) -> None:
        try:
            w, h = float(camera.image_width), float(camera.image_height)
        except (AssertionError, AttributeError):
            return
        if w <= 0 or h <= 0:
            return
        with self._lock:
            self._ratio = w / h
            if self._timer is not None:
                self._timer.cancel()
                self._timer = None
            if self._settle_s > 0:
                self._timer = threading.Timer(self._settle_s, self._settled)
                self._timer.daemon = True
                self._timer.start()
                return
        self._settled()

    def _settled(self) -> None:
        with self._lock:
            ratio, self._ratio, self._timer = self._ratio, None, None
            width = None if ratio is None else self._next_width(ratio)
            if width is not None:
                self._width = width
        if width is not None:  # outside the lock: the tab may answer at once with its new canvas size
            self._panel.set_width(width)

    def close(self) -> None:
        """Drop a measurement still waiting (the tab closed)."""
        with self._lock:
            if self._timer is not None:
                self._timer.cancel()
                self._timer = None

    def _next_width(self, ratio: float) -> float | None:
        """The width to set after a canvas of ``ratio`` was reported (``None``: keep it)."""
        if self._probe is None:
            if self._expect is not None and abs(ratio - self._expect) <= SAME_RATIO * self._expect:
                return None  # as expected: nothing changed
            if self._probes >= MAX_PROBES or (self._width == self._default and ratio < PROBE_FROM_RATIO):
                return None
            self._probes += 1
            self._probe = (ratio, self._width)
            return self._width + PROBE_PX
        ratio0, width0 = self._probe
        if abs(ratio - ratio0) <= SAME_RATIO * ratio0:
            return None  # the probe's width has not reached the canvas yet
        self._probe = None
        height = (self._width - width0) / (ratio0 - ratio)
        if not height > 0:
            return None
        page = ratio0 * height + width0 + self._control
        self.page_width = page
        target = plot_width(page, default=self._default)
        self._expect = (page - self._control - target) / height
        return target
