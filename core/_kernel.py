"""Compiled (numba) kinematics, dynamics and the adaptive DOP853 shooter.

Everything the solver evaluates in its inner loop lives here, written as scalar
loops over the links so that numba turns it into tight machine code. The same
functions are called from Python by :class:`core.Arm`, so the tests check exactly
the code the integrator runs.

Two integrators share the DOP853 step control: the scalar :func:`integrate` (one shot,
dense output for :func:`trajectory`; state ``y = (θ (n), θ̇ (n), r)`` with
``r = ∫ p dt``, eq. 1) and the batched :func:`shoot_batch`, which steps LANES samples
at once on an augmented, trigonometry-free state (see "Batched shooter" below).
Compilation is cached on disk (``cache=True``), so only the first process compiles;
``core._cache.njit`` discards and rebuilds a corrupt cache entry, and compiles in
memory when no cache location is writable.
"""

from __future__ import annotations

import math

import numpy as np
from numba import literal_unroll
from scipy.integrate._ivp import dop853_coefficients as _dop

from ._cache import njit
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
_H_MAX = 0.03
"""Largest step (of the unit period): on long smooth steps DOP853's error estimate can
read low, which showed up as isolated μ with 10x the error of their neighbours."""

# Rows of the per-shot scratch array ``work`` (shape (_WORK_ROWS, n)).
_PHI, _S, _CO, _PX, _PY, _JX, _JY, _V, _W, _AX, _AY, _PHID, _G = range(13)
_WORK_ROWS = 13

SEGMENT_BLEND = 0.05
"""δ of the smoothed clamp in the obstacle potential (core._cost documents g)."""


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


@njit(cache=True, nogil=True, error_model="numpy")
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


@njit(cache=True, nogil=True, error_model="numpy")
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


@njit(cache=True, nogil=True, error_model="numpy")
def task_point(tp, t, order):
    """x(t) (``order`` 0), ẋ(t) (1) or ẍ(t) (2) of the task ``tp`` (``core.Task.kernel_parameters``).

    x(u) = c + Σ_k (a_k cos 2πku + b_k sin 2πku) with u = s(t): s = t (tp[1] = 0) or the
    rest-to-rest law s = t − sin(2πt)/2π (tp[1] = 1); ẋ = x'(u)ṡ, ẍ = x''(u)ṡ² + x'(u)s̈.
    cos/sin 2πku come from cos/sin 2πu by the angle-addition recurrence.
    """
    K = int(tp[0])
    arg = TWO_PI * t
    c1 = math.cos(arg)
    s1 = math.sin(arg)
    sd = 1.0
    sdd = 0.0
    if tp[1] != 0.0:
        sd = 1.0 - c1
        sdd = TWO_PI * s1
        cs = math.cos(s1)
        ss = math.sin(s1)
        c1, s1 = c1 * cs + s1 * ss, s1 * cs - c1 * ss  # 2πu = 2πt − sin 2πt
    ck = c1
    sk = s1
    px = 0.0
    py = 0.0
    vx = 0.0
    vy = 0.0
    for k in range(K):
        if k > 0:
            ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        if order == 0:
            q = 4 + 4 * k
        elif order == 1:
            q = 4 + 4 * K + 4 * k
        else:
            q = 4 + 8 * K + 4 * k
        px += tp[q] * ck + tp[q + 2] * sk
        py += tp[q + 1] * ck + tp[q + 3] * sk
        if order == 2 and tp[1] != 0.0:
            q = 4 + 4 * K + 4 * k
            vx += tp[q] * ck + tp[q + 2] * sk
            vy += tp[q + 1] * ck + tp[q + 3] * sk
    if order == 0:
        return px + tp[2], py + tp[3]
    if order == 1:
        return px * sd, py * sd
    if tp[1] == 0.0:
        return px, py
    return px * sd * sd + vx * sdd, py * sd * sd + vy * sdd



@njit(cache=True, nogil=True, error_model="numpy")
def _rhs_plain(t, y, dy, lengths, masses, tp, kinetic, work, mats):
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
    # ẍ(t) of the task (eq. 24 for the circle)
    xddx, xddy = task_point(tp, t, 2)
    bx = xddx - jdx
    by = xddy - jdy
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


# ---------------------------------------------------------------------------
# The whole cost of eq. (6): p = ½θ̇ᵀMθ̇ + ρ g(θ)
# ---------------------------------------------------------------------------
#
# ``cp`` = (metric, mats, ρ, potential, discs, s) as core._cost.CostSpec.kernel_parameters
# gives it: metric 0 = velocity (M = I), 1 = kinetic (point-mass M(θ)), 2 = weighted
# (M = W constant, mats = [W, W⁻¹]); potential 0 = none, 1 = manipulability
# w = √det(JJᵀ), 2 = obstacles (discs (cₓ, c_y, R) rows, range s). The definitions of g
# are in core._cost; here are g and its analytic gradient g_θ.


@njit(cache=True, nogil=True, error_model="numpy")
def _smooth_clamp(u, delta):
    """σ(u) and σ'(u): the C⁴ smoothing of clamp(u, 0, 1) of core._cost (blend width δ).

    Without branches (selects only), so the lane loops that call it vectorize: with
    w = min(u, 1 − u) the distance to the nearer end, x = clamp((w + δ)/(2δ), 0, 1),
    σ = u where w ≥ δ, else the blend 2δx⁵(7 − 14x + 10x² − 2.5x³) (mirrored, 1 − it,
    at the far end).
    """
    w = min(u, 1.0 - u)
    x = min(max((w + delta) * (0.5 / delta), 0.0), 1.0)
    x4 = x * x * x * x
    b = 2.0 * delta * x4 * x * (7.0 + x * (-14.0 + x * (10.0 - 2.5 * x)))
    db = x4 * (35.0 + x * (-84.0 + x * (70.0 - 20.0 * x)))
    blend = b if u < 0.5 else 1.0 - b
    mid = w >= delta
    return (u if mid else blend), (1.0 if mid else db)


@njit(cache=True, nogil=True, error_model="numpy")
def _disc_link(ax, ay, rx, ry, inv_l2, cx, cy, radius, inv_s):
    """One link (a, a + r, 1/|r|² = inv_l2) and one disc (c, R) of the obstacle potential.

    Returns (φ(d), ẽₓ, ẽ_y, c×ẽ) with d the smoothed clearance of core._cost and
    ẽ = φ'(d)/|e| · (e − σ'(u)(e·r)/l² · r), e = q − c, the link's force term: the
    link contributes (c − p_{k−1})×ẽ to ∂g/∂θ_k for every k up to its own joint
    (see :func:`_potential`). Without branches (0 beyond the range s = 1/inv_s).
    """
    u = ((cx - ax) * rx + (cy - ay) * ry) * inv_l2
    sig, dsig = _smooth_clamp(u, SEGMENT_BLEND)
    ex = ax + sig * rx - cx
    ey = ay + sig * ry - cy
    dist = math.sqrt(ex * ex + ey * ey)
    z = max(1.0 - (dist - radius) * inv_s, 0.0)
    z4 = z * z * z * z
    inv_d = 1.0 / dist
    coef = (-5.0 * inv_s) * z4 * inv_d if dist > 0.0 else 0.0  # on the centre itself: no direction, no force
    beta = dsig * (ex * rx + ey * ry) * inv_l2
    etx = coef * (ex - beta * rx)
    ety = coef * (ey - beta * ry)
    return z4 * z, etx, ety, cx * ety - cy * etx


@njit(cache=True, nogil=True, error_model="numpy")
def _manipulability_term(px, py, sx, sy, t00, t01, t10, t11, g11, g12, g22):
    """Step k of ∂det(JJᵀ)/∂θ_k (see :func:`_potential`), P_k = (px, py) = f − p_{k−1}.

    (sx, sy) = Σ_{j<k} J_j and t = Σ_{j≥k} P_j J_jᵀ on entry; returns
    (∂det/∂θ_k, the sums for k + 1) (J_k = ẑ×P_k = (−py, px)).
    """
    x00 = px * sx + t00
    x01 = px * sy + t01
    x10 = py * sx + t10
    x11 = py * sy + t11
    ddet = -2.0 * (g22 * x00 + g11 * x11) + 2.0 * g12 * (x01 + x10)
    jx = -py
    jy = px
    return ddet, sx + jx, sy + jy, t00 - px * jx, t01 - px * jy, t10 - py * jx, t11 - py * jy


@njit(cache=True, nogil=True, error_model="numpy")
def _potential(lengths, potential, discs, reach_s, work, grad):
    """g(θ) (returned) and g_θ (into ``grad``, shape (n,)) from rows _S, _CO, _PX, _PY.

    Manipulability: with P_m = f − p_{m−1} (p_{−1} = 0), column m of J is ẑ×P_m and
    ∂J_j/∂θ_k = −P_max(j,k), so ∂(JJᵀ)/∂θ_k = −(X_k + X_kᵀ) with
    X_k = P_k (Σ_{j<k} J_j)ᵀ + Σ_{j≥k} P_j J_jᵀ, and ∂w = ∂det(JJᵀ)/(2w).
    Obstacles: a point of link i moves by ∂q/∂θ_k = ẑ×(q − p_{k−1}) (k ≤ i) and
    ∂u/∂θ_k = r×(c − p_{k−1})/l², so ∂g/∂θ_k = Σ_{i≥k} (c − p_{k−1})×ẽ_i with
    ẽ = φ'(d)/|e| · (e − σ'(u)(e·r)/l² · r), e = q − c: suffix sums from the tip.
    """
    n = lengths.shape[0]
    for k in range(n):
        grad[k] = 0.0
    fx = work[_PX, n - 1]
    fy = work[_PY, n - 1]
    if potential == 1:
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        for m in range(n):
            px = fx - (work[_PX, m - 1] if m > 0 else 0.0)
            py = fy - (work[_PY, m - 1] if m > 0 else 0.0)
            g11 += py * py  # J_m = (−py, px)
            g12 -= py * px
            g22 += px * px
        w = math.sqrt(max(g11 * g22 - g12 * g12, 0.0))
        # Σ_j P_j J_jᵀ = [[g12, g22], [−g11, −g12]]; Σ_{j<0} J_j = 0
        sx, sy, t00, t01, t10, t11 = 0.0, 0.0, g12, g22, -g11, -g12
        for k in range(n):
            px = fx - (work[_PX, k - 1] if k > 0 else 0.0)
            py = fy - (work[_PY, k - 1] if k > 0 else 0.0)
            ddet, sx, sy, t00, t01, t10, t11 = _manipulability_term(
                px, py, sx, sy, t00, t01, t10, t11, g11, g12, g22
            )
            grad[k] = ddet / (2.0 * w)
        return w
    # obstacles
    g = 0.0
    fsx = 0.0  # Σ_{i≥k} ẽ_i and Σ_{i≥k} c×ẽ_i
    fsy = 0.0
    ts = 0.0
    inv_s = 1.0 / reach_s
    for ii in range(n):
        i = n - 1 - ii
        ax = work[_PX, i - 1] if i > 0 else 0.0
        ay = work[_PY, i - 1] if i > 0 else 0.0
        li = lengths[i]
        rx = li * work[_CO, i]
        ry = li * work[_S, i]
        for o in range(discs.shape[0]):
            phi, etx, ety, tq = _disc_link(ax, ay, rx, ry, 1.0 / (li * li), discs[o, 0], discs[o, 1], discs[o, 2], inv_s)
            g += phi
            fsx += etx
            fsy += ety
            ts += tq
        grad[i] = ts - (ax * fsy - ay * fsx)
    return g


