"""Topological lifting (the paper's Steps 1–2) and continuation of a class along the start fiber.

Lift. The paper reuses the μ₀ that found a solution at one start configuration to
search at another start of the same task (its A → C): :func:`lift` runs the search
at both starts from the same μ₀, labels both solutions with their homotopy class and
says whether they agree. It also *continues* the source solution along the start
fiber to the target (:func:`continue_class`), which is the lift in the topological
sense, so the two answers can be compared.

Continuation. The start configurations of a task form the start fiber f⁻¹(x(t₀)),
a closed curve parameterised by the fiber coordinate s (:mod:`core._fiber`). A
periodic solution of class K at s₀ is followed as s runs once round the fiber
(s₀ → s₀ ± 2π): each step predicts μ by the parabola through the last three points
(the secant at the second step), then corrects it by Newton's method on the fiber
offset δ(μ) = wrap(s₁ − s)
(θ(t₁) lies on the start fiber, and δ = 0 is periodicity), with dδ/dμ from a batch
of three shots; the class of every new point is recomputed from its trajectory
(:func:`core._homotopy.homotopy_class`) and must stay K. A step that fails is
halved; when the step cannot be made small enough the continuation stops and says
where and why (e.g. a fold, where dδ/dμ → 0 and the solution meets another one).

Folds. On a full turn, where the steps in s stop (a fold ahead, dδ/dμ falling toward
zero, or any stretch they cannot take), the curve is followed by pseudo-arclength
continuation in (s, μ) (:func:`_cross_fold`, as :func:`core._track.track` does in
(parameter, μ)); past a fold the steps in s go on the other way along the next sheet
of the class's solution curve. dδ/dμ keeps its sign along a
sheet, so a step in s across which it changes sign has left the sheet and is halved.
Past a fold the path ends when it comes back to the seed (s ≡ s₀ mod 2π, the same μ_f)
with an even number of folds (s turns at each, and a smooth closed curve comes back
with its first tangent); ``winding`` then says whether the curve goes round the fiber
(±1) or is a loop beside it (0). A path that meets a fold it passed before, or comes
back to the seed against its first direction, has jumped, and stops saying so.
The corrector accepts E < max(tol, E_floor), the integrator's noise floor at that shot
(:mod:`core._tolerance`), so no step fails because E = 1.0e-10 is "not < 1e-10".
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._arm import as_finite_vector
from ._common import TWO_PI, curve_tangent, wrap_angle
from ._errors import RedundancyError, distinct, require
from ._fiber import fiber_coordinate, fiber_coordinates, start_on_fiber
from ._homotopy import homotopy_class
from ._problem import Problem
from ._search import METHODS, search
from ._shoot import Cancelled, Shots, shoot_many
from ._solution import PeriodicSolution
from ._tolerance import (
    BRANCH_JUMP,
    FOLD_NEAR,
    MU_JUMP,
    NEAR_FOLD_JUMP,
    REQUESTED_E,
    STALL_E,
    STALL_ITERATIONS,
    STALL_RATIO,
    STALLED_E_LIMIT,
    accepted,
    stall_retries,
)

if TYPE_CHECKING:
    from ._catalog import Catalog

FloatArray = NDArray[np.float64]

CORRECTOR_TOLERANCE = REQUESTED_E
"""E = Σ|θ(t₁) − θ(t₀)| each continuation point is asked to reach; raised to the integrator's noise floor
where that is higher (:mod:`core._tolerance`)."""
CLASS_SAMPLES = 33
"""Initial time samples of each point's class (the sampler doubles them until every angle step is < π/4)."""
MAX_NEWTON = 12
"""Newton iterations of one corrector."""
FOLD_POINTS = 4
FOLD_FALL = 2.5
"""A stopped continuation whose |dδ/dμ| fell over its last FOLD_POINTS points, by FOLD_FALL or more, is said to
meet a fold (measured on disc potentials: folds fall 2.8…47×; the other stops rise or stay flat)."""
MAX_HALVINGS = 10
"""The continuation gives up when a step of (nominal step)/2^MAX_HALVINGS fails."""
FOLD_HALVINGS = 12
"""A fold crossing gives up when a pseudo-arclength step of (nominal step)/2^FOLD_HALVINGS fails: the sharpest turn
it follows has a radius of about 1e-5 in (s, μ). Measured: a kinetic class-1 fold (l = (1.96, 1.67, 2.0), R = 1.46,
C = 4.05) turns 0.63 rad within 8.5e-5 and is passed at 2.1e-5; the Lissajous 3:2 branch point (see PINCH_FRACTION)
needs steps of 2e-6, where the curve through it is not determined, and stays a stop."""
BRACKET_LANES = 24
"""μ values of a corrector's first batch: Chebyshev points across the predictor's uncertainty (one compiled call;
lanes are nearly free next to calls)."""
BRACKET_WIDTH = 2.0
"""Half-width of that batch, in units of the predictor's error estimate (the change from the next lower order)."""
MAX_CROSSINGS = 40
"""Stretches a full turn may follow by :func:`_cross_fold` (each a fold or two, or a stretch the steps in s could
not take) before the continuation gives up (MAX_TRAVEL bounds it too). Measured: a Lissajous 3:2 task's class 0
(velocity cost, l = (2.5, 2.5, 1.6)) closes after 18 crossings (18 folds); 16 stopped it at the seventeenth."""
MAX_TRAVEL = 10.0
"""After a fold, the continuation gives up when it has travelled this many turns in s without closing. Measured: a
figure-8 near the workspace's edge (kinetic energy, l = (2.27, 2.41, 2.65), figure8:-6.07,-0.34,1,1.21 clockwise)
has a class-1 branch that closes after 8 folds and 7.3 turns of travel."""
FOLD_STEPS = 60
"""Pseudo-arclength steps one fold crossing may take."""
FOLD_EXIT = 2.0
"""A fold crossing hands back to the steps in s once |dδ/dμ| is this many times the value where they stopped."""
MAX_TURN = 0.5
"""Largest angle (rad) between the unit tangents of consecutive pseudo-arclength points in (s, μ)."""
FD_S = 1e-6
"""Step of the central difference ∂δ/∂s (the start moved along the fiber)."""
PINCH_FRACTION = 1e-3
"""A fold that cannot be passed is said to be a branch point when |∇δ| at the last point is below this fraction of
its median along the path. Measured with kinetic energy: 5.5e-4 where a Lissajous 3:2 task's class 0 cannot go on;
on paths that passed their folds the smallest |∇δ| is 0.04–0.1 of the median (circle R = 1.5/C = 5.5 and a
figure-8, classes ±1) and 4.4e-3 (the Lissajous task's class 2, six folds)."""


