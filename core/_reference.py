"""An independent, slow reference: plain numpy + ``scipy.integrate.solve_ivp``.

This is the oracle the compiled shooter is checked against, and the naive baseline
that ``redundancy-lab bench`` times. It shares no code with ``core._kernel``:
J, J̇ and M are built from joint positions with numpy, the pseudoinverses come
from ``np.linalg.pinv`` / ``np.linalg.solve``, and V_cc is taken from its Lagrangian
definition V_cc = Ṁθ̇ − ∂/∂θ(½θ̇ᵀMθ̇) with ∂M/∂θ by complex-step differentiation
(exact to round-off, unlike finite differences).

The potential term ρ g(θ) of eq. (6) (``core._cost`` defines g) is evaluated here from
its definition alone, with numpy on joint positions, and its gradient g_θ is taken by
complex-step differentiation of g, independently of the kernel's analytic g_θ.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from ._cost import SEGMENT_BLEND, CostSpec

FloatArray = NDArray[np.float64]


def joint_positions(theta: NDArray, lengths: FloatArray) -> NDArray:
    """Distal ends p_1..p_n of the links, shape (n, 2); works for complex θ too."""
    phi = np.cumsum(theta)
    return np.cumsum(lengths[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1), axis=0)


def point_jacobians(theta: NDArray, lengths: FloatArray) -> NDArray:
    """J_i of every link end i, shape (n, 2, n): column j ≤ i is ẑ × (p_i − p_{j−1})."""
    n = len(lengths)
    p = joint_positions(theta, lengths)
    base = np.vstack([np.zeros((1, 2), dtype=p.dtype), p[:-1]])
    Ji = np.zeros((n, 2, n), dtype=p.dtype)
    for i in range(n):
        d = p[i] - base[: i + 1]
        Ji[i, 0, : i + 1] = -d[:, 1]
        Ji[i, 1, : i + 1] = d[:, 0]
    return Ji


def mass_matrix(theta: NDArray, lengths: FloatArray, masses: FloatArray) -> NDArray:
    """M(θ) = Σ_i m_i J_iᵀ J_i (transpose, not conjugate: analytic in θ)."""
    Ji = point_jacobians(theta, lengths)
    return np.einsum("i,iaj,iak->jk", masses, Ji, Ji)


def mass_matrix_derivatives(theta: FloatArray, lengths: FloatArray, masses: FloatArray) -> FloatArray:
    """∂M/∂θ_k for every k, shape (n, n, n), by complex-step differentiation."""
    n = len(theta)
    h = 1e-30
    out = np.empty((n, n, n))
    for k in range(n):
        tc = theta.astype(complex)
        tc[k] += 1j * h
        out[k] = mass_matrix(tc, lengths, masses).imag / h
    return out


def coriolis_lagrangian(theta: FloatArray, theta_dot: FloatArray, lengths: FloatArray, masses: FloatArray) -> FloatArray:
    """V_cc = Ṁθ̇ − ∂/∂θ(½θ̇ᵀMθ̇), straight from its definition."""
    dM = mass_matrix_derivatives(theta, lengths, masses)
    m_dot = np.einsum("kij,k->ij", dM, theta_dot)
    grad = 0.5 * np.einsum("kij,i,j->k", dM, theta_dot, theta_dot)
    return m_dot @ theta_dot - grad


def tip_jacobian_and_bias(theta: FloatArray, theta_dot: FloatArray, lengths: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(J, J̇θ̇) of the tip."""
    J = point_jacobians(theta, lengths)[-1]
    phi_dot = np.cumsum(theta_dot)
    phi = np.cumsum(theta)
    bias = -np.sum(lengths * phi_dot**2 * np.stack([np.cos(phi), np.sin(phi)]), axis=1)
    return J, bias


def circle_acceleration(t: float, radius: float) -> FloatArray:
    """ẍ(t) of eq. (24)."""
    w = 2 * np.pi
    return w * w * radius * np.array([np.cos(w * t), np.sin(w * t)])


def task_acceleration(t: float, task: Any) -> FloatArray:
    """ẍ(t) of a task: the circle of eq. (24) for a radius, else the task object's own (numpy) ``acceleration``."""
    if isinstance(task, (int, float)):
        return circle_acceleration(t, float(task))
    return np.asarray(task.acceleration(t), dtype=float)


def _smooth_clamp(u: NDArray, delta: float) -> NDArray:
    """σ(u) of core._cost, branch chosen on Re u (so it is analytic for the complex step)."""
    ur = np.real(u)
    x_lo = (u + delta) / (2 * delta)
    x_hi = (1 - u + delta) / (2 * delta)
    lo = 2 * delta * (7 * x_lo**5 - 14 * x_lo**6 + 10 * x_lo**7 - 2.5 * x_lo**8)
    hi = 1 - 2 * delta * (7 * x_hi**5 - 14 * x_hi**6 + 10 * x_hi**7 - 2.5 * x_hi**8)
    return np.where(
        ur <= -delta, 0 * u, np.where(ur < delta, lo, np.where(ur <= 1 - delta, u, np.where(ur < 1 + delta, hi, 0 * u + 1)))
    )


