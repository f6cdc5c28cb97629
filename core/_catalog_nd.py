"""Catalog for redundancy above one: the periodic solutions with μ ∈ Rⁿ⁻² in a box.

For n ≥ 4 links μ has n − 2 ≥ 2 components and the one-dimensional machinery of
:mod:`core._catalog` (sign changes of the lifted quantity λ along a line of μ) does not
apply. The roots of the periodicity error e(μ) = θ(t₁) − θ(t₀) (eq. 20) are still
isolated points: θ(t₁) lies on the (n − 2)-dimensional start fiber, so e = 0 is
n − 2 independent equations in the n − 2 unknowns μ. The search is

1. **Box.** μᵢ ∈ [−M_m, M_m] for every i (or the given bounds). The paper bounds the
   single μ of 3 links by the measure of manipulability M_m because the volume of the
   velocity ellipsoid is proportional to it (section 4). Z is orthonormal, so the
   null-space part of θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17) has speed ‖Zμ‖ = ‖μ‖; the isotropic
   analogue of |μ| ≤ M_m is the ball ‖μ‖ ≤ M_m, and the box is the smallest grid-aligned
   region that contains it (it also contains every μ = (μ₁, 0, …), the line `sweep` draws).
2. **Seeds.** A regular grid of ``samples`` points per axis (spacing
   h = (hi − lo)/(samples − 1) per axis), shot in batches of :data:`core._shoot.CHUNK`
   with the compiled :func:`core._shoot.shoot_many`.
3. **Promising seeds.** Every grid point whose H = ½‖e‖² (eq. 19) is no larger than at
   any of its 3ᵈ − 1 grid neighbours (a discrete local minimum of H: each root with a
   basin wider than the spacing makes one), the :data:`EXTRA_SEEDS` fraction of the grid
   with the smallest H, and the predicted root of every grid cell whose corners' linear
   model of e has a root near the cell (:func:`_cell_roots`, the d-dimensional analogue
   of a sign change between samples; one more batch shot).
4. **Newton.** Levenberg–Marquardt on e(μ) from each promising seed, all seeds in one
   batch per iteration: the Jacobian de/dμ (n × (n − 2)) by forward differences
   (n − 2 batched shots per seed, step 1e-6·(1 + ‖μ‖∞); the reported derivatives of the
   roots use central differences), the damped Gauss–Newton step
   (DᵀD + λ·diag(DᵀD)) δ = −Dᵀe, capped at :data:`MAX_STEP_CELLS` grid cells, accepted
   when H decreases (then λ/3, else λ·4 and the same Jacobian). A seed converges at
   E = Σ|eᵢ| < ``tol``; it *stalls* when λ grows past :data:`MAX_DAMPING` or H has not
   halved in :data:`STALL_WINDOW` iterations at E ≥ 1e-6 (a local minimum of H with
   e ≠ 0); it *leaves* the box when μ gets more than :data:`BOX_MARGIN` of the width
   outside; it *fails* when a shot at its iterate fails; it runs out at :data:`MAX_ITER`.
   A seed that comes within :data:`MERGE` spacings of another seed's iterate joins it
   (same path from there on; counted in that root's ``seeds``). A seed stopped at the
   integrator's noise floor (E < 1e-6 but not < ``tol``) is listed with a warning.
5. **De-duplication.** Converged μ within 1e-6·(1 + ‖μ‖) of each other (∞-norm) are one
   root (the one with the smallest E is kept); roots outside the box are dropped.
6. **Ranking** by r = ∫p dt (eq. 1), cheapest first.

What can be missed (stated in :attr:`CatalogND.missed`): a root none of whose seeds
reach it, i.e. one whose Levenberg–Marquardt basin contains no promising seed at the
grid spacing (typically a root closer than about one spacing to another root, or a
root in a narrow valley of H between grid points); roots in regions where the grid
shots failed; roots just outside the box. The counts of seeds that stalled, left the
box, failed or ran out are reported, so a user can refine the grid when many did.

Measured (l = (3, 2.5, 2, 1), Task 1, θ₁, θ₂ = π/4, −0.8, kinetic energy): the default
51 × 51 grid lists 38 roots, a 101 × 101 grid 63 (3 of the 38 are not among them); every
root with r < 237 is in both, the cheapest (r = 32.64) included (without the cell seeds
of step 3: 28 and 49, and only r < 180 in both). Roots of expensive, fast motions have small basins,
so the cheap end of the ranking is the reliable one; refine ``samples`` for the rest.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import require
from ._homotopy import CLOSED_TOLERANCE, HomotopyClass, class_support
from ._problem import Problem
from ._shoot import CHUNK, Cancelled, Shots, shoot_many
from ._shoot import concatenate as concatenate_shots
from ._solution import PeriodicSolution

FloatArray = NDArray[np.float64]

DEFAULT_TOLERANCE = 1e-10
"""E = Σ|θ(t₁) − θ(t₀)| a catalogued solution reaches (one that only gets below 1e-6 is listed with a warning)."""
SEED_BUDGET = 2601
"""Default number of grid seeds: ⌊SEED_BUDGET^(1/(n−2))⌋ per axis (51 × 51 for 4 links)."""
MIN_SAMPLES = 3
"""Smallest number of grid points per axis."""
EXTRA_SEEDS = 0.01
"""Fraction of the grid (the smallest H) seeded besides the discrete local minima of H."""
CELL_SEEDS = True
"""Also seed at the predicted roots of the grid cells (:func:`_cell_roots`)."""
CELL_REACH = 1.0
"""A cell's predicted root is seeded when it lies within this many cell widths of the cell centre."""
MAX_ITER = 30
"""Levenberg–Marquardt iterations per seed."""
MAX_DAMPING = 1e8
"""λ (relative to diag(DᵀD)) beyond which a seed counts as stalled."""
MAX_STEP_CELLS = 4.0
"""Largest LM step, in grid spacings (keeps a seed from jumping to a far, fast, expensive μ)."""
BOX_MARGIN = 0.1
"""A seed farther outside the box than this fraction of its width has left it."""
STALL_WINDOW = 8
"""A seed whose H is still above STALL_FACTOR times its H this many iterations ago has stalled (if E ≥ 1e-6)."""
STALL_FACTOR = 0.5
"""See :data:`STALL_WINDOW`."""
MERGE = 1e-3
"""A running seed within this many grid spacings (per axis) of another seed's iterate stops and joins it."""
DEDUP = 1e-6
"""Converged μ closer than DEDUP·(1 + ‖μ‖∞) (∞-norm) are the same root."""
FD_STEP = 1e-6
"""Finite-difference step of de/dμ (forward in the iteration, central at the roots), times 1 + ‖μ‖∞."""


