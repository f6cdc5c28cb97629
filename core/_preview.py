"""E(μ) without the compiled kernel: every μ of a sweep integrated at once with numpy.

While the kernel compiles on a cold cache (see :mod:`core._warm`), :func:`preview_sweep`
gives the sweep of a velocity- or weighted-cost problem without a potential term in
about a second: the lanes are the rows of one state array, eq. (11) (or eq. (9) with
M = W and no potential, so V = 0) is evaluated for all of them with numpy, and one
``scipy.integrate.solve_ivp`` DOP853 run steps them together. It shares no code with
``core._kernel``; a test checks it against the kernel's sweep to well within a plot's
resolution. A lane whose σ_min(J) falls below the kernel's floor is frozen there and
marked singular, as the kernel marks it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from ._errors import STATUS_NONFINITE, STATUS_OK, STATUS_SINGULAR, require
from ._problem import Problem
from ._shoot import SINGULAR_FLOOR, Shots, Sweep, sweep_range

FloatArray = NDArray[np.float64]

PREVIEW_TOL = 1e-9
"""rtol = atol of the preview's DOP853 (θ(t₁) to ~1e-7 rad: far below a plot's pixel)."""


@dataclasses.dataclass(frozen=True)
class PreviewSweep(Sweep):
    """A :class:`Sweep` computed by :func:`preview_sweep` (numpy), not by the compiled kernel."""


def previewable(problem: Problem) -> bool:
    """Whether :func:`preview_sweep` can sweep this problem (velocity or weighted cost, no potential)."""
    spec = problem.cost_spec
    return spec.kind in ("velocity", "weighted") and not spec.has_potential


Rhs = Callable[[float, FloatArray], FloatArray]


def _rhs_factory(problem: Problem, n_lanes: int) -> tuple[Rhs, NDArray[np.bool_], FloatArray]:
    """(the batch's right-hand side for solve_ivp, its frozen lanes, their smallest σ_min) (filled as it runs)."""
    n = problem.arm.n
    lengths = np.asarray(problem.arm.lengths, dtype=float)
    W = np.asarray(problem.cost_spec.weight, dtype=float)
    W_inv = np.linalg.inv(W)
    plain = bool(np.array_equal(W, np.eye(n)))
    task_acceleration = problem.task.acceleration  # ẍ(t) of any task, in numpy
    floor = SINGULAR_FLOOR * float(lengths.sum())
    frozen = np.zeros(n_lanes, dtype=bool)
    sv_min = np.full(n_lanes, np.inf)
    dim = 2 * n + 1

    def rhs(t: float, flat: FloatArray) -> FloatArray:
        y = flat.reshape(n_lanes, dim)
        theta, theta_dot = y[:, :n], y[:, n : 2 * n]
        phi = np.cumsum(theta, axis=1)
        c, s = np.cos(phi), np.sin(phi)
        # J columns j: ẑ × (tip − p_{j−1}) = (−Σ_{k≥j} l_k sin φ_k, Σ_{k≥j} l_k cos φ_k)
        jx = -np.cumsum((lengths * s)[:, ::-1], axis=1)[:, ::-1]
        jy = np.cumsum((lengths * c)[:, ::-1], axis=1)[:, ::-1]
        phi_dot = np.cumsum(theta_dot, axis=1)
        q = lengths * phi_dot * phi_dot
        xdd = task_acceleration(t)
        bx = xdd[0] + np.sum(q * c, axis=1)  # ẍ − J̇θ̇
        by = xdd[1] + np.sum(q * s, axis=1)
        if plain:  # θ̈ = J⁺(ẍ − J̇θ̇), eq. (11)
            ux, uy = jx, jy
        else:  # θ̈ = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹(ẍ − J̇θ̇), eq. (9) with V = 0
            ux, uy = jx @ W_inv.T, jy @ W_inv.T
        g00 = np.sum(jx * ux, axis=1)
        g01 = np.sum(jx * uy, axis=1)
        g11 = np.sum(jy * uy, axis=1)
        det = g00 * g11 - g01 * g01
        # σ_min(J) from the eigenvalues of JJᵀ (of J W⁻¹ Jᵀ for a weighted cost: the same floor is a guard)
        half = 0.5 * (g00 + g11)
        lam = half - np.sqrt(np.maximum(half * half - det, 0.0))
        sv = np.sqrt(np.maximum(lam, 0.0))
        np.minimum(sv_min, sv, out=sv_min)
        frozen[(sv < floor) | ~np.isfinite(sv)] = True
        with np.errstate(divide="ignore", invalid="ignore"):
            yx = (g11 * bx - g01 * by) / det
            yy = (g00 * by - g01 * bx) / det
        acc = ux * yx[:, None] + uy * yy[:, None]
        power = 0.5 * (np.sum(theta_dot * theta_dot, axis=1) if plain else np.einsum("li,ij,lj->l", theta_dot, W, theta_dot))
        out = np.concatenate([theta_dot, acc, power[:, None]], axis=1)
        out[frozen] = 0.0
        return out.ravel()

    return rhs, frozen, sv_min


def preview_shots(problem: Problem, mus: FloatArray, *, tol: float = PREVIEW_TOL) -> Shots:
    """Shoot every row of ``mus`` (shape (N, n−2)) with numpy; as :func:`shoot_many`, without the kernel."""
    require(previewable(problem), f"no numpy preview for the cost {problem.cost_spec.describe()}")
    mu = np.ascontiguousarray(np.asarray(mus, dtype=float).reshape(len(mus), problem.n_mu))
    N, n = mu.shape[0], problem.arm.n
    theta_dot0 = problem.theta_dot_particular[None, :] - mu @ problem.Z.T
    y0 = np.concatenate([np.tile(problem.theta0, (N, 1)), theta_dot0, np.zeros((N, 1))], axis=1)
    rhs, frozen, sv_min = _rhs_factory(problem, N)
    sol = solve_ivp(rhs, (0.0, 1.0), y0.ravel(), method="DOP853", rtol=tol, atol=tol, max_step=0.03)
    state = sol.y[:, -1].reshape(N, 2 * n + 1)
    status = np.full(N, STATUS_OK, dtype=np.int64)
    status[frozen] = STATUS_SINGULAR
    status[(status == STATUS_OK) & ~np.all(np.isfinite(state), axis=1)] = STATUS_NONFINITE
    if not sol.success:
        status[status == STATUS_OK] = STATUS_NONFINITE
    return Shots.from_ends(problem, mu, state, status, np.full(N, int(sol.t.size - 1), dtype=np.int64), sv_min)


def preview_sweep(
    problem: Problem, *, samples: int = 401, mu_min: float | None = None, mu_max: float | None = None
) -> PreviewSweep:
    """:func:`sweep` by :func:`preview_shots`: E(μ), r(μ) on [−M_m, M_m] before the kernel is compiled.

    Raises:
        RedundancyError: For a cost the preview does not cover (see :func:`previewable`).
    """
    require(int(samples) == samples and samples >= 2, f"a sweep needs at least 2 samples, got {samples}")
    lo, hi = sweep_range(problem, mu_min, mu_max)
    mus = np.zeros((int(samples), problem.n_mu))
    mus[:, 0] = np.linspace(lo, hi, int(samples))
    tic = time.perf_counter()
    shots = preview_shots(problem, mus)
    return PreviewSweep(shots=shots, mu_range=(lo, hi), elapsed_s=time.perf_counter() - tic)
