"""Shooting (section 3): integrate eq. (10)/(11) over one period for given μ."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernel
from ._errors import STATUS_OK, RedundancyError, failure_reason, require
from ._problem import Problem
from ._solution import PeriodicSolution

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

TOLERANCE: float = _kernel.DEFAULT_TOL
"""Default rtol = atol of the compiled DOP853 (agrees with solve_ivp at 1e-12 to < 1e-8 in θ(t₁));
a problem's own ``integrator_tol`` (:mod:`core._tolerance`) is what a shot uses."""
MAX_STEPS = 20_000
"""Step budget of one shot; more means the motion is too fast to follow."""
SINGULAR_FLOOR = 1e-5
"""σ_min(J) below this (times the arm's total length) marks a shot as singular."""
CHUNK = 256
"""Samples per compiled call in a sweep (the granularity of progress and cancel)."""


class Cancelled(Exception):
    """Raised inside a sweep or search when its ``should_stop`` callback says so."""


@dataclasses.dataclass(frozen=True)
class Shots:
    """Results of shooting a batch of μ values (rows of ``mu``)."""

    mu: FloatArray
    """Null-space parameters, shape (N, n−2)."""
    theta1: FloatArray
    """θ(t₁), shape (N, n); NaN where the shot failed."""
    theta_dot1: FloatArray
    """θ̇(t₁), shape (N, n); NaN where the shot failed."""
    e: FloatArray
    """Periodicity error e = θ(t₁) − θ(t₀) (eq. 20), shape (N, n)."""
    E: FloatArray
    """E = Σᵢ |eᵢ| (section 4), shape (N,)."""
    r: FloatArray
    """Cost r = ∫ p dt (eq. 1), shape (N,)."""
    velocity_mismatch: FloatArray
    """‖θ̇(t₁) − θ̇(t₀)‖, shape (N,)."""
    min_singular_value: FloatArray
    """Smallest σ_min(J) met along the way, shape (N,)."""
    status: IntArray
    """Integrator status codes (0 = success), shape (N,)."""
    steps: IntArray
    """Accepted and rejected DOP853 steps, shape (N,)."""

    @property
    def ok(self) -> NDArray[np.bool_]:
        """Which samples integrated successfully."""
        return self.status == STATUS_OK

    @property
    def failed(self) -> list[str | None]:
        """The failure reason of each sample (``None`` where it succeeded)."""
        return [failure_reason(int(s)) for s in self.status]

    def __len__(self) -> int:
        return int(self.mu.shape[0])

    @classmethod
    def from_ends(
        cls,
        problem: Problem,
        mu: FloatArray,
        state: FloatArray,
        status: IntArray,
        steps: IntArray,
        min_singular_value: FloatArray,
    ) -> Shots:
        """The shots of the rows of ``mu`` from their end states (θ(t₁), θ̇(t₁), r), shape (N, 2n+1).

        Rows whose ``status`` is not success are set to NaN (in ``state`` too).
        """
        n = problem.arm.n
        state[status != STATUS_OK] = np.nan
        theta1, theta_dot1 = state[:, :n], state[:, n : 2 * n]
        e = theta1 - problem.theta0
        theta_dot0 = problem.theta_dot_particular[None, :] - mu @ problem.Z.T
        return cls(
            mu=mu,
            theta1=theta1,
            theta_dot1=theta_dot1,
            e=e,
            E=np.abs(e).sum(axis=1),
            r=state[:, 2 * n].copy(),
            velocity_mismatch=np.linalg.norm(theta_dot1 - theta_dot0, axis=1),
            min_singular_value=min_singular_value,
            status=status,
            steps=steps,
        )

    def rows(self, part: slice | NDArray[np.intp]) -> Shots:
        """The shots of the rows ``part``."""
        return Shots(**{f.name: getattr(self, f.name)[part] for f in dataclasses.fields(Shots)})

    def row(self, i: int, problem: Problem) -> Shot:
        """Row ``i`` as the :class:`Shot` that :func:`shoot` returns for its μ (shot from ``problem``)."""
        mu = problem.mu_vector(self.mu[i])
        return Shot(
            solution=PeriodicSolution(
                mu=mu,
                theta0=problem.theta0.copy(),
                E=float(self.E[i]),
                r=float(self.r[i]),
                velocity_mismatch=float(self.velocity_mismatch[i]),
                min_singular_value=float(self.min_singular_value[i]),
                status=int(self.status[i]),
            ),
            theta_dot0=problem.theta_dot0(mu),
            theta1=self.theta1[i],
            theta_dot1=self.theta_dot1[i],
            e=self.e[i],
            steps=int(self.steps[i]),
        )


