"""Every class's periodic optimum with few compiled calls: the steps of :func:`core._optimum_classes.optimize_start`
written as generators of shots that run in lockstep.

:func:`core._optimum.optimize_scanned` (1) follows a class once round the start fiber, (2) seeds the minima
of r(s) from the scan, (3) refines each by the direct periodic solve and checks it is a minimum, and
(4) checks the optimum over five periods. Each step is a chain of compiled calls, each call shooting a
handful of lanes, and each continuation point also integrated a dense trajectory for its class. Here
every step of every class is a generator that yields the shots it needs next (starts θ(t₀), θ̇(t₀) and
lane groups, :func:`core._lanes.shoot_starts`) and is sent their results; :func:`_lockstep` runs all
generators of a round in one compiled call per integrator tolerance, whatever their class, start or
step. Lanes are independent, so each class computes exactly what it would alone (``optimize_start``
of one class and ``optimize_classes`` of many agree bit for bit).

What changed against the step-by-step path (same s grid and halving, same acceptance rules, same solutions):

* The corrector's dδ/dμ and dδ/ds come from follower lanes taking their lead's steps (derivatives of the
  discrete map, :mod:`core._lanes`) instead of separately adaptive shots μ ± h.
* The predictor is the cubic Hermite extrapolation through the last two points (values and tangents
  dμ/ds = −δ_s/δ_μ); its bracket is one lane group (lead at the guess, :data:`BRACKET` followers at
  Chebyshev points of the predictor's uncertainty), widened ×:data:`WIDEN` when it shows no sign change.
* Look-ahead: while a point's Newton group is shot, the next point's bracket, predicted from the iterate
  being shot, rides in the same call; it is used when that iterate is accepted.
* A continuation point's class is the winding of (θ₃, θ₂) around the hole summed over the accepted
  DOP853 steps of the shot that closed it (computed in the kernel), which equals
  :func:`core._homotopy.homotopy_class` whenever every increment is below its
  :data:`core._homotopy.MAX_INCREMENT`; otherwise (or for a loop that does not close) homotopy_class
  itself is called.
* The direct periodic solve takes its 6×2 Jacobian from one lane group (lead, s + h_s, μ + h_μ) per
  iterate: one compiled call per iteration; the Jacobian at the solution, for the return map, is
  central (four followers). Tightened tolerances are rounded down to a quarter-decade ladder
  (:func:`_rung`), so that mirror classes, whose errors are nearly equal, share calls.
* The chosen optimum is solved to the goal its largest Floquet multiplier asks before its first
  five-period closure (:func:`_over_periods`), and that closure is five chained one-period shots
  (each period starting from the last period's end state), not one dense trajectory.

A class that fails in this path where the step-by-step path would also fail (a seed that does not
close, a step that cannot be halved further, no minimum) is handed to
:func:`core._optimum.optimize_scanned`, so every message stays that path's.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Generator, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ._common import TWO_PI, wrap_angle
from ._continuation import BRACKET_WIDTH, MAX_HALVINGS, MAX_NEWTON, Continuation, ContinuationPoint, branch_jump
from ._errors import RedundancyError, require
from ._fiber import fiber_coordinate
from ._homotopy import CLOSED_TOLERANCE, MAX_INCREMENT, HomotopyClass, class_support, homotopy_class
from ._lanes import FiberMath, FiberStarts, StartShots, shoot_starts
from ._optimum import (
    CLOSURE_GOAL,
    CLOSURE_RETRIES,
    CURVATURE_STEP,
    PERIODS,
    SCAN_STEPS,
    SEARCH_TOL,
    TIE,
    FiberMinimum,
    FiberPoint,
    PeriodicOptimum,
    _seeds,
    closure_goal,
    is_new_minimum,
    optimize_scanned,
    wrap_s,
)
from ._periodic import GOAL, MAX_ITERATIONS, MAX_TIGHTENINGS, PeriodicSolve
from ._problem import Problem
from ._shoot import Shot
from ._solution import PeriodicSolution
from ._tolerance import (
    ESTIMATE_FLOOR,
    ESTIMATE_RATIO,
    ESTIMATE_SAFETY,
    TIGHTEST_TOL,
    accepted,
    floor_of,
    model,
)

if TYPE_CHECKING:
    from ._catalog import Catalog

FloatArray = NDArray[np.float64]

H_MU = 1e-7
"""Follower offset in μ (times 1 + |μ|) for dδ/dμ and ∂F/∂μ (a difference of the discrete map: no step noise)."""
H_S = 1e-7
"""Follower offset in s for ∂F/∂s."""
BRACKET = 10
"""Followers of a corrector's bracket group (Chebyshev points across the predictor's uncertainty, around the lead)."""
WIDEN = 4.0
"""Factor on the bracket's half-width when it shows no sign change."""
WIDENINGS = 2
"""Widenings of a bracket before Newton starts from the guess."""
H_CENTRAL = 1e-5
"""Offsets (in s; in μ times 1 + |μ|) of the central-difference Jacobian at a solution (for its return map)."""


@dataclasses.dataclass(frozen=True)
class _Request:
    """Shots one generator asks for: starts, lane groups (local lead indices) and the integrator tolerance."""

    tau: float
    theta0: FloatArray
    theta_dot0: FloatArray
    lead: NDArray[np.int64]


class _Fallback(Exception):
    """A class leaves this path for the class-by-class one (the reason is for debugging only)."""


_Gen = Generator[list[_Request], list[StartShots], object]


