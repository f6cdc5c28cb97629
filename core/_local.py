"""Local versus global (section 3, eq. 18): the resolved-rate scheme over K cycles.

The local scheme is the first-order ODE of eq. (18),

    θ̇ = J⁺ẋ(t) − α (I − J⁺J) ∇H(θ),

integrated cycle after cycle from the same θ(t₀) as the global solution. With
y = ∇H = 0 it is the pure pseudoinverse (minimum-norm, eq. 12 with α = 0); the
offered criteria H are

* ``manipulability``: H = −w(θ) with w = √det(JJᵀ) (the measure of manipulability
  M_m of section 4), so −α P ∇H = +α P ∇w raises w for α > 0;
* ``home``: H = ½‖θ − θ_home‖², a posture pulled towards θ_home;
* ``potential``: H = ρ g(θ), the problem's own potential term of eq. (6)
  (manipulability or obstacles; ∇H by complex step of g, :mod:`core._reference`).

For the weighted cost (M = W) the local scheme uses J_W⁺ = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ in the
same way (the metric of the problem's cost). For the kinetic-energy cost it uses the inertia-weighted
pseudoinverse of eq. (9), J_M⁺ = M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹, i.e.
θ̇ = J_M⁺ẋ − α(I − J_M⁺J)M⁻¹∇H: with y = 0 it minimises ½θ̇ᵀMθ̇ at every instant,
the local counterpart of the global kinetic-energy solution (``weighted=False``
keeps the plain J⁺ of eq. 18).

Nothing in eq. (18) makes θ periodic: after each cycle the arm is back on the start
fiber f⁻¹(x(t₀)) but generally elsewhere on it. The drift ‖θ(k t₁) − θ(t₀)‖ per
cycle k measures that; the global solution of eqs. (11)/(10) with θ(t₁) = θ(t₀) is
replayed each cycle for comparison (its drift is its closure error).

Accuracy: eq. (18) is integrated with ``scipy.integrate.solve_ivp`` (DOP853,
rtol = atol = 1e-12 by default) with J, M and ∇w from :mod:`core._reference` (numpy;
∇w by complex-step differentiation, exact to round-off). There is no task-space
feedback in eq. (18), so the tip's distance from x(k t₁) at the end of each cycle is
pure integration error; it is reported as ``tip_error`` (about 1e-12 on Task 1).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import simpson, solve_ivp

from ._arm import as_finite_vector
from ._errors import require
from ._problem import Problem
from ._reference import joint_positions, mass_matrix, point_jacobians, potential_gradient
from ._search import search
from ._shoot import shoot, trajectory

FloatArray = NDArray[np.float64]
Gradient = Literal["none", "manipulability", "home", "potential"]
GRADIENTS: tuple[str, ...] = get_args(Gradient)

LOCAL_RTOL = 1e-12
"""rtol = atol of solve_ivp for eq. (18)."""
GLOBAL_TOL = 1e-10
"""E = Σ|eᵢ| the global solution must reach (the kernel's floor is about 1e-11)."""
SAMPLES_PER_CYCLE = 2001
"""Samples of the global trajectory per period for the other cost (Simpson's rule)."""
COMPLEX_STEP = 1e-30
"""Step of the complex-step derivative of w(θ)."""


def manipulability_measure(theta: ArrayLike, lengths: ArrayLike) -> complex | float:
    """w(θ) = √det(J Jᵀ) (the product of J's singular values); analytic, so complex θ works."""
    J = point_jacobians(np.asarray(theta), np.asarray(lengths, dtype=float))[-1]
    G = J @ J.T
    return np.sqrt(G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0])


def manipulability_gradient(theta: ArrayLike, lengths: ArrayLike) -> FloatArray:
    """∇w(θ) by complex-step differentiation (exact to round-off)."""
    th = np.asarray(theta, dtype=float)
    grad = np.empty(th.size)
    for k in range(th.size):
        tc = th.astype(complex)
        tc[k] += 1j * COMPLEX_STEP
        grad[k] = np.imag(manipulability_measure(tc, lengths)) / COMPLEX_STEP
    return grad


