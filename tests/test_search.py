"""The search for μ (eqs. 21–22 and Gauss–Newton): its behaviour, not only its answer."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from redundancy_lab.core import Arm, Cancelled, CircleTask, Problem, search, shoot, start_configuration, sweep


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
    assert result.shot.E > 1.0
    assert "Zᵀe" in result.message


def test_max_iter_is_reported(problem_ab) -> None:
    result = search(problem_ab, 5.0, sigma=0.5, max_iter=2)
    assert result.status == "max_iter"
    assert result.iterations == 2
    assert result.shot.E > 1e-8


def test_failed_first_shot_is_reported_not_raised(problem_ab) -> None:
    result = search(problem_ab, 1e5, sigma=0.5)
    assert result.status == "failed"
    assert result.shot.reason is not None and result.shot.reason in result.message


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
