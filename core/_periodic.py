"""The direct periodic solve: θ and θ̇ periodic, for the start-fiber coordinate s and μ together.

For the 3-link arm a fully periodic solution of a task is a start θ₀(s) on the start
fiber f⁻¹(x(t₀)) (:mod:`core._fiber`) and a μ with

    F(s, μ) = ( θ(t₁) − θ₀(s),  θ̇(t₁) − θ̇₀(s, μ) ) = 0 ∈ R⁶,
    θ̇₀(s, μ) = J⁺(θ₀(s))ẋ(t₀) − μ Z(θ₀(s))           (eq. 17).

Only two of the six equations are independent (θ(t₁) stays on the start fiber, and
J(θ₀)θ̇(t₁) = ẋ(t₁) = ẋ(t₀) = J(θ₀)θ̇₀ once θ(t₁) = θ₀), so F = 0 is solved by
Gauss–Newton on all six (a least-squares step, which needs no fiber coordinate of
θ(t₁)), with backtracking on ‖F‖.

Derivatives. The 6×2 Jacobian ∂F/∂(s, μ) comes from **internal numerical
differentiation** of the shooting map (:func:`core._optimum_fast.solve_by_lanes`), not
from integrated variational equations: one compiled call shoots a lane group — the lead
at (s, μ) and two followers at (s + h_s, μ) and (s, μ + h_μ) that take exactly the lead's
DOP853 steps (:mod:`core._lanes`). A follower's end state is the lead's *discrete*
one-period map at the perturbed start, so the forward differences (h = 1e-7) are
derivatives of that map, with truncation error O(h) and round-off ε/h ≈ 1e-9 but none of
the step-size noise of separately adaptive shots; each Gauss–Newton iterate is one call.
The Jacobian returned is central (four followers, h = 1e-5) at the solution. Only if
that path fails (a shot fails, no step decreases ‖F‖) does the solve fall back to
**central finite differences of separate batched shots** (below: one call shoots μ and
μ ± h_μ from θ₀(s), one each μ from θ₀(s ± h_s); h ≈ 1e-5 keeps the truncation error and
the integrator noise amplified by 1/h, ≈ 1e-5 relative at τ = 2e-10, far below what
Newton needs), and its message says so.

Tolerances (:mod:`core._tolerance`). The iteration stops when E and the velocity
mismatch are below max(goal, E_floor); then the true error of θ(t₁), θ̇(t₁) and r is
estimated by a tighter shot, and if it exceeds ``goal`` the solve is repeated from
the converged point with the integrator tightened so that it does not (down to
:data:`core._tolerance.TIGHTEST_TOL`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import RedundancyError, require
from ._fiber import start_on_fiber
from ._problem import Problem
from ._shoot import Shot, Shots, shoot, shoot_many
from ._tolerance import ESTIMATE_FLOOR, PERIODIC_GOAL, error_estimate, floor_of, model

FloatArray = NDArray[np.float64]

GOAL = PERIODIC_GOAL
"""Default accuracy: E, the velocity mismatch and their estimated integration errors all below this."""
MAX_ITERATIONS = 20
"""Gauss–Newton iterations of one solve (at one integrator tolerance)."""
MAX_TIGHTENINGS = 2
"""Re-solves with a tighter integrator when the error estimate exceeds the goal."""
H_S = 1e-5
"""Finite-difference step in s."""
H_MU = 1e-5
"""Finite-difference step in μ (times 1 + |μ|)."""


@dataclasses.dataclass(frozen=True)
class PeriodicSolve:
    """Outcome of :func:`solve_periodic`."""

    converged: bool
    """Whether F(s, μ) = 0 was reached to the goal (or the noise floor); ``E_error`` and ``velocity_error`` say how
    far the result can be trusted (the integrator was tightened, up to MAX_TIGHTENINGS times, to bring them under
    the goal plus the estimate's floor)."""
    s: float
    """Fiber coordinate of θ(t₀) (unwrapped: near the seed)."""
    problem: Problem
    """The problem at θ₀(s), with the integrator tolerance of the final solve."""
    shot: Shot
    """The shot at (s, μ)."""
    iterations: int
    """Gauss–Newton iterations over all tolerances."""
    shots: int
    """Integrations used (error estimates included)."""
    E_error: float
    """Estimated integration error of E = Σ|θ(t₁) − θ(t₀)| (:func:`core._tolerance.error_estimate`)."""
    velocity_error: float
    """Estimated integration error of θ̇(t₁) (so of the velocity mismatch)."""
    r_error: float
    """Estimated integration error of r."""
    jacobian: FloatArray
    """∂F/∂(s, μ) at the solution (central differences), shape (6, 2)."""
    message: str
    """Why the solve stopped."""

    @property
    def mu_f(self) -> FloatArray:
        """μ of the solution, shape (1,)."""
        return self.shot.solution.mu


def _residual(problem: Problem, shots: object, k: int) -> FloatArray:
    theta1 = shots.theta1[k]  # type: ignore[attr-defined]
    theta_dot1 = shots.theta_dot1[k]  # type: ignore[attr-defined]
    mu = shots.mu[k]  # type: ignore[attr-defined]
    return np.concatenate([theta1 - problem.theta0, theta_dot1 - problem.theta_dot0(mu)])


class _Map:
    """F(s, μ) and its finite-difference Jacobian; counts shots."""

    def __init__(self, problem: Problem) -> None:
        self.base = problem
        self.shots = 0
        self.last: tuple[float, float, float, object] | None = None
        """(s, μ, integrator tol, shots whose row 0 is μ from θ₀(s)) of the last centre shot."""

    def remember(self, s: float, mu: float, here: Problem, shots: object) -> None:
        self.last = (s, mu, here.integrator_tol, shots)

    def reuse(self, s: float, mu: float) -> object | None:
        """The last centre's shots if they were shot at (s, μ) at the current tolerance (lanes are independent,
        so its row 0 is what a new shot of μ from θ₀(s) would give), else None."""
        if self.last is not None and self.last[:3] == (s, mu, self.base.integrator_tol):
            return self.last[3]
        return None

    def at(self, s: float) -> Problem:
        return self.base.with_start(start_on_fiber(self.base.arm, self.base.task, s))

    def value(self, s: float, mu: float) -> tuple[Problem, FloatArray, object]:
        here = self.at(s)
        shots = shoot_many(here, np.array([[mu]]))
        self.shots += 1
        self.remember(s, mu, here, shots)
        return here, _residual(here, shots, 0), shots

    def jacobian(self, s: float, mu: float) -> tuple[Problem, FloatArray, FloatArray, object]:
        """(problem at s, F, ∂F/∂(s, μ) shape (6, 2), the centre's shots)."""
        here = self.at(s)
        h_mu = H_MU * (1.0 + abs(mu))
        centre = shoot_many(here, np.array([[mu], [mu - h_mu], [mu + h_mu]]))
        self.remember(s, mu, here, centre)
        plus_p, minus_p = self.at(s + H_S), self.at(s - H_S)
        plus = shoot_many(plus_p, np.array([[mu]]))
        minus = shoot_many(minus_p, np.array([[mu]]))
        self.shots += 5
        F = _residual(here, centre, 0)
        d_mu = (_residual(here, centre, 2) - _residual(here, centre, 1)) / (2 * h_mu)
        d_s = (_residual(plus_p, plus, 0) - _residual(minus_p, minus, 0)) / (2 * H_S)
        return here, F, np.stack([d_s, d_mu], axis=1), centre


def _centre(fmap: _Map, s: float, mu: float) -> tuple[Problem, FloatArray, FloatArray, object]:
    """(problem at s, F, ∂F/∂μ shape (6,), the centre's shots) from one compiled call (three lanes at θ₀(s))."""
    here = fmap.at(s)
    h_mu = H_MU * (1.0 + abs(mu))
    centre = shoot_many(here, np.array([[mu], [mu - h_mu], [mu + h_mu]]))
    fmap.shots += 3
    fmap.remember(s, mu, here, centre)
    d_mu = (_residual(here, centre, 2) - _residual(here, centre, 1)) / (2 * h_mu)
    return here, _residual(here, centre, 0), d_mu, centre


def _backtrack(fmap: _Map, s: float, mu: float, step: FloatArray, norm0: float) -> tuple[float, float] | None:
    """(s, μ) + 2⁻ᵏ·step for the first k ≥ 1 whose ‖F‖ is finite and below ``norm0`` (shots of F alone),
    or ``None`` once the factor falls below 1e-6 (the rejected full step's backtracking)."""
    factor = 0.5
    while factor >= 1e-6:
        s_try, mu_try = s + factor * float(step[0]), mu + factor * float(step[1])
        try:
            _, F_try, _ = fmap.value(s_try, mu_try)
            if bool(np.all(np.isfinite(F_try))) and float(np.linalg.norm(F_try)) < norm0:
                return s_try, mu_try
        except RedundancyError:
            pass
        factor *= 0.5
    return None


def _measures(problem: Problem, F: FloatArray) -> tuple[float, float]:
    """(E, velocity mismatch) of a residual."""
    n = problem.arm.n
    return float(np.abs(F[:n]).sum()), float(np.linalg.norm(F[n:]))


def _newton(
    fmap: _Map, s: float, mu: float, goal: float, *, secant: bool = False
) -> tuple[float, float, int, FloatArray, str | None]:
    """Gauss–Newton at fmap's tolerance: (s, μ, iterations, Jacobian at the last iterate, failure or None).

    The full step's Jacobian batch is shot at once (its centre lane is F there): when the
    step decreases ‖F‖, as it does near a solution, it is the next iteration's Jacobian,
    so an iteration costs three compiled calls; only a rejected step backtracks on F alone.

    ``secant``: only ∂F/∂μ is taken fresh at every iterate (its lanes ride in the centre's call), ∂F/∂s
    by central differences only at the start and after a rejected step; after an accepted step (Δs, Δμ)
    it is (ΔF − ∂F/∂μ·Δμ)/Δs, so an iteration costs one compiled call instead of three.
    """
    D = np.full((6, 2), np.nan)
    try:
        here, F, D, centre = fmap.jacobian(s, mu)
    except RedundancyError as exc:
        return s, mu, 1, D, f"no valid start at s = {s:.9g}: {exc}"
    for k in range(1, MAX_ITERATIONS + 1):
        if not np.all(np.isfinite(F)) or not np.all(np.isfinite(D)):
            return s, mu, k, D, f"a shot near (s, μ) = ({s:.9g}, {mu:.9g}) failed"
        E, v = _measures(here, F)
        floor = floor_of(here, float(centre.steps[0]), float(np.linalg.norm(D, 2)), abs(mu))  # type: ignore[attr-defined]
        if max(E, v) < max(goal, floor):
            return s, mu, k, D, None
        step, *_ = np.linalg.lstsq(D, -F, rcond=None)
        norm0 = float(np.linalg.norm(F))
        s_try, mu_try = s + float(step[0]), mu + float(step[1])
        try:
            trial = _centre(fmap, s_try, mu_try) if secant else fmap.jacobian(s_try, mu_try)
            ok = bool(np.all(np.isfinite(trial[1]))) and float(np.linalg.norm(trial[1])) < norm0
        except RedundancyError:
            ok = False
        if ok:
            if secant:
                here, F_new, d_mu, centre = trial
                d_s = D[:, 0]
                if abs(s_try - s) > 1e-3 * H_S:  # a step long enough for its secant to beat the noise
                    d_s = (F_new - F - d_mu * (mu_try - mu)) / (s_try - s)
                F, D = F_new, np.stack([d_s, d_mu], axis=1)
            else:
                here, F, D, centre = trial
            s, mu = s_try, mu_try
            continue
        halved = _backtrack(fmap, s, mu, step, norm0)
        if halved is None:
            if max(E, v) < 10.0 * max(goal, floor):
                return s, mu, k, D, None  # no further decrease: at the noise floor
            return s, mu, k, D, f"no Gauss–Newton step decreases ‖F‖ at E = {E:.3g}, mismatch = {v:.3g}"
        s, mu = halved
        try:
            here, F, D, centre = fmap.jacobian(s, mu)
        except RedundancyError as exc:
            return s, mu, k, D, f"no valid start at s = {s:.9g}: {exc}"
    return s, mu, MAX_ITERATIONS, D, f"no convergence in {MAX_ITERATIONS} iterations"


def _first_row(shots: object | None) -> Shots | None:
    """Row 0 of a batch of shots (None stays None)."""
    if shots is None:
        return None
    assert isinstance(shots, Shots)
    return shots.rows(slice(0, 1))


def solve_periodic(problem: Problem, s: float, mu: float, *, goal: float = GOAL, secant: bool = False) -> PeriodicSolve:
    """Solve θ(t₁) = θ(t₀), θ̇(t₁) = θ̇(t₀) for (s, μ) by Gauss–Newton from the seed (s, μ).

    Args:
        problem: Arm, task and cost (3 links); its start only fixes the start fiber.
        s: Seed fiber coordinate (e.g. a minimum of r(s) along a continuation).
        mu: Seed μ (e.g. the class's μ_f there).
        goal: E, the velocity mismatch and their estimated integration errors should
            all fall below this; the integrator is tightened for this solve if needed.
        secant: In the finite-difference fallback only: update ∂F/∂s by the secant of each accepted step
            (one compiled call per iteration, :func:`_newton`) instead of central differences (three).

    Returns:
        The solve (never raises on non-convergence: ``converged`` and ``message`` say).
    """
    require(problem.arm.n == 3, f"the direct periodic solve is implemented for 3 links, got {problem.arm.n}")
    require(math.isfinite(s) and math.isfinite(mu), f"the seed must be finite, got s = {s}, μ = {mu}")
    require(math.isfinite(goal) and goal > 0, f"the goal must be positive, got {goal}")
    from ._optimum_fast import solve_by_lanes

    lanes = solve_by_lanes(problem, s, mu, goal=goal)
    if lanes is not None:
        return lanes
    fallback = solve_periodic_differences(problem, s, mu, goal=goal, secant=secant)
    return dataclasses.replace(fallback, message=f"{fallback.message} (finite differences: the follower lanes failed)")


def solve_periodic_differences(
    problem: Problem, s: float, mu: float, *, goal: float = GOAL, secant: bool = False
) -> PeriodicSolve:
    """:func:`solve_periodic` with ∂F/∂(s, μ) by central finite differences of separate batched shots (its fallback)."""
    require(problem.arm.n == 3, f"the direct periodic solve is implemented for 3 links, got {problem.arm.n}")
    fmap = _Map(problem)
    iterations = 0
    failure: str | None = None
    D = np.full((6, 2), np.nan)
    est = None
    for attempt in range(MAX_TIGHTENINGS + 1):
        s, mu, used, D, failure = _newton(fmap, float(s), float(mu), goal, secant=secant)
        iterations += used
        if failure is not None:
            est = None
            break
        here = fmap.at(s)
        shots = _first_row(fmap.reuse(s, mu))
        if shots is None:
            shots = shoot_many(here, np.array([[mu]]))
            fmap.shots += 1
        est = error_estimate(here, np.array([[mu]]), base=shots)
        fmap.shots += 1
        error = max(float(est.theta1[0]), float(est.theta_dot1[0]))
        if error - ESTIMATE_FLOOR < goal or attempt == MAX_TIGHTENINGS:
            break
        tau = model(here).tightened(goal, error)
        if not tau < fmap.base.integrator_tol:
            break
        fmap.base = fmap.base.with_integrator_tol(tau)
        est = None  # the next Newton runs at the tighter τ
    here = fmap.at(s)
    again = _first_row(fmap.reuse(s, mu))
    if again is None:
        shot = shoot(here, mu)
        fmap.shots += 1
    else:
        shot = again.row(0, here)
    if est is None:  # failed, or tightened after the last estimate
        est = error_estimate(here, np.array([[mu]]))
        fmap.shots += 2
    E_err, v_err, r_err = float(est.theta1[0]), float(est.theta_dot1[0]), float(est.r[0])
    converged = failure is None and shot.solution.ok
    if converged:
        message = (
            f"E = {shot.solution.E:.3g} ± {E_err:.2g}, velocity mismatch = {shot.solution.velocity_mismatch:.3g} ± {v_err:.2g} "
            f"after {iterations} iterations (integrator tol {here.integrator_tol:.2g})"
        )
    else:
        message = failure or f"the shot at the solution failed: {shot.solution.reason}"
    return PeriodicSolve(
        converged=converged,
        s=float(s),
        problem=here,
        shot=shot,
        iterations=iterations,
        shots=fmap.shots,
        E_error=E_err,
        velocity_error=v_err,
        r_error=r_err,
        jacobian=D,
        message=message,
    )


def return_map(problem: Problem, s: float, mu: float, jacobian: FloatArray | None = None) -> FloatArray:
    """∂(s₁, μ₁)/∂(s, μ) of the one-period map on the task's constraint at a periodic solution, shape (2, 2).

    ``jacobian``: ∂F/∂(s, μ) there (e.g. :attr:`PeriodicSolve.jacobian`); None takes it by central
    differences of batched shots at ``problem``'s integrator tolerance (three compiled calls).

    A state (θ, θ̇) with f(θ) = x(t₀) and J(θ)θ̇ = ẋ(t₀) is (θ₀(s), θ̇₀(s, μ)) =: X(s, μ), and the
    flow keeps f(θ) − x(t) and J θ̇ − ẋ constant, so one period maps X(s, μ) to X(P(s, μ)). Then
    F = X∘P − X, and at a periodic solution ∂F/∂(s, μ) = T (DP − I) with T = ∂X/∂(s, μ) (6×2,
    here by central differences of the analytic fiber parameterisation and eq. 17):
    DP = I + T⁺ ∂F/∂(s, μ), with no further shot. Its eigenvalues are the two non-trivial Floquet
    multipliers; the other four are exactly 1 (perturbations off the constraint only drift:
    f(θ) − x(t) and J θ̇ − ẋ are invariants of eq. 10/11). :func:`monodromy` is the independent
    finite-difference check (twelve trajectories).
    """
    base = problem
    if jacobian is None:
        _, _, jacobian, _ = _Map(problem).jacobian(s, mu)

    def state(at_s: float, at_mu: float) -> FloatArray:
        here = base.with_start(start_on_fiber(base.arm, base.task, at_s))
        return np.concatenate([here.theta0, here.theta_dot0(at_mu)])

    h_mu = H_MU * (1.0 + abs(mu))
    T = np.stack(
        [
            (state(s + H_S, mu) - state(s - H_S, mu)) / (2 * H_S),
            (state(s, mu + h_mu) - state(s, mu - h_mu)) / (2 * h_mu),
        ],
        axis=1,
    )
    return np.eye(2) + np.linalg.lstsq(T, jacobian, rcond=None)[0]


def multipliers_of(reduced: FloatArray, n: int = 3) -> NDArray[np.complex128]:
    """All 2n Floquet multipliers from :func:`return_map`: its two eigenvalues and 2n − 2 ones, largest modulus first."""
    values = np.concatenate([np.linalg.eigvals(reduced).astype(complex), np.ones(2 * n - 2, dtype=complex)])
    return values[np.argsort(-np.abs(values), kind="stable")]


def monodromy(problem: Problem, mu: ArrayLike, *, h: float = 1e-6) -> FloatArray:
    """The one-period monodromy matrix ∂(θ, θ̇)(t₁)/∂(θ, θ̇)(t₀) at ``problem``'s start and μ, shape (2n, 2n).

    Central differences (step ``h``) of twelve single trajectories of the scalar DOP853
    (:func:`core._kernel.trajectory`) at ``problem``'s integrator tolerance (finite
    differences, not the variational equations). Its eigenvalues are the Floquet
    multipliers; ‖Mᵏ‖ is how much an error made in one period can grow k periods later.
    """
    from . import _kernel
    from ._shoot import MAX_STEPS, _kernel_options

    n = problem.arm.n
    y0 = np.concatenate([problem.theta0, problem.theta_dot0(mu)])
    t = np.array([0.0, problem.task.t1 - problem.task.t0])
    options = _kernel_options(problem, MAX_STEPS)

    def flow(state: FloatArray) -> FloatArray:
        out = np.full((2, 2 * n + 1), np.nan)
        _kernel.trajectory(np.concatenate([state, [0.0]]), t, *options, out)
        return out[-1, : 2 * n]

    matrix = np.empty((2 * n, 2 * n))
    for j in range(2 * n):
        step = np.zeros(2 * n)
        step[j] = h
        matrix[:, j] = (flow(y0 + step) - flow(y0 - step)) / (2 * h)
    return matrix


def floquet_multipliers(matrix: FloatArray) -> NDArray[np.complex128]:
    """Eigenvalues of a monodromy matrix (:func:`monodromy`), largest modulus first."""
    values = np.linalg.eigvals(matrix)
    return values[np.argsort(-np.abs(values))]
