"""One point of an atlas over tasks: workspace status, catalog and every class's periodic optimum.

An atlas sweeps the circle task (eq. 24) over a grid of radii R and centres C and asks,
at each (R, C), what the paper's method gives from a start configuration there:

1. the **workspace status** (:func:`workspace_status`): ``"unreachable"`` when the circle
   leaves the annular workspace; ``"topology_change"`` when |x(t)| passes one of the
   critical distances |l₁ ± l₂ ± l₃| of the tip distance d(θ₂, θ₃), so the self-motion
   fiber changes topology along the task (homotopy classes are then not defined,
   :mod:`core._homotopy`); ``"reachable"`` otherwise;
2. the **catalog** from the start (:func:`core._catalog.catalog`): every periodic
   solution θ(t₁) = θ(t₀) with its homotopy class, μ_f (eq. 17) and r = ∫p dt;
3. for every class the catalog lists, the class's **periodic optimum** r*
   (:func:`core._optimum_classes.optimize_start`): r minimised over the start fiber, where also
   θ̇(t₁) = θ̇(t₀).

Where homotopy classes are not defined (the fibers do not all encircle the stretched
configuration, :func:`core._homotopy.class_support`) the catalog is not run: it would
list no classes, and its shots there take minutes instead of a fraction of a second.

Nothing here raises for a hard grid point: every step that cannot be done is recorded
with its reason (``start_reason``, ``catalog_reason``, an optimum's ``reason`` with
r* = NaN), so an atlas over a large grid always completes and shows where the method
fails. A later fix of a step fills in those entries when the atlas is recomputed.

Folds (where a class's solution count changes between grid points): an atlas point only
records counts, so folds are a post-processing step over neighbouring points, not part of
:func:`atlas_point`. :func:`folds_between` follows every class-K solution of the point with
more of them towards its neighbour with :func:`core._track.track` (pseudo-arclength
continuation in (parameter, μ), class checked at every step), which stops at a fold and
locates it to 1e-6 in the parameter. A branch that reaches the neighbour has not folded:
the count changed because a solution entered or left the catalog's μ range [−M_m, M_m].

This module is pure numerics: no dask, no file I/O.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from numpy.typing import NDArray

from ._arm import Arm
from ._catalog import Catalog, catalog
from ._errors import RedundancyError, require
from ._fiber import critical_distances
from ._homotopy import class_support
from ._optimum import SCAN_STEPS
from ._optimum_classes import optimize_start
from ._paper import PAPER
from ._problem import Problem, start_configuration
from ._solution import PeriodicSolution
from ._task import CircleTask
from ._track import track

FloatArray = NDArray[np.float64]

STATUSES: tuple[str, ...] = ("reachable", "topology_change", "unreachable")
"""Workspace status of a grid point, from best to worst."""
CRITICAL_MARGIN = 1e-9
"""A critical distance within this fraction of l₁ + l₂ + l₃ of the circle's distance range counts as crossed."""


@dataclasses.dataclass(frozen=True)
class AtlasStart:
    """How the start configuration θ(t₀) is chosen at every grid point."""

    theta1: float = PAPER.theta1_ab
    """θ₁ [rad] of the start; θ₂, θ₃ by the two-link IK onto the start point (C − R, 0)."""
    elbow: str = "up"
    """IK branch: up = θ₃ < 0 (the paper's)."""
    optimal: bool = False
    """If True, the catalog is taken at the optimal start θ₀*: the start of the cheapest class
    optimum found from the θ₁ start (which is then only the seed)."""

    def describe(self) -> str:
        """``theta1:X`` or ``optimal`` with its seed, e.g. ``optimal (seed theta1:0.785398, elbow up)``."""
        base = f"theta1:{self.theta1:.9g}"
        return f"optimal (seed {base}, elbow {self.elbow})" if self.optimal else f"{base}, elbow {self.elbow}"


@dataclasses.dataclass(frozen=True)
class AtlasOptimum:
    """A class's periodic optimum at a grid point, or why it could not be found."""

    homotopy_class: int
    """The class K asked for."""
    r_star: float
    """r* = min over the start fiber of the class's r (NaN if not found)."""
    reason: str | None
    """Why r* is NaN (None when found)."""
    theta0_star: FloatArray
    """θ₀* of the optimum, shape (3,) (NaN if not found)."""
    mu_f_star: float
    """μ_f at θ₀* (NaN if not found)."""
    velocity_mismatch: float
    """‖θ̇(t₁) − θ̇(t₀)‖ at θ₀* (NaN if not found)."""
    closure_error_5: float
    """‖θ(5t₁) − θ₀*‖ integrating on from the optimum (NaN if not found)."""
    elapsed_s: float
    """Wall time of this optimisation."""


