"""The periodic optimum of one homotopy class or of every class at once, and every class followed round the fiber.

:func:`core._optimum_classes.optimize_start` follows one class round the start fiber and then
refines the minima of its r(s). Following K classes one after another builds every start
θ₀(s) of the scan K times and shoots each class's corrector batches in separate compiled
calls, although the kernel shoots any number of lanes in one call.

:func:`scan_classes` and :func:`optimize_classes` run the classes' generators of
:mod:`core._optimum_fast` in lockstep (every round's requests of one integrator tolerance in
one compiled call). Each class keeps its own predictor, halving and class check, so its path
is the one :func:`core._continuation.continue_class` computes on the same s grid, to the
corrector's accuracy; a class the lockstep cannot follow (a step that fails down to the last
halving, a seed that does not close) is followed alone by ``continue_class``, so its failure
message is that path's.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ._continuation import Continuation, continue_class, seed_solution
from ._errors import require
from ._optimum import SCAN_STEPS, SEARCH_TOL, PeriodicOptimum
from ._optimum_fast import _lockstep, _Scan, _scan, optimize_fast
from ._problem import Problem

if TYPE_CHECKING:
    from ._catalog import Catalog

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class ClassOptima(Mapping[int, PeriodicOptimum]):
    """:func:`optimize_classes`' answer: a mapping class → optimum, and the classes that have none."""

    optima: dict[int, PeriodicOptimum]
    """Each class's optimum, by class, in the order asked."""
    failed: dict[int, str]
    """Why a class asked for has no optimum (class → the reason); these classes are not in ``optima``."""

    def __getitem__(self, klass: int) -> PeriodicOptimum:
        return self.optima[klass]

    def __iter__(self) -> Iterator[int]:
        return iter(self.optima)

    def __len__(self) -> int:
        return len(self.optima)


def optimize_start(
    problem: Problem,
    klass: int = 0,
    *,
    steps: int = SCAN_STEPS,
    progress: Callable[[float], None] | None = None,
    listing: Catalog | None = None,
) -> PeriodicOptimum:
    """Minimise r over the start fiber within homotopy class ``klass`` (the fully periodic solution).

    Steps (1)–(4) of the module docstring run in lockstep with few compiled calls
    (:func:`core._optimum_fast.optimize_fast`); a class that fails there is done by
    :func:`core._optimum.optimize_scanned`, which halves failed continuation steps and says why it
    stops. Arguments and errors as ``optimize_scanned``.
    """
    require(problem.arm.n == 3, f"optimising the start along its fiber needs 3 links, got {problem.arm.n}")
    require(int(klass) == klass, f"the homotopy class must be an integer, got {klass}")
    return optimize_fast(problem, [int(klass)], steps=steps, listing=listing, progress=progress)[int(klass)]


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

    Each result is ``continue_class(problem, klass=K, steps=steps, tol=tol, listing=listing)`` on the same s grid
    to the corrector's accuracy (not bit for bit: the lockstep's corrector uses follower lanes); ``elapsed_s``
    is the joint scan's.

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
    seeds = {k: seed_solution(problem, klass=k, tol=tol, listing=listing)[0] for k in wanted}
    scans = _lockstep(problem, {k: _scan(problem, k, seeds[k], int(steps), tol) for k in wanted})
    out: dict[int, Continuation] = {}
    for k in wanted:
        scan = scans[k]
        if isinstance(scan, _Scan):
            out[k] = dataclasses.replace(scan.continuation, elapsed_s=time.perf_counter() - tic)
        else:  # continue_class halves, fails or stops as the single-class path does, with its message
            out[k] = continue_class(problem, klass=k, steps=int(steps), tol=tol, listing=listing)
    if progress is not None:
        progress(1.0)
    return out


def optimize_classes(
    problem: Problem,
    classes: Sequence[int] | None = None,
    *,
    steps: int = SCAN_STEPS,
    listing: Catalog | None = None,
    progress: Callable[[float], None] | None = None,
) -> ClassOptima:
    """:func:`core._optimum_classes.optimize_start` of every class in ``classes``, all in lockstep (:mod:`core._optimum_fast`).

    Args:
        problem: Arm, task, cost and the given start θ(t₀) (3 links).
        classes: The homotopy classes (default: every class of the catalog at the given start).
        steps: Continuation steps once around the fiber.
        listing: A catalog of the given start already computed (else one is built, once).
        progress: Told the fraction done.

    Returns:
        Each class's optimum, by class, in the order asked (as ``optimize_start`` returns it; ``elapsed_s``
        is an equal share of the whole); a class without one (``optimize_start`` would raise: say, no minimum
        of r(s) on the part of the fiber its continuation reached) is in ``failed`` with the reason instead,
        so one such class does not lose the others.

    Raises:
        RedundancyError: For classes the catalog does not list, repeated or non-integer classes.
    """
    require(problem.arm.n == 3, f"optimising the start along its fiber needs 3 links, got {problem.arm.n}")
    if listing is None:
        from ._catalog import catalog

        m = problem.manipulability
        listing = catalog(problem, mu_min=-m, mu_max=m, tol=SEARCH_TOL)
    if classes is None:
        classes = list(listing.classes)
    failed: dict[int, str] = {}
    optima = optimize_fast(problem, list(classes), steps=steps, listing=listing, progress=progress, failed=failed)
    return ClassOptima(optima=optima, failed=failed)
