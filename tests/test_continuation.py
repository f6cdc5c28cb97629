"""Topological lifting and continuation along the start fiber (core._continuation)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from redundancy_lab.core import Problem, RedundancyError, search
from redundancy_lab.core._continuation import (
    Continuation,
    _Corrector,
    _seen_fold,
    branch_jump,
    continue_class,
    continue_to,
    lift,
)
from redundancy_lab.core._fiber import fiber_coordinate, start_on_fiber
from redundancy_lab.core._homotopy import homotopy_class
from redundancy_lab.core._shoot import shoot_many
from redundancy_lab.core._tolerance import STALLED_E_LIMIT


def _mu_f(problem: Problem, mu0: float) -> float:
    result = search(problem, mu0, sigma=0.5, tol=1e-10, max_iter=400)
    assert result.converged, result.message
    return float(result.mu_f[0])


@pytest.fixture(scope="module")
def turn_a(problem_ab: Problem) -> Continuation:
    """Class 0 (solution A) followed once round the start fiber."""
    return continue_class(problem_ab, mu0=0.0, steps=48)


def test_lift_a_to_c(problem_ab: Problem, problem_cd: Problem, theta0_cd: np.ndarray) -> None:
    result = lift(problem_ab, 0.0, theta0_cd)
    assert result.source.solution.mu[0] == pytest.approx(_mu_f(problem_ab, 0.0), abs=1e-9)
    assert result.target.solution.mu[0] == pytest.approx(_mu_f(problem_cd, 0.0), abs=1e-9)
    assert round(result.target.solution.mu[0], 6) == -0.004345  # the paper's C
    assert result.source.solution.homotopy_class.value == 0 and result.target.solution.homotopy_class.value == 0
    assert result.agree is True
    # continuing A along the fiber to the C/D start ends on C: the paper's lift is the topological one here
    assert result.continued is not None and result.continued.complete
    assert result.continued_agrees is True
    assert result.continued.points[-1].s == pytest.approx(fiber_coordinate(problem_cd.arm, problem_cd.task, theta0_cd))


def test_lift_of_b_lands_in_class_of_b_not_on_d(problem_ab: Problem, problem_cd: Problem, theta0_cd: np.ndarray) -> None:
    result = lift(problem_ab, 5.0, theta0_cd)
    d_class = homotopy_class(problem_cd, _mu_f(problem_cd, -6.0)).value
    assert result.source.solution.homotopy_class.value == -1
    assert result.target.solution.homotopy_class.value == -1 != d_class  # μ₀ = 5 lifts B to class −1, D is class +1
    assert result.agree is True and result.continued_agrees is True


def test_lift_rejects_a_target_off_the_start_point(problem_ab: Problem) -> None:
    with pytest.raises(RedundancyError, match="away from the start point"):
        lift(problem_ab, 0.0, [0.1, 0.2, 0.3])


def test_full_turn_keeps_the_class_and_closes(turn_a: Continuation) -> None:
    assert turn_a.complete and turn_a.failure is None
    assert turn_a.closes is True
    assert {p.solution.homotopy_class.value for p in turn_a.points} == {0}
    # every point reaches the requested 1e-10 or, where the integrator cannot resolve that, its noise floor
    assert all(p.accepted_E > p.solution.E for p in turn_a.points)
    assert all(p.accepted_E == max(1e-10, p.accepted_E) < 5e-10 for p in turn_a.points)
    assert turn_a.s[-1] - turn_a.s[0] == pytest.approx(2 * math.pi)
    assert turn_a.mu_f[0] == pytest.approx(-0.0345067, abs=1e-6)
    assert float(np.mean(turn_a.step_times)) < 0.5


def test_continuation_reaches_c_from_a(problem_ab: Problem, problem_cd: Problem, theta0_cd: np.ndarray) -> None:
    s_c = fiber_coordinate(problem_cd.arm, problem_cd.task, theta0_cd)
    path = continue_to(problem_ab, _mu_f(problem_ab, 0.0), s_c, steps=12)
    assert path.complete
    assert path.points[-1].solution.mu[0] == pytest.approx(_mu_f(problem_cd, 0.0), abs=1e-8)
    assert np.allclose(path.points[-1].solution.theta0, theta0_cd, atol=1e-12)


def test_velocity_mismatch_lies_along_the_fiber_and_is_dr_ds(turn_a: Continuation) -> None:
    for p in turn_a.points:
        assert abs(abs(p.mismatch_along_fiber) - p.solution.velocity_mismatch) < 1e-8  # all of θ̇(t₁) − θ̇(t₀) is along the fiber
    # first variation of r against a finite difference of r(s) on the continuation
    s, r, dr = turn_a.s, turn_a.r, turn_a.dr_ds
    centred = (r[2:] - r[:-2]) / (s[2:] - s[:-2])
    assert np.max(np.abs(centred - dr[1:-1])) < 0.06 * np.max(np.abs(dr))  # O(Δs²) with Δs = 2π/48
    # θ̇ is periodic too where r(s) is stationary: a minimum and a maximum each half turn
    zeros = turn_a.periodic_velocity_points()
    assert zeros.size == 4
    assert np.min(turn_a.velocity_mismatch) < 0.1 * np.max(turn_a.velocity_mismatch)


@pytest.mark.parametrize("fixture", ["problem_ab", "problem_ab_kinetic"])
def test_dr_ds_is_the_first_variation_of_r(fixture: str, request: pytest.FixtureRequest) -> None:
    """dr/ds = (θ̇(t₁) − θ̇(t₀))ᵀ M dθ₀/ds (the boundary term of the Euler–Lagrange variation), both costs."""
    problem: Problem = request.getfixturevalue(fixture)
    short = continue_class(problem, mu0=0.0, steps=4, turns=4e-4)  # Δs ≈ 6e-4
    s, r, dr = short.s, short.r, short.dr_ds
    centred = (r[2:] - r[:-2]) / (s[2:] - s[:-2])
    assert np.allclose(centred, dr[1:-1], rtol=1e-4, atol=1e-6)


def test_kinetic_continuation_steps(problem_ab_kinetic: Problem) -> None:
    path = continue_class(problem_ab_kinetic, klass=0, steps=8, turns=0.25)
    assert path.complete and {p.solution.homotopy_class.value for p in path.points} == {0}
    assert path.points[0].solution.mu[0] == pytest.approx(0.00971, abs=5e-6)
    assert path.closes is None  # not a full turn


def test_failure_is_reported_not_raised(problem_ab: Problem, monkeypatch: pytest.MonkeyPatch) -> None:
    s0 = fiber_coordinate(problem_ab.arm, problem_ab.task, problem_ab.theta0)
    from redundancy_lab.core import _continuation

    real = _continuation.start_on_fiber

    def fenced(arm: object, task: object, s: float) -> np.ndarray:
        if s > s0 + 1.0:
            raise RedundancyError("fenced off for the test")
        return real(arm, task, s)

    monkeypatch.setattr(_continuation, "start_on_fiber", fenced)
    path = continue_class(problem_ab, mu0=0.0, steps=12)
    assert not path.complete and path.closes is None
    assert "fenced off" in (path.failure or "") and f"{path.points[-1].s:.6g}" in (path.failure or "")
    assert path.points[-1].s <= s0 + 1.0


def test_seed_errors(problem_ab: Problem) -> None:
    with pytest.raises(RedundancyError, match="either"):
        continue_class(problem_ab)
    with pytest.raises(RedundancyError, match="class 9"):
        continue_class(problem_ab, klass=9, steps=2)


@pytest.fixture(scope="module")
def strong_disc(problem_ab: Problem) -> Problem:
    """Task 1 from A/B with a disc that solution A's elbow sweeps through, weighted ρ = 50."""
    return Problem.create(
        problem_ab.arm, problem_ab.task, problem_ab.theta0, rho=50.0, potential="obstacles", obstacles=[(2.845, 0.95, 0.12)]
    )


