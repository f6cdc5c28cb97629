"""Catalog: every periodic solution of a start configuration with μ in a range.

The quantity that cannot miss a root. Sign changes of one component of
e = θ(t₁) − θ(t₀) (eq. 20) can miss roots, and E = Σ|eᵢ| (Fig. 2) touches zero
without changing sign. Instead the catalog follows the lifted quantity λ(μ) of
:mod:`core._homotopy`: the end point θ(t₁) always lies on the start fiber, at the
offset δ(μ) = wrap(s₁ − s₀) from θ(t₀) in the fiber coordinate; unwrapping δ across
the μ samples and anchoring it with the winding of one trajectory per run gives

    λ(μ) = k(μ) + δ(μ)/2π   (in turns, continuous in μ),

and the periodic solutions of class K are *exactly* the points where λ = K. So

1. shoot a grid of μ with the compiled batch shooter;
2. bisect every interval where δ jumps by more than :data:`MAX_DELTA_STEP` (so the
   unwrapping is unambiguous) and the edges of failed samples (which split the
   range into runs and are reported as gaps); a sample whose motion comes within
   :data:`SINGULAR_MARGIN` of a singularity counts as failed (solutions accumulate
   where a motion passes through one, so a search there would not end);
3. in each run, find every crossing of every integer level between consecutive
   samples, and look between samples at every local extremum of λ that comes
   close to a level without crossing it (a pair of roots closer than the spacing);
4. refine all brackets together (each round one batch shot of the midpoint and the
   regula-falsi point ± a small τ per bracket, keeping the smallest sub-interval with
   a sign change: safeguarded like bisection, superlinear like the secant method)
   to round-off in μ; polish with Gauss–Newton (``search(method="newton")``) only
   where E is still above ``tol``;
5. label each root with :func:`core._homotopy.homotopy_class` (an independent
   trajectory winding) and check it equals the level K.

Traps of the paper's iteration (eq. 22) are the zeros of g(μ) = Zᵀe(μ) with e ≠ 0
(section 3 after eq. 23): found the same way, from sign changes of g.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar

from ._catalog_nd import CatalogND, catalog_nd
from ._common import TWO_PI, wrap_angle
from ._errors import STATUS_OK, failure_reason, require
from ._homotopy import (
    CLOSED_TOLERANCE,
    StartFiber,
    class_support,
    fiber_offsets,
    homotopy_class,
    lifted_turns,
    start_fiber,
)
from ._problem import Problem
from ._search import search
from ._shoot import CHUNK, Cancelled, Shots, shoot_many, sweep_range
from ._shoot import concatenate as concatenate_shots
from ._solution import PeriodicSolution
from ._tolerance import ESTIMATE_FLOOR, REQUESTED_E, TIGHTEST_TOL, error_estimate, floor_of, model

FloatArray = NDArray[np.float64]

DEFAULT_SAMPLES = 801
"""μ samples of the initial grid (before the adaptive bisection)."""
MAX_DELTA_STEP = 0.5
"""Largest change (rad) of the fiber offset δ between neighbouring samples after bisection."""
TOUCH = 0.05
"""A local extremum of λ within this many turns of a level is examined for a hidden pair of roots."""
MAX_ROUNDS = 40
"""Bisection rounds of the grid."""
MAX_TIGHTENINGS = 3
"""Rounds of tightening the integrator for one root."""
GAP_RESOLUTION = 1e-6
"""Failed regions are located to this fraction of the range."""
POLISH_LIMIT = 1e-2
"""A refined crossing with E above this is not polished by Newton: the bracket closed on a jump of λ, not a root."""
SINGULAR_MARGIN = 1e-2
"""Samples whose motion comes closer to a singularity than σ_min(J) = SINGULAR_MARGIN·(l₁ + … + lₙ) are
not searched (a gap). Where a motion passes through a singular configuration at some μ*, θ(t₁) winds
faster and faster as μ → μ* and the periodic solutions accumulate there, each costlier than the last
(r → ∞) and slower to integrate; a catalog that followed them would not end."""
ROOT_TOLERANCE = REQUESTED_E
"""E = Σ|θ(t₁) − θ(t₀)| every catalogued solution reaches, true error included: a root whose estimated
integration error (:func:`core._tolerance.error_estimate`) would hide more is polished again with the
integrator tightened for it (:mod:`core._tolerance`)."""


@dataclasses.dataclass(frozen=True)
class Solution:
    """One periodic solution θ(t₁) = θ(t₀) of the catalog."""

    solution: PeriodicSolution
    """μ_f (shape (1,)), θ(t₀), E, r, the velocity mismatch (the paper says it vanishes; it does not), σ_min and
    the homotopy class (:func:`core._homotopy.homotopy_class`: its winding, or the reason it is undefined)."""
    level: int | None
    """Integer level of the lifted quantity λ where the root was found (equals the class when both exist)."""
    paper_attracting: bool
    """Whether the paper's iteration μ ← μ + σZᵀe (eq. 22) is drawn to μ_f for small σ (d(Zᵀe)/dμ < 0)."""
    lifted_slope: float
    """dλ/dμ at μ_f (turns per unit μ): how sharply the solution is isolated."""
    E_error: float = float("nan")
    """Estimated integration error of E (and of Σ|θ(t₁)|), from a shot at a much tighter tolerance."""
    r_error: float = float("nan")
    """Estimated integration error of r."""
    integrator_tol: float = float("nan")
    """rtol = atol of DOP853 for this solution's μ_f, E and r (tightened where the default could not deliver ``tol``)."""