@dataclasses.dataclass(frozen=True)
class SolutionND:
    """One periodic solution θ(t₁) = θ(t₀) of the n ≥ 4 catalog."""

    solution: PeriodicSolution
    """μ_f (shape (n−2,)), θ(t₀), E, r, the velocity mismatch (not zero in general), σ_min and the homotopy class
    (never defined for n ≥ 4: its ``value`` is None with the reason)."""
    paper_attracting: bool
    """Whether μ ← μ + σZᵀe (eq. 22) is drawn to μ_f for small σ (every eigenvalue of Zᵀ de/dμ has negative real part)."""
    isolation: float
    """Smallest singular value of de/dμ at μ_f (rad per unit μ): near 0 the root is close to merging with another."""
    seeds: int
    """How many promising seeds converged to this root (a measure of its basin)."""


@dataclasses.dataclass(frozen=True)
class SeedOutcomes:
    """What became of the promising seeds (each counted once)."""

    converged: int
    """Reached E < tol (or the 1e-6 listing threshold while stalling) inside the box."""
    outside: int
    """Converged to a root outside the box (not listed)."""
    stalled: int
    """Stopped at E above the threshold: a local minimum of H with e ≠ 0 or the noise floor."""
    left_box: int
    """Wandered farther than ``BOX_MARGIN`` outside the box."""
    failed: int
    """The seed's own shot failed (integration failure at an iterate)."""
    max_iter: int
    """Ran out of iterations."""


