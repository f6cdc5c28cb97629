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

Method. (1) The coarse scan: :func:`core._continuation.continue_class` seeds the
class at the given start from the catalog (the cheapest class-K solution) and follows
it once round the fiber, s = s_given + 2πj/N, its class recomputed at every point
(passing the folds of a branch that turns back in s, so the scan may run back and forth).
(2) Seeds: every sign change of dr/ds that is a minimum in s (from − to + as s increases)
along the scan and every discrete minimum of r away from a fold. (3) Each seed is refined by the direct periodic solve
(:func:`core._periodic.solve_periodic`: Gauss–Newton on θ(t₁) = θ(t₀), θ̇(t₁) = θ̇(t₀)
for (s, μ) together, the integrator tightened for it where its error estimate asks),
which lands on the stationary point of r; its class is checked, and r is solved at
s* ± :data:`CURVATURE_STEP` for d²r/ds² (a minimum needs > 0) and, from r alone, the
parabola's vertex as an independent estimate of s*. (4) The optimum is integrated
over 5 periods with :func:`core._shoot.trajectory` and its closure
‖θ(k t₁) − θ(t₀)‖ reported for k = 1..5.

On Task 1 the problem is symmetric under θ → −θ with time reversed (the mirror
image of the circle about the x-axis, run backwards, is the same circle), so r(s)
has pairs of mirror-image minima with equal r; the one nearest the given start
(along the fiber) is returned and all are listed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from ._catalog import Catalog
from ._common import TWO_PI, wrap_angle
from ._continuation import CLASS_SAMPLES, Continuation, continue_class
from ._errors import RedundancyError, require
from ._fiber import start_on_fiber
from ._homotopy import HomotopyClass, homotopy_class
from ._periodic import GOAL, PeriodicSolve, multipliers_of, return_map, solve_periodic
from ._problem import Problem
from ._search import search
from ._shoot import Shot, trajectory
from ._solution import PeriodicSolution
from ._tolerance import CLOSURE_GOAL as TOLERANCE_CLOSURE_GOAL
from ._tolerance import REQUESTED_E, STALL_E, stall_retries

FloatArray = NDArray[np.float64]

SEARCH_TOL = REQUESTED_E
"""E = Σ|eᵢ| each Newton search must reach (Newton's last step usually lands near 1e-12)."""
SCAN_STEPS = 32
"""Continuation steps once around the fiber (Δs = 2π/32 ≈ 0.2; a failed step is halved): the scan only seeds the
direct solve, which finds each minimum from a sign change of dr/ds or a discrete minimum of r between grid points.
tests/test_optimum.py checks that a scan twice as dense finds no other minimum, on every class of Task 1 (both
starts and costs) and R = 1.5/C = 5.5. Coarser scans were tried: at 16 steps the seeds of several kinetic-energy
classes of Task 1 are too far off for the direct solve (it does not converge, or lands on another class), and at 12
class +1 from the C/D start (kinetic energy) loses its minimum."""
CURVATURE_STEP = 1e-3
"""Offset in s of the two fixed-start solves that give d²r/ds² and the parabola vertex."""
DUPLICATE_S = 1e-6
"""Minima closer than this in s and in μ_f (relative) are the same one (past a fold, two minima of a class can
share s on different sheets of its branch)."""
CLOSURE_GOAL = TOLERANCE_CLOSURE_GOAL
"""‖θ(5t₁) − θ₀*‖ and ‖θ̇(5t₁) − θ̇₀*‖ the optimum is solved accurately enough for (where float64 allows)."""
CLOSURE_RETRIES = 3
"""More accurate re-solves of the optimum at most."""
PERIODS = 5
"""Periods integrated from the optimum to check its periodicity."""
TIE = 1e-9
"""Minima whose r agree to this relative tolerance count as equal (mirror images)."""
SECANT = True
"""In :func:`core._periodic.solve_periodic`'s finite-difference fallback (its follower-lane derivatives take one
compiled call per iteration anyway), update ∂F/∂s by secants (``secant``): one compiled call per Gauss–Newton
iteration instead of three. On Task 1 (A/B start, every class) it takes 287 instead of 353 calls
for all the refinements, and every minimum's r and s agree with the central-difference solves to 4e-10 and 3e-11."""
BRACKET_XTOL = 1e-12
"""Brent's tolerance in s on the zero of dr/ds where the direct solve needs a closer seed (:func:`_bracketed`)."""