@dataclasses.dataclass(frozen=True)
class Trap:
    """A point where the paper's iteration stops without a solution: Zᵀe = 0 but e ≠ 0."""

    mu: float
    """Where Zᵀe(μ) = 0."""
    E: float
    """Σ|eᵢ| there (> 0)."""
    attracting: bool
    """Whether eq. (22) with small σ converges to it (d(Zᵀe)/dμ < 0)."""


@dataclasses.dataclass(frozen=True)
class Gap:
    """A part of the range the catalog could not search."""

    mu_range: tuple[float, float]
    """Interval of μ with no usable samples (failed shots or an unresolvable jump of θ(t₁))."""
    reason: str
    """What happened there."""


@dataclasses.dataclass(frozen=True)
class Catalog:
    """All periodic solutions with μ in ``mu_range`` for one start configuration."""

    solutions: tuple[Solution, ...]
    """Every solution found, by increasing μ_f."""
    traps: tuple[Trap, ...]
    """Points of the range where the paper's iteration gets stuck (Zᵀe = 0, e ≠ 0)."""
    gaps: tuple[Gap, ...]
    """Sub-ranges that could not be searched (solutions there may be missing)."""
    mu_range: tuple[float, float]
    """The searched interval of μ."""
    mu: FloatArray
    """The final (bisected) μ grid, shape (N,)."""
    lifted: FloatArray
    """λ(μ) on the grid in turns, NaN at failed samples, shape (N,)."""
    E: FloatArray
    """E(μ) on the grid, shape (N,)."""
    r: FloatArray
    """r(μ) on the grid, shape (N,)."""
    class_reason: str | None
    """Why no homotopy classes could be computed (None if they were)."""
    warnings: tuple[str, ...]
    """Inconsistencies noticed on the way (e.g. a root whose class differs from its level)."""
    shots: int
    """Integrations used."""
    elapsed_s: float
    """Wall time of the whole catalog."""
    start: FloatArray | None = None
    """θ(t₀) of the catalogued problem, shape (3,)."""

    @property
    def classes(self) -> tuple[int, ...]:
        """The homotopy classes of the solutions, each once, increasing."""
        labels = [s.solution.homotopy_class for s in self.solutions]
        return tuple(sorted({hc.value for hc in labels if hc is not None and hc.value is not None}))

    def by_class(self, value: int) -> tuple[Solution, ...]:
        """The solutions of homotopy class ``value``."""
        return tuple(
            s for s in self.solutions if s.solution.homotopy_class is not None and s.solution.homotopy_class.value == value
        )


