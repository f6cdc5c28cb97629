"""Tracking one periodic solution while a task or arm parameter moves.

A periodic solution of the paper's shooting problem is a μ_f with θ(t₁) = θ(t₀)
(eq. 20) for θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17). When a parameter p of the task or arm
(R, C, l₁, l₂ or l₃) changes, the start θ(t₀)(p) is held either by θ₁ and the elbow
branch (the inverse kinematics of :func:`core._problem.start_configuration`) or by
the fiber coordinate s of the start fiber (:func:`core._fiber.start_on_fiber`), and
the question is which μ_f(p) is *the same* solution at the new task.

One scalar equation. For three links the end point θ(t₁) lies on the start fiber
(the tip ends on x(t₁) = x(t₀)), at fiber coordinate s₁. The periodicity condition
θ(t₁) = θ(t₀) (eq. 20) is therefore the single scalar equation

    δ(p, μ) = wrap(s₁(p, μ) − s₀(p)) = 0,

the fiber offset the catalog and the continuation along the fiber also solve
(:mod:`core._catalog`, :mod:`core._continuation`). Its solution set in the (p, μ)
plane is a curve (where ∇δ ≠ 0), and μ_f(p) is a branch of it.

Pseudo-arclength continuation. The curve is followed in the coordinates
y = ((p − p₀)/P, μ), P = |p_end − p₀| (the parameter scaled to the requested span, μ
in its own units). At a point with gradient g = ∇δ the unit tangent is t ⟂ g, oriented like the
previous tangent (at the seed: towards the target p). A step of length h predicts
y + h·t and corrects by Newton's method on

    δ(y) = 0,   t·(y − y_pred) = 0        (the arclength constraint),

with ∇δ by forward differences: the shots (p, μ) and (p, μ + h_μ) are one batch of
:func:`core._shoot.shoot_many` (one Problem, many μ); ∂δ/∂p needs a shot of another
Problem, (p + h_p, μ), and is taken once per step (a chord in p). A point is
accepted when E = Σ|θ(t₁) − θ(t₀)| ≤ :data:`CORRECTOR_TOLERANCE`, it lies within h/2
of the prediction, and its homotopy class, recomputed from its trajectory (:func:`core._homotopy.homotopy_class`),
is the seed's. The class is constant along a connected branch (the lifted quantity
λ = k + δ/2π is continuous and equals the class where δ = 0), so a class change
means the corrector jumped to another branch: the step is halved, as for a Newton
failure or a tangent that turned by more than :data:`MAX_TURN`; when a step of
(nominal)/2^MAX_HALVINGS still fails the track ends with a ``lost`` event saying
why. It never jumps silently.

Folds. Where ∂δ/∂μ = 0 the tangent is parallel to the μ axis and p is extremal
along the curve: two solutions of the class meet and, beyond, neither exists. A
fold shows as a sign change of the p-component of the tangent between two accepted
points. It is located as the extremum of the branch as a graph p = P(μ) (near a
simple fold ∂δ/∂p ≠ 0): P(μ) solves δ(P(μ), μ) = 0 by Newton in p, and the fold is
the root of ∂δ/∂μ(P(μ), μ) (central differences) in the μ bracket of the two points
(Brent's method),
which puts the fold's p to the noise floor of δ (≪ 1e-6). Then the track either
stops there (``at_fold="stop"``) or turns and follows the other branch back
(``"turn"``), which at the fold's far side is the neighbouring solution of the same
class. The track ends at the target p, or back at the starting p after a turn.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ._arm import Arm
from ._blend import BLEND, blend_tasks
from ._common import curve_tangent, wrap_angle
from ._errors import RedundancyError, distinct, require
from ._fiber import fiber_coordinate, fiber_coordinates, start_on_fiber
from ._homotopy import HomotopyClass, homotopy_class
from ._problem import Problem, start_configuration
from ._search import METHODS, search
from ._shoot import Cancelled, shoot_many
from ._solution import PeriodicSolution
from ._task import CircleTask, Task, as_circle
from ._tolerance import TRACK_E

FloatArray = NDArray[np.float64]
Param = Literal["radius", "center", "link1", "link2", "link3"]
PARAMS: tuple[str, ...] = get_args(Param)
Hold = Literal["theta1", "s"]
HOLDS: tuple[str, ...] = get_args(Hold)
AtFold = Literal["stop", "turn"]
AT_FOLD: tuple[str, ...] = get_args(AtFold)

CORRECTOR_TOLERANCE = TRACK_E
"""E = Σ|θ(t₁) − θ(t₀)| every tracked point reaches (from the tolerance model: :data:`core._tolerance.TRACK_E`)."""
FD_STEP = 1e-6
"""Relative step of the central differences of δ in p and in μ."""
MAX_NEWTON = 8
"""Newton iterations of one corrector."""
MAX_HALVINGS = 20
"""A track is lost when a step of (nominal step)/2^MAX_HALVINGS fails (folds can be very sharp in μ)."""
SINGULAR_FRACTION = 0.05
"""A lost branch whose σ_min(J) fell below this fraction of the seed's is said to run into a singular configuration."""
MAX_TURN = 0.5
"""Largest angle (rad) between consecutive unit tangents (in scaled coordinates) of an accepted step."""
FOLD_TOLERANCE = 1e-10
"""Bracket width in μ at which the fold search stops."""