@dataclasses.dataclass(frozen=True)
class ContinuationPoint:
    """One periodic solution on the continuation path."""

    solution: PeriodicSolution
    """μ_f (shape (1,)) of θ̇(t₀) = J⁺ẋ(t₀) − μ_f Z (eq. 17) at θ(t₀) = θ₀(s) (shape (3,)), E, r, the velocity
    mismatch, σ_min and the class (recomputed from its trajectory)."""
    s: float
    """Fiber coordinate of the start (unwrapped along the path: s₀ … s₀ ± 2π)."""
    mismatch_along_fiber: float
    """(θ̇(t₁) − θ̇(t₀))·t̂, t̂ the unit tangent of the start fiber towards increasing s (signed; the whole
    mismatch lies along the fiber, since J(θ₀)θ̇ = ẋ(t₀) at both ends)."""
    dr_ds: float
    """(θ̇(t₁) − θ̇(t₀))ᵀ M(θ₀) dθ₀/ds: the first variation of r along the fiber (zero where θ̇ is periodic too)."""
    slope: float
    """dδ/dμ at μ_f: zero at a fold, where the solution meets another one."""
    newton_iterations: int
    """Corrector iterations used."""
    accepted_E: float = float("nan")
    """The E the corrector accepted here: max(tol, the integrator's noise floor) (:mod:`core._tolerance`)."""
    mu_slope: float = float("nan")
    """dμ_f/ds along the branch, −(∂δ/∂s)/(∂δ/∂μ) (infinite at a fold; NaN where not computed)."""


@dataclasses.dataclass(frozen=True)
class Continuation:
    """A class followed along the start fiber."""

    homotopy_class: int | None
    """The class followed (that of the seed)."""
    points: tuple[ContinuationPoint, ...]
    """The path, starting with the seed."""
    s_range: tuple[float, float]
    """Requested span of s (s₀ to s₀ ± 2π for a full turn)."""
    complete: bool
    """Whether the path reached the end of ``s_range``."""
    closes: bool | None
    """After a full turn: whether μ_f came back to the seed's (None if the turn is not complete or not full)."""
    failure: str | None
    """Where and why the continuation stopped early (None if it did not)."""
    shots: int
    """Integrations used (not counted: the trajectories of the class labels and each point's shot for dμ/ds)."""
    step_times: FloatArray
    """Wall time of every accepted step, s, shape (len(points) − 1,)."""
    elapsed_s: float
    """Wall time of the whole continuation."""
    folds: tuple[tuple[float, float], ...] = ()
    """(s, μ_f) of every fold passed on the way (the branch turned back in s there, :func:`_cross_fold`)."""

    @property
    def winding(self) -> int | None:
        """Net turns of the closed path round the fiber (±1 for a branch that goes round, 0 for a loop that folds
        back on itself without going round); None unless it ``closes``."""
        if not self.closes:
            return None
        return round((self.points[-1].s - self.points[0].s) / TWO_PI)

    @property
    def s(self) -> FloatArray:
        """Fiber coordinates of the points, shape (P,)."""
        return np.array([p.s for p in self.points])

    @property
    def mu_f(self) -> FloatArray:
        """μ_f(s), shape (P,)."""
        return np.array([p.solution.mu[0] for p in self.points])

    @property
    def r(self) -> FloatArray:
        """r(s), shape (P,)."""
        return np.array([p.solution.r for p in self.points])

    @property
    def velocity_mismatch(self) -> FloatArray:
        """‖θ̇(t₁) − θ̇(t₀)‖ as a function of s, shape (P,)."""
        return np.array([p.solution.velocity_mismatch for p in self.points])

    @property
    def dr_ds(self) -> FloatArray:
        """dr/ds from the first variation (θ̇(t₁) − θ̇(t₀))ᵀ M dθ₀/ds, shape (P,)."""
        return np.array([p.dr_ds for p in self.points])

    def periodic_velocity_points(self) -> FloatArray:
        """s where the signed mismatch along the fiber changes sign (linear interpolation between points).

        There θ̇(t₁) = θ̇(t₀) as well, and r(s) is stationary: candidates for the truly
        periodic optimum of the class.
        """
        s = self.s
        m = np.array([p.mismatch_along_fiber for p in self.points])
        idx = np.flatnonzero(m[:-1] * m[1:] < 0)
        return s[idx] - m[idx] * (s[idx + 1] - s[idx]) / (m[idx + 1] - m[idx])


@dataclasses.dataclass(frozen=True)
class LiftEnd:
    """The search from μ₀ at one start configuration."""

    solution: PeriodicSolution
    """Where the search ended: μ_f (shape (1,)), θ(t₀) (shape (3,)), E, r, the velocity mismatch, σ_min and the
    class (value None with the reason if it does not close)."""
    s: float | None
    """The fiber coordinate of θ(t₀) (None if it has none)."""
    status: str
    """Search status: converged, stalled, max_iter or failed."""
    message: str
    """Why the search stopped."""


@dataclasses.dataclass(frozen=True)
class Lift:
    """The paper's topological lifting: the same μ₀ at two start configurations."""

    mu0: float
    """The initial value μ₀ used at both starts (Step 2)."""
    method: str
    """Search method (``paper``: eqs. 21–22)."""
    source: LiftEnd
    """The search at the source start (Step 1)."""
    target: LiftEnd
    """The search at the target start (Step 2)."""
    agree: bool | None
    """Whether both classes were computed and are equal (None if one is missing)."""
    continued: Continuation | None
    """The source solution continued along the start fiber to the target (the lift proper)."""
    continued_agrees: bool | None
    """Whether the continuation ends on the target's solution (same μ_f to 1e-6; None if either is missing)."""


def _start_s(problem: Problem) -> float:
    return fiber_coordinate(problem.arm, problem.task, problem.theta0)