@dataclasses.dataclass(frozen=True)
class CatalogND:
    """All periodic solutions found with μ in a box, for one start configuration (n ≥ 4)."""

    solutions: tuple[SolutionND, ...]
    """Every solution found, cheapest (smallest r) first."""
    box: FloatArray
    """The searched box: row i is [lo, hi] of μᵢ, shape (n−2, 2)."""
    samples: int
    """Grid points per axis."""
    spacing: FloatArray
    """Grid spacing per axis, shape (n−2,)."""
    seeds: int
    """Grid points shot (samples^(n−2))."""
    grid_failed: int
    """Grid points whose shot failed (roots near them may be missing)."""
    promising: int
    """Seeds Newton was run from (discrete local minima of H, the lowest-H fraction, and cell-predicted roots)."""
    cell_seeds: int
    """How many of those are predicted roots of grid cells (module docstring, step 3)."""
    outcomes: SeedOutcomes
    """What became of the promising seeds."""
    missed: str
    """What this search could have missed, with the numbers."""
    mu: FloatArray
    """The grid seeds, shape (seeds, n−2)."""
    E: FloatArray
    """E at the grid seeds (NaN where the shot failed), shape (seeds,)."""
    r: FloatArray
    """r at the grid seeds, shape (seeds,)."""
    class_reason: str | None
    """Why no homotopy classes are computed (always set for n ≥ 4)."""
    warnings: tuple[str, ...]
    """Inconsistencies noticed (e.g. a root that reaches only E ≥ tol)."""
    shots: int
    """Integrations used."""
    elapsed_s: float
    """Wall time of the whole catalog."""

    @property
    def mu_range(self) -> tuple[float, float]:
        """The smallest lower and largest upper bound over the axes (for tables)."""
        return float(self.box[:, 0].min()), float(self.box[:, 1].max())

    @property
    def cheapest(self) -> SolutionND | None:
        """The solution with the smallest r, or None if none was found."""
        return self.solutions[0] if self.solutions else None


def default_samples(n_mu: int) -> int:
    """Grid points per axis for ``n_mu`` = n − 2 components: ⌊SEED_BUDGET^(1/(n−2))⌋, at least 3."""
    per_axis = math.floor(SEED_BUDGET ** (1.0 / n_mu) + 1e-9)
    return max(MIN_SAMPLES, per_axis)


def _bounds(problem: Problem, value: float | ArrayLike | None, sign: float, name: str) -> FloatArray:
    d = problem.n_mu
    if value is None:
        return np.full(d, sign * problem.manipulability)
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    require(arr.size in (1, d), f"{name} needs 1 or {d} values for a {problem.arm.n}-link arm, got {arr.size}")
    require(bool(np.all(np.isfinite(arr))), f"{name} must be finite, got {arr.tolist()}")
    return np.broadcast_to(arr, (d,)).astype(float)