@dataclasses.dataclass(frozen=True)
class AtlasPoint:
    """Everything the atlas records at one (R, C)."""

    radius: float
    """Circle radius R."""
    center: float
    """Circle centre C."""
    status: str
    """Workspace status, one of :data:`STATUSES`."""
    status_reason: str | None
    """Why the status is not ``"reachable"`` (None if it is)."""
    theta0: FloatArray
    """The start θ(t₀) the catalog was taken at, shape (3,) (NaN if there is none)."""
    start_reason: str | None
    """Why there is no start (None if there is one)."""
    catalog_reason: str | None
    """Why there is no catalog (None if there is one)."""
    solutions: tuple[PeriodicSolution, ...]
    """The catalog's periodic solutions, by increasing μ_f."""
    optima: tuple[AtlasOptimum, ...]
    """One entry per class of the catalog (with an optimal start, also the seed start's classes), by increasing class."""
    catalog_gaps: int
    """Sub-ranges of μ the catalog could not search (solutions there may be missing)."""
    catalog_warnings: tuple[str, ...]
    """Inconsistencies the catalog noticed."""
    elapsed_s: float
    """Wall time of the whole point."""
    cpu_s: float
    """CPU time of the whole point (this thread): what it costs a core, whatever else loads the machine."""

    @property
    def classes(self) -> dict[int, int]:
        """Class → number of periodic solutions of that class in the catalog."""
        out: dict[int, int] = {}
        for s in self.solutions:
            k = s.homotopy_class.value if s.homotopy_class is not None else None
            if k is not None:
                out[k] = out.get(k, 0) + 1
        return dict(sorted(out.items()))

    @property
    def unclassified(self) -> int:
        """Periodic solutions without a class."""
        return sum(1 for s in self.solutions if s.homotopy_class is None or s.homotopy_class.value is None)

    @property
    def optimum(self) -> dict[int, float]:
        """Class → r* (NaN where it could not be found)."""
        return {o.homotopy_class: o.r_star for o in self.optima}


_SIGNS = ((1, 1), (1, -1), (-1, 1), (-1, -1))


def _critical_label(arm: Arm, d: float) -> str:
    """E.g. '|l₁ + l₂ − l₃|' for the critical distance d."""
    l1, l2, l3 = (float(v) for v in arm.lengths)
    for a, b in _SIGNS:
        if abs(abs(l1 + a * l2 + b * l3) - d) <= 1e-12 * (l1 + l2 + l3):
            return f"|l₁ {'+' if a > 0 else '−'} l₂ {'+' if b > 0 else '−'} l₃|"
    return "a critical distance"


def workspace_status(arm: Arm, task: CircleTask) -> tuple[str, str | None]:
    """(status, reason): whether the circle is in the workspace and whether its fibers change topology.

    ``"unreachable"``: the circle leaves the annular workspace (``CircleTask.check_workspace``).
    ``"topology_change"``: the range [|C| − R, |C| + R] of |x(t)| contains a critical
    distance |l₁ ± l₂ ± l₃| inside the workspace, so the self-motion fiber changes
    topology along the task. ``"reachable"``: neither.
    """
    require(arm.n == 3, f"the atlas is implemented for 3 links (one μ, homotopy classes), got {arm.n}")
    try:
        task.check_workspace(arm)
    except RedundancyError as exc:
        return "unreachable", str(exc)
    inner, outer = arm.reach
    near, far = task.distance_range()
    margin = CRITICAL_MARGIN * outer
    for d in sorted(float(v) for v in critical_distances(arm)):
        if inner + margin < d < outer - margin and near - margin <= d <= far + margin:
            return "topology_change", (
                f"|x(t)| passes the critical distance {d:.6g} = {_critical_label(arm, d)} "
                f"first at t = {task.first_time_at_distance(d):.4f}: the fiber changes topology along the task"
            )
    return "reachable", None


def _describe(exc: Exception) -> str:
    """The message of a core error; type and message of anything else (recorded, never raised)."""
    return str(exc) if isinstance(exc, RedundancyError) else f"{type(exc).__name__}: {exc}"