class _Corrector:
    """Newton's method on δ(μ) at one start configuration.

    Accepts E < max(tol, E_floor) (:mod:`core._tolerance`: the integrator's noise floor
    at the shot's step count and slope), so a tolerance below the floor ends at the
    floor rather than failing "E = 1e-10 is not < 1e-10".
    """

    def __init__(self, problem: Problem, s: float) -> None:
        self.problem = problem
        self.s = s
        self.shots = 0
        self.goal = math.nan
        self.last: Shots | None = None

    def offsets(self, mus: FloatArray) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
        """(δ, E, DOP853 steps) of a batch of μ; NaN where a shot failed."""
        shots = self.last = shoot_many(self.problem, mus[:, None])
        self.shots += len(shots)
        s1 = fiber_coordinates(self.problem.arm, self.problem.task.start_point, shots.theta1)
        return wrap_angle(s1 - self.s), shots.E, shots.steps

    def bracket(self, mu: float, spread: float) -> float:
        """The zero of δ nearest ``mu`` from one batch of :data:`BRACKET_LANES` μ over [mu − spread, mu + spread].

        δ is interpolated by a Chebyshev polynomial through the batch (δ is analytic in μ, so
        its error falls geometrically with the degree) and its real zero in the interval
        nearest ``mu`` is returned; ``mu`` itself where the batch has no sign change or a shot failed.
        """
        nodes = mu + spread * np.cos(np.pi * (np.arange(BRACKET_LANES) + 0.5) / BRACKET_LANES)[::-1]
        delta, _, _ = self.offsets(nodes)
        if not np.all(np.isfinite(delta)):
            return mu
        delta = np.unwrap(delta)
        if np.all(delta > 0.0) or np.all(delta < 0.0):
            return mu
        fit = np.polynomial.Chebyshev.fit(nodes, delta, BRACKET_LANES - 1, domain=[mu - spread, mu + spread])
        roots = fit.roots()
        real = roots[np.abs(roots.imag) < 1e-9 * (1.0 + spread)].real
        inside = real[np.abs(real - mu) <= spread]
        if inside.size == 0:
            return float(nodes[int(np.argmin(np.abs(delta)))])
        return float(inside[int(np.argmin(np.abs(inside - mu)))])

    def solve(self, mu: float, tol: float, spread: float = 0.0) -> tuple[float, float, float, int, str | None]:
        """(μ, E, dδ/dμ, iterations (batches shot), failure reason); ``spread`` > 0 starts from :meth:`bracket`."""
        if spread > 0.0:
            mu, closure, slope, k, why = self.newton(self.bracket(mu, spread), tol)
            return mu, closure, slope, k + 1, why
        return self.newton(mu, tol)

    def newton(self, mu: float, tol: float) -> tuple[float, float, float, int, str | None]:
        """Newton's method on δ from ``mu``: (μ, E, dδ/dμ, iterations, failure reason).

        Where the iteration stalls above its goal (E no longer falls: the computed δ(μ) is noisier
        than the floor model allows, e.g. a large obstacle potential ρ), the solve is repeated at
        τ/STALL_TIGHTENING (down to TIGHTEST_TOL: :func:`core._tolerance.stall_retries`) from the best μ;
        ``self.problem`` is then the tightened problem, and the point is the tightened solve's. Stalled at
        the tightest τ, the best E is the floor measured there: accepted (as ``self.goal``) up to
        :data:`core._tolerance.STALLED_E_LIMIT`.
        """
        total = 0
        retries = stall_retries(self.problem)
        while True:
            mu, closure, slope, k, why, stalled = self._iterate(mu, tol)
            total += k
            if why is None or not stalled:
                return mu, closure, slope, total, why
            tighter = next(retries, None)
            if tighter is not None:
                self.problem = tighter
                continue
            tau = self.problem.integrator_tol
            if closure <= STALLED_E_LIMIT:  # the floor measured at the tightest τ: accepted, and reported as the goal
                self.goal = closure
                return mu, closure, slope, total, None
            e, limit = distinct(closure, STALLED_E_LIMIT)
            return mu, closure, slope, total, f"Newton stalls at E = {e} > {limit} even at τ = {tau:g} (δ(μ) too rough here)"

    def _iterate(self, mu: float, tol: float) -> tuple[float, float, float, int, str | None, bool]:
        """One Newton run at ``self.problem``'s τ: (μ, E, dδ/dμ, iterations, failure reason, stalled)."""
        slope = math.nan
        goal = tol
        best = (math.inf, mu)
        stalls = 0
        for k in range(1, MAX_NEWTON + 1):
            h = 1e-7 * (1.0 + abs(mu))
            delta, closure, steps = self.offsets(np.array([mu, mu - h, mu + h]))
            if not np.all(np.isfinite(delta)):
                return mu, math.nan, slope, k, f"a shot near μ = {mu:.9g} failed", False
            slope = float(wrap_angle(delta[2] - delta[1])) / (2 * h)
            goal = self.goal = accepted(self.problem, tol, float(steps[0]), abs(slope), abs(mu))
            if closure[0] < goal:
                return mu, float(closure[0]), slope, k, None, False
            if slope == 0.0 or not math.isfinite(slope):
                return mu, float(closure[0]), slope, k, f"dδ/dμ = 0 at μ = {mu:.9g} (a fold)", False
            stalls = stalls + 1 if closure[0] > STALL_RATIO * best[0] else 0
            if closure[0] < best[0]:
                best = (float(closure[0]), mu)
            if stalls >= STALL_ITERATIONS and best[0] < STALL_E:
                return best[1], best[0], slope, k, f"Newton stalled at E = {best[0]:.3g} above its goal {goal:.3g}", True
            mu = mu - float(delta[0]) / slope
        delta, closure, steps = self.offsets(np.array([mu]))
        goal = self.goal = accepted(self.problem, tol, float(steps[0]), abs(slope), abs(mu))
        if math.isfinite(closure[0]) and closure[0] < goal:
            return mu, float(closure[0]), slope, MAX_NEWTON, None, False
        stalled = math.isfinite(closure[0]) and min(best[0], float(closure[0])) < STALL_E
        e, g = distinct(float(closure[0]), goal)
        return mu, float(closure[0]), slope, MAX_NEWTON, f"Newton did not reach E < {g} (E = {e})", stalled


def _fold_note(points: list[ContinuationPoint]) -> str:
    """Why a continuation that cannot step on may have met a fold: dδ/dμ near zero, or falling toward it."""
    here = points[-1]
    if abs(here.slope) < 1e-2 * max(1e-12, abs(points[0].slope)):
        return " — dδ/dμ is near zero: a fold, where this solution meets another of the same class"
    last = [abs(p.slope) for p in points[-FOLD_POINTS:]]
    falling = len(last) == FOLD_POINTS and all(b < a for a, b in itertools.pairwise(last))
    if falling and last[0] >= FOLD_FALL * last[-1]:
        return (
            f" — dδ/dμ falls toward zero over the last {FOLD_POINTS} points ({last[0]:.3g} → {last[-1]:.3g}): a fold just"
            " beyond, where this solution meets another of its class and the branch turns back in s"
        )
    return ""