def catalog_grid(
    problem: Problem,
    *,
    mu_min: float | ArrayLike | None = None,
    mu_max: float | ArrayLike | None = None,
    samples: int | None = None,
) -> tuple[FloatArray, tuple[FloatArray, ...], FloatArray]:
    """The catalog's box and grid of seeds (module docstring, steps 1 and 2), without shooting.

    Args:
        problem: A problem with n ≥ 4 links.
        mu_min: Lower bound of every μᵢ (a number) or of each (n − 2 numbers); default −M_m.
        mu_max: Upper bound likewise; default +M_m.
        samples: Grid points per axis (≥ 3); default :func:`default_samples`.

    Returns:
        The box (row i is [lo, hi] of μᵢ, shape (n−2, 2)), the grid values of each axis
        (n − 2 arrays of shape (samples,)) and the seeds, shape (samples^(n−2), n−2), the
        first axis varying slowest (``meshgrid(..., indexing="ij")``).

    Raises:
        RedundancyError: For n < 4, a bad box or a bad ``samples``.
    """
    d = problem.n_mu
    require(d >= 2, f"the catalog grid is for n ≥ 4 links (μ with ≥ 2 components), got {problem.arm.n} links")
    per_axis = default_samples(d) if samples is None else samples
    require(
        int(per_axis) == per_axis and per_axis >= MIN_SAMPLES,
        f"the catalog needs at least {MIN_SAMPLES} samples per axis, got {per_axis}",
    )
    per_axis = int(per_axis)
    lo = _bounds(problem, mu_min, -1.0, "mu_min")
    hi = _bounds(problem, mu_max, 1.0, "mu_max")
    require(bool(np.all(lo < hi)), f"the μ box needs mu_min < mu_max on every axis, got {lo.tolist()} and {hi.tolist()}")
    axes = tuple(np.linspace(lo[i], hi[i], per_axis) for i in range(d))
    seeds = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d)
    return np.stack([lo, hi], axis=1), axes, seeds


class _Shooter:
    """Batched shots in chunks, counting them and polling for cancellation."""

    def __init__(self, problem: Problem, should_stop: Callable[[], bool] | None) -> None:
        self.problem = problem
        self.should_stop = should_stop
        self.count = 0

    def __call__(self, mus: FloatArray) -> Shots:
        parts = []
        for start in range(0, max(len(mus), 1), CHUNK):
            if self.should_stop is not None and self.should_stop():
                raise Cancelled("catalog cancelled")
            parts.append(shoot_many(self.problem, mus[start : start + CHUNK]))
        self.count += len(mus)
        return concatenate_shots(parts)


def _jacobians(shooter: _Shooter, mu: FloatArray, e: FloatArray | None = None) -> tuple[FloatArray, NDArray[np.bool_]]:
    """de/dμ at each row of ``mu``: shape (m, n, d), and which rows succeeded.

    With ``e`` (the residuals at ``mu``) forward differences (d shots per row, used
    inside the iteration); without, central differences (2d shots, for the reported
    derivatives). Step FD_STEP·(1 + ‖μ‖∞).
    """
    m, d = mu.shape
    h = FD_STEP * (1.0 + np.abs(mu).max(axis=1))
    per = d if e is not None else 2 * d
    probes = np.repeat(mu, per, axis=0).reshape(m, per, d)
    for j in range(d):
        if e is not None:
            probes[:, j, j] += h
        else:
            probes[:, 2 * j, j] += h
            probes[:, 2 * j + 1, j] -= h
    shots = shooter(probes.reshape(-1, d))
    ep = shots.e.reshape(m, per, -1)
    forward = e is not None
    D = (ep - e[:, None, :]) / h[:, None, None] if forward else (ep[:, 0::2, :] - ep[:, 1::2, :]) / (2.0 * h[:, None, None])
    ok = shots.ok.reshape(m, per).all(axis=1)
    return np.transpose(D, (0, 2, 1)), ok


