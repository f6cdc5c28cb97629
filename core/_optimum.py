"""The truly periodic optimum (beyond the paper): θ(t₀) free on the start fiber.

The paper fixes θ(t₀) and closes θ only (eq. 20); then θ̇(t₁) ≠ θ̇(t₀) in general
(solution A: ‖θ̇(t₁) − θ̇(t₀)‖ ≈ 0.1095). Letting the start move along the start
fiber f⁻¹(x(t₀)), parameterised by the fiber coordinate s (:mod:`core._fiber`), each
homotopy class gives a function r(s): the cost of the class's periodic solution
from θ(t₀) = θ₀(s), followed by continuation in s.

Why the velocity mismatch vanishes where r(s) is stationary. Varying the start of
an extremal of ∫p dt with θ(t₁) = θ(t₀) = θ₀(s) leaves only the boundary terms of
the first variation (the Euler–Lagrange equations 10/11 hold inside):

    dr/ds = (∂p/∂θ̇|_{t₁} − ∂p/∂θ̇|_{t₀})·dθ₀/ds = (M(θ₀)(θ̇(t₁) − θ̇(t₀)))·dθ₀/ds,

with M = I for the velocity cost. Since J(θ₀)θ̇(t₁) = ẋ(t₁) = ẋ(t₀) = J(θ₀)θ̇(t₀),
the mismatch θ̇(t₁) − θ̇(t₀) = cZ lies in the null space, which is also the fiber's
tangent; so dr/ds = c·ZᵀMZ·(Zᵀdθ₀/ds) vanishes exactly when the whole mismatch
does. This module does not assume it: it minimises r(s) from values of r alone,
then reports the mismatch there, the zero of the mismatch found independently, and
dr/ds from the formula against finite differences of r along the scan.

Method. (1)–(2) The coarse scan: :func:`core._continuation.continue_class` seeds
the class at the given start from the catalog (the cheapest class-K solution) and
follows it once round the fiber, s = s_given + 2πj/N, each point warm-started by
the secant through its neighbours and its class recomputed from its trajectory.
(3) Each discrete minimum of r along the scan is refined by Brent's method
(``minimize_scalar``, bounded; every value of r(s) is a Gauss–Newton search from
μ_f interpolated along the scan) and then by the vertex of a degree-6 least-squares
polynomial through 13 values of r within ±0.024 of it: r is smooth to about 1e-13
here while Brent alone stops at |s − s*| ≈ 1e-8 (r is flat to second order).
(4) The optimum is integrated over 5 periods with :func:`core._shoot.trajectory`
and its closure ‖θ(k t₁) − θ(t₀)‖ reported for k = 1..5.

On Task 1 the problem is symmetric under θ → −θ with time reversed (the mirror
image of the circle about the x-axis, run backwards, is the same circle), so r(s)
has pairs of mirror-image minima with equal r; the one nearest the given start
(along the fiber) is returned and all are listed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq, minimize_scalar

from ._continuation import Continuation, continue_class
from ._errors import RedundancyError, require
from ._fiber import start_on_fiber
from ._homotopy import homotopy_class
from ._problem import Problem
from ._search import search
from ._shoot import Shot, trajectory

FloatArray = NDArray[np.float64]
TWO_PI = 2.0 * math.pi

SEARCH_TOL = 1e-10
"""E = Σ|eᵢ| each Newton search must reach (Newton's last step usually lands near 1e-12)."""
SCAN_STEPS = 128
"""Continuation steps once around the fiber (Δs = 2π/128 ≈ 0.049)."""
POLY_HALF_WIDTH = 0.024
"""Half-width in s of the polynomial fit that refines each minimum."""
POLY_POINTS = 13
"""Values of r in that fit."""
POLY_DEGREE = 6
"""Degree of that fit."""
PERIODS = 5
"""Periods integrated from the optimum to check its periodicity."""
TIE = 1e-9
"""Minima whose r agree to this relative tolerance count as equal (mirror images)."""


@dataclasses.dataclass(frozen=True)
class FiberPoint:
    """The class's periodic solution from one start θ₀(s) on the start fiber."""

    s: float
    """Fiber coordinate of θ(t₀), wrapped into (−π, π]."""
    theta0: FloatArray
    """θ(t₀) = θ₀(s), shape (3,)."""
    mu_f: FloatArray
    """μ_f of the periodic solution, shape (1,)."""
    r: float
    """Its cost r = ∫p dt."""
    E: float
    """Its closure Σ|θᵢ(t₁) − θᵢ(t₀)|."""
    velocity_mismatch: float
    """‖θ̇(t₁) − θ̇(t₀)‖."""
    mismatch_along_z: float
    """Zᵀ(θ̇(t₁) − θ̇(t₀)): the signed mismatch (the whole mismatch is this times Z)."""
    dr_ds: float
    """(M(θ̇(t₁) − θ̇(t₀)))·dθ₀/ds: dr/ds from the boundary terms of the first variation."""
    theta_dot0: FloatArray
    """θ̇(t₀) = J⁺ẋ(t₀) − μ_f Z, shape (3,)."""


@dataclasses.dataclass(frozen=True)
class FiberMinimum:
    """A local minimum of r(s) in the class, refined."""

    point: FiberPoint
    """The solution at the refined minimiser s*."""
    s_brent: float
    """s* from Brent's method on r alone (before the polynomial refinement)."""
    s_from_mismatch: float
    """The zero of Zᵀ(θ̇(t₁) − θ̇(t₀)) in the same bracket, found independently (NaN if no sign change)."""
    curvature: float
    """d²r/ds² at s* (from the polynomial fit)."""


@dataclasses.dataclass(frozen=True)
class PeriodicOptimum:
    """The fully periodic solution (θ and θ̇ periodic) of a class: r minimised over the start fiber."""

    homotopy_class: int | None
    """The class (winding number), as computed at the optimum."""
    class_reason: str | None
    """Why the class could not be computed there (None if it was)."""
    optimum: FiberMinimum
    """The chosen minimum: lowest r, ties (mirror images) broken by nearness to the given start."""
    minima: tuple[FiberMinimum, ...]
    """Every local minimum of r(s) found in the class."""
    given: FiberPoint
    """The class's solution at the given θ(t₀) (for comparison)."""
    continuation: Continuation
    """The coarse scan: the class followed once round the fiber (:func:`core._continuation.continue_class`)."""
    closure_errors: FloatArray
    """‖θ(k t₁) − θ₀*‖ for k = 1..5, integrating eq. (11)/(10) on from (θ₀*, θ̇₀*)."""
    velocity_closure_errors: FloatArray
    """‖θ̇(k t₁) − θ̇₀*‖ for k = 1..5."""
    elapsed_s: float
    """Wall time."""

    @property
    def closure_error_5(self) -> float:
        """‖θ(5 t₁) − θ₀*‖."""
        return float(self.closure_errors[-1])


class _Evaluator:
    """r(s) and friends at starts on the fiber; counts shots."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.arm = problem.arm
        self.task = problem.task
        self.shots = 0

    def theta0(self, s: float) -> FloatArray:
        return start_on_fiber(self.arm, self.task, s)

    def tangent(self, s: float, h: float = 1e-6) -> FloatArray:
        """dθ₀/ds by central differences of the (analytic) fiber parameterisation."""
        return (self.theta0(s + h) - self.theta0(s - h)) / (2.0 * h)

    def solve(self, s: float, mu_guess: FloatArray) -> FiberPoint | None:
        """The periodic solution from θ₀(s) by Gauss–Newton from ``mu_guess``; None if it does not close."""
        try:
            problem = self.problem.with_start(self.theta0(s))
        except RedundancyError:
            return None
        result = search(problem, mu_guess, method="newton", tol=SEARCH_TOL, max_iter=40)
        self.shots += result.shots
        shot = result.shot
        if not (shot.ok and shot.E <= 10 * SEARCH_TOL):
            return None
        return self.point(problem, s, shot)

    def point(self, problem: Problem, s: float, shot: Shot) -> FiberPoint:
        mismatch = shot.theta_dot1 - shot.theta_dot0
        M = problem.metric(problem.theta0)
        return FiberPoint(
            s=wrap_s(s),
            theta0=problem.theta0.copy(),
            mu_f=shot.mu.copy(),
            r=shot.r,
            E=shot.E,
            velocity_mismatch=shot.velocity_mismatch,
            mismatch_along_z=float(problem.Z[:, 0] @ mismatch),
            dr_ds=float((M @ mismatch) @ self.tangent(s)),
            theta_dot0=shot.theta_dot0.copy(),
        )


def periodic_at(problem: Problem, s: float, mu_guess: ArrayLike) -> FiberPoint | None:
    """The periodic solution from the start θ₀(s) on ``problem``'s start fiber, by Gauss–Newton from ``mu_guess``.

    Returns None where the search does not close the cycle (E > 10·:data:`SEARCH_TOL`).
    """
    return _Evaluator(problem).solve(float(s), np.atleast_1d(np.asarray(mu_guess, dtype=float)))


def wrap_s(s: float) -> float:
    """s into (−π, π]."""
    w = math.remainder(float(s), TWO_PI)
    return math.pi if w <= -math.pi else w


def _refine_minimum(evaluator: _Evaluator, s: FloatArray, mus: FloatArray, i: int) -> FiberMinimum:
    """Brent on r(s) in the scan's bracket [s_{i−1}, s_{i+1}], then the vertex of a polynomial fit.

    ``s`` (increasing, unwrapped) and ``mus`` are the scan; μ_f is interpolated from it
    to warm-start every search.
    """

    def guess(x: float) -> FloatArray:
        return np.array([np.interp(x, s, mus)])

    def r_of(x: float) -> float:
        point = evaluator.solve(x, guess(x))
        return math.inf if point is None else point.r

    a, b = s[i - 1], s[i + 1]
    brent = minimize_scalar(r_of, bounds=(a, b), method="bounded", options={"xatol": 1e-10})
    s_brent = float(brent.x)
    xs = s_brent + np.linspace(-POLY_HALF_WIDTH, POLY_HALF_WIDTH, POLY_POINTS)
    rs = np.array([r_of(x) for x in xs])
    require(bool(np.all(np.isfinite(rs))), f"r(s) could not be evaluated around s = {wrap_s(s_brent):.6g}")
    poly = np.polynomial.Polynomial.fit(xs - s_brent, rs, POLY_DEGREE)
    d1 = poly.deriv()
    roots = d1.roots()
    roots = roots[np.abs(roots.imag) < 1e-9].real
    roots = roots[np.abs(roots) < POLY_HALF_WIDTH / 2]
    offset = float(roots[np.argmin(np.abs(roots))]) if roots.size else 0.0
    s_star = s_brent + offset
    best = evaluator.solve(s_star, guess(s_star))
    require(best is not None, f"the periodic solution at the refined minimiser s = {wrap_s(s_star):.6g} does not close")
    assert best is not None

    def along_z(x: float) -> float:
        point = evaluator.solve(x, guess(x))
        return math.nan if point is None else point.mismatch_along_z

    lo, hi = along_z(a), along_z(b)
    s_zero = math.nan
    if np.isfinite(lo) and np.isfinite(hi) and lo * hi < 0:
        s_zero = wrap_s(brentq(along_z, a, b, xtol=1e-14, rtol=4 * np.finfo(float).eps))
    return FiberMinimum(point=best, s_brent=wrap_s(s_brent), s_from_mismatch=s_zero, curvature=float(d1.deriv()(offset)))


def optimize_start(
    problem: Problem,
    klass: int = 0,
    *,
    steps: int = SCAN_STEPS,
    progress: Callable[[float], None] | None = None,
) -> PeriodicOptimum:
    """Minimise r over the start fiber within homotopy class ``klass`` (the fully periodic solution).

    Args:
        problem: Arm, task, cost and the given start θ(t₀) (the continuation starts there).
        klass: The homotopy class K (winding number, :func:`core._homotopy.homotopy_class`).
        steps: Continuation steps once around the fiber (the coarse scan of r(s)).
        progress: Told the fraction done.

    Raises:
        RedundancyError: For n ≠ 3, a start fiber that is not one closed curve, no
            class-K solution at the given start, or no minimum of r along the scan.
    """
    require(problem.arm.n == 3, f"optimising the start along its fiber needs 3 links, got {problem.arm.n}")
    require(int(klass) == klass, f"the homotopy class must be an integer, got {klass}")
    tic = time.perf_counter()

    def scan_progress(fraction: float) -> None:
        if progress is not None:
            progress(0.8 * fraction)

    # the coarse scan r(s): the class followed once round the fiber, its class checked at every point
    scan = continue_class(problem, klass=int(klass), steps=steps, tol=SEARCH_TOL, progress=scan_progress)
    s_scan, mus, r = scan.s, scan.mu_f, scan.r
    evaluator = _Evaluator(problem)
    given = evaluator.solve(s_scan[0], mus[:1])
    require(given is not None, "the class's solution does not close at the given start")
    assert given is not None
    # points whose neighbours both have larger r; with a full closed turn the given start is one too
    candidates = [i for i in range(1, len(r) - 1) if r[i] <= r[i - 1] and r[i] <= r[i + 1]]
    if scan.closes and r[0] <= r[1] and r[0] <= r[-2]:
        candidates.append(0)
    require(bool(candidates), f"r(s) has no interior minimum along the continuation ({scan.failure or 'no failure'})")
    minima: list[FiberMinimum] = []
    for count, i in enumerate(candidates):
        if i == 0:
            minima.append(_refine_minimum(evaluator, *_around_start(s_scan, mus)))
        else:
            minima.append(_refine_minimum(evaluator, s_scan, mus, i))
        if progress is not None:
            progress(0.8 + 0.15 * (count + 1) / len(candidates))
    s_given = given.s
    r_best = min(m.point.r for m in minima)
    tied = [m for m in minima if m.point.r <= r_best * (1.0 + TIE)]
    best = min(tied, key=lambda m: abs(math.remainder(m.point.s - s_given, TWO_PI)))
    star = problem.with_start(best.point.theta0)
    klass_star = homotopy_class(star, best.point.mu_f)
    _, theta_k, theta_dot_k, _ = trajectory(star, best.point.mu_f, samples=PERIODS + 1, periods=PERIODS)
    closure = np.linalg.norm(theta_k[1:] - star.theta0, axis=1)
    velocity_closure = np.linalg.norm(theta_dot_k[1:] - best.point.theta_dot0, axis=1)
    if progress is not None:
        progress(1.0)
    return PeriodicOptimum(
        homotopy_class=klass_star.value,
        class_reason=klass_star.reason,
        optimum=best,
        minima=tuple(sorted(minima, key=lambda m: m.point.r)),
        given=given,
        continuation=scan,
        closure_errors=closure,
        velocity_closure_errors=velocity_closure,
        elapsed_s=time.perf_counter() - tic,
    )


def _around_start(s: FloatArray, mus: FloatArray) -> tuple[FloatArray, FloatArray, int]:
    """A closed scan re-indexed so that its first point (the given start) lies inside it, and that point's index."""
    n = len(s) - 1  # the last point repeats the first, 2π later
    half = n // 2
    s_new = np.concatenate([s[half:n] - TWO_PI, s[: half + 1]])
    mus_new = np.concatenate([mus[half:n], mus[: half + 1]])
    return s_new, mus_new, n - half