@pytest.mark.parametrize(("s", "mu"), [(0.3346, 15.8), (0.33496, 15.788)])
def test_a_corrector_stalled_on_noise_tightens_instead_of_failing(strong_disc: Problem, s: float, mu: float) -> None:
    """Class 0 of ``strong_disc`` near s = 0.335: at its default τ Newton stalls far above 1e-10 (the computed
    δ(μ) is rougher than the floor model says); the corrector repeats the solve at tighter τ and closes."""
    at = strong_disc.with_start(start_on_fiber(strong_disc.arm, strong_disc.task, s))
    plain = _Corrector(at, s)._iterate(mu, 1e-10)
    assert plain[4] is not None and plain[5], "at the default τ the iteration should stall (else this tests nothing)"
    assert plain[1] > 1e-9
    corrector = _Corrector(at, s)
    mu_f, closure, _, _, why = corrector.solve(mu, 1e-10)
    assert why is None
    tau = corrector.problem.integrator_tol
    assert tau < at.integrator_tol
    assert closure <= max(1e-10, corrector.goal) <= STALLED_E_LIMIT
    # the point is the tightened solve's: shooting its μ again at that τ reproduces its E
    again = shoot_many(at.with_integrator_tol(tau), np.array([[mu_f]]))
    assert float(again.E[0]) == pytest.approx(closure, rel=1e-6, abs=1e-13)
    assert abs(mu_f - plain[0]) < 1e-6