def _cell_roots(e: FloatArray, shape: tuple[int, ...], lo: FloatArray, spacing: FloatArray) -> FloatArray:
    """Predicted roots of e inside grid cells, from the cell's corners (shape (K, d)).

    In every cell (a hypercube of 2ᵈ grid points) e is modelled as linear: its value at
    the centre is the corners' mean and column k of de/dμ the mean over the corners on
    the upper k-face minus the lower, divided by the spacing. The least-squares root of
    that model is kept when it lies within :data:`CELL_REACH` cell widths of the centre
    and the model explains most of e there (‖e_c + Dδ‖ ≤ ½‖e_c‖): the d-dimensional
    analogue of a sign change between samples.
    """
    d = len(shape)
    grid = e.reshape(*shape, -1)
    corners = list(itertools.product((0, 1), repeat=d))
    cell = tuple(s - 1 for s in shape)
    values = np.stack([grid[tuple(slice(c, c + n) for c, n in zip(corner, cell, strict=True))] for corner in corners])
    values = values.reshape(len(corners), -1, e.shape[1])  # (2ᵈ, cells, n)
    bits = np.array(corners, dtype=float)  # (2ᵈ, d)
    centre = values.mean(axis=0)  # (cells, n)
    upper = np.einsum("ck,cmn->mnk", bits, values) / (2 ** (d - 1))
    lower = np.einsum("ck,cmn->mnk", 1.0 - bits, values) / (2 ** (d - 1))
    D = (upper - lower) / spacing  # (cells, n, d)
    good = np.all(np.isfinite(centre), axis=1) & np.all(np.isfinite(D), axis=(1, 2))
    index = np.flatnonzero(good)
    if index.size == 0:
        return np.empty((0, d))
    Dg, cg = D[index], centre[index]
    A = np.einsum("kni,knj->kij", Dg, Dg) + 1e-12 * np.eye(d)[None]
    delta = -np.linalg.solve(A, np.einsum("kni,kn->ki", Dg, cg)[:, :, None])[:, :, 0]
    residual = np.linalg.norm(cg + np.einsum("kni,ki->kn", Dg, delta), axis=1)
    near = np.all(np.abs(delta) <= CELL_REACH * spacing, axis=1) & (residual <= 0.5 * np.linalg.norm(cg, axis=1))
    origin = np.stack(np.unravel_index(index[near], cell), axis=1).astype(float)
    return lo + (origin + 0.5) * spacing + delta[near]


def _local_minima(H: FloatArray, shape: tuple[int, ...]) -> NDArray[np.bool_]:
    """Grid points whose H is ≤ every finite neighbour's (3ᵈ − 1 neighbourhood); NaN points never."""
    grid = np.where(np.isfinite(H), H, np.inf).reshape(shape)
    padded = np.pad(grid, 1, constant_values=np.inf)
    best = np.ones(shape, dtype=bool)
    for offset in itertools.product((-1, 0, 1), repeat=len(shape)):
        if not any(offset):
            continue
        window = tuple(slice(1 + o, 1 + o + s) for o, s in zip(offset, shape, strict=True))
        best &= grid <= padded[window]
    return (best & np.isfinite(grid)).reshape(-1)


_CONVERGED, _STALLED, _LEFT, _FAILED, _RUNNING, _MERGED = range(6)


