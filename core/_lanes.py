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
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernel
from ._errors import STATUS_OK, RedundancyError, require
from ._fiber import _coordinates, fiber_points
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


_OPTIONS: dict[int, tuple[Problem, tuple[object, ...]]] = {}
"""The kernel's arm, task, cost and accuracy arguments by id(problem) (the problem is kept so that its id stays its own)."""


def _options(problem: Problem) -> tuple[object, ...]:
    known = _OPTIONS.get(id(problem))
    if known is None or known[0] is not problem:
        if len(_OPTIONS) > 64:
            _OPTIONS.clear()
        options = list(_kernel_options(problem, MAX_STEPS))
        if problem.arm.n in (3, 4):  # tuples make n a compile-time constant (as in core._shoot._shoot_batch)
            options[0] = tuple(float(v) for v in options[0])  # type: ignore[union-attr]
            options[1] = tuple(float(v) for v in options[1])  # type: ignore[union-attr]
        known = _OPTIONS[id(problem)] = (problem, tuple(options))
    return known[1]


def shoot_starts(problem: Problem, theta0s: ArrayLike, theta_dot0s: ArrayLike, lead: ArrayLike | None = None) -> StartShots:
    """Shoot one period from every row of ``theta0s``, ``theta_dot0s`` (shape (N, n)) with ``problem``'s arm, task, cost
    and integrator tolerance.

    ``lead[i]``: the first sample of sample i's group (consecutive samples, at most :data:`MAX_GROUP`; default: every
    sample its own group).
    """
    th = np.ascontiguousarray(theta0s, dtype=float)
    vel = np.ascontiguousarray(theta_dot0s, dtype=float)
    n = problem.arm.n
    if not (th.ndim == 2 and th.shape[1] == n and vel.shape == th.shape):
        raise RedundancyError(f"starts need shape (N, {n}), got {th.shape}, {vel.shape}")
    N = th.shape[0]
    leads = np.arange(N, dtype=np.int64) if lead is None else np.ascontiguousarray(lead, dtype=np.int64)
    if leads.shape != (N,) or (N and int(np.max(np.arange(N) - leads)) >= MAX_GROUP):
        raise RedundancyError(f"one lead per sample, groups of at most {MAX_GROUP}")
    state = np.empty((N, 2 * n + 1))
    status = np.empty(N, dtype=np.int64)
    steps = np.empty(N, dtype=np.int64)
    sv = np.empty(N)
    drift = np.empty(N)
    wind = np.zeros((N, 2))
    _kernel._starts_lanes(th, vel, leads, *_options(problem), state, status, steps, sv, drift, wind)
    bad = status != STATUS_OK
    if bad.any():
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


class FiberMath:
    """:func:`fiber_starts` and :func:`core._fiber.fiber_coordinates` for a few points at a time, in scalar
    arithmetic (the same formulas as :mod:`core._fiber`; numpy's per-call overhead dominates at a handful of points).
    """

    def __init__(self, problem: Problem) -> None:
        from ._fiber import _geometry

        require(problem.arm.n == 3, f"fiber starts are implemented for 3 links, got {problem.arm.n}")
        self.geo = _geometry(problem.arm, problem.task.start_point)
        self.lengths = tuple(float(v) for v in problem.arm.lengths)
        v = problem.task.velocity(problem.task.t0)
        self.v = (float(v[0]), float(v[1]))
        self.limit = SINGULAR_START * float(sum(self.lengths))

    def theta(self, s: float) -> tuple[float, float, float]:
        """θ₀(s) (:func:`core._fiber.fiber_points`)."""
        geo = self.geo
        l1, l2, l3 = geo.lengths
        alpha = geo.alpha
        u = alpha * math.cos(s)
        c2 = math.cos(0.5 * s) ** 2
        s2 = math.sin(0.5 * s) ** 2
        q = (l1 * geo.d / (l2 * l3)) * math.sin(alpha * c2) * math.sin(alpha * s2)
        sn = math.sin(s)
        sign = 1.0 if sn > 0.0 else (-1.0 if sn < 0.0 else 0.0)
        theta3 = sign * 2.0 * math.asin(math.sqrt(min(max(q, 0.0), 1.0)))
        if geo.d >= l1:
            gamma = math.atan2(-l1 * math.sin(u), geo.d - l1 * math.cos(u))
        else:
            gamma = math.pi + math.atan2(l1 * math.sin(u), l1 * math.cos(u) - geo.d)
        beta = math.atan2(l3 * math.sin(theta3), l2 + l3 * math.cos(theta3))
        return geo.phi + u, gamma - u - beta + geo.theta2_shift, theta3

    def starts(self, s: Sequence[float]) -> FiberStarts:
        """:func:`fiber_starts` of the fiber coordinates ``s``."""
        l1, l2, l3 = self.lengths
        vx, vy = self.v
        thetas, parts, zs, bad = [], [], [], []
        for value in s:
            t1, t2, t3 = self.theta(float(value))
            p1 = t1
            p2 = p1 + t2
            p3 = p2 + t3
            x3, y3 = -l3 * math.sin(p3), l3 * math.cos(p3)
            x2, y2 = x3 - l2 * math.sin(p2), y3 + l2 * math.cos(p2)
            x1, y1 = x2 - l1 * math.sin(p1), y2 + l1 * math.cos(p1)
            g11 = x1 * x1 + x2 * x2 + x3 * x3
            g12 = x1 * y1 + x2 * y2 + x3 * y3
            g22 = y1 * y1 + y2 * y2 + y3 * y3
            det = g11 * g22 - g12 * g12
            half = 0.5 * (g11 + g22)
            sv = math.sqrt(max(half - math.sqrt(max(half * half - det, 0.0)), 0.0))
            lx = (g22 * vx - g12 * vy) / det
            ly = (g11 * vy - g12 * vx) / det
            # Z = (J_y × J_x)/‖·‖
            zx = y2 * x3 - y3 * x2
            zy = y3 * x1 - y1 * x3
            zz = y1 * x2 - y2 * x1
            norm = math.sqrt(zx * zx + zy * zy + zz * zz)
            thetas.append((t1, t2, t3))
            parts.append((x1 * lx + y1 * ly, x2 * lx + y2 * ly, x3 * lx + y3 * ly))
            zs.append((zx / norm, zy / norm, zz / norm))
            bad.append(not sv > self.limit)
        return FiberStarts(
            s=np.array(s, dtype=float),
            theta0=np.array(thetas),
            particular=np.array(parts),
            Z=np.array(zs),
            singular=np.array(bad, dtype=bool),
        )

    def coordinate(self, theta: Sequence[float]) -> float:
        """The fiber coordinate s ∈ (−π, π] of a θ on the fiber (:func:`core._fiber.fiber_coordinates`); NaN for NaN."""
        return float(_coordinates(self.geo, np.asarray(theta, dtype=float).reshape(1, 3))[0])

    def offsets(self, theta1: FloatArray, s: ArrayLike) -> FloatArray:
        """δ = wrap(s₁ − s) of each row of θ(t₁) (s: one fiber coordinate per row), shape (N,)."""
        return (_coordinates(self.geo, theta1) - s + math.pi) % (2 * math.pi) - math.pi

    def tangent(self, s: float, h: float = 1e-5) -> FloatArray:
        """dθ₀/ds by central differences (:func:`core._continuation.fiber_tangent`)."""
        a, b = self.theta(s + h), self.theta(s - h)
        return np.array([(a[0] - b[0]) / (2 * h), (a[1] - b[1]) / (2 * h), (a[2] - b[2]) / (2 * h)])