@dataclasses.dataclass(frozen=True)
class Shot:
    """One shot: its :class:`PeriodicSolution` and the end state, plus the trajectory on request."""

    solution: PeriodicSolution
    """μ, θ(t₀), E, r, the velocity mismatch, σ_min and the integrator status (no homotopy class)."""
    theta_dot0: FloatArray
    """θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17), shape (n,)."""
    theta1: FloatArray
    """θ(t₁), shape (n,)."""
    theta_dot1: FloatArray
    """θ̇(t₁), shape (n,)."""
    e: FloatArray
    """e = θ(t₁) − θ(t₀) (eq. 20), shape (n,)."""
    steps: int
    """DOP853 steps taken."""
    t: FloatArray | None = None
    """Sample times of the trajectory, shape (T,), if requested."""
    theta: FloatArray | None = None
    """θ(t) at ``t``, shape (T, n), if requested."""
    theta_dot: FloatArray | None = None
    """θ̇(t) at ``t``, shape (T, n), if requested."""
    cost_so_far: FloatArray | None = None
    """∫₀ᵗ p dt at ``t``, shape (T,), if requested."""

    @property
    def H(self) -> float:
        """H = ½‖e‖² (eq. 19)."""
        return 0.5 * float(self.e @ self.e)


def _kernel_options(problem: Problem, max_steps: int) -> tuple[object, ...]:
    """The arm, task, cost and accuracy arguments every kernel entry point takes, in order.

    The step budget grows as the tolerance tightens (DOP853 is 8th order: steps ∝ tol^(−1/8)).
    """
    max_steps = int(max_steps * max(1.0, (TOLERANCE / problem.integrator_tol) ** 0.125))
    return (
        problem.arm.lengths,
        problem.arm.masses,
        problem.task.kernel_parameters(),
        problem.cost_spec.kernel_parameters(),
        problem.integrator_tol,
        problem.integrator_tol,
        max_steps,
        SINGULAR_FLOOR * float(problem.arm.lengths.sum()),
    )


def _as_mu_rows(problem: Problem, mus: ArrayLike) -> FloatArray:
    arr = np.asarray(mus, dtype=float)
    if arr.ndim <= 1 and problem.n_mu == 1:
        arr = arr.reshape(-1, 1)
    require(arr.ndim == 2 and arr.shape[1] == problem.n_mu, f"μ values need shape (N, {problem.n_mu}), got {arr.shape}")
    require(bool(np.all(np.isfinite(arr))), "μ values must be finite")
    return np.ascontiguousarray(arr)


def _shoot_batch(
    theta0: FloatArray,
    theta_dot_particular: FloatArray,
    Z: FloatArray,
    mus: FloatArray,
    lengths: FloatArray,
    masses: FloatArray,
    *rest: object,
) -> None:
    """:func:`core._kernel.shoot_batch`, its dispatch on n made here in Python.

    The compiled ``shoot_batch`` holds three specialisations of the shooter (3 links,
    4 links, any n) and compiling it compiles all three (most of a cold start); called
    from here, only the one for this arm's n is compiled (or loaded from the cache).
    The arguments are those of ``shoot_batch``; the machine code run is the same.
    """
    n = lengths.shape[0]
    if n in (3, 4):  # lengths/masses as tuples make n a compile-time constant (as in shoot_batch)
        lengths_t, masses_t = tuple(float(v) for v in lengths), tuple(float(v) for v in masses)
        _kernel._shoot_lanes(theta0, theta_dot_particular, Z, mus, lengths_t, masses_t, *rest)
    else:
        _kernel._shoot_lanes(theta0, theta_dot_particular, Z, mus, lengths, masses, *rest)


def shoot_many(problem: Problem, mus: ArrayLike) -> Shots:
    """Shoot every μ (shape (N, n−2), or (N,) for n = 3) through one period.

    A sample whose integration fails is marked by its status (and NaN results),
    never raised.
    """
    mu = _as_mu_rows(problem, mus)
    N, n = mu.shape[0], problem.arm.n
    state = np.empty((N, 2 * n + 1))
    status = np.empty(N, dtype=np.int64)
    steps = np.empty(N, dtype=np.int64)
    sv = np.empty(N)
    drift = np.empty(N)
    _shoot_batch(
        problem.theta0,
        problem.theta_dot_particular,
        np.ascontiguousarray(problem.Z),
        mu,
        *_kernel_options(problem, MAX_STEPS),
        state,
        status,
        steps,
        sv,
        drift,
    )
    return Shots.from_ends(problem, mu, state, status, steps, sv)


