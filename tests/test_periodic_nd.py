"""The direct periodic solve for any number of links (core._periodic_nd; issue 7, item 3).

For 3 links it must land on a minimum that optimize_start lists (the same equations solved another
way); for 4 links its solutions must close θ and θ̇ under the independent solve_ivp integrator, sit on
the start fiber, and make r stationary over the fiber (the first variation's boundary term vanishes),
which a fixed-start periodic solution does not.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from redundancy_lab.core import (
    Arm,
    CircleTask,
    Problem,
    RedundancyError,
    catalog,
    optimize_start,
    periodic_solutions_nd,
    search,
    solve_periodic_nd,
    start_configuration,
)
from redundancy_lab.core._common import wrap_angle
from redundancy_lab.core._periodic_nd import _Chart
from redundancy_lab.core._reference import reference_shoot


@pytest.fixture(scope="module")
def four_link() -> Problem:
    """l = (3, 2.5, 2, 1) on Task 1 (R = 1, C = 6), θ₁, θ₂ = 0.5, −0.5, elbow up, velocity cost."""
    arm = Arm.create([3.0, 2.5, 2.0, 1.0])
    task = CircleTask.create(1.0, 6.0)
    return Problem.create(arm, task, start_configuration(arm, task, np.array([0.5, -0.5])))


@pytest.fixture(scope="module")
def four_link_listing(four_link: Problem):
    return catalog(four_link)


@pytest.fixture(scope="module")
def cheapest(four_link: Problem, four_link_listing):
    return solve_periodic_nd(four_link, four_link_listing.solutions[0].solution.mu)


def _fiber_slopes(problem: Problem, mu: np.ndarray, eps: float) -> np.ndarray:
    """Central differences of r along the fiber's chart directions at the problem's start (μ re-closed per start)."""
    chart = _Chart(problem)
    slopes = []
    for j in range(problem.arm.n - 2):
        r = []
        for sign in (1.0, -1.0):
            xi = np.zeros(problem.arm.n - 2)
            xi[j] = sign * eps
            closed = search(problem.with_start(chart.start(xi)), mu, tol=1e-11, method="newton")
            assert closed.converged, closed.message
            r.append(closed.shot.solution.r)
        slopes.append((r[0] - r[1]) / (2 * eps))
    return np.array(slopes)


def test_three_links_each_catalog_solution_reaches_a_minimum_optimize_start_lists(problem_ab: Problem) -> None:
    listing = catalog(problem_ab)
    for sol in listing.solutions:
        klass = sol.solution.homotopy_class.value
        result = solve_periodic_nd(problem_ab, sol.solution.mu)
        assert result.converged, (klass, result.message)
        minima = optimize_start(problem_ab, klass, listing=listing).minima
        match = [
            m
            for m in minima
            if abs(m.point.solution.r - result.solution.r) <= 1e-9 * m.point.solution.r
            and np.abs(wrap_angle(m.point.solution.theta0 - result.solution.theta0)).max() < 1e-7
        ]
        assert match, (klass, result.solution.r, [m.point.solution.r for m in minima])
        assert result.solution.velocity_mismatch < 1e-8 and result.solution.E < 1e-8


def test_four_links_the_solution_closes_theta_and_theta_dot_under_solve_ivp(
    four_link: Problem, four_link_listing, cheapest
) -> None:
    assert cheapest.converged, cheapest.message
    sol, star = cheapest.solution, cheapest.problem
    assert sol.mu.shape == (2,)
    assert sol.E + cheapest.E_error < 1e-8 and sol.velocity_mismatch + cheapest.velocity_error < 1e-8
    assert sol.r < four_link_listing.solutions[0].solution.r  # the start moved to where θ̇ closes too, cheaper
    tip = star.arm.terms(sol.theta0)[0][-1]
    assert np.abs(tip - np.asarray(star.task.start_point)).max() < 1e-10  # on the start fiber
    theta_dot0 = star.theta_dot0(sol.mu)
    y1 = reference_shoot(sol.theta0, theta_dot0, star.arm.lengths, star.arm.masses, star.task.radius, star.kinetic)
    assert np.abs(y1[:4] - sol.theta0).sum() < 1e-8
    assert np.linalg.norm(y1[4:8] - theta_dot0) < 1e-8
    assert y1[-1] == pytest.approx(sol.r, rel=1e-8)


def test_four_links_r_is_stationary_over_the_fiber_there_and_not_at_the_seed(
    four_link: Problem, four_link_listing, cheapest
) -> None:
    coarse = _fiber_slopes(cheapest.problem, cheapest.solution.mu, 1e-2)
    fine = _fiber_slopes(cheapest.problem, cheapest.solution.mu, 1e-3)
    # no first-order term: what is left is the difference formula's O(ε²) error (measured 2.4e-6 → 2.4e-8)
    assert np.abs(fine).max() < 1e-6 and np.abs(fine).max() < 0.05 * np.abs(coarse).max()
    at_seed = _fiber_slopes(four_link, four_link_listing.solutions[0].solution.mu, 1e-3)
    assert np.abs(at_seed).max() > 0.1  # measured −3.44 and 0.84: a fixed-start solution is not stationary


def test_the_listing_is_distinct_converged_and_cheapest_first(four_link: Problem, four_link_listing) -> None:
    found = periodic_solutions_nd(four_link, listing=four_link_listing)
    assert found.seeds == len(four_link_listing.solutions)
    assert len(found.solves) + found.duplicates + len(found.failed) == found.seeds
    assert len(found.solves) >= 3 and found.duplicates >= 1  # measured: 4 distinct, 8 duplicates, 2 not converged
    r = [s.solution.r for s in found.solves]
    assert r == sorted(r)
    assert all(s.converged for s in found.solves)
    for i, a in enumerate(found.solves):
        for b in found.solves[i + 1 :]:
            va, vb = a.problem.theta_dot0(a.solution.mu), b.problem.theta_dot0(b.solution.mu)
            differ = np.abs(wrap_angle(a.solution.theta0 - b.solution.theta0)).max() > 1e-4 or np.abs(va - vb).max() > 1e-4
            assert differ
    assert all(why for _, why in found.failed)


@pytest.mark.parametrize(("mu", "goal", "message"), [([math.nan, 0.0], 1e-8, "finite"), ([0.0, 0.0], 0.0, "positive")])
def test_bad_seeds_are_refused(four_link: Problem, mu: list[float], goal: float, message: str) -> None:
    with pytest.raises(RedundancyError, match=message):
        solve_periodic_nd(four_link, mu, goal=goal)


@pytest.mark.parametrize(("kind", "E", "accepted"), [("sigma_underflow", 1.24e-10, True), ("trap", 1.24e-10, False)])
def test_the_descent_takes_a_search_stalled_on_noise_not_a_trap(
    four_link: Problem, four_link_listing, monkeypatch: pytest.MonkeyPatch, kind: str, E: float, accepted: bool
) -> None:
    """A disc potential left one descent's Newton at E = 1.24e-10 against its 1e-10 ("σ underflow", the
    integrator's noise), which lost the seed at ξ = 0 itself; such a stall is closed enough for r and its
    gradient. A trap (e ≠ 0) still stops the descent."""
    from redundancy_lab.core import _periodic_nd

    real = _periodic_nd.search

    def stalled(*args, **kwargs):
        out = real(*args, **kwargs)
        solution = dataclasses.replace(out.shot.solution, E=E)
        return dataclasses.replace(out, status="stalled", stall_kind=kind, shot=dataclasses.replace(out.shot, solution=solution))

    monkeypatch.setattr(_periodic_nd, "search", stalled)
    descent = _periodic_nd._Descent(_Chart(four_link), four_link, four_link_listing.solutions[0].solution.mu)
    if accepted:
        r, gradient = descent(np.zeros(four_link.arm.n - 2))
        assert math.isfinite(r) and np.all(np.isfinite(gradient))
    else:
        with pytest.raises(RedundancyError, match="lost"):
            descent(np.zeros(four_link.arm.n - 2))
