"""The search for μ that closes the cycle: the paper's iteration and Gauss–Newton.

``paper`` is eqs. (21)–(22) exactly: μ_{k+1} = μ_k + σ Zᵀe_k, halving σ whenever
H = ½‖e‖² (eq. 19) fails to decrease. It stops at E < tol (converged), when it
stalls, or after ``max_iter``.

``newton`` is Gauss–Newton on the periodicity residual e(μ) with a central-difference
Jacobian de/dμ from batched shots and backtracking on H; it is verified by E too.

Both accept E < max(tol, E_floor), E_floor the integrator's noise floor of E at the
current shot (:mod:`core._tolerance`): a tolerance below what the integrator can
resolve ends the search at the floor ("converged at the noise floor") instead of
stalling there. To reach a smaller *true* E, search a problem with a tighter
``integrator_tol``.

A stalled search says why (:attr:`SearchResult.stall_kind`), from measurements at the
point where it stopped, not from how it stopped:

* ``"trap"`` (paper): ‖Zᵀe‖ ≤ :data:`TRAP_RATIO`·‖e‖ with E above tolerance, the paper's
  eq. (23) satisfied by a μ that is not a solution (section 3 after eq. 23);
* ``"stationary"`` (newton): ‖(de/dμ)ᵀe‖ ≤ TRAP_RATIO·‖de/dμ‖‖e‖, a stationary point of
  H (a local minimum or saddle) that is not a solution: the Gauss–Newton analogue;
* ``"uphill"``: the step direction increases H to first order: dH/dσ > 0, measured by
  a central difference of e along it. For the paper's iteration this means Zᵀe is not
  a descent direction: eq. (22) assumes de/dμ ≈ −Z, and here Zᵀ(de/dμ) is far from −I.
  No σ can help, however large Zᵀe is;
* ``"sigma_underflow"``: σ (or the Gauss–Newton step factor) shrank below
  :data:`SIGMA_FLOOR`, or σZᵀe fell below the round-off of μ, although the direction is
  not uphill: E is at the integrator's noise floor (within :data:`NOISE_MARGIN` of its floor), the
  shots along the direction fail, or H curves up within the shortest step tried.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import distinct, require
from ._problem import Problem
from ._shoot import Cancelled, Shot, shoot, shoot_many
from ._tolerance import accepted, floor_of

FloatArray = NDArray[np.float64]
Method = Literal["paper", "newton"]
METHODS: tuple[str, ...] = get_args(Method)
Status = Literal["converged", "stalled", "max_iter", "failed"]
StallKind = Literal["trap", "stationary", "uphill", "sigma_underflow"]
STALL_KINDS: tuple[str, ...] = get_args(StallKind)

STALL_RATIO = 1e-9
"""‖Zᵀe‖ ≤ STALL_RATIO·‖e‖ with E above tolerance stops the paper's iteration at once (its trap)."""
TRAP_RATIO = 1e-6
"""A stall with ‖Zᵀe‖ ≤ TRAP_RATIO·‖e‖ (paper) or ‖(de/dμ)ᵀe‖ ≤ TRAP_RATIO·‖de/dμ‖‖e‖ (newton) is a trap / stationary point."""
SIGMA_FLOOR = 1e-12
"""Halving σ below this without decreasing H also counts as stalled."""
NOISE_MARGIN = 10.0
"""A stall with E below NOISE_MARGIN × the integrator's noise floor (:func:`core._tolerance.floor_of`) is put
down to that noise (σ underflow), not to the problem: changes of H there are the integrator's error."""


@dataclasses.dataclass(frozen=True)
class SearchStep:
    """One accepted iterate of a search."""

    k: int
    """Iteration number (0 is the initial guess μ₀)."""
    mu: FloatArray
    """μ_k, shape (n−2,)."""
    H: float
    """H_k = ½‖e_k‖² (eq. 19)."""
    sigma: float
    """σ used to reach μ_k (paper) or the backtracking factor (newton)."""
    E: float
    """E_k = Σᵢ |e_k,i|."""