def shoot(problem: Problem, mu: ArrayLike, *, samples: int = 0) -> Shot:
    """Integrate one period from θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17).

    Args:
        problem: Arm, task, cost and start configuration.
        mu: The null-space parameter (a number for 3 links).
        samples: If > 1, also return the trajectory at that many equally spaced
            times in [t₀, t₁] (for plotting and playback).
    """
    mu_vec = problem.mu_vector(mu)
    one = shoot_many(problem, mu_vec[None, :])
    t = theta = theta_dot = cost_so_far = None
    if samples:
        require(samples >= 2, f"a trajectory needs at least 2 samples, got {samples}")
        t, theta, theta_dot, cost_so_far = _trajectory(problem, mu_vec, samples)
    return dataclasses.replace(one.row(0, problem), t=t, theta=theta, theta_dot=theta_dot, cost_so_far=cost_so_far)


def _trajectory(
    problem: Problem, mu: FloatArray, samples: int, *, periods: int = 1
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    n = problem.arm.n
    t = np.linspace(problem.task.t0, problem.task.t0 + periods * (problem.task.t1 - problem.task.t0), samples)
    y0 = np.concatenate([problem.theta0, problem.theta_dot0(mu), [0.0]])
    y = np.full((samples, 2 * n + 1), np.nan)
    _kernel.trajectory(y0, t, *_kernel_options(problem, MAX_STEPS * periods), y)
    return t, y[:, :n], y[:, n : 2 * n], y[:, 2 * n]


def trajectory(
    problem: Problem, mu: ArrayLike, *, samples: int = 201, periods: int = 1
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(t, θ(t), θ̇(t), ∫p dt) over ``periods`` periods; rows after a failure are NaN."""
    require(samples >= 2, f"a trajectory needs at least 2 samples, got {samples}")
    require(periods >= 1, f"periods must be ≥ 1, got {periods}")
    return _trajectory(problem, problem.mu_vector(mu), samples, periods=periods)


@dataclasses.dataclass(frozen=True)
class Sweep:
    """E(μ) and r(μ) over a range of μ (the paper's Fig. 2)."""

    shots: Shots
    """Every sample's results; ``shots.mu[:, 0]`` is the swept coordinate."""
    mu_range: tuple[float, float]
    """The swept interval of μ₁."""
    elapsed_s: float
    """Wall time of the integration alone (no start-up, no compilation)."""

    @property
    def mu(self) -> FloatArray:
        """The swept coordinate μ₁, shape (N,)."""
        return self.shots.mu[:, 0]


def sweep_range(problem: Problem, mu_min: float | None = None, mu_max: float | None = None) -> tuple[float, float]:
    """[mu_min, mu_max], each defaulting to ∓M_m (section 4)."""
    lo = -problem.manipulability if mu_min is None else float(mu_min)
    hi = problem.manipulability if mu_max is None else float(mu_max)
    require(np.isfinite(lo) and np.isfinite(hi), f"the μ range must be finite, got [{lo}, {hi}]")
    require(lo < hi, f"the μ range needs mu_min < mu_max, got [{lo:g}, {hi:g}]")
    return lo, hi


def sweep(
    problem: Problem,
    *,
    samples: int = 401,
    mu_min: float | None = None,
    mu_max: float | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float], None] | None = None,
) -> Sweep:
    """Shoot ``samples`` equally spaced μ over [−M_m, M_m] (or the given range).

    For n > 3 links the sweep runs along the first null-space direction
    (μ = (μ₁, 0, …, 0)). Work is done in chunks of ``CHUNK`` samples; between
    chunks ``should_stop()`` may abandon the sweep (raising :class:`Cancelled`) and
    ``progress(fraction)`` is told how far it got.
    """
    require(int(samples) == samples and samples >= 2, f"a sweep needs at least 2 samples, got {samples}")
    lo, hi = sweep_range(problem, mu_min, mu_max)
    mus = np.zeros((int(samples), problem.n_mu))
    mus[:, 0] = np.linspace(lo, hi, int(samples))
    shoot_many(problem, mus[:0])  # compile or load the kernel outside the timing
    parts: list[Shots] = []
    elapsed = 0.0
    for start in range(0, len(mus), CHUNK):
        if should_stop is not None and should_stop():
            raise Cancelled("sweep cancelled")
        tic = time.perf_counter()
        parts.append(shoot_many(problem, mus[start : start + CHUNK]))
        elapsed += time.perf_counter() - tic
        if progress is not None:
            progress(min(1.0, (start + CHUNK) / len(mus)))
    return Sweep(shots=concatenate(parts), mu_range=(lo, hi), elapsed_s=elapsed)


def concatenate(parts: list[Shots]) -> Shots:
    """Join batches of shots in order."""
    if not parts:
        raise RedundancyError("nothing to concatenate")
    fields = {f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in dataclasses.fields(Shots)}
    return Shots(**fields)


def power(problem: Problem, theta: FloatArray, theta_dot: FloatArray, cost: str) -> FloatArray:
    """The integrand p of ``cost`` at each row of (θ, θ̇): ½‖θ̇‖² or ½θ̇ᵀM(θ)θ̇."""
    if cost == "velocity":
        return 0.5 * np.einsum("ij,ij->i", theta_dot, theta_dot)
    require(cost == "kinetic", f"unknown cost {cost!r}")
    return np.array([0.5 * v @ problem.arm.inertia(q) @ v for q, v in zip(theta, theta_dot)])


PARTS_SAMPLES = 8001
"""Samples of the dense trajectory for Simpson's rule in :func:`cost_parts`: the obstacle
potential's integrand has jumps in its 5th derivative, so 2001 left the parts' sum 1e-6
(relative) off the integrated r on Task 1 with two discs; 8001 bring it to ~1e-8."""


def potential_along(problem: Problem, theta: FloatArray) -> FloatArray:
    """g(θ) of the problem's potential at each row of θ (zeros without one), shape (T,)."""
    cp = problem.cost_spec.kernel_parameters()
    lengths = problem.arm.lengths
    return np.array([_kernel.potential_terms(np.ascontiguousarray(q), lengths, cp)[0] for q in theta])


def cost_rate(problem: Problem, theta: FloatArray, theta_dot: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(½θ̇ᵀM(θ)θ̇, ρg(θ)) at each row of (θ, θ̇), each shape (T,): the two parts of p (eq. 6).

    The one evaluation of the cost rate along a trajectory (:func:`cost_parts`, the CLI's
    trajectory CSV and the dashboard's p(t) all use it). M is constant unless the cost is kinetic.
    """
    theta, theta_dot = np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)
    if problem.kinetic:
        motion = np.array([0.5 * v @ problem.metric(q) @ v for q, v in zip(theta, theta_dot, strict=True)])
    else:
        motion = 0.5 * np.einsum("ti,ij,tj->t", theta_dot, problem.metric(theta[0]), theta_dot)
    spec = problem.cost_spec
    potential = spec.rho * potential_along(problem, theta) if spec.has_potential else np.zeros(len(theta))
    return motion, potential


def cost_parts(problem: Problem, mu: ArrayLike, *, samples: int = PARTS_SAMPLES) -> tuple[float, float]:
    """(∫½θ̇ᵀMθ̇ dt, ∫ρg dt) of the problem's own cost along its solution from μ (eq. 6).

    Simpson's rule on the dense trajectory (:data:`PARTS_SAMPLES`); the two add up to
    the shot's r (which the integrator accumulates) to ~1e-8 relative on Task 1.
    """
    from scipy.integrate import simpson

    t, theta, theta_dot, _ = trajectory(problem, mu, samples=samples)
    require(bool(np.all(np.isfinite(theta))), "the trajectory failed; its cost is undefined")
    motion, potential = cost_rate(problem, theta, theta_dot)
    return float(simpson(motion, x=t)), float(simpson(potential, x=t))


def cost_along(problem: Problem, mu: ArrayLike, cost: str, *, samples: int = 2001) -> float:
    """∫p dt of ``cost`` along the solution of ``problem`` (which may minimise another cost).

    E.g. the kinetic energy along solution A, which minimises ½‖θ̇‖² (section 4).
    Simpson's rule on the dense trajectory (error far below the printed digits).
    """
    from scipy.integrate import simpson

    t, theta, theta_dot, _ = trajectory(problem, mu, samples=samples)
    require(bool(np.all(np.isfinite(theta))), "the trajectory failed; its cost is undefined")
    return float(simpson(power(problem, theta, theta_dot, cost), x=t))
