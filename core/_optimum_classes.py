"""The periodic optimum of every homotopy class at once: one scan of the start fiber serves all classes.

:func:`core._optimum.optimize_start` follows one class round the start fiber
(:func:`core._continuation.continue_class`) and then refines the minima of its r(s).
Following K classes one after another builds every start θ₀(s) of the scan K times
and shoots each class's corrector batches in separate compiled calls, although at one
start the kernel shoots any number of μ in one call (lanes are nearly free next to a
call, and independent: a lane's result does not depend on its neighbours).

:func:`scan_classes` follows all the classes together: at every step of s the start,
its problem and the fiber tangent are built once, and the correctors of all classes
(the same bracket batch and Newton iterations as :class:`core._continuation._Corrector`,
written as generators that ask for shots) run in lockstep, their requests concatenated
into one ``shoot_many`` call per round. Each class keeps its own predictor and its class
is recomputed at every point as before, so every class's path is the one
:func:`core._continuation.continue_class` computes (same s grid, same arithmetic per
lane). A class whose step fails (which ``continue_class`` would halve) leaves the
lockstep and is followed alone by ``continue_class`` from the start, so halving,
failure messages and folds are exactly those of the single-class path.

:func:`optimize_classes` then refines each class's minima from its scan
(:func:`core._optimum.optimum_of_scan`), as ``optimize_start`` does.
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
from ._continuation import (
    BRACKET_LANES,
    BRACKET_WIDTH,
    MAX_NEWTON,
    Continuation,
    ContinuationPoint,
    _point,
    _start_s,
    continue_class,
    seed_solution,
)
from ._errors import RedundancyError, require
from ._fiber import fiber_coordinates, start_on_fiber
from ._optimum import SCAN_STEPS, SEARCH_TOL, PeriodicOptimum
from ._problem import Problem
from ._shoot import Shots, shoot_many
from ._tolerance import accepted

if TYPE_CHECKING:
    from ._catalog import Catalog

FloatArray = NDArray[np.float64]

_Reply = tuple[FloatArray, FloatArray, NDArray[np.int64], Shots]
"""What a corrector generator is sent for each request: (δ, E, DOP853 steps, the shots), one row per μ asked."""
_Outcome = tuple[float, float, float, int, "str | None", float, "Shots | None", int]
"""(μ, E, dδ/dμ, iterations, failure reason, accepted E, last batch of shots, shots used)."""


def _corrector(problem: Problem, mu: float, tol: float, spread: float) -> Generator[FloatArray, _Reply, _Outcome]:
    """:meth:`core._continuation._Corrector.solve` as a generator: yields μ batches, is sent their shots.

    The same bracket (``spread`` > 0: :data:`BRACKET_LANES` Chebyshev nodes, the zero of their
    interpolant nearest ``mu``) and Newton iteration on δ(μ), in the same arithmetic.
    """
    used = 0
    last: Shots | None = None
    extra = 0
    if spread > 0.0:
        extra = 1
        nodes = mu + spread * np.cos(np.pi * (np.arange(BRACKET_LANES) + 0.5) / BRACKET_LANES)[::-1]
        delta, _, _, last = yield nodes
        used += len(nodes)
        if np.all(np.isfinite(delta)):
            delta = np.unwrap(delta)
            if not (np.all(delta > 0.0) or np.all(delta < 0.0)):
                fit = np.polynomial.Chebyshev.fit(nodes, delta, BRACKET_LANES - 1, domain=[mu - spread, mu + spread])
                roots = fit.roots()
                real = roots[np.abs(roots.imag) < 1e-9 * (1.0 + spread)].real
                inside = real[np.abs(real - mu) <= spread]
                if inside.size == 0:
                    mu = float(nodes[int(np.argmin(np.abs(delta)))])
                else:
                    mu = float(inside[int(np.argmin(np.abs(inside - mu)))])
    slope = math.nan
    goal = tol
    for k in range(1, MAX_NEWTON + 1):
        h = 1e-7 * (1.0 + abs(mu))
        delta, closure, steps, last = yield np.array([mu, mu - h, mu + h])
        used += 3
        if not np.all(np.isfinite(delta)):
            return mu, math.nan, slope, k + extra, f"a shot near μ = {mu:.9g} failed", goal, last, used
        slope = float(wrap_angle(delta[2] - delta[1])) / (2 * h)
        goal = accepted(problem, tol, float(steps[0]), abs(slope), abs(mu))
        if closure[0] < goal:
            return mu, float(closure[0]), slope, k + extra, None, goal, last, used
        if slope == 0.0 or not math.isfinite(slope):
            return mu, float(closure[0]), slope, k + extra, f"dδ/dμ = 0 at μ = {mu:.9g} (a fold)", goal, last, used
        mu = mu - float(delta[0]) / slope
    delta, closure, steps, last = yield np.array([mu])
    used += 1
    goal = accepted(problem, tol, float(steps[0]), abs(slope), abs(mu))
    if math.isfinite(closure[0]) and closure[0] < goal:
        return mu, float(closure[0]), slope, MAX_NEWTON + extra, None, goal, last, used
    why = f"Newton did not reach E < {goal:.3g} (E = {closure[0]:.3g})"
    return mu, float(closure[0]), slope, MAX_NEWTON + extra, why, goal, last, used


def _lockstep(
    problem: Problem, s: float, correctors: dict[int, Generator[FloatArray, _Reply, _Outcome]]
) -> tuple[dict[int, _Outcome], int]:
    """Run the correctors at one start together: every round's requests in one ``shoot_many`` call.

    Returns each corrector's outcome and the number of compiled calls made.
    """
    outcomes: dict[int, _Outcome] = {}
    requests: dict[int, FloatArray] = {}
    for key, gen in correctors.items():
        requests[key] = next(gen)
    calls = 0
    start_point = problem.task.start_point
    while requests:
        keys = list(requests)
        mus = np.concatenate([requests[key] for key in keys])
        shots = shoot_many(problem, mus[:, None])
        calls += 1
        delta = wrap_angle(fiber_coordinates(problem.arm, start_point, shots.theta1) - s)
        offset = 0
        nxt: dict[int, FloatArray] = {}
        for key in keys:
            size = len(requests[key])
            part = slice(offset, offset + size)
            offset += size
            mine = shots.rows(part)
            try:
                nxt[key] = correctors[key].send((delta[part], mine.E, mine.steps, mine))
            except StopIteration as done:
                outcomes[key] = done.value
        requests = nxt
    return outcomes, calls


@dataclasses.dataclass
class _Path:
    """One class's path being built in the lockstep."""

    klass: int
    points: list[ContinuationPoint]
    samples: int
    shots: int
    step_times: list[float]


