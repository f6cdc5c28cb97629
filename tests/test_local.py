"""The local resolved-rate scheme of eq. (18) against the global solution (issue 3).

Measured on Task 1 from the A/B start (θ₁ = π/4): with y = 0 the pseudoinverse drifts
0.0119 rad in the first cycle and a little more each cycle (0.0653 after 5, 0.149 after
10; it settles near 3.48 after about 50 cycles, on the other elbow branch), because
eq. (18) has no term that brings θ back. The global solution closes to the kernel's
round-off, and re-planned every cycle its drift stays below 1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest

from redundancy_lab.core import Problem, RedundancyError
from redundancy_lab.core._local import (
    criterion_gradient,
    global_cycles,
    local_scheme,
    manipulability_gradient,
    manipulability_measure,
)

CYCLES = 5


@pytest.fixture(scope="module")
def pseudoinverse_run(problem_ab: Problem):
    """y = 0 for 5 cycles."""
    return local_scheme(problem_ab, CYCLES, samples_per_cycle=2)


def test_pseudoinverse_drifts_and_the_drift_grows(pseudoinverse_run) -> None:
    drift = pseudoinverse_run.drift
    assert drift[0] == pytest.approx(0.01187, abs=2e-5)
    assert drift[-1] == pytest.approx(0.06532, abs=2e-5)
    # the arm walks along the start fiber in one direction: the drift grows every cycle
    assert np.all(np.diff(drift) > 0.01)


def test_local_scheme_is_integrated_accurately(problem_ab: Problem, pseudoinverse_run) -> None:
    # no task feedback in eq. (18): the tip error is the integration error alone
    assert max(c.tip_error for c in pseudoinverse_run.cycles) < 1e-11
    coarse = local_scheme(problem_ab, 2, rtol=1e-10, samples_per_cycle=2)
    assert np.abs(coarse.drift - pseudoinverse_run.drift[:2]).max() < 1e-9
    assert coarse.cycles[0].cost_velocity == pytest.approx(pseudoinverse_run.cycles[0].cost_velocity, rel=1e-9)


def test_local_costs_are_above_the_global_ones(problem_ab: Problem, pseudoinverse_run) -> None:
    glob = global_cycles(problem_ab, 2)
    assert glob.r == pytest.approx(2.633963, abs=1e-6)
    # the quadrature of the other cost (Simpson on 2001 samples) agrees with the README's Conventions (≈37.09)
    assert glob.cost_kinetic == pytest.approx(37.0929, abs=1e-3)
    assert pseudoinverse_run.cycles[0].cost_velocity > glob.cost_velocity


@pytest.mark.parametrize("fixture", ["problem_ab", "problem_ab_kinetic"])
def test_global_solution_drift_is_its_closure_error(request: pytest.FixtureRequest, fixture: str) -> None:
    problem = request.getfixturevalue(fixture)
    glob = global_cycles(problem, CYCLES)
    assert glob.E < 1e-9
    per_cycle = np.diff(np.concatenate([[0.0], glob.drift]))
    assert np.all(np.abs(per_cycle) <= 1e-7)
    assert glob.drift[-1] <= 1e-7
    # θ̇(t₁) ≠ θ̇(t₀), so integrating on without a restart leaves the cycle
    assert glob.velocity_mismatch > 0.1
    assert glob.drift_continued[0] < 1e-9
    assert glob.drift_continued[1] > 0.1


def test_fixed_mu_restart_amplifies_the_closure_error(problem_ab: Problem) -> None:
    glob = global_cycles(problem_ab, 8)
    ratio = glob.drift_fixed_mu[-1] / glob.drift_fixed_mu[-2]
    assert 1.3 < ratio < 2.2  # measured ≈ 1.72 per cycle: the return map at fixed μ_f is unstable
    assert glob.drift_fixed_mu[-1] < 1e-8


def test_manipulability_gradient_is_exact_and_raises_w(problem_ab: Problem) -> None:
    lengths = problem_ab.arm.lengths
    theta = problem_ab.theta0
    assert float(np.real(manipulability_measure(theta, lengths))) == pytest.approx(problem_ab.manipulability, rel=1e-12)
    grad = manipulability_gradient(theta, lengths)
    h = 1e-6

    def w(th: np.ndarray) -> float:
        return float(np.real(manipulability_measure(th, lengths)))

    fd = np.array([(w(theta + h * e) - w(theta - h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(grad, fd, rtol=1e-7, atol=1e-8)
    grad_h = criterion_gradient("manipulability")(theta, lengths)
    Z = problem_ab.Z[:, 0]
    step = -(Z * (Z @ grad_h))  # −α(I − J⁺J)∇H with α = 1
    assert step @ grad > 0.0  # the null-space motion raises w


def test_gradient_variants_differ_from_the_pseudoinverse(problem_ab: Problem, pseudoinverse_run) -> None:
    manip = local_scheme(problem_ab, 2, gradient="manipulability", gain=1.0, samples_per_cycle=2)
    assert abs(manip.drift[0] - pseudoinverse_run.drift[0]) > 0.1  # measured 0.431 against 0.0119
    assert manip.cycles[0].min_manipulability > pseudoinverse_run.cycles[0].min_manipulability
    home = local_scheme(problem_ab, 2, gradient="home", gain=1.0, samples_per_cycle=2)
    assert np.all(home.drift < 0.2 * pseudoinverse_run.drift[:2])  # held near θ_home = θ(t₀): 0.0014, 0.0018
    np.testing.assert_allclose(home.home, problem_ab.theta0)


def test_kinetic_cost_uses_the_inertia_weighted_pseudoinverse(problem_ab: Problem, problem_ab_kinetic: Problem) -> None:
    from redundancy_lab.core._local import _rate, criterion_gradient

    grad_h = criterion_gradient("none")
    plain, M = _rate(0.0, problem_ab.theta0, problem_ab, grad_h, 0.0, False)
    weighted, _ = _rate(0.0, problem_ab.theta0, problem_ab, grad_h, 0.0, True)
    J = problem_ab.arm.jacobian(problem_ab.theta0)
    np.testing.assert_allclose(J @ weighted, J @ plain, atol=1e-12)  # both track ẋ(t₀)
    assert weighted @ M @ weighted < plain @ M @ plain  # J_M⁺ẋ has the least kinetic energy
    assert plain @ plain < weighted @ weighted  # J⁺ẋ the least ‖θ̇‖
    run = local_scheme(problem_ab_kinetic, 1, samples_per_cycle=2)
    assert run.weighted
    # measured: the instantaneous kinetic-energy minimiser walks 3.37 rad along the fiber in one cycle
    assert run.cycles[0].drift == pytest.approx(3.368, abs=2e-3)
    assert run.cycles[0].tip_error < 1e-11


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gradient": "nope"}, "gradient must be one of"),
        ({"gradient": "manipulability", "gain": -1.0}, "gain"),
        ({"gradient": "home", "home": [1.0, 2.0]}, "needs 3 values"),
        ({"gradient": "none", "home": [1.0, 2.0, 3.0]}, "only used by the home"),
        ({"cycles": 0}, "positive integer"),
    ],
)
def test_bad_input(problem_ab: Problem, kwargs: dict, match: str) -> None:
    kwargs = {"cycles": 1, **kwargs}
    cycles = kwargs.pop("cycles")
    with pytest.raises(RedundancyError, match=match):
        local_scheme(problem_ab, cycles, **kwargs)