@dataclasses.dataclass(frozen=True)
class FiberPoint:
    """The class's periodic solution from one start θ₀(s) on the start fiber."""

    solution: PeriodicSolution
    """μ_f (shape (1,)), θ(t₀) = θ₀(s) (shape (3,)), E, r, the velocity mismatch and σ_min of the periodic
    solution (its class is not computed here)."""
    s: float
    """Fiber coordinate of θ(t₀), wrapped into (−π, π]."""
    mismatch_along_z: float
    """Zᵀ(θ̇(t₁) − θ̇(t₀)): the signed mismatch (the whole mismatch is this times Z)."""
    dr_ds: float
    """(M(θ̇(t₁) − θ̇(t₀)))·dθ₀/ds: dr/ds from the boundary terms of the first variation."""
    theta_dot0: FloatArray
    """θ̇(t₀) = J⁺ẋ(t₀) − μ_f Z, shape (3,)."""
    E_error: float = float("nan")
    """Estimated integration error of E (:func:`core._tolerance.error_estimate`; NaN if not estimated)."""
    velocity_error: float = float("nan")
    """Estimated integration error of θ̇(t₁), so of the velocity mismatch."""
    r_error: float = float("nan")
    """Estimated integration error of r."""
    integrator_tol: float = float("nan")
    """rtol = atol of DOP853 for these values."""
    problem: Problem | None = dataclasses.field(default=None, repr=False, compare=False)
    """The problem at θ₀(s) with that integrator tolerance (None if not kept)."""


@dataclasses.dataclass(frozen=True)
class FiberMinimum:
    """A local minimum of r(s) in the class, refined."""

    point: FiberPoint
    """The solution at the refined minimiser s*."""
    s_brent: float
    """s* from values of r alone: the vertex of the parabola through r(s* − h), r(s*), r(s* + h),
    h = CURVATURE_STEP (the name is kept from an earlier Brent search; independent of the mismatch)."""
    s_from_mismatch: float
    """The zero of θ̇(t₁) − θ̇(t₀) (with θ(t₁) = θ(t₀)) from the direct periodic solve: s* itself."""
    curvature: float
    """d²r/ds² at s*: central difference of the boundary term dr/ds at s* ± CURVATURE_STEP."""