def manipulability_gradient_closed_form(theta: ArrayLike, lengths: ArrayLike) -> NDArray:
    """∇w(θ) in closed form, analytic in θ (so complex θ works, for a complex step through eq. 18).

    ∂w/∂θₖ = w·tr(G⁻¹DₖJᵀ) with G = JJᵀ and Dₖ = ∂J/∂θₖ, whose column j is −(p_tip − b_max(j,k)),
    b_j the position of joint j (b₀ = 0): column j of J is ẑ × (p_tip − b_j).
    """
    th = np.asarray(theta)
    lv = np.asarray(lengths, dtype=float)
    n = lv.size
    p = joint_positions(th, lv)
    base = np.vstack([np.zeros((1, 2), dtype=p.dtype), p[:-1]])
    J = point_jacobians(th, lv)[-1]
    G = J @ J.T
    w = np.sqrt(G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0])
    later = np.maximum.outer(np.arange(n), np.arange(n))  # [k, j] -> max(j, k)
    D = -(p[-1][None, None, :] - base[later])  # [k, j, axis]
    return w * np.einsum("ab,kjb,aj->k", np.linalg.inv(G), D, J)


def criterion_gradient(
    gradient: str, *, home: FloatArray | None = None, problem: Problem | None = None
) -> Callable[[FloatArray, FloatArray], FloatArray]:
    """∇H(θ) of the named criterion, as a function of (θ, link lengths).

    Args:
        gradient: ``"none"`` (y = 0), ``"manipulability"`` (H = −√det JJᵀ),
            ``"home"`` (H = ½‖θ − θ_home‖²) or ``"potential"`` (H = ρ g of the problem's cost).
        home: θ_home, needed for ``"home"``.
        problem: The problem whose potential ``"potential"`` uses.
    """
    require(gradient in GRADIENTS, f"gradient must be one of {', '.join(GRADIENTS)}, got {gradient!r}")
    if gradient == "potential":
        require(
            problem is not None and problem.cost_spec.has_potential,
            "the potential criterion needs a cost with a potential term (ρ ≠ 0 and a potential)",
        )
        assert problem is not None
        spec = problem.cost_spec
        return lambda theta, lengths: (
            spec.rho * potential_gradient(np.asarray(theta, dtype=float), np.asarray(lengths, dtype=float), spec)
        )
    if gradient == "none":
        return lambda theta, lengths: np.zeros_like(theta)
    if gradient == "manipulability":
        return lambda theta, lengths: -manipulability_gradient_closed_form(theta, lengths)
    require(home is not None, "the home criterion needs θ_home")
    assert home is not None
    return lambda theta, lengths: theta - home


@dataclasses.dataclass(frozen=True)
class LocalCycle:
    """One cycle k of the local scheme, t ∈ [(k−1)t₁, k t₁]."""

    k: int
    """Cycle number, 1..K."""
    theta: FloatArray
    """θ(k t₁), shape (n,)."""
    drift: float
    """‖θ(k t₁) − θ(t₀)‖: how far the arm ended from where it started."""
    cost_velocity: float
    """∫ ½‖θ̇‖² dt over this cycle."""
    cost_kinetic: float
    """∫ ½θ̇ᵀM(θ)θ̇ dt over this cycle."""
    tip_error: float
    """‖f(θ(k t₁)) − x(t₀)‖: the integration error (eq. 18 has no task feedback)."""
    min_manipulability: float
    """Smallest w = √det(JJᵀ) at the integrator's steps in this cycle."""


@dataclasses.dataclass(frozen=True)
class LocalRun:
    """The resolved-rate scheme of eq. (18) run for K cycles from θ(t₀)."""

    gradient: str
    """The criterion H: ``none``, ``manipulability`` or ``home``."""
    gain: float
    """α of eq. (18) (irrelevant for ``none``)."""
    home: FloatArray | None
    """θ_home of the ``home`` criterion, else ``None``."""
    theta0: FloatArray
    """θ(t₀), shape (n,)."""
    cycles: tuple[LocalCycle, ...]
    """Per-cycle results, k = 1..K."""
    t: FloatArray
    """Sample times over all K cycles, shape (T,)."""
    theta: FloatArray
    """θ(t) at ``t``, shape (T, n) (for plots)."""
    weighted: bool
    """Whether J_M⁺ (inertia-weighted, eq. 9) replaced J⁺."""
    rtol: float
    """rtol = atol of the integration."""
    elapsed_s: float
    """Wall time of the integration."""

    @property
    def drift(self) -> FloatArray:
        """‖θ(k t₁) − θ(t₀)‖ for k = 1..K, shape (K,)."""
        return np.array([c.drift for c in self.cycles])


