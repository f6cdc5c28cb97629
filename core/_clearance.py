"""Where the arm's links meet obstacle discs: exact segment-to-disc geometry, vectorised.

The obstacle potential of :mod:`._cost` acts on a smoothed clearance; this module
gives the exact one, for drawing and for checks: the distance from each disc centre
c to each link segment [a, b] minus the disc's radius R (negative: the link passes
inside the disc), the part of each link inside each disc, and, for a 3R arm on any
closed task, which (θ₂, θ₃) of the phase portrait (the paper's Fig. 4) hit a disc.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._arm import Arm
from ._errors import require
from ._task import CircleTask, Task

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.intp]


def _discs(discs: ArrayLike) -> FloatArray:
    d = np.asarray(discs, dtype=float).reshape(-1, 3) if np.size(discs) else np.zeros((0, 3))
    require(bool(np.all(np.isfinite(d))), "obstacle discs must be finite numbers (x, y, radius)")
    require(bool(np.all(d[:, 2] > 0)), "an obstacle disc's radius must be positive")
    return d


def link_ends(lengths: ArrayLike, theta: ArrayLike) -> FloatArray:
    """Base, joints and tip of poses θ (..., n) in the plane, shape (..., n+1, 2)."""
    th = np.asarray(theta, dtype=float)
    ell = np.asarray(lengths, dtype=float)
    phi = np.cumsum(th, axis=-1)
    steps = np.stack([ell * np.cos(phi), ell * np.sin(phi)], axis=-1)
    zero = np.zeros((*th.shape[:-1], 1, 2))
    return np.concatenate([zero, np.cumsum(steps, axis=-2)], axis=-2)


def link_clearance(arm: Arm, theta: ArrayLike, discs: ArrayLike) -> FloatArray:
    """Clearance of every link from every disc: |c − q| − R with q the link point nearest c.

    Args:
        arm: The arm (its link lengths).
        theta: Poses, shape (..., n).
        discs: Discs (x, y, R), shape (k, 3).

    Returns:
        Shape (..., n, k); negative where link i passes inside disc j.
    """
    d = _discs(discs)
    pts = link_ends(arm.lengths, theta)
    a, b = pts[..., :-1, None, :], pts[..., 1:, None, :]  # (..., n, 1, 2)
    c = d[:, :2]  # (k, 2)
    r = b - a
    u = np.clip(np.sum((c - a) * r, axis=-1) / np.maximum(np.sum(r * r, axis=-1), 1e-300), 0.0, 1.0)
    q = a + u[..., None] * r
    return np.linalg.norm(c - q, axis=-1) - d[:, 2]


def link_inside(arm: Arm, theta: ArrayLike, discs: ArrayLike) -> FloatArray:
    """The part of every link inside every disc, as fractions [u₀, u₁] of the link (from its proximal joint).

    Returns:
        Shape (..., n, k, 2); NaN where the link does not enter the disc (see :func:`segment_inside`).
    """
    return segment_inside(link_ends(arm.lengths, theta), discs)


def segment_inside(points: ArrayLike, discs: ArrayLike) -> FloatArray:
    """The part of every segment of polylines inside every disc, as fractions [u₀, u₁] of the segment.

    Solves |a + u(b − a) − c|² = R² for u and clips to [0, 1] (a disc is convex, so the
    inside part of a segment is one interval).

    Args:
        points: Polylines (e.g. base, joints and tip), shape (..., m+1, 2).
        discs: Discs (x, y, R), shape (k, 3).

    Returns:
        Shape (..., m, k, 2); NaN where the segment does not enter the disc.
    """
    d = _discs(discs)
    pts = np.asarray(points, dtype=float)
    a, b = pts[..., :-1, None, :], pts[..., 1:, None, :]
    r = b - a
    w = a - d[:, :2]
    qa = np.maximum(np.sum(r * r, axis=-1), 1e-300)
    qb = np.sum(w * r, axis=-1)
    qc = np.sum(w * w, axis=-1) - d[:, 2] ** 2
    disc = qb * qb - qa * qc
    root = np.sqrt(np.maximum(disc, 0.0))
    u0 = np.clip((-qb - root) / qa, 0.0, 1.0)
    u1 = np.clip((-qb + root) / qa, 0.0, 1.0)
    hit = (disc > 0.0) & (u1 > u0)
    return np.where(hit[..., None], np.stack([u0, u1], axis=-1), np.nan)


def obstacle_hits(arm: Arm, task: Task, discs: ArrayLike, theta2: ArrayLike, theta3: ArrayLike) -> BoolArray:
    """Which (θ₂, θ₃) of the phase portrait are configurations of the task with a link inside a disc.

    For a 3R arm the tip distance ρ = |f(θ)| depends only on (θ₂, θ₃). The point
    (θ₂, θ₃) is a configuration of the task at every time t where |x(t)| = ρ, with θ₁
    fixed by x(t)'s direction, θ₁ = atan2(x(t)) − atan2(f(0, θ₂, θ₃)). It is marked
    when any of those configurations has a link inside a disc (:func:`link_clearance`
    < 0). Points whose ρ the task never reaches are never marked.

    Any closed task: the times with |x(t)| = ρ are found on the path's breakpoints
    (a fine grid in the path parameter with the extremes of |x| refined, between which
    |x| is monotone, so each sign change of |x|² − ρ² brackets exactly one root),
    several per ρ in general, each refined by a safeguarded Newton iteration
    (:func:`task_points_at_distance`). Where |x| equals ρ on a breakpoint to rounding
    (a touching extreme, or a stretch of the path at constant distance) that breakpoint
    counts too. The time law only reparametrises the path, so it does not change the
    map. The paper's circle about (C, 0) (:class:`CircleTask`) keeps its closed form,
    the two points of the circle at distance ρ (for C = 0 a ring of θ₁, sampled).

    Args:
        arm: A 3-link arm.
        task: Any closed task.
        discs: Discs (x, y, R), shape (k, 3).
        theta2: θ₂ values, any shape broadcasting with ``theta3``.
        theta3: θ₃ values.

    Returns:
        Boolean array of the broadcast shape of ``theta2`` and ``theta3``.
    """
    require(arm.n == 3, f"the phase portrait's obstacle map is for 3-link arms, got {arm.n} links")
    d = _discs(discs)
    t2, t3 = np.broadcast_arrays(np.asarray(theta2, dtype=float), np.asarray(theta3, dtype=float))
    hit = np.zeros(t2.shape, dtype=bool)
    if d.shape[0] == 0:
        return hit
    zero = np.zeros_like(t2)
    tip0 = link_ends(arm.lengths, np.stack([zero, t2, t3], axis=-1))[..., -1, :]  # f(0, θ₂, θ₃)
    rho = np.hypot(tip0[..., 0], tip0[..., 1])
    if isinstance(task, CircleTask):
        return _circle_hits(arm, task, d, t2, t3, tip0, rho)
    flat = np.zeros(t2.size, dtype=bool)
    which, x = task_points_at_distance(task, rho.reshape(-1))
    if which.size:
        t0 = tip0.reshape(-1, 2)[which]
        theta1 = np.arctan2(x[:, 1], x[:, 0]) - np.arctan2(t0[:, 1], t0[:, 0])
        theta = np.stack([theta1, t2.reshape(-1)[which], t3.reshape(-1)[which]], axis=-1)
        flat[which[_any_inside(link_ends(arm.lengths, theta), d)]] = True
    return flat.reshape(t2.shape)


def task_points_at_distance(task: Task, rho: ArrayLike, *, iterations: int = 60) -> tuple[IntArray, FloatArray]:
    """Every point x(t) of a closed task with |x(t)| = ρ, for many ρ at once.

    The path's breakpoints u_j (``Task._geometry``: a grid of the path parameter with
    the critical points of |x(u)|² refined, so |x|² is monotone between neighbours)
    bracket every root of |x(u)|² − ρ²: one per interval whose ends straddle ρ². Each is
    refined by Newton's method on |x(u)|² − ρ² kept inside its bracket (bisection when
    a step leaves it), all roots at once. A breakpoint at which |x| equals ρ to rounding
    (1e-12 of the path's farthest distance) is a point too: a touching extreme, or a
    stretch at constant distance (there every breakpoint of it is returned).

    Args:
        task: The task.
        rho: Distances, shape (m,).
        iterations: Most Newton/bisection steps (they stop when every root has settled).

    Returns:
        (index into ``rho`` of each point, shape (p,); the points, shape (p, 2)), a ρ
        appearing once per point of the path at that distance (never for a ρ it does not reach).
    """
    r = np.asarray(rho, dtype=float).reshape(-1)
    geo = task._geometry
    u, g = geo.u, geo.g
    order = np.argsort(r * r, kind="stable")
    r2 = (r * r)[order]
    # strict crossings inside an interval: min(g_j, g_j+1) < ρ² < max(g_j, g_j+1)
    lo, hi = np.minimum(g[:-1], g[1:]), np.maximum(g[:-1], g[1:])
    first, last = np.searchsorted(r2, lo, side="right"), np.searchsorted(r2, hi, side="left")
    interval, which = _pairs(first, last)
    which = order[which]
    a, b = u[interval], u[interval + 1]
    target = r[which] ** 2
    fa, fb = g[interval] - target, g[interval + 1] - target
    v = a + (b - a) * fa / (fa - fb)  # the secant of the bracket, then Newton
    for _ in range(int(iterations)):
        if v.size == 0:
            break
        p, dp = task.path(v), task.path(v, 1)
        f = np.einsum("ij,ij->i", p, p) - target
        left = np.sign(f) == np.sign(fa)
        a, fa, b = np.where(left, v, a), np.where(left, f, fa), np.where(left, b, v)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = v - f / (2.0 * np.einsum("ij,ij->i", p, dp))
        inside = np.isfinite(step) & (step > a) & (step < b)
        new = np.where(f == 0.0, v, np.where(inside, step, 0.5 * (a + b)))
        settled = np.max(np.abs(new - v)) <= 1e-15
        v = new
        if settled:
            break
    points = task.path(v) if v.size else np.zeros((0, 2))
    # breakpoints at ρ to rounding
    tol = 1e-12 * max(geo.far, 1.0)
    dist = np.sqrt(g[:-1])  # the last breakpoint (u = 1) repeats the first
    first, last = np.searchsorted(r[order], dist - tol, side="left"), np.searchsorted(r[order], dist + tol, side="right")
    node, near = _pairs(first, last)
    near = order[near]
    return np.concatenate([which, near]), np.concatenate([points, task.path(u[node]).reshape(-1, 2)])


def _pairs(first: IntArray, last: IntArray) -> tuple[IntArray, IntArray]:
    """(i, k) for every i and first[i] ≤ k < last[i], as two flat arrays."""
    counts = np.maximum(last - first, 0)
    i = np.repeat(np.arange(first.size), counts)
    offsets = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    return i, first[i] + offsets


def _circle_hits(
    arm: Arm, circle: CircleTask, d: FloatArray, t2: FloatArray, t3: FloatArray, tip0: FloatArray, rho: FloatArray
) -> BoolArray:
    """:func:`obstacle_hits` for the circle about (C, 0) in closed form (the task circle meets |x| = ρ in ≤ 2 points)."""
    hit = np.zeros(t2.shape, dtype=bool)
    C, R = circle.center, circle.radius
    # points of the task circle (C + R cos φ, R sin φ) at distance ρ from the base
    with np.errstate(divide="ignore", invalid="ignore"):
        cos_phi = (rho * rho - C * C - R * R) / (2.0 * C * R) if C != 0.0 else np.full_like(rho, np.nan)
    meets = np.abs(cos_phi) <= 1.0
    if C == 0.0:  # a circle about the base: every point of it is at ρ = R
        meets = np.isclose(rho, R, rtol=0.0, atol=1e-12 * max(R, 1.0))
    phi = np.arccos(np.clip(np.nan_to_num(cos_phi, nan=1.0), -1.0, 1.0))
    for sign in (1.0, -1.0):
        x = np.stack([C + R * np.cos(phi), sign * R * np.sin(phi)], axis=-1)
        theta1 = np.arctan2(x[..., 1], x[..., 0]) - np.arctan2(tip0[..., 1], tip0[..., 0])
        hit |= meets & _any_inside(link_ends(arm.lengths, np.stack([theta1, t2, t3], axis=-1)), d)
        if C == 0.0:  # ρ = R: any direction is on the task; a ring of θ₁, sampled
            for a in np.linspace(0.0, 2.0 * np.pi, 72, endpoint=False):
                theta = np.stack([a - np.arctan2(tip0[..., 1], tip0[..., 0]), t2, t3], axis=-1)
                hit |= meets & _any_inside(link_ends(arm.lengths, theta), d)
            break
    return hit


def _any_inside(points: FloatArray, discs: FloatArray) -> BoolArray:
    """Whether any segment of each polyline (..., m+1, 2) passes inside any disc (the sign of :func:`link_clearance`).

    The same geometry as :func:`link_clearance`, one disc at a time on the coordinates
    (squared distances, no stacked temporaries), so a phase-portrait map with many discs stays fast.
    """
    ax, ay = points[..., :-1, 0], points[..., :-1, 1]
    rx, ry = points[..., 1:, 0] - ax, points[..., 1:, 1] - ay
    rr = np.maximum(rx * rx + ry * ry, 1e-300)
    out = np.zeros(points.shape[:-2], dtype=bool)
    for cx, cy, radius in discs:
        wx, wy = cx - ax, cy - ay
        u = np.clip((wx * rx + wy * ry) / rr, 0.0, 1.0)
        dx, dy = wx - u * rx, wy - u * ry
        out |= np.any(dx * dx + dy * dy < radius * radius, axis=-1)
    return out