@dataclasses.dataclass(frozen=True)
class SearchResult:
    """Outcome of :func:`search`."""

    status: Status
    """``converged`` (E < tol), ``stalled`` (trap), ``max_iter`` or ``failed``."""
    shot: Shot
    """The shot at the final μ (μ_f)."""
    history: tuple[SearchStep, ...]
    """Every accepted iterate, starting with μ₀."""
    shots: int
    """How many integrations the search used."""
    message: str
    """A sentence saying why the search stopped."""
    accepted_tol: float = float("nan")
    """The E the search accepted at μ_f: max(tol, the integrator's noise floor there) (:mod:`core._tolerance`)."""
    stall_kind: StallKind | None = None
    """Why a ``stalled`` search stalled: ``trap``, ``stationary``, ``uphill`` or ``sigma_underflow`` (module docstring)."""

    @property
    def mu_f(self) -> FloatArray:
        """The final μ, shape (n−2,)."""
        return self.shot.solution.mu

    @property
    def converged(self) -> bool:
        """Whether the cycle closes to tolerance."""
        return self.status == "converged"

    @property
    def iterations(self) -> int:
        """Number of accepted updates of μ."""
        return len(self.history) - 1


def search(
    problem: Problem,
    mu0: ArrayLike = 0.0,
    *,
    sigma: float = 0.5,
    tol: float = 1e-8,
    max_iter: int = 200,
    method: str = "paper",
    should_stop: Callable[[], bool] | None = None,
) -> SearchResult:
    """Find μ_f with θ(t₁) = θ(t₀) from the initial guess ``mu0``.

    Args:
        problem: Arm, task, cost and start.
        mu0: Initial μ₀ (a number for 3 links).
        sigma: Initial step factor σ ∈ (0, 1) of eq. (22) (paper method only).
        tol: Stop when E = Σ|eᵢ| falls below this.
        max_iter: Largest number of accepted updates.
        method: ``"paper"`` (eqs. 21–22) or ``"newton"``.
        should_stop: Polled between shots; returning True raises :class:`Cancelled`.
    """
    require(method in METHODS, f"method must be one of {', '.join(METHODS)}, got {method!r}")
    require(np.isfinite(sigma) and 0.0 < sigma < 1.0, f"σ must lie in (0, 1), got {sigma}")
    require(np.isfinite(tol) and tol > 0.0, f"the tolerance must be positive, got {tol}")
    require(int(max_iter) == max_iter and max_iter >= 1, f"max_iter must be a positive integer, got {max_iter}")
    mu = problem.mu_vector(mu0)
    run = _paper if method == "paper" else _newton
    return run(problem, mu, sigma=float(sigma), tol=float(tol), max_iter=int(max_iter), should_stop=should_stop)


class _Counter:
    """Counts shots and polls for cancellation."""

    def __init__(self, problem: Problem, should_stop: Callable[[], bool] | None) -> None:
        self.problem = problem
        self.should_stop = should_stop
        self.count = 0

    def shoot(self, mu: FloatArray) -> Shot:
        if self.should_stop is not None and self.should_stop():
            raise Cancelled("search cancelled")
        self.count += 1
        return shoot(self.problem, mu)