def branch_jump(path: Sequence[ContinuationPoint], after: ContinuationPoint, *, through_fold: bool = False) -> str | None:
    """Why ``after`` is not on the branch of ``path`` (its points so far; None if it is): r must change from the last
    point to ``after`` as its slope dr/ds says (:data:`core._tolerance.BRANCH_JUMP`). A class holds several solutions,
    and a corrector may land on another of them; its r(s) then jumps, which the class check alone cannot see. From a
    point near a fold (|dδ/dμ| below :data:`core._tolerance.FOLD_NEAR` of its median along the path), where another
    solution of the class is close by, the bound is :data:`core._tolerance.NEAR_FOLD_JUMP` times tighter. And dδ/dμ
    keeps its sign along a sheet of the branch (it vanishes only at a fold), so a step across which it changes sign
    left the sheet (unless ``through_fold``: a pseudo-arclength step, :func:`_cross_fold`)."""
    before = path[-1]
    if not through_fold and before.slope * after.slope < 0.0:  # dδ/dμ vanishes between them: a fold, so they are on two sheets
        return (
            f"dδ/dμ changes sign from s = {before.s:.6g} to {after.s:.6g} ({before.slope:.3g} → {after.slope:.3g}): "
            "the step crossed a fold onto another solution of the class"
        )
    h = after.s - before.s
    d0, d1 = before.dr_ds, after.dr_ds
    change = after.solution.r - before.solution.r
    predicted = 0.5 * h * (d0 + d1)
    if not (math.isfinite(change) and math.isfinite(predicted)):
        return None
    m0, m1 = before.mu_slope, after.mu_slope
    if not through_fold and math.isfinite(m0) and math.isfinite(m1):
        moved = float(after.solution.mu[0] - before.solution.mu[0])
        expected = 0.5 * h * (m0 + m1)
        bound = MU_JUMP * abs(h) * (max(abs(m0), abs(m1)) + abs(m1 - m0)) + 1e-8 * (1.0 + abs(float(before.solution.mu[0])))
        if abs(moved - expected) > bound:
            return (
                f"μ_f changes by {moved:.4g} from s = {before.s:.6g} to {after.s:.6g} where its slope dμ/ds predicts "
                f"{expected:.4g}: the step passed over a bend of the branch onto another solution of the class"
            )
    scale = abs(h) * (max(abs(d0), abs(d1)) + abs(d1 - d0))
    floor = 1e-8 * (1.0 + abs(before.solution.r))
    miss = abs(change - predicted)
    if miss <= BRANCH_JUMP * NEAR_FOLD_JUMP * scale + floor:  # within the tighter bound: no need to look for a fold
        return None
    near_fold = abs(before.slope) < FOLD_NEAR * float(np.median([abs(p.slope) for p in path]))
    if not near_fold and miss <= BRANCH_JUMP * scale + floor:
        return None
    return (
        f"r changes by {change:.4g} from s = {before.s:.6g} to {after.s:.6g} where its slope dr/ds predicts "
        f"{predicted:.4g}: the corrector jumped to another solution of the class"
    )


@dataclasses.dataclass(frozen=True)
class _Node:
    """A solution of δ(s, μ) = 0 with its gradient (central differences), in the (s, μ) plane."""

    s: float
    mu: float
    delta: float
    E: float
    goal: float
    d_s: float
    d_mu: float
    problem: Problem
    shots: Shots

    def tangent(self, previous: FloatArray) -> FloatArray:
        """Unit tangent of the solution curve (⟂ ∇δ), oriented like ``previous``."""
        return curve_tangent(self.d_s, self.d_mu, previous, at=f"(s, μ) = ({self.s:.9g}, {self.mu:.9g})")


def _node(problem: Problem, s: float, mu: float, tol: float) -> _Node:
    """δ, E and ∇δ at (s, μ): one batch of three μ at the start θ₀(s) and one shot at each of θ₀(s ± FD_S)."""
    at = problem.with_start(start_on_fiber(problem.arm, problem.task, s))
    here = _Corrector(at, float(wrap_angle(s)))
    hm = 1e-7 * (1.0 + abs(mu))
    delta, closure, steps = here.offsets(np.array([mu, mu - hm, mu + hm]))
    ends = []
    for side in (s + FD_S, s - FD_S):
        beside = _Corrector(problem.with_start(start_on_fiber(problem.arm, problem.task, side)), float(wrap_angle(side)))
        ends.append(beside.offsets(np.array([mu]))[0][0])
    values = np.array([*delta, *ends])
    if not np.all(np.isfinite(values)):
        raise RedundancyError(f"a shot near (s, μ) = ({s:.9g}, {mu:.9g}) failed")
    d_mu = float(wrap_angle(delta[2] - delta[1])) / (2 * hm)
    d_s = float(wrap_angle(ends[0] - ends[1])) / (2 * FD_S)
    goal = accepted(at, tol, float(steps[0]), abs(d_mu), abs(mu))
    assert here.last is not None
    return _Node(s, mu, float(delta[0]), float(closure[0]), goal, d_s, d_mu, at, here.last)


def _correct(problem: Problem, s: float, mu: float, tangent: FloatArray, tol: float) -> tuple[_Node, int]:
    """Newton on δ(s, μ) = 0 and tangent·((s, μ) − prediction) = 0 from the prediction (s, μ).

    Stalled on the integrator's noise (E below :data:`core._tolerance.STALL_E` but above its goal), the
    solve is repeated at τ/STALL_TIGHTENING, down to TIGHTEST_TOL (:func:`core._tolerance.stall_retries`), as
    :class:`_Corrector` does.

    Raises:
        RedundancyError: If E does not fall below its goal.
    """
    pred = np.array([s, mu])
    stalled: _Stalled | None = None
    for at in itertools.chain((problem,), stall_retries(problem)):
        try:
            return _newton_2d(at, pred, tangent, tol)
        except _Stalled as exc:
            stalled = exc
    raise RedundancyError(str(stalled)) from None


class _Stalled(RedundancyError):
    """The 2-D Newton ended within :data:`core._tolerance.STALL_E` of a root but above its goal."""


