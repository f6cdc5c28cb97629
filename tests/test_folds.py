"""A class whose branch folds: passed by pseudo-arclength continuation in (s, μ) (core._continuation._cross_fold).

Kinetic energy, R = 1.5, C = 5.5, start θ₁ = π/4 (elbow up): class −1's solutions along the start fiber form a
curve with an S-bend, two folds at s ≈ 3.656 and 3.554 (three class −1 solutions at every start between them, one
beyond μ = M_m). Stepping in s alone used to stop at the first fold ("a fold just beyond"); the continuation now
passes both and closes on its seed. The task is symmetric about the x-axis, so class +1 has the mirror S-bend (at
s − π: the mirror map of this start fiber is s → s + π), narrower in μ; the step over it lands on the third sheet
with r nearly equal, and only the test of μ_f against its slope dμ/ds sees it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.core import (
    Arm,
    CircleTask,
    Continuation,
    Problem,
    Task,
    catalog,
    continue_class,
    homotopy_class,
    optimize_start,
    search,
    start_configuration,
)
from redundancy_lab.core._fiber import start_on_fiber

S_BEND = (3.554, 3.656)
"""The span of s between class −1's two folds (measured: 3.55384 and 3.65609)."""


@pytest.fixture(scope="module")
def problem() -> Problem:
    arm = Arm.create((3.0, 2.5, 2.0))
    task = CircleTask.create(1.5, 5.5)
    return Problem.create(arm, task, start_configuration(arm, task, math.pi / 4), cost="kinetic")


@pytest.fixture(scope="module")
def turn(problem: Problem) -> Continuation:
    return continue_class(problem, klass=-1, steps=72)


def _reversals(turn: Continuation) -> int:
    ds = np.diff(turn.s)
    ds = ds[ds != 0.0]
    return int(np.count_nonzero(np.sign(ds[1:]) != np.sign(ds[:-1])))


def test_the_branch_passes_two_folds_and_closes_round_the_fiber(turn: Continuation) -> None:
    assert turn.complete and turn.closes and turn.failure is None
    assert turn.winding == 1
    assert len(turn.folds) == 2
    assert turn.folds[0][0] == pytest.approx(S_BEND[1], abs=1e-3)
    assert turn.folds[1][0] == pytest.approx(S_BEND[0], abs=1e-3)
    assert _reversals(turn) == 2  # s turns back exactly at the two folds
    assert all(p.solution.homotopy_class.value == -1 for p in turn.points)
    closure = np.array([p.solution.E for p in turn.points])
    assert np.all(closure <= np.maximum(1e-8, [p.accepted_E for p in turn.points]))
    # r along the whole path, folds included, is what its slope dr/ds integrates to (dr/dσ = dr/ds·ds/dσ)
    s, r = turn.s, turn.r
    d = turn.dr_ds
    integrated = r[0] + np.concatenate([[0.0], np.cumsum(0.5 * np.diff(s) * (d[1:] + d[:-1]))])
    assert np.abs(integrated - r).max() < 0.01 * np.ptp(r)


def test_the_three_sheets_between_the_folds_are_the_catalogs_solutions(problem: Problem, turn: Continuation) -> None:
    """At a start between the folds the catalog (bisection on a μ grid, independent of the continuation) lists
    three class −1 solutions, and the path passes through each of them."""
    s_mid = 3.60
    at = problem.with_start(start_on_fiber(problem.arm, problem.task, s_mid))
    listed = sorted(float(q.solution.mu[0]) for q in catalog(at, mu_min=-30.0, mu_max=30.0).by_class(-1))
    assert len(listed) == 3
    crossings = []
    s, mu = turn.s, turn.mu_f
    for i in range(len(s) - 1):
        if (s[i] - s_mid) * (s[i + 1] - s_mid) < 0:
            w = (s_mid - s[i]) / (s[i + 1] - s[i])
            polished = search(at, mu[i] + w * (mu[i + 1] - mu[i]), method="newton")
            assert polished.converged
            crossings.append(float(polished.mu_f[0]))
    np.testing.assert_allclose(sorted(crossings), listed, atol=1e-7)