def _req(tau: float, starts: FiberStarts, mus: FloatArray, rows: Sequence[int] | None = None, groups: int = 0) -> _Request:
    """Shots of μ values from the starts' rows (``rows``: which start row per μ; ``groups`` > 0: all in groups of
    that size, each led by its first)."""
    n = len(mus)
    idx = _ARANGE[:n] if rows is None else np.asarray(rows)
    th = starts.theta0[idx]
    vel = starts.particular[idx] - np.asarray(mus, dtype=float)[:, None] * starts.Z[idx]
    if groups <= 0:
        lead = _ARANGE[:n]
    elif groups == n:
        lead = _ZEROS[:n]
    else:
        lead = (_ARANGE[:n] // groups) * groups
    return _Request(float(tau), th, vel, lead)


_ARANGE = np.arange(64, dtype=np.int64)
_ZEROS = np.zeros(64, dtype=np.int64)


_FIELDS = tuple(f.name for f in dataclasses.fields(StartShots))


def _take(shots: StartShots, part: slice) -> StartShots:
    """The rows ``part`` of a batch (built without the frozen dataclass's per-field __init__)."""
    out = object.__new__(StartShots)
    source = shots.__dict__
    out.__dict__.update({name: source[name][part] for name in _FIELDS})
    return out


def _lockstep(problem: Problem, gens: dict[int, _Gen]) -> dict[int, object]:
    """Run the generators together: each round, every request of one tolerance goes into one compiled call.

    A generator's outcome (its return value, or the :class:`_Fallback` it raised) is stored by key.
    """
    together = _together(gens, keep_fallbacks=True)
    problems: dict[float, Problem] = {}
    try:
        requests = next(together)
        while True:
            requests = together.send(_answer(problem, requests, problems))
    except StopIteration as done:
        return done.value  # type: ignore[no-any-return]


def _answer(problem: Problem, requests: list[_Request], problems: dict[float, Problem]) -> list[StartShots]:
    """The shots of ``requests``, in order: one compiled call per integrator tolerance (``problems`` caches
    the problem at each tolerance)."""
    answers: list[StartShots | None] = [None] * len(requests)
    for tau in sorted({r.tau for r in requests}):
        items = [(i, r) for i, r in enumerate(requests) if r.tau == tau]
        at = problems.get(tau)
        if at is None:
            at = problems[tau] = problem if tau == problem.integrator_tol else problem.with_integrator_tol(tau)
        if len(items) == 1:
            i, r = items[0]
            answers[i] = shoot_starts(at, r.theta0, r.theta_dot0, r.lead)
            continue
        offsets = [0]
        for _, r in items:
            offsets.append(offsets[-1] + len(r.lead))
        shots = shoot_starts(
            at,
            np.concatenate([r.theta0 for _, r in items]),
            np.concatenate([r.theta_dot0 for _, r in items]),
            np.concatenate([r.lead + offsets[j] for j, (_, r) in enumerate(items)]),
        )
        for j, (i, _) in enumerate(items):
            answers[i] = _take(shots, slice(offsets[j], offsets[j + 1]))
    return answers  # type: ignore[return-value]


_FIBERS: dict[tuple[int, int], tuple[object, object, FiberMath]] = {}
"""FiberMath by (id of the task, id of the arm); both are kept so that their ids stay their own."""


def _fiber(problem: Problem) -> FiberMath:
    key = (id(problem.task), id(problem.arm))
    known = _FIBERS.get(key)
    if known is None or known[0] is not problem.task or known[1] is not problem.arm:
        if len(_FIBERS) > 64:
            _FIBERS.clear()
        known = _FIBERS[key] = (problem.task, problem.arm, FiberMath(problem))
    return known[2]


_STARTS: dict[tuple[int, tuple[float, ...]], FiberStarts] = {}
"""Recent :func:`fiber_starts` by (id of the FiberMath, s): the scan asks for each start several times."""


def fiber_starts(problem: Problem, s: FloatArray) -> FiberStarts:
    """θ₀(s), J⁺ẋ(t₀), Z at the fiber coordinates s (:class:`core._lanes.FiberMath`; the same values every call)."""
    fm = _fiber(problem)
    values = tuple(np.atleast_1d(s).tolist())
    key = (id(fm), values)
    known = _STARTS.get(key)
    if known is None:
        if len(_STARTS) > 256:
            _STARTS.clear()
        known = _STARTS[key] = fm.starts(values)
    return known


def _offsets(problem: Problem, s: FloatArray, shots: StartShots) -> FloatArray:
    """δ = wrap(s₁ − s) of each shot (θ(t₁) on the start fiber), shape (N,); s: one value per shot."""
    return _fiber(problem).offsets(shots.theta1, s)


def _klass(
    problem: Problem, supported: bool, starts: FiberStarts, row: int, mu: float, shot: StartShots, E: float
) -> HomotopyClass:
    """The class of the closed shot ``shot`` (row 0) from its winding, or from homotopy_class where that is not exact."""
    turns = float(shot.turns[0])
    value = round(turns) if math.isfinite(turns) else None
    if (
        supported
        and value is not None
        and float(shot.largest_turn[0]) < MAX_INCREMENT
        and E <= CLOSED_TOLERANCE
        and abs(turns - value) <= 0.25
    ):
        return HomotopyClass(value=int(value), reason=None, winding=turns, E=E, samples=int(shot.steps[0]))
    at = problem.with_start(starts.theta0[row])
    return homotopy_class(at, mu)


def _tangent(problem: Problem, s: float, h: float = 1e-5) -> FloatArray:
    """dθ₀/ds (as :func:`core._continuation.fiber_tangent`)."""
    return _fiber(problem).tangent(s, h)


# ---------------------------------------------------------------------------------------------- the scan


_X = np.concatenate([[0.0], np.cos(np.pi * (np.arange(BRACKET) + 0.5) / BRACKET)[::-1]])
"""The bracket's nodes on [−1, 1]: the lead (0) and BRACKET Chebyshev points."""
_V_INV = np.linalg.inv(np.polynomial.chebyshev.chebvander(_X, BRACKET))
"""Chebyshev coefficients of the interpolant from the values at :data:`_X`."""
_BRACKET_ROWS = np.array([0] * (BRACKET + 1) + [1])


_DER = np.stack([np.polynomial.chebyshev.chebder(np.eye(BRACKET + 1)[i]) for i in range(BRACKET + 1)], axis=1)
"""Chebyshev coefficients of the derivative of each basis polynomial: chebder(c) = _DER @ c."""
_COMPANION = np.polynomial.chebyshev.chebcompanion(np.eye(BRACKET + 1)[BRACKET])
"""The companion matrix of T_BRACKET; that of c is this with its last column shifted (numpy's chebcompanion)."""
_COMPANION_SCALE = np.array([1.0] + [math.sqrt(0.5)] * (BRACKET - 1))
_COMPANION_SCALE = 0.5 * _COMPANION_SCALE / _COMPANION_SCALE[-1]


def _cheb_roots(coef: FloatArray) -> NDArray[np.complex128]:
    """np.polynomial.chebyshev.chebroots of a degree-BRACKET series, without its argument checks."""
    mat = _COMPANION.copy()
    mat[:, -1] -= (coef[:-1] / coef[-1]) * _COMPANION_SCALE
    return np.linalg.eigvals(mat)


def _cheb_value(coef: Sequence[float], x: float) -> float:
    """Σ c_k T_k(x) by Clenshaw's recurrence."""
    b1 = b2 = 0.0
    for c in reversed(coef[1:]):
        b1, b2 = 2.0 * x * b1 - b2 + c, b1
    return x * b1 - b2 + coef[0]


def _unwrap(values: FloatArray) -> FloatArray:
    """np.unwrap of a short sequence of angles (period 2π)."""
    out = values.tolist()
    shift = 0.0
    for i in range(1, len(out)):
        step = values[i] - values[i - 1]
        wrapped = (step + math.pi) % TWO_PI - math.pi
        if wrapped == -math.pi and step > 0:
            wrapped = math.pi
        if abs(step) >= math.pi:
            shift += wrapped - step
        out[i] = float(values[i]) + shift
    return np.array(out)


def _bracket(nodes: FloatArray, delta: FloatArray, mu: float, spread: float) -> tuple[float, FloatArray] | None:
    """The zero of the interpolant of δ through ``nodes`` (mu + spread·:data:`_X`) nearest ``mu`` within ``spread``
    and the interpolant's Chebyshev coefficients on [mu ± spread]; None without a sign change."""
    if not np.all(np.isfinite(delta)):
        return None
    delta = _unwrap(delta)
    if np.all(delta > 0.0) or np.all(delta < 0.0):
        return None
    coef = _V_INV @ delta
    roots = mu + spread * _cheb_roots(coef)
    real = roots[np.abs(roots.imag) < 1e-9 * (1.0 + spread)].real
    inside = real[np.abs(real - mu) <= spread]
    if inside.size == 0:
        return float(nodes[int(np.argmin(np.abs(delta)))]), coef
    return float(inside[int(np.argmin(np.abs(inside - mu)))]), coef


def _wrap(a: float) -> float:
    """A scalar angle into [−π, π) (core._common.wrap_angle)."""
    return (a + math.pi) % TWO_PI - math.pi


@dataclasses.dataclass
class _Progress:
    """What a corrector is shooting now, for the scan's look-ahead: μ of its Newton group and the latest tangent."""

    newton: bool = False
    mu: float = math.nan
    tangent: float = math.nan


def _with_ahead(problem: Problem, starts: FiberStarts, s: float) -> FiberStarts:
    """The starts at s (row 0 of ``starts``: the same arithmetic) and s + H_S (the s follower's)."""
    return fiber_starts(problem, np.array([float(starts.s[0]), s + H_S]))


_NEWTON_ROWS = np.array([0, 0, 1])


def _bracket_request(tau: float, both: FiberStarts, guess: float, spread: float) -> tuple[_Request, FloatArray]:
    """The bracket group: lead at the guess, followers at Chebyshev points of [guess ± spread], and one follower at
    (s + H_S, guess) for a tangent estimate. Returns the request and the μ nodes (lead first)."""
    nodes = guess + spread * _X
    mus = np.append(nodes, guess)
    return _req(tau, both, mus, rows=_BRACKET_ROWS, groups=len(mus)), nodes


def _corrector(
    problem: Problem,
    starts: FiberStarts,
    s: float,
    mu: float,
    tol: float,
    spread: float,
    progress: _Progress | None = None,
    prefetched: StartShots | None = None,
) -> _Gen:
    """Newton on δ(μ) at the start row 0 of ``starts`` (a bracket first if ``spread`` > 0), with
    :class:`core._continuation._Corrector`'s acceptance; dδ/dμ and dδ/ds from follower lanes.

    The bracket is one lane group: the lead at the guess, followers at Chebyshev points of
    [μ − spread, μ + spread]. δ of the lead's discrete map is smooth across the group, so the
    zero of the interpolant is accurate; without a sign change the bracket is widened
    (×:data:`WIDEN`, at most :data:`WIDENINGS` times) before Newton starts from the guess.
    ``prefetched``: the first bracket's shots, already taken (the scan's look-ahead).

    Returns (μ, E, dδ/dμ, iterations, accepted E, the shot at μ (one row), dμ/ds along the solutions);
    raises :class:`_Fallback`.
    """
    tau = problem.integrator_tol
    state = progress if progress is not None else _Progress()
    both = _with_ahead(problem, starts, s)
    extra = 0
    guess = mu
    for attempt in range(WIDENINGS + 1 if spread > 0.0 else 0):
        extra += 1
        req, nodes = _bracket_request(tau, both, guess, spread)
        if attempt == 0 and prefetched is not None:
            shots = prefetched
        else:
            state.newton = False
            (shots,) = yield [req]
        delta = _offsets(problem, np.array([s] * len(nodes) + [s + H_S]), shots)
        found = _bracket(nodes, delta[:-1], guess, spread)
        if found is not None:
            mu, coef = found
            if math.isfinite(delta[-1]):  # tangent at the root: dδ/ds at the guess over the interpolant's dδ/dμ
                d_mu = _cheb_value((_DER @ coef).tolist(), (mu - guess) / spread)
                d_s = _wrap(float(delta[-1] - delta[0])) / H_S
                state.tangent = -d_s * spread / d_mu if d_mu != 0.0 else math.nan
            break
        spread *= WIDEN
    slope = math.nan
    for k in range(1, MAX_NEWTON + 1):
        h = H_MU * (1.0 + abs(mu))
        state.newton, state.mu = True, mu
        (shots,) = yield [_req(tau, both, np.array([mu, mu + h, mu]), rows=_NEWTON_ROWS, groups=3)]
        delta = _offsets(problem, np.array([s, s, s + H_S]), shots)
        d0, d1, d2 = float(delta[0]), float(delta[1]), float(delta[2])
        if not (math.isfinite(d0) and math.isfinite(d1) and math.isfinite(d2)):
            raise _Fallback(f"a shot near μ = {mu:.9g} failed")
        slope = _wrap(d1 - d0) / h
        d_s = _wrap(d2 - d0) / H_S
        state.tangent = -d_s / slope if slope != 0.0 else math.nan
        closure = float(np.abs(shots.theta1[0] - starts.theta0[0]).sum())
        goal = accepted(problem, tol, float(shots.steps[0]), abs(slope), abs(mu))
        if closure < goal:
            return mu, closure, slope, k + extra, goal, _take(shots, slice(0, 1)), state.tangent
        if slope == 0.0 or not math.isfinite(slope):
            raise _Fallback(f"dδ/dμ = 0 at μ = {mu:.9g}")
        mu = mu - d0 / slope
    raise _Fallback("the corrector did not converge")


def _nodes(points: list[ContinuationPoint]) -> list[tuple[float, float]]:
    """(s, μ_f) of each point, as the predictor reads them."""
    return [(p.s, float(p.solution.mu[0])) for p in points]


def _predict(points: list[tuple[float, float]], tangents: list[float], s_new: float) -> tuple[float, float]:
    """(μ guess, bracket spread) at s_new: the cubic Hermite extrapolation through the last two points (values and
    tangents dμ/ds); the spread is BRACKET_WIDTH times its difference from the next lower order (the parabola
    through the last three points, or the tangent line)."""
    (here_s, here_mu), m1 = points[-1], tangents[-1]
    line = here_mu + m1 * (s_new - here_s)
    if len(points) == 1:
        return line, BRACKET_WIDTH * 0.5 * abs(line - here_mu) + 1e-6 * (1.0 + abs(line))
    (prev_s, prev_mu), m0 = points[-2], tangents[-2]
    h = here_s - prev_s
    x = (s_new - prev_s) / h
    h00, h10, h01, h11 = 2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x, -2 * x**3 + 3 * x**2, x**3 - x**2
    guess = h00 * prev_mu + h10 * h * m0 + h01 * here_mu + h11 * h * m1
    lower = line
    if len(points) >= 3:
        (s0, q0), (s1, q1), (s2, q2) = points[-3:]
        lower = (
            q0 * (s_new - s1) * (s_new - s2) / ((s0 - s1) * (s0 - s2))
            + q1 * (s_new - s0) * (s_new - s2) / ((s1 - s0) * (s1 - s2))
            + q2 * (s_new - s0) * (s_new - s1) / ((s2 - s0) * (s2 - s1))
        )
    return guess, BRACKET_WIDTH * abs(guess - lower) + 1e-6 * (1.0 + abs(guess))


@dataclasses.dataclass
class _Scan:
    """A class's scan: the path, and the accepted shot and start of every point."""

    continuation: Continuation
    shots: list[StartShots]
    starts: list[FiberStarts]


def _scan(problem: Problem, klass: int, seed: float, steps: int, tol: float, *, look_ahead: bool = True) -> _Gen:
    """The class followed once round the start fiber, s₀ → s₀ + 2π in ``steps`` equal steps, a failed step
    (corrector failure or another class) halved as in :func:`core._continuation.continue_class`; raises
    :class:`_Fallback` where that path would stop (a step of nominal/2^MAX_HALVINGS fails) or the seed fails.

    Look-ahead: while a point's Newton group is shot, the next point's bracket, predicted from the iterate being
    shot, rides in the same call; it is used if that iterate is accepted as the point (and the step is not halved).
    That saves a round per point but shoots a bracket per Newton iteration, of which one is used: worth it for
    one class alone, not for several in lockstep (their rounds overlap anyway; ``look_ahead=False``).
    """
    tic = time.perf_counter()
    supported = class_support(problem) is None
    s_start = fiber_coordinate(problem.arm, problem.task, problem.theta0)
    s_end = s_start + TWO_PI
    nominal = TWO_PI / steps
    h = nominal
    points: list[ContinuationPoint] = []
    shots_kept: list[StartShots] = []
    starts_kept: list[FiberStarts] = []
    times: list[float] = []
    tangents: list[float] = []
    used = 0
    M_const = None if problem.kinetic else problem.metric(problem.theta0)
    ahead: tuple[float, float, float, float, StartShots] | None = None  # (s, μ predicted from, guess, spread, shots)
    halvings = 0
    step_tic = time.perf_counter()
    while True:
        if points:
            remaining = s_end - points[-1].s
            if abs(remaining) <= 1e-12 * (1.0 + abs(s_end)):
                break
            h = min(h, remaining)
            s = points[-1].s + h
            if abs(s_end - s) <= 1e-12 * (1.0 + abs(s_end)):
                s = s_end
        else:
            s = s_start
        # the step after this one, if this one succeeds (for the look-ahead)
        h_next = min(nominal, 2.0 * h) if (halvings == 0 and h < nominal) else h
        next_s = s + min(h_next, s_end - s) if points else s + nominal
        following = points and abs(s_end - s) > 1e-12 * (1.0 + abs(s_end))
        if not points:
            following = True
        try:
            starts = fiber_starts(problem, np.array([float(s)]))
            if bool(starts.singular[0]):
                raise _Fallback(f"a singular start at s = {s:.6g}")
            prefetched = None
            if not points:
                guess, spread = seed, 0.0
            elif ahead is not None and ahead[0] == s and ahead[1] == float(points[-1].solution.mu[0]):
                guess, spread, prefetched = ahead[2], ahead[3], ahead[4]
            else:
                guess, spread = _predict(_nodes(points), tangents, float(s))
            ahead = None
            progress = _Progress()
            gen = _corrector(problem, starts, float(wrap_angle(s)), guess, tol, spread, progress, prefetched)
            next_starts = fiber_starts(problem, np.array([next_s])) if following and look_ahead else None
            next_both = None
            try:
                reqs = next(gen)
                while True:
                    spec = None
                    if (
                        next_starts is not None
                        and progress.newton
                        and math.isfinite(progress.tangent)
                        and not bool(next_starts.singular[0])
                    ):
                        # look ahead: the next point's bracket, predicted from the iterate being shot now
                        nodes = [*_nodes(points), (float(s), progress.mu)]
                        g, w = _predict(nodes, [*tangents, progress.tangent], next_s)
                        if next_both is None:
                            next_both = _with_ahead(problem, next_starts, float(wrap_angle(next_s)))
                        both = next_both
                        spec = (next_s, progress.mu, g, w, _bracket_request(problem.integrator_tol, both, g, w)[0])
                    answers = yield reqs if spec is None else [*reqs, spec[4]]
                    if spec is not None:
                        ahead = (spec[0], spec[1], spec[2], spec[3], answers[-1])
                        answers = answers[:-1]
                    reqs = gen.send(answers)
            except StopIteration as done:
                mu, E, slope, iterations, goal, shot, tangent_mu = done.value
            value = _klass(problem, supported, starts, 0, mu, shot, E)
            if value.value != klass:
                raise _Fallback(f"the corrector landed on class {value.value} instead of {klass} at s = {s:.6g}")
            theta0 = starts.theta0[0]
            mismatch = shot.theta_dot1[0] - shot.theta_dot0[0]
            tangent = _tangent(problem, float(s))
            M = problem.metric(theta0) if M_const is None else M_const
            point = ContinuationPoint(
                solution=PeriodicSolution(
                    mu=np.array([mu]),
                    theta0=theta0.copy(),
                    E=E,
                    r=float(shot.r[0]),
                    velocity_mismatch=float(np.linalg.norm(mismatch)),
                    min_singular_value=float(shot.min_singular_value[0]),
                    homotopy_class=value,
                ),
                s=float(s),
                mismatch_along_fiber=float(mismatch @ tangent) / float(np.linalg.norm(tangent)),
                dr_ds=float(mismatch @ M @ tangent),
                slope=slope,
                newton_iterations=iterations,
                accepted_E=goal,
                mu_slope=tangent_mu,
            )
            jump = branch_jump(points, point) if points else None
            if jump is not None:  # another solution of the class: a failed step, halved
                raise _Fallback(jump)
        except (_Fallback, RedundancyError) as why:
            ahead = None
            if not points:
                raise _Fallback(f"the seed does not close: {why}") from None
            halvings += 1
            if h <= nominal * 0.5**MAX_HALVINGS:
                raise _Fallback(f"no step down to {h:.3g} succeeds at s = {points[-1].s:.6g}: {why}") from None
            h *= 0.5
            continue
        used += 3 * iterations
        tangents.append(tangent_mu)
        points.append(point)
        shots_kept.append(shot)
        starts_kept.append(starts)
        if len(points) > 1:
            times.append(time.perf_counter() - step_tic)
        step_tic = time.perf_counter()
        h = h_next
        halvings = 0
    first, last = points[0], points[-1]
    continuation = Continuation(
        homotopy_class=klass,
        points=tuple(points),
        s_range=(s_start, s_start + TWO_PI),
        complete=True,
        closes=abs(float(last.solution.mu[0] - first.solution.mu[0])) < 1e-6 * (1.0 + abs(float(first.solution.mu[0]))),
        failure=None,
        shots=used,
        step_times=np.array(times),
        elapsed_s=time.perf_counter() - tic,
    )
    return _Scan(continuation, shots_kept, starts_kept)


# ------------------------------------------------------------------------------------ the direct periodic solve


@dataclasses.dataclass(frozen=True)
class _Solved:
    """A converged direct periodic solve (what :class:`core._periodic.PeriodicSolve` carries, and the shot)."""

    s: float
    mu: float
    tau: float
    theta0: FloatArray
    theta_dot0: FloatArray
    shot: StartShots
    jacobian: FloatArray
    E_error: float
    velocity_error: float
    r_error: float
    iterations: int


def _residuals(starts: FiberStarts, shots: StartShots) -> FloatArray:
    """F = (θ(t₁) − θ₀, θ̇(t₁) − θ̇₀) per row, shape (N, 6)."""
    return np.concatenate([shots.theta1 - shots.theta0, shots.theta_dot1 - shots.theta_dot0], axis=1)


def _group(tau: float, problem: Problem, s: float, mu: float) -> tuple[_Request, FiberStarts, float]:
    """The lane group (lead (s, μ), follower (s + H_S, μ), follower (s, μ + h_μ)) and h_μ."""
    h_mu = H_MU * (1.0 + abs(mu))
    starts = fiber_starts(problem, np.array([s, s + H_S]))
    return _req(tau, starts, np.array([mu, mu, mu + h_mu]), rows=[0, 1, 0], groups=3), starts, h_mu


def _jacobian(F: FloatArray, h_mu: float) -> FloatArray:
    """∂F/∂(s, μ) from a group's residuals (rows: lead, s follower, μ follower), shape (6, 2)."""
    return np.stack([(F[1] - F[0]) / H_S, (F[2] - F[0]) / h_mu], axis=1)


def _measures(F: FloatArray) -> tuple[float, float]:
    return float(np.abs(F[:3]).sum()), float(np.linalg.norm(F[3:]))


def _valid(problem: Problem, s: float) -> bool:
    try:
        starts = fiber_starts(problem, np.array([s]))
    except RedundancyError:
        return False
    return not bool(starts.singular[0])


def _newton(problem: Problem, tau: float, s: float, mu: float, goal: float) -> _Gen:
    """Gauss–Newton on F(s, μ) = 0 at tolerance τ with backtracking on ‖F‖ (:func:`core._periodic._newton`'s rule),
    each iterate one lane group. Returns (s, μ, iterations, the iterate's group shots, its starts)."""
    at = problem.with_integrator_tol(tau)
    req, starts, h_mu = _group(tau, problem, s, mu)
    (shots,) = yield [req]
    for k in range(1, MAX_ITERATIONS + 1):
        F_all = _residuals(starts, shots)
        if not np.all(np.isfinite(F_all)):
            raise _Fallback(f"a shot near (s, μ) = ({s:.9g}, {mu:.9g}) failed")
        F = F_all[0]
        D = _jacobian(F_all, h_mu)
        E, v = _measures(F)
        floor = floor_of(at, float(shots.steps[0]), float(np.linalg.norm(D, 2)), abs(mu))
        if max(E, v) < max(goal, floor):
            return s, mu, k, shots, starts
        step, *_ = np.linalg.lstsq(D, -F, rcond=None)
        norm0 = float(np.linalg.norm(F))
        factor = 1.0
        while True:
            s_try, mu_try = s + factor * float(step[0]), mu + factor * float(step[1])
            if _valid(problem, s_try):
                req, starts_try, h_try = _group(tau, problem, s_try, mu_try)
                (trial,) = yield [req]
                F_try = _residuals(starts_try, trial)
                if np.all(np.isfinite(F_try)) and float(np.linalg.norm(F_try[0])) < norm0:
                    s, mu, shots, starts, h_mu = s_try, mu_try, trial, starts_try, h_try
                    break
            factor *= 0.5
            if factor < 1e-6:
                if max(E, v) < 10.0 * max(goal, floor):
                    return s, mu, k, shots, starts  # at the noise floor
                raise _Fallback(f"no Gauss–Newton step decreases ‖F‖ at E = {E:.3g}, mismatch = {v:.3g}")
    raise _Fallback(f"no convergence in {MAX_ITERATIONS} iterations")


def _rung(tau: float) -> float:
    """τ rounded down to the ladder 10^(k/4) (not below TIGHTEST_TOL): a little tighter than the tolerance model
    asks, so that solves with nearly equal errors (mirror classes) share their compiled calls."""
    if not (math.isfinite(tau) and tau > 0.0):
        return tau
    return max(TIGHTEST_TOL, 10.0 ** (math.floor(4.0 * math.log10(tau) + 1e-9) / 4.0))


def _estimate_request(tau: float, starts: FiberStarts, mu: float) -> tuple[_Request, float]:
    """The comparison shot of :func:`core._tolerance.error_estimate` and the scale of the difference."""
    tight = max(TIGHTEST_TOL, tau * ESTIMATE_RATIO)
    if tight <= 0.01 * tau:
        return _req(tight, starts, np.array([mu]), rows=[0]), ESTIMATE_SAFETY
    return _req(100.0 * tau, starts, np.array([mu]), rows=[0]), ESTIMATE_SAFETY / 99.0


def _solve(problem: Problem, s: float, mu: float, goal: float, tau: float) -> _Gen:
    """:func:`core._periodic.solve_periodic` from (s, μ) at integrator tolerance τ, tightened while the error
    estimate exceeds ``goal``; ends with a central-difference Jacobian at the solution. Returns a :class:`_Solved`."""
    iterations = 0
    errors = (math.nan, math.nan, math.nan)
    for attempt in range(MAX_TIGHTENINGS + 1):
        s, mu, used, shots, starts = yield from _newton(problem, tau, s, mu, goal)
        iterations += used
        req, scale = _estimate_request(tau, starts, mu)
        (ref,) = yield [req]
        here = _take(shots, slice(0, 1))
        errors = (
            scale * float(np.abs(here.theta1[0] - ref.theta1[0]).sum()) + ESTIMATE_FLOOR,
            scale * float(np.linalg.norm(here.theta_dot1[0] - ref.theta_dot1[0])) + ESTIMATE_FLOOR,
            scale * float(abs(here.r[0] - ref.r[0])) + ESTIMATE_FLOOR * (1.0 + abs(float(here.r[0])) / 100.0),
        )
        error = max(errors[0], errors[1])
        if not math.isfinite(error):
            raise _Fallback("the error estimate failed")
        if error - ESTIMATE_FLOOR < goal or attempt == MAX_TIGHTENINGS:
            break
        tighter = _rung(model(problem.with_integrator_tol(tau)).tightened(goal, error))
        if not tighter < tau:
            break
        tau = tighter
    # the Jacobian at the solution, central differences along the lead's steps (for the return map)
    h_mu = H_CENTRAL * (1.0 + abs(mu))
    around = fiber_starts(problem, np.array([s, s + H_CENTRAL, s - H_CENTRAL]))
    (central,) = yield [_req(tau, around, np.array([mu, mu, mu, mu + h_mu, mu - h_mu]), rows=[0, 1, 2, 0, 0], groups=5)]
    F = _residuals(around, central)
    if not np.all(np.isfinite(F)):
        raise _Fallback("the shot at the solution failed")
    D = np.stack([(F[1] - F[2]) / (2 * H_CENTRAL), (F[3] - F[4]) / (2 * h_mu)], axis=1)
    return _Solved(
        s=float(s),
        mu=float(mu),
        tau=float(tau),
        theta0=around.theta0[0].copy(),
        theta_dot0=central.theta_dot0[0].copy(),
        shot=_take(central, slice(0, 1)),
        jacobian=D,
        E_error=errors[0],
        velocity_error=errors[1],
        r_error=errors[2],
        iterations=iterations,
    )


def _fixed_start(problem: Problem, s: float, mu: float, tol: float) -> _Gen:
    """The periodic solution from the fixed start θ₀(s), Newton on δ(μ) from ``mu``; returns (μ, E, shot, starts)."""
    if not _valid(problem, s):
        raise _Fallback(f"no valid start at s = {s:.6g}")
    starts = fiber_starts(problem, np.array([s]))
    mu, E, _, _, _, shot, _ = yield from _corrector(problem, starts, float(wrap_angle(s)), mu, tol, 0.0)
    return mu, E, shot, starts


# ------------------------------------------------------------------------------------------------ the records


def _fiber_point(
    problem: Problem,
    s: float,
    mu: float,
    theta0: FloatArray,
    shot: StartShots,
    tau: float,
    errors: tuple[float, float, float] | None = None,
) -> FiberPoint:
    """The :class:`FiberPoint` of a shot (row 0) from θ₀(s)."""
    at = problem.with_start(theta0).with_integrator_tol(tau)
    theta_dot0 = shot.theta_dot0[0]
    mismatch = shot.theta_dot1[0] - theta_dot0
    e = shot.theta1[0] - theta0
    M = at.metric(theta0)
    E_err, v_err, r_err = (math.nan, math.nan, math.nan) if errors is None else errors
    return FiberPoint(
        solution=PeriodicSolution(
            mu=np.array([mu]),
            theta0=theta0.copy(),
            E=float(np.abs(e).sum()),
            r=float(shot.r[0]),
            velocity_mismatch=float(np.linalg.norm(mismatch)),
            min_singular_value=float(shot.min_singular_value[0]),
        ),
        s=wrap_s(s),
        mismatch_along_z=float(at.Z[:, 0] @ mismatch),
        dr_ds=float((M @ mismatch) @ _tangent(problem, s, 1e-6)),
        theta_dot0=theta_dot0.copy(),
        E_error=E_err,
        velocity_error=v_err,
        r_error=r_err,
        integrator_tol=tau,
        problem=at,
    )


def _solved_point(problem: Problem, solved: _Solved) -> FiberPoint:
    return _fiber_point(
        problem,
        solved.s,
        solved.mu,
        solved.theta0,
        solved.shot,
        solved.tau,
        (solved.E_error, solved.velocity_error, solved.r_error),
    )


def _refine(problem: Problem, klass: int, seed: tuple[float, float], supported: bool) -> _Gen:
    """:func:`core._optimum._refine` in lockstep: (FiberMinimum, the solve) or the reason there is none; a solve
    that does not converge or leaves the class raises :class:`_Fallback` (that path first finds the stationary point
    along the branch, :func:`core._optimum._bracketed`)."""
    try:
        solved = yield from _solve(problem, seed[0], seed[1], GOAL, problem.integrator_tol)
    except _Fallback as why:  # the step-by-step path looks for the stationary point along the branch first
        raise _Fallback(f"the periodic solve from s = {wrap_s(seed[0]):.6g} did not converge: {why}") from None
    starts = fiber_starts(problem, np.array([solved.s]))
    E = float(np.abs(solved.shot.theta1[0] - solved.theta0).sum())
    value = _klass(problem.with_integrator_tol(solved.tau), supported, starts, 0, solved.mu, solved.shot, E).value
    if value != klass:
        raise _Fallback(f"the periodic solve from s = {wrap_s(seed[0]):.6g} landed on class {value}, not {klass}")
    star = _solved_point(problem, solved)
    h = CURVATURE_STEP
    D = solved.jacobian
    d_s, d_mu = D[:3, 0], D[:3, 1]
    slope = -float(d_mu @ d_s) / float(d_mu @ d_mu) if float(d_mu @ d_mu) > 0 else 0.0
    slope = slope if math.isfinite(slope) else 0.0
    at = problem.with_integrator_tol(solved.tau)
    sides = {}
    gens = {
        +1: _fixed_start(at, solved.s + h, solved.mu + h * slope, SEARCH_TOL),
        -1: _fixed_start(at, solved.s - h, solved.mu - h * slope, SEARCH_TOL),
    }
    try:
        sides = yield from _together(gens)
    except _Fallback:
        return f"r(s) could not be evaluated beside s = {star.s:.6g}"
    ahead = _fiber_point(at, solved.s + h, sides[+1][0], sides[+1][3].theta0[0], sides[+1][2], solved.tau)
    behind = _fiber_point(at, solved.s - h, sides[-1][0], sides[-1][3].theta0[0], sides[-1][2], solved.tau)
    curvature = (ahead.dr_ds - behind.dr_ds) / (2 * h)
    if not curvature > 0:
        return f"the stationary point at s = {star.s:.6g} is not a minimum (d²r/ds² = {curvature:.3g})"
    second = ahead.solution.r - 2 * star.solution.r + behind.solution.r
    vertex = solved.s + h * (behind.solution.r - ahead.solution.r) / (2 * second) if second > 0 else solved.s
    return FiberMinimum(point=star, s_brent=wrap_s(vertex), s_from_mismatch=star.s, curvature=float(curvature)), solved


def _together(
    gens: dict[int, _Gen], *, keep_fallbacks: bool = False
) -> Generator[list[_Request], list[StartShots], dict[int, object]]:
    """Run several generators as one: their requests concatenated each round; returns their outcomes by key.

    A :class:`_Fallback` one of them raises is raised on, or with ``keep_fallbacks`` stored as its outcome.
    """
    out: dict[int, object] = {}
    pending: dict[int, list[_Request]] = {}

    def advance(key: int, answer: list[StartShots] | None) -> None:
        try:
            pending[key] = next(gens[key]) if answer is None else gens[key].send(answer)
        except StopIteration as done:
            out[key] = done.value
        except _Fallback as why:
            if not keep_fallbacks:
                raise
            out[key] = why

    for key in gens:
        advance(key, None)
    while pending:
        keys = list(pending)
        asked = {k: pending.pop(k) for k in keys}
        answers = yield [r for k in keys for r in asked[k]]
        offset = 0
        for key in keys:
            size = len(asked[key])
            advance(key, answers[offset : offset + size])
            offset += size
    return out


def _closure(point: FiberPoint) -> _Gen:
    """(‖θ(k t₁) − θ₀‖, ‖θ̇(k t₁) − θ̇₀‖), k = 1..PERIODS: PERIODS chained one-period shots at the point's tolerance."""
    theta0 = point.solution.theta0
    theta, theta_dot = theta0.copy(), point.theta_dot0.copy()
    closure = np.full(PERIODS, np.nan)
    velocity = np.full(PERIODS, np.nan)
    for k in range(PERIODS):
        (shot,) = yield [_Request(point.integrator_tol, theta[None, :], theta_dot[None, :], np.zeros(1, dtype=np.int64))]
        if not bool(shot.ok[0]):
            break
        theta, theta_dot = shot.theta1[0].copy(), shot.theta_dot1[0].copy()
        closure[k] = float(np.linalg.norm(theta - theta0))
        velocity[k] = float(np.linalg.norm(theta_dot - point.theta_dot0))
    return closure, velocity


def _return_map(problem: Problem, s: float, mu: float, jacobian: FloatArray) -> FloatArray:
    """:func:`core._periodic.return_map` (DP = I + T⁺ ∂F/∂(s, μ)) with T = ∂X/∂(s, μ) of X(s, μ) = (θ₀(s), θ̇₀(s, μ))
    from :class:`core._lanes.FiberMath`: central differences in s (step H_CENTRAL), ∂X/∂μ = (0, −Z) exactly."""
    around = fiber_starts(problem, np.array([s + H_CENTRAL, s - H_CENTRAL, s]))
    X = np.concatenate([around.theta0, around.theta_dot0(np.full(3, mu))], axis=1)
    T = np.stack([(X[0] - X[1]) / (2 * H_CENTRAL), np.concatenate([np.zeros(3), -around.Z[2]])], axis=1)
    return np.eye(2) + np.linalg.lstsq(T, jacobian, rcond=None)[0]


def _over_periods(problem: Problem, best: FiberMinimum, solved: _Solved) -> _Gen:
    """:func:`core._optimum._periodic_over_periods` in lockstep: returns (minimum, closure, velocity closure, solve).

    Before the first closure the optimum is solved once to the goal its largest Floquet multiplier asks
    (0.2·CLOSURE_GOAL/|λ_max|^(PERIODS−1), from the solve's own Jacobian: :func:`core._periodic.return_map`),
    where that is tighter than GOAL; the closure then decides on further re-solves as before.
    """
    goal = GOAL
    if best.point.problem is not None:
        reduced = _return_map(problem, solved.s, solved.mu, solved.jacobian)
        growth = float(np.max(np.abs(np.linalg.eigvals(reduced)))) ** (PERIODS - 1)
        wanted = max(1e-14, 0.2 * CLOSURE_GOAL / growth) if math.isfinite(growth) else GOAL
        if wanted < goal:
            # start at the tolerance the solve's own error estimate says the goal needs (error ∝ τ)
            error = max(solved.E_error, solved.velocity_error)
            tau = min(solved.tau, _rung(model(problem.with_integrator_tol(solved.tau)).tightened(wanted, error)))
            try:
                again = yield from _solve(problem, solved.s, solved.mu, wanted, tau)
                point = _solved_point(problem, again)
                best, solved, goal = dataclasses.replace(best, point=point, s_from_mismatch=point.s), again, wanted
            except _Fallback:
                pass
    closure, velocity = yield from _closure(best.point)
    for _ in range(CLOSURE_RETRIES):
        next_goal = closure_goal(closure, velocity, goal)
        if next_goal is None:
            break
        goal, worst = next_goal, max(float(closure[-1]), float(velocity[-1]))
        try:
            again = yield from _solve(problem, solved.s, solved.mu, goal, solved.tau)
        except _Fallback:
            break
        point = _solved_point(problem, again)
        new_closure, new_velocity = yield from _closure(point)
        if not max(new_closure[-1], new_velocity[-1]) < worst:
            break
        best = dataclasses.replace(best, point=point, s_from_mismatch=point.s)
        closure, velocity, solved = new_closure, new_velocity, again
    return best, closure, velocity, solved


def _optimum(problem: Problem, klass: int, seed: float, steps: int, *, look_ahead: bool = True) -> _Gen:
    """Steps (1)–(4) of optimize_start for one class; returns a :class:`PeriodicOptimum` (its elapsed_s unset)."""
    supported = class_support(problem) is None
    scan = yield from _scan(problem, klass, seed, steps, SEARCH_TOL, look_ahead=look_ahead)
    first = scan.continuation.points[0]
    mu_first = float(first.solution.mu[0])
    given = _fiber_point(problem, first.s, mu_first, scan.starts[0].theta0[0], scan.shots[0], problem.integrator_tol)
    seeds = _seeds(scan.continuation)
    found = yield from _together({i: _refine(problem, klass, seed, supported) for i, seed in enumerate(seeds)})
    minima: list[FiberMinimum] = []
    solves: list[_Solved] = []
    notes: list[str] = []
    for i in range(len(seeds)):
        result = found[i]
        if isinstance(result, str):
            notes.append(result)
            continue
        minimum, solved = result  # type: ignore[misc]
        if is_new_minimum(minimum, minima):
            minima.append(minimum)
            solves.append(solved)
    if not minima:
        raise _Fallback("no minimum")
    r_best = min(m.point.solution.r for m in minima)
    tied = [i for i, m in enumerate(minima) if m.point.solution.r <= r_best + TIE * abs(r_best)]
    chosen = min(tied, key=lambda i: abs(math.remainder(minima[i].point.s - given.s, TWO_PI)))
    best, closure, velocity, solved = yield from _over_periods(problem, minima[chosen], solves[chosen])
    minima[chosen] = best
    star = best.point.problem if best.point.problem is not None else problem.with_start(best.point.solution.theta0)
    starts = fiber_starts(problem, np.array([solved.s]))
    closed = float(np.abs(solved.shot.theta1[0] - solved.theta0).sum())
    label = _klass(star, supported, starts, 0, solved.mu, solved.shot, closed)
    return PeriodicOptimum(
        homotopy_class=label,
        optimum=best,
        minima=tuple(sorted(minima, key=lambda m: m.point.solution.r)),
        given=given,
        continuation=scan.continuation,
        closure_errors=closure,
        velocity_closure_errors=velocity,
        elapsed_s=math.nan,
        notes=tuple(notes),
        return_map=_return_map(problem, solved.s, solved.mu, solved.jacobian),
    )


def optimize_fast(
    problem: Problem,
    classes: Sequence[int],
    *,
    steps: int = SCAN_STEPS,
    listing: Catalog | None = None,
    progress: Callable[[float], None] | None = None,
    failed: dict[int, str] | None = None,
) -> dict[int, PeriodicOptimum]:
    """The periodic optimum of every class of ``classes`` (module docstring), by class in the order asked.

    ``failed``: where given, a class that has no optimum on its fallback path is recorded there (class → why) and
    left out, instead of raising.

    Raises:
        RedundancyError: As :func:`core._optimum_classes.optimize_start` (from its path, for a class that falls back).
    """
    tic = time.perf_counter()
    require(problem.arm.n == 3, f"optimising the start along its fiber needs 3 links, got {problem.arm.n}")
    wanted = [int(k) for k in classes]
    require(all(int(k) == k for k in classes), f"homotopy classes must be integers, got {list(classes)}")
    require(len(set(wanted)) == len(wanted), f"each class once, got {wanted}")
    require(int(steps) == steps and steps >= 1, f"steps must be a positive integer, got {steps}")
    from ._continuation import seed_solution

    if listing is None:
        from ._catalog import catalog

        m = problem.manipulability
        listing = catalog(problem, mu_min=-m, mu_max=m, tol=SEARCH_TOL)
    seeds = {k: seed_solution(problem, klass=k, tol=SEARCH_TOL, listing=listing)[0] for k in wanted}
    alone = len(wanted) == 1  # the scan's look-ahead pays for one class only (_scan)
    results = _lockstep(problem, {k: _optimum(problem, k, seeds[k], int(steps), look_ahead=alone) for k in wanted})
    if progress is not None:
        progress(0.9)
    share = (time.perf_counter() - tic) / max(1, len(wanted))
    out: dict[int, PeriodicOptimum] = {}
    for k in wanted:
        result = results[k]
        if isinstance(result, PeriodicOptimum):
            out[k] = dataclasses.replace(result, elapsed_s=share)
        else:
            try:
                out[k] = optimize_scanned(problem, k, steps=int(steps), listing=listing)
            except RedundancyError as exc:
                if failed is None:
                    raise
                failed[k] = str(exc)
    if progress is not None:
        progress(1.0)
    return out


def _counting(gen: _Gen, box: list[int]) -> _Gen:
    """``gen``, adding the lanes of its requests to box[0]."""
    try:
        reqs = next(gen)
        while True:
            box[0] += sum(len(r.lead) for r in reqs)
            answers = yield reqs
            reqs = gen.send(answers)
    except StopIteration as done:
        return done.value


def solve_by_lanes(problem: Problem, s: float, mu: float, *, goal: float = GOAL) -> PeriodicSolve | None:
    """:func:`core._periodic.solve_periodic` with its derivatives from follower lanes (:func:`_solve`); None where
    that path fails (a shot fails, no step decreases ‖F‖, no convergence), so the caller can fall back."""
    box = [0]
    out = _lockstep(problem, {0: _counting(_solve(problem, float(s), float(mu), float(goal), problem.integrator_tol), box)})[0]
    if not isinstance(out, _Solved):
        return None
    here = problem.with_start(out.theta0).with_integrator_tol(out.tau)
    row = out.shot
    mu_vec = np.array([out.mu])
    e = row.theta1[0] - out.theta0
    shot = Shot(
        solution=PeriodicSolution(
            mu=mu_vec,
            theta0=out.theta0.copy(),
            E=float(np.abs(e).sum()),
            r=float(row.r[0]),
            velocity_mismatch=float(np.linalg.norm(row.theta_dot1[0] - row.theta_dot0[0])),
            min_singular_value=float(row.min_singular_value[0]),
            status=int(row.status[0]),
        ),
        theta_dot0=row.theta_dot0[0].copy(),
        theta1=row.theta1[0].copy(),
        theta_dot1=row.theta_dot1[0].copy(),
        e=e,
        steps=int(row.steps[0]),
    )
    message = (
        f"E = {shot.solution.E:.3g} ± {out.E_error:.2g}, velocity mismatch = {shot.solution.velocity_mismatch:.3g} ± "
        f"{out.velocity_error:.2g} after {out.iterations} iterations (integrator tol {out.tau:.2g}; derivatives "
        "from follower lanes)"
    )
    return PeriodicSolve(
        converged=shot.solution.ok,
        s=out.s,
        problem=here,
        shot=shot,
        iterations=out.iterations,
        shots=box[0],
        E_error=out.E_error,
        velocity_error=out.velocity_error,
        r_error=out.r_error,
        jacobian=out.jacobian,
        message=message,
    )