def _predict(points: list[ContinuationPoint], s_new: float, h: float) -> tuple[float, float]:
    """(μ guess, bracket spread) at s_new: :func:`core._continuation._follow`'s predictor."""
    here = points[-1]
    guess = float(here.solution.mu[0])
    spread = 0.0
    if len(points) >= 3:  # quadratic predictor through the last three points (Lagrange)
        (s0, m0), (s1, m1), (s2, m2) = ((q.s, q.solution.mu[0]) for q in points[-3:])
        guess = (
            m0 * (s_new - s1) * (s_new - s2) / ((s0 - s1) * (s0 - s2))
            + m1 * (s_new - s0) * (s_new - s2) / ((s1 - s0) * (s1 - s2))
            + m2 * (s_new - s0) * (s_new - s1) / ((s2 - s0) * (s2 - s1))
        )
        secant = m2 + (m2 - m1) / (s2 - s1) * (s_new - s2)
        spread = BRACKET_WIDTH * abs(guess - secant) + 1e-6 * (1.0 + abs(guess))
    elif len(points) == 2:  # secant predictor through the last two points
        prev = points[-2]
        guess += (here.solution.mu[0] - prev.solution.mu[0]) / (here.s - prev.s) * h
    return guess, spread


def scan_classes(
    problem: Problem,
    classes: Sequence[int],
    *,
    steps: int = SCAN_STEPS,
    tol: float = SEARCH_TOL,
    listing: Catalog | None = None,
    progress: Callable[[float], None] | None = None,
) -> dict[int, Continuation]:
    """Every class of ``classes`` followed once round the start fiber, together (module docstring).

    Each result equals ``continue_class(problem, klass=K, steps=steps, tol=tol, listing=listing)``;
    ``step_times`` and ``elapsed_s`` are the joint scan's (shared by the classes).

    Raises:
        RedundancyError: As :func:`core._continuation.continue_class` (a class not at the start, a seed
            that does not close, 3 links only).
    """
    tic = time.perf_counter()
    require(problem.arm.n == 3, f"continuation along the fiber is implemented for 3 links, got {problem.arm.n}")
    require(int(steps) == steps and steps >= 1, f"steps must be a positive integer, got {steps}")
    wanted = [int(k) for k in classes]
    require(all(int(k) == k for k in classes), f"homotopy classes must be integers, got {list(classes)}")
    require(len(set(wanted)) == len(wanted), f"each class once, got {wanted}")
    if listing is None and wanted:
        from ._catalog import catalog

        m = problem.manipulability
        listing = catalog(problem, mu_min=-m, mu_max=m, tol=tol)  # what seed_solution builds first, once for all
    s_start = _start_s(problem)
    s_end = s_start + TWO_PI
    seeds = {k: seed_solution(problem, klass=k, tol=tol, listing=listing)[0] for k in wanted}
    alone: list[int] = []  # classes followed by continue_class instead (a failed step or seed)
    firsts = {k: _corrector(problem, seeds[k], tol, 0.0) for k in wanted}
    outcomes, _ = _lockstep(problem, s_start, firsts)
    paths: dict[int, _Path] = {}
    for k in wanted:
        mu, closure, slope, iters, why, goal, last, used = outcomes[k]
        if why is not None:
            alone.append(k)
            continue
        point, samples = _point(problem, s_start, mu, closure, slope, iters, goal, last)
        paths[k] = _Path(k, [point], samples, used, [])
    nominal = (s_end - s_start) / int(steps)
    h = nominal
    s_here = s_start
    while paths and abs(s_end - s_here) > 1e-12 * (1.0 + abs(s_end)):
        step_tic = time.perf_counter()
        remaining = s_end - s_here
        h = math.copysign(min(abs(h), abs(remaining)), remaining)
        s_new = s_here + h
        try:
            at = problem.with_start(start_on_fiber(problem.arm, problem.task, s_new))
        except RedundancyError:
            alone.extend(paths)
            paths = {}
            break
        correctors = {}
        for k, path in paths.items():
            guess, spread = _predict(path.points, s_new, h)
            correctors[k] = _corrector(at, guess, tol, spread)
        outcomes, _ = _lockstep(at, float(wrap_angle(s_new)), correctors)
        elapsed = time.perf_counter() - step_tic
        for k in list(paths):
            path = paths[k]
            mu_new, closure, slope, iters, why, goal, last, used = outcomes[k]
            path.shots += used
            if why is None:
                point, samples = _point(at, s_new, mu_new, closure, slope, iters, goal, last, path.samples)
                if point.solution.homotopy_class.value == k:
                    path.points.append(point)
                    path.samples = samples
                    path.step_times.append(elapsed)
                    continue
            alone.append(k)  # continue_class would halve the step: let it
            del paths[k]
        s_here = s_new
        if abs(h) < abs(nominal):
            h = math.copysign(min(abs(nominal), 2.0 * abs(h)), nominal)
        if progress is not None:
            progress(min(1.0, abs(s_here - s_start) / TWO_PI))
    out: dict[int, Continuation] = {}
    elapsed_s = time.perf_counter() - tic
    for k, path in paths.items():
        first, last_point = path.points[0], path.points[-1]
        out[k] = Continuation(
            homotopy_class=k,
            points=tuple(path.points),
            s_range=(s_start, s_end),
            complete=True,
            closes=bool(abs(last_point.solution.mu[0] - first.solution.mu[0]) < 1e-6 * (1.0 + abs(first.solution.mu[0]))),
            failure=None,
            shots=path.shots,
            step_times=np.array(path.step_times),
            elapsed_s=elapsed_s,
        )
    for k in alone:
        out[k] = continue_class(problem, klass=k, steps=int(steps), tol=tol, listing=listing)
    return {k: out[k] for k in wanted}