@dataclasses.dataclass(frozen=True)
class PeriodicOptimum:
    """The fully periodic solution (θ and θ̇ periodic) of a class: r minimised over the start fiber."""

    homotopy_class: HomotopyClass
    """The class (winding number) as computed at the optimum, or why it could not be."""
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
    notes: tuple[str, ...] = ()
    """Seeds of the scan that gave no minimum of the class, and why (e.g. a maximum of r)."""
    return_map: FloatArray = dataclasses.field(default_factory=lambda: np.eye(2))
    """∂(s₁, μ₁)/∂(s, μ) of the one-period map at the optimum (:func:`core._periodic.return_map`, from a fresh
    central-difference Jacobian there), shape (2, 2)."""

    @property
    def multipliers(self) -> NDArray[np.complex128]:
        """Floquet multipliers of the optimum, largest modulus first, shape (6,).

        The eigenvalues of the one-period return map on the constraint (``return_map``,
        from the direct solve's shooting map) and four exact ones (:func:`core._periodic.return_map`);
        they agree with the eigenvalues of the finite-difference monodromy
        (:func:`core._periodic.monodromy`) to its accuracy (tests/test_optimum.py).
        """
        return multipliers_of(self.return_map)

    @property
    def closure_floor(self) -> float:
        """The 5-period closure that one period's error explains: ε·Σ_{k<5} |λ_max|ᵏ.

        ε = the largest of the first period's closure (this integration's own one-period
        error) and the estimated true errors of θ(t₁), θ̇(t₁) (:mod:`core._tolerance`);
        λ_max = the largest Floquet multiplier. An error made in one period grows by
        about |λ_max| in every later one, so for an unstable solution no float64
        integration closes much better than this however accurately it is solved.
        (‖Mᵏ‖ would bound it rigorously but is useless here: M also maps the directions
        off the task's constraint, which the solution never takes, and they grow ≈ 10⁶.)
        """
        point = self.optimum.point
        eps = max(
            float(self.closure_errors[0]),
            float(self.velocity_closure_errors[0]),
            float(np.nan_to_num(point.E_error)),
            float(np.nan_to_num(point.velocity_error)),
        )
        growth = max(1.0, float(np.abs(self.multipliers[0])))
        return eps * sum(growth**k for k in range(PERIODS))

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
        """The periodic solution from θ₀(s) by Gauss–Newton from ``mu_guess``; None if it does not close.

        "Closes" is the search's own acceptance: E < max(SEARCH_TOL, the noise floor). A search that stalls on the
        integrator's noise just above it (σ underflow close to a root) is repeated from where it stopped, at
        τ/STALL_TIGHTENING down to TIGHTEST_TOL, by the rule of the continuation's correctors
        (:func:`core._tolerance.stall_retries`); the point records its τ. Measured: a rest-to-rest ellipse whose
        class-0 root at the given start stalls at E = 1.74e-10 against a floor of 1.6e-10.
        """
        try:
            problem = self.problem.with_start(self.theta0(s))
        except RedundancyError:
            return None
        retries = stall_retries(problem)
        while True:
            result = search(problem, mu_guess, method="newton", tol=SEARCH_TOL, max_iter=40)
            self.shots += result.shots
            shot = result.shot
            if shot.solution.ok and result.converged:
                return self.point(problem, s, shot)
            on_noise = result.stall_kind == "sigma_underflow" and shot.solution.ok and shot.solution.E < STALL_E
            tighter = next(retries, None) if on_noise else None
            if tighter is None:
                return None
            problem, mu_guess = tighter, shot.solution.mu

    def point(self, problem: Problem, s: float, shot: Shot, solved: PeriodicSolve | None = None) -> FiberPoint:
        mismatch = shot.theta_dot1 - shot.theta_dot0
        M = problem.metric(problem.theta0)
        return FiberPoint(
            solution=shot.solution,
            s=wrap_s(s),
            mismatch_along_z=float(problem.Z[:, 0] @ mismatch),
            dr_ds=float((M @ mismatch) @ self.tangent(s)),
            theta_dot0=shot.theta_dot0.copy(),
            E_error=math.nan if solved is None else solved.E_error,
            velocity_error=math.nan if solved is None else solved.velocity_error,
            r_error=math.nan if solved is None else solved.r_error,
            integrator_tol=problem.integrator_tol,
            problem=problem,
        )


def periodic_at(problem: Problem, s: float, mu_guess: ArrayLike) -> FiberPoint | None:
    """The periodic solution from the start θ₀(s) on ``problem``'s start fiber, by Gauss–Newton from ``mu_guess``.

    Returns None where the search does not close the cycle (E above SEARCH_TOL or the noise floor).
    """
    return _Evaluator(problem).solve(float(s), np.atleast_1d(np.asarray(mu_guess, dtype=float)))


def wrap_s(s: float) -> float:
    """A fiber coordinate into (−π, π] (the fiber's convention), by the one angle wrap of [−π, π)."""
    return -float(wrap_angle(-float(s)))


def _spacing(scan: Continuation) -> float:
    """The largest step in s between neighbouring points of a scan (0 for a single point)."""
    s = scan.s
    return float(np.max(np.abs(np.diff(s)))) if len(s) > 1 else 0.0