def _rate(
    t: float,
    theta: FloatArray,
    problem: Problem,
    grad_h: Callable[[FloatArray, FloatArray], FloatArray],
    gain: float,
    weighted: bool,
) -> tuple[FloatArray, FloatArray]:
    """θ̇ of eq. (18) (or its inertia-weighted form) and M(θ) at time t."""
    lengths = problem.arm.lengths
    Ji = point_jacobians(theta, lengths)
    J = Ji[-1]
    M = np.einsum("i,iaj,iak->jk", problem.arm.masses, Ji, Ji)
    y = grad_h(theta, lengths)
    if weighted:
        metric = M if problem.cost != "weighted" else problem.cost_spec.weight  # the cost's metric (eq. 9)
        Minv_JT = np.linalg.solve(metric, J.T)
        pinv = Minv_JT @ np.linalg.inv(J @ Minv_JT)  # J_M⁺ = M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹ (eq. 9)
        y = np.linalg.solve(metric, y)  # the gradient in the metric M
    else:
        pinv = J.T @ np.linalg.inv(J @ J.T)  # J⁺ = Jᵀ(JJᵀ)⁻¹
    null_term = y - pinv @ (J @ y)  # (I − J⁺J)∇H
    theta_dot = pinv @ problem.task.velocity(t) - gain * null_term  # eq. (18)
    return theta_dot, M


def local_scheme(
    problem: Problem,
    cycles: int,
    *,
    gradient: str = "none",
    gain: float = 1.0,
    home: ArrayLike | None = None,
    rtol: float = LOCAL_RTOL,
    samples_per_cycle: int = 101,
    weighted: bool | None = None,
    progress: Callable[[float], None] | None = None,
) -> LocalRun:
    """Run eq. (18) for ``cycles`` periods from ``problem.theta0``.

    Args:
        problem: Arm, task, θ(t₀) and cost (which picks J⁺ or J_M⁺; both costs are reported).
        cycles: Number of cycles K ≥ 1.
        gradient: ``"none"`` (y = 0, pure pseudoinverse), ``"manipulability"`` or ``"home"``.
        gain: α ≥ 0 of eq. (18).
        home: θ_home for ``"home"`` (default θ(t₀)).
        rtol: rtol = atol of DOP853.
        samples_per_cycle: Samples of θ(t) kept per cycle (for plots), ≥ 2.
        weighted: Use J_M⁺ (inertia-weighted) instead of J⁺; default: whether the
            problem's cost is the kinetic energy.
        progress: Told the fraction of cycles done.
    """
    require(int(cycles) == cycles and cycles >= 1, f"cycles must be a positive integer, got {cycles}")
    require(np.isfinite(gain) and gain >= 0.0, f"the gain α must be a finite number ≥ 0, got {gain}")
    require(np.isfinite(rtol) and 0.0 < rtol < 1e-3, f"rtol must lie in (0, 1e-3), got {rtol}")
    require(
        int(samples_per_cycle) == samples_per_cycle and samples_per_cycle >= 2,
        f"samples_per_cycle must be an integer ≥ 2, got {samples_per_cycle}",
    )
    n = problem.arm.n
    home_arr: FloatArray | None = None
    if gradient == "home":
        home_arr = problem.theta0.copy() if home is None else as_finite_vector(home, "θ_home", length=n)
    else:
        require(home is None, f"θ_home is only used by the home criterion, not by {gradient!r}")
    grad_h = criterion_gradient(gradient, home=home_arr, problem=problem)
    alpha = 0.0 if gradient == "none" else float(gain)
    use_inertia = problem.cost != "velocity" if weighted is None else bool(weighted)
    period = problem.task.t1 - problem.task.t0

    def rhs(t: float, y: FloatArray) -> FloatArray:
        theta = y[:n]
        theta_dot, M = _rate(t, theta, problem, grad_h, alpha, use_inertia)
        return np.concatenate([theta_dot, [0.5 * theta_dot @ theta_dot, 0.5 * theta_dot @ M @ theta_dot]])

    tic = time.perf_counter()
    theta = problem.theta0.copy()
    out: list[LocalCycle] = []
    ts: list[FloatArray] = []
    thetas: list[FloatArray] = []
    for k in range(1, int(cycles) + 1):
        a = problem.task.t0 + (k - 1) * period
        b = a + period
        t_eval = np.linspace(a, b, int(samples_per_cycle))
        sol = solve_ivp(rhs, (a, b), np.concatenate([theta, [0.0, 0.0]]), method="DOP853", rtol=rtol, atol=rtol, t_eval=t_eval)
        require(sol.success, f"the local scheme failed in cycle {k}: {sol.message}")
        theta = sol.y[:n, -1].copy()
        w_min = min(float(np.real(manipulability_measure(th, problem.arm.lengths))) for th in sol.y[:n].T)
        tip_error = float(np.linalg.norm(joint_positions(theta, problem.arm.lengths)[-1] - problem.task.position(b)))
        out.append(
            LocalCycle(
                k=k,
                theta=theta,
                drift=float(np.linalg.norm(theta - problem.theta0)),
                cost_velocity=float(sol.y[n, -1]),
                cost_kinetic=float(sol.y[n + 1, -1]),
                tip_error=tip_error,
                min_manipulability=w_min,
            )
        )
        ts.append(sol.t if k == 1 else sol.t[1:])
        thetas.append(sol.y[:n].T if k == 1 else sol.y[:n, 1:].T)
        if progress is not None:
            progress(k / cycles)
    return LocalRun(
        gradient=gradient,
        gain=alpha,
        home=home_arr,
        theta0=problem.theta0.copy(),
        cycles=tuple(out),
        t=np.concatenate(ts),
        theta=np.vstack(thetas),
        weighted=use_inertia,
        rtol=float(rtol),
        elapsed_s=time.perf_counter() - tic,
    )