@njit(cache=True, nogil=True, error_model="numpy")
def _accel(theta_dot, xddx, xddy, lengths, masses, cp, work, mats, acc):
    """θ̈ of eq. (9)/(10) with the whole cost ``cp`` into ``acc``; returns (det(JM⁻¹Jᵀ), p).

    Needs rows _S, _CO, _PX, _PY of ``work`` (``forward``). Solved as Mθ̈ + V = Jᵀλ,
    Jθ̈ = ẍ − J̇θ̇ with V = V_cc − ρ g_θ (V_cc = 0 for a constant M): θ̈ = Aλ − w,
    A = M⁻¹Jᵀ, w = M⁻¹V, λ = (JA)⁻¹(ẍ − J̇θ̇ + Jw). ``mats``: (2, n, n) scratch.
    """
    n = lengths.shape[0]
    kind = cp[0]
    rho = cp[2]
    jacobian_rows(lengths, work)
    V = work[_V]
    if kind == 1:
        coriolis(theta_dot, lengths, masses, work, V)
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
            V[k] = 0.0
    g = 0.0
    if cp[3] != 0:
        g = _potential(lengths, cp[3], cp[4], cp[5], work, work[_G])
        for k in range(n):
            V[k] -= rho * work[_G, k]
    bx = xddx - jdx
    by = xddy - jdy
    ax_ = work[_AX]
    ay_ = work[_AY]
    w = work[_W]
    energy = 0.0
    if kind == 1:
        M = mats[0]
        L = mats[1]
        inertia(lengths, masses, work, M)
        if not _cholesky(M, L, n):
            for k in range(n):
                acc[k] = math.nan
            return 0.0, math.nan
        for k in range(n):
            ax_[k] = work[_JX, k]
            ay_[k] = work[_JY, k]
            w[k] = V[k]
        _cholesky_solve(L, ax_, n)
        _cholesky_solve(L, ay_, n)
        _cholesky_solve(L, w, n)
        for k in range(n):
            mq = 0.0
            for j in range(n):
                mq += M[k, j] * theta_dot[j]
            energy += theta_dot[k] * mq
    elif kind == 2:
        Wm = cp[1][0]
        Wi = cp[1][1]
        for k in range(n):
            a = 0.0
            b = 0.0
            c = 0.0
            mq = 0.0
            for j in range(n):
                a += Wi[k, j] * work[_JX, j]
                b += Wi[k, j] * work[_JY, j]
                c += Wi[k, j] * V[j]
                mq += Wm[k, j] * theta_dot[j]
            ax_[k] = a
            ay_[k] = b
            w[k] = c
            energy += theta_dot[k] * mq
    else:
        for k in range(n):
            ax_[k] = work[_JX, k]
            ay_[k] = work[_JY, k]
            w[k] = V[k]
            energy += theta_dot[k] * theta_dot[k]
    s11 = 0.0
    s12 = 0.0
    s22 = 0.0
    jwx = 0.0
    jwy = 0.0
    for k in range(n):
        s11 += work[_JX, k] * ax_[k]
        s12 += work[_JX, k] * ay_[k]
        s22 += work[_JY, k] * ay_[k]
        jwx += work[_JX, k] * w[k]
        jwy += work[_JY, k] * w[k]
    det = s11 * s22 - s12 * s12
    gx = bx + jwx
    gy = by + jwy
    lx = (s22 * gx - s12 * gy) / det
    ly = (s11 * gy - s12 * gx) / det
    for k in range(n):
        acc[k] = ax_[k] * lx + ay_[k] * ly - w[k]
    return det, 0.5 * energy + rho * g


@njit(cache=True, nogil=True, error_model="numpy")
def rhs(t, y, dy, lengths, masses, tp, cp, work, mats):
    """Right-hand side of eq. (9)/(10) for the circle task (eq. 24) and the cost ``cp``.

    velocity cost, p = ½‖θ̇‖²:   θ̈ = J⁺(ẍ − J̇θ̇)                               (eq. 11)
    kinetic cost, p = ½θ̇ᵀMθ̇:   θ̈ = J_M⁺(ẍ − J̇θ̇) − (I − J_M⁺J) M⁻¹ V_cc    (eq. 10, ρ = 0)
    on their own path (:func:`_rhs_plain`); a weighted metric or a potential term ρ g
    through :func:`_accel`. Writes dy = (θ̇, θ̈, p) and returns det(JM⁻¹Jᵀ) (≤ 0: singular).
    """
    if cp[3] == 0 and cp[0] != 2:
        return _rhs_plain(t, y, dy, lengths, masses, tp, cp[0] == 1, work, mats)
    n = lengths.shape[0]
    forward(y[:n], lengths, work)
    for k in range(n):
        dy[k] = y[n + k]
    xddx, xddy = task_point(tp, t, 2)
    det, p = _accel(y[n : 2 * n], xddx, xddy, lengths, masses, cp, work, mats, dy[n : 2 * n])
    dy[2 * n] = p
    if not det > 0.0 or not math.isfinite(p):
        for k in range(2 * n + 1):
            dy[k] = math.nan
    return det


@njit(cache=True, nogil=True)
def potential_terms(theta, lengths, cp):
    """(g(θ), g_θ (n,)) of the cost ``cp`` at one configuration (0 and zeros without one)."""
    n = lengths.shape[0]
    work = np.empty((_WORK_ROWS, n))
    grad = np.zeros(n)
    if cp[3] == 0:
        return 0.0, grad
    forward(theta, lengths, work)
    g = _potential(lengths, cp[3], cp[4], cp[5], work, grad)
    return g, grad


@njit(cache=True, nogil=True, error_model="numpy")
def integrate(
    y0, t0, t1, lengths, masses, tp, cp, rtol, atol, max_steps,
    sv_floor, t_out, y_out, work, mats, K, y_new, y_tmp, err5, err3,
):
    """Adaptive DOP853 from t0 to t1 (scipy's step control, written for numba).

    ``y0`` is overwritten with y(t1). If ``t_out`` is non-empty, steps are clipped to
    land on its (increasing) times and the state there is written to ``y_out``.
    Returns (status, steps, smallest singular value of J met at the steps, tip drift).
    Error norm and step cap as in :func:`shoot_batch` (absolute on θ and θ̇, rtol on r
    only, h ≤ _H_MAX), so both paths agree to the same accuracy at one tolerance.
    """
    n = lengths.shape[0]
    dim = 2 * n + 1
    y = y0
    t = t0
    fx0, fy0 = _tip(y[:n], lengths)
    x0x, x0y = task_point(tp, t0, 0)
    ex0 = fx0 - x0x
    ey0 = fy0 - x0y
    sv_min = math.inf
    n_out = t_out.shape[0]
    i_out = 0
    while i_out < n_out and t_out[i_out] <= t0:
        for k in range(dim):
            y_out[i_out, k] = y[k]
        i_out += 1
    rhs(t, y, K[0], lengths, masses, tp, cp, work, mats)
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
    h = min(h, t1 - t0, _H_MAX)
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
            rhs(t + _C[s] * h_step, y_tmp, K[s], lengths, masses, tp, cp, work, mats)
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
        det = rhs(t_new, y_new, K[_NS], lengths, masses, tp, cp, work, mats)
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
            sc = atol + (max(abs(y[k]), abs(y_new[k])) * rtol if k == dim - 1 else 0.0)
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
            factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR, _SAFETY * err ** (-1.0 / 8.0))
            if not landing or h_step >= h:
                h = min(h_step * factor, _H_MAX)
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
        # change of the task error f(θ) − x(t) over [t0, t1] (constant under eq. 10/11)
        fx, fy = _tip(y[:n], lengths)
        x1x, x1y = task_point(tp, t1, 0)
        dx = fx - x1x - ex0
        dyy = fy - x1y - ey0
        drift = math.sqrt(dx * dx + dyy * dyy)
        if drift > 1e-6:
            status = STATUS_DRIFT
    return status, steps, sv_min, drift


# ---------------------------------------------------------------------------
# Batched shooter: up to LANES samples stepped together, SIMD over the samples
# ---------------------------------------------------------------------------
#
# Lane arrays are flat float64 arrays holding (row, lane) at row·LANES + lane. The loops
# that carry the arithmetic run over the lanes in flight (a run-time count, so LLVM's
# loop vectorizer takes them) with the per-lane work, including the loops over the
# links, unrolled inside: the link count is a compile-time constant when lengths and
# masses arrive as tuples (see shoot_batch). Each lane has its own t, h and
# accept/reject. A lane whose sample ends is written out and refilled with the next
# pending sample or, once none is left, given the last lane's sample, so the lanes in
# flight stay contiguous.
#
# A lane's state is augmented so that the right-hand side is pure arithmetic. Rows:
#     θ̇ (n) | cos φ_k (n) | sin φ_k (n) | cos 2πt, sin 2πt | θ (n) | r
# with φ_k = θ_1 + … + θ_k the absolute link angles, (cos φ_k, sin φ_k)' = φ̇_k (−sin, cos)
# and (cos 2πt, sin 2πt)' = 2π (−sin, cos) (the task's harmonics follow from these two rows,
# see _lanes_task). This is the same ODE as eqs. (10)/(11) (the extra rows are functions
# of θ and t). θ itself is still integrated, so θ(t₁) is the unwrapped joint angle. The
# right-hand side reads only the first 3n + 2 rows, so the stage states are formed for those only.

LANES = 32
"""Samples in flight in :func:`shoot_batch`."""

DEFAULT_TOL = 2e-10
"""rtol = atol for :func:`shoot_batch` and :func:`integrate` (the error norm, absolute
on θ and θ̇, is described at shoot_batch): the loosest value that keeps θ(t₁) within
3e-9 of the solve_ivp reference over Task 1's μ range, both costs."""

_FM = {"contract"}  # FMA contraction only: NaN/inf stay visible to the failure checks

# The solution weights and both error estimators use the same stages (0, 5, …, 11).
_BJ = np.flatnonzero(_B)
assert np.array_equal(_BJ, np.flatnonzero(_E5)) and np.array_equal(_BJ, np.flatnonzero(_E3))
_BW = np.ascontiguousarray(_B[_BJ])
_B5 = np.ascontiguousarray(_E5[_BJ])
_B3 = np.ascontiguousarray(_E3[_BJ])
_NB = _BJ.size
# (s, stages it combines, their a_sj) for s = 1..11; tuples, so each length compiles
# to its own fully unrolled loop.
_STAGES = tuple(
    (s, tuple(int(j) for j in np.flatnonzero(_A[s, :s])), tuple(float(a) for a in _A[s, :s] if a != 0.0))
    for s in range(1, _NS)
)