def _levenberg_marquardt(
    shooter: _Shooter,
    mu0: FloatArray,
    e0: FloatArray,
    *,
    tol: float,
    spacing: FloatArray,
    box: FloatArray,
    progress: Callable[[float], None],
) -> tuple[FloatArray, FloatArray, NDArray[np.int64], NDArray[np.int64]]:
    """LM from every row of ``mu0`` at once (module docstring, step 4).

    Returns (μ, e, outcome code, index of the seed a merged seed joined (else −1)).
    """
    m, d = mu0.shape
    mu = mu0.copy()
    e = e0.copy()
    H = 0.5 * np.einsum("ij,ij->i", e, e)
    state = np.full(m, _RUNNING)
    state[np.abs(e).sum(axis=1) < tol] = _CONVERGED
    joined = np.full(m, -1)
    damping = np.full(m, 1e-3)
    D = np.full((m, e.shape[1], d), np.nan)
    fresh = np.zeros(m, dtype=bool)  # D is valid at the current μ
    history = [H.copy()]
    max_step = MAX_STEP_CELLS * spacing
    width = box[:, 1] - box[:, 0]
    lo, hi = box[:, 0] - BOX_MARGIN * width, box[:, 1] + BOX_MARGIN * width
    for it in range(MAX_ITER):
        _merge(mu, state, joined, MERGE * spacing)
        active = np.flatnonzero(state == _RUNNING)
        if active.size == 0:
            break
        progress(0.5 + 0.45 * it / MAX_ITER)
        need = active[~fresh[active]]
        if need.size:
            Dn, ok = _jacobians(shooter, mu[need], e[need])
            D[need] = Dn
            fresh[need] = True
            state[need[~ok]] = _FAILED
            active = np.flatnonzero(state == _RUNNING)
            if active.size == 0:
                break
        Da, ea = D[active], e[active]
        A = np.einsum("kni,knj->kij", Da, Da)
        g = np.einsum("kni,kn->ki", Da, ea)
        floor = 1e-12 * np.maximum(np.einsum("kii->k", A), 1e-300)[:, None]
        diag = np.maximum(np.einsum("kii->ki", A), floor)
        step = -np.linalg.solve(A + (damping[active, None] * diag)[:, :, None] * np.eye(d)[None], g[:, :, None])[:, :, 0]
        step /= np.maximum(np.abs(step / max_step).max(axis=1), 1.0)[:, None]
        trial = mu[active] + step
        shots = shooter(trial)
        H_new = np.where(shots.ok, 0.5 * np.einsum("ij,ij->i", shots.e, shots.e), np.inf)
        better = H_new < H[active]
        take = active[better]
        mu[take], e[take], H[take] = trial[better], shots.e[better], H_new[better]
        fresh[take] = False
        damping[take] = np.maximum(damping[take] / 3.0, 1e-9)
        damping[active[~better]] *= 4.0
        E = np.abs(e).sum(axis=1)
        run = state == _RUNNING
        state[run & (tol > E)] = _CONVERGED
        outside = np.any(mu < lo, axis=1) | np.any(mu > hi, axis=1)
        state[(state == _RUNNING) & outside] = _LEFT
        state[(state == _RUNNING) & (damping > MAX_DAMPING)] = _STALLED
        history.append(H.copy())
        if len(history) > STALL_WINDOW:
            slow = STALL_FACTOR * history[-1 - STALL_WINDOW] < H
            state[(state == _RUNNING) & slow & (E >= CLOSED_TOLERANCE)] = _STALLED
    return mu, e, state, joined


def _merge(mu: FloatArray, state: NDArray[np.int64], joined: NDArray[np.int64], radius: FloatArray) -> None:
    """Stop each running seed within ``radius`` (per axis) of a converged seed or an earlier running one; it joins that seed."""
    for i in np.flatnonzero(state == _RUNNING):
        lead = np.flatnonzero((state == _CONVERGED) | ((state == _RUNNING) & (np.arange(state.size) < i)))
        if lead.size == 0:
            continue
        close = np.all(np.abs(mu[lead] - mu[i]) <= radius, axis=1)
        if np.any(close):
            state[i] = _MERGED
            joined[i] = lead[np.argmax(close)]


def _resolve(state: NDArray[np.int64], joined: NDArray[np.int64]) -> NDArray[np.int64]:
    """The seed each seed's fate is decided by (itself, or the end of its chain of merges)."""
    owner = np.arange(state.size)
    for i in range(state.size):
        j = i
        while state[j] == _MERGED:
            j = int(joined[j])
        owner[i] = j
    return owner