@dataclasses.dataclass(frozen=True)
class GlobalCycles:
    """The global solution (eqs. 11/10 with θ(t₁) = θ(t₀)) over K cycles, three ways."""

    mu_f: FloatArray
    """μ_f of the periodic solution at θ(t₀), shape (n−2,)."""
    r: float
    """Its cost r = ∫p dt over one period (the problem's cost)."""
    E: float
    """Its closure E = Σ|θᵢ(t₁) − θᵢ(t₀)|."""
    velocity_mismatch: float
    """‖θ̇(t₁) − θ̇(t₀)‖ of the periodic solution (not zero: see ``drift_continued``)."""
    cost_velocity: float
    """∫½‖θ̇‖² dt over one period (Simpson's rule on the kernel's samples when the cost is kinetic)."""
    cost_kinetic: float
    """∫½θ̇ᵀMθ̇ dt over one period (Simpson's rule when the cost is the velocity norm)."""
    drift: FloatArray
    """Re-planned each cycle (μ searched again at the θ reached): ‖θ(k t₁) − θ(t₀)‖, k = 1..K."""
    drift_fixed_mu: FloatArray
    """Restarted each cycle with the same μ_f (θ̇ = J⁺ẋ − μ_f Z at the θ reached), no new search."""
    drift_continued: FloatArray
    """Integrated on through the cycles with no restart at all (NaN after a failure)."""
    search_status: str
    """Status of the search for μ_f at θ(t₀)."""


