"""Shots from per-sample starts and follower lanes (core._lanes), and the direct periodic solve that uses them.

A follower takes its lead's DOP853 steps, so (follower − lead)/h is a difference quotient of the lead's
discrete one-period map: it must agree with central differences of separately adaptive shots to their
accuracy, and the lead itself must be untouched by its followers. The kernel's winding over the accepted
steps must give the homotopy class that core._homotopy computes from a dense trajectory.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.core import Problem, catalog, fiber_coordinate, homotopy_class, shoot_many, solve_periodic
from redundancy_lab.core._lanes import FiberMath, fiber_starts, shoot_starts
from redundancy_lab.core._periodic import _Map, solve_periodic_differences


def _starts(problem: Problem, mus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    th = np.repeat(problem.theta0[None, :], len(mus), axis=0)
    return th, problem.theta_dot_particular[None, :] - mus[:, None] * problem.Z[:, 0][None, :]


def test_shots_from_starts_equal_the_batched_shooter(problem_ab: Problem) -> None:
    mus = np.array([-10.0, -0.0345067, 0.0, 4.88272, 10.5])
    th, vel = _starts(problem_ab, mus)
    here = shoot_starts(problem_ab, th, vel)
    ref = shoot_many(problem_ab, mus)
    np.testing.assert_array_equal(here.steps, ref.steps)  # the same step sequences
    np.testing.assert_allclose(here.theta1, ref.theta1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(here.theta_dot1, ref.theta_dot1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(here.r, ref.r, rtol=1e-12)


def test_a_lead_is_untouched_by_its_followers(problem_ab: Problem) -> None:
    mus = np.array([0.3, 0.3 + 1e-7, 0.3 - 0.5, 0.3 + 0.5])
    th, vel = _starts(problem_ab, mus)
    alone = shoot_starts(problem_ab, th[:1], vel[:1])
    group = shoot_starts(problem_ab, th, vel, lead=[0, 0, 0, 0])
    np.testing.assert_array_equal(group.theta1[0], alone.theta1[0])
    np.testing.assert_array_equal(group.r[0], alone.r[0])
    assert np.all(group.steps == alone.steps[0])  # followers report their lead's steps
    # a follower far from its lead is still an accurate shot (its own adaptive shot differs at the tolerance level)
    own = shoot_starts(problem_ab, th[2:], vel[2:])
    np.testing.assert_allclose(group.theta1[2:], own.theta1, atol=1e-7)


def test_follower_derivatives_agree_with_central_differences(problem_ab: Problem) -> None:
    # ∂F/∂(s, μ) of F(s, μ) = (θ(t₁) − θ₀(s), θ̇(t₁) − θ̇₀(s, μ)) at solution A's (s, μ)
    s0 = fiber_coordinate(problem_ab.arm, problem_ab.task, problem_ab.theta0)
    mu = -0.0345067
    h = 1e-7
    starts = fiber_starts(problem_ab, [s0, s0 + h])
    th = starts.theta0[[0, 1, 0]]
    vel = starts.particular[[0, 1, 0]] - np.array([mu, mu, mu + h])[:, None] * starts.Z[[0, 1, 0]]
    group = shoot_starts(problem_ab, th, vel, lead=[0, 0, 0])
    F = np.concatenate([group.theta1 - th, group.theta_dot1 - vel], axis=1)
    lanes = np.stack([(F[1] - F[0]) / h, (F[2] - F[0]) / h], axis=1)
    _, _, central, _ = _Map(problem_ab).jacobian(s0, mu)  # separate adaptive shots, h = 1e-5
    np.testing.assert_allclose(lanes, central, rtol=0, atol=2e-5 * np.abs(central).max())


def test_fiber_math_matches_the_fiber_module(problem_ab: Problem) -> None:
    s = np.linspace(-math.pi, math.pi, 37)
    fm = FiberMath(problem_ab)
    a, b = fiber_starts(problem_ab, s), fm.starts(list(s))
    np.testing.assert_allclose(a.theta0, b.theta0, atol=1e-14)
    np.testing.assert_allclose(a.particular, b.particular, atol=1e-13)
    np.testing.assert_allclose(a.Z, b.Z, atol=1e-14)
    at = problem_ab.with_start(b.theta0[5])
    np.testing.assert_allclose(b.Z[5], at.Z[:, 0], atol=1e-14)
    np.testing.assert_allclose(b.particular[5], at.theta_dot_particular, atol=1e-13)
    back = np.array([fm.coordinate(row) for row in b.theta0[1:-1]])
    np.testing.assert_allclose(back, s[1:-1], atol=1e-12)


def test_winding_over_the_steps_is_the_homotopy_class(problem_ab: Problem) -> None:
    listing = catalog(problem_ab)
    mus = np.array([sol.solution.mu[0] for sol in listing.solutions])
    th, vel = _starts(problem_ab, mus)
    shots = shoot_starts(problem_ab, th, vel)
    assert np.all(shots.largest_turn < math.pi / 4)
    for sol, turns in zip(listing.solutions, shots.turns, strict=True):
        assert abs(turns - round(turns)) < 1e-6
        assert round(turns) == sol.solution.homotopy_class.value == homotopy_class(problem_ab, sol.solution.mu).value


def test_direct_solve_by_lanes_and_by_differences_agree(problem_ab: Problem) -> None:
    s0 = fiber_coordinate(problem_ab.arm, problem_ab.task, problem_ab.theta0)
    lanes = solve_periodic(problem_ab, s0, -0.0345067)
    differences = solve_periodic_differences(problem_ab, s0, -0.0345067)
    assert lanes.converged and differences.converged
    assert "follower lanes" in lanes.message
    assert lanes.s == pytest.approx(differences.s, abs=1e-9)
    assert lanes.shot.solution.r == pytest.approx(differences.shot.solution.r, abs=1e-9)
    assert lanes.iterations <= differences.iterations  # measured: 4 and 4 (one compiled call per iteration, not three)
    # the central Jacobian at the solution from follower lanes against separate shots (measured 4e-10 relative; on
    # every minimum of Task 1's classes, both costs, ≤ 2e-8)
    np.testing.assert_allclose(lanes.jacobian, differences.jacobian, rtol=0, atol=1e-6 * np.abs(differences.jacobian).max())
    # the fallback's secant update of ∂F/∂s (one compiled call per iteration) reaches the same solution
    secant = solve_periodic_differences(problem_ab, s0, -0.0345067, secant=True)
    assert secant.converged
    assert secant.s == pytest.approx(differences.s, abs=1e-9)
    assert secant.shot.solution.r == pytest.approx(differences.shot.solution.r, abs=1e-9)