def _newton_2d(problem: Problem, pred: FloatArray, tangent: FloatArray, tol: float) -> tuple[_Node, int]:
    s, mu = float(pred[0]), float(pred[1])
    best = math.inf
    for k in range(1, MAX_NEWTON + 1):
        node = _node(problem, s, mu, tol)
        constraint = float(tangent @ (np.array([s, mu]) - pred))
        if node.goal > node.E and abs(constraint) <= 1e-12 * (1.0 + float(np.abs(pred).max())):
            return node, k
        best = min(best, node.E)
        A = np.array([[node.d_s, node.d_mu], tangent])
        try:
            ds, dmu = np.linalg.solve(A, -np.array([node.delta, constraint]))
        except np.linalg.LinAlgError:
            raise RedundancyError(f"singular corrector at (s, μ) = ({s:.9g}, {mu:.9g})") from None
        s, mu = s + float(ds), mu + float(dmu)
    node = _node(problem, s, mu, tol)
    if node.goal > node.E:
        return node, MAX_NEWTON
    e, g = distinct(node.E, node.goal)
    why = f"Newton in (s, μ) did not reach E < {g} (E = {e}, τ = {problem.integrator_tol:g})"
    raise (_Stalled if min(best, node.E) < STALL_E else RedundancyError)(why)


def _cross_fold(
    problem: Problem,
    points: list[ContinuationPoint],
    klass: int | None,
    tol: float,
    direction: float,
    length: float,
    samples: int,
    should_stop: Callable[[], bool] | None = None,
) -> tuple[list[ContinuationPoint], float, list[tuple[float, float]], int] | str:
    """Pass the fold ahead of ``points[-1]`` (or the stretch the steps in s could not take) by pseudo-arclength
    continuation in (s, μ).

    As :func:`core._track.track` does in (parameter, μ):
    from the last point, steps of arclength (at most ``length``) along the solution curve
    δ(s, μ) = 0, each predicted along the unit tangent t ⟂ ∇δ and corrected by Newton on
    δ = 0 with the arclength constraint; a point is accepted when it reaches E below its
    goal, lies within half a step of the prediction, its tangent turned by at most
    :data:`MAX_TURN` and its class is ``klass``; a failed step is halved. A fold is where
    the tangent's s-component changes sign (located linearly between the two points); an
    S-bend narrower than the steps in s shows two within one crossing. The crossing ends once
    the curve is back to |dδ/dμ| ≥ :data:`FOLD_EXIT` × the value where the steps in s stopped,
    with a point past the last fold, so that stepping in s can go on (in the direction the
    tangent now has). Without a fold it ends once it has moved ``length`` in s (with two
    points at least): the steps in s go on in the same direction.

    Returns:
        (the new points, the direction of s after them, the folds' (s, μ) in the order passed, shots
        used), or why the curve could not be followed.
    """
    here = points[-1]
    shots = 0
    try:
        node = _node(problem, here.s, float(here.solution.mu[0]), tol)
    except RedundancyError as exc:
        return f"no gradient at the last point: {exc}"
    shots += 5
    t = node.tangent(np.array([direction, 0.0]))
    entry = abs(node.d_mu)
    ell = length
    new: list[ContinuationPoint] = []
    folds: list[tuple[float, float]] = []
    beyond = 0  # points past the last fold
    last = ""
    for _ in range(FOLD_STEPS):
        if should_stop is not None and should_stop():
            raise Cancelled("continuation cancelled")
        accepted_node: tuple[_Node, FloatArray, int] | None = None
        while accepted_node is None:
            pred = np.array([node.s, node.mu]) + ell * t
            try:
                nxt, iterations = _correct(problem, float(pred[0]), float(pred[1]), t, tol)
                shots += 5 * iterations
                t_new = nxt.tangent(t)
                turn = math.acos(min(1.0, max(-1.0, float(t_new @ t))))
                if turn > MAX_TURN:
                    raise RedundancyError(f"the tangent turned by {turn:.3g} rad in one step (> {MAX_TURN:g})")
                dist = float(np.linalg.norm(np.array([nxt.s, nxt.mu]) - pred))
                if dist > max(0.5 * ell, 1e-9):
                    raise RedundancyError(f"the corrector moved {dist:.3g} from the prediction (step {ell:.3g})")
                tangent_mu = -nxt.d_s / nxt.d_mu if nxt.d_mu != 0.0 else math.inf
                point, samples = _point(
                    nxt.problem, nxt.s, nxt.mu, nxt.E, nxt.d_mu, iterations, nxt.goal, nxt.shots, samples, tangent_mu
                )
                landed = point.solution.homotopy_class.value
                if klass is not None and landed != klass:
                    raise RedundancyError(f"the corrector landed on class {landed} instead of {klass} (μ = {nxt.mu:.9g})")
                jump = branch_jump([*points, *new], point, through_fold=True)
                if jump is not None:
                    raise RedundancyError(jump)
                accepted_node = (nxt, t_new, iterations)
            except RedundancyError as exc:
                last = str(exc)
                if ell <= length * 0.5**FOLD_HALVINGS:
                    where = f"({node.s:.6g}, {node.mu:.9g})"
                    return f"no pseudo-arclength step down to {ell:.3g} from (s, μ) = {where} succeeds: {last}"
                ell *= 0.5
        nxt, t_new, iterations = accepted_node
        new.append(point)
        if t_new[0] * t[0] < 0.0:  # s turned back between node and nxt: the fold, where t_s = 0
            w = t[0] / (t[0] - t_new[0])
            folds.append((node.s + w * (nxt.s - node.s), node.mu + w * (nxt.mu - node.mu)))
            beyond = 0
        elif folds:
            beyond += 1
        node, t = nxt, t_new
        if folds and beyond >= 1 and abs(node.d_mu) >= FOLD_EXIT * entry:
            return new, math.copysign(1.0, t[0]), folds, shots
        if not folds and len(new) >= 2 and abs(node.s - here.s) >= length:  # past the trouble without a fold
            return new, direction, folds, shots
        if iterations <= 3:
            ell = min(length, 1.5 * ell)
    return f"no fold within {FOLD_STEPS} pseudo-arclength steps from s = {here.s:.6g} ({last or 'every step accepted'})"


