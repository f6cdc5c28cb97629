"""Compiled (numba) kinematics, dynamics and the adaptive DOP853 shooter.

Everything the solver evaluates in its inner loop lives here, written as scalar
loops over the links so that numba turns it into tight machine code. The same
functions are called from Python by :class:`core.Arm`, so the tests check exactly
the code the integrator runs.

State layout of one shot: ``y = (θ (n), θ̇ (n), r)`` where ``r = ∫ p dt`` (eq. 1).
Compilation is cached on disk (``cache=True``), so only the first process compiles.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dop

from ._errors import (
    STATUS_DRIFT,
    STATUS_MAX_STEPS,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_SINGULAR,
    STATUS_STEP_UNDERFLOW,
)

TWO_PI = 2.0 * math.pi

# DOP853 tableau (Hairer, Nørsett & Wanner), as scipy.integrate ships it.
_NS = _dop.N_STAGES
_A = np.ascontiguousarray(_dop.A[:_NS, :_NS])
_B = np.ascontiguousarray(_dop.B)
_C = np.ascontiguousarray(_dop.C[:_NS])
_E3 = np.ascontiguousarray(_dop.E3)
_E5 = np.ascontiguousarray(_dop.E5)

_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0

# Rows of the per-shot scratch array ``work`` (shape (_WORK_ROWS, n)).
_PHI, _S, _CO, _PX, _PY, _JX, _JY, _V, _W, _AX, _AY, _PHID = range(12)
_WORK_ROWS = 12


@njit(cache=True, nogil=True)
def forward(theta, lengths, work):
    """Absolute angles, their sines/cosines and joint positions p_1..p_n into ``work``.

    ``p_i`` is the distal end of link i (p_n is the tip); the base p_0 is the origin.
    """
    n = theta.shape[0]
    phi = 0.0
    x = 0.0
    y = 0.0
    for k in range(n):
        phi += theta[k]
        s = math.sin(phi)
        c = math.cos(phi)
        x += lengths[k] * c
        y += lengths[k] * s
        work[_PHI, k] = phi
        work[_S, k] = s
        work[_CO, k] = c
        work[_PX, k] = x
        work[_PY, k] = y


@njit(cache=True, nogil=True)
def jacobian_rows(lengths, work):
    """The tip Jacobian J (2×n) into rows ``_JX``, ``_JY`` of ``work`` (after ``forward``)."""
    n = lengths.shape[0]
    jx = 0.0
    jy = 0.0
    for k in range(n - 1, -1, -1):
        jx -= lengths[k] * work[_S, k]
        jy += lengths[k] * work[_CO, k]
        work[_JX, k] = jx
        work[_JY, k] = jy


@njit(cache=True, nogil=True)
def inertia(lengths, masses, work, out):
    """Inertia M(θ) of point masses at the links' distal ends: M = Σ_i m_i J_iᵀ J_i.

    Column j of J_i (j ≤ i) is ẑ × (p_i − p_{j−1}), so
    M_jk = Σ_{i ≥ max(j,k)} m_i (p_i − p_{j−1})·(p_i − p_{k−1}).
    """
    n = lengths.shape[0]
    for j in range(n):
        xj = work[_PX, j - 1] if j > 0 else 0.0
        yj = work[_PY, j - 1] if j > 0 else 0.0
        for k in range(j, n):
            xk = work[_PX, k - 1] if k > 0 else 0.0
            yk = work[_PY, k - 1] if k > 0 else 0.0
            acc = 0.0
            for i in range(k, n):
                acc += masses[i] * (
                    (work[_PX, i] - xj) * (work[_PX, i] - xk)
                    + (work[_PY, i] - yj) * (work[_PY, i] - yk)
                )
            out[j, k] = acc
            out[k, j] = acc


@njit(cache=True, nogil=True)
def coriolis(theta_dot, lengths, masses, work, out):
    """V_cc = Ṁθ̇ − ∂/∂θ(½θ̇ᵀMθ̇) for point masses: Σ_i m_i J_iᵀ (J̇_i θ̇).

    J̇_i θ̇ = −Σ_{k≤i} φ̇_k² (p_k − p_{k−1}) is the centripetal acceleration of mass i.
    Also leaves the absolute rates φ̇ in row ``_PHID`` of ``work``.
    """
    n = lengths.shape[0]
    phid = 0.0
    ax = 0.0
    ay = 0.0
    for k in range(n):
        phid += theta_dot[k]
        work[_PHID, k] = phid
        w2 = phid * phid
        ax -= w2 * lengths[k] * work[_CO, k]
        ay -= w2 * lengths[k] * work[_S, k]
        work[_AX, k] = ax
        work[_AY, k] = ay
    for j in range(n):
        xj = work[_PX, j - 1] if j > 0 else 0.0
        yj = work[_PY, j - 1] if j > 0 else 0.0
        acc = 0.0
        for i in range(j, n):
            # (ẑ × (p_i − p_{j−1})) · a_i
            acc += masses[i] * (
                -(work[_PY, i] - yj) * work[_AX, i] + (work[_PX, i] - xj) * work[_AY, i]
            )
        out[j] = acc


@njit(cache=True, nogil=True)
def _cholesky_solve(L, b, n):
    """Solve (L Lᵀ) x = b in place of ``b``, L lower-triangular."""
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * b[k]
        b[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * b[k]
        b[i] = acc / L[i, i]


@njit(cache=True, nogil=True)
def _cholesky(M, L, n):
    """Lower Cholesky factor of the SPD matrix M into L; False if M is not SPD."""
    for j in range(n):
        acc = M[j, j]
        for k in range(j):
            acc -= L[j, k] * L[j, k]
        if not acc > 0.0:
            return False
        d = math.sqrt(acc)
        L[j, j] = d
        for i in range(j + 1, n):
            acc = M[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / d
        for i in range(j):
            L[i, j] = 0.0
    return True


@njit(cache=True, nogil=True)
def smallest_singular_value(work, n):
    """σ_min of J (2×n) from the eigenvalues of JJᵀ (rows ``_JX``, ``_JY`` of ``work``)."""
    a = 0.0
    b = 0.0
    d = 0.0
    for k in range(n):
        a += work[_JX, k] * work[_JX, k]
        b += work[_JX, k] * work[_JY, k]
        d += work[_JY, k] * work[_JY, k]
    half = 0.5 * (a - d)
    lam = 0.5 * (a + d) - math.sqrt(half * half + b * b)
    return math.sqrt(max(lam, 0.0))


@njit(cache=True, nogil=True)
def rhs(t, y, dy, lengths, masses, radius, kinetic, work, mats):
    """Right-hand side of the Euler–Lagrange ODE for the circle task (eq. 24).

    velocity cost, p = ½‖θ̇‖²:   θ̈ = J⁺(ẍ − J̇θ̇)                               (eq. 11)
    kinetic cost, p = ½θ̇ᵀMθ̇:   θ̈ = J_M⁺(ẍ − J̇θ̇) − (I − J_M⁺J) M⁻¹ V_cc    (eq. 10, ρ = 0)

    Both are solved as Mθ̈ + V = Jᵀλ, Jθ̈ = ẍ − J̇θ̇ (M = I, V = 0 for velocity), i.e.
    θ̈ = A λ − w with A = M⁻¹Jᵀ, w = M⁻¹V and λ = (JA)⁻¹(ẍ − J̇θ̇ + J w).
    Writes dy and returns the determinant of JM⁻¹Jᵀ (≤ 0 means singular).
    """
    n = lengths.shape[0]
    theta = y[:n]
    theta_dot = y[n : 2 * n]
    forward(theta, lengths, work)
    jacobian_rows(lengths, work)
    # J̇θ̇ and V_cc (coriolis also stores the absolute rates φ̇ and a_n = J̇θ̇)
    if kinetic:
        coriolis(theta_dot, lengths, masses, work, work[_V])
        jdx = work[_AX, n - 1]
        jdy = work[_AY, n - 1]
    else:
        phid = 0.0
        jdx = 0.0
        jdy = 0.0
        for k in range(n):
            phid += theta_dot[k]
            w2 = phid * phid
            jdx -= w2 * lengths[k] * work[_CO, k]
            jdy -= w2 * lengths[k] * work[_S, k]
    # ẍ(t) of eq. (24): x = (−R cos 2πt + C, −R sin 2πt)
    omega2r = TWO_PI * TWO_PI * radius
    arg = TWO_PI * t
    bx = omega2r * math.cos(arg) - jdx
    by = omega2r * math.sin(arg) - jdy
    for k in range(n):
        dy[k] = theta_dot[k]
    if kinetic:
        M = mats[0]
        L = mats[1]
        inertia(lengths, masses, work, M)
        if not _cholesky(M, L, n):
            for k in range(2 * n + 1):
                dy[k] = math.nan
            return 0.0
        ax_ = work[_AX]  # reuse as scratch for A = M⁻¹Jᵀ (columns x, y)
        ay_ = work[_AY]
        w = work[_W]
        for k in range(n):
            ax_[k] = work[_JX, k]
            ay_[k] = work[_JY, k]
            w[k] = work[_V, k]
        _cholesky_solve(L, ax_, n)
        _cholesky_solve(L, ay_, n)
        _cholesky_solve(L, w, n)
        s11 = 0.0
        s12 = 0.0
        s22 = 0.0
        jwx = 0.0
        jwy = 0.0
        energy = 0.0
        for k in range(n):
            s11 += work[_JX, k] * ax_[k]
            s12 += work[_JX, k] * ay_[k]
            s22 += work[_JY, k] * ay_[k]
            jwx += work[_JX, k] * w[k]
            jwy += work[_JY, k] * w[k]
            mq = 0.0
            for j in range(n):
                mq += M[k, j] * theta_dot[j]
            energy += theta_dot[k] * mq
        det = s11 * s22 - s12 * s12
        gx = bx + jwx
        gy = by + jwy
        lx = (s22 * gx - s12 * gy) / det
        ly = (s11 * gy - s12 * gx) / det
        for k in range(n):
            dy[n + k] = ax_[k] * lx + ay_[k] * ly - w[k]
        dy[2 * n] = 0.5 * energy
        return det
    s11 = 0.0
    s12 = 0.0
    s22 = 0.0
    energy = 0.0
    for k in range(n):
        jx = work[_JX, k]
        jy = work[_JY, k]
        s11 += jx * jx
        s12 += jx * jy
        s22 += jy * jy
        energy += theta_dot[k] * theta_dot[k]
    det = s11 * s22 - s12 * s12
    lx = (s22 * bx - s12 * by) / det
    ly = (s11 * by - s12 * bx) / det
    for k in range(n):
        dy[n + k] = work[_JX, k] * lx + work[_JY, k] * ly
    dy[2 * n] = 0.5 * energy
    return det


@njit(cache=True, nogil=True)
def integrate(
    y0, t0, t1, lengths, masses, radius, center, kinetic, rtol, atol, max_steps,
    sv_floor, t_out, y_out, work, mats, K, y_new, y_tmp, err5, err3,
):
    """Adaptive DOP853 from t0 to t1 (scipy's step control, written for numba).

    ``y0`` is overwritten with y(t1). If ``t_out`` is non-empty, steps are clipped to
    land on its (increasing) times and the state there is written to ``y_out``.
    Returns (status, steps, smallest singular value of J met at the steps, tip drift).
    """
    n = lengths.shape[0]
    dim = 2 * n + 1
    y = y0
    t = t0
    sv_min = math.inf
    n_out = t_out.shape[0]
    i_out = 0
    while i_out < n_out and t_out[i_out] <= t0:
        for k in range(dim):
            y_out[i_out, k] = y[k]
        i_out += 1
    rhs(t, y, K[0], lengths, masses, radius, kinetic, work, mats)
    sv = smallest_singular_value(work, n)
    sv_min = min(sv_min, sv)
    # initial step (Hairer's heuristic, as scipy's select_initial_step)
    d0 = 0.0
    d1 = 0.0
    for k in range(dim):
        sc = atol + abs(y[k]) * rtol
        d0 += (y[k] / sc) ** 2
        d1 += (K[0, k] / sc) ** 2
    d0 = math.sqrt(d0 / dim)
    d1 = math.sqrt(d1 / dim)
    h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h = min(h, t1 - t0)
    steps = 0
    status = STATUS_OK
    while t < t1:
        if steps >= max_steps:
            status = STATUS_MAX_STEPS
            break
        h_min = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h < h_min:
            status = STATUS_STEP_UNDERFLOW
            break
        target = t1
        if i_out < n_out and t_out[i_out] < t1:
            target = t_out[i_out]
        h_step = h
        landing = False
        if t + h_step >= target:
            h_step = target - t
            landing = True
        # stages
        for s in range(1, _NS):
            for k in range(dim):
                y_tmp[k] = y[k]
            for j in range(s):
                a = h_step * _A[s, j]
                if a != 0.0:
                    Kj = K[j]
                    for k in range(dim):
                        y_tmp[k] += a * Kj[k]
            rhs(t + _C[s] * h_step, y_tmp, K[s], lengths, masses, radius, kinetic, work, mats)
        for k in range(dim):
            y_new[k] = y[k]
        for j in range(_NS):
            b = h_step * _B[j]
            if b != 0.0:
                Kj = K[j]
                for k in range(dim):
                    y_new[k] += b * Kj[k]
        t_new = t + h_step
        if landing:
            t_new = target
        det = rhs(t_new, y_new, K[_NS], lengths, masses, radius, kinetic, work, mats)
        # error estimate (scipy's _estimate_error_norm for DOP853)
        for k in range(dim):
            err5[k] = 0.0
            err3[k] = 0.0
        for j in range(_NS + 1):
            c5 = _E5[j]
            c3 = _E3[j]
            Kj = K[j]
            for k in range(dim):
                err5[k] += c5 * Kj[k]
                err3[k] += c3 * Kj[k]
        e5 = 0.0
        e3 = 0.0
        finite = True
        for k in range(dim):
            if not math.isfinite(y_new[k]) or not math.isfinite(K[_NS, k]):
                finite = False
            sc = atol + max(abs(y[k]), abs(y_new[k])) * rtol
            e5 += (err5[k] / sc) ** 2
            e3 += (err3[k] / sc) ** 2
        if not finite or not det > 0.0:
            h *= _MIN_FACTOR
            steps += 1
            continue
        denom = e5 + 0.01 * e3
        err = abs(h_step) * e5 / math.sqrt(denom * dim) if denom > 0.0 else 0.0
        steps += 1
        if err < 1.0:
            if err == 0.0:
                factor = _MAX_FACTOR
            else:
                factor = min(_MAX_FACTOR, _SAFETY * err ** (-1.0 / 8.0))
            if not landing or h_step >= h:
                h = h_step * factor
            t = t_new
            for k in range(dim):
                y[k] = y_new[k]
                K[0, k] = K[_NS, k]
            sv = smallest_singular_value(work, n)
            sv_min = min(sv_min, sv)
            if sv < sv_floor:
                status = STATUS_SINGULAR
                break
            while i_out < n_out and t_out[i_out] <= t:
                for k in range(dim):
                    y_out[i_out, k] = y[k]
                i_out += 1
        else:
            h = h_step * max(_MIN_FACTOR, _SAFETY * err ** (-1.0 / 8.0))
    drift = math.nan
    if status == STATUS_OK:
        for k in range(dim):
            if not math.isfinite(y[k]):
                status = STATUS_NONFINITE
                break
    if status == STATUS_OK:
        forward(y[:n], lengths, work)
        arg = TWO_PI * t1
        dx = work[_PX, n - 1] - (-radius * math.cos(arg) + center)
        dyy = work[_PY, n - 1] - (-radius * math.sin(arg))
        drift = math.sqrt(dx * dx + dyy * dyy)
        if drift > 1e-6:
            status = STATUS_DRIFT
    return status, steps, sv_min, drift


@njit(cache=True, nogil=True)
def shoot_batch(
    theta0, theta_dot_particular, Z, mus, lengths, masses, radius, center, kinetic,
    rtol, atol, max_steps, sv_floor, out_state, out_status, out_steps, out_sv, out_drift,
):
    """Shoot every row of ``mus``: θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17), t from 0 to 1.

    ``out_state[i]`` receives (θ(t₁), θ̇(t₁), r) of sample i.
    """
    n = lengths.shape[0]
    dim = 2 * n + 1
    n_mu = Z.shape[1]
    work = np.empty((_WORK_ROWS, n))
    mats = np.empty((2, n, n))
    K = np.empty((_NS + 1, dim))
    y_new = np.empty(dim)
    y_tmp = np.empty(dim)
    err5 = np.empty(dim)
    err3 = np.empty(dim)
    t_out = np.empty(0)
    y_out = np.empty((0, dim))
    for i in range(mus.shape[0]):
        y = out_state[i]
        for k in range(n):
            v = theta_dot_particular[k]
            for j in range(n_mu):
                v -= Z[k, j] * mus[i, j]
            y[k] = theta0[k]
            y[n + k] = v
        y[2 * n] = 0.0
        status, steps, sv, drift = integrate(
            y, 0.0, 1.0, lengths, masses, radius, center, kinetic, rtol, atol,
            max_steps, sv_floor, t_out, y_out, work, mats, K, y_new, y_tmp, err5, err3,
        )
        out_status[i] = status
        out_steps[i] = steps
        out_sv[i] = sv
        out_drift[i] = drift


@njit(cache=True, nogil=True)
def trajectory(
    y0, t_out, lengths, masses, radius, center, kinetic, rtol, atol, max_steps, sv_floor, y_out,
):
    """Integrate from t=0 to t_out[-1] writing the state at every t_out into ``y_out``."""
    n = lengths.shape[0]
    dim = 2 * n + 1
    work = np.empty((_WORK_ROWS, n))
    mats = np.empty((2, n, n))
    K = np.empty((_NS + 1, dim))
    y_new = np.empty(dim)
    y_tmp = np.empty(dim)
    err5 = np.empty(dim)
    err3 = np.empty(dim)
    y = y0.copy()
    return integrate(
        y, 0.0, t_out[-1], lengths, masses, radius, center, kinetic, rtol, atol,
        max_steps, sv_floor, t_out, y_out, work, mats, K, y_new, y_tmp, err5, err3,
    )


@njit(cache=True, nogil=True)
def evaluate_rhs(t, y, lengths, masses, radius, kinetic):
    """One right-hand side evaluation from Python (tests, reference comparison)."""
    n = lengths.shape[0]
    work = np.empty((_WORK_ROWS, n))
    mats = np.empty((2, n, n))
    dy = np.empty(2 * n + 1)
    rhs(t, y, dy, lengths, masses, radius, kinetic, work, mats)
    return dy


@njit(cache=True, nogil=True)
def arm_terms(theta, theta_dot, lengths, masses):
    """(joint positions (n,2), J (2,n), J̇θ̇ (2,), M (n,n), V_cc (n,)) at one state."""
    n = lengths.shape[0]
    work = np.empty((_WORK_ROWS, n))
    forward(theta, lengths, work)
    jacobian_rows(lengths, work)
    points = np.empty((n, 2))
    J = np.empty((2, n))
    for k in range(n):
        points[k, 0] = work[_PX, k]
        points[k, 1] = work[_PY, k]
        J[0, k] = work[_JX, k]
        J[1, k] = work[_JY, k]
    M = np.empty((n, n))
    inertia(lengths, masses, work, M)
    V = np.empty(n)
    coriolis(theta_dot, lengths, masses, work, V)
    jdot = np.array([work[_AX, n - 1], work[_AY, n - 1]])
    return points, J, jdot, M, V