@njit(cache=True, nogil=True)
def _ix(row, lane):
    """Flat index of (row, lane), unsigned: numba then skips its negative-index
    wrap-around, whose selects would keep LLVM from vectorizing the lane loops."""
    return np.uint64(row * LANES + lane)


_AUX_ROWS = 10
"""Rows of the lane scratch ``aux``: det, σ_min, ẍ (2), cos/sin 2πku (2), cos/sin 2πu (2), ṡ², s̈."""


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _lanes_task(y, nl, n, tp, aux):
    """ẍ of the task ``tp`` at every lane's time into aux rows 2, 3 (see :func:`task_point`).

    The lane state carries (cos 2πt, sin 2πt) in rows 3n, 3n + 1; the harmonics follow by
    the angle-addition recurrence, one pass over the lanes per harmonic (so the lane loops vectorize).
    """
    K = int(tp[0])
    iw = 3 * n
    A0 = 4 + 8 * K
    V0 = 4 + 4 * K
    law = tp[1] != 0.0
    for l in range(nl):
        c1 = y[_ix(iw, l)]
        s1 = y[_ix(iw + 1, l)]
        if law:
            sd = 1.0 - c1
            aux[_ix(8, l)] = sd * sd
            aux[_ix(9, l)] = TWO_PI * s1
            cs = math.cos(s1)
            ss = math.sin(s1)
            c1, s1 = c1 * cs + s1 * ss, s1 * cs - c1 * ss
        aux[_ix(4, l)] = c1
        aux[_ix(5, l)] = s1
        aux[_ix(6, l)] = c1
        aux[_ix(7, l)] = s1
    for k in range(K):
        q = A0 + 4 * k
        acx = tp[q]
        acy = tp[q + 1]
        asx = tp[q + 2]
        asy = tp[q + 3]
        q = V0 + 4 * k
        vcx = tp[q]
        vcy = tp[q + 1]
        vsx = tp[q + 2]
        vsy = tp[q + 3]
        if k > 0:
            for l in range(nl):
                c1 = aux[_ix(6, l)]
                s1 = aux[_ix(7, l)]
                ck = aux[_ix(4, l)]
                sk = aux[_ix(5, l)]
                aux[_ix(4, l)] = ck * c1 - sk * s1
                aux[_ix(5, l)] = sk * c1 + ck * s1
        if law:
            for l in range(nl):
                ck = aux[_ix(4, l)]
                sk = aux[_ix(5, l)]
                a2 = aux[_ix(8, l)]
                b2 = aux[_ix(9, l)]
                ax = (acx * ck + asx * sk) * a2 + (vcx * ck + vsx * sk) * b2
                ay = (acy * ck + asy * sk) * a2 + (vcy * ck + vsy * sk) * b2
                if k == 0:
                    aux[_ix(2, l)] = ax
                    aux[_ix(3, l)] = ay
                else:
                    aux[_ix(2, l)] += ax
                    aux[_ix(3, l)] += ay
        else:
            for l in range(nl):
                ck = aux[_ix(4, l)]
                sk = aux[_ix(5, l)]
                ax = acx * ck + asx * sk
                ay = acy * ck + asy * sk
                if k == 0:
                    aux[_ix(2, l)] = ax
                    aux[_ix(3, l)] = ay
                else:
                    aux[_ix(2, l)] += ax
                    aux[_ix(3, l)] += ay


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _lanes_velocity(y, f, hs, nl, lengths, aux, want_sv):
    """θ̈ = J⁺(ẍ − J̇θ̇) (eq. 11) in lanes 0..nl−1: f ← h·y' of the augmented state.

    aux row 0 ← det(JJᵀ) (≤ 0: singular); row 1 ← σ_min(J) if ``want_sv``.
    """
    n = len(lengths)
    ic = n  # rows, see above
    isn = 2 * n
    iw = 3 * n
    ith = 3 * n + 2
    ir = 4 * n + 2
    for l in range(nl):
        h = hs[l]
        # φ̇_k, u̇_k = φ̇_k ẑ×u_k, J̇θ̇ = −Σ φ̇_k² l_k u_k and 2p = |θ̇|²
        pd = 0.0
        jdx = 0.0
        jdy = 0.0
        en = 0.0
        for k in range(n):
            v = y[_ix(k, l)]
            c = y[_ix(ic + k, l)]
            sn = y[_ix(isn + k, l)]
            pd += v
            hpd = h * pd
            f[_ix(ith + k, l)] = h * v
            f[_ix(ic + k, l)] = -hpd * sn
            f[_ix(isn + k, l)] = hpd * c
            w2 = pd * pd * lengths[k]
            jdx -= w2 * c
            jdy -= w2 * sn
            en += v * v
        # JJᵀ; column k of J is Σ_{i≥k} l_i ẑ×u_i
        jx = 0.0
        jy = 0.0
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        for kk in range(n):
            k = n - 1 - kk
            jx -= lengths[k] * y[_ix(isn + k, l)]
            jy += lengths[k] * y[_ix(ic + k, l)]
            g11 += jx * jx
            g12 += jx * jy
            g22 += jy * jy
        # λ = (JJᵀ)⁻¹(ẍ − J̇θ̇) with ẍ of the task (aux rows 2, 3, see _lanes_task); θ̈ = Jᵀλ
        bx = aux[_ix(2, l)] - jdx
        by = aux[_ix(3, l)] - jdy
        det = g11 * g22 - g12 * g12
        inv = 1.0 / det
        lx = (g22 * bx - g12 * by) * inv
        ly = (g11 * by - g12 * bx) * inv
        jx = 0.0
        jy = 0.0
        for kk in range(n):
            k = n - 1 - kk
            jx -= lengths[k] * y[_ix(isn + k, l)]
            jy += lengths[k] * y[_ix(ic + k, l)]
            f[_ix(k, l)] = h * (jx * lx + jy * ly)
        f[_ix(iw, l)] = -(h * TWO_PI) * y[_ix(iw + 1, l)]
        f[_ix(iw + 1, l)] = (h * TWO_PI) * y[_ix(iw, l)]
        f[_ix(ir, l)] = h * (0.5 * en)
        aux[_ix(0, l)] = det
        if want_sv:
            half = 0.5 * (g11 - g22)
            lam = 0.5 * (g11 + g22) - math.sqrt(half * half + g12 * g12)
            aux[_ix(1, l)] = math.sqrt(max(lam, 0.0))


@njit(cache=True, nogil=True)
def _kinetic_rows(n):
    """Rows of lane scratch that :func:`_lanes_kinetic` needs, plus the
    :func:`_potential_rows` of :func:`_lanes_kinetic_potential` after them."""
    return 9 * n + 2 * n * n + 6 + _potential_rows(n)