def is_new_minimum(found: FiberMinimum, minima: Sequence[FiberMinimum]) -> bool:
    """Whether ``found`` differs from every one of ``minima`` (in s modulo 2π, or in μ_f)."""
    s, mu = found.point.s, float(found.point.solution.mu[0])
    return all(
        abs(math.remainder(s - m.point.s, TWO_PI)) > DUPLICATE_S
        or abs(mu - float(m.point.solution.mu[0])) > DUPLICATE_S * (1.0 + abs(mu))
        for m in minima
    )


def _seeds(scan: Continuation) -> list[tuple[float, float]]:
    """(s, μ_f) seeds of the minima of r(s) along the scan.

    Every sign change of dr/ds between neighbouring points that is a minimum in s (from − to + as s
    increases: dr/ds is the exact boundary term of the first variation, so a minimum between two points
    shows even where r itself looks flat), at the linear zero; and every discrete minimum of r not
    already seeded by a sign change on either side of it along the path (on a closed turn the first
    point counts too; along the path, not in s, so that the sheets of a folded branch stay apart) and
    not at a fold, where s turns back (r is stationary along the branch there, dr/dσ = dr/ds·ds/dσ,
    without being a periodic solution).
    """
    s, mus, r, d = scan.s, scan.mu_f, scan.r, scan.dr_ds
    seeds: list[tuple[float, float]] = []
    seeded: set[int] = set()  # the intervals (i, i + 1) holding a sign-change seed
    for i in range(len(s) - 1):
        way = 1.0 if s[i + 1] >= s[i] else -1.0  # past a fold the branch runs in decreasing s
        if way * d[i] < 0.0 <= way * d[i + 1]:
            w = -d[i] / (d[i + 1] - d[i])
            seeds.append((float(s[i] + w * (s[i + 1] - s[i])), float(mus[i] + w * (mus[i + 1] - mus[i]))))
            seeded.add(i)
    closed = bool(scan.closes)
    last = len(r) - 1
    for i in range(len(r)):
        if i == 0 and not closed:
            continue
        if i == last and closed:
            continue  # the same point as the first
        before = r[i - 1] if i > 0 else r[last - 1]
        after = r[i + 1] if i < last else math.inf
        if 0 < i < last and (s[i] - s[i - 1]) * (s[i + 1] - s[i]) < 0.0:
            continue  # a fold
        beside = {i, i - 1 if i > 0 else last - 1}
        if r[i] <= before and r[i] <= after and not beside & seeded:
            seeds.append((float(s[i]), float(mus[i])))
    return seeds


def _mu_slope(jacobian: FloatArray) -> float:
    """dμ/ds along the fixed-start solutions θ(t₁) = θ₀(s) from ∂F/∂(s, μ) (its θ rows, least squares); 0 if not finite."""
    d_s, d_mu = jacobian[:3, 0], jacobian[:3, 1]
    slope = -float(d_mu @ d_s) / float(d_mu @ d_mu) if float(d_mu @ d_mu) > 0 else 0.0
    return slope if math.isfinite(slope) else 0.0


def _bracketed(problem: Problem, seed: tuple[float, float], spacing: float) -> tuple[float, float] | None:
    """(s, μ) of the zero of dr/ds along the branch within ``spacing``/2 of ``seed``, by Brent's method on the
    fixed-start solutions (each closed by Gauss–Newton from the μ of the nearest solved start); None without a
    sign change there or where a start does not close.

    The fallback of :func:`_refine` where the direct periodic solve from the seed does not converge or leaves the
    class: every evaluation stays on the branch (a fixed-start solve near its neighbour), so the zero found is the
    branch's own stationary point of r.
    """
    evaluator = _Evaluator(problem)
    known: list[tuple[float, float]] = [seed]

    def slope(s: float) -> float:
        near = min(known, key=lambda q: abs(q[0] - s))
        point = evaluator.solve(s, np.array([near[1]]))
        if point is None:
            raise RedundancyError(f"the branch does not close at s = {s:.6g}")
        known.append((s, float(point.solution.mu[0])))
        return point.dr_ds

    half = 0.5 * spacing
    try:
        lo, hi = slope(seed[0] - half), slope(seed[0] + half)
        if not lo < 0.0 < hi:
            return None
        root = float(brentq(slope, seed[0] - half, seed[0] + half, xtol=BRACKET_XTOL))
    except (RedundancyError, ValueError, RuntimeError):
        return None
    slope(root)
    return root, known[-1][1]


