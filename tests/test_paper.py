"""The paper's numbers, recomputed (the README's Conventions list them and what the paper leaves out).

Tolerances are the printed rounding: a value printed with d decimals must agree to
half a unit in its last digit. Known differences (D, the kinetic costs) are checked
at the tolerance the README states, not tuned away.
"""

from __future__ import annotations

import numpy as np
import pytest

from redundancy_lab.core import Problem, search, shoot
from redundancy_lab.core._reference import reference_shoot
from redundancy_lab.core._shoot import cost_along

from .conftest import PRINTED_THETA0_AB, PRINTED_THETA0_CD


def half_unit(printed: str) -> float:
    """Half a unit in the last printed digit."""
    return 0.5 * 10.0 ** -len(printed.split(".")[1])


@pytest.mark.parametrize(
    ("fixture", "printed_theta0", "printed_mm", "printed_z"),
    [
        ("problem_ab", PRINTED_THETA0_AB, "15.24", ("0.317", "-0.644", "0.696")),
        ("problem_cd", PRINTED_THETA0_CD, "9.85", ("0.4843", "-0.5366", "-0.6910")),
    ],
)
def test_start_configuration_manipulability_and_null_vector(request, fixture, printed_theta0, printed_mm, printed_z) -> None:
    problem: Problem = request.getfixturevalue(fixture)
    np.testing.assert_allclose(problem.theta0, printed_theta0, atol=5e-5)
    assert abs(problem.manipulability - float(printed_mm)) <= half_unit(printed_mm)
    for z, p in zip(problem.Z[:, 0], printed_z):
        assert abs(z - float(p)) <= half_unit(p), (problem.Z[:, 0], printed_z)


@pytest.mark.parametrize(
    ("fixture", "mu0", "expected", "tolerance"),
    [
        ("problem_ab", 0.0, -0.034507, 5e-7),  # A, printed −0.0345
        ("problem_ab", 5.0, 4.88272, 5e-6),  # B
        ("problem_cd", 0.0, -0.004345, 5e-7),  # C
        ("problem_cd", -6.0, -6.4765, 1e-3),  # D: −6.47615 here, −6.4765 printed (README, Conventions)
    ],
    ids=["A", "B", "C", "D"],
)
def test_paper_search_reproduces_mu_f(request, fixture, mu0, expected, tolerance) -> None:
    problem: Problem = request.getfixturevalue(fixture)
    result = search(problem, mu0, sigma=0.5)
    assert result.status == "converged", result.message
    assert result.shot.solution.E < 1e-8
    assert abs(result.mu_f[0] - expected) <= tolerance, result.mu_f


def test_kinetic_energy_solution_and_costs(problem_ab, problem_ab_kinetic) -> None:
    kinetic = search(problem_ab_kinetic, 0.0, sigma=0.5)
    assert kinetic.converged, kinetic.message
    assert abs(kinetic.mu_f[0] - 0.00971) <= 5e-6
    # costs: printed 35.088 (its own) and 36.824 (along A); ~0.7% higher here, as the README says
    assert kinetic.shot.solution.r == pytest.approx(35.088, rel=0.01)
    a = search(problem_ab, 0.0, sigma=0.5)
    along_a = cost_along(problem_ab, a.mu_f, "kinetic")
    assert along_a == pytest.approx(36.824, rel=0.01)
    # the kinetic-energy solution is the cheaper one in kinetic energy (section 4)
    assert kinetic.shot.solution.r < along_a


@pytest.mark.parametrize("method", ["paper", "newton"])
@pytest.mark.parametrize("fixture", ["problem_ab", "problem_ab_kinetic"])
def test_search_result_closes_the_cycle_under_an_independent_integrator(request, fixture, method) -> None:
    problem: Problem = request.getfixturevalue(fixture)
    result = search(problem, 0.0, method=method)
    assert result.converged
    y1 = reference_shoot(
        problem.theta0,
        result.shot.theta_dot0,
        problem.arm.lengths,
        problem.arm.masses,
        problem.task.radius,
        problem.kinetic,
    )
    assert np.abs(y1[: problem.arm.n] - problem.theta0).sum() < 1e-7
    assert y1[-1] == pytest.approx(result.shot.solution.r, rel=1e-8)


def test_theta_dot_is_not_periodic_although_the_paper_says_it_follows(problem_ab) -> None:
    """Section 3 claims θ̇(t₁) = θ̇(t₀) once θ(t₁) = θ(t₀); solution A shows otherwise."""
    a = search(problem_ab, 0.0)
    assert a.converged
    assert a.shot.solution.velocity_mismatch > 1e-2
    again = shoot(problem_ab, a.mu_f)
    assert again.solution.velocity_mismatch == pytest.approx(a.shot.solution.velocity_mismatch, rel=1e-9)