@njit(cache=True, nogil=True)
def _potential_rows(n):
    """Rows of lane scratch that :func:`_lanes_potential` needs from its base row."""
    return 3 * n + 6


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _lanes_potential(y, nl, lengths, cp, s, rb):
    """g(θ) (row rb + n) and g_θ (rows rb .. rb + n − 1) of the potential of ``cp`` in lanes 0..nl−1.

    From the (cos φ_k, sin φ_k) rows of the state (no trigonometry); zeros without a
    potential. The same terms as the scalar :func:`_potential`
    (:func:`_manipulability_term`, :func:`_disc_link`), with the lanes the innermost
    loop everywhere (the disc count is known only at run time), so every loop
    vectorizes. Scratch: :func:`_potential_rows` rows from rb.
    """
    n = len(lengths)
    ic = n
    isn = 2 * n
    rgv = rb + n  # g
    rfx = rb + n + 1  # Σ_{i≥k} ẽ_i (x, y) and Σ_{i≥k} c×ẽ_i
    rfy = rb + n + 2
    rts = rb + n + 3
    rpx = rb + n + 4  # joint positions p_{k−1}, k = 0..n (p_{−1} = 0); J columns for w
    rpy = rpx + n + 1
    pot = cp[3]
    if pot == 0:
        for k in range(n + 1):
            for l in range(nl):
                s[_ix(rb + k, l)] = 0.0
        return
    if pot == 1:
        for l in range(nl):
            # J_k = Σ_{i≥k} l_i ẑ×u_i from the tip; P_k = f − p_{k−1} = (J_y, −J_x)_k
            jx = 0.0
            jy = 0.0
            g11 = 0.0
            g12 = 0.0
            g22 = 0.0
            for kk in range(n):
                k = n - 1 - kk
                jx -= lengths[k] * y[_ix(isn + k, l)]
                jy += lengths[k] * y[_ix(ic + k, l)]
                s[_ix(rpx + k, l)] = jx
                s[_ix(rpy + k, l)] = jy
                g11 += jx * jx
                g12 += jx * jy
                g22 += jy * jy
            w = math.sqrt(max(g11 * g22 - g12 * g12, 0.0))
            half_inv_w = 0.5 / w
            sx, sy, t00, t01, t10, t11 = 0.0, 0.0, g12, g22, -g11, -g12
            for k in range(n):
                ddet, sx, sy, t00, t01, t10, t11 = _manipulability_term(
                    s[_ix(rpy + k, l)], -s[_ix(rpx + k, l)], sx, sy, t00, t01, t10, t11, g11, g12, g22
                )
                s[_ix(rb + k, l)] = ddet * half_inv_w
            s[_ix(rgv, l)] = w
        return
    discs = cp[4]
    reach_s = cp[5]
    inv_s = 1.0 / reach_s
    for l in range(nl):
        px = 0.0
        py = 0.0
        s[_ix(rpx, l)] = 0.0
        s[_ix(rpy, l)] = 0.0
        for k in range(n):
            px += lengths[k] * y[_ix(ic + k, l)]
            py += lengths[k] * y[_ix(isn + k, l)]
            s[_ix(rpx + k + 1, l)] = px
            s[_ix(rpy + k + 1, l)] = py
        s[_ix(rgv, l)] = 0.0
        s[_ix(rfx, l)] = 0.0
        s[_ix(rfy, l)] = 0.0
        s[_ix(rts, l)] = 0.0
    for ii in range(n):
        i = n - 1 - ii  # from the tip: suffix sums
        li = lengths[i]
        inv_l2 = 1.0 / (li * li)
        for o in range(discs.shape[0]):
            cx = discs[o, 0]
            cy = discs[o, 1]
            radius = discs[o, 2]
            # the link's points are within l of its joint a, so it is out of range (φ = 0,
            # no force) where |c − a| ≥ l + R + s: skip the pair when that holds in every lane
            far = (li + radius + reach_s) ** 2
            near = 0
            for l in range(nl):
                dx = cx - s[_ix(rpx + i, l)]
                dy = cy - s[_ix(rpy + i, l)]
                near += 1 if dx * dx + dy * dy < far else 0
            if near == 0:
                continue
            for l in range(nl):
                phi, etx, ety, tq = _disc_link(
                    s[_ix(rpx + i, l)], s[_ix(rpy + i, l)], li * y[_ix(ic + i, l)], li * y[_ix(isn + i, l)],
                    inv_l2, cx, cy, radius, inv_s,
                )
                s[_ix(rgv, l)] += phi
                s[_ix(rfx, l)] += etx
                s[_ix(rfy, l)] += ety
                s[_ix(rts, l)] += tq
        for l in range(nl):
            s[_ix(rb + i, l)] = s[_ix(rts, l)] - (
                s[_ix(rpx + i, l)] * s[_ix(rfy, l)] - s[_ix(rpy + i, l)] * s[_ix(rfx, l)]
            )


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _lanes_velocity_potential(y, f, hs, nl, lengths, cp, aux, want_sv, s):
    """Eq. (9) for M = I with the potential term ρg, lanes 0..nl−1 (:func:`_lanes_velocity` plus g_θ).

    With A = Jᵀ and w = −ρ g_θ (see :func:`_lanes_constant`): λ = (JJᵀ)⁻¹(ẍ − J̇θ̇ − ρJg_θ),
    θ̈ = Jᵀλ + ρ g_θ; g and g_θ from :func:`_lanes_potential` first (scratch rows 0..).
    ``s``: lane scratch of ≥ :func:`_potential_rows` rows.
    """
    n = len(lengths)
    ic = n
    isn = 2 * n
    iw = 3 * n
    ith = 3 * n + 2
    ir = 4 * n + 2
    rho = cp[2]
    _lanes_potential(y, nl, lengths, cp, s, 0)
    for l in range(nl):
        h = hs[l]
        pd = 0.0
        jdx = 0.0
        jdy = 0.0
        en = 0.0
        for k in range(n):
            v = y[_ix(k, l)]
            c = y[_ix(ic + k, l)]
            sn = y[_ix(isn + k, l)]
            pd += v
            hpd = h * pd
            f[_ix(ith + k, l)] = h * v
            f[_ix(ic + k, l)] = -hpd * sn
            f[_ix(isn + k, l)] = hpd * c
            w2 = pd * pd * lengths[k]
            jdx -= w2 * c
            jdy -= w2 * sn
            en += v * v
        # JJᵀ and J g_θ; column k of J is Σ_{i≥k} l_i ẑ×u_i
        jx = 0.0
        jy = 0.0
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        jgx = 0.0
        jgy = 0.0
        for kk in range(n):
            k = n - 1 - kk
            jx -= lengths[k] * y[_ix(isn + k, l)]
            jy += lengths[k] * y[_ix(ic + k, l)]
            g11 += jx * jx
            g12 += jx * jy
            g22 += jy * jy
            gk = s[_ix(k, l)]
            jgx += jx * gk
            jgy += jy * gk
        bx = aux[_ix(2, l)] - jdx - rho * jgx
        by = aux[_ix(3, l)] - jdy - rho * jgy
        det = g11 * g22 - g12 * g12
        inv = 1.0 / det
        lx = (g22 * bx - g12 * by) * inv
        ly = (g11 * by - g12 * bx) * inv
        jx = 0.0
        jy = 0.0
        for kk in range(n):
            k = n - 1 - kk
            jx -= lengths[k] * y[_ix(isn + k, l)]
            jy += lengths[k] * y[_ix(ic + k, l)]
            f[_ix(k, l)] = h * (jx * lx + jy * ly + rho * s[_ix(k, l)])
        f[_ix(iw, l)] = -(h * TWO_PI) * y[_ix(iw + 1, l)]
        f[_ix(iw + 1, l)] = (h * TWO_PI) * y[_ix(iw, l)]
        f[_ix(ir, l)] = h * (0.5 * en + rho * s[_ix(n, l)])
        aux[_ix(0, l)] = det if det > 0.0 else 0.0
        if want_sv:
            half = 0.5 * (g11 - g22)
            lam = 0.5 * (g11 + g22) - math.sqrt(half * half + g12 * g12)
            aux[_ix(1, l)] = math.sqrt(max(lam, 0.0))


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _lanes_kinetic(y, f, hs, nl, lengths, masses, aux, want_sv, s):
    """θ̈ = J_M⁺(ẍ − J̇θ̇) − (I − J_M⁺J)M⁻¹V_cc (eq. 10, ρ = 0) in lanes 0..nl−1.

    Solved as in :func:`rhs`: θ̈ = Aλ − w with A = M⁻¹Jᵀ, w = M⁻¹V_cc and
    λ = (JA)⁻¹(ẍ − J̇θ̇ + Jw), M = LDLᵀ (NaN where M is not positive definite).
    With r_q = l_q u_q the link vectors, W_q = Σ_{i≥q} m_i and a_i = J̇_iθ̇ the mass
    accelerations, the point-mass M = Σ m_i J_iᵀJ_i and V_cc = Σ m_i J_iᵀa_i are
        M_jk = Σ_{a≥j} Σ_{b≥k} W_max(a,b) r_a·r_b,   V_j = Σ_{q≥j} (ẑ×r_q)·Σ_{i≥q} m_i a_i,
    both built by suffix sums from the tip (O(n²) and O(n)).
    ``s`` is lane scratch of :func:`_kinetic_rows` rows; aux as in
    :func:`_lanes_velocity`, row 0 ← det(JA).
    """
    n = len(lengths)
    ic = n  # state rows, see above
    isn = 2 * n
    iw = 3 * n
    ith = 3 * n + 2
    ir = 4 * n + 2
    # scratch rows: a_k (x, y), J (x, y), A (x, y), w, D, 1/D, M (n²), L (n²), 6 more
    rax = 0
    ray = n
    rjx = 2 * n
    rjy = 3 * n
    rxa = 4 * n
    rya = 5 * n
    rw = 6 * n
    rd = 7 * n
    rdi = 8 * n
    rm = 9 * n
    rl = rm + n * n
    rex = rl + n * n  # J̇θ̇ (x, y), JJᵀ (3) and 2p, between the two passes
    for l in range(nl):
        h = hs[l]
        # φ̇_k, u̇_k; a_k = −Σ_{i≤k} φ̇_i² r_i and v_k = Σ_{i≤k} φ̇_i ẑ×r_i (2p = Σ m_k |v_k|²)
        pd = 0.0
        ax = 0.0
        ay = 0.0
        vx = 0.0
        vy = 0.0
        en = 0.0
        for k in range(n):
            v = y[_ix(k, l)]
            c = y[_ix(ic + k, l)]
            sn = y[_ix(isn + k, l)]
            lk = lengths[k]
            pd += v
            hpd = h * pd
            f[_ix(ith + k, l)] = h * v
            f[_ix(ic + k, l)] = -hpd * sn
            f[_ix(isn + k, l)] = hpd * c
            w2 = pd * pd * lk
            ax -= w2 * c
            ay -= w2 * sn
            vx -= pd * lk * sn
            vy += pd * lk * c
            en += masses[k] * (vx * vx + vy * vy)
            s[_ix(rax + k, l)] = ax
            s[_ix(ray + k, l)] = ay
        # from the tip down: J (column k = Σ_{q≥k} ẑ×r_q), JJᵀ, and V_cc into w
        jx = 0.0
        jy = 0.0
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        max_ = 0.0  # Σ_{i≥q} m_i a_i
        may = 0.0
        vj = 0.0
        for kk in range(n):
            k = n - 1 - kk
            rx = lengths[k] * y[_ix(ic + k, l)]
            ry = lengths[k] * y[_ix(isn + k, l)]
            jx -= ry
            jy += rx
            s[_ix(rjx + k, l)] = jx
            s[_ix(rjy + k, l)] = jy
            g11 += jx * jx
            g12 += jx * jy
            g22 += jy * jy
            max_ += masses[k] * s[_ix(rax + k, l)]
            may += masses[k] * s[_ix(ray + k, l)]
            vj += rx * may - ry * max_
            s[_ix(rw + k, l)] = vj
        # M from the tip down, with R_j = Σ_{a≥j} W_a r_a:
        #   M_jj = M_{j+1,j+1} + W_j l_j² + 2 r_j·R_{j+1},  M_jk = M_{j,k+1} + r_k·R_j (k < j)
        rsx = 0.0
        rsy = 0.0
        wj = 0.0
        mjj = 0.0
        for jj in range(n):
            j = n - 1 - jj
            lj = lengths[j]
            rx = lj * y[_ix(ic + j, l)]
            ry = lj * y[_ix(isn + j, l)]
            wj += masses[j]
            mjj += wj * lj * lj + 2.0 * (rx * rsx + ry * rsy)
            rsx += wj * rx
            rsy += wj * ry
            s[_ix(rm + j * n + j, l)] = mjj
            acc = mjj
            for kk in range(j):
                k = j - 1 - kk
                acc += lengths[k] * (y[_ix(ic + k, l)] * rsx + y[_ix(isn + k, l)] * rsy)
                s[_ix(rm + j * n + k, l)] = acc
        s[_ix(rex, l)] = ax
        s[_ix(rex + 1, l)] = ay
        s[_ix(rex + 2, l)] = g11
        s[_ix(rex + 3, l)] = g12
        s[_ix(rex + 4, l)] = g22
        s[_ix(rex + 5, l)] = en
    # second pass over the lanes (two smaller loop bodies unroll and vectorize for
    # larger n than one)
    for l in range(nl):
        h = hs[l]
        # M = L D Lᵀ (L unit lower triangular; no square roots): rows rl hold L, rdi 1/D
        for j in range(n):
            acc = s[_ix(rm + j * n + j, l)]
            for k in range(j):
                ljk = s[_ix(rl + j * n + k, l)]
                acc -= ljk * ljk * s[_ix(rd + k, l)]
            s[_ix(rd + j, l)] = acc
            di = 1.0 / acc if acc > 0.0 else math.nan  # NaN: M not positive definite
            s[_ix(rdi + j, l)] = di
            for i in range(j + 1, n):
                acc = s[_ix(rm + i * n + j, l)]
                for k in range(j):
                    acc -= s[_ix(rl + i * n + k, l)] * s[_ix(rl + j * n + k, l)] * s[_ix(rd + k, l)]
                s[_ix(rl + i * n + j, l)] = acc * di
        # (A_x, A_y, w) = M⁻¹ (J_xᵀ, J_yᵀ, V): L, then D, then Lᵀ substitution
        for i in range(n):
            xa = s[_ix(rjx + i, l)]
            ya = s[_ix(rjy + i, l)]
            w = s[_ix(rw + i, l)]
            for k in range(i):
                lik = s[_ix(rl + i * n + k, l)]
                xa -= lik * s[_ix(rxa + k, l)]
                ya -= lik * s[_ix(rya + k, l)]
                w -= lik * s[_ix(rw + k, l)]
            s[_ix(rxa + i, l)] = xa
            s[_ix(rya + i, l)] = ya
            s[_ix(rw + i, l)] = w
        for ii in range(n):
            i = n - 1 - ii
            di = s[_ix(rdi + i, l)]
            xa = s[_ix(rxa + i, l)] * di
            ya = s[_ix(rya + i, l)] * di
            w = s[_ix(rw + i, l)] * di
            for k in range(i + 1, n):
                lki = s[_ix(rl + k * n + i, l)]
                xa -= lki * s[_ix(rxa + k, l)]
                ya -= lki * s[_ix(rya + k, l)]
                w -= lki * s[_ix(rw + k, l)]
            s[_ix(rxa + i, l)] = xa
            s[_ix(rya + i, l)] = ya
            s[_ix(rw + i, l)] = w
        # S = JA, Jw, λ = S⁻¹(ẍ − J̇θ̇ + Jw), θ̈ = Aλ − w
        s11 = 0.0
        s12 = 0.0
        s22 = 0.0
        jwx = 0.0
        jwy = 0.0
        for k in range(n):
            jx = s[_ix(rjx + k, l)]
            jy = s[_ix(rjy + k, l)]
            xa = s[_ix(rxa + k, l)]
            ya = s[_ix(rya + k, l)]
            w = s[_ix(rw + k, l)]
            s11 += jx * xa
            s12 += jx * ya
            s22 += jy * ya
            jwx += jx * w
            jwy += jy * w
        gx = aux[_ix(2, l)] - s[_ix(rex, l)] + jwx
        gy = aux[_ix(3, l)] - s[_ix(rex + 1, l)] + jwy
        det = s11 * s22 - s12 * s12
        inv = 1.0 / det
        lx = (s22 * gx - s12 * gy) * inv
        ly = (s11 * gy - s12 * gx) * inv
        for k in range(n):
            f[_ix(k, l)] = h * (
                s[_ix(rxa + k, l)] * lx + s[_ix(rya + k, l)] * ly - s[_ix(rw + k, l)]
            )
        f[_ix(iw, l)] = -(h * TWO_PI) * y[_ix(iw + 1, l)]
        f[_ix(iw + 1, l)] = (h * TWO_PI) * y[_ix(iw, l)]
        f[_ix(ir, l)] = h * (0.5 * s[_ix(rex + 5, l)])
        aux[_ix(0, l)] = det
        if want_sv:
            g11 = s[_ix(rex + 2, l)]
            g12 = s[_ix(rex + 3, l)]
            g22 = s[_ix(rex + 4, l)]
            half = 0.5 * (g11 - g22)
            lam = 0.5 * (g11 + g22) - math.sqrt(half * half + g12 * g12)
            aux[_ix(1, l)] = math.sqrt(max(lam, 0.0))


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _lanes_kinetic_potential(y, f, hs, nl, lengths, cp, s):
    """Adds the potential term to what :func:`_lanes_kinetic` just wrote (eq. 10, ρ ≠ 0).

    With V = V_cc − ρ g_θ the solution of :func:`_lanes_kinetic` is linear in V, so
    θ̈ = θ̈_cc + ρ(u − A S⁻¹Ju), u = M⁻¹g_θ, S = JA, and p gains ρg. Reads J, A = M⁻¹Jᵀ
    and M = LDLᵀ from its scratch ``s`` (rows as there); u goes to the rows of the mass
    accelerations, no longer needed; g, g_θ from :func:`_lanes_potential` after the
    kinetic rows.
    """
    n = len(lengths)
    ir = 4 * n + 2
    ru = 0  # u (the a_k rows of _lanes_kinetic)
    rjx = 2 * n
    rjy = 3 * n
    rxa = 4 * n
    rya = 5 * n
    rdi = 8 * n
    rl = 9 * n + n * n
    rg = 9 * n + 2 * n * n + 6
    rho = cp[2]
    _lanes_potential(y, nl, lengths, cp, s, rg)
    for l in range(nl):
        h = hs[l]
        for i in range(n):  # L, D, Lᵀ substitution
            u = s[_ix(rg + i, l)]
            for k in range(i):
                u -= s[_ix(rl + i * n + k, l)] * s[_ix(ru + k, l)]
            s[_ix(ru + i, l)] = u
        for ii in range(n):
            i = n - 1 - ii
            u = s[_ix(ru + i, l)] * s[_ix(rdi + i, l)]
            for k in range(i + 1, n):
                u -= s[_ix(rl + k * n + i, l)] * s[_ix(ru + k, l)]
            s[_ix(ru + i, l)] = u
        s11 = 0.0
        s12 = 0.0
        s22 = 0.0
        jux = 0.0
        juy = 0.0
        for k in range(n):
            jx = s[_ix(rjx + k, l)]
            jy = s[_ix(rjy + k, l)]
            ya = s[_ix(rya + k, l)]
            s11 += jx * s[_ix(rxa + k, l)]
            s12 += jx * ya
            s22 += jy * ya
            u = s[_ix(ru + k, l)]
            jux += jx * u
            juy += jy * u
        inv = 1.0 / (s11 * s22 - s12 * s12)
        mx = (s22 * jux - s12 * juy) * inv
        my = (s11 * juy - s12 * jux) * inv
        hr = h * rho
        for k in range(n):
            f[_ix(k, l)] += hr * (s[_ix(ru + k, l)] - s[_ix(rxa + k, l)] * mx - s[_ix(rya + k, l)] * my)
        f[_ix(ir, l)] += hr * s[_ix(rg + n, l)]


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _lanes_constant(y, f, hs, nl, lengths, cp, aux, want_sv, s):
    """Eq. (9)/(10) for a constant metric (M = I or W) with the potential term ρg, lanes 0..nl−1.

    As :func:`_lanes_velocity`, with V = −ρ g_θ: θ̈ = Aλ − w, A = M⁻¹Jᵀ, w = M⁻¹V,
    λ = (JA)⁻¹(ẍ − J̇θ̇ + Jw); g and g_θ from :func:`_lanes_potential` first.
    ``s``: lane scratch of ≥ 8n + :func:`_potential_rows` rows.
    """
    n = len(lengths)
    ic = n
    isn = 2 * n
    iw = 3 * n
    ith = 3 * n + 2
    ir = 4 * n + 2
    rjx = 2 * n
    rjy = 3 * n
    rax = 5 * n
    ray = 6 * n
    rw = 7 * n
    rg = 8 * n  # g_θ, then g (:func:`_lanes_potential`)
    Wm = cp[1][0]  # the identity for M = I: the same products, exactly
    Wi = cp[1][1]
    rho = cp[2]
    _lanes_potential(y, nl, lengths, cp, s, rg)
    for l in range(nl):
        h = hs[l]
        pd = 0.0
        jdx = 0.0
        jdy = 0.0
        for k in range(n):
            v = y[_ix(k, l)]
            c = y[_ix(ic + k, l)]
            sn = y[_ix(isn + k, l)]
            pd += v
            hpd = h * pd
            f[_ix(ith + k, l)] = h * v
            f[_ix(ic + k, l)] = -hpd * sn
            f[_ix(isn + k, l)] = hpd * c
            w2 = pd * pd * lengths[k]
            jdx -= w2 * c
            jdy -= w2 * sn
        jx = 0.0
        jy = 0.0
        g11 = 0.0
        g12 = 0.0
        g22 = 0.0
        for kk in range(n):
            k = n - 1 - kk
            jx -= lengths[k] * y[_ix(isn + k, l)]
            jy += lengths[k] * y[_ix(ic + k, l)]
            s[_ix(rjx + k, l)] = jx
            s[_ix(rjy + k, l)] = jy
            g11 += jx * jx
            g12 += jx * jy
            g22 += jy * jy
        gdet = g11 * g22 - g12 * g12
        g = s[_ix(rg + n, l)]
        # A = M⁻¹Jᵀ, w = M⁻¹(−ρ g_θ), 2T = θ̇ᵀMθ̇
        en = 0.0
        for k in range(n):
            a = 0.0
            b = 0.0
            c = 0.0
            mq = 0.0
            for j in range(n):
                wij = Wi[k, j]
                a += wij * s[_ix(rjx + j, l)]
                b += wij * s[_ix(rjy + j, l)]
                c -= wij * s[_ix(rg + j, l)]
                mq += Wm[k, j] * y[_ix(j, l)]
            s[_ix(rax + k, l)] = a
            s[_ix(ray + k, l)] = b
            s[_ix(rw + k, l)] = rho * c
            en += y[_ix(k, l)] * mq
        s11 = 0.0
        s12 = 0.0
        s22 = 0.0
        jwx = 0.0
        jwy = 0.0
        for k in range(n):
            jxk = s[_ix(rjx + k, l)]
            jyk = s[_ix(rjy + k, l)]
            xa = s[_ix(rax + k, l)]
            ya = s[_ix(ray + k, l)]
            wk = s[_ix(rw + k, l)]
            s11 += jxk * xa
            s12 += jxk * ya
            s22 += jyk * ya
            jwx += jxk * wk
            jwy += jyk * wk
        gx = aux[_ix(2, l)] - jdx + jwx
        gy = aux[_ix(3, l)] - jdy + jwy
        det = s11 * s22 - s12 * s12
        inv = 1.0 / det
        lx = (s22 * gx - s12 * gy) * inv
        ly = (s11 * gy - s12 * gx) * inv
        for k in range(n):
            f[_ix(k, l)] = h * (s[_ix(rax + k, l)] * lx + s[_ix(ray + k, l)] * ly - s[_ix(rw + k, l)])
        f[_ix(iw, l)] = -(h * TWO_PI) * y[_ix(iw + 1, l)]
        f[_ix(iw + 1, l)] = (h * TWO_PI) * y[_ix(iw, l)]
        f[_ix(ir, l)] = h * (0.5 * en + rho * g)
        aux[_ix(0, l)] = det if gdet > 0.0 else 0.0
        if want_sv:
            half = 0.5 * (g11 - g22)
            lam = 0.5 * (g11 + g22) - math.sqrt(half * half + g12 * g12)
            aux[_ix(1, l)] = math.sqrt(max(lam, 0.0))


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _lanes_rhs(y, f, hs, nl, lengths, masses, tp, cp, aux, want_sv, s):
    """The right-hand side in lanes 0..nl−1 for the cost ``cp`` (see :func:`rhs`), all
    on vectorised paths: ẍ of the task ``tp`` first (:func:`_lanes_task`), then the plain
    velocity cost, M = I with a potential (:func:`_lanes_velocity_potential`), a weighted
    metric with or without one (:func:`_lanes_constant`),
    the kinetic cost with or without one (:func:`_lanes_kinetic`, then
    :func:`_lanes_kinetic_potential`). The stage loops of :func:`_shoot_lanes` and
    :func:`_starts_lanes` call the plain velocity cost's loops directly instead."""
    _lanes_task(y, nl, len(lengths), tp, aux)
    if cp[3] == 0 and cp[0] == 0:
        _lanes_velocity(y, f, hs, nl, lengths, aux, want_sv)
    elif cp[0] == 0:
        _lanes_velocity_potential(y, f, hs, nl, lengths, cp, aux, want_sv, s)
    elif cp[0] == 1:
        _lanes_kinetic(y, f, hs, nl, lengths, masses, aux, want_sv, s)
        if cp[3] != 0:
            _lanes_kinetic_potential(y, f, hs, nl, lengths, cp, s)
    else:
        _lanes_constant(y, f, hs, nl, lengths, cp, aux, want_sv, s)


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _combine(y, K, out, js, coef, lengths):
    """out ← y + Σ_i coef[i]·K_{js[i]} over out's rows, all lanes (js, coef: tuples).

    K is flat, stage j at j·(4n + 3)·LANES: a compile-time stride (n = len(lengths)),
    so LLVM sees one array rather than one pointer per stage to check for overlap.
    """
    stride = (4 * len(lengths) + 3) * LANES
    for q in range(out.shape[0]):
        acc = y[q]
        for i in range(len(js)):
            acc += coef[i] * K[np.uint64(js[i] * stride + q)]
        out[q] = acc


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _stage_input(st, y, K, y_tmp, lengths):
    """y_tmp ← y + Σ_j a_sj K_j over the non-zero a_sj of stage st (K holds h·y')."""
    for stage in literal_unroll(_STAGES):
        if stage[0] == st:
            _combine(y, K, y_tmp, stage[1], stage[2], lengths)


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _solution(y, K, y_new, e5v, e3v, lengths):
    """y_new ← y + Σ b_j K_j and the 5th- and 3rd-order error estimates, all lanes."""
    stride = (4 * len(lengths) + 3) * LANES
    for q in range(y.shape[0]):
        yn = y[q]
        a5 = 0.0
        a3 = 0.0
        for jj in range(_NB):
            kj = K[np.uint64(_BJ[jj] * stride + q)]
            yn += _BW[jj] * kj
            a5 += _B5[jj] * kj
            a3 += _B3[jj] * kj
        y_new[q] = yn
        e5v[q] = a5
        e3v[q] = a3


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _error_norms(y, y_new, f1, e5v, e3v, e5, e3, chk, nl, rtol, atol):
    """Per lane, the squared scaled norms of both error estimates (scipy's
    _estimate_error_norm for DOP853; rtol applies to the last row, r, only), and
    chk = 0 where y_new and y'(y_new) are finite (NaN otherwise)."""
    for l in range(nl):
        e5[l] = 0.0
        e3[l] = 0.0
        chk[l] = 0.0
    rows = y.shape[0] // LANES
    for c in range(rows):
        rt = rtol if c == rows - 1 else 0.0
        for l in range(nl):
            q = _ix(c, l)
            inv = 1.0 / (atol + max(abs(y[q]), abs(y_new[q])) * rt)
            q5 = e5v[q] * inv
            q3 = e3v[q] * inv
            e5[l] += q5 * q5
            e3[l] += q3 * q3
            chk[l] += y_new[q] * 0.0 + f1[q] * 0.0


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _step_factors(e5, e3, h_step, grow, shrink, nl, dim):
    """scipy's DOP853 step control, per lane: the error norm of the step and the
    next step if accepted (``grow``) or rejected (``shrink``); err^(−1/8) by square
    roots. Returns nothing; ``e5`` receives the error norm (NaN if not finite)."""
    for l in range(nl):
        denom = e5[l] + 0.01 * e3[l]
        err = e5[l] / math.sqrt(denom * dim) if denom > 0.0 else 0.0
        r8 = math.sqrt(math.sqrt(math.sqrt(err)))  # err^(1/8)
        hs = h_step[l]
        grow[l] = hs * (_MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR, _SAFETY / r8))
        shrink[l] = hs * max(_MIN_FACTOR, _SAFETY / r8)
        e5[l] = err


