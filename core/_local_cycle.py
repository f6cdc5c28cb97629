"""The local scheme's limit cycle: a fixed point of its one-period return map (eq. 18).

Domain of the map. Eq. (18) keeps J(θ)θ̇ = ẋ(t) exactly (JJ⁺ = I and J(I − J⁺J) = 0, and the
same for the inertia-weighted J_M⁺ of eq. 9), so the tip error f(θ(t)) − x(t) is constant along
every solution. A start on the start fiber f⁻¹(x(t₀)) is therefore carried to the fiber of
x(t₁) = x(t₀), the same fiber, and the one-period return map

    P: f⁻¹(x(t₀)) → f⁻¹(x(t₀)),   θ(t₀) ↦ θ(t₁),

acts on the (n−2)-dimensional self-motion manifold. A limit cycle of the scheme is a fixed point
P(θ*) = θ* (angles modulo 2π): the unknowns are n − 2 coordinates on the fiber (one, the fiber
coordinate s of :mod:`core._fiber`, for three links).

Multipliers. DP = Φ(t₁), the monodromy matrix of the variational equation Φ̇ = (∂θ̇/∂θ)Φ,
Φ(t₀) = I. Linearising the conserved tip error gives J(θ₁)Φ = J(θ₀), so at a fixed point Φ maps
the fiber's tangent space (the null space of J, orthonormal basis Z) into itself; the
eigenvalues of ZᵀΦZ, an (n−2)×(n−2) matrix, are the *multipliers*: a displacement along the
fiber shrinks by |λ| per cycle, so the cycle attracts iff every |λ| < 1, and
−1/ln|λ| cycles reduce the drift e-fold. (The two other eigenvalues of Φ, transverse to the
fiber, are 1: the tip error is neither damped nor amplified.) ΦB for the n − 2 columns of a
tangent basis B is integrated beside θ, with (∂θ̇/∂θ)v from a complex step,
θ̇(θ + ihv) = θ̇(θ) + ih(∂θ̇/∂θ)v + O(h²) with h = 1e-30: exact to round-off, since every term of
eq. (18) (J, M, the pseudoinverses, ∇H with ∇w in closed form) is analytic in θ.

Method, three links (a simple start fiber). The fiber is a closed curve and P an
orientation-preserving homeomorphism of it (the time-t₁ map of a flow), so the lifted
displacement g(s) = s(P(θ₀(s))) − s keeps its sign between fixed points and the scheme's orbit
from s₀ moves monotonically in the direction of g(s₀) to the *first* fixed point that way (if
s₀ < s* and P(s₀) > s₀, then s₀ < P(s₀) < P(s*) = s*). So the start is marched along the fiber in
steps of 2π/:data:`MARCH_STEPS` (or of the scheme's own step g, when longer: P(s) cannot pass the
fixed point) in that direction until g changes sign, which brackets the fixed point the scheme
settles on; Newton on g (g′ = ⟨T₁, ΦT₀⟩/‖T₁‖² − 1, T = dθ/ds) then converges in a few cycles,
safeguarded by bisection in the bracket. If g keeps its sign all the way round the fiber, P has
no fixed point there (its rotation number is not 0: the arm walks round the fiber forever).
Limitation: a pair of fixed points closer together than the march step, with g of one sign on
both sides, is stepped over.

Method, other arms (n ≥ 4, or a fiber that is not one simple curve). There is no order on the
fiber: the map is iterated from θ(t₀) and, wherever the local restriction ZᵀΦZ is a
contraction (spectral radius < 1), a Newton step is taken instead in the tangent chart
θ ↦ retract(θ + Zδ), δ = (I − ZᵀΦZ)⁻¹Zᵀ(P(θ) − θ) (at most :data:`MAX_STEP` long), retracting
onto the fiber by Gauss–Newton on f(θ) = x(t₀); a Newton step that does not reduce
‖P(θ) − θ‖ is replaced by the map's own step. This finds an attracting cycle from θ(t₀) but,
unlike the march, does not prove it is the one the orbit reaches.

Accuracy. Each cycle is integrated like :func:`core._local.local_scheme` (DOP853,
rtol = atol = 1e-12), whose per-cycle error, about 1e-11, bounds the residual
‖P(θ*) − θ*‖ reachable; θ* is then accurate to about that over |1 − λ|.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from ._arm import as_finite_vector
from ._common import TWO_PI, wrap_angle
from ._errors import RedundancyError, require
from ._fiber import fiber_coordinates, fiber_points
from ._local import LOCAL_RTOL, _rate, criterion_gradient
from ._problem import Problem
from ._reference import joint_positions

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

CYCLE_TOL = 1e-10
"""Newton stops when its step (in s, or ‖δ‖ for n ≥ 4) is below this."""
MARCH_STEPS = 32
"""Steps once round the fiber in the search for the bracket (n = 3): Δs = 2π/32 ≈ 0.196."""
MAX_NEWTON = 30
"""Newton iterations allowed in the bracket (n = 3)."""
MAX_CYCLES = 400
"""Cycles allowed to the hybrid map-and-Newton iteration (n ≥ 4)."""
MAX_STEP = 0.5
"""Longest Newton step in the tangent chart (n ≥ 4), in rad."""
COMPLEX_STEP = 1e-30
"""Step h of the complex-step derivative of eq. (18)'s right-hand side."""
TANGENT_STEP = 1e-5
"""Step of the central difference of the (analytic) fiber parameterisation for T = dθ/ds."""