@dataclasses.dataclass(frozen=True)
class TrackPoint:
    """One periodic solution on the tracked branch."""

    solution: PeriodicSolution
    """μ_f (shape (1,)) of θ̇(t₀) = J⁺ẋ(t₀) − μ_f Z (eq. 17) at θ(t₀) (shape (3,)) at this parameter, E (the
    closing gap), r, the velocity mismatch, σ_min and the class (recomputed from this point's trajectory)."""
    param: float
    """Value of the moving parameter."""
    slope: float
    """∂δ/∂μ (zero at a fold)."""
    tangent_param: float
    """p-component of the unit tangent (scaled): its sign change marks a fold."""
    newton_iterations: int
    """Corrector iterations used (0 for a located fold)."""


@dataclasses.dataclass(frozen=True)
class TrackEvent:
    """Something that happened on the way: a fold (p turns back) or the branch lost."""

    kind: Literal["fold", "lost"]
    """``fold`` or ``lost``."""
    param: float
    """Parameter value where it happened (the fold's p, or the last good point's)."""
    mu: float
    """μ there."""
    reason: str
    """A sentence saying what happened."""


@dataclasses.dataclass(frozen=True)
class Track:
    """A periodic solution followed while one parameter moves."""

    param: str
    """Name of the moving parameter (one of :data:`PARAMS`)."""
    hold: str
    """How the start is held: ``theta1`` (θ₁ and the elbow branch) or ``s`` (fiber coordinate)."""
    start: float
    """Parameter value at the seed."""
    to: float
    """Target parameter value."""
    homotopy_class: int
    """The class of the seed, kept by every point."""
    points: tuple[TrackPoint, ...]
    """The branch, starting with the seed."""
    events: tuple[TrackEvent, ...]
    """Folds and losses, in order."""
    complete: bool
    """Whether the last point is at the target parameter."""
    shots: int
    """Integrations used (class-label trajectories not counted)."""
    step_times: FloatArray
    """Wall time of every accepted continuation step, s, shape (S,)."""
    elapsed_s: float
    """Wall time of the whole track."""

    @property
    def param_values(self) -> FloatArray:
        """p of every point, shape (P,)."""
        return np.array([q.param for q in self.points])

    @property
    def mu_f(self) -> FloatArray:
        """μ_f of every point, shape (P,)."""
        return np.array([q.solution.mu[0] for q in self.points])

    @property
    def folds(self) -> tuple[TrackEvent, ...]:
        """The fold events."""
        return tuple(e for e in self.events if e.kind == "fold")


