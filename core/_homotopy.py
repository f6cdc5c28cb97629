"""Homotopy class of a periodic solution: the winding number around the fibers' hole.

Why an integer invariant exists. For the 3-link arm the tip distance
d(θ₂, θ₃) = |l₁ + l₂e^{iθ₂} + l₃e^{i(θ₂+θ₃)}| does not depend on θ₁, so the fiber of
x(t) projects one-to-one onto the level curve {d = |x(t)|} of the θ₃–θ₂ plane
(:mod:`core._fiber`). While every |x(t)| of the task lies strictly between the
largest non-maximal critical value of d (one of |l₁ ± l₂ ± l₃|) and l₁ + l₂ + l₃,
each of these level curves is a simple closed curve around the stretched
configuration (θ₂, θ₃) = (0, 0) (mod 2π), which no motion of the task can reach
(|x(t)| < l₁ + l₂ + l₃). A periodic solution θ(t), θ(t₁) = θ(t₀), is a closed loop
in the union of those fibers, an annulus around that point; its homotopy class in
the annulus is its winding number around the point:

    class = (1/2π) ∮ d atan2(θ₂ − c₂, θ₃ − c₃),

with θ₃ horizontal and θ₂ vertical as in the paper's Fig. 4, counter-clockwise
positive, and c the 2π-multiple of (θ₂, θ₃) nearest to θ(t₀). The integral is the
sum of the wrapped angle increments between trajectory samples; it is exact as long
as consecutive samples are less than π apart in angle, which the sampler enforces
(it doubles the time grid until every increment is below :data:`MAX_INCREMENT`).

Lifted quantity of an open path (used by the catalog and the continuation). For a
shot that does not close, θ(t₁) lies on the start fiber at fiber coordinate s₁,
δ = wrap(s₁ − s₀) ∈ [−π, π). Closing the path back along the fiber by −δ gives a
closed loop with integer winding k; then

    λ(μ) = k + o·δ/2π          (o = orientation of s around the hole, +1)

is continuous in μ (when δ passes ±π, k changes by ∓o) and is an integer exactly at
the periodic solutions, where it equals their class. :func:`lifted_turns` computes
λ absolutely from one trajectory; the catalog unwraps δ across cheap batch shots.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._common import TWO_PI, wrap_angle
from ._errors import distinct
from ._fiber import MARGIN, fiber_coordinates, fiber_curve, fiber_points, hole_band
from ._problem import Problem
from ._shoot import Shot, trajectory

FloatArray = NDArray[np.float64]

CLOSED_TOLERANCE = 1e-6
"""Largest E = Σ|θ(t₁) − θ(t₀)| for which a solution counts as closed and gets a class."""
MAX_INCREMENT = math.pi / 4
"""Largest angle (rad) around the hole between consecutive trajectory samples."""
MAX_SAMPLES = 1 << 16
"""Cap of the adaptive time grid."""
DEFAULT_SAMPLES = 257
"""Initial number of time samples of the loop."""


@dataclasses.dataclass(frozen=True)
class HomotopyClass:
    """The homotopy class of a solution, or why it cannot be computed."""

    value: int | None
    """Winding number of the loop (θ₃(t), θ₂(t)) around the hole, counter-clockwise positive; None if not computed."""
    reason: str | None
    """Why ``value`` is None (None when it is not)."""
    winding: float
    """Raw angle swept by the open path around the hole over [t₀, t₁], in turns (NaN if not computed)."""
    E: float
    """Σ|θ(t₁) − θ(t₀)| of the solution (the loop's closing gap)."""
    samples: int
    """Time samples used for the winding integral (0 if none)."""

    @property
    def ok(self) -> bool:
        """Whether the class was computed."""
        return self.value is not None


@dataclasses.dataclass(frozen=True)
class Winding:
    """The loop integral of one shot (see :func:`open_winding`)."""

    turns: float
    """Angle swept by the open path (θ₃(t), θ₂(t)) around the hole, in turns (NaN if integration failed)."""
    theta: FloatArray
    """θ(t) at the time samples used, shape (T, 3)."""
    center: tuple[float, float]
    """The hole (c₂, c₃) the angles are measured around."""
    reason: str | None
    """Why ``turns`` is NaN, else None."""


def class_support(problem: Problem) -> str | None:
    """Why homotopy classes are not defined for this problem, or None if they are.

    Classes need three links and every |x(t)| of the task strictly inside the band
    whose fibers encircle the stretched configuration (:func:`core._fiber.hole_band`).
    Only |x(t)| matters (the fiber of x projects onto the level curve d = |x| of the
    θ₃–θ₂ plane whatever the direction of x), so this holds for any closed path. A path
    that winds round the base makes θ₁ gain 2π per turn: no motion returns to θ(t₀).
    """
    if problem.arm.n != 3:
        return f"homotopy classes are implemented for 3 links (one degree of redundancy), not {problem.arm.n}"
    lower, upper = hole_band(problem.arm)
    task = problem.task
    near, far = task.distance_range()
    margin = MARGIN * upper
    if near <= lower + margin:
        crossing = ""
        if far > lower:
            t_cross = task.first_time_at_distance(lower)
            crossing = f"the path crosses the critical radius {lower:.6g} at t = {t_cross:.4f}: "
        return (
            f"{crossing}the fibers do not all encircle the stretched configuration: |x(t)| comes down to {near:.6g}, "
            f"not above the critical value {lower:.6g} of the tip distance, so the fiber changes shape "
            "along the task"
        )
    if far >= upper - margin:
        return f"the path reaches |x| = {far:.6g} ≥ l₁+l₂+l₃ = {upper:g}: the loop can pass through the stretched configuration"
    turns = task.base_winding()
    if turns != 0:
        return f"the path winds {turns:+d} times round the base: θ₁ gains {turns:+d}·2π per period, so no motion closes"
    return None


def hole_center(theta0: ArrayLike) -> tuple[float, float]:
    """(c₂, c₃): the 2π-multiple of (θ₂, θ₃) nearest to θ(t₀), the copy of the stretched point the loop encircles."""
    th = np.asarray(theta0, dtype=float)
    return (TWO_PI * round(float(th[1]) / TWO_PI), TWO_PI * round(float(th[2]) / TWO_PI))


def _angles(theta: FloatArray, center: tuple[float, float]) -> FloatArray:
    """atan2(θ₂ − c₂, θ₃ − c₃): the polar angle in the θ₃–θ₂ plane of Fig. 4."""
    return np.arctan2(theta[:, 1] - center[0], theta[:, 2] - center[1])


def swept_turns(theta: FloatArray, center: tuple[float, float]) -> tuple[float, float]:
    """(angle swept by the polyline θ[:, 2], θ[:, 1] around ``center`` in turns, largest increment in rad)."""
    steps = wrap_angle(np.diff(_angles(theta, center)))
    return float(steps.sum() / TWO_PI), float(np.max(np.abs(steps))) if steps.size else 0.0


def open_winding(problem: Problem, mu: ArrayLike, *, samples: int = DEFAULT_SAMPLES) -> Winding:
    """The angle the open path θ(t), t ∈ [t₀, t₁], sweeps around the hole.

    The time grid starts at ``samples`` points and is doubled until every angle
    increment is below :data:`MAX_INCREMENT` (so the sum of wrapped increments is
    the true swept angle).
    """
    center = hole_center(problem.theta0)
    count = max(int(samples), 17)
    while True:
        _, theta, _, _ = trajectory(problem, mu, samples=count)
        if not np.all(np.isfinite(theta)):
            shot_reason = "the integration failed"
            return Winding(math.nan, theta, center, shot_reason)
        turns, largest = swept_turns(theta, center)
        if largest < MAX_INCREMENT:
            return Winding(turns, theta, center, None)
        if count >= MAX_SAMPLES:
            return Winding(math.nan, theta, center, f"the loop turns too fast around the hole even with {count} time samples")
        count = 2 * count - 1


def homotopy_class(
    problem: Problem,
    shot_or_mu: Shot | ArrayLike,
    *,
    tolerance: float = CLOSED_TOLERANCE,
    samples: int = DEFAULT_SAMPLES,
) -> HomotopyClass:
    """The homotopy class of the solution θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17) from ``problem.theta0``.

    Args:
        problem: Arm, task, cost and start.
        shot_or_mu: A :class:`Shot` (its μ is used) or μ itself.
        tolerance: Largest E for which the solution counts as closed.
        samples: Initial number of time samples (refined automatically).

    Returns:
        The winding number (counter-clockwise positive in the θ₃–θ₂ plane), or
        ``value=None`` with the reason: more than 3 links, fibers that do not all
        encircle the stretched configuration, a failed integration, or a loop that
        does not close (E > ``tolerance``). Never a guess.
    """
    mu = shot_or_mu.solution.mu if isinstance(shot_or_mu, Shot) else shot_or_mu
    support = class_support(problem)
    if support is not None:
        return HomotopyClass(None, support, math.nan, math.nan, 0)
    winding = open_winding(problem, mu, samples=samples)
    if winding.reason is not None:
        reason = winding.reason
        if isinstance(shot_or_mu, Shot) and shot_or_mu.solution.reason is not None:
            reason = f"{reason}: {shot_or_mu.solution.reason}"
        return HomotopyClass(None, reason, math.nan, math.nan, int(winding.theta.shape[0]))
    end = winding.theta[-1]
    closure = float(np.abs(end - problem.theta0).sum())
    count = int(winding.theta.shape[0])
    if not closure <= tolerance:
        return HomotopyClass(
            None, "the loop does not close: E = {} > {}".format(*distinct(closure, tolerance)), winding.turns, closure, count
        )
    value = round(winding.turns)
    if abs(winding.turns - value) > 0.25:  # cannot happen for a closed loop; guard against a broken sampler
        return HomotopyClass(None, f"swept angle {winding.turns:.6g} turns is not near an integer", winding.turns, closure, count)
    return HomotopyClass(int(value), None, winding.turns, closure, count)


@dataclasses.dataclass(frozen=True)
class StartFiber:
    """The start fiber of a problem, as the lifted quantity λ needs it."""

    s0: float
    """Fiber coordinate of θ(t₀)."""
    orientation: int
    """+1 if s runs counter-clockwise around the hole in the θ₃–θ₂ plane, −1 if clockwise, 0 without a hole."""


def start_fiber(problem: Problem) -> StartFiber:
    """s₀ and the orientation of the start fiber (raises RedundancyError if it is not a simple closed curve)."""
    x0 = problem.task.start_point
    curve = fiber_curve(problem.arm, x0, samples=181)
    s0 = float(fiber_coordinates(problem.arm, x0, problem.theta0[None, :])[0])
    return StartFiber(s0=s0, orientation=curve.orientation)


def fiber_offsets(problem: Problem, fiber: StartFiber, theta1: ArrayLike) -> FloatArray:
    """δ = wrap(s₁ − s₀) ∈ [−π, π) of end configurations θ(t₁), shape (N,); NaN where θ(t₁) is NaN."""
    s1 = fiber_coordinates(problem.arm, problem.task.start_point, np.atleast_2d(theta1))
    return wrap_angle(s1 - fiber.s0)


@dataclasses.dataclass(frozen=True)
class Lifted:
    """The lifted quantity λ(μ) of one shot (module docstring)."""

    turns: float
    """λ = k + o·δ/2π, continuous in μ, integer (= the class) exactly at periodic solutions; NaN on failure."""
    delta: float
    """δ = wrap(s₁ − s₀): how far along the start fiber the path ends from where it began."""
    residual: float
    """How far the closed-up loop's winding was from an integer before rounding (round-off diagnostic)."""
    reason: str | None
    """Why ``turns`` is NaN, else None."""


def lifted_turns(problem: Problem, mu: ArrayLike, fiber: StartFiber | None = None, *, samples: int = DEFAULT_SAMPLES) -> Lifted:
    """λ(μ) absolutely, from one trajectory: the open path closed up along the start fiber."""
    support = class_support(problem)
    if support is not None:
        return Lifted(math.nan, math.nan, math.nan, support)
    fiber = start_fiber(problem) if fiber is None else fiber
    winding = open_winding(problem, mu, samples=samples)
    if winding.reason is not None:
        return Lifted(math.nan, math.nan, math.nan, winding.reason)
    delta = float(fiber_offsets(problem, fiber, winding.theta[-1])[0])
    m = max(2, math.ceil(abs(delta) / 0.02) + 1)
    back = fiber_points(problem.arm, problem.task.start_point, np.linspace(fiber.s0 + delta, fiber.s0, m))
    shift = np.array([0.0, winding.center[0], winding.center[1]])
    closing = np.vstack([winding.theta[-1:], back + shift, problem.theta0[None, :]])
    closing_turns, _ = swept_turns(closing, winding.center)
    total = winding.turns + closing_turns
    k = round(total)
    return Lifted(k + fiber.orientation * delta / TWO_PI, delta, total - k, None)