@dataclasses.dataclass(frozen=True)
class LimitCycle:
    """The cycle the local scheme of eq. (18) settles on: a fixed point of its return map on the start fiber."""

    theta0: FloatArray
    """θ* = θ(t₀) of the cycle, shape (n,), on the start fiber, P(θ*) = θ*."""
    s: float | None
    """Fiber coordinate of θ* (three links, simple fiber), else None."""
    r: float
    """Cost ∫p dt of one period of the cycle, for the problem's cost."""
    cost_velocity: float
    """∫½‖θ̇‖² dt over one period of the cycle."""
    cost_kinetic: float
    """∫½θ̇ᵀM(θ)θ̇ dt over one period of the cycle."""
    multipliers: ComplexArray
    """Eigenvalues of ZᵀΦZ (the return map's Jacobian on the fiber), shape (n−2,), largest modulus first."""
    stable: bool
    """Whether every |λ| < 1 (the cycle attracts nearby starts)."""
    closure: float
    """‖P(θ*) − θ*‖ (angles modulo 2π): the fixed-point residual."""
    tip_error: float
    """‖f(P(θ*)) − x(t₀)‖: the integration error of the last cycle."""
    cycles_integrated: int
    """One-period integrations spent (march, Newton and the final check)."""
    newton_iterations: int
    """Newton steps taken."""
    method: str
    """``"march+newton"`` (n = 3, simple fiber) or ``"iterate+newton"`` (otherwise)."""
    gradient: str
    """The criterion H of eq. (18)."""
    gain: float
    """α of eq. (18)."""
    weighted: bool
    """Whether J_M⁺ replaced J⁺."""
    elapsed_s: float
    """Wall time."""

    @property
    def settle_cycles(self) -> float:
        """Cycles for an e-fold reduction of the drift near the cycle, −1/ln max|λ| (inf if |λ| ≥ 1)."""
        rho = float(np.max(np.abs(self.multipliers)))
        return -1.0 / math.log(rho) if 0.0 < rho < 1.0 else (0.0 if rho == 0.0 else math.inf)