def global_cycles(problem: Problem, cycles: int, *, mu0: ArrayLike = 0.0, tol: float = GLOBAL_TOL) -> GlobalCycles:
    """Find the periodic solution from ``mu0`` (Gauss–Newton) and run it for ``cycles`` cycles.

    Three ways to repeat it:

    * *re-planned* (``drift``): the global method used cyclically; at the start of
      each cycle μ is searched again (warm-started from the last μ) at the θ the arm
      reached, so the drift is the accumulated closure error of the searches;
    * *fixed μ_f* (``drift_fixed_mu``): eq. (11)/(10) restarted each cycle with
      θ̇ = J⁺ẋ − μ_f Z; a closure error e is then mapped by the return map at fixed μ,
      which on Task 1 amplifies it (about ×1.7 per cycle for the velocity cost, ×13
      for the kinetic energy), so this drift grows geometrically from round-off;
    * *continued* (``drift_continued``): one integration over K periods; since
      θ̇(t₁) ≠ θ̇(t₀) the second period starts from another velocity and leaves the cycle.
    """
    require(int(cycles) == cycles and cycles >= 1, f"cycles must be a positive integer, got {cycles}")
    result = search(problem, mu0, method="newton", tol=tol, max_iter=50)
    shot = result.shot
    require(
        shot.solution.ok and 100 * tol >= shot.solution.E,
        f"no periodic solution from μ₀ = {np.ravel(mu0).tolist()}: {result.message}",
    )
    mu_f = shot.solution.mu
    K = int(cycles)
    drift = np.empty(K)
    drift_fixed = np.empty(K)
    replanned = fixed = problem
    mu = mu_f
    for k in range(K):
        again = shot if k == 0 else search(replanned, mu, method="newton", tol=tol, max_iter=50).shot
        require(again.solution.ok, f"the re-planned global solution failed in cycle {k + 1}: {again.solution.reason}")
        mu = again.solution.mu
        drift[k] = float(np.linalg.norm(again.theta1 - problem.theta0))
        replanned = problem.with_start(again.theta1)
        step = shoot(fixed, mu_f)
        drift_fixed[k] = float(np.linalg.norm(step.theta1 - problem.theta0)) if step.solution.ok else np.nan
        if not step.solution.ok:
            drift_fixed[k:] = np.nan
            fixed = problem
        elif k + 1 < K:
            fixed = problem.with_start(step.theta1)
    # Continued: one integration of eq. (11)/(10) over K periods.
    _, theta_k, _, _ = trajectory(problem, mu_f, samples=K + 1, periods=K)
    drift_continued = np.linalg.norm(theta_k[1:] - problem.theta0, axis=1)
    # Both costs over one period from dense samples (the native one checks the quadrature).
    t, th, thd, _ = trajectory(problem, mu_f, samples=SAMPLES_PER_CYCLE)
    lengths, masses = problem.arm.lengths, problem.arm.masses
    p_velocity = 0.5 * np.einsum("ij,ij->i", thd, thd)
    p_kinetic = np.array([0.5 * v @ mass_matrix(q, lengths, masses) @ v for q, v in zip(th, thd, strict=True)])
    plain = not problem.cost_spec.has_potential
    cost_velocity = shot.solution.r if plain and problem.cost == "velocity" else float(simpson(p_velocity, x=t))
    cost_kinetic = shot.solution.r if plain and problem.kinetic else float(simpson(p_kinetic, x=t))
    return GlobalCycles(
        mu_f=mu_f,
        r=shot.solution.r,
        E=shot.solution.E,
        velocity_mismatch=shot.solution.velocity_mismatch,
        cost_velocity=float(cost_velocity),
        cost_kinetic=float(cost_kinetic),
        drift=drift,
        drift_fixed_mu=drift_fixed,
        drift_continued=drift_continued,
        search_status=result.status,
    )


@dataclasses.dataclass(frozen=True)
class LocalVersusGlobal:
    """The paper's comparison: eq. (18) and the global solution from the same θ(t₀)."""

    local: LocalRun
    """The local scheme with the chosen criterion."""
    global_: GlobalCycles
    """The global solution of the same start."""


def compare(
    problem: Problem,
    cycles: int,
    *,
    gradient: str = "none",
    gain: float = 1.0,
    home: ArrayLike | None = None,
    mu0: ArrayLike = 0.0,
    progress: Callable[[float], None] | None = None,
) -> LocalVersusGlobal:
    """:func:`local_scheme` and :func:`global_cycles` side by side."""
    local = local_scheme(problem, cycles, gradient=gradient, gain=gain, home=home, progress=progress)
    return LocalVersusGlobal(local=local, global_=global_cycles(problem, cycles, mu0=mu0))
