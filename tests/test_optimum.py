"""The truly periodic optimum: r minimised over the start fiber within a class (issue 3).

Measured on Task 1, class 0 followed from the A/B start (s = −0.77063, solution A):
r(s) has two minima, mirror images under θ → −θ (the circle mirrored about the x-axis
and run backwards is itself), at s* = −0.7106042618 (elbow up, returned: nearer the
given start) and s = 2.4309883918 (elbow down), both with r = 2.6261744913 < r_A =
2.6339626140. At s* (found by the direct periodic solve) the velocity mismatch is 4e-11
(against 0.1095 for A), the vertex of the parabola through values of r alone lies 2e-7
away, and integrating on from (θ₀*, θ̇₀*) closes to 5e-9 after 5 periods. Kinetic energy: r* = 30.4485271 against 35.3048113 at
the A start, mismatch 8e-12 (4.26 for the paper's solution).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.core import (
    Arm,
    Continuation,
    ContinuationPoint,
    PeriodicSolution,
    Problem,
    RedundancyError,
    Task,
    homotopy_class,
    optimize_start,
)
from redundancy_lab.core._fiber import start_on_fiber
from redundancy_lab.core._optimum import _seeds, periodic_at

R_A = 2.6339626140
"""r of solution A (velocity cost) at the A/B start."""


@pytest.fixture(scope="module")
def optimum(problem_ab: Problem):
    return optimize_start(problem_ab, 0)


@pytest.fixture(scope="module")
def optimum_kinetic(problem_ab_kinetic: Problem):
    return optimize_start(problem_ab_kinetic, 0)


def test_given_start_is_solution_a(optimum) -> None:
    given = optimum.given
    assert given.solution.mu[0] == pytest.approx(-0.0345067, abs=1e-7)
    assert given.solution.r == pytest.approx(R_A, abs=1e-9)
    assert given.solution.velocity_mismatch == pytest.approx(0.10950, abs=1e-4)


def test_optimum_is_cheaper_than_a_and_in_class_0(optimum) -> None:
    star = optimum.optimum.point
    assert optimum.homotopy_class.value == 0
    assert star.solution.r <= R_A
    assert star.solution.r == pytest.approx(2.6261744913, abs=1e-9)
    assert star.s == pytest.approx(-0.7106042618, abs=1e-9)
    np.testing.assert_allclose(star.solution.theta0, [0.8297301839, -0.9396171058, -1.2134648960], atol=1e-9)
    assert optimum.optimum.curvature == pytest.approx(4.2034, abs=1e-3)  # a true minimum


def test_velocity_mismatch_vanishes_at_the_minimum_of_r(optimum) -> None:
    best = optimum.optimum
    # the direct periodic solve makes θ̇(t₁) = θ̇(t₀) there to 1e-9 (measured 4e-11)
    assert best.point.solution.velocity_mismatch < 1e-9
    assert abs(best.point.mismatch_along_z) < 1e-9
    assert abs(best.point.s - best.s_from_mismatch) < 1e-9
    # and it is the minimum of r: the vertex of the parabola through r(s* ± 1e-3) alone (measured 2e-7 off,
    # the parabola's own error)
    assert abs(best.s_brent - best.s_from_mismatch) < 1e-6


def test_mismatch_grows_like_distance_from_the_optimum(problem_ab: Problem, optimum) -> None:
    star = optimum.optimum.point
    mismatch = []
    for h in (1e-2, 1e-3, 1e-4):
        point = periodic_at(problem_ab, star.s + h, star.solution.mu)
        assert point is not None
        mismatch.append(point.solution.velocity_mismatch)
    ratios = np.array(mismatch[:-1]) / np.array(mismatch[1:])
    np.testing.assert_allclose(ratios, 10.0, rtol=0.05)


def test_dr_ds_is_the_boundary_term_of_the_first_variation(problem_ab: Problem, optimum) -> None:
    # dr/ds = (θ̇(t₁) − θ̇(t₀))·dθ₀/ds, checked against central differences of r at the A start
    given = optimum.given
    h = 1e-4
    plus = periodic_at(problem_ab, given.s + h, given.solution.mu)
    minus = periodic_at(problem_ab, given.s - h, given.solution.mu)
    assert plus is not None and minus is not None
    fd = (plus.solution.r - minus.solution.r) / (2 * h)
    assert given.dr_ds == pytest.approx(fd, rel=1e-6)
    # and the mismatch is all along Z: ‖θ̇(t₁) − θ̇(t₀)‖ = |Zᵀ(θ̇(t₁) − θ̇(t₀))|
    assert abs(given.mismatch_along_z) == pytest.approx(given.solution.velocity_mismatch, rel=1e-9)


def test_the_two_minima_are_mirror_images(optimum) -> None:
    assert len(optimum.minima) == 2
    a, b = (m.point for m in optimum.minima)
    assert a.solution.r == pytest.approx(b.solution.r, rel=1e-10)
    np.testing.assert_allclose(a.solution.theta0, -b.solution.theta0, atol=1e-8)
    assert a.solution.mu[0] == pytest.approx(-b.solution.mu[0], abs=1e-8)


def test_continuation_goes_once_round_and_closes(optimum) -> None:
    scan = optimum.continuation
    assert scan.closes and scan.failure is None
    assert scan.s[-1] - scan.s[0] == pytest.approx(2 * math.pi)
    assert {p.solution.homotopy_class.value for p in scan.points} == {0}  # the class is recomputed at every start
    r = scan.r
    assert r.min() >= optimum.optimum.point.solution.r - 1e-12
    assert 5.62 < r.max() <= 5.6373  # the two maxima (mirror images, r = 5.63726 refined) on the coarse grid


def test_scan_mismatch_changes_sign_at_the_stationary_points_of_r(optimum) -> None:
    # four stationary points of r(s) (two minima, two maxima); the mismatch crosses zero at each
    crossings = optimum.continuation.periodic_velocity_points()
    assert crossings.size == 4
    minima = sorted(m.point.s % (2 * math.pi) for m in optimum.minima)
    near = [min(abs(math.remainder(c - m, 2 * math.pi)) for c in crossings) for m in minima]
    assert max(near) < 5e-3  # linear interpolation on the coarse grid


def test_optimum_is_periodic_over_5_periods(optimum) -> None:
    errors = optimum.closure_errors
    assert errors.shape == (5,)
    assert errors[0] < 1e-10
    assert optimum.closure_error_5 < 1e-7  # measured 1.9e-9: round-off grown about ×3 per period
    assert np.all(optimum.velocity_closure_errors < 1e-7)


def test_kinetic_energy_optimum(optimum_kinetic) -> None:
    star = optimum_kinetic.optimum.point
    given = optimum_kinetic.given
    assert given.solution.r == pytest.approx(35.3048113, abs=1e-6)
    assert given.solution.velocity_mismatch == pytest.approx(4.2622, abs=1e-3)
    assert optimum_kinetic.homotopy_class.value == 0
    assert star.solution.r == pytest.approx(30.4485271, abs=1e-6)
    assert star.solution.r < given.solution.r
    assert star.solution.velocity_mismatch < 1e-9
    assert abs(star.s - optimum_kinetic.optimum.s_from_mismatch) < 1e-9
    assert optimum_kinetic.closure_error_5 < 1e-7


def test_a_missing_class_is_reported(problem_ab: Problem) -> None:
    with pytest.raises(RedundancyError, match="no periodic solution of class 9"):
        optimize_start(problem_ab, 9)


@pytest.mark.parametrize(
    ("radius", "center", "theta1", "cost", "classes"),
    [
        (1.0, 6.0, math.pi / 4, "velocity", range(-2, 3)),
        (1.0, 6.0, math.pi / 4, "kinetic", range(-2, 4)),
        (1.0, 6.0, -0.15 * math.pi, "velocity", range(-1, 2)),
        (1.0, 6.0, -0.15 * math.pi, "kinetic", range(-2, 3)),
        (1.5, 5.5, math.pi / 4, "velocity", range(-2, 3)),
    ],
)
def test_a_dense_scan_finds_no_other_minimum(radius: float, center: float, theta1: float, cost: str, classes: range) -> None:
    # the default scan (SCAN_STEPS) only seeds the direct solves: a scan twice as dense must find the same minima
    from redundancy_lab.core import Arm, CircleTask, catalog, start_configuration
    from redundancy_lab.core._optimum import SCAN_STEPS

    arm = Arm.create((3.0, 2.5, 2.0))
    task = CircleTask.create(radius, center)
    problem = Problem.create(arm, task, start_configuration(arm, task, theta1), cost=cost)
    listing = catalog(problem)
    for klass in classes:
        default = optimize_start(problem, klass, listing=listing)
        dense = optimize_start(problem, klass, steps=2 * SCAN_STEPS, listing=listing)
        assert len(default.continuation.points) < len(dense.continuation.points)
        found = sorted(m.point.s % (2 * math.pi) for m in default.minima)
        expected = sorted(m.point.s % (2 * math.pi) for m in dense.minima)
        assert len(found) == len(expected), (klass, found, expected)
        np.testing.assert_allclose(found, expected, atol=1e-8)
        a, b = default.optimum.point, dense.optimum.point
        assert abs(a.solution.r - b.solution.r) <= a.r_error + b.r_error  # the same optimum, to its estimated integration error


def test_multipliers_agree_with_the_finite_difference_monodromy(optimum) -> None:
    # the return map on the constraint (from the shooting map's Jacobian) against twelve trajectories
    from redundancy_lab.core._periodic import floquet_multipliers, monodromy

    star = optimum.optimum.point
    full = np.abs(floquet_multipliers(monodromy(star.problem, star.solution.mu)))
    np.testing.assert_allclose(np.abs(optimum.multipliers), full, rtol=1e-4, atol=1e-3)
    assert abs(optimum.multipliers[0]) == pytest.approx(full[0], rel=1e-6)


def test_direct_periodic_solve_from_solution_a(problem_ab: Problem, optimum) -> None:
    # Gauss–Newton on (s, μ) from solution A (the given start) lands on the optimum of class 0 directly
    from redundancy_lab.core import fiber_coordinate, solve_periodic

    s0 = fiber_coordinate(problem_ab.arm, problem_ab.task, problem_ab.theta0)
    solved = solve_periodic(problem_ab, s0, -0.0345067)
    assert solved.converged, solved.message
    star = optimum.optimum.point
    assert solved.s == pytest.approx(star.s, abs=1e-8)
    assert solved.shot.solution.r == pytest.approx(star.solution.r, abs=1e-9)
    assert solved.shot.solution.E < 1e-9 and solved.shot.solution.velocity_mismatch < 1e-9
    assert solved.E_error < 1e-9 and solved.velocity_error < 1e-9
    assert np.linalg.matrix_rank(solved.jacobian) == 2  # an isolated solution in (s, μ)
    assert solved.iterations <= 8


def test_a_branch_that_ends_at_a_fold_is_scanned_behind_the_given_start_too(problem_ab: Problem) -> None:
    """With a disc (4.5, −1.5, 0.5) at ρ = 1, class 1's branch meets a fold at s = 0.40 ahead of the given start
    (s = −0.77), before any minimum of r: optimize_start used to fail ("r(s) has no minimum"). The folds are now
    passed, and where the path then stops short of closing, the class is followed the other way from the given
    start as well: the scan covers both sides, and the optimum is the lowest of the minima found on either."""
    disc = Problem.create(
        problem_ab.arm, problem_ab.task, problem_ab.theta0, rho=1.0, potential="obstacles", obstacles=[(4.5, -1.5, 0.5)]
    )
    result = optimize_start(disc, 1)
    scan = result.continuation
    s_given = result.given.s
    assert scan.folds and scan.folds[0][0] == pytest.approx(0.3985, abs=1e-3)
    assert not scan.complete and scan.failure is not None
    assert "ahead of the given start" in scan.failure and "behind it" in scan.failure
    assert scan.s.min() < s_given - 1.0 < s_given + 1.0 < scan.s.max()  # both sides of the given start
    behind = [any(scan.s.min() <= m.point.s + 2 * math.pi * k <= s_given for k in (-1, 0, 1)) for m in result.minima]
    assert result.minima and any(behind)
    for m in result.minima:  # each a truly periodic solution of the class
        assert m.point.solution.velocity_mismatch < 1e-8 and m.point.solution.E < 1e-8
        assert homotopy_class(disc.with_start(m.point.solution.theta0), m.point.solution.mu).value == 1
    star = result.optimum.point.solution
    assert result.homotopy_class.value == 1
    assert star.r <= min(m.point.solution.r for m in result.minima)
    assert star.r == pytest.approx(40.6477, abs=1e-3)


def _path(s: list[float], mu: list[float], r: list[float], dr_ds: list[float], *, closes: bool) -> Continuation:
    """A continuation with only what :func:`core._optimum._seeds` reads (s, μ_f, r, dr/ds)."""
    points = tuple(
        ContinuationPoint(
            solution=PeriodicSolution(
                mu=np.array([m]), theta0=np.zeros(3), E=0.0, r=rr, velocity_mismatch=0.0, min_singular_value=1.0
            ),
            s=ss,
            mismatch_along_fiber=0.0,
            dr_ds=d,
            slope=1.0,
            newton_iterations=1,
        )
        for ss, m, rr, d in zip(s, mu, r, dr_ds, strict=True)
    )
    return Continuation(
        homotopy_class=0,
        points=points,
        s_range=(s[0], s[-1]),
        complete=True,
        closes=closes,
        failure=None,
        shots=0,
        step_times=np.zeros(0),
        elapsed_s=0.0,
    )


def test_seeds_keep_sheets_of_a_fold_apart() -> None:
    """A discrete minimum of r on the sheet back from a fold, at the s of a sign-change seed on the first sheet:
    both are seeds (the old test by s alone dropped the second)."""
    s = [0.0, 0.4, 0.8, 1.0, 0.85, 0.45, 0.2]
    mu = [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
    r = [5.0, 4.0, 4.5, 4.8, 4.6, 3.0, 3.5]
    dr_ds = [-1.0, 0.5, 1.0, 2.0, 1.0, 0.3, 0.2]  # a minimum between points 0 and 1; point 5 a discrete one
    seeds = _seeds(_path(s, mu, r, dr_ds, closes=False))
    assert len(seeds) == 2
    assert seeds[0][0] == pytest.approx(0.0 + (1.0 / 1.5) * 0.4)
    assert seeds[1] == (0.45, 0.8)


def test_seeds_skip_a_discrete_minimum_already_seeded_beside_it() -> None:
    s = [0.0, 0.5, 1.0, 1.5, 2.0]
    r = [3.0, 2.0, 1.0, 2.0, 3.0]
    dr_ds = [-2.0, -1.0, -0.1, 1.0, 2.0]  # the zero between points 2 and 3 seeds the minimum at point 2
    seeds = _seeds(_path(s, [0.0] * 5, r, dr_ds, closes=False))
    assert len(seeds) == 1
    assert 1.0 < seeds[0][0] < 1.5


def test_a_given_start_whose_root_sits_on_the_noise_floor_is_solved_tighter() -> None:
    """A rest-to-rest ellipse (found by a survey of random tasks): Gauss–Newton from the catalog's class-0 root at
    the given start stalls at E = 1.74e-10, just above the noise floor it accepts (1.6e-10), so optimize_start said
    the class's solution did not close there. The evaluator now repeats such a search at a tighter τ."""
    arm = Arm.create((2.6, 3.15, 2.7))
    task = Task.from_spec("ellipse:4.06,2.63,0.62,1.22,0.05,0.07", time_law="rest-to-rest")
    problem = Problem.create(arm, task, start_on_fiber(arm, task, 2.403))
    result = optimize_start(problem, 0)
    given, star = result.given, result.optimum.point
    assert given.solution.E < 1e-10 and given.integrator_tol < problem.integrator_tol
    assert star.solution.velocity_mismatch < 1e-8
    assert star.solution.r <= given.solution.r
    assert result.homotopy_class.value == 0