class _ReturnMap:
    """P(θ) (and P's derivative along given directions) by one integration of eq. (18)."""

    def __init__(
        self,
        problem: Problem,
        *,
        gradient: str,
        gain: float,
        home: FloatArray | None,
        weighted: bool,
        rtol: float,
    ) -> None:
        self.problem = problem
        self.grad_h = criterion_gradient(gradient, home=home)
        self.alpha = 0.0 if gradient == "none" else float(gain)
        self.weighted = weighted
        self.rtol = rtol
        self.n = problem.arm.n
        self.calls = 0

    def __call__(
        self, theta: FloatArray, directions: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray | None, float, float]:
        """(P(θ), Φ·directions (n, m) or None, ∫½‖θ̇‖², ∫½θ̇ᵀMθ̇) over one period from θ."""
        n, problem = self.n, self.problem
        m = 0 if directions is None else directions.shape[1]

        def rhs(t: float, y: FloatArray) -> FloatArray:
            theta_t = y[:n]
            if m == 0:
                theta_dot, M = _rate(t, theta_t, problem, self.grad_h, self.alpha, self.weighted)
                dV = np.empty(0)
            else:
                V = y[n : n + n * m].reshape(n, m)
                cols = []
                for j in range(m):
                    z, Mc = _rate(t, theta_t + 1j * COMPLEX_STEP * V[:, j], problem, self.grad_h, self.alpha, self.weighted)
                    cols.append(z.imag / COMPLEX_STEP)
                theta_dot, M = z.real, Mc.real
                dV = np.stack(cols, axis=1).ravel()
            return np.concatenate([theta_dot, dV, [0.5 * theta_dot @ theta_dot, 0.5 * theta_dot @ M @ theta_dot]])

        y0 = np.concatenate([theta, np.zeros(0) if m == 0 else directions.ravel(), [0.0, 0.0]])
        t0, t1 = problem.task.t0, problem.task.t1
        try:
            sol = solve_ivp(rhs, (t0, t1), y0, method="DOP853", rtol=self.rtol, atol=self.rtol)
        except np.linalg.LinAlgError as exc:
            raise RedundancyError(
                f"the local scheme's return map cannot be evaluated from θ = {np.round(theta, 6).tolist()}: "
                f"J(θ) became singular ({exc})"
            ) from exc
        self.calls += 1
        require(
            sol.success and bool(np.all(np.isfinite(sol.y[:, -1]))),
            f"the local scheme's return map cannot be evaluated from θ = {np.round(theta, 6).tolist()}: {sol.message}",
        )
        y1 = sol.y[:, -1]
        V1 = None if m == 0 else y1[n : n + n * m].reshape(n, m)
        return y1[:n].copy(), V1, float(y1[-2]), float(y1[-1])


def _retract(problem: Problem, theta: FloatArray) -> FloatArray:
    """θ moved back onto the start fiber by Gauss–Newton on f(θ) = x(t₀) (minimum-norm steps)."""
    target = problem.task.start_point
    lengths = problem.arm.lengths
    th = theta.copy()
    for _ in range(20):
        miss = problem.arm.tip(th) - target
        if float(np.linalg.norm(miss)) < 1e-14 * float(lengths.sum()):
            break
        th = th - np.linalg.pinv(problem.arm.jacobian(th)) @ miss
    return th


def _simple_fiber(problem: Problem) -> bool:
    if problem.arm.n != 3:
        return False
    try:
        fiber_points(problem.arm, problem.task.start_point, 0.0)
    except RedundancyError:
        return False
    return True