def _paper(
    problem: Problem, mu: FloatArray, *, sigma: float, tol: float, max_iter: int, should_stop: Callable[[], bool] | None
) -> SearchResult:
    counter = _Counter(problem, should_stop)
    current = counter.shoot(mu)
    history = [SearchStep(0, mu, current.H, sigma, current.solution.E)]

    def done(status: Status, message: str, kind: StallKind | None = None) -> SearchResult:
        return SearchResult(status, current, tuple(history), counter.count, message, goal(current), kind)

    def goal(shot: Shot) -> float:
        return accepted(problem, tol, shot.steps, mu_scale=float(np.abs(shot.solution.mu).max()))

    if not current.solution.ok:
        return done("failed", f"the shot at μ₀ failed: {current.solution.reason}")
    for k in range(1, max_iter + 1):
        if goal(current) > current.solution.E:
            return done("converged", _converged(current.solution.E, tol, goal(current), k - 1))
        g = problem.Z.T @ current.e  # Zᵀe_k, eq. (22)
        if np.linalg.norm(g) <= STALL_RATIO * np.linalg.norm(current.e):
            return done("stalled", *_diagnose(problem, counter, current, g, "paper", f"Zᵀe = 0 at E = {current.solution.E:.3g}"))
        while True:
            candidate = counter.shoot(current.solution.mu + sigma * g)
            if candidate.solution.ok and candidate.H <= current.H:
                break
            sigma *= 0.5
            if sigma < SIGMA_FLOOR:
                why = f"H cannot decrease along Zᵀe (σ < {SIGMA_FLOOR:g}) at E = {current.solution.E:.3g}"
                return done("stalled", *_diagnose(problem, counter, current, g, "paper", why))
        if np.array_equal(candidate.solution.mu, current.solution.mu):
            why = f"μ no longer moves (σZᵀe below round-off) at E = {current.solution.E:.3g}"
            return done("stalled", *_diagnose(problem, counter, current, g, "paper", why, moved=False))
        current = candidate
        history.append(SearchStep(k, current.solution.mu, current.H, sigma, current.solution.E))
    if goal(current) > current.solution.E:
        return done("converged", _converged(current.solution.E, tol, goal(current), max_iter))
    return done("max_iter", f"E = {current.solution.E:.3g} after {max_iter} iterations (tolerance {tol:g})")


def _newton(
    problem: Problem, mu: FloatArray, *, sigma: float, tol: float, max_iter: int, should_stop: Callable[[], bool] | None
) -> SearchResult:
    del sigma  # Gauss–Newton picks its own step length
    counter = _Counter(problem, should_stop)
    current = counter.shoot(mu)
    history = [SearchStep(0, mu, current.H, 1.0, current.solution.E)]

    sensitivity = 0.0  # ‖de/dμ‖, once known

    def goal(shot: Shot) -> float:
        return accepted(problem, tol, shot.steps, sensitivity, float(np.abs(shot.solution.mu).max()))

    def done(status: Status, message: str, kind: StallKind | None = None) -> SearchResult:
        return SearchResult(status, current, tuple(history), counter.count, message, goal(current), kind)

    if not current.solution.ok:
        return done("failed", f"the shot at μ₀ failed: {current.solution.reason}")
    k_mu = problem.n_mu
    for k in range(1, max_iter + 1):
        if goal(current) > current.solution.E:
            return done("converged", _converged(current.solution.E, tol, goal(current), k - 1))
        if should_stop is not None and should_stop():
            raise Cancelled("search cancelled")
        h = 1e-6 * (1.0 + float(np.abs(current.solution.mu).max()))
        probes = np.repeat(current.solution.mu[None, :], 2 * k_mu, axis=0)
        for j in range(k_mu):
            probes[2 * j, j] += h
            probes[2 * j + 1, j] -= h
        fd = shoot_many(problem, probes)
        counter.count += 2 * k_mu
        if not np.all(fd.ok):
            return done("failed", f"a shot next to μ = {current.solution.mu.tolist()} failed: {fd.failed}")
        D = (fd.e[0::2] - fd.e[1::2]).T / (2 * h)  # de/dμ, shape (n, n−2)
        sensitivity = float(np.linalg.norm(D, 2))
        if goal(current) > current.solution.E:
            return done("converged", _converged(current.solution.E, tol, goal(current), k - 1))
        step, *_ = np.linalg.lstsq(D, -current.e, rcond=None)
        if np.linalg.norm(D.T @ current.e) <= STALL_RATIO * np.linalg.norm(D) * np.linalg.norm(current.e):
            why = f"(de/dμ)ᵀe = 0 at E = {current.solution.E:.3g}"
            return done("stalled", *_diagnose(problem, counter, current, step, "newton", why, gradient=D.T @ current.e, D=D))
        factor = 1.0
        while True:
            candidate = counter.shoot(current.solution.mu + factor * step)
            if candidate.solution.ok and candidate.H < current.H:
                break
            factor *= 0.5
            if factor < SIGMA_FLOOR:
                E = current.solution.E
                why = f"no step along the Gauss–Newton direction decreases H (factor < {SIGMA_FLOOR:g}) at E = {E:.3g}"
                return done("stalled", *_diagnose(problem, counter, current, step, "newton", why, gradient=D.T @ current.e, D=D))
        current = candidate
        history.append(SearchStep(k, current.solution.mu, current.H, factor, current.solution.E))
    if goal(current) > current.solution.E:
        return done("converged", _converged(current.solution.E, tol, goal(current), max_iter))
    return done("max_iter", f"E = {current.solution.E:.3g} after {max_iter} iterations (tolerance {tol:g})")