def catalog_nd(
    problem: Problem,
    *,
    mu_min: float | ArrayLike | None = None,
    mu_max: float | ArrayLike | None = None,
    samples: int | None = None,
    tol: float = DEFAULT_TOLERANCE,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float], None] | None = None,
) -> CatalogND:
    """The periodic solutions with μ in the box [mu_min, mu_max]ⁿ⁻² (default [−M_m, M_m] per axis).

    The search is documented in the module docstring: a grid of seeds, Levenberg–Marquardt
    from every promising seed, de-duplication, ranking by r, and a statement of what
    could have been missed (:attr:`CatalogND.missed`).

    Args:
        problem: A problem with n ≥ 4 links (μ has n − 2 ≥ 2 components).
        mu_min: Lower bound of every μᵢ (a number) or of each (n − 2 numbers); default −M_m.
        mu_max: Upper bound likewise; default +M_m.
        samples: Grid points per axis (≥ 3); default :func:`default_samples` (51 for 4 links).
        tol: E every clean solution reaches (default 1e-10); a root that stalls
            between ``tol`` and 1e-6 is listed with a warning.
        should_stop: Polled between batches; True raises :class:`Cancelled`.
        progress: Told the fraction done (0..1).

    Raises:
        RedundancyError: For n < 4, a bad box or a bad ``samples``.
    """
    tic = time.perf_counter()
    d = problem.n_mu
    require(d >= 2, f"catalog_nd is for n ≥ 4 links (μ with ≥ 2 components), got {problem.arm.n} links")
    require(math.isfinite(tol) and tol > 0, f"the tolerance must be positive, got {tol}")
    per_axis = default_samples(d) if samples is None else samples
    require(
        int(per_axis) == per_axis and per_axis >= MIN_SAMPLES,
        f"the catalog needs at least {MIN_SAMPLES} samples per axis, got {per_axis}",
    )
    per_axis = int(per_axis)
    require(per_axis**d <= 2_000_000, f"{per_axis}^{d} = {per_axis**d} grid seeds is too many (at most 2,000,000)")
    box, _, seeds = catalog_grid(problem, mu_min=mu_min, mu_max=mu_max, samples=per_axis)
    lo, hi = box[:, 0], box[:, 1]
    report = progress or (lambda _f: None)
    shooter = _Shooter(problem, should_stop)
    warnings: list[str] = []

    spacing = (hi - lo) / (per_axis - 1)
    grid = shooter(seeds)
    report(0.4)
    H = np.where(grid.ok, 0.5 * np.einsum("ij,ij->i", grid.e, grid.e), np.nan)
    chosen = _local_minima(H, (per_axis,) * d)
    finite = np.flatnonzero(np.isfinite(H))
    extra = max(1, math.ceil(EXTRA_SEEDS * seeds.shape[0]))
    chosen[finite[np.argsort(H[finite], kind="stable")[:extra]]] = True
    start = np.flatnonzero(chosen)
    cell_mu = _cell_roots(grid.e, (per_axis,) * d, lo, spacing)
    cell_shots = shooter(cell_mu) if CELL_SEEDS and cell_mu.shape[0] else None
    report(0.5)
    mu0, e0 = seeds[start], grid.e[start]
    if cell_shots is not None:
        mu0 = np.vstack([mu0, cell_mu[cell_shots.ok]])
        e0 = np.vstack([e0, cell_shots.e[cell_shots.ok]])
    mu, e, state, joined = _levenberg_marquardt(shooter, mu0, e0, tol=tol, spacing=spacing, box=box, progress=report)
    owner = _resolve(state, joined)
    E = np.abs(e).sum(axis=1)
    listable = (state == _CONVERGED) | (((state == _STALLED) | (state == _RUNNING)) & (E < CLOSED_TOLERANCE))
    inside = np.all((mu >= lo - DEDUP * (1 + np.abs(lo))) & (mu <= hi + DEDUP * (1 + np.abs(hi))), axis=1)
    fate = np.where(listable & inside, 0, np.where(listable, 1, 2 + state))[owner]
    outcomes = SeedOutcomes(
        converged=int(np.sum(fate == 0)),
        outside=int(np.sum(fate == 1)),
        stalled=int(np.sum(fate == 2 + _STALLED)),
        left_box=int(np.sum(fate == 2 + _LEFT)),
        failed=int(np.sum(fate == 2 + _FAILED)),
        max_iter=int(np.sum(fate == 2 + _RUNNING)),
    )

    roots: list[tuple[FloatArray, float, int]] = []  # (μ, E, seeds)
    heads = np.flatnonzero(listable & inside)
    basin = np.bincount(owner, minlength=state.size)
    for k in heads[np.argsort(E[heads], kind="stable")]:
        for j, (m_j, e_j, c_j) in enumerate(roots):
            if np.abs(mu[k] - m_j).max() <= DEDUP * (1.0 + np.abs(m_j).max()):
                roots[j] = (m_j, e_j, c_j + int(basin[k]))
                break
        else:
            roots.append((mu[k].copy(), float(E[k]), int(basin[k])))
    report(0.95)
    solutions = _measure(shooter, problem, roots, tol, warnings)
    missed = _missed_statement(per_axis, spacing, seeds.shape[0], int(np.sum(~grid.ok)), mu0.shape[0], outcomes)
    report(1.0)
    return CatalogND(
        solutions=tuple(solutions),
        box=box,
        samples=per_axis,
        spacing=spacing,
        seeds=int(seeds.shape[0]),
        grid_failed=int(np.sum(~grid.ok)),
        promising=int(mu0.shape[0]),
        cell_seeds=int(mu0.shape[0] - start.size),
        outcomes=outcomes,
        missed=missed,
        mu=seeds,
        E=np.where(grid.ok, grid.E, np.nan),
        r=grid.r,
        class_reason=class_support(problem),
        warnings=tuple(warnings),
        shots=shooter.count,
        elapsed_s=time.perf_counter() - tic,
    )