def local_limit_cycle(
    problem: Problem,
    *,
    gradient: str = "none",
    gain: float = 1.0,
    home: ArrayLike | None = None,
    weighted: bool | None = None,
    rtol: float = LOCAL_RTOL,
    tol: float = CYCLE_TOL,
    max_cycles: int = MAX_CYCLES,
    progress: Callable[[float], None] | None = None,
) -> LimitCycle:
    """The cycle the local scheme of eq. (18) settles on from ``problem.theta0``, by Newton on its return map.

    Args:
        problem: Arm, task, θ(t₀) and cost (the cost picks J⁺ or J_M⁺ as in :func:`core._local.local_scheme`).
        gradient: ``"none"``, ``"manipulability"`` or ``"home"`` (see :func:`core._local.criterion_gradient`).
        gain: α ≥ 0 of eq. (18).
        home: θ_home for ``"home"`` (default θ(t₀)).
        weighted: Use J_M⁺ instead of J⁺; default: whether the cost is the kinetic energy.
        rtol: rtol = atol of DOP853.
        tol: Newton stops when its step is below this (s, or ‖δ‖ in rad for n ≥ 4).
        max_cycles: Cycles allowed to the map-and-Newton iteration (n ≥ 4 or a fiber that is not simple).
        progress: Told a rough fraction done.

    Raises:
        RedundancyError: Bad input; no fixed point (the return map moves every start along the fiber
            the same way, n = 3); the map cannot be evaluated (a singular J on the way); or Newton does
            not converge. The message says which.
    """
    require(np.isfinite(gain) and gain >= 0.0, f"the gain α must be a finite number ≥ 0, got {gain}")
    require(np.isfinite(rtol) and 0.0 < rtol < 1e-3, f"rtol must lie in (0, 1e-3), got {rtol}")
    require(np.isfinite(tol) and tol > 0.0, f"tol must be a positive number, got {tol}")
    require(int(max_cycles) == max_cycles and max_cycles >= 1, f"max_cycles must be a positive integer, got {max_cycles}")
    n = problem.arm.n
    home_arr: FloatArray | None = None
    if gradient == "home":
        home_arr = problem.theta0.copy() if home is None else as_finite_vector(home, "θ_home", length=n)
    else:
        require(home is None, f"θ_home is only used by the home criterion, not by {gradient!r}")
    use_inertia = problem.cost != "velocity" if weighted is None else bool(weighted)
    tic = time.perf_counter()
    pmap = _ReturnMap(problem, gradient=gradient, gain=gain, home=home_arr, weighted=use_inertia, rtol=rtol)
    if _simple_fiber(problem):
        theta_star, newton = _march_and_newton(problem, pmap, tol, progress)
        method = "march+newton"
    else:
        theta_star, newton = _iterate_and_newton(problem, pmap, tol, int(max_cycles), progress)
        method = "iterate+newton"
    # the final check: one more cycle from θ* with the derivative along the fiber's tangent space
    Z = problem.arm.null_basis(theta_star)
    theta1, V, cost_v, cost_k = pmap(theta_star, Z)
    assert V is not None
    multipliers = np.linalg.eigvals(Z.T @ V).astype(complex)
    multipliers = multipliers[np.argsort(-np.abs(multipliers))]
    closure = float(np.linalg.norm(wrap_angle(theta1 - theta_star)))
    s_star = float(fiber_coordinates(problem.arm, problem.task.start_point, theta_star)[0]) if method == "march+newton" else None
    tip_error = float(np.linalg.norm(joint_positions(theta1, problem.arm.lengths)[-1] - problem.task.start_point))
    if progress is not None:
        progress(1.0)
    return LimitCycle(
        theta0=theta_star,
        s=s_star,
        r=cost_k if problem.kinetic else cost_v,
        cost_velocity=cost_v,
        cost_kinetic=cost_k,
        multipliers=multipliers,
        stable=bool(np.all(np.abs(multipliers) < 1.0)),
        closure=closure,
        tip_error=tip_error,
        cycles_integrated=pmap.calls,
        newton_iterations=newton,
        method=method,
        gradient=gradient,
        gain=pmap.alpha,
        weighted=use_inertia,
        elapsed_s=time.perf_counter() - tic,
    )