def test_the_mirror_class_has_the_mirror_folds(problem: Problem, turn: Continuation) -> None:
    mirror = continue_class(problem, klass=1, steps=72)
    assert mirror.complete and mirror.closes and mirror.winding == 1
    assert len(mirror.folds) == 2
    for (s_plus, _), (s_minus, _) in zip(mirror.folds, turn.folds, strict=True):
        assert abs(math.remainder(s_plus - (s_minus - math.pi), 2 * math.pi)) < 2e-3


def test_the_optimum_lists_the_minimum_between_the_folds(problem: Problem) -> None:
    result = optimize_start(problem, -1)
    assert result.continuation.complete and len(result.continuation.folds) == 2
    between = [m for m in result.minima if S_BEND[0] < m.point.s % (2 * math.pi) < S_BEND[1]]
    assert len(between) == 1
    m = between[0]
    assert m.point.solution.velocity_mismatch < 1e-8 and m.curvature > 0
    assert homotopy_class(problem.with_start(m.point.solution.theta0), m.point.solution.mu).value == -1
    assert m.point.solution.r == pytest.approx(213.6348, abs=1e-3)
    # the class's optimum (not between the folds) is the mirror class's
    assert result.optimum.point.solution.r == pytest.approx(optimize_start(problem, 1).optimum.point.solution.r, abs=1e-8)


@pytest.mark.parametrize("klass", [-1, 1])
def test_a_figure_eight_task_s_s_bends_are_passed_too(klass: int) -> None:
    """A figure-8 (kinetic energy) has an S-bend in classes ±1, mirror images (s shifted by π)."""
    arm = Arm.create((3.0, 2.5, 2.0))
    task = Task.from_spec("figure8:6,0,1,0.6")
    problem = Problem.create(arm, task, start_configuration(arm, task, math.pi / 4), cost="kinetic")
    path = continue_class(problem, klass=klass, steps=72)
    assert path.complete and path.closes and path.winding == 1
    assert len(path.folds) == 2 and _reversals(path) == 2
    assert all(p.solution.homotopy_class.value == klass for p in path.points)
    expected = (1.2374, 1.1175) if klass == -1 else (1.2374 + math.pi, 1.1175 + math.pi)
    for (s, _), s_ref in zip(path.folds, expected, strict=True):
        assert abs(math.remainder(s - s_ref, 2 * math.pi)) < 2e-3


def test_a_point_where_the_gradient_vanishes_is_named_not_passed() -> None:
    """Lissajous 3:2 with kinetic energy: class 0's steps in s stop at s = 1.917 where ∂δ/∂s and ∂δ/∂μ both nearly
    vanish (two solution curves of the class cross or nearly touch). The continuation does not guess a way on:
    it stops and says what it found there."""
    arm = Arm.create((3.0, 2.5, 2.0))
    task = Task.from_spec("lissajous:6,0,0.8,0.8,3,2")
    problem = Problem.create(arm, task, start_configuration(arm, task, math.pi / 4), cost="kinetic")
    path = continue_class(problem, klass=0, steps=72)
    assert not path.complete and not path.closes and path.failure is not None
    assert path.points[-1].s == pytest.approx(1.917, abs=1e-3)
    assert "the fold could not be passed" in path.failure and "a branch point" in path.failure
    assert all(p.solution.homotopy_class.value == 0 for p in path.points)


def test_an_s_bend_narrower_than_a_step_is_passed_in_one_crossing() -> None:
    """Kinetic energy, l = (3.15, 1.65, 1.67), R = 1.02, C = 5.21, start s = 1.172 (found by a survey of random tasks):
    class 0's branch turns back twice within Δs ≈ 4e-5 near s = 2.827, both folds inside one pseudo-arclength
    crossing. Counting that as one fold (the second overwrote the first) made the path reach its seed with an odd
    count and call it a jump; both are counted now, and the path closes."""
    arm = Arm.create((3.15, 1.65, 1.67))
    task = CircleTask.create(1.02, 5.21)
    problem = Problem.create(arm, task, start_on_fiber(arm, task, 1.172), cost="kinetic")
    turn = continue_class(problem, klass=0)
    assert turn.complete and turn.closes and turn.failure is None
    assert len(turn.folds) == 2
    (s1, mu1), (s2, mu2) = turn.folds
    assert abs(s1 - s2) < 1e-4 < abs(mu1 - mu2)  # narrow in s, wide in μ
    assert s1 == pytest.approx(2.827, abs=1e-3)
    assert _reversals(turn) == 2
    assert all(p.solution.homotopy_class.value == 0 for p in turn.points)