@njit(cache=True, nogil=True)
def _tip(theta, lengths):
    """f(θ) from real sines and cosines."""
    phi = 0.0
    x = 0.0
    y = 0.0
    for k in range(theta.shape[0]):
        phi += theta[k]
        x += lengths[k] * math.cos(phi)
        y += lengths[k] * math.sin(phi)
    return x, y


@njit(cache=True, nogil=True)
def _tip_drift(theta, theta0, lengths):
    """How far the tip's task error moved over the period: |f(θ) − f(θ₀)|, as x(t₁) = x(t₀).

    Eq. (10)/(11) keep f(θ(t)) − x(t) constant, so this is integration error alone,
    also when θ₀ misses the start point (the paper's rounded starts).
    """
    x, y = _tip(theta, lengths)
    x0, y0 = _tip(theta0, lengths)
    return math.sqrt((x - x0) ** 2 + (y - y0) ** 2)


@njit(cache=True, nogil=True)
def _check_budget(t, h, steps, max_steps):
    """The status that ends a lane before its next step (as in integrate), or −1."""
    if steps >= max_steps:
        return STATUS_MAX_STEPS
    if math.isnan(h):  # the state or its derivative is not finite
        return STATUS_NONFINITE
    if h < 1e-13 and h < 10.0 * abs(np.nextafter(t, np.inf) - t):  # (≤ 2.3e-15 for t ≤ 1)
        return STATUS_STEP_UNDERFLOW
    return -1


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _start_lanes(
    fresh, nl, sample, y, f0, f1, aux, s, ones, t, h, steps, sv_min, ending,
    theta0, c0, s0, theta_dot_particular, Z, mus, lengths, masses, tp, cp,
    rtol, atol, max_steps,
):
    """Load the samples of the ``fresh`` lanes: y(0), y'(0) and the first step."""
    n = len(lengths)
    dim = 4 * n + 3
    for l in range(nl):
        if fresh[l]:
            i = sample[l]
            for k in range(n):
                v = theta_dot_particular[k]
                for j in range(Z.shape[1]):
                    v -= Z[k, j] * mus[i, j]
                y[_ix(k, l)] = v
                y[_ix(n + k, l)] = c0[k]
                y[_ix(2 * n + k, l)] = s0[k]
                y[_ix(3 * n + 2 + k, l)] = theta0[k]
            y[_ix(3 * n, l)] = 1.0  # cos 2πt, sin 2πt at t = 0
            y[_ix(3 * n + 1, l)] = 0.0
            y[_ix(4 * n + 2, l)] = 0.0  # r
    _lanes_rhs(y, f1, ones, nl, lengths, masses, tp, cp, aux, True, s)
    for l in range(nl):
        if not fresh[l]:
            continue
        fresh[l] = False
        t[l] = 0.0
        steps[l] = 0
        sv_min[l] = aux[_ix(1, l)]
        # initial step (Hairer's heuristic, as in integrate)
        d0 = 0.0
        d1 = 0.0
        for c in range(dim):
            q = _ix(c, l)
            f0[q] = f1[q]
            sc = atol + abs(y[q]) * rtol
            d0 += (y[q] / sc) ** 2
            d1 += (f0[q] / sc) ** 2
        d0 = math.sqrt(d0 / dim)
        d1 = math.sqrt(d1 / dim)
        h[l] = min(1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1, _H_MAX)
        ending[l] = _check_budget(0.0, h[l], 0, max_steps)