def optimize_classes(
    problem: Problem,
    classes: Sequence[int] | None = None,
    *,
    steps: int = SCAN_STEPS,
    listing: Catalog | None = None,
    progress: Callable[[float], None] | None = None,
) -> dict[int, PeriodicOptimum]:
    """:func:`core._optimum.optimize_start` of every class in ``classes``, all in lockstep (:mod:`core._optimum_fast`).

    Args:
        problem: Arm, task, cost and the given start θ(t₀) (3 links).
        classes: The homotopy classes (default: every class of the catalog at the given start).
        steps: Continuation steps once around the fiber.
        listing: A catalog of the given start already computed (else one is built, once).
        progress: Told the fraction done.

    Returns:
        Each class's optimum, by class, in the order asked (as ``optimize_start`` returns it; ``elapsed_s``
        is an equal share of the whole).

    Raises:
        RedundancyError: As ``optimize_start`` for any class.
    """
    require(problem.arm.n == 3, f"optimising the start along its fiber needs 3 links, got {problem.arm.n}")
    if listing is None:
        from ._catalog import catalog

        m = problem.manipulability
        listing = catalog(problem, mu_min=-m, mu_max=m, tol=SEARCH_TOL)
    if classes is None:
        classes = list(listing.classes)
    wanted = list(classes)

    from ._optimum_fast import optimize_fast

    return optimize_fast(problem, wanted, steps=steps, listing=listing, progress=progress)