def test_continuation_with_a_strong_disc_goes_past_the_stall(strong_disc: Problem) -> None:
    """Before the stalled corrector tightened, class 0 here stopped at s = 0.3345 ("Newton did not reach E < 1e-10");
    now it goes on to the fold at s ≈ 0.80, where dδ/dμ → 0. Half a turn, so the fold is not passed (that is for a
    full turn, tests/test_folds.py; past it this class meanders through a dozen folds)."""
    turn = continue_class(strong_disc, mu0=0.0, steps=36, turns=0.5)
    assert turn.points[-1].s > 0.5
    assert not turn.complete and turn.failure is not None and "a fold" in turn.failure
    assert abs(turn.points[-1].slope) < 0.05 * abs(turn.points[0].slope)
    assert all(p.solution.E <= STALLED_E_LIMIT for p in turn.points)
    assert all(p.solution.homotopy_class.value == 0 for p in turn.points)
    assert turn.folds == ()


def test_a_fold_met_again_is_recognised_modulo_a_turn() -> None:
    """A path that reaches a fold it passed before has left the curve through its seed (which passes each fold
    once before it closes): the same s modulo 2π and the same μ_f to 1e-4."""
    folds = [(0.797, 7.2068), (-1.4683, -4.1994)]
    assert _seen_fold(folds, (0.797 + 2 * math.pi + 5e-5, 7.2068 + 1e-4)) == folds[0]
    assert _seen_fold(folds, (-1.4683, -4.1994 * (1 + 1e-3))) is None  # another μ_f: another fold
    assert _seen_fold(folds, (-1.4683 + 1e-3, -4.1994)) is None


def test_a_step_onto_another_solution_of_the_class_is_refused(problem_ab: Problem) -> None:
    """With a disc (4.5, −1.5, 0.5) at ρ = 1, class 0 holds several solutions near s = 1.63, and a 32-step
    continuation used to land on another of them (r jumped by 5.1 where dr/ds predicted 0.0004), then went on
    "complete". Now such a step is halved like any failed one, and the fold that the jump passed over is passed by
    pseudo-arclength continuation instead.

    Beyond s ≈ 1.47 the class's solutions lie closer together than a step can tell apart (a catalog at s = 1.48
    lists three within 0.01 in μ whose r differ by 0.7), so which of them the path follows there depends on the
    last bits of the arithmetic (an AVX2 and an AVX-512 machine take different ones, with jumps in r below what
    the branch test allows a step that long). What holds on every machine: up to there r is what its slope
    integrates to, every step in s passes the branch test, and the fold at s = 1.626 is found."""
    problem = Problem.create(
        problem_ab.arm, problem_ab.task, problem_ab.theta0, rho=1.0, potential="obstacles", obstacles=[(4.5, -1.5, 0.5)]
    )
    turn = continue_class(problem, klass=0, steps=32)
    s = np.array([p.s for p in turn.points])
    r = np.array([p.solution.r for p in turn.points])
    slope = np.array([p.dr_ds for p in turn.points])
    separate = int(np.argmax(s >= 1.45))  # the first point among the close solutions
    assert separate > 10 and np.all(np.diff(s[: separate + 1]) > 0)
    integrated = r[0] + np.concatenate([[0.0], np.cumsum(0.5 * np.diff(s) * (slope[1:] + slope[:-1]))])
    assert np.abs(integrated - r)[:separate].max() < 0.02 * np.ptp(r)
    steps_in_s = [i for i in range(1, len(s)) if turn.points[i - 1].slope * turn.points[i].slope > 0]
    assert all(branch_jump(turn.points[:i], turn.points[i]) is None for i in steps_in_s)
    assert turn.folds and turn.folds[0][0] == pytest.approx(1.626, abs=2e-3)
    assert all(p.solution.homotopy_class.value == 0 for p in turn.points)
    assert turn.complete or turn.failure


def test_branch_jump_reads_r_against_its_slope(turn_a: Continuation) -> None:
    path, b = turn_a.points[:4], turn_a.points[4]
    assert branch_jump(path, b) is None
    moved = dataclasses.replace(b, solution=dataclasses.replace(b.solution, r=b.solution.r + 1.0))
    why = branch_jump(path, moved)
    assert why is not None and "jumped to another solution" in why


def test_branch_jump_reads_mu_against_its_slope(turn_a: Continuation) -> None:
    """μ_f must move as dμ/ds says, or the step passed over a bend of the branch (where r can stay put)."""
    path, b = turn_a.points[:4], turn_a.points[4]
    assert all(math.isfinite(p.mu_slope) for p in turn_a.points)
    step = b.s - path[-1].s
    shifted = b.solution.mu + 3.0 * abs(step) * (1.0 + abs(b.mu_slope))
    moved = dataclasses.replace(b, solution=dataclasses.replace(b.solution, mu=shifted))
    why = branch_jump(path, moved)
    assert why is not None and "passed over a bend" in why