@njit(cache=True, nogil=True)
def _retire(
    y, nl, sample, ending, steps, sv_min, lengths, theta0, theta,
    out_state, out_status, out_steps, out_sv, out_drift,
):
    """Write out every lane whose sample has ended and mark the lane idle (``theta``:
    scratch of n)."""
    n = len(lengths)
    for l in range(nl):
        i = sample[l]
        if i < 0 or ending[l] < 0:
            continue
        status = ending[l]
        for k in range(n):
            theta[k] = y[_ix(3 * n + 2 + k, l)]
            out_state[i, k] = theta[k]
            out_state[i, n + k] = y[_ix(k, l)]
        out_state[i, 2 * n] = y[_ix(4 * n + 2, l)]
        drift = math.nan
        if status == STATUS_OK:
            for c in range(2 * n + 1):
                if not math.isfinite(out_state[i, c]):
                    status = STATUS_NONFINITE
                    break
        if status == STATUS_OK:
            drift = _tip_drift(theta, theta0, lengths)
            if not drift <= 1e-6:
                status = STATUS_DRIFT
        out_status[i] = status
        out_steps[i] = steps[l]
        out_sv[i] = sv_min[l]
        out_drift[i] = drift
        sample[l] = -1
        ending[l] = -1


@njit(cache=True, nogil=True)
def _compact(nl, sample, y, f0, t, h, steps, sv_min):
    """Move running lanes down into idle ones; returns the number of lanes in flight."""
    dim = y.shape[0] // LANES
    l = 0
    while l < nl:
        if sample[l] >= 0:
            l += 1
            continue
        last = nl - 1
        while last > l and sample[last] < 0:
            last -= 1
        if last == l:
            return l
        for c in range(dim):
            y[_ix(c, l)] = y[_ix(c, last)]
            f0[_ix(c, l)] = f0[_ix(c, last)]
        sample[l] = sample[last]
        t[l] = t[last]
        h[l] = h[last]
        steps[l] = steps[last]
        sv_min[l] = sv_min[last]
        sample[last] = -1
        nl = last
        l += 1
    return nl


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _shoot_lanes(
    theta0, theta_dot_particular, Z, mus, lengths, masses, tp, cp,
    rtol, atol, max_steps, sv_floor, out_state, out_status, out_steps, out_sv, out_drift,
):
    """:func:`shoot_batch` with ``lengths``/``masses`` as arrays or (faster) tuples."""
    n = len(lengths)
    dim = 4 * n + 3
    N = mus.shape[0]
    velocity = cp[3] == 0 and cp[0] == 0  # the velocity cost without a potential (see the stages)
    y = np.zeros(dim * LANES)  # accepted state
    y_new = np.zeros(dim * LANES)
    y_tmp = np.zeros((3 * n + 2) * LANES)  # stage state: the rows the RHS reads
    f0 = np.zeros(dim * LANES)  # y' at y (first same as last)
    f1 = np.zeros(dim * LANES)  # y' at y_new
    K = np.zeros(_NS * dim * LANES)  # h·y' at the stages, stage j at j·dim·LANES
    e5v = np.zeros(dim * LANES)
    e3v = np.zeros(dim * LANES)
    aux = np.zeros(_AUX_ROWS * LANES)  # det, σ_min of the last right-hand side, ẍ and its scratch
    s = np.zeros(_kinetic_rows(n) * LANES)  # ≥ 8n rows for _lanes_constant too
    ones = np.ones(LANES)
    t = np.zeros(LANES)
    h = np.zeros(LANES)
    h_step = np.zeros(LANES)
    grow = np.zeros(LANES)
    shrink = np.zeros(LANES)
    e5 = np.zeros(LANES)
    e3 = np.zeros(LANES)
    chk = np.zeros(LANES)
    sv_min = np.zeros(LANES)
    landing = np.zeros(LANES, dtype=np.bool_)
    accept = np.zeros(LANES, dtype=np.bool_)
    fresh = np.zeros(LANES, dtype=np.bool_)
    ending = np.full(LANES, -1, dtype=np.int64)  # −1 while running, else the final status
    sample = np.full(LANES, -1, dtype=np.int64)  # −1: idle lane
    steps = np.zeros(LANES, dtype=np.int64)
    # (cos φ_k, sin φ_k) at θ0, shared by every sample
    c0 = np.empty(n)
    s0 = np.empty(n)
    theta = np.empty(n)
    phi = 0.0
    for k in range(n):
        phi += theta0[k]
        c0[k] = math.cos(phi)
        s0[k] = math.sin(phi)
    next_sample = 0
    nl = 0  # lanes in flight: 0..nl−1
    while True:
        # ---- refill idle lanes and start their samples (which may end at once)
        while next_sample < N:
            n_fresh = 0
            for l in range(LANES):
                if sample[l] < 0 and next_sample < N:
                    sample[l] = next_sample
                    fresh[l] = True
                    next_sample += 1
                    n_fresh += 1
                    nl = max(nl, l + 1)
            if n_fresh == 0:
                break
            _start_lanes(
                fresh, nl, sample, y, f0, f1, aux, s, ones, t, h, steps, sv_min, ending,
                theta0, c0, s0, theta_dot_particular, Z, mus, lengths, masses, tp,
                cp, rtol, atol, max_steps,
            )
            _retire(
                y, nl, sample, ending, steps, sv_min, lengths, theta0, theta,
                out_state, out_status, out_steps, out_sv, out_drift,
            )
        # ---- no sample left to load: keep the lanes in flight contiguous
        nl = _compact(nl, sample, y, f0, t, h, steps, sv_min)
        if nl == 0:
            return
        # ---- one DOP853 step in every lane
        for l in range(nl):
            landing[l] = t[l] + h[l] >= 1.0
            h_step[l] = 1.0 - t[l] if landing[l] else h[l]
        K0 = K[: dim * LANES]
        for c in range(dim):
            for l in range(nl):
                K0[_ix(c, l)] = h_step[l] * f0[_ix(c, l)]
        for st in range(1, _NS):
            _stage_input(st, y, K, y_tmp, lengths)
            Ks = K[st * dim * LANES : (st + 1) * dim * LANES]
            if velocity:  # its two small loops called here, where LLVM inlines them: through _lanes_rhs (a real
                # call, eleven arguments passed and reference-counted) a one-lane step took 2.7 µs, here 1.7
                _lanes_task(y_tmp, nl, n, tp, aux)
                _lanes_velocity(y_tmp, Ks, h_step, nl, lengths, aux, False)
            else:
                _lanes_rhs(y_tmp, Ks, h_step, nl, lengths, masses, tp, cp, aux, False, s)
        _solution(y, K, y_new, e5v, e3v, lengths)
        _lanes_rhs(y_new, f1, ones, nl, lengths, masses, tp, cp, aux, True, s)
        _error_norms(y, y_new, f1, e5v, e3v, e5, e3, chk, nl, rtol, atol)
        _step_factors(e5, e3, h_step, grow, shrink, nl, dim)
        # ---- per-lane step control (scipy's, as in integrate)
        for l in range(nl):
            steps[l] += 1
            accept[l] = False
            if not (chk[l] == 0.0 and aux[_ix(0, l)] > 0.0):
                h[l] *= _MIN_FACTOR  # non-finite or singular: retry smaller
            elif e5[l] < 1.0:
                accept[l] = True
                if not landing[l] or h_step[l] >= h[l]:
                    h[l] = min(grow[l], _H_MAX)
                t[l] = 1.0 if landing[l] else t[l] + h_step[l]
                sv = aux[_ix(1, l)]
                sv_min[l] = min(sv_min[l], sv)
                if sv < sv_floor:
                    ending[l] = STATUS_SINGULAR
                    continue
                if landing[l]:
                    ending[l] = STATUS_OK
                    continue
            else:
                h[l] = shrink[l]
            ending[l] = _check_budget(t[l], h[l], steps[l], max_steps)
        for c in range(dim):
            for l in range(nl):
                q = _ix(c, l)
                ok = accept[l]
                a = y_new[q]  # (both loaded first, so the select vectorizes)
                b = y[q]
                y[q] = a if ok else b
                a = f1[q]
                b = f0[q]
                f0[q] = a if ok else b
        _retire(
            y, nl, sample, ending, steps, sv_min, lengths, theta0, theta,
            out_state, out_status, out_steps, out_sv, out_drift,
        )