class _Grid:
    """The sampled μ grid: μ, θ(t₁)-derived quantities and status, kept sorted."""

    def __init__(self, problem: Problem, fiber: StartFiber) -> None:
        self.problem = problem
        self.fiber = fiber
        self.parts: list[Shots] = []
        self.mu = np.empty(0)
        self.delta = np.empty(0)
        self.g = np.empty(0)
        self.E = np.empty(0)
        self.r = np.empty(0)
        self.status = np.empty(0, dtype=np.int64)
        self.min_singular_value = np.empty(0)
        self.singular_floor = SINGULAR_MARGIN * float(np.sum(problem.arm.lengths))
        self.count = 0

    def add(self, mus: FloatArray, should_stop: Callable[[], bool] | None) -> None:
        for start in range(0, len(mus), CHUNK):
            if should_stop is not None and should_stop():
                raise Cancelled("catalog cancelled")
            shots = shoot_many(self.problem, mus[start : start + CHUNK])
            self.count += len(shots)
            self.parts.append(shots)
        self._merge()

    def _merge(self) -> None:
        shots = concatenate_shots(self.parts)
        self.parts = [shots]
        order = np.argsort(shots.mu[:, 0], kind="stable")
        mu = shots.mu[order, 0]
        self.mu = mu
        self.status = shots.status[order]
        self.min_singular_value = shots.min_singular_value[order]
        self.delta = fiber_offsets(self.problem, self.fiber, shots.theta1[order])
        self.g = (shots.e[order] @ self.problem.Z)[:, 0]
        self.E = shots.E[order]
        self.r = shots.r[order]

    @property
    def ok(self) -> NDArray[np.bool_]:
        return (self.status == STATUS_OK) & np.isfinite(self.delta) & ~self.singular

    @property
    def singular(self) -> NDArray[np.bool_]:
        """Samples whose motion comes within :data:`SINGULAR_MARGIN` of a singularity (not searched)."""
        return self.min_singular_value < self.singular_floor

    def reason(self, i: int) -> str:
        """Why sample ``i`` is not usable."""
        if self.status[i] == STATUS_OK and self.singular[i]:
            return (
                f"the motion passes within σ_min(J) < {self.singular_floor:.3g} of a singular configuration "
                "(periodic solutions accumulate there, ever costlier; not searched)"
            )
        return failure_reason(int(self.status[i])) or "non-finite end point"


@dataclasses.dataclass(frozen=True)
class _Bracket:
    """A sign change to refine: of λ − level (``level`` set) or of g = Zᵀe (``level`` None)."""

    a: float
    """Left end."""
    b: float
    """Right end."""
    level: int | None
    """Integer level of λ, or None for a zero of g."""
    ref_lambda: float
    """λ at a reference sample in the run (to lift δ of new shots)."""
    ref_delta: float
    """δ at that sample."""


class _Evaluator:
    """Evaluates the bracketed functions for many (bracket, μ) pairs in one batch shot."""

    def __init__(self, problem: Problem, fiber: StartFiber, grid: _Grid) -> None:
        self.problem = problem
        self.fiber = fiber
        self.grid = grid
        self.o = fiber.orientation or 1

    def __call__(self, brackets: list[_Bracket], owner: NDArray[np.int64], mus: FloatArray) -> FloatArray:
        shots = shoot_many(self.problem, mus[:, None])
        self.grid.count += len(shots)
        delta = fiber_offsets(self.problem, self.fiber, shots.theta1)
        g = (shots.e @ self.problem.Z)[:, 0]
        out = np.empty(mus.size)
        for k, (i, d) in enumerate(zip(owner, delta, strict=True)):
            br = brackets[int(i)]
            if br.level is None:
                out[k] = g[k]
            else:
                out[k] = br.ref_lambda + self.o * float(wrap_angle(d - br.ref_delta)) / TWO_PI - br.level
        out[~shots.ok] = np.nan
        return out


