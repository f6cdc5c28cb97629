"""The search for μ (eqs. 21–22 and Gauss–Newton): its behaviour, not only its answer."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from redundancy_lab.core import Arm, Cancelled, CircleTask, Problem, Shot, Shots, search, shoot, start_configuration, sweep
from redundancy_lab.core import _search as search_module


def test_paper_iteration_follows_eq_22_and_never_increases_h(problem_ab) -> None:
    result = search(problem_ab, 0.0, sigma=0.5)
    H = [h.H for h in result.history]
    assert all(b <= a for a, b in itertools.pairwise(H))
    for prev, step in itertools.pairwise(result.history):
        e_prev = shoot(problem_ab, prev.mu).e
        np.testing.assert_allclose(step.mu, prev.mu + step.sigma * (problem_ab.Z.T @ e_prev), rtol=1e-12)
    assert result.history[0].mu[0] == 0.0 and result.history[0].sigma == 0.5


def test_newton_reaches_the_same_solution_in_fewer_iterations(problem_ab) -> None:
    paper = search(problem_ab, 5.0, method="paper")
    newton = search(problem_ab, 5.0, method="newton")
    assert paper.converged and newton.converged
    assert newton.mu_f[0] == pytest.approx(paper.mu_f[0], abs=1e-7)
    assert newton.iterations < paper.iterations


def _trap_points(problem: Problem) -> np.ndarray:
    """μ where Zᵀe changes sign while E stays large: the paper's trap (section 3)."""
    sw = sweep(problem, samples=1201)
    g = (sw.shots.e @ problem.Z)[:, 0]
    i = np.nonzero((np.sign(g[1:]) != np.sign(g[:-1])) & (sw.shots.E[:-1] > 1.0))[0]
    return 0.5 * (sw.mu[i] + sw.mu[i + 1])