def test_a_sharp_fold_is_passed_with_finer_arclength_steps() -> None:
    """Kinetic energy, l = (1.96, 1.67, 2.0), R = 1.46, C = 4.05, start s = 0.188 (the survey again): class 1's
    branch turns back at s = 6.3166 within a radius of about 1e-4 in (s, μ), more than MAX_TURN within the smallest
    step of the steps in s; the crossing's own finer steps (FOLD_HALVINGS) pass it and the path closes."""
    arm = Arm.create((1.96, 1.67, 2.0))
    task = CircleTask.create(1.46, 4.05)
    problem = Problem.create(arm, task, start_on_fiber(arm, task, 0.188), cost="kinetic")
    turn = continue_class(problem, klass=1)
    assert turn.complete and turn.closes and turn.failure is None
    assert len(turn.folds) == 2 and turn.folds[0][0] == pytest.approx(6.3166, abs=1e-3)
    assert _reversals(turn) == 2
    assert all(p.solution.homotopy_class.value == 1 for p in turn.points)


def test_a_branch_with_eighteen_folds_closes() -> None:
    """Lissajous 3:2 (velocity cost, l = (2.5, 2.5, 1.6), start s = −0.925; the survey): class 0's branch turns back
    in s eighteen times before it comes back to its seed once round the fiber. The old budget of 16 crossings stopped
    it at the seventeenth fold, and the message did not say that the budget was the reason."""
    arm = Arm.create((2.5, 2.5, 1.6))
    task = Task.from_spec("lissajous:3.41,3.85,1.25,0.49,3,2,1.30")
    problem = Problem.create(arm, task, start_on_fiber(arm, task, -0.925))
    turn = continue_class(problem, klass=0)
    assert turn.complete and turn.closes and turn.failure is None
    assert len(turn.folds) == 18 and turn.winding == 1
    assert _reversals(turn) == 18
    assert all(p.solution.homotopy_class.value == 0 for p in turn.points)


def test_a_turn_that_runs_out_of_crossings_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    import redundancy_lab.core._continuation as continuation

    monkeypatch.setattr(continuation, "MAX_CROSSINGS", 3)
    arm = Arm.create((2.5, 2.5, 1.6))
    task = Task.from_spec("lissajous:3.41,3.85,1.25,0.49,3,2,1.30")
    problem = Problem.create(arm, task, start_on_fiber(arm, task, -0.925))
    turn = continue_class(problem, klass=0)
    assert not turn.complete and turn.failure is not None
    assert "followed 3 stretches in (s, μ) already, the most it may" in turn.failure


def test_a_branch_that_travels_seven_turns_in_s_closes() -> None:
    """A clockwise figure-8 near the edge of the workspace (kinetic energy; the survey): class 1's branch runs back
    and forth over 7.3 turns of s, with 8 folds, before it closes (MAX_TRAVEL was 4 turns)."""
    arm = Arm.create((2.27, 2.41, 2.65))
    task = Task.from_spec("figure8:-6.07,-0.34,1.0,1.21", clockwise=True)
    problem = Problem.create(arm, task, start_on_fiber(arm, task, 0.438), cost="kinetic")
    turn = continue_class(problem, klass=1)
    assert turn.complete and turn.closes and turn.failure is None
    assert len(turn.folds) == 8 and turn.winding == 1
    assert float(np.sum(np.abs(np.diff(turn.s)))) > 4 * 2 * math.pi
    assert all(p.solution.homotopy_class.value == 1 for p in turn.points)