def _optimum(problem: Problem, klass: int, steps: int, listing: Catalog) -> AtlasOptimum:
    """optimize_start for one class (seeded from the point's catalog), failures as data."""
    tic = time.perf_counter()
    nan3 = np.full(3, np.nan)
    try:
        result = optimize_start(problem, klass, steps=steps, listing=listing)
    except Exception as exc:  # recorded per class: one failing class must not lose the others
        return AtlasOptimum(klass, math.nan, _describe(exc), nan3, math.nan, math.nan, math.nan, time.perf_counter() - tic)
    star = result.optimum.point
    reason = None
    if result.homotopy_class.value != klass:
        found = result.homotopy_class.value if result.homotopy_class.ok else result.homotopy_class.reason
        reason = f"the optimum found is not of class {klass} (class at θ₀*: {found})"
    return AtlasOptimum(
        homotopy_class=klass,
        r_star=float(star.solution.r) if reason is None else math.nan,
        reason=reason,
        theta0_star=np.asarray(star.solution.theta0, dtype=float).copy() if reason is None else nan3,
        mu_f_star=float(star.solution.mu[0]) if reason is None else math.nan,
        velocity_mismatch=float(star.solution.velocity_mismatch) if reason is None else math.nan,
        closure_error_5=float(result.closure_error_5) if reason is None else math.nan,
        elapsed_s=time.perf_counter() - tic,
    )


def _solutions(problem: Problem) -> tuple[tuple[PeriodicSolution, ...], int, tuple[str, ...], Catalog]:
    result = catalog(problem)
    return tuple(s.solution for s in result.solutions), len(result.gaps), tuple(result.warnings), result


def _class_list(solutions: tuple[PeriodicSolution, ...]) -> list[int]:
    return sorted({k for s in solutions if s.homotopy_class is not None and (k := s.homotopy_class.value) is not None})


def atlas_point(
    arm: Arm,
    radius: float,
    center: float,
    *,
    start: AtlasStart | None = None,
    cost: str = "velocity",
    steps: int = SCAN_STEPS,
) -> AtlasPoint:
    """The atlas's record at one (R, C): workspace status, catalog, every class's periodic optimum.

    Args:
        arm: A 3-link arm.
        radius: Circle radius R (> 0).
        center: Circle centre C (the centre is (C, 0)).
        start: How θ(t₀) is chosen (default: θ₁ = π/4, elbow up).
        cost: ``"velocity"`` or ``"kinetic"``.
        steps: Continuation steps once round the fiber in each class's optimisation.

    Returns:
        The record; steps that cannot be done carry their reason instead of raising.

    Raises:
        RedundancyError: Only for bad arguments (n ≠ 3, R ≤ 0, non-finite values, unknown cost).
    """
    tic, cpu = time.perf_counter(), time.thread_time()
    start = start or AtlasStart()
    require(cost in ("velocity", "kinetic"), f"cost must be velocity or kinetic, got {cost!r}")
    task = CircleTask.create(radius, center)
    status, status_reason = workspace_status(arm, task)
    nan3 = np.full(3, np.nan)

    def done(
        *,
        theta0: FloatArray = nan3,
        start_reason: str | None = None,
        catalog_reason: str | None = None,
        solutions: tuple[PeriodicSolution, ...] = (),
        optima: tuple[AtlasOptimum, ...] = (),
        gaps: int = 0,
        warnings: tuple[str, ...] = (),
    ) -> AtlasPoint:
        return AtlasPoint(
            radius=task.radius,
            center=task.center,
            status=status,
            status_reason=status_reason,
            theta0=theta0,
            start_reason=start_reason,
            catalog_reason=catalog_reason,
            solutions=solutions,
            optima=optima,
            catalog_gaps=gaps,
            catalog_warnings=warnings,
            elapsed_s=time.perf_counter() - tic,
            cpu_s=time.thread_time() - cpu,
        )

    if status == "unreachable":
        return done(start_reason="the circle is not in the workspace", catalog_reason="the circle is not in the workspace")
    try:
        theta0 = start_configuration(arm, task, start.theta1, elbow=start.elbow)
        problem = Problem.create(arm, task, theta0, cost=cost)
    except RedundancyError as exc:
        return done(start_reason=str(exc), catalog_reason=f"no start: {exc}")
    unsupported = class_support(problem)
    if unsupported is not None:  # the catalog would list no classes, and its shots there are slow (minutes)
        return done(theta0=np.asarray(problem.theta0, dtype=float).copy(), catalog_reason=f"no homotopy classes: {unsupported}")
    try:
        solutions, gaps, warnings, listing = _solutions(problem)
    except Exception as exc:  # recorded: the point's other data stand
        return done(theta0=np.asarray(problem.theta0, dtype=float).copy(), catalog_reason=_describe(exc))
    optima = {k: _optimum(problem, k, steps, listing) for k in _class_list(solutions)}
    if start.optimal:
        found = [o for o in optima.values() if math.isfinite(o.r_star)]
        if not found:
            reasons = "; ".join(f"class {k}: {o.reason}" for k, o in optima.items()) or "the seed start has no classed solution"
            return done(
                start_reason=f"no class optimum from the seed start {start.theta1:.6g} to start at ({reasons})",
                catalog_reason="no optimal start",
                optima=tuple(optima.values()),
            )
        best = min(found, key=lambda o: o.r_star)
        try:
            problem = problem.with_start(best.theta0_star)
            solutions, gaps, warnings, listing = _solutions(problem)
        except Exception as exc:
            return done(theta0=best.theta0_star, catalog_reason=_describe(exc), optima=tuple(optima.values()))
        for k in _class_list(solutions):
            if k not in optima:
                optima[k] = _optimum(problem, k, steps, listing)
    return done(
        theta0=np.asarray(problem.theta0, dtype=float).copy(),
        solutions=solutions,
        optima=tuple(optima[k] for k in sorted(optima)),
        gaps=gaps,
        warnings=warnings,
    )