def potential_value(theta: NDArray, lengths: FloatArray, spec: CostSpec) -> complex | float:
    """g(θ) of ``spec`` straight from its definition (works for complex θ too)."""
    if spec.potential == "manipulability":
        J = point_jacobians(theta, lengths)[-1]
        return np.sqrt(np.linalg.det(J @ J.T))
    if spec.potential == "none":
        return 0.0
    p = joint_positions(theta, lengths)
    a = np.vstack([np.zeros((1, 2), dtype=p.dtype), p[:-1]])
    r = p - a
    s = spec.obstacle_range
    total = 0.0
    for cx, cy, radius in spec.obstacles:
        c = np.array([cx, cy])
        u = ((c - a) * r).sum(axis=1) / lengths**2
        q = a + _smooth_clamp(u, SEGMENT_BLEND)[:, None] * r
        e = q - c
        d = np.sqrt((e * e).sum(axis=1)) - radius
        z = 1 - d / s
        total = total + np.sum(np.where(np.real(d) < s, z**5, 0 * z))
    return total


def potential_gradient(theta: FloatArray, lengths: FloatArray, spec: CostSpec) -> FloatArray:
    """g_θ by complex-step differentiation of :func:`potential_value`."""
    n = len(theta)
    h = 1e-30
    out = np.zeros(n)
    for k in range(n):
        tc = theta.astype(complex)
        tc[k] += 1j * h
        out[k] = np.imag(potential_value(tc, lengths, spec)) / h
    return out


def reference_rhs(
    t: float,
    y: FloatArray,
    lengths: FloatArray,
    masses: FloatArray,
    radius: Any,
    kinetic: bool,
    spec: CostSpec | None = None,
) -> FloatArray:
    """Eq. (11), (10) or, with ``spec``, eq. (9)/(10) with the whole cost; y = (θ, θ̇, r).

    ``radius``: R of eq. (24)'s circle, or any task object (its ``acceleration(t)`` in numpy).
    """
    n = len(lengths)
    theta, theta_dot = y[:n], y[n : 2 * n]
    J, bias = tip_jacobian_and_bias(theta, theta_dot, lengths)
    b = task_acceleration(t, radius) - bias
    if spec is not None and (spec.kind == "weighted" or spec.has_potential):
        if spec.kind == "kinetic":
            M = mass_matrix(theta, lengths, masses)
            V = coriolis_lagrangian(theta, theta_dot, lengths, masses)
        else:
            M = np.asarray(spec.weight, dtype=float)
            V = np.zeros(n)
        g = 0.0
        if spec.has_potential:
            g = float(np.real(potential_value(theta, lengths, spec)))
            V = V - spec.rho * potential_gradient(theta, lengths, spec)
        Minv = np.linalg.inv(M)
        JM = Minv @ J.T @ np.linalg.inv(J @ Minv @ J.T)  # J_M⁺, eq. (9)
        acc = JM @ b - (np.eye(n) - JM @ J) @ Minv @ V
        power = 0.5 * theta_dot @ M @ theta_dot + spec.rho * g
        return np.concatenate([theta_dot, acc, [power]])
    if not kinetic:
        acc = np.linalg.pinv(J) @ b
        power = 0.5 * theta_dot @ theta_dot
    else:
        M = mass_matrix(theta, lengths, masses)
        V = coriolis_lagrangian(theta, theta_dot, lengths, masses)
        Minv = np.linalg.inv(M)
        JM = Minv @ J.T @ np.linalg.inv(J @ Minv @ J.T)  # weighted pseudoinverse J_M⁺
        acc = JM @ b - (np.eye(n) - JM @ J) @ Minv @ V
        power = 0.5 * theta_dot @ M @ theta_dot
    return np.concatenate([theta_dot, acc, [power]])


def reference_shoot(
    theta0: FloatArray,
    theta_dot0: FloatArray,
    lengths: FloatArray,
    masses: FloatArray,
    radius: Any,
    kinetic: bool,
    *,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    spec: CostSpec | None = None,
) -> FloatArray:
    """(θ(t₁), θ̇(t₁), r) by ``solve_ivp`` DOP853 over t ∈ [0, 1] (``spec``: the whole cost; ``radius``: R or a task)."""
    y0 = np.concatenate([theta0, theta_dot0, [0.0]])
    sol = solve_ivp(
        reference_rhs,
        (0.0, 1.0),
        y0,
        method="DOP853",
        rtol=rtol,
        atol=atol,
        args=(np.asarray(lengths, float), np.asarray(masses, float), radius, kinetic, spec),
    )
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol.y[:, -1]
