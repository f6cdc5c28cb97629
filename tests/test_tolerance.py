"""The tolerance model (core._tolerance, issue 7 item 1).

Measured: class +6 at R = 1, C = 6.4 (A/B start) computes E = 1.5e-10 at the default
τ = 2e-10, but an integration at τ = 1e-13 (and solve_ivp at its tightest) gives E = 5.3e-8:
the noise floor of E is not its error. The error estimate sees it (≈ 1e-7), and the
catalog tightens the integrator for that root until its E holds with the error bar.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from redundancy_lab.app.cli import main
from redundancy_lab.core import Arm, CircleTask, Problem, catalog, continue_class, search, start_configuration
from redundancy_lab.core._reference import reference_shoot
from redundancy_lab.core._tolerance import (
    ESTIMATE_FLOOR,
    INTEGRATOR_TOL,
    STALL_TIGHTENING,
    TIGHTEST_TOL,
    ToleranceModel,
    error_estimate,
    floor_of,
    stall_retries,
)


@pytest.fixture(scope="module")
def edge() -> Problem:
    arm = Arm.create([3.0, 2.5, 2.0])
    task = CircleTask.create(1.0, 6.4)
    return Problem.create(arm, task, start_configuration(arm, task, math.pi / 4))


@pytest.fixture(scope="module")
def edge_catalog(edge: Problem):
    return catalog(edge)


def _true_E_and_r(problem: Problem, mu: float) -> tuple[float, float]:
    """E and r from solve_ivp DOP853 at rtol = 2.3e-14 (its smallest), atol = 1e-14 (core._reference).

    At rtol = atol = 1e-13 solve_ivp itself is off by 2e-10 for class +6 here.
    """
    y = reference_shoot(
        problem.theta0, problem.theta_dot0(mu), problem.arm.lengths, problem.arm.masses, 1.0, False, rtol=2.3e-14, atol=1e-14
    )
    return float(np.abs(y[:3] - problem.theta0).sum()), float(y[6])


def test_the_noise_floor_is_not_the_error(edge: Problem, edge_catalog) -> None:
    # the root of class +6 at the default τ: its computed E is at the noise floor ...
    found = search(edge, edge_catalog.by_class(6)[0].solution.mu, method="newton", tol=1e-10)
    assert found.converged and found.shot.solution.E < 1e-9
    mu = float(found.mu_f[0])
    true_E, _ = _true_E_and_r(edge, mu)
    # ... but its true E is far larger (measured 5.3e-8) ...
    assert true_E > 1e-8
    # ... and the error estimate of that shot sees it, within a factor 10
    est = error_estimate(edge, np.array([[mu]]))
    assert abs(true_E - found.shot.solution.E) <= est.theta1[0] < 10 * abs(true_E - found.shot.solution.E)


def test_catalog_tightens_high_classes_and_its_error_bars_hold(edge: Problem, edge_catalog) -> None:
    assert not edge_catalog.warnings
    classes = [s.solution.homotopy_class.value for s in edge_catalog.solutions]
    assert classes == list(range(6, -7, -1))
    plus6 = edge_catalog.by_class(6)[0]
    assert plus6.integrator_tol < INTEGRATOR_TOL  # tightened for this root
    assert edge_catalog.by_class(0)[0].integrator_tol == INTEGRATOR_TOL  # not needed for class 0
    for sol in edge_catalog.solutions[:1] + edge_catalog.solutions[-1:]:  # the two highest classes, solve_ivp
        true_E, true_r = _true_E_and_r(edge, sol.solution.mu[0])
        assert abs(true_E - sol.solution.E) <= sol.E_error
        assert abs(true_r - sol.solution.r) <= sol.r_error
        assert sol.solution.E < 1e-10 and sol.E_error < 5e-10


def test_a_tolerance_below_the_floor_ends_at_the_floor(problem_ab: Problem) -> None:
    result = search(problem_ab, 5.0, method="newton", tol=1e-16, max_iter=40)
    assert result.converged, result.message
    assert "noise floor" in result.message
    assert result.accepted_tol > 1e-16
    assert result.shot.solution.E < result.accepted_tol < 1e-9
    # the same for the corrector: a turn at an impossible tolerance completes
    path = continue_class(problem_ab, mu0=0.0, steps=6, turns=0.25, tol=1e-16)
    assert path.complete, path.failure
    assert all(p.accepted_E > p.solution.E for p in path.points)


def test_model_arithmetic(problem_ab: Problem) -> None:
    model = ToleranceModel()
    assert model.floor(400) > model.floor(40) > 0
    assert model.floor(40) == pytest.approx(model.noise_per_step * INTEGRATOR_TOL * 40, rel=1e-3)
    assert model.accept(1e-6, 40) == 1e-6
    assert model.accept(1e-16, 40) == model.floor(40)
    # tightening is proportional to the error to remove (floor taken off), clipped to TIGHTEST_TOL
    assert model.tightened(1e-10, ESTIMATE_FLOOR + 1e-8) == pytest.approx(INTEGRATOR_TOL * 0.1 * 1e-2)
    assert model.tightened(1e-10, 1.0) == TIGHTEST_TOL
    assert model.tightened(1e-10, ESTIMATE_FLOOR / 2) == INTEGRATOR_TOL
    assert floor_of(problem_ab.with_integrator_tol(1e-12), 40) < floor_of(problem_ab, 40)
    assert problem_ab.with_integrator_tol(1e-20).integrator_tol == TIGHTEST_TOL
    assert problem_ab.with_integrator_tol(1e-12).with_start(problem_ab.theta0).integrator_tol == 1e-12


def test_stall_retries_step_down_to_the_tightest_tolerance(problem_ab: Problem) -> None:
    # one rule for every corrector that stalls on the integrator's noise: τ/10 per retry, the last at TIGHTEST_TOL
    taus = [p.integrator_tol for p in stall_retries(problem_ab)]
    assert taus[:-1] == pytest.approx([INTEGRATOR_TOL / STALL_TIGHTENING**k for k in range(1, len(taus))], rel=1e-12)
    assert taus[-1] == TIGHTEST_TOL and taus[-2] > TIGHTEST_TOL and len(taus) == 4  # 2e-11, 2e-12, 2e-13, 1e-13
    assert all(p.theta0 is problem_ab.theta0 or np.array_equal(p.theta0, problem_ab.theta0) for p in stall_retries(problem_ab))
    assert list(stall_retries(problem_ab.with_integrator_tol(TIGHTEST_TOL))) == []


@pytest.mark.parametrize("klass", [1, 2, -2])
def test_issue_examples_continue_and_optimize(capsys: pytest.CaptureFixture[str], klass: int) -> None:
    # `continue --class 1` stopped at s ≈ 1.76 and `optimize-start --class 1|2|-2` exited 2 (issue 7)
    assert main(["continue", "--class", str(klass), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["complete"] and out["closes"]
    assert main(["optimize-start", "--class", str(klass), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["homotopy_class"] == klass
    assert out["velocity_mismatch"] < 1e-8
    assert out["E_error"] < 1e-9 and out["velocity_error"] < 1e-9
