"""The lockstep path of optimize_start (core._optimum_fast) against the step-by-step one (issue 7, item 6).

Both follow the class round the start fiber on the same s grid (halving a failed step), refine the same
seeds by the direct periodic solve and check the same things, so they must find the same minima and the
same optimum, to the solves' accuracy (not bit for bit: the lockstep path's corrector and classes use
follower lanes and the kernel's winding).
"""

from __future__ import annotations

import numpy as np
import pytest

from redundancy_lab.core import Problem, catalog, optimize_scanned, optimize_start

from .helpers import assert_same_optimum


@pytest.mark.parametrize("klass", [0, 1, -2])
def test_lockstep_and_step_by_step_find_the_same_optimum(problem_ab: Problem, klass: int) -> None:
    listing = catalog(problem_ab)
    fast = optimize_start(problem_ab, klass, listing=listing)
    slow = optimize_scanned(problem_ab, klass, listing=listing)
    assert fast.homotopy_class.value == slow.homotopy_class.value == klass
    assert len(fast.continuation.points) == len(slow.continuation.points)
    np.testing.assert_allclose(fast.continuation.s, slow.continuation.s, atol=1e-12)  # the same grid
    np.testing.assert_allclose(fast.continuation.mu_f, slow.continuation.mu_f, atol=1e-8)
    assert {p.solution.homotopy_class.value for p in fast.continuation.points} == {klass}
    assert_same_optimum(fast, slow)
    star = fast.optimum.point
    assert star.solution.velocity_mismatch < 1e-8 and star.solution.E + star.E_error < 1e-8
    assert fast.closure_error_5 < 1e-8


def test_a_coarse_scan_halves_its_steps_like_the_step_by_step_path(problem_ab: Problem) -> None:
    # three steps round the fiber: classes +1 and +2 need halved steps (tests/test_optimum_classes.py)
    listing = catalog(problem_ab)
    for klass in (1, 2):
        fast = optimize_start(problem_ab, klass, steps=3, listing=listing)
        slow = optimize_scanned(problem_ab, klass, steps=3, listing=listing)
        assert len(fast.continuation.points) > 4  # halved
        assert fast.continuation.complete and fast.continuation.closes
        assert {p.solution.homotopy_class.value for p in fast.continuation.points} == {klass}
        assert fast.optimum.point.solution.r == pytest.approx(slow.optimum.point.solution.r, rel=1e-10)