class _Family:
    """The problems of one arm, task, cost and held start as the parameter moves."""

    def __init__(self, problem: Problem, param: str, hold: str, target: Task | None = None) -> None:
        self.target = target
        """The task at w = 1 when ``param`` is ``blend`` (the base task is at w = 0)."""
        if param in ("radius", "center"):
            as_circle(problem.task, f"following the {param}")
        self.base = problem
        self.param = param
        self.hold = hold
        self.theta1 = float(problem.theta0[0])
        self.elbow = "up" if problem.theta0[2] < 0 else "down"
        self.s_held = fiber_coordinate(problem.arm, problem.task, problem.theta0) if hold == "s" else math.nan
        self.shots = 0
        self.last: tuple[float, float, float, float, float, float] = (math.nan,) * 6
        """(p, μ, E, r, ‖θ̇(t₁) − θ̇(t₀)‖, σ_min) of the last first-in-batch shot."""
        self._cache: dict[float, tuple[Problem, float]] = {}

    def value(self) -> float:
        """The parameter's value in the base problem."""
        if self.param == BLEND:
            return 0.0
        if self.param == "radius":
            return as_circle(self.base.task, "the radius").radius
        if self.param == "center":
            return as_circle(self.base.task, "the centre").center
        return float(self.base.arm.lengths[int(self.param[-1]) - 1])

    def at(self, p: float) -> tuple[Problem, float]:
        """(Problem, s₀) at parameter p; raises RedundancyError where the task or start is invalid."""
        hit = self._cache.get(p)
        if hit is not None:
            return hit
        arm, task = self.base.arm, self.base.task
        if self.param == BLEND:
            assert self.target is not None
            task = blend_tasks(self.base.task, self.target, p)
        elif self.param == "radius":
            task = CircleTask.create(p, as_circle(task, "the radius").center)
        elif self.param == "center":
            task = CircleTask.create(as_circle(task, "the centre").radius, p)
        else:
            lengths = arm.lengths.copy()
            lengths[int(self.param[-1]) - 1] = p
            arm = Arm.create(lengths, arm.masses)
        task.check_workspace(arm)
        if self.hold == "s":
            theta0 = start_on_fiber(arm, task, self.s_held)
        else:
            theta0 = start_configuration(arm, task, self.theta1, elbow=self.elbow)
        problem = Problem.create(arm, task, theta0, cost=self.base.cost_spec)
        s0 = float(fiber_coordinates(arm, task.start_point, theta0[None, :])[0])
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[p] = (problem, s0)
        return problem, s0

    def offsets(self, p: float, mus: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(δ, E) of the μ values at parameter p (one batch shot); NaN where a shot failed.

        The first μ's shot is remembered (:attr:`last`) so a point needs no second shot.
        """
        problem, s0 = self.at(p)
        shots = shoot_many(problem, mus[:, None])
        self.shots += len(shots)
        first = (float(shots.E[0]), float(shots.r[0]), float(shots.velocity_mismatch[0]), float(shots.min_singular_value[0]))
        self.last = (p, float(mus[0]), *first)
        s1 = fiber_coordinates(problem.arm, problem.task.start_point, shots.theta1)
        return wrap_angle(s1 - s0), shots.E

    def gradient(
        self, p: float, mu: float, d_p: float | None = None, *, central: bool = False
    ) -> tuple[float, float, float, float]:
        """(δ, E, ∂δ/∂p, ∂δ/∂μ) at (p, μ) by finite differences.

        Forward differences (2 shots, + 1 of another Problem unless ``d_p`` is given) for
        the corrector, central ones (3 + 2) where the derivative itself is the answer
        (the fold).
        """
        hm = FD_STEP * max(1.0, abs(mu))
        hp = FD_STEP * max(1.0, abs(p))
        if central:
            if d_p is None:
                ahead, _ = self.offsets(p + hp, np.array([mu]))
                behind, _ = self.offsets(p - hp, np.array([mu]))
                d_p = float(wrap_angle(ahead[0] - behind[0])) / (2 * hp)
            delta, closure = self.offsets(p, np.array([mu, mu - hm, mu + hm]))
            d_mu = float(wrap_angle(delta[2] - delta[1])) / (2 * hm)
        else:
            if d_p is None:
                ahead, _ = self.offsets(p + hp, np.array([mu]))
            delta, closure = self.offsets(p, np.array([mu, mu + hm]))
            d_mu = float(wrap_angle(delta[1] - delta[0])) / hm
            if d_p is None:
                d_p = float(wrap_angle(ahead[0] - delta[0])) / hp
        values = (float(delta[0]), float(closure[0]), d_p, d_mu)
        if not all(math.isfinite(v) for v in values):
            raise RedundancyError(f"a shot near (p, μ) = ({p:.9g}, {mu:.9g}) failed")
        return values


@dataclasses.dataclass(frozen=True)
class _Node:
    """A corrected point with its gradient, in (p, μ)."""

    p: float
    mu: float
    E: float
    d_p: float
    d_mu: float
    iterations: int


class _Tracker:
    """The continuation state: scales, tolerance and the corrector."""

    def __init__(self, family: _Family, p_scale: float, mu_scale: float, tol: float) -> None:
        self.family = family
        self.P = p_scale
        self.M = mu_scale
        self.tol = tol

    def tangent(self, node: _Node, previous: FloatArray | None, toward: float) -> FloatArray:
        """Unit tangent in scaled coordinates, oriented like ``previous`` (or so that p moves towards ``toward``)."""
        at = f"(p, μ) = ({node.p:.9g}, {node.mu:.9g})"
        return curve_tangent(node.d_p, node.d_mu, previous, at=at, toward=toward, scales=(self.P, self.M))

    def correct(self, p: float, mu: float, row: FloatArray | None, target: float) -> _Node:
        """Newton on δ = 0 and row·y = target (y scaled), or on δ = 0 at fixed p = ``p`` if ``row`` is None.

        Raises RedundancyError if it does not reach E ≤ tol.
        """
        last = "none"
        d_p: float | None = None  # ∂δ/∂p from the first iterate only (a chord in p)
        for k in range(1, MAX_NEWTON + 1):
            delta, closure, d_p, d_mu = self.family.gradient(p, mu, d_p)
            constraint = 0.0 if row is None else float(row @ np.array([p / self.P, mu / self.M])) - target
            if closure <= self.tol and abs(constraint) <= 1e-12 * (1.0 + abs(target)):
                return _Node(p, mu, closure, d_p, d_mu, k)
            last = f"E = {closure:.3g}"
            if row is None:
                require(d_mu != 0.0, f"∂δ/∂μ = 0 at (p, μ) = ({p:.9g}, {mu:.9g}) (a fold)")
                mu -= delta / d_mu
                continue
            A = np.array([[d_p * self.P, d_mu * self.M], row])
            try:
                dy = np.linalg.solve(A, -np.array([delta, constraint]))
            except np.linalg.LinAlgError:
                raise RedundancyError(f"singular corrector at (p, μ) = ({p:.9g}, {mu:.9g})") from None
            p, mu = p + float(dy[0]) * self.P, mu + float(dy[1]) * self.M
        delta, closure, d_p, d_mu = self.family.gradient(p, mu, d_p)
        if closure <= self.tol:
            return _Node(p, mu, closure, d_p, d_mu, MAX_NEWTON)
        now, tol = distinct(closure, self.tol)
        raise RedundancyError(f"Newton did not reach E ≤ {tol} in {MAX_NEWTON} iterations (last {last}, now E = {now})")

    def on_graph(self, mu: float, p_guess: float) -> tuple[float, float, float]:
        """P(μ): solve δ(p, μ) = 0 for p by Newton; returns (p, ∂δ/∂μ, E)."""
        p = p_guess
        d_p: float | None = None
        for _ in range(MAX_NEWTON):
            delta, closure, d_p, d_mu = self.family.gradient(p, mu, d_p, central=True)
            require(d_p != 0.0, f"∂δ/∂p = 0 at (p, μ) = ({p:.9g}, {mu:.9g})")
            step = -delta / d_p
            p += step
            if abs(step) <= 1e-10 * max(1.0, abs(p)) or closure <= 1e-2 * self.tol:
                break
        delta, closure, d_p, d_mu = self.family.gradient(p, mu, d_p, central=True)
        return p, d_mu, closure

    def fold(self, a: _Node, b: _Node) -> tuple[float, float]:
        """(p, μ) of the fold between nodes a and b (where ∂δ/∂μ changes sign)."""
        cache: dict[float, float] = {}

        def guess(mu: float) -> float:
            w = (mu - a.mu) / (b.mu - a.mu)
            return a.p + w * (b.p - a.p)

        def g(mu: float) -> float:
            p, d_mu, _ = self.on_graph(mu, guess(mu))
            cache[mu] = p
            return d_mu

        ga, gb = a.d_mu, b.d_mu
        if ga * gb > 0:  # the tangent's p-component flipped without ∂δ/∂μ changing sign: take the end nearer the fold
            mu = a.mu if abs(ga) < abs(gb) else b.mu
            return (a.p if mu == a.mu else b.p), mu
        lo, hi = (a.mu, b.mu) if a.mu < b.mu else (b.mu, a.mu)
        if ga == 0.0:
            return a.p, a.mu
        if gb == 0.0:
            return b.p, b.mu
        mu = float(brentq(g, lo, hi, xtol=FOLD_TOLERANCE, rtol=1e-14, maxiter=60))
        p = cache.get(mu)
        if p is None:
            p, _, _ = self.on_graph(mu, guess(mu))
        return p, mu


def _point(family: _Family, node: _Node, tangent_param: float, label: HomotopyClass | None = None) -> TrackPoint:
    problem, _ = family.at(node.p)
    if family.last[:2] != (node.p, node.mu):
        family.offsets(node.p, np.array([node.mu]))
    _, _, closure, r, mismatch, sigma = family.last
    label = homotopy_class(problem, node.mu) if label is None else label
    return TrackPoint(
        solution=PeriodicSolution(
            mu=np.array([node.mu]),
            theta0=problem.theta0.copy(),
            E=closure,
            r=r,
            velocity_mismatch=mismatch,
            min_singular_value=sigma,
            homotopy_class=label,
        ),
        param=node.p,
        slope=node.d_mu,
        tangent_param=tangent_param,
        newton_iterations=node.iterations,
    )


def _seed(family: _Family, p0: float, mu0: float, method: str, tracker: _Tracker) -> _Node:
    problem, _ = family.at(p0)
    result = search(problem, mu0, method=method)  # as `solve` does (its defaults)
    family.shots += result.shots
    require(
        result.converged,
        f"the search from μ₀ = {mu0:g} does not close the cycle ({result.message}); try another μ₀",
    )
    mu = float(result.mu_f[0])
    try:
        return tracker.correct(p0, mu, None, 0.0)
    except RedundancyError as exc:
        raise RedundancyError(f"the solution found from μ₀ = {mu0:g} (μ_f = {mu:.9g}) cannot be polished: {exc}") from None


def track(
    problem: Problem,
    param: str,
    to: float,
    *,
    mu0: float = 0.0,
    hold: str = "theta1",
    method: str = "paper",
    at_fold: str = "stop",
    steps: int = 20,
    max_points: int = 2000,
    tol: float = CORRECTOR_TOLERANCE,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float], None] | None = None,
    into: Task | None = None,
) -> Track:
    """Follow the periodic solution found from ``mu0`` while ``param`` moves to ``to``.

    Args:
        problem: The problem at the starting parameter value (3 links).
        param: ``radius`` (R), ``center`` (C), ``link1``, ``link2`` or ``link3``.
        to: Target value of the parameter.
        mu0: Initial μ₀ of the seed search (as ``solve`` runs it).
        hold: ``theta1``: the start keeps θ₁ and the elbow branch of ``problem.theta0``;
            ``s``: it keeps its fiber coordinate on the start fiber.
        method: Seed search method (``paper``, eqs. 21–22, or ``newton``).
        at_fold: ``stop`` at the first fold, or ``turn`` and follow the other branch.
        steps: Nominal number of steps (the arclength step is 1/steps in scaled units).
        max_points: Largest number of points before giving up.
        tol: E every point reaches (default :data:`CORRECTOR_TOLERANCE`).
        should_stop: Polled between steps; True raises :class:`Cancelled`.
        progress: Told the fraction of the way from the start to ``to``.
        into: With ``param="blend"``: the task the problem's task is blended into
            (:func:`core._blend.blend_tasks`; the weight w runs from 0 to ``to``, 1 = ``into``).

    Returns:
        The branch and its events. Once seeded it never raises: a fold or a lost
        branch is an event.

    Raises:
        RedundancyError: On bad input, a seed search that does not close, or a seed
            without a homotopy class.
    """
    tic = time.perf_counter()
    require(problem.arm.n == 3, f"tracking is implemented for 3 links (one μ), got {problem.arm.n}")
    require(param in PARAMS or param == BLEND, f"param must be one of {', '.join(PARAMS)} or {BLEND}, got {param!r}")
    require((param == BLEND) == (into is not None), "the task to blend into (into=) is given with param='blend', and only then")
    require(hold in HOLDS, f"hold must be one of {', '.join(HOLDS)}, got {hold!r}")
    require(method in METHODS, f"method must be one of {', '.join(METHODS)}, got {method!r}")
    require(at_fold in AT_FOLD, f"at_fold must be one of {', '.join(AT_FOLD)}, got {at_fold!r}")
    require(int(steps) == steps and steps >= 1, f"steps must be a positive integer, got {steps}")
    require(int(max_points) == max_points and max_points >= 2, f"max_points must be at least 2, got {max_points}")
    require(math.isfinite(tol) and tol > 0, f"the tolerance must be positive, got {tol}")
    require(math.isfinite(mu0), f"μ₀ must be finite, got {mu0}")
    family = _Family(problem, param, hold, into)
    p0 = family.value()
    require(math.isfinite(to) and to != p0, f"the target must be finite and differ from the current {param} = {p0:g}, got {to}")
    tracker = _Tracker(family, abs(to - p0), 1.0, tol)
    node = _seed(family, p0, mu0, method, tracker)
    direction = math.copysign(1.0, to - p0)
    t = tracker.tangent(node, None, direction)
    seed = _point(family, node, float(t[0]))
    seed_class = seed.solution.homotopy_class
    assert seed_class is not None  # _point always labels the point
    if seed_class.value is None:
        raise RedundancyError(f"the seed (μ_f = {node.mu:.9g}) has no homotopy class to keep: {seed_class.reason}")
    klass = seed_class.value
    points = [seed]
    events: list[TrackEvent] = []
    step_times: list[float] = []
    nominal = 1.0 / steps
    h = nominal
    lo_p, hi_p = min(p0, to), max(p0, to)
    folds = 0
    complete = False

    def done_at(p: float) -> bool:
        return p == to or (folds > 0 and p == p0)

    while len(points) < max_points:
        if should_stop is not None and should_stop():
            raise Cancelled("track cancelled")
        step_tic = time.perf_counter()
        halvings = 0
        last_reason = ""
        accepted: tuple[_Node, FloatArray, HomotopyClass] | None = None
        while accepted is None:
            y = np.array([node.p / tracker.P, node.mu / tracker.M])
            pred = y + h * t
            p_pred = pred[0] * tracker.P
            landing = p_pred > hi_p or p_pred < lo_p
            if landing:  # land exactly on the end of the interval with p fixed
                bound = hi_p if p_pred > hi_p else lo_p
                frac = (bound - node.p) / (p_pred - node.p)
                pred = y + frac * h * t
                row: FloatArray | None = None
                target, p_start = 0.0, bound
            else:
                row, target, p_start = t, float(t @ pred), p_pred
            try:
                new = tracker.correct(p_start, float(pred[1]) * tracker.M, row, target)
                t_new = tracker.tangent(new, t, direction)
                turn = math.acos(min(1.0, max(-1.0, float(t_new @ t))))
                if turn > MAX_TURN:
                    raise RedundancyError(f"the tangent turned by {turn:.3g} rad in one step (> {MAX_TURN:g})")
                dist = float(np.linalg.norm(np.array([new.p / tracker.P, new.mu / tracker.M]) - pred))
                if dist > max(0.5 * h, 1e-9):
                    raise RedundancyError(f"the corrector moved {dist:.3g} from the prediction (step {h:.3g})")
                label = homotopy_class(family.at(new.p)[0], new.mu)
                if label.value != klass:
                    raise RedundancyError(
                        f"the corrector landed on class {label.value} instead of {klass} at p = {new.p:.9g} (μ = {new.mu:.9g})"
                        if label.value is not None
                        else f"no homotopy class at p = {new.p:.9g}: {label.reason}"
                    )
                accepted = (new, t_new, label)
            except RedundancyError as exc:
                last_reason = str(exc)
                halvings += 1
                if h <= nominal * 0.5**MAX_HALVINGS:
                    break
                h *= 0.5
        if accepted is None:
            events.append(
                TrackEvent(
                    "lost",
                    node.p,
                    node.mu,
                    f"no step down to {h:.3g} (scaled arclength) from {param} = {node.p:.9g} succeeds; "
                    f"last attempt: {last_reason}" + _singular_note(points, param),
                )
            )
            break
        new, t_new, new_label = accepted
        if t_new[0] * t[0] < 0:  # p turned back between node and new: a fold
            folds += 1
            try:
                fp, fmu = tracker.fold(node, new)
                fold_node = _Node(fp, fmu, math.nan, math.nan, 0.0, 0)
                ok = True
            except (RedundancyError, ValueError) as exc:
                fp, fmu, ok = (node.p, node.mu, False)
                fold_node = node
                last_reason = str(exc)
            events.append(
                TrackEvent(
                    "fold",
                    fp,
                    fmu,
                    f"the branch turns back in {param} at {fp:.9g} (μ = {fmu:.9g}, ∂δ/∂μ = 0): the class-{klass} "
                    f"solution meets another of its class and beyond it neither exists"
                    + ("" if ok else f" (fold not refined: {last_reason})")
                    + ("; stopped" if at_fold == "stop" else "; turning onto the other branch"),
                )
            )
            if ok:
                fold_point = _fold_point(family, fold_node)
                if fold_point.solution.homotopy_class.value == klass:
                    points.append(fold_point)
            if at_fold == "stop":
                step_times.append(time.perf_counter() - step_tic)
                break
        node, t = new, t_new
        points.append(_point(family, node, float(t[0]), new_label))
        step_times.append(time.perf_counter() - step_tic)
        if halvings == 0 and node.iterations <= 3:
            h = min(4.0 * nominal, 1.5 * h)
        if progress is not None:
            progress(min(1.0, abs(node.p - p0) / abs(to - p0)))
        if done_at(node.p):
            complete = node.p == to
            break
    else:
        events.append(TrackEvent("lost", node.p, node.mu, f"gave up after {max_points} points"))
    return Track(
        param=param,
        hold=hold,
        start=p0,
        to=float(to),
        homotopy_class=klass,
        points=tuple(points),
        events=tuple(events),
        complete=complete,
        shots=family.shots,
        step_times=np.array(step_times),
        elapsed_s=time.perf_counter() - tic,
    )


def _singular_note(points: list[TrackPoint], param: str) -> str:
    """Why a lost branch may have ended: σ_min(J) along the solution fell to a small fraction of the seed's."""
    if len(points) < 2:
        return ""
    first, last = points[0].solution.min_singular_value, points[-1].solution.min_singular_value
    if not (math.isfinite(first) and math.isfinite(last) and last < SINGULAR_FRACTION * first):
        return ""
    return (
        f" — σ_min(J) along the solution fell from {first:.3g} (seed) to {last:.3g} at {param} = {points[-1].param:.9g}:"
        " the branch runs into a singular configuration (the arm stretched or folded on the way)"
    )


def _fold_point(family: _Family, node: _Node) -> TrackPoint:
    """The located fold as a point of the branch (∂δ/∂μ = 0 there, tangent along μ)."""
    return dataclasses.replace(_point(family, node, 0.0), slope=0.0)