def warm_kernels() -> float:
    """Compile (or load from numba's disk cache) every kernel an atlas point uses; returns the seconds taken.

    One catalog and one class optimum on a small task near the paper's Task 1, so a
    worker's first real point is not charged the compilation.
    """
    tic = time.perf_counter()
    arm = PAPER.arm()
    task = CircleTask.create(0.5, 6.0)
    problem = Problem.create(arm, task, start_configuration(arm, task, PAPER.theta1_ab, elbow="up"))
    catalog(problem, samples=101)
    optimize_start(problem, 0, steps=16)
    return time.perf_counter() - tic


FOLD_MATCH = 1e-6
"""Folds of one class closer than this in the parameter are one fold (two branches meeting there)."""


@dataclasses.dataclass(frozen=True)
class AtlasFold:
    """A fold of a class's branch between two neighbouring grid points, located by ``track``."""

    homotopy_class: int
    """The class whose branch folds."""
    param: str
    """The parameter that moved between the two points: ``radius`` or ``center``."""
    value: float
    """The parameter at the fold (to 1e-6), the other one held at its grid value."""
    radius: float
    """R of the fold."""
    center: float
    """C of the fold."""
    mu: float
    """μ_f at the fold."""


@dataclasses.dataclass(frozen=True)
class FoldSearch:
    """What following the class-K branches from one grid point to its neighbour found."""

    folds: tuple[AtlasFold, ...]
    """The folds met on the way."""
    reached: int
    """Branches that reached the neighbour without folding."""
    notes: tuple[str, ...]
    """Branches lost on the way (with the reason) or that could not be seeded."""


def folds_between(problem: Problem, param: str, to: float, klass: int, mus: NDArray[np.float64]) -> FoldSearch:
    """Follow each class-``klass`` solution μ of ``problem`` while ``param`` moves to ``to``.

    Args:
        problem: The grid point with more class-K solutions (its start is held by θ₁ and the elbow).
        param: ``radius`` or ``center``.
        to: The neighbour's value of ``param``.
        klass: The class K.
        mus: μ_f of the class-K solutions at ``problem``, shape (m,).
    """
    require(param in ("radius", "center"), f"folds are looked for along radius or center, got {param!r}")
    folds: list[AtlasFold] = []
    notes: list[str] = []
    reached = 0
    for mu in np.atleast_1d(np.asarray(mus, dtype=float)):
        try:
            branch = track(problem, param, float(to), mu0=float(mu), method="newton", at_fold="stop")
        except RedundancyError as exc:
            notes.append(f"class {klass} at μ = {mu:.6g}: not seeded: {exc}")
            continue
        for event in branch.events:
            if event.kind == "fold" and any(abs(f.value - event.param) <= FOLD_MATCH for f in folds):
                continue  # two branches of the class meet at this fold: one fold
            if event.kind == "fold":
                r, c = (event.param, problem.task.center) if param == "radius" else (problem.task.radius, event.param)
                folds.append(AtlasFold(klass, param, float(event.param), float(r), float(c), float(event.mu)))
            else:
                notes.append(f"class {klass} at μ = {mu:.6g}: {event.reason}")
        reached += int(branch.complete)
    return FoldSearch(tuple(folds), reached, tuple(notes))