def _refine_roots(brackets: list[_Bracket], evaluate: _Evaluator, should_stop: Callable[[], bool] | None) -> FloatArray:
    """All brackets at once: each round shoots the midpoint and the regula-falsi point ± a small τ.

    The smallest sub-interval with a sign change is kept, so every round at least
    halves a bracket and, once the function is close to linear over it, shrinks it
    by ~10³ (a smooth root is reached to round-off in a handful of batch shots).
    Returns the roots (NaN where a bracket could not be kept, e.g. failed shots).
    """
    m = len(brackets)
    if m == 0:
        return np.empty(0)
    a = np.array([b.a for b in brackets])
    b = np.array([b.b for b in brackets])
    f = evaluate(brackets, np.concatenate([np.arange(m), np.arange(m)]), np.concatenate([a, b]))
    fa, fb = f[:m], f[m:]
    root = np.full(m, np.nan)
    root[fa == 0] = a[fa == 0]
    root[fb == 0] = b[fb == 0]
    active = np.isfinite(fa) & np.isfinite(fb) & (fa * fb < 0)
    for _ in range(60):
        xtol = 4.0 * np.finfo(float).eps * np.maximum(np.abs(a), np.abs(b)) + 1e-300
        active &= (b - a) > 2 * xtol
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        if should_stop is not None and should_stop():
            raise Cancelled("catalog cancelled")
        w = b[idx] - a[idx]
        secant = a[idx] - fa[idx] * w / (fb[idx] - fa[idx])
        tau = np.maximum(1e-3 * w, xtol[idx])
        cand = np.stack([0.5 * (a[idx] + b[idx]), secant - tau, secant, secant + tau], axis=1)
        cand = np.clip(cand, a[idx][:, None], b[idx][:, None])
        values = evaluate(brackets, np.repeat(idx, 4), cand.reshape(-1)).reshape(-1, 4)
        for row, i in enumerate(idx):
            xs = np.concatenate([[a[i]], cand[row], [b[i]]])
            fs = np.concatenate([[fa[i]], values[row], [fb[i]]])
            good = np.isfinite(fs)
            xs, fs = xs[good], fs[good]
            order = np.argsort(xs, kind="stable")
            xs, fs = xs[order], fs[order]
            zero = np.flatnonzero(fs == 0)
            if zero.size:
                root[i], active[i] = xs[zero[0]], False
                continue
            change = np.flatnonzero(fs[:-1] * fs[1:] < 0)
            if change.size == 0:  # failed shots swallowed the sign change
                active[i] = False
                continue
            j = change[np.argmin(xs[change + 1] - xs[change])]
            a[i], b[i], fa[i], fb[i] = xs[j], xs[j + 1], fs[j], fs[j + 1]
    done = np.isnan(root) & np.isfinite(fa) & np.isfinite(fb) & (fa * fb < 0)
    root[done] = np.where(np.abs(fa[done]) <= np.abs(fb[done]), a[done], b[done])
    return root


def catalog(
    problem: Problem,
    *,
    mu_min: float | None = None,
    mu_max: float | None = None,
    samples: int = DEFAULT_SAMPLES,
    tol: float = ROOT_TOLERANCE,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float], None] | None = None,
) -> Catalog | CatalogND:
    """Every periodic solution with μ in [−M_m, M_m] (or [mu_min, mu_max]).

    For n ≥ 4 links this is :func:`core._catalog_nd.catalog_nd` on the box
    [mu_min, mu_max]ⁿ⁻² (``samples`` then counts grid points per axis; the n = 3
    default means the n ≥ 4 default) and returns a :class:`CatalogND`.

    Args:
        problem: A 3-link problem whose start fiber is a simple closed curve.
        mu_min: Left end of the range (default −M_m, section 4).
        mu_max: Right end (default +M_m).
        samples: Initial grid size (≥ 3); the grid is bisected where needed.
        tol: E every returned solution should reach (default 1e-10); one that does
            not is still listed (if E < 1e-6) with a warning.
        should_stop: Polled between batches; True raises :class:`Cancelled`.
        progress: Told the fraction done (0..1).

    Raises:
        RedundancyError: For n ≠ 3, a bad range, or a start fiber that is not a
            simple closed curve.
    """
    if problem.arm.n >= 4:
        per_axis = None if samples == DEFAULT_SAMPLES else samples
        return catalog_nd(
            problem, mu_min=mu_min, mu_max=mu_max, samples=per_axis, tol=tol, should_stop=should_stop, progress=progress
        )
    tic = time.perf_counter()
    require(problem.arm.n == 3, f"the catalog is implemented for 3 links (one μ), got {problem.arm.n}")
    require(int(samples) == samples and samples >= 3, f"the catalog needs at least 3 samples, got {samples}")
    require(math.isfinite(tol) and tol > 0, f"the tolerance must be positive, got {tol}")
    lo, hi = sweep_range(problem, mu_min, mu_max)
    fiber = start_fiber(problem)
    support = class_support(problem)
    warnings: list[str] = []
    report = progress or (lambda _f: None)

    grid = _Grid(problem, fiber)
    grid.add(np.linspace(lo, hi, int(samples))[:, None], should_stop)
    report(0.4)
    unresolved = _bisect(grid, hi - lo, should_stop)
    report(0.5)

    lifted = np.full(grid.mu.size, np.nan)
    runs = _runs(grid.ok, unresolved)
    for run in runs:
        lifted[run] = _unwrap(grid, run, support, warnings)
    gaps = _gaps(grid, runs, unresolved)
    report(0.6)

    evaluate = _Evaluator(problem, fiber, grid)
    brackets = [br for run in runs for br in _level_brackets(grid, run, lifted, evaluate)]
    brackets += [br for run in runs for br in _trap_brackets(grid, run)]
    roots = _refine_roots(brackets, evaluate, should_stop)
    report(0.8)

    level_roots = [(r, br) for r, br in zip(roots, brackets, strict=True) if br.level is not None]
    for r, br in level_roots:
        if not np.isfinite(r):
            warnings.append(f"the crossing of level {br.level} in [{br.a:.9g}, {br.b:.9g}] could not be refined (failed shots)")
    found = [(float(r), br) for r, br in level_roots if np.isfinite(r)]
    solutions = _solutions(problem, fiber, grid, found, tol, support, warnings)
    report(0.95)
    trap_roots = np.array([r for r, br in zip(roots, brackets, strict=True) if br.level is None and np.isfinite(r)])
    traps = _traps(problem, grid, trap_roots, solutions, warnings)
    report(1.0)
    return Catalog(
        solutions=tuple(solutions),
        traps=tuple(traps),
        gaps=tuple(gaps),
        mu_range=(lo, hi),
        mu=grid.mu.copy(),
        lifted=lifted,
        E=grid.E.copy(),
        r=grid.r.copy(),
        class_reason=support,
        start=problem.theta0.copy(),
        warnings=tuple(warnings),
        shots=grid.count,
        elapsed_s=time.perf_counter() - tic,
    )