def _refine(problem: Problem, klass: int, seed: tuple[float, float], spacing: float = 0.0) -> FiberMinimum | str:
    """The minimum of r(s) near ``seed`` by the direct periodic solve, or why there is none.

    The solve (:func:`core._periodic.solve_periodic`) makes θ and θ̇ periodic at once,
    i.e. it finds the stationary point of r(s) (dr/ds vanishes with the mismatch). Then
    r is solved for at the fixed starts s* ± :data:`CURVATURE_STEP` (Gauss–Newton on μ
    only), which gives d²r/ds² (from the boundary terms dr/ds there) and, from the three
    values of r alone, the vertex of their parabola (``s_brent``), an estimate of s*
    independent of the mismatch.
    """
    solved = solve_periodic(problem, seed[0], seed[1], goal=GOAL, secant=SECANT)
    hc = homotopy_class(solved.problem, solved.mu_f, samples=CLASS_SAMPLES) if solved.converged else None
    if (hc is None or hc.value != klass) and spacing > 0.0:
        # the seed may be too far from the stationary point for Gauss–Newton: find it along the branch first
        found = _bracketed(problem, seed, spacing)
        if found is not None:
            again = solve_periodic(problem, found[0], found[1], goal=GOAL, secant=SECANT)
            if again.converged:
                solved = again
                hc = homotopy_class(solved.problem, solved.mu_f, samples=CLASS_SAMPLES)
    if hc is None:
        return f"the periodic solve from s = {wrap_s(seed[0]):.6g} did not converge: {solved.message}"
    if hc.value != klass:
        return f"the periodic solve from s = {wrap_s(seed[0]):.6g} landed on class {hc.value}, not {klass} ({hc.reason})"
    evaluator = _Evaluator(solved.problem)
    star = evaluator.point(solved.problem, solved.s, solved.shot, solved)
    h = CURVATURE_STEP
    slope = _mu_slope(solved.jacobian)  # dμ/ds of the fixed-start solution: the searches start h·slope away
    ahead = evaluator.solve(solved.s + h, solved.mu_f + h * slope)
    behind = evaluator.solve(solved.s - h, solved.mu_f - h * slope)
    if ahead is None or behind is None:
        return f"r(s) could not be evaluated beside s = {star.s:.6g}"
    curvature = (ahead.dr_ds - behind.dr_ds) / (2 * h)
    if not curvature > 0:
        return f"the stationary point at s = {star.s:.6g} is not a minimum (d²r/ds² = {curvature:.3g})"
    second = ahead.solution.r - 2 * star.solution.r + behind.solution.r
    vertex = solved.s + h * (behind.solution.r - ahead.solution.r) / (2 * second) if second > 0 else solved.s
    return FiberMinimum(point=star, s_brent=wrap_s(vertex), s_from_mismatch=star.s, curvature=float(curvature))


def _closure(point: FiberPoint) -> tuple[FloatArray, FloatArray]:
    """(‖θ(k t₁) − θ₀‖, ‖θ̇(k t₁) − θ̇₀‖) for k = 1..PERIODS, integrated at the point's own tolerance."""
    assert point.problem is not None
    _, theta_k, theta_dot_k, _ = trajectory(point.problem, point.solution.mu, samples=PERIODS + 1, periods=PERIODS)
    return np.linalg.norm(theta_k[1:] - point.solution.theta0, axis=1), np.linalg.norm(theta_dot_k[1:] - point.theta_dot0, axis=1)