def _march_and_newton(
    problem: Problem, pmap: _ReturnMap, tol: float, progress: Callable[[float], None] | None
) -> tuple[FloatArray, int]:
    """n = 3: bracket the first fixed point in the orbit's direction along s, then safeguarded Newton (module docstring)."""
    arm, x0 = problem.arm, problem.task.start_point

    def theta_at(s: float) -> FloatArray:
        return fiber_points(arm, x0, s)

    def s_of(theta: FloatArray) -> float:
        return float(fiber_coordinates(arm, x0, theta)[0])

    def g(s: float, near: float | None = None) -> float:
        """Lifted displacement s(P(θ₀(s))) − s (the branch nearest ``near``)."""
        value = float(wrap_angle(s_of(pmap(theta_at(s))[0]) - s))
        if near is not None:
            value += TWO_PI * round((near - value) / TWO_PI)
        return value

    def g_and_slope(s: float, near: float) -> tuple[float, float]:
        T0 = (theta_at(s + TANGENT_STEP) - theta_at(s - TANGENT_STEP)) / (2 * TANGENT_STEP)
        theta1, V, _, _ = pmap(theta_at(s), T0[:, None])
        assert V is not None
        s1 = s_of(theta1)
        T1 = (theta_at(s1 + TANGENT_STEP) - theta_at(s1 - TANGENT_STEP)) / (2 * TANGENT_STEP)
        value = float(wrap_angle(s1 - s))
        value += TWO_PI * round((near - value) / TWO_PI)
        return value, float(T1 @ V[:, 0] / (T1 @ T1)) - 1.0

    s0 = s_of(problem.theta0)
    g0 = g(s0)
    if abs(g0) <= tol:
        return theta_at(s0), 0
    direction = 1.0 if g0 > 0 else -1.0
    step = TWO_PI / MARCH_STEPS
    a, ga = s0, g0
    b = gb = math.nan
    travelled = 0.0
    while travelled < TWO_PI:
        # a step of the scheme itself (to P(a)) cannot pass the fixed point: take it when it is longer
        advance = max(step, abs(ga))
        s = a + direction * advance
        travelled += advance
        gs = g(s, near=ga)
        if progress is not None:
            progress(0.5 * min(1.0, travelled / TWO_PI))
        if gs * direction <= 0.0:
            b, gb = s, gs
            break
        a, ga = s, gs
    require(
        math.isfinite(b),
        f"the local scheme has no limit cycle here: its return map moves every start on the fiber the same way "
        f"(marched once round it, |s(θ(t₁)) − s(θ(t₀))| ≥ {min(abs(ga), abs(g0)):.3g} everywhere): the arm walks round "
        "the self-motion manifold, cycle after cycle",
    )
    if gb == 0.0:
        return theta_at(b), 0
    # safeguarded Newton in the bracket [a, b] (g(a)·direction > 0 > g(b)·direction)
    x = b if abs(gb) < abs(ga) else a
    near = gb if x == b else ga
    lo, hi = min(a, b), max(a, b)
    for it in range(1, MAX_NEWTON + 1):
        gx, slope = g_and_slope(x, near)
        near = gx
        if progress is not None:
            progress(0.5 + 0.5 * it / MAX_NEWTON)
        if gx == 0.0:
            return theta_at(x), it
        # keep the bracket: the side where g has the march's sign is "behind" the root
        if (gx * direction > 0) == (direction > 0):
            lo = x
        else:
            hi = x
        x_new = x - gx / slope if slope != 0.0 else math.nan
        if not (lo < x_new < hi):
            x_new = 0.5 * (lo + hi)
        if abs(x_new - x) < tol or hi - lo < tol:
            return theta_at(x_new), it
        x = x_new
    raise RedundancyError(
        f"Newton on the local scheme's return map did not converge in {MAX_NEWTON} cycles (bracket [{lo:.12g}, {hi:.12g}] in s)"
    )


def _iterate_and_newton(
    problem: Problem, pmap: _ReturnMap, tol: float, max_cycles: int, progress: Callable[[float], None] | None
) -> tuple[FloatArray, int]:
    """Any n: the map iterated, with Newton steps in the tangent chart where it contracts (module docstring)."""
    theta = problem.theta0.copy()
    Z = problem.arm.null_basis(theta)
    theta1, V, _, _ = pmap(theta, Z)
    newton = 0
    for k in range(max_cycles):
        assert V is not None
        residual = wrap_angle(theta1 - theta)
        size = float(np.linalg.norm(residual))
        if progress is not None:
            progress(min(0.9, k / max_cycles))
        A = Z.T @ V
        candidate: FloatArray | None = None
        if float(np.max(np.abs(np.linalg.eigvals(A)))) < 1.0:
            delta = np.linalg.solve(np.eye(A.shape[0]) - A, Z.T @ residual)
            length = float(np.linalg.norm(delta))
            if length < tol:
                return _retract(problem, theta + Z @ delta), newton + 1
            if length > MAX_STEP:
                delta *= MAX_STEP / length
            candidate = _retract(problem, theta + Z @ delta)
        if candidate is not None:
            Zc = problem.arm.null_basis(candidate)
            t1c, Vc, _, _ = pmap(candidate, Zc)
            if float(np.linalg.norm(wrap_angle(t1c - candidate))) < size:
                theta, Z, theta1, V = candidate, Zc, t1c, Vc
                newton += 1
                continue
        # the map's own step (one cycle of the scheme)
        theta = _retract(problem, theta + residual)
        if size < tol:
            return theta, newton
        Z = problem.arm.null_basis(theta)
        theta1, V, _, _ = pmap(theta, Z)
    raise RedundancyError(
        f"the local scheme did not settle within {max_cycles} cycles (last drift per cycle "
        f"{float(np.linalg.norm(wrap_angle(theta1 - theta))):.3g} rad): no attracting limit cycle was found"
    )