def _pinch_note(points: Sequence[ContinuationPoint]) -> str:
    """Why a fold may not have been passable: ∇δ = (∂δ/∂s, ∂δ/∂μ) itself nearly vanishes at the last point (at a
    simple fold only ∂δ/∂μ does), where two solution curves of the class cross or nearly touch and the tangent is
    undetermined."""
    norms = [abs(p.slope) * math.hypot(1.0, p.mu_slope) for p in points if math.isfinite(p.mu_slope)]
    if len(norms) < 3 or not math.isfinite(points[-1].mu_slope):
        return ""
    last, typical = norms[-1], float(np.median(norms))
    if last >= PINCH_FRACTION * typical:
        return ""
    return (
        f" — |∇δ| there is {last:.3g} against {typical:.3g} along the path: ∂δ/∂s vanishes with ∂δ/∂μ, so two solution "
        "curves of the class cross or nearly touch here (a branch point), where the direction to go on is undetermined"
    )


def _seen_fold(folds: Sequence[tuple[float, float]], fold: tuple[float, float]) -> tuple[float, float] | None:
    """The earlier fold that ``fold`` repeats (same s modulo 2π and μ to 1e-4), if any: the curve through the seed
    cannot pass a fold twice before it closes, so a repeat means the path left that curve."""
    for old in folds:
        if abs(math.remainder(old[0] - fold[0], TWO_PI)) < 1e-4 and abs(old[1] - fold[1]) < 1e-4 * (1.0 + abs(fold[1])):
            return old
    return None


def fiber_tangent(problem: Problem, s: float) -> FloatArray:
    """dθ₀/ds of the start fiber at s (central difference of the analytic parameterisation), shape (3,)."""
    h = 1e-5
    ahead = start_on_fiber(problem.arm, problem.task, s + h)
    behind = start_on_fiber(problem.arm, problem.task, s - h)
    return (ahead - behind) / (2 * h)


def _point(
    problem: Problem,
    s: float,
    mu: float,
    closure: float,
    slope: float,
    iterations: int,
    accepted_E: float = math.nan,
    shots: Shots | None = None,
    class_samples: int = CLASS_SAMPLES,
    mu_slope: float | None = None,
) -> tuple[ContinuationPoint, int]:
    """The point at (s, μ) and the time samples its class needed.

    ``shots`` (row 0 at μ, e.g. the corrector's last batch) saves a shot; ``class_samples``
    starts the class's sampler (the previous point's count: neighbours need about as many).
    ``mu_slope``: dμ_f/ds if known, else from one more shot at θ₀(s + FD_S) (a forward difference of δ in s).
    """
    one = shots if shots is not None and shots.mu[0, 0] == mu else shoot_many(problem, np.array([[mu]]))
    if mu_slope is None:
        beside = problem.with_start(start_on_fiber(problem.arm, problem.task, s + FD_S))
        ends = np.vstack([one.theta1[:1], shoot_many(beside, np.array([[mu]])).theta1[:1]])
        s1 = fiber_coordinates(problem.arm, problem.task.start_point, ends)
        d_s = float(wrap_angle(wrap_angle(s1[1] - s - FD_S) - wrap_angle(s1[0] - s))) / FD_S
        mu_slope = -d_s / slope if slope != 0.0 else math.inf
    mismatch = one.theta_dot1[0] - problem.theta_dot0(mu)
    tangent = fiber_tangent(problem, s)
    M = problem.metric(problem.theta0)
    klass = homotopy_class(problem, mu, samples=class_samples)
    point = ContinuationPoint(
        solution=PeriodicSolution(
            mu=np.array([mu]),
            theta0=problem.theta0.copy(),
            E=closure,
            r=float(one.r[0]),
            velocity_mismatch=float(one.velocity_mismatch[0]),
            min_singular_value=float(one.min_singular_value[0]),
            homotopy_class=klass,
        ),
        s=s,
        mismatch_along_fiber=float(mismatch @ tangent) / float(np.linalg.norm(tangent)),
        dr_ds=float(mismatch @ M @ tangent),
        slope=slope,
        newton_iterations=iterations,
        accepted_E=accepted_E,
        mu_slope=float(mu_slope),
    )
    return point, max(klass.samples, CLASS_SAMPLES)


def seed_solution(
    problem: Problem,
    *,
    mu0: float | None = None,
    klass: int | None = None,
    tol: float = CORRECTOR_TOLERANCE,
    listing: Catalog | None = None,
) -> tuple[float, int | None]:
    """μ_f and class of the solution to follow: from ``mu0`` (Gauss–Newton) or the cheapest of class ``klass`` in the catalog.

    ``listing``: a catalog of this problem's start already computed (used first, so
    that following every class of a start needs one catalog, not one per class).

    Raises:
        RedundancyError: If neither or both are given, the search does not close, or
            the catalog over [−M_m, M_m] (then 3× wider) has no solution of that class.
    """
    require((mu0 is None) != (klass is None), "give either μ₀ or a homotopy class to follow, not both or neither")
    if mu0 is not None:
        require(math.isfinite(mu0), f"μ₀ must be finite, got {mu0}")
        result = search(problem, mu0, method="newton", tol=tol, max_iter=60)
        require(
            result.converged or result.shot.solution.E < 1e-8,
            f"the search from μ₀ = {mu0:g} does not close the cycle ({result.message}); try another μ₀ or --class",
        )
        mu = float(result.mu_f[0])
        return mu, homotopy_class(problem, mu).value
    from ._catalog import catalog

    m = problem.manipulability
    if listing is not None:
        require(
            bool(np.array_equal(listing.start, problem.theta0)) if listing.start is not None else True,
            "the catalog given is of another start configuration",
        )
        found = listing.by_class(int(klass))  # type: ignore[arg-type]
        if found:
            best = min(found, key=lambda sol: sol.solution.r)
            return float(best.solution.mu[0]), int(klass)  # type: ignore[arg-type]
    for width in (m, 3.0 * m):
        if listing is not None and listing.mu_range[0] <= -width and listing.mu_range[1] >= width:
            continue  # already searched
        listing = catalog(problem, mu_min=-width, mu_max=width, tol=tol)
        found = listing.by_class(int(klass))  # type: ignore[arg-type]
        if found:
            best = min(found, key=lambda sol: sol.solution.r)
            return float(best.solution.mu[0]), int(klass)  # type: ignore[arg-type]
    raise RedundancyError(f"no periodic solution of class {klass} with |μ| ≤ {3.0 * m:.4g} at this start configuration")