def test_a_start_on_the_trap_is_reported_stalled_never_converged(problem_ab) -> None:
    traps = _trap_points(problem_ab)
    assert traps.size >= 2
    result = search(problem_ab, traps[len(traps) // 2], sigma=0.5)
    assert result.status == "stalled", result.message
    assert not result.converged
    assert result.shot.solution.E > 1.0
    assert "Zᵀe" in result.message


def test_max_iter_is_reported(problem_ab) -> None:
    result = search(problem_ab, 5.0, sigma=0.5, max_iter=2)
    assert result.status == "max_iter"
    assert result.iterations == 2
    assert result.shot.solution.E > 1e-8


def test_failed_first_shot_is_reported_not_raised(problem_ab) -> None:
    result = search(problem_ab, 1e5, sigma=0.5)
    assert result.status == "failed"
    assert result.shot.solution.reason is not None and result.shot.solution.reason in result.message


def test_search_can_be_cancelled(problem_ab) -> None:
    with pytest.raises(Cancelled):
        search(problem_ab, 5.0, should_stop=lambda: True)


@pytest.mark.parametrize("method", ["paper", "newton"])
def test_four_link_arm_has_a_two_dimensional_mu(method: str) -> None:
    arm = Arm.create([2.0, 2.0, 1.5, 1.5], [1.0, 0.8, 0.6, 0.4])
    task = CircleTask.create(0.8, 5.0)
    problem = Problem.create(arm, task, start_configuration(arm, task, [0.6, -0.4]))
    result = search(problem, [0.0, 0.0], method=method, max_iter=400)
    assert result.mu_f.shape == (2,)
    assert result.converged, result.message
    assert np.abs(shoot(problem, result.mu_f).e).sum() < 1e-8


# --- Why a search stalled (SearchResult.stall_kind) ---------------------------------


def test_a_start_on_a_real_trap_is_a_trap_and_next_to_it_uphill(problem_ab) -> None:
    """At the zero of Zᵀe (refined from a sweep) eq. (22) cannot move: a trap. A little to the
    side where Zᵀe points uphill it stalls too, but that is not a trap (Zᵀe ≠ 0)."""
    from scipy.optimize import brentq

    def g(mu: float) -> float:
        return float(problem_ab.Z[:, 0] @ shoot(problem_ab, mu).e)

    points = _trap_points(problem_ab)
    guess = points[len(points) // 2]
    trap = brentq(g, guess - 0.05, guess + 0.05, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    result = search(problem_ab, trap, sigma=0.5)
    assert (result.status, result.stall_kind) == ("stalled", "trap"), result.message
    assert np.linalg.norm(problem_ab.Z.T @ result.shot.e) <= 1e-6 * np.linalg.norm(result.shot.e)
    assert result.shot.solution.E > 1.0
    kinds = set()
    for offset in (-0.01, 0.01):
        side = search(problem_ab, trap + offset, sigma=0.5)
        kinds.add(side.stall_kind)
        if side.status == "stalled":
            assert side.stall_kind == "uphill", side.message
            assert np.linalg.norm(problem_ab.Z.T @ side.shot.e) > 1e-6 * np.linalg.norm(side.shot.e)
    assert "uphill" in kinds


def test_the_issues_four_link_kinetic_stall_is_uphill_not_a_trap() -> None:
    """l = (3, 2.5, 2, 1), Task 1, θ₁, θ₂ = π/4, −0.8, kinetic energy: eq. (22) stops at μ₀ = 0."""
    arm = Arm.create([3.0, 2.5, 2.0, 1.0])
    task = CircleTask.create(1.0, 6.0)
    problem = Problem.create(arm, task, start_configuration(arm, task, [np.pi / 4, -0.8]), cost="kinetic")
    result = search(problem, [0.0, 0.0], sigma=0.5)
    assert result.status == "stalled"
    assert result.stall_kind == "uphill", result.message
    e, g = result.shot.e, problem.Z.T @ result.shot.e
    assert np.linalg.norm(g) > 0.5 * np.linalg.norm(e)  # Zᵀe is as large as e
    assert "paper's trap" not in result.message and "uphill" in result.message
    # it really is uphill: a small step along Zᵀe raises H, one against it lowers H
    assert shoot(problem, result.mu_f + 1e-4 * g).H > result.shot.H > shoot(problem, result.mu_f - 1e-4 * g).H


def test_a_tolerance_below_the_noise_floor_converges_at_the_floor(problem_ab) -> None:
    """The tolerance model: asking for less than the integrator resolves ends at its noise floor, not in a stall."""
    for method in ("paper", "newton"):
        result = search(problem_ab, 0.0, tol=1e-16, method=method)
        assert result.status == "converged" and result.stall_kind is None, result.message
        assert "noise floor" in result.message
        assert result.shot.solution.E < result.accepted_tol < 1e-9


class _Model:
    """A synthetic residual e(μ) in place of the shooter (constructed stall cases)."""

    def __init__(self, problem: Problem, residual, fails=lambda mu: False) -> None:
        self.problem = problem
        self.residual = residual
        self.fails = fails

    def shoot(self, problem: Problem, mu) -> Shot:
        mu = np.atleast_1d(np.asarray(mu, dtype=float))
        many = self.shoot_many(problem, mu[None, :])
        return many.row(0, problem)

    def shoot_many(self, problem: Problem, mus) -> Shots:
        mus = np.asarray(mus, dtype=float).reshape(-1, problem.n_mu)
        failed = np.array([bool(self.fails(m)) for m in mus])
        e = np.array([self.residual(m) for m in mus])
        e[failed] = np.nan
        N = mus.shape[0]
        return Shots(
            mu=mus,
            theta1=problem.theta0 + e,
            theta_dot1=np.zeros_like(e),
            e=e,
            E=np.abs(e).sum(axis=1),
            r=np.zeros(N),
            velocity_mismatch=np.zeros(N),
            min_singular_value=np.ones(N),
            status=failed.astype(np.int64) * 3,
            steps=np.ones(N, dtype=np.int64),
        )


def _install(monkeypatch, model: _Model) -> None:
    monkeypatch.setattr(search_module, "shoot", model.shoot)
    monkeypatch.setattr(search_module, "shoot_many", model.shoot_many)


def _perpendicular(problem: Problem) -> np.ndarray:
    """A unit vector orthogonal to every column of Z."""
    w = np.array([1.0, 0.3, -0.2])
    w -= problem.Z @ (problem.Z.T @ w)
    return w / np.linalg.norm(w)


def test_constructed_trap(problem_ab, monkeypatch) -> None:
    """e(μ) = w − Zμ with w ⊥ Z: Zᵀe = 0 at μ = 0 while e = w ≠ 0 (eq. 23 with e ≠ 0)."""
    Z, w = problem_ab.Z, _perpendicular(problem_ab)
    _install(monkeypatch, _Model(problem_ab, lambda mu: w - Z @ mu))
    result = search(problem_ab, 0.0)
    assert (result.status, result.stall_kind) == ("stalled", "trap"), result.message


def test_constructed_uphill(problem_ab, monkeypatch) -> None:
    """e(μ) = e₀ + Zμ: eq. (22) moves along Zᵀe = Zᵀe₀ + μ, which raises H for every σ."""
    Z = problem_ab.Z
    e0 = 0.4 * _perpendicular(problem_ab) + 0.7 * Z[:, 0]
    _install(monkeypatch, _Model(problem_ab, lambda mu: e0 + Z @ mu))
    result = search(problem_ab, 0.0)
    assert (result.status, result.stall_kind) == ("stalled", "uphill"), result.message
    # with the sign eq. (22) assumes (e = e₀ − Zμ) the same iteration converges
    _install(monkeypatch, _Model(problem_ab, lambda mu: Z @ (Z.T @ e0) - Z @ mu))
    assert search(problem_ab, 0.0).converged


def test_constructed_sigma_underflow(problem_ab, monkeypatch) -> None:
    """e(μ) = e₀ − Zμ is downhill along Zᵀe, but every shot away from μ₀ = 0 fails."""
    Z = problem_ab.Z
    e0 = 0.7 * Z[:, 0] + 0.1 * _perpendicular(problem_ab)
    _install(monkeypatch, _Model(problem_ab, lambda mu: e0 - Z @ mu, fails=lambda mu: bool(np.any(mu != 0.0))))
    result = search(problem_ab, 0.0)
    assert (result.status, result.stall_kind) == ("stalled", "sigma_underflow"), result.message


def test_constructed_stationary_point_of_newton(problem_ab, monkeypatch) -> None:
    """e(μ) = w + ½Zμ with w ⊥ Z: H = ½(‖w‖² + ¼μ²) has its minimum at μ = 0, where e = w ≠ 0."""
    Z, w = problem_ab.Z, _perpendicular(problem_ab)
    _install(monkeypatch, _Model(problem_ab, lambda mu: w + 0.5 * Z @ mu))
    result = search(problem_ab, 2.0, method="newton")
    assert (result.status, result.stall_kind) == ("stalled", "stationary"), result.message
    assert abs(result.mu_f[0]) < 1e-6


def test_converged_and_max_iter_searches_have_no_stall_kind(problem_ab) -> None:
    assert search(problem_ab, 0.0).stall_kind is None
    assert search(problem_ab, 5.0, max_iter=2).stall_kind is None
