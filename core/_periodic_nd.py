"""The direct periodic solve for any number of links: θ(t₀) free on its fiber, μ ∈ Rⁿ⁻² (issue 7, item 3).

For 3 links the start fiber f⁻¹(x(t₀)) is a closed curve with the coordinate s
(:mod:`core._fiber`) and :func:`core._periodic.solve_periodic` solves for (s, μ). For
n links it is an (n−2)-dimensional manifold with no global coordinates, so it is charted
near the seed start θ̄: ξ ∈ Rⁿ⁻² maps to θ₀(ξ), the point of the fiber reached from
θ̄ + Z̄ξ by minimum-norm corrections θ ← θ − J⁺(f(θ) − x(t₀)) (Z̄ the seed's orthonormal
null basis of J). The null part of θ̇(t₀) is taken in the basis N(θ₀) = (I − J⁺J)Z̄, which
moves smoothly with θ₀ (an orthonormal basis computed afresh at each start need not):
θ̇(t₀) = J⁺ẋ(t₀) − N(θ₀)ν, eq. (17) with ν for μ (ν = μ at the seed, where N = Z̄).

First r is descended over the fiber from the seed (L-BFGS-B in ξ, |ξᵢ| ≤ CHART_RADIUS, the
chart re-centred at the best start whenever the descent reaches its edge): at each start μ is
re-solved for θ(t₁) = θ(t₀) by Newton, and the gradient is exact, the boundary term
(θ̇(t₁) − θ̇(t₀))ᵀM ∂θ₀/∂ξ. Where it vanishes θ̇ is periodic too (Jθ̇(t₁) = Jθ̇(t₀), so a
mismatch M-orthogonal to the fiber's tangents is zero); Gauss–Newton started from a catalog
seed alone reached 4 of 14 seeds on the tests' 4-link arm, after the descent 12.

Then Gauss–Newton on F(ξ, ν) = (θ(t₁) − θ₀, θ̇(t₁) − θ̇(t₀)) ∈ R²ⁿ, 2(n−2) unknowns (F has rank
2(n−2): θ(t₁) stays on the fiber and Jθ̇(t₁) = ẋ(t₀) on a closed task). ∂F/∂(ξ, ν) is taken
by internal numerical differentiation: each central-difference pair rides as follower lanes
on a copy of the base shot's DOP853 steps (:func:`core._lanes.shoot_starts`), so the
derivative is that of the discrete one-period map, free of step-size noise, and one compiled
call serves an iteration. Far from the root the steps are Levenberg–Marquardt's (damped, capped),
near it Gauss–Newton's.

At a root θ and θ̇ are both periodic, so r is stationary over the start fiber (the boundary
terms of the first variation, :mod:`core._optimum`): the n-link counterpart of the periodic
optimum, seeded for instance from a catalog solution at the given start. The root found is
the one the descent and Newton reach from the seed: usually a minimum of r over the fiber, but
a saddle is not excluded (its Hessian is not computed).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from ._catalog import Catalog, catalog
from ._catalog_nd import CatalogND
from ._common import wrap_angle
from ._errors import RedundancyError, require
from ._lanes import shoot_starts
from ._periodic import GOAL, MAX_TIGHTENINGS
from ._problem import Problem
from ._search import search
from ._shoot import shoot_many
from ._solution import PeriodicSolution
from ._tolerance import REQUESTED_E, STALLED_E_LIMIT, TIGHTEST_TOL, error_estimate

FloatArray = NDArray[np.float64]

H_STEP = 1e-5
"""Central-difference step of ξ and ν, times 1 + |value|."""
PROJECTION_ITERATIONS = 30
"""Minimum-norm corrections at most onto the fiber (quadratic: 3–5 suffice near it)."""
PROJECTION_TOL = 1e-13
"""Tip miss |f(θ) − x(t₀)| (times 1 + the reach) at which a start is on the fiber."""
ITERATIONS = 60
"""Levenberg–Marquardt iterations of one solve at one integrator tolerance (rejected steps included)."""
INITIAL_DAMPING = 1e-3
"""λ of the first step (relative to diag(DᵀD)): nearly Gauss–Newton."""
MIN_DAMPING = 1e-12
"""λ never drops below this (Gauss–Newton for all purposes)."""
MAX_DAMPING = 1e8
"""A solve whose λ grows past this has stalled (no step lowers ‖F‖)."""
DESCENT_GRADIENT = 1e-6
"""L-BFGS-B stops descending r over the fiber when its gradient (max norm) is below this; Newton polishes the rest."""
CHART_RADIUS = 1.5
"""|ξᵢ| the descent may go to (rad along the seed's null directions): beyond it the chart may fold."""
CHARTS = 8
"""Charts at most that the descent walks through along the fiber (each centred on the last one's best start)."""
DESCENT_STEPS = 200
"""L-BFGS-B iterations at most."""
DESCENT_NEWTON = 60
"""Newton iterations of each fixed-start closure during the descent."""
MAX_STEP = 0.5
"""Largest change of any unknown in one step, times 1 + |value| (keeps the chart near its seed)."""


@dataclasses.dataclass(frozen=True)
class PeriodicSolveND:
    """Outcome of :func:`solve_periodic_nd`."""

    converged: bool
    """Whether E and the velocity mismatch, and their estimated integration errors, are below the goal."""
    problem: Problem
    """The problem at the periodic start θ₀*, at the integrator tolerance of the final solve."""
    solution: PeriodicSolution
    """The periodic solution from θ₀*: μ in that problem's null basis (``problem.Z``), shape (n−2,)."""
    iterations: int
    """Gauss–Newton iterations over all tolerances (halved steps included)."""
    shots: int
    """One-period integrations used (lanes, error estimates included)."""
    E_error: float
    """Estimated integration error of E = Σ|θ(t₁) − θ(t₀)| (:func:`core._tolerance.error_estimate`)."""
    velocity_error: float
    """Estimated integration error of θ̇(t₁)."""
    r_error: float
    """Estimated integration error of r."""
    message: str
    """Why the solve stopped."""


class _Chart:
    """θ₀(ξ) and θ̇₀(ξ, ν) near the seed start (module docstring)."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.seed = problem.theta0.copy()
        self.Zbar = problem.Z.copy()
        self.x0 = np.asarray(problem.task.start_point, dtype=float)
        self.v0 = np.asarray(problem.task.velocity(problem.task.t0), dtype=float)
        self.scale = 1.0 + float(problem.arm.lengths.sum())

    def start(self, xi: FloatArray) -> FloatArray:
        """θ₀(ξ): the fiber point reached from θ̄ + Z̄ξ by minimum-norm Newton corrections."""
        theta = self.seed + self.Zbar @ xi
        for _ in range(PROJECTION_ITERATIONS):
            points, J = self.problem.arm.terms(theta)[:2]
            miss = points[-1] - self.x0
            if float(np.abs(miss).max()) <= PROJECTION_TOL * self.scale:
                return theta
            theta = theta - np.linalg.lstsq(J, miss, rcond=None)[0]
        raise RedundancyError(f"the chart of the start fiber does not reach it at ξ = {np.round(xi, 6).tolist()}")

    def _split(self, theta0: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(J⁺ẋ(t₀), (I − J⁺J)Z̄) at θ₀: the particular velocity and the smooth null basis."""
        J = self.problem.arm.terms(theta0)[1]
        pinv = np.linalg.pinv(J)
        return pinv @ self.v0, (np.eye(theta0.size) - pinv @ J) @ self.Zbar

    def velocity(self, theta0: FloatArray, nu: FloatArray) -> FloatArray:
        """θ̇₀ = J⁺ẋ(t₀) − (I − J⁺J)Z̄ν at θ₀."""
        particular, null = self._split(theta0)
        return particular - null @ nu

    def nu_of(self, theta0: FloatArray, theta_dot0: FloatArray) -> FloatArray:
        """ν of a θ̇₀ that meets the task at θ₀: the inverse of :meth:`velocity` (least squares)."""
        particular, null = self._split(theta0)
        return np.linalg.lstsq(null, -(theta_dot0 - particular), rcond=None)[0]


def _residual(theta0: FloatArray, theta_dot0: FloatArray, theta1: FloatArray, theta_dot1: FloatArray) -> FloatArray:
    return np.concatenate([theta1 - theta0, theta_dot1 - theta_dot0])


def _measures(F: FloatArray, n: int) -> tuple[float, float]:
    """(E = Σ|θ(t₁) − θ₀|, ‖θ̇(t₁) − θ̇₀‖) of a residual."""
    return float(np.abs(F[:n]).sum()), float(np.linalg.norm(F[n:]))


def _evaluate(chart: _Chart, problem: Problem, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(F, ∂F/∂x, θ₀, θ̇₀) at x = (ξ, ν): one compiled call, each central pair a group on a copy of the base."""
    m = x.size // 2
    n = problem.arm.n
    points = [x]
    for j in range(2 * m):
        h = H_STEP * (1.0 + abs(float(x[j])))
        for sign in (1.0, -1.0):
            y = x.copy()
            y[j] += sign * h
            points.append(y)
    thetas, velocities = [], []
    for y in points:
        theta0 = chart.start(y[:m])
        thetas.append(theta0)
        velocities.append(chart.velocity(theta0, y[m:]))
    # groups (base, +h_j, −h_j): followers take the base's exact steps
    rows, lead = [], []
    for j in range(2 * m):
        first = len(rows)
        for k in (0, 1 + 2 * j, 2 + 2 * j):
            rows.append(k)
            lead.append(first)
    shots = shoot_starts(problem, np.array([thetas[k] for k in rows]), np.array([velocities[k] for k in rows]), np.array(lead))
    if not np.all(shots.status == 0):
        raise RedundancyError("a shot of the periodic solve failed (the motion left the workspace or met a singularity)")
    F = [_residual(thetas[k], velocities[k], shots.theta1[i], shots.theta_dot1[i]) for i, k in enumerate(rows)]
    D = np.empty((2 * n, 2 * m))
    for j in range(2 * m):
        h = H_STEP * (1.0 + abs(float(x[j])))
        D[:, j] = (F[3 * j + 1] - F[3 * j + 2]) / (2.0 * h)
    return F[0], D, thetas[0], velocities[0]


def _base(chart: _Chart, problem: Problem, x: FloatArray) -> FloatArray:
    """F at x = (ξ, ν) alone (one lane): a trial step's residual."""
    m = x.size // 2
    theta0 = chart.start(x[:m])
    theta_dot0 = chart.velocity(theta0, x[m:])
    shots = shoot_starts(problem, theta0[None, :], theta_dot0[None, :])
    if int(shots.status[0]) != 0:
        return np.full(2 * problem.arm.n, np.inf)
    return _residual(theta0, theta_dot0, shots.theta1[0], shots.theta_dot1[0])


def _newton(chart: _Chart, problem: Problem, x: FloatArray, goal: float) -> tuple[FloatArray, int, int, str | None]:
    """Levenberg–Marquardt (Gauss–Newton once near the root) from x at ``problem``'s tolerance.

    Returns (x, iterations, lanes shot, failure or None). A step is capped at MAX_STEP (ξ and ν scaled
    by 1 + |value|) so the chart stays near the fiber; a rejected step raises the damping fourfold, an
    accepted one lowers it threefold.
    """
    n = problem.arm.n
    m = x.size // 2
    F, D, _, _ = _evaluate(chart, problem, x)
    lanes = 6 * m
    damping = INITIAL_DAMPING
    for iteration in range(1, ITERATIONS + 1):
        closure, mismatch = _measures(F, n)
        if closure < goal and mismatch < goal:
            return x, iteration, lanes, None
        A = D.T @ D
        g = D.T @ F
        diag = np.maximum(np.diag(A), 1e-12 * max(float(np.trace(A)), 1e-300))
        step = -np.linalg.solve(A + damping * np.diag(diag), g)
        if not np.all(np.isfinite(step)):
            return x, iteration, lanes, "∂F/∂(ξ, ν) is not finite"
        step /= max(1.0, float(np.max(np.abs(step) / (MAX_STEP * (1.0 + np.abs(x))))))
        trial = x + step
        try:
            F_trial = _base(chart, problem, trial)
        except RedundancyError:
            F_trial = np.full_like(F, np.inf)
        lanes += 1
        if float(np.linalg.norm(F_trial)) < float(np.linalg.norm(F)):
            x, damping = trial, max(damping / 3.0, MIN_DAMPING)
            F, D, _, _ = _evaluate(chart, problem, x)
            lanes += 6 * m
        else:
            damping *= 4.0
            if damping > MAX_DAMPING:
                return x, iteration, lanes, f"stalled at E = {closure:.3g}, ‖Δθ̇‖ = {mismatch:.3g} (no step lowers ‖F‖)"
    closure, mismatch = _measures(F, n)
    return x, ITERATIONS, lanes, f"not periodic after {ITERATIONS} iterations (E = {closure:.3g}, ‖Δθ̇‖ = {mismatch:.3g})"


class _Descent:
    """r(ξ) of the closed solution from θ₀(ξ) (μ re-solved by Newton at each start) and its exact gradient
    (θ̇(t₁) − θ̇(t₀))ᵀM dθ₀/dξ, the boundary term of the first variation (:mod:`core._optimum`)."""

    def __init__(self, chart: _Chart, problem: Problem, mu: FloatArray) -> None:
        self.chart = chart
        self.problem = problem
        self.theta_dot0 = problem.theta_dot0(mu)
        self.best: tuple[float, FloatArray, FloatArray, FloatArray] | None = None  # (r, ξ, θ₀, θ̇₀)
        self.shots = 0

    def __call__(self, xi: FloatArray) -> tuple[float, FloatArray]:
        chart = self.chart
        theta0 = chart.start(xi)
        here = self.problem.with_start(theta0)
        guess = here.mu_of(self.theta_dot0)  # the last velocity, in this start's basis
        closed = search(here, guess, tol=REQUESTED_E, method="newton", max_iter=DESCENT_NEWTON)
        self.shots += closed.shots
        # a search stalled on the integrator's noise just above its goal (a disc potential's rough δ(μ)) is closed
        # enough for r and its gradient; the Gauss–Newton polish after the descent meets the goal
        noise_stall = closed.stall_kind == "sigma_underflow" and closed.shot.solution.E <= STALLED_E_LIMIT
        if not (closed.converged or noise_stall):
            raise RedundancyError(f"the start fiber's solution is lost at ξ = {np.round(xi, 6).tolist()}: {closed.message}")
        shot = closed.shot
        self.theta_dot0 = shot.theta_dot0
        mismatch = shot.theta_dot1 - shot.theta_dot0
        M = here.metric(theta0)
        tangents = np.empty((theta0.size, xi.size))
        for j in range(xi.size):
            d = np.zeros(xi.size)
            d[j] = H_STEP
            tangents[:, j] = (chart.start(xi + d) - chart.start(xi - d)) / (2.0 * H_STEP)
        r = float(shot.solution.r)
        if self.best is None or r < self.best[0]:
            self.best = (r, xi.copy(), theta0, shot.theta_dot0.copy())
        return r, tangents.T @ (M @ mismatch)


def _descend(chart: _Chart, problem: Problem, mu: FloatArray) -> tuple[FloatArray, int, str | None]:
    """(ξ, ν) near a minimum of r over the fiber, by L-BFGS-B with the exact gradient from the seed (|ξᵢ| ≤
    CHART_RADIUS, where the chart is trusted); lanes used and
    why it stopped early (None: the gradient fell below DESCENT_GRADIENT, or the seed is already there)."""
    m = mu.size
    r_of = _Descent(chart, problem, mu)
    note: str | None = None
    try:
        out = minimize(
            r_of,
            np.zeros(m),
            jac=True,
            method="L-BFGS-B",
            bounds=[(-CHART_RADIUS, CHART_RADIUS)] * m,
            options={"gtol": DESCENT_GRADIENT, "maxiter": DESCENT_STEPS},
        )
        if not out.success:
            note = f"the descent of r stopped: {out.message}"
    except RedundancyError as exc:
        note = str(exc)
    if r_of.best is None:
        return np.concatenate([np.zeros(m), mu]), r_of.shots, note
    _, xi, theta0, theta_dot0 = r_of.best
    return np.concatenate([xi, chart.nu_of(theta0, theta_dot0)]), r_of.shots, note


def solve_periodic_nd(problem: Problem, mu: ArrayLike, *, goal: float = GOAL) -> PeriodicSolveND:
    """Solve θ(t₁) = θ(t₀), θ̇(t₁) = θ̇(t₀) for the start on its fiber and μ, by Gauss–Newton from (θ(t₀), μ).

    Args:
        problem: Arm, task and cost; its start θ(t₀) is the seed (the solve moves it along the fiber).
        mu: Seed μ in ``problem``'s null basis, shape (n−2,) (a number for 3 links), e.g. a catalog μ_f.
        goal: E, the velocity mismatch and their estimated integration errors should all fall below
            this; the integrator is tightened (up to MAX_TIGHTENINGS times) if the estimates say so.

    Returns:
        The solve (never raises on non-convergence: ``converged`` and ``message`` say).

    Raises:
        RedundancyError: For a seed that is not finite, a chart that leaves the fiber, or a failed shot.
    """
    mu_vec = problem.mu_vector(mu)
    require(bool(np.all(np.isfinite(mu_vec))), f"the seed μ must be finite, got {mu_vec.tolist()}")
    require(math.isfinite(goal) and goal > 0, f"the goal must be positive, got {goal}")
    m = problem.arm.n - 2
    lanes = 0
    seed, seed_mu = problem, mu_vec
    for _ in range(CHARTS):  # descend r, re-charting the fiber at the best start while the descent hits the chart's edge
        chart = _Chart(seed)
        x, used, note = _descend(chart, seed, seed_mu)
        lanes += used
        if note is not None or float(np.max(np.abs(x[:m]))) < 0.99 * CHART_RADIUS:
            break
        theta0 = chart.start(x[:m])
        moved = seed.with_start(theta0)
        seed_mu = moved.mu_of(chart.velocity(theta0, x[m:]))
        seed = moved
    at = seed
    iterations = 0
    failure: str | None = None
    for attempt in range(MAX_TIGHTENINGS + 1):
        x, used, shot_lanes, failure = _newton(chart, at, x, goal)
        iterations += used
        lanes += shot_lanes
        theta0 = chart.start(x[:m])
        star = at.with_start(theta0)
        theta_dot0 = chart.velocity(theta0, x[m:])
        mu_star = star.mu_of(theta_dot0)  # eq. (17) in θ₀*'s own basis
        shots = shoot_many(star, mu_star[None, :])
        est = error_estimate(star, mu_star[None, :], base=shots)
        lanes += 3
        E_err, v_err, r_err = float(est.theta1[0]), float(est.theta_dot1[0]), float(est.r[0])
        closure, mismatch = float(shots.E[0]), float(shots.velocity_mismatch[0])
        if failure is not None or (closure + E_err < goal and mismatch + v_err < goal) or attempt == MAX_TIGHTENINGS:
            break
        tighter = max(at.integrator_tol * 0.1, TIGHTEST_TOL)
        if tighter >= at.integrator_tol:
            break
        at = at.with_integrator_tol(tighter)
    solution = shots.row(0, star).solution
    converged = failure is None and solution.E + E_err < goal and solution.velocity_mismatch + v_err < goal
    if converged:
        message = f"periodic: E = {solution.E:.2g}, ‖Δθ̇‖ = {solution.velocity_mismatch:.2g} (errors ≲ {max(E_err, v_err):.1g})"
    elif failure is not None:
        message = failure if note is None else f"{failure} (after {note})"
    else:
        message = (
            f"E = {solution.E:.2g}, ‖Δθ̇‖ = {solution.velocity_mismatch:.2g}, but their estimated integration "
            f"errors ({E_err:.2g}, {v_err:.2g}) do not allow the goal {goal:g}"
        )
    return PeriodicSolveND(
        converged=converged,
        problem=star,
        solution=solution,
        iterations=iterations,
        shots=lanes,
        E_error=E_err,
        velocity_error=v_err,
        r_error=r_err,
        message=message,
    )


SAME_ROOT = 1e-6
"""Two solves reached the same periodic solution when θ₀* and μ* agree to this (max norm, times 1 + |value|)."""


@dataclasses.dataclass(frozen=True)
class PeriodicSetND:
    """The periodic solutions (θ and θ̇) the direct solve reaches from every solution of a catalog."""

    solves: tuple[PeriodicSolveND, ...]
    """The distinct converged solves, by increasing r."""
    seeds: int
    """Catalog solutions the solve started from (the cheapest ones)."""
    catalogued: int
    """Periodic solutions the catalog listed."""
    failed: tuple[tuple[FloatArray, str], ...]
    """(seed μ, why) of each solve that did not converge."""
    duplicates: int
    """Converged solves that reached a solution already listed."""
    elapsed_s: float
    """Wall time (the catalog's excluded when it was given)."""


def _same(a: PeriodicSolveND, b: PeriodicSolveND) -> bool:
    """The same motion: θ₀* equal modulo 2π per joint, θ̇₀* equal (μ alone is basis-dependent)."""
    ta, tb = a.solution.theta0, b.solution.theta0
    va, vb = a.problem.theta_dot0(a.solution.mu), b.problem.theta_dot0(b.solution.mu)
    return bool(
        np.all(np.abs(wrap_angle(ta - tb)) <= SAME_ROOT * (1.0 + np.abs(ta)))
        and np.all(np.abs(va - vb) <= SAME_ROOT * (1.0 + np.abs(va)))
    )


def periodic_solutions_nd(
    problem: Problem, *, listing: Catalog | CatalogND | None = None, seeds: int | None = None, goal: float = GOAL
) -> PeriodicSetND:
    """:func:`solve_periodic_nd` from the periodic solutions of the catalog at the given start.

    Args:
        problem: Arm, task, cost and the given start (any number of links).
        listing: The catalog at the given start (:func:`core._catalog.catalog`), if already computed.
        seeds: Start from the ``seeds`` cheapest catalog solutions only (default: every one; each solve
            takes 0.1–6 s).
        goal: As :func:`solve_periodic_nd`.

    Returns:
        The distinct periodic solutions reached, cheapest first, and the seeds that reached none.
        What no catalog solution leads to is not listed.
    """
    tic = time.perf_counter()
    require(seeds is None or (int(seeds) == seeds and seeds >= 1), f"seeds must be a positive integer, got {seeds}")
    found = listing if listing is not None else catalog(problem)
    ranked = sorted(found.solutions, key=lambda s: s.solution.r)
    starts = [s.solution.mu for s in (ranked if seeds is None else ranked[: int(seeds)])]
    solves: list[PeriodicSolveND] = []
    failed: list[tuple[FloatArray, str]] = []
    duplicates = 0
    for mu in starts:
        try:
            result = solve_periodic_nd(problem, mu, goal=goal)
        except RedundancyError as exc:
            failed.append((np.asarray(mu, dtype=float).copy(), str(exc)))
            continue
        if not result.converged:
            failed.append((np.asarray(mu, dtype=float).copy(), result.message))
        elif any(_same(result, known) for known in solves):
            duplicates += 1
        else:
            solves.append(result)
    return PeriodicSetND(
        solves=tuple(sorted(solves, key=lambda s: s.solution.r)),
        seeds=len(starts),
        catalogued=len(found.solutions),
        failed=tuple(failed),
        duplicates=duplicates,
        elapsed_s=time.perf_counter() - tic,
    )