def continue_class(
    problem: Problem,
    *,
    mu0: float | None = None,
    klass: int | None = None,
    steps: int = 72,
    turns: float = 1.0,
    tol: float = CORRECTOR_TOLERANCE,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float], None] | None = None,
    listing: Catalog | None = None,
) -> Continuation:
    """Follow a periodic solution's class along the start fiber.

    Args:
        problem: The problem at the first start configuration (3 links).
        mu0: Start the path at the solution found from this μ₀ (Gauss–Newton) ...
        klass: ... or at the cheapest solution of this homotopy class (catalog).
        steps: Number of equal steps in s (at least 1); a failed step is halved.
        turns: How far to go round the fiber (1 = once, s₀ → s₀ + 2π; negative
            goes the other way).
        tol: E each point reaches.
        should_stop: Polled between steps; True raises :class:`Cancelled`.
        progress: Told the fraction done.
        listing: A catalog of this start already computed, to seed ``klass`` from.

    Returns:
        The path (never raises once seeded): ``failure`` says where and why it
        stopped early. On a full turn (``turns`` = ±1) folds are passed
        (``folds``), so the path may run back and forth in s before it closes.
    """
    tic = time.perf_counter()
    require(problem.arm.n == 3, f"continuation along the fiber is implemented for 3 links, got {problem.arm.n}")
    require(int(steps) == steps and steps >= 1, f"steps must be a positive integer, got {steps}")
    require(math.isfinite(turns) and turns != 0.0, f"turns must be a non-zero number, got {turns}")
    s0 = _start_s(problem)
    mu, klass_value = seed_solution(problem, mu0=mu0, klass=klass, tol=tol, listing=listing)
    return _follow(
        problem,
        s0,
        s0 + TWO_PI * turns,
        mu,
        klass_value,
        int(steps),
        tol,
        should_stop,
        progress,
        tic,
        full_turn=abs(abs(turns) - 1.0) < 1e-12,
    )


def _follow(
    problem: Problem,
    s_start: float,
    s_end: float,
    mu: float,
    klass: int | None,
    steps: int,
    tol: float,
    should_stop: Callable[[], bool] | None,
    progress: Callable[[float], None] | None,
    tic: float,
    *,
    full_turn: bool,
) -> Continuation:
    first = _Corrector(problem, s_start)
    mu, closure, slope, iters, why = first.solve(mu, tol)
    shots = first.shots
    if why is not None:
        raise RedundancyError(f"the seed at s = {s_start:.6g} does not close: {why}")
    seed_point, samples = _point(first.problem, s_start, mu, closure, slope, iters, first.goal, first.last)
    points = [seed_point]
    nominal = (s_end - s_start) / steps
    h = nominal
    step_times: list[float] = []
    failure: str | None = None
    folds: list[tuple[float, float]] = []
    crossings = 0
    sheet = 0  # the points since the last fold: the predictor's (s is monotone along them)
    closes: bool | None = None
    span, requested_end, travel = abs(s_end - s_start), s_end, 0.0
    while True:
        while abs(s_end - points[-1].s) > 1e-12 * (1.0 + abs(s_end)):
            if should_stop is not None and should_stop():
                raise Cancelled("continuation cancelled")
            step_tic = time.perf_counter()
            here = points[-1]
            halvings = 0
            last_reason = ""
            fold_note = ""
            while True:
                remaining = s_end - here.s
                h = math.copysign(min(abs(h), abs(remaining)), remaining)
                s_new = here.s + h
                guess = float(here.solution.mu[0])
                spread = 0.0
                along = points[sheet:]
                if len(along) >= 3:  # quadratic predictor through the last three points (Lagrange)
                    (s0, m0), (s1, m1), (s2, m2) = ((q.s, q.solution.mu[0]) for q in along[-3:])
                    guess = (
                        m0 * (s_new - s1) * (s_new - s2) / ((s0 - s1) * (s0 - s2))
                        + m1 * (s_new - s0) * (s_new - s2) / ((s1 - s0) * (s1 - s2))
                        + m2 * (s_new - s0) * (s_new - s1) / ((s2 - s0) * (s2 - s1))
                    )
                    secant = m2 + (m2 - m1) / (s2 - s1) * (s_new - s2)
                    spread = BRACKET_WIDTH * abs(guess - secant) + 1e-6 * (1.0 + abs(guess))
                elif len(along) == 2:  # secant predictor through the last two points
                    guess += (here.solution.mu[0] - along[0].solution.mu[0]) / (here.s - along[0].s) * h
                try:
                    at = problem.with_start(start_on_fiber(problem.arm, problem.task, s_new))
                    corrector = _Corrector(at, float(wrap_angle(s_new)))
                    mu_new, closure, slope, iters, why = corrector.solve(guess, tol, spread)
                    shots += corrector.shots
                    if why is None:
                        point, used = _point(
                            corrector.problem, s_new, mu_new, closure, slope, iters, corrector.goal, corrector.last, samples
                        )
                        landed = point.solution.homotopy_class.value
                        if klass is not None and landed != klass:
                            why = f"the corrector landed on class {landed} instead of {klass} (μ = {mu_new:.9g})"
                        else:
                            why = branch_jump(points, point)
                            if why is None:
                                break
                    last_reason = why
                except RedundancyError as exc:
                    last_reason = f"no valid start configuration at s = {s_new:.6g}: {exc}"
                halvings += 1
                if abs(h) <= abs(nominal) * 0.5**MAX_HALVINGS:
                    failure = (
                        f"stopped at s = {here.s:.6g} (μ_f = {here.solution.mu[0]:.9g}, dδ/dμ = {here.slope:.3g}): no step "
                        f"down to {abs(h):.3g} in s succeeds; last attempt: {last_reason}"
                    )
                    fold_note = _fold_note(points[sheet:])
                    failure += fold_note
                    break
                h *= 0.5
            if failure is not None and full_turn and crossings >= MAX_CROSSINGS:
                failure += f"; not crossed: this turn has followed {MAX_CROSSINGS} stretches in (s, μ) already, the most it may"
            if failure is not None and full_turn and crossings < MAX_CROSSINGS:
                # a fold ahead (or a stretch the steps in s cannot take): follow the curve in (s, μ) through it, and
                # go on in s, the other way if the branch turned back there
                crossings += 1
                crossed = _cross_fold(
                    problem, points, klass, tol, math.copysign(1.0, nominal), abs(nominal), samples, should_stop
                )
                if isinstance(crossed, str):
                    what = "the fold" if fold_note else "the curve in (s, μ)"
                    failure += f"; {what} could not be passed: {crossed}" + _pinch_note(points[sheet:])
                    break
                beyond, direction, passed, used_shots = crossed
                shots += used_shots
                again = next((old for fold in passed if (old := _seen_fold(folds, fold)) is not None), None)
                if again is not None:
                    failure += (
                        f"; past it, the path came back to the fold it passed at (s, μ_f) = ({again[0]:.6g}, {again[1]:.9g}) "
                        "without passing the seed: a step jumped onto another solution curve of the class"
                    )
                    break
                travel += sum(abs(b.s - a.s) for a, b in itertools.pairwise([points[-1], *beyond]))
                points.extend(beyond)
                folds.extend(passed)
                sheet = len(points) - 2
                nominal = math.copysign(abs(nominal), direction)
                h = math.copysign(min(abs(nominal), abs(points[-1].s - points[-2].s)), direction)
                lattice = (points[-1].s - s_start) / TWO_PI
                s_end = s_start + TWO_PI * (math.floor(lattice) + 1 if direction > 0 else math.ceil(lattice) - 1)
                failure = None
                step_times.append(time.perf_counter() - step_tic)
                continue
            if failure is not None:
                break
            samples = used
            points.append(point)
            travel += abs(point.s - here.s)
            step_times.append(time.perf_counter() - step_tic)
            if halvings == 0 and abs(h) < abs(nominal):
                h = math.copysign(min(abs(nominal), 2.0 * abs(h)), nominal)
            if progress is not None:
                progress(min(1.0, travel / span))
        if failure is not None or not folds:
            break
        # past a fold, the branch has come back to a start θ₀(s₀) (s ≡ s₀ mod 2π): is it the seed?
        mu_start, mu_end = float(points[0].solution.mu[0]), float(points[-1].solution.mu[0])
        if abs(mu_end - mu_start) < 1e-6 * (1.0 + abs(mu_start)):
            if len(folds) % 2:  # s turns at every fold, and a smooth closed curve comes back with its first tangent
                failure = (
                    f"came back to the seed after {len(folds)} folds, i.e. against the direction it left in: a step "
                    "jumped onto another part of the class's solution curve"
                )
            else:
                closes = True
            break
        if travel > MAX_TRAVEL * TWO_PI:
            failure = (
                f"passed {len(folds)} folds and travelled {travel / TWO_PI:.3g} turns in s without coming back to "
                f"the seed (now at s = {points[-1].s:.6g}, μ_f = {mu_end:.9g})"
            )
            break
        s_end += math.copysign(TWO_PI, nominal)  # another solution of the class at this start: on round the fiber
    complete = failure is None
    if complete and full_turn and not folds:
        mu_start, mu_end = float(points[0].solution.mu[0]), float(points[-1].solution.mu[0])
        closes = abs(mu_end - mu_start) < 1e-6 * (1.0 + abs(mu_start))
    return Continuation(
        homotopy_class=klass,
        points=tuple(points),
        s_range=(s_start, requested_end),
        complete=complete,
        closes=closes,
        failure=failure,
        shots=shots,
        step_times=np.array(step_times),
        elapsed_s=time.perf_counter() - tic,
        folds=tuple(folds),
    )


