"""The batched shooter ``core._kernel.shoot_batch`` against the solve_ivp reference.

The reference (scipy DOP853, rtol = atol = 1e-12) is slow (≈0.2 s a shot for the
velocity cost, ≈0.6 s for the kinetic one), so each case uses 9–21 μ values spread
over the whole [−M_m, M_m] range, ends included (where the motion is fastest).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.core import CircleTask, _kernel, _reference
from redundancy_lab.core._errors import (
    STATUS_MAX_STEPS,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_SINGULAR,
    STATUS_STEP_UNDERFLOW,
)

THETA_TOL = 1e-8  # |θ(t₁) − θ_ref(t₁)|, rad
THETA_DOT_TOL = 1e-7  # |θ̇(t₁) − θ̇_ref(t₁)| / (1 + |θ̇_ref|)
COST_TOL = 1e-8  # |r − r_ref| / r_ref


# --------------------------------------------------------------------------- helpers


def _two_link_ik(base, l_a, l_b, target):
    """A 2-link chain from ``base`` to ``target`` on the branch θ_b < 0: returns the
    absolute angle of link a and the relative angle θ_b of link b."""
    dx, dy = target[0] - base[0], target[1] - base[1]
    c = (dx * dx + dy * dy - l_a**2 - l_b**2) / (2 * l_a * l_b)
    theta_b = -math.acos(c)
    phi_a = math.atan2(dy, dx) - math.atan2(l_b * math.sin(theta_b), l_a + l_b * math.cos(theta_b))
    return phi_a, theta_b


def _problem(lengths, masses, radius, center, theta_fixed, z=None):
    """Start on the circle's start point (C − R, 0) with the first joints fixed, the
    last two from inverse kinematics; J⁺ẋ(t₀), a null-space basis Z and M_m."""
    lengths = np.asarray(lengths, float)
    masses = np.asarray(masses, float)
    phi = np.cumsum(theta_fixed)
    base = (float(np.sum(lengths[: len(theta_fixed)] * np.cos(phi))), float(np.sum(lengths[: len(theta_fixed)] * np.sin(phi))))
    phi_a, theta_b = _two_link_ik(base, lengths[-2], lengths[-1], (center - radius, 0.0))
    theta0 = np.array([*theta_fixed, phi_a - phi[-1], theta_b])
    J, _ = _reference.tip_jacobian_and_bias(theta0, np.zeros_like(theta0), lengths)
    x_dot0 = np.array([0.0, -2 * math.pi * radius])  # ẋ(t₀) of eq. (24)
    _, sv, vt = np.linalg.svd(J)
    if z is None:
        z = vt[2:].T  # orthonormal null-space basis, n − 2 columns
    return {
        "theta0": theta0,
        "theta_dot_particular": np.linalg.pinv(J) @ x_dot0,
        "Z": np.ascontiguousarray(z),
        "Mm": float(np.prod(sv)),
        "lengths": lengths,
        "masses": masses,
        "radius": radius,
        "center": center,
    }


def task1():
    """The paper's Task 1, start A/B: l = (3, 2.5, 2), m = 1, R = 1, C = 6, θ₁ = π/4,
    θ₂, θ₃ by inverse kinematics on the branch θ₃ < 0; Z = J₂×J₁/‖J₂×J₁‖ (README, Conventions)."""
    p = _problem((3.0, 2.5, 2.0), (1.0, 1.0, 1.0), 1.0, 6.0, [math.pi / 4])
    J, _ = _reference.tip_jacobian_and_bias(p["theta0"], np.zeros(3), p["lengths"])
    z = np.cross(J[1], J[0])
    p["Z"] = (z / np.linalg.norm(z))[:, None]
    return p


def arm4():
    """A 4-link arm: l = (2, 2, 1.5, 1.5), m = (1, 0.8, 0.6, 0.4), R = 0.8, C = 5."""
    return _problem((2.0, 2.0, 1.5, 1.5), (1.0, 0.8, 0.6, 0.4), 0.8, 5.0, [0.6, -0.3])


def arm5():
    """A 5-link arm (the generic, non-specialized code path)."""
    return _problem((2.0, 1.5, 1.5, 1.0, 1.0), (1.0, 1.0, 0.8, 0.6, 0.5), 0.6, 5.0, [0.5, -0.3, -0.4])


def shoot(p, mus, kinetic, *, tol=None, max_steps=20_000, sv_floor=None):
    """``shoot_batch`` on every row of ``mus``: (state, status, steps, σ_min, drift)."""
    mus = np.asarray(mus, float)
    mus = np.ascontiguousarray(mus[:, None] if mus.ndim == 1 else mus)
    n = len(p["lengths"])
    N = len(mus)
    out = (np.full((N, 2 * n + 1), np.nan), np.full(N, -1, np.int64), np.zeros(N, np.int64), np.zeros(N), np.zeros(N))
    tol = _kernel.DEFAULT_TOL if tol is None else tol
    floor = 1e-5 * p["lengths"].sum() if sv_floor is None else sv_floor
    _kernel.shoot_batch(
        p["theta0"],
        p["theta_dot_particular"],
        p["Z"],
        mus,
        p["lengths"],
        p["masses"],
        CircleTask.create(p["radius"], p["center"]).kernel_parameters(),
        kinetic if isinstance(kinetic, tuple) else _kernel.plain_cost(n, kinetic),
        tol,
        tol,
        max_steps,
        floor,
        *out,
    )
    return out


def reference(p, mus, kinetic):
    return np.array(
        [
            _reference.reference_shoot(
                p["theta0"],
                p["theta_dot_particular"] - p["Z"] @ np.atleast_1d(mu),
                p["lengths"],
                p["masses"],
                p["radius"],
                kinetic,
            )
            for mu in mus
        ]
    )


def assert_matches_reference(p, mus, kinetic):
    n = len(p["lengths"])
    state, status, _, _, drift = shoot(p, mus, kinetic)
    ref = reference(p, mus, kinetic)
    assert np.all(status == STATUS_OK), status
    assert np.all(drift < 1e-6)
    d_theta = np.abs(state[:, :n] - ref[:, :n]).max(axis=1)
    d_theta_dot = (np.abs(state[:, n : 2 * n] - ref[:, n : 2 * n]) / (1 + np.abs(ref[:, n : 2 * n]))).max(axis=1)
    d_cost = np.abs(state[:, 2 * n] - ref[:, 2 * n]) / np.abs(ref[:, 2 * n])
    worst = int(np.argmax(d_theta))
    assert d_theta.max() < THETA_TOL, f"θ(t₁) off by {d_theta.max():.2e} at μ = {mus[worst]}"
    assert d_theta_dot.max() < THETA_DOT_TOL, f"θ̇(t₁) off by {d_theta_dot.max():.2e}"
    assert d_cost.max() < COST_TOL, f"r off by {d_cost.max():.2e}"
    return d_theta.max()


# --------------------------------------------------------------------------- accuracy


def test_task1_start_configuration():
    p = task1()
    np.testing.assert_allclose(p["theta0"], [0.785398, -0.848830, -1.314314], atol=1e-6)
    np.testing.assert_allclose(p["Z"][:, 0], [0.317, -0.644, 0.696], atol=1e-3)
    assert abs(p["Mm"] - 15.2385) < 1e-4
    points, *_ = _kernel.arm_terms(p["theta0"], np.zeros(3), p["lengths"], p["masses"])
    np.testing.assert_allclose(points[-1], [5.0, 0.0], atol=1e-12)


def test_velocity_cost_matches_reference():
    p = task1()
    assert_matches_reference(p, np.linspace(-p["Mm"], p["Mm"], 21), kinetic=False)


def test_kinetic_cost_matches_reference():
    p = task1()
    assert_matches_reference(p, np.linspace(-p["Mm"], p["Mm"], 15), kinetic=True)


@pytest.mark.parametrize("kinetic", [False, True], ids=["velocity", "kinetic"])
def test_four_link_arm_matches_reference(kinetic):
    p = arm4()
    m = p["Mm"]
    axis = np.array([-m, -m / 3, m / 3, m]) if not kinetic else np.array([-m, 0.0, m])
    mus = np.array([(a, b) for a in axis for b in axis])
    assert_matches_reference(p, mus, kinetic)


@pytest.mark.parametrize("kinetic", [False, True], ids=["velocity", "kinetic"])
def test_five_link_arm_matches_reference(kinetic):
    p = arm5()
    m = p["Mm"]
    mus = np.array([[0.0, 0.0, 0.0], [m / 2, -m / 4, m / 3], [-m / 3, m / 2, -m / 2]])
    assert_matches_reference(p, mus, kinetic)


@pytest.mark.parametrize("kinetic", [False, True], ids=["velocity", "kinetic"])
def test_scalar_trajectory_agrees_with_batch(kinetic):
    p = task1()
    mus = np.linspace(-p["Mm"], p["Mm"], 7)
    state, *_ = shoot(p, mus, kinetic)
    n = 3
    for mu, row in zip(mus, state):
        y0 = np.concatenate([p["theta0"], p["theta_dot_particular"] - p["Z"][:, 0] * mu, [0.0]])
        y_out = np.full((2, 2 * n + 1), np.nan)
        result = _kernel.trajectory(
            y0,
            np.array([0.0, 1.0]),
            p["lengths"],
            p["masses"],
            CircleTask.create(p["radius"], p["center"]).kernel_parameters(),
            _kernel.plain_cost(n, kinetic),
            _kernel.DEFAULT_TOL,
            _kernel.DEFAULT_TOL,
            20_000,
            1e-5,
            y_out,
        )
        assert result[0] == STATUS_OK
        np.testing.assert_allclose(y_out[1, :n], row[:n], rtol=0, atol=THETA_TOL)


@pytest.mark.parametrize("n", [3, 4, 5])
@pytest.mark.parametrize("kinetic", [False, True], ids=["velocity", "kinetic"])
def test_lane_right_hand_side_matches_scalar_one(n, kinetic):
    """The augmented, trigonometry-free lane RHS against :func:`evaluate_rhs`."""
    rng = np.random.default_rng(n)
    lanes = _kernel.LANES
    lengths = rng.uniform(1.0, 3.0, n)
    masses = rng.uniform(0.5, 1.5, n)
    theta = rng.uniform(-1.5, 1.5, (lanes, n))
    theta_dot = rng.uniform(-5, 5, (lanes, n))
    t = rng.uniform(0, 1, lanes)
    radius = 0.8
    phi = np.cumsum(theta, axis=1)
    # rows: θ̇ | cos φ_k | sin φ_k | cos 2πt, sin 2πt | θ | r
    y = np.concatenate(
        [
            theta_dot.T,
            np.cos(phi).T,
            np.sin(phi).T,
            [np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)],
            theta.T,
            np.zeros((1, lanes)),
        ]
    )
    f = np.zeros(y.size)
    aux = np.zeros(_kernel._AUX_ROWS * lanes)
    scratch = np.zeros(_kernel._kinetic_rows(n) * lanes)
    _kernel._lanes_rhs(
        y.ravel(),
        f,
        np.ones(lanes),
        lanes,
        tuple(lengths),
        tuple(masses),
        CircleTask.create(radius, 0.0).kernel_parameters(),
        _kernel.plain_cost(n, kinetic),
        aux,
        True,
        scratch,
    )
    f = f.reshape(y.shape)
    for i in range(lanes):
        expected = _kernel.evaluate_rhs(
            t[i],
            np.concatenate([theta[i], theta_dot[i], [0.0]]),
            lengths,
            masses,
            CircleTask.create(radius, 0.0).kernel_parameters(),
            _kernel.plain_cost(n, kinetic),
        )
        got = np.concatenate([f[3 * n + 2 : 4 * n + 2, i], f[:n, i], f[4 * n + 2 : 4 * n + 3, i]])
        np.testing.assert_allclose(got, expected, rtol=1e-11, atol=1e-11 * np.abs(expected).max())
        np.testing.assert_allclose(f[n : 2 * n, i], -theta_dot[i].cumsum() * np.sin(phi[i]), rtol=1e-13, atol=1e-13)
        _, J, *_ = _kernel.arm_terms(theta[i], theta_dot[i], lengths, masses)
        assert aux[lanes + i] == pytest.approx(np.linalg.svd(J)[1].min(), rel=1e-10)


# --------------------------------------------------------------------------- failures


def test_failing_samples_are_marked_and_do_not_disturb_neighbours():
    p = task1()
    mus = np.linspace(-p["Mm"], p["Mm"], 41)
    clean, clean_status, *_ = shoot(p, mus, False, max_steps=3000)
    assert np.all(clean_status == STATUS_OK)
    bad = mus.copy()
    bad[[5, 6]] = 1e4  # far too fast to follow
    bad[17] = np.nan
    state, status, _, _, drift = shoot(p, bad, False, max_steps=3000)
    assert status[5] in (STATUS_MAX_STEPS, STATUS_STEP_UNDERFLOW, STATUS_NONFINITE)
    assert status[6] == status[5]
    assert status[17] == STATUS_NONFINITE
    assert np.isnan(drift[[5, 6, 17]]).all()
    ok = np.ones(len(mus), bool)
    ok[[5, 6, 17]] = False
    assert np.all(status[ok] == STATUS_OK)
    assert np.all(np.isfinite(state[ok]))
    np.testing.assert_allclose(state[ok], clean[ok], rtol=1e-12, atol=1e-12)


def test_singular_floor_marks_samples():
    p = task1()
    mus = np.linspace(-p["Mm"], p["Mm"], 61)
    _, _, _, sv0, _ = shoot(p, mus, False)
    floor = float(np.median(sv0))  # half the samples pass closer than this to a singularity
    state, status, _, sv, _ = shoot(p, mus, False, sv_floor=floor)
    assert set(np.unique(status)) == {STATUS_OK, STATUS_SINGULAR}
    assert np.all(sv[status == STATUS_SINGULAR] < floor)
    assert np.all(sv[status == STATUS_OK] >= floor)
    assert np.all(np.isfinite(state))


@pytest.mark.parametrize("kinetic", [False, True], ids=["velocity", "kinetic"])
def test_step_budget(kinetic):
    p = task1()
    mus = np.linspace(-p["Mm"], p["Mm"], 37)
    budget = 80
    _, status, steps, *_ = shoot(p, mus, kinetic, max_steps=budget)
    assert np.all((status == STATUS_MAX_STEPS) == (steps >= budget))
    assert np.all(steps <= budget)
    assert np.any(status == STATUS_MAX_STEPS) and np.any(status == STATUS_OK)


def test_zero_masses_fail_cleanly():
    p = dict(task1(), masses=np.zeros(3))
    _, status, *_ = shoot(p, [0.0, 1.0], kinetic=True)
    assert np.all(status != STATUS_OK)


def test_empty_batch():
    p = task1()
    state, status, *_ = shoot(p, np.zeros((0, 1)), False)
    assert state.shape == (0, 7) and status.shape == (0,)


def test_default_tolerance_is_exported():
    assert isinstance(_kernel.DEFAULT_TOL, float) and 0 < _kernel.DEFAULT_TOL < 1e-8