def _bisect(grid: _Grid, width: float, should_stop: Callable[[], bool] | None) -> set[int]:
    """Insert midpoints where δ jumps or a failure edge is coarse; returns unresolved jump pairs (left index)."""
    floor = 1e-13 * max(1.0, float(np.max(np.abs(grid.mu))))
    for _ in range(MAX_ROUNDS):
        ok = grid.ok
        mu = grid.mu
        both = ok[:-1] & ok[1:]
        jump = np.zeros(mu.size - 1, dtype=bool)
        jump[both] = np.abs(wrap_angle(np.diff(grid.delta)[both])) > MAX_DELTA_STEP
        edge = (ok[:-1] != ok[1:]) & (np.diff(mu) > GAP_RESOLUTION * width)
        split = (jump | edge) & (np.diff(mu) > floor)
        if not np.any(split):
            break
        left = np.flatnonzero(split)
        grid.add((0.5 * (mu[left] + mu[left + 1]))[:, None], should_stop)
    ok = grid.ok
    both = ok[:-1] & ok[1:]
    bad = np.zeros(grid.mu.size - 1, dtype=bool)
    bad[both] = np.abs(wrap_angle(np.diff(grid.delta)[both])) > MAX_DELTA_STEP
    return set(np.flatnonzero(bad).tolist())


def _runs(ok: NDArray[np.bool_], unresolved: set[int]) -> list[NDArray[np.int64]]:
    """Maximal index runs of successful samples not cut by an unresolved jump."""
    runs: list[NDArray[np.int64]] = []
    current: list[int] = []
    for i, good in enumerate(ok):
        if good and current and (i - 1) in unresolved:
            runs.append(np.array(current))
            current = []
        if good:
            current.append(i)
        elif current:
            runs.append(np.array(current))
            current = []
    if current:
        runs.append(np.array(current))
    return runs