def _measure(
    shooter: _Shooter, problem: Problem, roots: list[tuple[FloatArray, float, int]], tol: float, warnings: list[str]
) -> list[SolutionND]:
    """Shoot every root once more, with its Jacobian, and rank by r."""
    if not roots:
        return []
    mus = np.array([m for m, _, _ in roots])
    shots = shooter(mus)
    D, ok = _jacobians(shooter, mus)
    reason = class_support(problem)
    out: list[SolutionND] = []
    for k, (m, _, count) in enumerate(roots):
        if not shots.ok[k]:
            warnings.append(f"the root at μ = {np.round(m, 9).tolist()} failed to integrate again; dropped")
            continue
        if not shots.E[k] < tol:
            warnings.append(f"the root at μ = {np.round(m, 9).tolist()} reaches only E = {shots.E[k]:.3g} (tol {tol:g})")
        if ok[k]:
            eig = np.linalg.eigvals(problem.Z.T @ D[k])
            attracting = bool(np.all(eig.real < 0))
            isolation = float(np.linalg.svd(D[k], compute_uv=False).min())
        else:
            attracting, isolation = False, math.nan
        out.append(
            SolutionND(
                solution=PeriodicSolution(
                    mu=m,
                    theta0=problem.theta0.copy(),
                    E=float(shots.E[k]),
                    r=float(shots.r[k]),
                    velocity_mismatch=float(shots.velocity_mismatch[k]),
                    min_singular_value=float(shots.min_singular_value[k]),
                    homotopy_class=HomotopyClass(None, reason, math.nan, math.nan, 0),
                ),
                paper_attracting=attracting,
                isolation=isolation,
                seeds=count,
            )
        )
    out.sort(key=lambda s: s.solution.r)
    return out


def _missed_statement(per_axis: int, spacing: FloatArray, seeds: int, grid_failed: int, promising: int, o: SeedOutcomes) -> str:
    """The sentence of :attr:`CatalogND.missed`."""
    h = ", ".join(f"{v:.4g}" for v in spacing)
    lost = o.stalled + o.left_box + o.failed + o.max_iter
    return (
        f"roots whose Levenberg–Marquardt basin holds no promising seed of the {per_axis}-per-axis grid "
        f"(spacing {h}) can be missing, typically a root within about one spacing of another; "
        f"{grid_failed} of {seeds} grid shots failed (roots near them may be missing); "
        f"of {promising} promising seeds {o.converged} converged in the box, {o.outside} outside it, and {lost} did not: "
        f"{o.stalled} stalled at E > 1e-6, {o.left_box} left the box, {o.failed} failed to integrate, "
        f"{o.max_iter} ran out of iterations"
    )