def closure_goal(closure: FloatArray, velocity: FloatArray, goal: float) -> float | None:
    """The goal of the next re-solve of an optimum, or None when its closure needs none (or cannot improve).

    ``closure``/``velocity``: ‖θ(k t₁) − θ₀*‖, ‖θ̇(k t₁) − θ̇₀*‖ for k = 1..PERIODS; ``goal``: the last
    solve's. The first period is wanted right to 0.2·CLOSURE_GOAL/G, G = (worst of period PERIODS)/(worst
    of period 1) the measured amplification, and at least ten times tighter than before.
    """
    worst = max(float(closure[-1]), float(velocity[-1]))
    if worst < CLOSURE_GOAL or not np.all(np.isfinite(closure)):
        return None
    growth = worst / max(float(closure[0]), float(velocity[0]), 1e-300)
    return max(1e-14, min(0.1 * goal, 0.2 * CLOSURE_GOAL / max(growth, 1.0)))


def _periodic_over_periods(problem: Problem, best: FiberMinimum) -> tuple[FiberMinimum, FloatArray, FloatArray]:
    """The optimum, solved again more accurately while its 5-period closure exceeds :data:`CLOSURE_GOAL`.

    An unstable periodic solution amplifies its residual and each period's integration
    error by its largest Floquet multiplier every period (≈ 8× for class ±1 of Task 1),
    so a closure of 1e-8 after 5 periods needs the first period right to about
    1e-8/G, G = c₅/c₁ the measured amplification over periods 1→5. The direct solve is
    repeated from the optimum with goal 0.2·CLOSURE_GOAL/G (which tightens the
    integrator, :mod:`core._tolerance`), at most :data:`CLOSURE_RETRIES` times.
    """
    closure, velocity = _closure(best.point)
    goal: float | None = GOAL
    for _ in range(CLOSURE_RETRIES):
        goal = closure_goal(closure, velocity, goal)
        if goal is None:
            break
        worst = max(float(closure[-1]), float(velocity[-1]))
        solved = solve_periodic(
            best.point.problem or problem, best.point.s, float(best.point.solution.mu[0]), goal=goal, secant=SECANT
        )
        if not solved.converged:
            break
        point = _Evaluator(solved.problem).point(solved.problem, solved.s, solved.shot, solved)
        new_closure, new_velocity = _closure(point)
        if not max(new_closure[-1], new_velocity[-1]) < worst:
            break
        best = dataclasses.replace(best, point=point, s_from_mismatch=point.s)
        closure, velocity = new_closure, new_velocity
    return best, closure, velocity