@njit(cache=True, nogil=True)
def shoot_batch(
    theta0, theta_dot_particular, Z, mus, lengths, masses, tp, cp,
    rtol, atol, max_steps, sv_floor, out_state, out_status, out_steps, out_sv, out_drift,
):
    """Shoot every row of ``mus``: θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17), t from 0 to 1.

    ``out_state[i]`` receives (θ(t₁), θ̇(t₁), r) of sample i, ``out_status[i]`` its
    status (``core._errors.STATUS_*``), ``out_steps[i]`` the attempted steps,
    ``out_sv[i]`` the smallest σ_min(J) met and ``out_drift[i]`` |f(θ(t₁)) − f(θ(t₀))|
    (NaN unless the shot succeeded). A failed sample's ``out_state[i]`` is its last
    accepted state.

    Adaptive DOP853 with scipy's step control on the augmented state (see above),
    LANES samples at a time, steps capped at _H_MAX. Error norm: scipy's (the RMS of
    err/sc over the rows, here all 4n + 3 of the augmented state) with per-row scales
    sc = atol for θ, θ̇ and the unit vectors (absolute: θ(t₁) is what must be
    accurate) and sc = atol + rtol·max(|r|, |r_new|) for the cost r. At DEFAULT_TOL
    θ(t₁) agrees with solve_ivp DOP853 at rtol = atol = 1e-12 to ≈ 2e-9 (Task 1,
    both costs, worst over the μ range; see benchmarks/bench_kernel.py).
    """
    n = lengths.shape[0]
    args = (rtol, atol, max_steps, sv_floor, out_state, out_status, out_steps, out_sv, out_drift)
    # lengths/masses as tuples make n a compile-time constant, so the link loops unroll
    if n == 3:
        _shoot_lanes(
            theta0, theta_dot_particular, Z, mus, (lengths[0], lengths[1], lengths[2]),
            (masses[0], masses[1], masses[2]), tp, cp, *args,
        )
    elif n == 4:
        _shoot_lanes(
            theta0, theta_dot_particular, Z, mus,
            (lengths[0], lengths[1], lengths[2], lengths[3]),
            (masses[0], masses[1], masses[2], masses[3]), tp, cp, *args,
        )
    else:
        _shoot_lanes(
            theta0, theta_dot_particular, Z, mus, lengths, masses, tp, cp,
            *args,
        )


@njit(cache=True, nogil=True)
def trajectory(
    y0, t_out, lengths, masses, tp, cp, rtol, atol, max_steps, sv_floor, y_out,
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
        y, 0.0, t_out[-1], lengths, masses, tp, cp, rtol, atol,
        max_steps, sv_floor, t_out, y_out, work, mats, K, y_new, y_tmp, err5, err3,
    )


@njit(cache=True, nogil=True)
def evaluate_rhs(t, y, lengths, masses, tp, cp):
    """One right-hand side evaluation from Python (tests, reference comparison)."""
    n = lengths.shape[0]
    work = np.empty((_WORK_ROWS, n))
    mats = np.empty((2, n, n))
    dy = np.empty(2 * n + 1)
    rhs(t, y, dy, lengths, masses, tp, cp, work, mats)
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


def plain_cost(n, kinetic):
    """The cost argument ``cp`` of the plain velocity (``kinetic=False``) or kinetic cost, ρ = 0."""
    eye = np.eye(n)
    return (1 if kinetic else 0, np.ascontiguousarray(np.stack([eye, eye])), 0.0, 0, np.zeros((0, 3)), 1.0)


# ---------------------------------------------------------------------------
# Batched shooter from per-sample starts, with lane groups that share one step sequence.
#
# :func:`shoot_starts` is :func:`_shoot_lanes` with three changes. (1) Every sample has
# its own start (θ(t₀), θ̇(t₀)), so one call can shoot many start configurations (e.g. a
# whole scan of the start fiber, or every class at once). (2) Samples come in groups: the
# first sample of a group (its lead) runs DOP853 with the usual step control, and the
# others of the group take exactly the lead's steps (same h, same accepts and rejects).
# A follower's end state is then the lead's *discrete* one-period map evaluated at the
# follower's start, so a difference quotient (follower − lead)/h is the derivative of that
# map, free of the step-size noise that separate adaptive shots carry (the internal
# numerical differentiation of the shooting map). (3) The stage combinations loop over
# the lanes in flight only, so a call with few lanes costs in proportion to its lanes.
# Also, for n ≥ 3, the angle of (θ₃, θ₂) around the hole nearest θ(t₀) (core._homotopy)
# is accumulated over the accepted steps: turns and the largest increment per sample.


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _combine_in_flight(y, K, out, js, coef, lengths, nl):
    """:func:`_combine` over lanes 0..nl−1 only."""
    stride = (4 * len(lengths) + 3) * LANES
    rows = out.shape[0] // LANES
    for c in range(rows):
        for l in range(nl):
            q = _ix(c, l)
            acc = y[q]
            for i in range(len(js)):
                acc += coef[i] * K[np.uint64(js[i] * stride) + q]
            out[q] = acc


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _stage_in_flight(st, y, K, y_tmp, lengths, nl):
    """:func:`_stage_input` over lanes 0..nl−1 only."""
    for stage in literal_unroll(_STAGES):
        if stage[0] == st:
            _combine_in_flight(y, K, y_tmp, stage[1], stage[2], lengths, nl)


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _solution_in_flight(y, K, y_new, e5v, e3v, lengths, nl):
    """:func:`_solution` over lanes 0..nl−1 only."""
    stride = (4 * len(lengths) + 3) * LANES
    rows = y.shape[0] // LANES
    for c in range(rows):
        for l in range(nl):
            q = _ix(c, l)
            yn = y[q]
            a5 = 0.0
            a3 = 0.0
            for jj in range(_NB):
                kj = K[np.uint64(_BJ[jj] * stride) + q]
                yn += _BW[jj] * kj
                a5 += _B5[jj] * kj
                a3 += _B3[jj] * kj
            y_new[q] = yn
            e5v[q] = a5
            e3v[q] = a3


@njit(cache=True, nogil=True)
def _hole_angle(y, l, n, c2, c3):
    """atan2(θ₂ − c₂, θ₃ − c₃) of lane l (core._homotopy's angle in the θ₃–θ₂ plane)."""
    return math.atan2(y[_ix(3 * n + 3, l)] - c2, y[_ix(3 * n + 4, l)] - c3)


@njit(cache=True, nogil=True)
def _wrap_pi(a):
    """a into [−π, π) (core._common.wrap_angle)."""
    return (a + math.pi) % TWO_PI - math.pi