def _converged(E: float, tol: float, goal: float, iterations: int) -> str:
    """The converged message; says so when the tolerance was raised to the integrator's noise floor."""
    if goal > tol:
        e, g = distinct(E, goal)
        return (
            f"E = {e} < {g} after {iterations} iterations: the integrator's noise floor, "
            f"above the requested {tol:g} (tighten the integrator to go lower)"
        )
    e, t = distinct(E, tol)
    return f"E = {e} < {t} after {iterations} iterations"


def _diagnose(
    problem: Problem,
    counter: _Counter,
    current: Shot,
    direction: FloatArray,
    method: str,
    why: str,
    *,
    moved: bool = True,
    gradient: FloatArray | None = None,
    D: FloatArray | None = None,
) -> tuple[str, StallKind]:
    """(message, stall kind) of a search that stopped at ``current`` (module docstring).

    ``direction`` is the step it could not take (Zᵀe, or the Gauss–Newton step, shape
    (n−2,)); ``gradient`` and ``D`` are (de/dμ)ᵀe and de/dμ for newton. Uses two extra
    shots for the slope dH/dσ along the direction.
    """
    e_norm = float(np.linalg.norm(current.e))
    noise = NOISE_MARGIN * floor_of(problem, current.steps, mu_scale=float(np.abs(current.solution.mu).max()))
    if noise > current.solution.E:
        return f"{why}: E is at the integrator's noise floor (< {noise:.2g}); σ underflow, not a trap", "sigma_underflow"
    if method == "paper":
        ratio = float(np.linalg.norm(direction)) / e_norm
        if ratio <= TRAP_RATIO:
            return f"{why}: ‖Zᵀe‖ = {ratio:.2g}·‖e‖ ≈ 0 but e ≠ 0, the paper's trap (eq. 23 with e ≠ 0)", "trap"
        size = f"‖Zᵀe‖ = {ratio:.2g}·‖e‖, not a trap"
    else:
        assert gradient is not None and D is not None
        ratio = float(np.linalg.norm(gradient)) / (float(np.linalg.norm(D)) * e_norm)
        if ratio <= TRAP_RATIO:
            return f"{why}: a stationary point of H that is not a solution (‖(de/dμ)ᵀe‖ = {ratio:.2g}·‖de/dμ‖‖e‖)", "stationary"
        size = f"‖(de/dμ)ᵀe‖ = {ratio:.2g}·‖de/dμ‖‖e‖, not a stationary point"
    if not moved:
        return f"{why} ({size}): σ underflow", "sigma_underflow"
    length = float(np.linalg.norm(direction))
    h = 1e-6 * (1.0 + float(np.abs(current.solution.mu).max()))
    probes = current.solution.mu[None, :] + np.array([[h], [-h]]) * (direction / length)[None, :]
    shots = shoot_many(problem, probes)
    counter.count += 2
    if not np.all(shots.ok):
        return f"{why} ({size}): the shots along the step fail; σ underflow", "sigma_underflow"
    slope = float(current.e @ (shots.e[0] - shots.e[1])) / (2 * h) * length  # dH/dσ at σ = 0
    if slope > 0:
        if method == "paper":
            return (
                f"{why}: Zᵀe points uphill (dH/dσ = {slope:.3g} > 0; {size}): eq. (22) assumes de/dμ ≈ −Z, "
                "which fails here (Gauss–Newton may get past it)",
                "uphill",
            )
        return f"{why}: the Gauss–Newton step points uphill (dH/dσ = {slope:.3g} > 0; {size})", "uphill"
    return f"{why} although the step is downhill to first order (dH/dσ = {slope:.3g}; {size}): σ underflow", "sigma_underflow"