def continue_to(
    problem: Problem, mu: float, s_target: float, *, steps: int = 24, tol: float = CORRECTOR_TOLERANCE
) -> Continuation:
    """Continue the solution at μ (of ``problem``) along the shorter arc of the start fiber to ``s_target``."""
    s0 = _start_s(problem)
    s_end = s0 + float(wrap_angle(s_target - s0))
    klass = homotopy_class(problem, mu).value
    return _follow(problem, s0, s_end, mu, klass, steps, tol, None, None, time.perf_counter(), full_turn=False)


def _lift_end(problem: Problem, mu0: float, method: str, sigma: float, tol: float, max_iter: int) -> LiftEnd:
    result = search(problem, mu0, sigma=sigma, tol=tol, max_iter=max_iter, method=method)
    try:
        s: float | None = _start_s(problem)
    except RedundancyError:
        s = None
    labelled = homotopy_class(problem, result.shot, tolerance=max(1e-6, 10 * tol))
    return LiftEnd(
        solution=dataclasses.replace(result.shot.solution, homotopy_class=labelled),
        s=s,
        status=result.status,
        message=result.message,
    )


def lift(
    problem: Problem,
    mu0: float,
    target_theta0: ArrayLike,
    *,
    method: str = "paper",
    sigma: float = 0.5,
    tol: float = 1e-10,
    max_iter: int = 400,
    continuation_steps: int = 24,
) -> Lift:
    """The paper's Steps 1–2: search from μ₀ at ``problem``'s start, then from the same μ₀ at ``target_theta0``.

    Args:
        problem: The source problem (its θ(t₀) is the source start).
        mu0: The initial value μ₀ used at both starts.
        target_theta0: The target start configuration (same arm, task and cost).
        method: ``paper`` (eqs. 21–22) or ``newton``.
        sigma: σ of eq. (22).
        tol: Search tolerance on E.
        max_iter: Search iteration limit.
        continuation_steps: Steps of the continuation from source to target along the
            start fiber (0 skips it).

    Raises:
        RedundancyError: On bad input (e.g. a target that misses the start point).
    """
    require(problem.arm.n == 3, f"lifting is implemented for 3 links, got {problem.arm.n}")
    require(method in METHODS, f"method must be one of {', '.join(METHODS)}, got {method!r}")
    mu0 = float(as_finite_vector(mu0, "μ₀", length=1)[0])
    target_problem = problem.with_start(as_finite_vector(target_theta0, "target θ(t₀)", length=problem.arm.n))
    source = _lift_end(problem, mu0, method, sigma, tol, max_iter)
    target = _lift_end(target_problem, mu0, method, sigma, tol, max_iter)
    a, b = source.solution.homotopy_class.value, target.solution.homotopy_class.value
    agree = None if a is None or b is None else a == b
    continued: Continuation | None = None
    continued_agrees: bool | None = None
    if continuation_steps and a is not None and target.s is not None:
        try:
            continued = continue_to(
                problem, source.solution.mu[0], target.s, steps=continuation_steps, tol=min(tol, CORRECTOR_TOLERANCE)
            )
        except RedundancyError:
            continued = None
        if continued is not None and continued.complete and target.solution.homotopy_class.value is not None:
            end = float(continued.points[-1].solution.mu[0])
            continued_agrees = abs(end - float(target.solution.mu[0])) < 1e-6 * (1.0 + abs(end))
    return Lift(
        mu0=mu0,
        method=method,
        source=source,
        target=target,
        agree=agree,
        continued=continued,
        continued_agrees=continued_agrees,
    )