@njit(cache=True, nogil=True)
def _group_size(lead, i, N):
    """Samples in the group whose lead is sample i."""
    size = 1
    while i + size < N and lead[i + size] == i:
        size += 1
    return size


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FM)
def _starts_lanes(
    theta0s, theta_dot0s, lead, lengths, masses, tp, cp,
    rtol, atol, max_steps, sv_floor, out_state, out_status, out_steps, out_sv, out_drift, out_wind,
):
    """:func:`shoot_starts` with ``lengths``/``masses`` as arrays or (faster) tuples."""
    n = len(lengths)
    velocity = cp[3] == 0 and cp[0] == 0  # the velocity cost without a potential (see the stages)
    dim = 4 * n + 3
    N = theta0s.shape[0]
    y = np.zeros(dim * LANES)
    y_new = np.zeros(dim * LANES)
    y_tmp = np.zeros((3 * n + 2) * LANES)
    f0 = np.zeros(dim * LANES)
    f1 = np.zeros(dim * LANES)
    K = np.zeros(_NS * dim * LANES)
    e5v = np.zeros(dim * LANES)
    e3v = np.zeros(dim * LANES)
    aux = np.zeros(_AUX_ROWS * LANES)
    s = np.zeros(_kinetic_rows(n) * LANES)
    ones = np.ones(LANES)
    t = np.zeros(LANES)
    h = np.zeros(LANES)
    h_step = np.zeros(LANES)
    grow = np.zeros(LANES)
    shrink = np.zeros(LANES)
    e5 = np.zeros(LANES)
    e3 = np.zeros(LANES)
    chk = np.zeros(LANES)
    sv_min = np.zeros(LANES)
    landing = np.zeros(LANES, dtype=np.bool_)
    accept = np.zeros(LANES, dtype=np.bool_)
    fresh = np.zeros(LANES, dtype=np.bool_)
    ending = np.full(LANES, -1, dtype=np.int64)
    sample = np.full(LANES, -1, dtype=np.int64)
    steps = np.zeros(LANES, dtype=np.int64)
    gl = np.zeros(LANES, dtype=np.int64)  # lane of each lane's lead
    hole = np.zeros((LANES, 2))  # (c2, c3) per lane
    angle = np.zeros(LANES)
    turns = np.zeros(LANES)
    largest = np.zeros(LANES)
    theta = np.empty(n)
    theta_l = np.empty(n)
    winding = n >= 3
    next_sample = 0
    nl = 0
    while True:
        # ---- load whole groups into idle lanes (a group starts together), then start them
        placed_any = False
        while next_sample < N:
            size = _group_size(lead, next_sample, N)
            idle = 0
            for l in range(LANES):
                if sample[l] < 0:
                    idle += 1
            if idle < size:
                break
            placed_any = True
            first = -1
            placed = 0
            for l in range(LANES):
                if placed == size:
                    break
                if sample[l] >= 0:
                    continue
                i = next_sample + placed
                if first < 0:
                    first = l
                gl[l] = first
                sample[l] = i
                fresh[l] = True
                nl = max(nl, l + 1)
                phi = 0.0
                for k in range(n):
                    phi += theta0s[i, k]
                    y[_ix(k, l)] = theta_dot0s[i, k]
                    y[_ix(n + k, l)] = math.cos(phi)
                    y[_ix(2 * n + k, l)] = math.sin(phi)
                    y[_ix(3 * n + 2 + k, l)] = theta0s[i, k]
                y[_ix(3 * n, l)] = 1.0
                y[_ix(3 * n + 1, l)] = 0.0
                y[_ix(4 * n + 2, l)] = 0.0
                t[l] = 0.0
                steps[l] = 0
                ending[l] = -1
                turns[l] = 0.0
                largest[l] = 0.0
                if winding:
                    hole[l, 0] = TWO_PI * np.round(theta0s[i, 1] / TWO_PI)
                    hole[l, 1] = TWO_PI * np.round(theta0s[i, 2] / TWO_PI)
                    angle[l] = _hole_angle(y, l, n, hole[l, 0], hole[l, 1])
                placed += 1
            next_sample += size
        if placed_any:
            _lanes_rhs(y, f1, ones, nl, lengths, masses, tp, cp, aux, True, s)
        for l in range(nl):
            if not fresh[l]:
                continue
            sv_min[l] = aux[_ix(1, l)]
            for c in range(dim):
                f0[_ix(c, l)] = f1[_ix(c, l)]
            if gl[l] != l:
                continue
            d0 = 0.0
            d1 = 0.0
            for c in range(dim):
                q = _ix(c, l)
                sc = atol + abs(y[q]) * rtol
                d0 += (y[q] / sc) ** 2
                d1 += (f0[q] / sc) ** 2
            d0 = math.sqrt(d0 / dim)
            d1 = math.sqrt(d1 / dim)
            h[l] = min(1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1, _H_MAX)
            ending[l] = _check_budget(0.0, h[l], 0, max_steps)
        for l in range(nl):
            if fresh[l]:
                fresh[l] = False
                h[l] = h[gl[l]]
                ending[l] = ending[gl[l]]
        # ---- write out ended lanes
        for l in range(nl):
            if sample[l] < 0 or ending[l] < 0:
                continue
            i = sample[l]
            status = ending[l]
            for k in range(n):
                theta[k] = y[_ix(3 * n + 2 + k, l)]
                theta_l[k] = theta0s[i, k]
                out_state[i, k] = theta[k]
                out_state[i, n + k] = y[_ix(k, l)]
            out_state[i, 2 * n] = y[_ix(4 * n + 2, l)]
            drift = math.nan
            if status == STATUS_OK:
                for c in range(2 * n + 1):
                    if not math.isfinite(out_state[i, c]):
                        status = STATUS_NONFINITE
                        break
            if status == STATUS_OK:
                drift = _tip_drift(theta, theta_l, lengths)
                if not drift <= 1e-6:
                    status = STATUS_DRIFT
            out_status[i] = status
            out_steps[i] = steps[l]
            out_sv[i] = sv_min[l]
            out_drift[i] = drift
            out_wind[i, 0] = turns[l] / TWO_PI
            out_wind[i, 1] = largest[l]
            sample[l] = -1
            ending[l] = -1
        # ---- keep the lanes in flight contiguous: the last running lane moves into the first idle one
        l = 0
        while l < nl:
            if sample[l] >= 0:
                l += 1
                continue
            last = nl - 1
            while last > l and sample[last] < 0:
                last -= 1
            if last == l:
                nl = l
                break
            for c in range(dim):
                y[_ix(c, l)] = y[_ix(c, last)]
                f0[_ix(c, l)] = f0[_ix(c, last)]
            sample[l] = sample[last]
            t[l] = t[last]
            h[l] = h[last]
            steps[l] = steps[last]
            sv_min[l] = sv_min[last]
            ending[l] = ending[last]
            hole[l, 0] = hole[last, 0]
            hole[l, 1] = hole[last, 1]
            angle[l] = angle[last]
            turns[l] = turns[last]
            largest[l] = largest[last]
            gl[l] = l if gl[last] == last else gl[last]
            for m in range(nl):
                if sample[m] >= 0 and gl[m] == last:
                    gl[m] = l
            sample[last] = -1
            nl = last
            l += 1
        if nl == 0:
            if next_sample >= N:
                return
            continue
        if next_sample < N:
            idle = LANES - nl
            if idle >= _group_size(lead, next_sample, N):
                continue  # room for the next group: load it before stepping
        # ---- one DOP853 step in every lane
        for l in range(nl):
            landing[l] = t[l] + h[l] >= 1.0
            h_step[l] = 1.0 - t[l] if landing[l] else h[l]
        K0 = K[: dim * LANES]
        for c in range(dim):
            for l in range(nl):
                K0[_ix(c, l)] = h_step[l] * f0[_ix(c, l)]
        for st in range(1, _NS):
            _stage_in_flight(st, y, K, y_tmp, lengths, nl)
            Ks = K[st * dim * LANES : (st + 1) * dim * LANES]
            if velocity:  # its two small loops called here, where LLVM inlines them: through _lanes_rhs (a real
                # call, eleven arguments passed and reference-counted) a one-lane step took 2.7 µs, here 1.7
                _lanes_task(y_tmp, nl, n, tp, aux)
                _lanes_velocity(y_tmp, Ks, h_step, nl, lengths, aux, False)
            else:
                _lanes_rhs(y_tmp, Ks, h_step, nl, lengths, masses, tp, cp, aux, False, s)
        _solution_in_flight(y, K, y_new, e5v, e3v, lengths, nl)
        _lanes_rhs(y_new, f1, ones, nl, lengths, masses, tp, cp, aux, True, s)
        _error_norms(y, y_new, f1, e5v, e3v, e5, e3, chk, nl, rtol, atol)
        _step_factors(e5, e3, h_step, grow, shrink, nl, dim)
        # ---- step control: the leads decide (scipy's, as in integrate), their followers copy
        for l in range(nl):
            if gl[l] != l:
                continue
            steps[l] += 1
            accept[l] = False
            if not (chk[l] == 0.0 and aux[_ix(0, l)] > 0.0):
                h[l] *= _MIN_FACTOR
            elif e5[l] < 1.0:
                accept[l] = True
                if not landing[l] or h_step[l] >= h[l]:
                    h[l] = min(grow[l], _H_MAX)
                t[l] = 1.0 if landing[l] else t[l] + h_step[l]
                sv = aux[_ix(1, l)]
                sv_min[l] = min(sv_min[l], sv)
                if sv < sv_floor:
                    ending[l] = STATUS_SINGULAR
                    continue
                if landing[l]:
                    ending[l] = STATUS_OK
                    continue
            else:
                h[l] = shrink[l]
            ending[l] = _check_budget(t[l], h[l], steps[l], max_steps)
        for l in range(nl):
            g = gl[l]
            if g == l:
                continue
            steps[l] = steps[g]
            accept[l] = accept[g]
            h[l] = h[g]
            t[l] = t[g]
            ending[l] = ending[g]
            if accept[g]:
                sv_min[l] = min(sv_min[l], aux[_ix(1, l)])
        for c in range(dim):
            for l in range(nl):
                q = _ix(c, l)
                ok = accept[l]
                a = y_new[q]
                b = y[q]
                y[q] = a if ok else b
                a = f1[q]
                b = f0[q]
                f0[q] = a if ok else b
        if winding:
            for l in range(nl):
                if accept[l]:
                    a = _hole_angle(y, l, n, hole[l, 0], hole[l, 1])
                    inc = _wrap_pi(a - angle[l])
                    angle[l] = a
                    turns[l] += inc
                    largest[l] = max(largest[l], abs(inc))


@njit(cache=True, nogil=True)
def shoot_starts(
    theta0s, theta_dot0s, lead, lengths, masses, tp, cp,
    rtol, atol, max_steps, sv_floor, out_state, out_status, out_steps, out_sv, out_drift, out_wind,
):
    """Shoot one period from every row of (``theta0s``, ``theta_dot0s``), shape (N, n) each.

    ``lead[i]`` is the first sample of sample i's group (``lead[i] = i`` for a lead; a
    group's samples are consecutive, at most LANES of them): followers take their lead's
    step sequence (see above). Outputs as :func:`shoot_batch`, plus ``out_wind[i]`` =
    (turns of (θ₃, θ₂) around the hole nearest θ(t₀) over the accepted steps, the largest
    angle increment between two accepted steps); zeros for n < 3.
    """
    n = lengths.shape[0]
    args = (rtol, atol, max_steps, sv_floor, out_state, out_status, out_steps, out_sv, out_drift, out_wind)
    if n == 3:
        _starts_lanes(
            theta0s, theta_dot0s, lead, (lengths[0], lengths[1], lengths[2]),
            (masses[0], masses[1], masses[2]), tp, cp, *args,
        )
    elif n == 4:
        _starts_lanes(
            theta0s, theta_dot0s, lead, (lengths[0], lengths[1], lengths[2], lengths[3]),
            (masses[0], masses[1], masses[2], masses[3]), tp, cp, *args,
        )
    else:
        _starts_lanes(theta0s, theta_dot0s, lead, lengths, masses, tp, cp, *args)
