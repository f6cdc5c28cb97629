"""Shots from per-sample starts, with derivative lanes that follow their lead's steps.

:func:`shoot_starts` wraps the compiled :func:`core._kernel.shoot_starts`: every sample
has its own start (θ(t₀), θ̇(t₀)), so one compiled call shoots many start configurations
of the start fiber (and every homotopy class) at once, and samples come in groups whose
followers take their lead's DOP853 step sequence. A follower started at the lead's start
plus a small perturbation ends where the lead's *discrete* one-period map sends that
perturbed start, so (follower − lead)/h is a one-sided difference of the discrete map: its
error is O(h) from the map's curvature plus the round-off ε/h, with none of the
O(τ/h) step-control noise of two separately adaptive shots (the internal numerical
differentiation of the shooting map). :func:`fiber_starts` builds the starts of many
fiber coordinates at once (3 links), as :meth:`core._problem.Problem.with_start` would.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernel
from ._errors import STATUS_OK, require
from ._fiber import fiber_points
from ._problem import SINGULAR_START, Problem
from ._shoot import MAX_STEPS, _kernel_options

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

MAX_GROUP = _kernel.LANES
"""Largest group (lead and followers) one call can hold."""


@dataclasses.dataclass(frozen=True)
class StartShots:
    """One period from each of N starts (rows)."""

    theta0: FloatArray
    """θ(t₀), shape (N, n)."""
    theta_dot0: FloatArray
    """θ̇(t₀), shape (N, n)."""
    theta1: FloatArray
    """θ(t₁), shape (N, n); NaN where the shot failed."""
    theta_dot1: FloatArray
    """θ̇(t₁), shape (N, n); NaN where the shot failed."""
    r: FloatArray
    """r = ∫p dt, shape (N,)."""
    status: IntArray
    """Integrator status (0 = success), shape (N,)."""
    steps: IntArray
    """DOP853 steps attempted (a follower: its lead's), shape (N,)."""
    min_singular_value: FloatArray
    """Smallest σ_min(J) met, shape (N,)."""
    turns: FloatArray
    """Angle swept by (θ₃, θ₂) around the hole nearest θ(t₀) over the accepted steps, in turns, shape (N,)."""
    largest_turn: FloatArray
    """Largest angle increment (rad) between two accepted steps, shape (N,)."""

    @property
    def ok(self) -> NDArray[np.bool_]:
        """Which samples integrated successfully."""
        return self.status == STATUS_OK


def shoot_starts(problem: Problem, theta0s: ArrayLike, theta_dot0s: ArrayLike, lead: ArrayLike | None = None) -> StartShots:
    """Shoot one period from every row of ``theta0s``, ``theta_dot0s`` (shape (N, n)) with ``problem``'s arm, task, cost
    and integrator tolerance.

    ``lead[i]``: the first sample of sample i's group (consecutive samples; default: every sample its own group).
    """
    th = np.ascontiguousarray(theta0s, dtype=float)
    vel = np.ascontiguousarray(theta_dot0s, dtype=float)
    n = problem.arm.n
    require(th.ndim == 2 and th.shape[1] == n and vel.shape == th.shape, f"starts need shape (N, {n}), got {th.shape}, {vel.shape}")
    N = th.shape[0]
    leads = np.arange(N, dtype=np.int64) if lead is None else np.ascontiguousarray(lead, dtype=np.int64)
    require(leads.shape == (N,), "one lead per sample")
    state = np.empty((N, 2 * n + 1))
    status = np.empty(N, dtype=np.int64)
    steps = np.empty(N, dtype=np.int64)
    sv = np.empty(N)
    drift = np.empty(N)
    wind = np.zeros((N, 2))
    options = _kernel_options(problem, MAX_STEPS)
    lengths, masses = options[0], options[1]
    if n in (3, 4):  # tuples make n a compile-time constant (as in core._shoot._shoot_batch)
        lengths = tuple(float(v) for v in lengths)  # type: ignore[assignment]
        masses = tuple(float(v) for v in masses)  # type: ignore[assignment]
    _kernel._starts_lanes(th, vel, leads, lengths, masses, *options[2:], state, status, steps, sv, drift, wind)
    bad = status != STATUS_OK
    state[bad] = np.nan
    return StartShots(
        theta0=th,
        theta_dot0=vel,
        theta1=state[:, :n],
        theta_dot1=state[:, n : 2 * n],
        r=state[:, 2 * n],
        status=status,
        steps=steps,
        min_singular_value=sv,
        turns=wind[:, 0],
        largest_turn=wind[:, 1],
    )


@dataclasses.dataclass(frozen=True)
class FiberStarts:
    """The starts θ₀(s) of a batch of fiber coordinates and what eq. (17) needs there (3 links)."""

    s: FloatArray
    """Fiber coordinates, shape (m,)."""
    theta0: FloatArray
    """θ₀(s), shape (m, 3)."""
    particular: FloatArray
    """J⁺ẋ(t₀) at θ₀(s), shape (m, 3)."""
    Z: FloatArray
    """Unit null vector (J₂ × J₁)/‖J₂ × J₁‖ at θ₀(s), shape (m, 3)."""
    singular: NDArray[np.bool_]
    """Where σ_min(J(θ₀)) is below what :meth:`Problem.with_start` accepts, shape (m,)."""

    def theta_dot0(self, mu: ArrayLike) -> FloatArray:
        """θ̇(t₀) = J⁺ẋ(t₀) − μZ per row, shape (m, 3)."""
        return self.particular - np.asarray(mu, dtype=float).reshape(-1, 1) * self.Z


def fiber_starts(problem: Problem, s: ArrayLike) -> FiberStarts:
    """θ₀(s), J⁺ẋ(t₀) and Z at every fiber coordinate of ``s`` (the arithmetic of :meth:`Problem.with_start`, batched)."""
    require(problem.arm.n == 3, f"fiber starts are implemented for 3 links, got {problem.arm.n}")
    s_arr = np.atleast_1d(np.asarray(s, dtype=float))
    theta = fiber_points(problem.arm, problem.task.start_point, s_arr)
    lengths = problem.arm.lengths
    phi = np.cumsum(theta, axis=1)
    lx = -lengths * np.sin(phi)  # ∂(x, y)/∂φ_k
    ly = lengths * np.cos(phi)
    Jx = np.cumsum(lx[:, ::-1], axis=1)[:, ::-1]  # column k: Σ_{i≥k}
    Jy = np.cumsum(ly[:, ::-1], axis=1)[:, ::-1]
    g11 = np.einsum("ij,ij->i", Jx, Jx)
    g12 = np.einsum("ij,ij->i", Jx, Jy)
    g22 = np.einsum("ij,ij->i", Jy, Jy)
    det = g11 * g22 - g12 * g12
    half = 0.5 * (g11 + g22)
    sv = np.sqrt(np.clip(half - np.sqrt(np.clip(half * half - det, 0.0, None)), 0.0, None))
    v = problem.task.velocity(problem.task.t0)
    lam_x = (g22 * v[0] - g12 * v[1]) / det
    lam_y = (g11 * v[1] - g12 * v[0]) / det
    particular = Jx * lam_x[:, None] + Jy * lam_y[:, None]
    z = np.cross(Jy, Jx)
    Z = z / np.linalg.norm(z, axis=1)[:, None]
    limit = SINGULAR_START * float(lengths.sum())
    return FiberStarts(s=s_arr, theta0=theta, particular=particular, Z=Z, singular=~(sv > limit))


def unit_step(value: float, relative: float) -> float:
    """A difference step of ``relative``·(1 + |value|)."""
    return relative * (1.0 + abs(value)) if math.isfinite(value) else relative
