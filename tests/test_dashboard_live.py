"""Cold start and layout helpers of the dashboard, without a browser.

The numpy preview of E(μ) against the compiled sweep; the compile progress (it moves
with the work done, and its time left follows the CPU share); the stored compile
times; the plot panel's width from the canvas sizes a tab reports.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from redundancy_lab.app.dashboard._layout import PLOT_SHARE, PanelFit
from redundancy_lab.app.dashboard._warmup import (
    NEEDED,
    STAGES,
    WarmupStatus,
    load_timings,
    process_cpu_s,
    save_timings,
    stage_fraction,
)
from redundancy_lab.core import (
    PAPER,
    CircleTask,
    CostSpec,
    PreviewSweep,
    Problem,
    RedundancyError,
    preview_sweep,
    previewable,
    start_configuration,
    sweep,
)


def _problem(radius: float = 1.0, theta1: float = PAPER.theta1_ab, cost: str = "velocity") -> Problem:
    arm = PAPER.arm()
    task = CircleTask.create(radius, 6.0)
    return Problem.create(arm, task, start_configuration(arm, task, theta1, elbow="up"), cost=cost)


@pytest.mark.parametrize(("radius", "theta1"), [(1.0, PAPER.theta1_ab), (1.0, PAPER.theta1_cd), (1.4, PAPER.theta1_ab)])
def test_the_numpy_preview_matches_the_compiled_sweep_far_below_a_pixel(radius: float, theta1: float) -> None:
    p = _problem(radius, theta1)
    pv = preview_sweep(p, samples=201)
    k = sweep(p, samples=201)
    assert isinstance(pv, PreviewSweep) and not isinstance(k, PreviewSweep)
    assert np.array_equal(pv.shots.ok, k.shots.ok)
    ok = k.shots.ok
    E_range = float(np.nanmax(k.shots.E))
    assert float(np.max(np.abs(pv.shots.E - k.shots.E)[ok])) < 1e-5 * E_range  # a pixel is ~2e-3 of the range
    assert float(np.max(np.abs(pv.shots.r - k.shots.r)[ok] / k.shots.r[ok])) < 1e-6
    assert pv.mu_range == k.mu_range


def test_the_preview_refuses_costs_it_does_not_cover() -> None:
    p = _problem(cost="kinetic")
    assert not previewable(p)
    with pytest.raises(RedundancyError, match="no numpy preview"):
        preview_sweep(p)
    arm = PAPER.arm()
    task = CircleTask.create(1.0, 6.0)
    spec = CostSpec.create("weighted", n=3, reach=float(arm.lengths.sum()), weights=[1, 2, 3])
    weighted = Problem.create(arm, task, start_configuration(arm, task, PAPER.theta1_ab), cost=spec)
    assert previewable(weighted)
    pv, k = preview_sweep(weighted, samples=101), sweep(weighted, samples=101)
    ok = k.shots.ok & pv.shots.ok
    assert ok.sum() > 90
    assert float(np.max(np.abs(pv.shots.E - k.shots.E)[ok])) < 1e-5 * float(np.nanmax(k.shots.E))


def test_progress_moves_whenever_work_is_done_and_never_goes_back() -> None:
    expected = 40.0
    steps = np.linspace(0.0, 10 * expected, 4001)
    f = np.array([stage_fraction(w, expected) for w in steps])
    assert np.all(np.diff(f) > 0) and f[-1] < 1.0
    assert stage_fraction(expected, expected) == pytest.approx(0.9)
    # across stages: the fraction of a later stage's start is at least the earlier stage's end
    exp = (2.0, 40.0, 10.0, 40.0, 30.0)
    end0 = WarmupStatus(False, 0, 5.0, 5.0, None, expected_s=exp, stage_work_s=1e6).fraction
    start1 = WarmupStatus(False, 1, 5.0, 0.0, None, expected_s=exp, stage_work_s=0.0).fraction
    assert end0 <= start1 + 1e-12


def test_the_time_left_is_the_work_left_over_the_cpu_share() -> None:
    exp = (2.0, 40.0, 10.0, 40.0, 30.0)
    full = WarmupStatus(False, 1, 10.0, 10.0, None, expected_s=exp, stage_work_s=10.0, rate=1.0)
    quarter = WarmupStatus(False, 1, 10.0, 10.0, None, expected_s=exp, stage_work_s=10.0, rate=0.25)
    assert full.remaining_s == pytest.approx(30.0 + 10.0)
    assert quarter.remaining_s == pytest.approx(4 * 40.0)
    assert "25% of a CPU" in quarter.describe() and "≈ 160 s left" in quarter.describe()


def test_the_cpu_time_of_a_process_is_read_from_proc() -> None:
    cpu = process_cpu_s(os.getpid())
    if cpu is None:
        pytest.skip("no /proc on this system")
    assert cpu > 0.0
    assert process_cpu_s(2**31 - 1) is None


def test_compile_times_are_stored_and_merged(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert load_timings() == {}
    save_timings({STAGES[0]: 2.5})
    save_timings({STAGES[1]: 41.0})
    assert load_timings() == {STAGES[0]: 2.5, STAGES[1]: 41.0}
    (tmp_path / "redundancy-lab" / "compile-times.json").write_text("{not json")
    assert load_timings() == {}
    assert NEEDED == 3


class _Camera:
    def __init__(self) -> None:
        self.callbacks: list[Any] = []
        self.image_width = 0
        self.image_height = 0

    def on_update(self, cb: Any) -> None:
        self.callbacks.append(cb)


class _Page:
    """A page V × H (CSS px) at device pixel ratio ``dpr`` with a left panel of ``left`` px and the plot panel."""

    def __init__(self, width: float, height: float, dpr: float, left: float, plot: float) -> None:
        self.width, self.height, self.dpr, self.left, self.plot = width, height, dpr, left, plot
        self.camera = _Camera()
        self.sets: list[float] = []

    def report(self) -> None:
        self.camera.image_width = int(self.dpr * (self.width - self.left - self.plot))
        self.camera.image_height = int(self.dpr * self.height)
        for cb in list(self.camera.callbacks):
            cb(self.camera)

    def set_width(self, width: float) -> None:
        self.sets.append(width)
        self.plot = width
        self.report()  # the canvas is resized: the tab sends its new size


@pytest.mark.parametrize(("width", "height", "dpr"), [(1920, 1080, 1.0), (1920, 1080, 2.0), (2560, 1440, 1.25)])
def test_a_wide_page_gets_a_wide_plot_panel_whatever_its_pixel_ratio(width: int, height: int, dpr: float) -> None:
    page = _Page(width, height, dpr, left=340, plot=470)
    fit = PanelFit(page, page, control_width=340, default=470, settle_s=0)
    page.report()
    assert fit.page_width == pytest.approx(width, abs=4)
    assert page.plot == pytest.approx(PLOT_SHARE * width, abs=3)
    assert page.plot >= 0.45 * width
    n = len(page.sets)
    page.report()  # the same size again: nothing to do
    assert len(page.sets) == n


def test_a_narrow_page_keeps_the_default_width_and_a_resize_is_measured_again() -> None:
    page = _Page(1280, 800, 1.0, left=340, plot=470)
    PanelFit(page, page, control_width=340, default=470, settle_s=0)
    page.report()
    assert page.plot == 470
    page.width, page.height = 1920, 1080  # the window is maximised
    page.report()
    assert page.plot == pytest.approx(PLOT_SHARE * 1920, abs=3)


class _Transition(_Page):
    """A page whose first width change reaches the canvas in two steps: a report mid-resize, then the final one
    (a CSS transition)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.partial = True

    def set_width(self, width: float) -> None:
        self.sets.append(width)
        if self.partial:
            self.partial = False
            old = self.plot
            self.plot = old + 0.25 * (width - old)
            self.report()  # mid-resize: the probe's measurement is wrong, the width set from it overshoots
        self.plot = width
        self.report()


@pytest.mark.parametrize("settle_s", [0.0, 0.05])
def test_a_size_reported_mid_resize_is_not_measured(settle_s: float) -> None:
    page = _Transition(1920, 1080, 1.0, left=340, plot=470)
    fit = PanelFit(page, page, control_width=340, default=470, settle_s=settle_s)
    page.report()
    deadline = time.monotonic() + 10.0
    while fit.page_width is None and time.monotonic() < deadline:  # the probe, then its settled measurement
        time.sleep(0.01)
    time.sleep(4 * settle_s)  # the width set from it, reported and settled
    if settle_s == 0:  # measured at once, the mid-resize size overshoots (the CI failure: 1525 px of 1920)
        assert fit.page_width is not None and fit.page_width > 1920 + 100
        return
    assert max(page.sets) < PLOT_SHARE * 1920 + 10  # never overshot
    assert fit.page_width == pytest.approx(1920, abs=4)
    assert page.plot == pytest.approx(PLOT_SHARE * 1920, abs=3)
    assert page.width - page.left - page.plot >= 0.2 * 1920  # the 3D view keeps its share