def _unwrap(grid: _Grid, run: NDArray[np.int64], support: str | None, warnings: list[str]) -> FloatArray:
    """λ on one run: δ unwrapped along μ, anchored by the winding of a trajectory (module docstring)."""
    o = grid.fiber.orientation or 1
    delta = grid.delta[run]
    relative = (delta[0] + np.concatenate([[0.0], np.cumsum(wrap_angle(np.diff(delta)))])) * o / TWO_PI
    if support is not None:
        return relative  # levels still mark the roots (δ = 0); the integer labels carry no class
    anchors = sorted({0, len(run) // 2, len(run) - 1})
    offsets = []
    for j in anchors:
        value = lifted_turns(grid.problem, grid.mu[run[j]], grid.fiber)
        if value.reason is None:
            offsets.append(value.turns - relative[j])
    if not offsets:
        warnings.append(f"no trajectory anchor on μ ∈ [{grid.mu[run[0]]:.6g}, {grid.mu[run[-1]]:.6g}]: levels are relative")
        return relative
    whole = [round(v) for v in offsets]
    if len(set(whole)) > 1 or max(abs(v - w) for v, w in zip(offsets, whole, strict=True)) > 1e-6:
        warnings.append(
            f"trajectory anchors disagree with the unwrapped fiber offset on μ ∈ [{grid.mu[run[0]]:.6g}, "
            f"{grid.mu[run[-1]]:.6g}] ({offsets}); the middle one is used"
        )
    return relative + whole[len(whole) // 2]


def _level_brackets(grid: _Grid, run: NDArray[np.int64], lifted: FloatArray, evaluate: _Evaluator) -> list[_Bracket]:
    """Every crossing of an integer level of λ between consecutive samples of a run.

    A local extremum of λ that comes within :data:`TOUCH` of a level without crossing
    it is minimised between its neighbours: if it does cross there, that is a pair
    of roots closer than the grid spacing, and both are bracketed.
    """
    out: list[_Bracket] = []
    lam = lifted[run]
    mu = grid.mu[run]
    delta = grid.delta[run]
    last = len(run) - 1
    for j in range(last):
        la, lb = lam[j], lam[j + 1]
        for level in range(math.ceil(min(la, lb)), math.floor(max(la, lb)) + 1):
            if (la - level) * (lb - level) < 0 or la == level or (lb == level and j == last - 1):
                out.append(_Bracket(float(mu[j]), float(mu[j + 1]), level, float(la), float(delta[j])))
    for j in range(1, last):
        if (lam[j] - lam[j - 1]) * (lam[j + 1] - lam[j]) >= 0:
            continue
        level = round(lam[j])
        gap = lam[j] - level
        if abs(gap) > TOUCH or (lam[j - 1] - level) * gap <= 0 or (lam[j + 1] - level) * gap <= 0:
            continue
        probe = _Bracket(float(mu[j - 1]), float(mu[j + 1]), level, float(lam[j]), float(delta[j]))
        side = 1.0 if lam[j] > level else -1.0  # minimise side·(λ − level)

        def f(m: float, probe: _Bracket = probe, side: float = side) -> float:
            value = float(evaluate([probe], np.zeros(1, dtype=np.int64), np.array([m]))[0])
            return side * value if math.isfinite(value) else math.inf

        res = minimize_scalar(f, bounds=(probe.a, probe.b), method="bounded", options={"xatol": 1e-12})
        if res.fun < 0:
            m = float(res.x)
            out.append(dataclasses.replace(probe, b=m))
            out.append(dataclasses.replace(probe, a=m))
    return out


def _trap_brackets(grid: _Grid, run: NDArray[np.int64]) -> list[_Bracket]:
    """Sign changes of g = Zᵀe (eq. 22 stands still) between consecutive samples of a run."""
    g = grid.g[run]
    mu = grid.mu[run]
    return [_Bracket(float(mu[j]), float(mu[j + 1]), None, math.nan, math.nan) for j in np.flatnonzero(g[:-1] * g[1:] < 0)]


def _solutions(
    problem: Problem,
    fiber: StartFiber,
    grid: _Grid,
    roots: list[tuple[float, _Bracket]],
    tol: float,
    support: str | None,
    warnings: list[str],
) -> list[Solution]:
    """Polish (if needed), label and measure every root of λ − level."""
    o = fiber.orientation or 1
    unique: list[tuple[float, _Bracket]] = []
    for mu, br in sorted(roots, key=lambda item: item[0]):
        if not unique or abs(mu - unique[-1][0]) > 1e-9 * (1.0 + abs(mu)):
            unique.append((mu, br))
    if not unique:
        return []
    mus = np.array([m for m, _ in unique])
    first = shoot_many(problem, mus[:, None])
    grid.count += len(first)
    for k, (mu, br) in enumerate(unique):
        if first.E[k] < tol or _hopeless(first, k):
            continue
        polished = search(problem, mu, method="newton", tol=tol, max_iter=30)
        grid.count += polished.shots
        if (
            polished.shot.solution.ok
            and first.E[k] > polished.shot.solution.E
            and abs(polished.mu_f[0] - mu) < br.b - br.a + 1e-9
        ):
            mus[k] = float(polished.mu_f[0])
    mus, tols, values = _tighten(problem, mus, tol, grid)
    h = 1e-6 * (1.0 + np.abs(mus))
    batch = shoot_many(problem, np.concatenate([mus, mus - h, mus + h])[:, None])
    grid.count += len(batch)
    n = mus.size
    delta = fiber_offsets(problem, fiber, batch.theta1)
    g = (batch.e @ problem.Z)[:, 0]
    out: list[Solution] = []
    for k, (_, br) in enumerate(unique):
        mu, closure = float(mus[k]), float(values.E[k])
        modulo = float(np.abs(wrap_angle(batch.e[k])).sum())
        if modulo < CLOSED_TOLERANCE <= closure:
            warnings.append(
                f"μ = {mu:.12g} returns to θ(t₀) only modulo 2π (E = {closure:.6g}: a joint makes a full turn); "
                "not a periodic solution of θ"
            )
            continue
        goal = max(tol, floor_of(problem.with_integrator_tol(float(tols[k])), float(batch.steps[k])))
        if not closure + values.E_error[k] - ESTIMATE_FLOOR < goal:
            warnings.append(
                f"the solution near μ = {mu:.12g} (level {br.level}) has E = {closure:.3g} as integrated, but its true "
                f"E is only known to ± {values.E_error[k]:.2g} at integrator tolerance {tols[k]:.2g}, more than the "
                f"tolerance {tol:g}" + (" (the tightest tolerance; it is listed)" if tols[k] <= TIGHTEST_TOL else " (listed)")
            )
        if not closure < CLOSED_TOLERANCE:
            continue
        slope = o * float(wrap_angle(delta[2 * n + k] - delta[n + k])) / TWO_PI / (2 * h[k])
        g_slope = float(g[2 * n + k] - g[n + k]) / (2 * h[k])
        hc = homotopy_class(problem, mu)
        if support is None and hc.value is not None and hc.value != br.level:
            warnings.append(f"the solution at μ = {mu:.12g} has class {hc.value} but was found at level {br.level} of λ")
        out.append(
            Solution(
                solution=PeriodicSolution(
                    mu=np.array([mu]),
                    theta0=problem.theta0.copy(),
                    E=closure,
                    r=float(values.r[k]),
                    velocity_mismatch=float(values.velocity_mismatch[k]),
                    min_singular_value=float(batch.min_singular_value[k]),
                    homotopy_class=hc,
                ),
                level=br.level if support is None else None,
                paper_attracting=bool(g_slope < 0),
                lifted_slope=slope,
                E_error=float(values.E_error[k]),
                r_error=float(values.r_error[k]),
                integrator_tol=float(tols[k]),
            )
        )
    return out


def _hopeless(shots: Shots, k: int) -> bool:
    """Whether refined crossing ``k`` is no root to polish: it closes only modulo 2π (a joint made a full turn), or
    E is above :data:`POLISH_LIMIT` (the bracket closed on a jump of λ)."""
    E = float(shots.E[k])
    return not E < POLISH_LIMIT or float(np.abs(wrap_angle(shots.e[k])).sum()) < 0.5 * E


def _tighten(problem: Problem, mus: FloatArray, tol: float, grid: _Grid) -> tuple[FloatArray, FloatArray, _RootValues]:
    """Re-polish the roots whose true E may exceed ``tol``, with the integrator tightened for each.

    Returns (μ, integrator tolerance, values with error estimates) per root. A root
    whose E plus estimated error stays below ``tol`` keeps the default integrator.
    """
    tols = np.full(mus.size, problem.integrator_tol)
    here = shoot_many(problem, mus[:, None])
    est = error_estimate(problem, mus[:, None], base=here)
    grid.count += 2 * mus.size
    values = _RootValues(here.E.copy(), here.r.copy(), here.velocity_mismatch.copy(), est.theta1.copy(), est.r.copy())
    for k, _ in itertools.product(range(mus.size), range(MAX_TIGHTENINGS)):
        if _hopeless(here, k) or values.E[k] + values.E_error[k] - ESTIMATE_FLOOR < tol:
            continue
        current = problem.with_integrator_tol(float(tols[k]))
        tau = model(current).tightened(tol, float(values.E_error[k]))
        if not tau < current.integrator_tol:
            continue
        tight = problem.with_integrator_tol(tau)
        polished = search(tight, float(mus[k]), method="newton", tol=tol, max_iter=20)
        grid.count += polished.shots
        if not polished.shot.solution.ok or abs(polished.mu_f[0] - mus[k]) > 1e-6 * (1.0 + abs(mus[k])):
            continue
        mus[k], tols[k] = float(polished.mu_f[0]), tau
        one = error_estimate(tight, polished.mu_f[None, :])
        grid.count += 2
        shot = polished.shot
        values.E[k], values.r[k], values.velocity_mismatch[k] = shot.solution.E, shot.solution.r, shot.solution.velocity_mismatch
        values.E_error[k], values.r_error[k] = float(one.theta1[0]), float(one.r[0])
    return mus, tols, values


@dataclasses.dataclass
class _RootValues:
    """E, r and the velocity mismatch of each root at its own integrator tolerance, with error estimates."""

    E: FloatArray
    """Σ|θ(t₁) − θ(t₀)|, shape (N,)."""
    r: FloatArray
    """Cost, shape (N,)."""
    velocity_mismatch: FloatArray
    """‖θ̇(t₁) − θ̇(t₀)‖, shape (N,)."""
    E_error: FloatArray
    """Estimated error of E, shape (N,)."""
    r_error: FloatArray
    """Estimated error of r, shape (N,)."""


def _traps(problem: Problem, grid: _Grid, roots: FloatArray, solutions: list[Solution], warnings: list[str]) -> list[Trap]:
    """Zeros of g = Zᵀe where e ≠ 0; zeros with e = 0 must be catalogued solutions (a cross-check)."""
    if roots.size == 0:
        return []
    h = 1e-6 * (1.0 + np.abs(roots))
    batch = shoot_many(problem, np.concatenate([roots, roots - h, roots + h])[:, None])
    grid.count += len(batch)
    n = roots.size
    g = (batch.e @ problem.Z)[:, 0]
    traps: list[Trap] = []
    for k, mu in enumerate(roots):
        E = float(batch.E[k])
        if E < CLOSED_TOLERANCE:
            if not any(abs(s.solution.mu[0] - mu) < 1e-6 * (1.0 + abs(mu)) for s in solutions):
                warnings.append(f"Zᵀe = 0 with E = {E:.3g} at μ = {mu:.12g}, which is not in the catalog")
            continue
        traps.append(Trap(mu=float(mu), E=E, attracting=bool(g[2 * n + k] < g[n + k])))
    return traps


def _gaps(grid: _Grid, runs: list[NDArray[np.int64]], unresolved: set[int]) -> list[Gap]:
    """Failed stretches and unresolved jumps between runs, and at the range ends."""
    gaps: list[Gap] = []
    mu = grid.mu
    if not runs:
        reasons = sorted({grid.reason(i) for i in range(mu.size)})
        return [Gap((float(mu[0]), float(mu[-1])), "; ".join(reasons))]
    edges = [(-1, int(runs[0][0]))]
    edges += [(int(r0[-1]), int(r1[0])) for r0, r1 in itertools.pairwise(runs)]
    edges.append((int(runs[-1][-1]), mu.size))
    for left, right in edges:
        inside = range(left + 1, right)
        lo = float(mu[left]) if left >= 0 else float(mu[0])
        hi = float(mu[right]) if right < mu.size else float(mu[-1])
        if inside:
            reasons = sorted({grid.reason(i) for i in inside})
            gaps.append(Gap((lo, hi), "; ".join(reasons)))
        elif left in unresolved:
            gaps.append(Gap((lo, hi), "θ(t₁) jumps along the start fiber faster than the grid can resolve"))
    return gaps