def optimize_scanned(
    problem: Problem,
    klass: int = 0,
    *,
    steps: int = SCAN_STEPS,
    progress: Callable[[float], None] | None = None,
    listing: Catalog | None = None,
) -> PeriodicOptimum:
    """Minimise r over the start fiber within homotopy class ``klass`` (the fully periodic solution), step by step.

    Args:
        problem: Arm, task, cost and the given start θ(t₀) (the continuation starts there).
        klass: The homotopy class K (winding number, :func:`core._homotopy.homotopy_class`).
        steps: Continuation steps once around the fiber (the coarse scan of r(s)).
        progress: Told the fraction done.
        listing: A catalog of the given start already computed (seeds the class without another).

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
    scan = continue_class(problem, klass=int(klass), steps=steps, tol=SEARCH_TOL, progress=scan_progress, listing=listing)
    start = 0
    if not scan.complete:  # stopped at a fold: the branch the other way from the given start too
        scan, start = _both_ways(problem, int(klass), steps, scan, listing)
    return optimum_of_scan(problem, int(klass), scan, progress=progress, tic=tic, start=start)


def _both_ways(
    problem: Problem, klass: int, steps: int, ahead: Continuation, listing: Catalog | None
) -> tuple[Continuation, int]:
    """``ahead`` (stopped part of the way round, e.g. at a fold) joined with the class followed from the given start
    in decreasing s, at most as far as makes one turn with ``ahead``; and the index of the given start in it.

    A branch that ends at a fold ahead of the given start usually ends at another behind it: the scan then covers
    the whole s-monotone piece of the class's solutions through the given start, so no minimum of r on it is missed.
    """
    covered = float(ahead.s.max() - ahead.s[0])  # past a fold the path runs back: as far as it got
    remaining = 1.0 - covered / TWO_PI
    if remaining <= 1e-9:
        return ahead, 0
    try:
        behind = continue_class(problem, klass=klass, steps=steps, turns=-remaining, tol=SEARCH_TOL, listing=listing)
    except RedundancyError:
        return ahead, 0
    reached = behind.failure if behind.failure is not None else f"reached s = {behind.points[-1].s:.6g}"
    joined = Continuation(
        homotopy_class=ahead.homotopy_class,
        points=(*behind.points[:0:-1], *ahead.points),
        s_range=(behind.points[-1].s, ahead.points[-1].s),
        complete=False,
        closes=None,
        failure=f"ahead of the given start: {ahead.failure}; behind it: {reached}",
        shots=ahead.shots + behind.shots,
        step_times=np.concatenate([behind.step_times, ahead.step_times]),
        elapsed_s=ahead.elapsed_s + behind.elapsed_s,
        folds=ahead.folds,
    )
    return joined, len(behind.points) - 1


def optimum_of_scan(
    problem: Problem,
    klass: int,
    scan: Continuation,
    *,
    progress: Callable[[float], None] | None = None,
    tic: float | None = None,
    start: int = 0,
) -> PeriodicOptimum:
    """Steps (2)–(4) of :func:`core._optimum_classes.optimize_start` from its coarse scan (the class once round the fiber).

    ``tic``: the ``perf_counter`` the reported ``elapsed_s`` counts from (default: now); ``start``: the index of
    the given start among the scan's points (0 unless the scan also went the other way, :func:`_both_ways`).
    """
    tic = time.perf_counter() if tic is None else tic
    evaluator = _Evaluator(problem)
    given = evaluator.solve(scan.s[start], scan.mu_f[start : start + 1])
    require(given is not None, "the class's solution does not close at the given start")
    assert given is not None
    seeds = _seeds(scan)
    spacing = _spacing(scan)
    minima: list[FiberMinimum] = []
    notes: list[str] = []
    for count, seed in enumerate(seeds):
        found = _refine(problem, int(klass), seed, spacing)
        if isinstance(found, str):
            notes.append(found)
        elif is_new_minimum(found, minima):
            minima.append(found)
        if progress is not None:
            progress(0.8 + 0.15 * (count + 1) / len(seeds))
    require(
        bool(minima),
        f"r(s) has no minimum along the continuation ({scan.failure or 'no failure'}; {'; '.join(notes) or 'no seeds'})",
    )
    s_given = given.s
    r_best = min(m.point.solution.r for m in minima)
    tied = [m for m in minima if m.point.solution.r <= r_best + TIE * abs(r_best)]  # r < 0 with ρ < 0
    best = min(tied, key=lambda m: abs(math.remainder(m.point.s - s_given, TWO_PI)))
    chosen = best
    best, closure, velocity_closure = _periodic_over_periods(problem, best)
    minima = [best if m is chosen else m for m in minima]
    star = best.point.problem if best.point.problem is not None else problem.with_start(best.point.solution.theta0)
    klass_star = homotopy_class(star, best.point.solution.mu, samples=CLASS_SAMPLES)
    if progress is not None:
        progress(1.0)
    return PeriodicOptimum(
        homotopy_class=klass_star,
        optimum=best,
        minima=tuple(sorted(minima, key=lambda m: m.point.solution.r)),
        given=given,
        continuation=scan,
        closure_errors=closure,
        velocity_closure_errors=velocity_closure,
        elapsed_s=time.perf_counter() - tic,
        notes=tuple(notes),
        return_map=return_map(star, best.point.s, float(best.point.solution.mu[0])),
    )
