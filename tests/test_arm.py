"""Kinematic and dynamic identities of the arm model (section 2), no solver involved."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy_lab.core import Arm, CircleTask, _kernel, _reference

RNG = np.random.default_rng(20261212)
ARMS = [
    Arm.create([3.0, 2.5, 2.0], [1.0, 1.0, 1.0]),
    Arm.create([2.0, 2.0, 1.5, 1.5], [1.0, 0.8, 0.6, 0.4]),
    Arm.create([1.0, 0.7, 0.5, 0.4, 0.3], [0.5, 1.5, 1.0, 2.0, 0.3]),
]
IDS = ["paper-3", "4-link", "5-link"]


def _random_state(n: int) -> tuple[np.ndarray, np.ndarray]:
    return RNG.uniform(-np.pi, np.pi, n), RNG.normal(0.0, 2.0, n)


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_jacobian_matches_finite_differences_of_forward_kinematics(arm: Arm) -> None:
    for _ in range(5):
        theta, _ = _random_state(arm.n)
        h = 1e-6
        fd = np.stack([(arm.tip(theta + h * e) - arm.tip(theta - h * e)) / (2 * h) for e in np.eye(arm.n)], axis=1)
        np.testing.assert_allclose(arm.jacobian(theta), fd, atol=1e-8)


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_jacobian_dot_matches_time_derivative_of_j(arm: Arm) -> None:
    for _ in range(5):
        theta, theta_dot = _random_state(arm.n)
        h = 1e-6
        j_dot = (arm.jacobian(theta + h * theta_dot) - arm.jacobian(theta - h * theta_dot)) / (2 * h)
        np.testing.assert_allclose(arm.jacobian_dot_theta_dot(theta, theta_dot), j_dot @ theta_dot, atol=1e-7)


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_inertia_is_symmetric_positive_definite_and_gives_the_kinetic_energy(arm: Arm) -> None:
    for _ in range(5):
        theta, theta_dot = _random_state(arm.n)
        M = arm.inertia(theta)
        np.testing.assert_allclose(M, M.T, atol=1e-14)
        assert np.linalg.eigvalsh(M).min() > 0
        # ½θ̇ᵀMθ̇ = Σ ½ mᵢ ‖ṗᵢ‖² with ṗᵢ from finite differences of the joint positions
        h = 1e-6
        p_dot = (arm.joint_positions(theta + h * theta_dot) - arm.joint_positions(theta - h * theta_dot))[1:] / (2 * h)
        energy = 0.5 * np.sum(arm.masses * np.sum(p_dot**2, axis=1))
        assert 0.5 * theta_dot @ M @ theta_dot == pytest.approx(energy, rel=1e-8)


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_coriolis_matches_its_lagrangian_definition(arm: Arm) -> None:
    """V_cc = Ṁθ̇ − ∂/∂θ(½θ̇ᵀMθ̇), with ∂M/∂θ by complex step in the reference."""
    for _ in range(5):
        theta, theta_dot = _random_state(arm.n)
        expected = _reference.coriolis_lagrangian(theta, theta_dot, arm.lengths, arm.masses)
        np.testing.assert_allclose(arm.coriolis(theta, theta_dot), expected, rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
def test_null_basis_is_orthonormal_in_the_null_space_and_oriented(arm: Arm) -> None:
    for _ in range(5):
        theta, _ = _random_state(arm.n)
        J = arm.jacobian(theta)
        Z = arm.null_basis(theta)
        assert Z.shape == (arm.n, arm.n - 2)
        np.testing.assert_allclose(J @ Z, 0.0, atol=1e-12)
        np.testing.assert_allclose(Z.T @ Z, np.eye(arm.n - 2), atol=1e-12)
        assert np.linalg.det(np.vstack([J, Z.T])) < 0
        np.testing.assert_array_equal(Z, arm.null_basis(theta.copy()))


def test_null_basis_of_three_links_is_the_normalised_cross_product_of_the_rows() -> None:
    arm = ARMS[0]
    theta, _ = _random_state(3)
    J = arm.jacobian(theta)
    z = np.cross(J[1], J[0])
    np.testing.assert_allclose(arm.null_basis(theta)[:, 0], z / np.linalg.norm(z), atol=1e-14)


@pytest.mark.parametrize("arm", ARMS, ids=IDS)
@pytest.mark.parametrize("kinetic", [False, True], ids=["velocity", "kinetic"])
def test_euler_lagrange_rhs_tracks_the_task_and_matches_the_reference(arm: Arm, kinetic: bool) -> None:
    """Jθ̈ + J̇θ̇ = ẍ (eq. 8), and θ̈ equals eq. (10)/(11) evaluated with numpy."""
    radius = 0.7
    for _ in range(5):
        theta, theta_dot = _random_state(arm.n)
        t = float(RNG.uniform())
        y = np.concatenate([theta, theta_dot, [0.0]])
        tp = CircleTask.create(radius, 0.0).kernel_parameters()
        dy = _kernel.evaluate_rhs(t, y, arm.lengths, arm.masses, tp, _kernel.plain_cost(arm.n, kinetic))
        acc = dy[arm.n : 2 * arm.n]
        x_dd = CircleTask.create(radius, 0.0).acceleration(t)
        J = arm.jacobian(theta)
        np.testing.assert_allclose(J @ acc + arm.jacobian_dot_theta_dot(theta, theta_dot), x_dd, atol=1e-9)
        ref = _reference.reference_rhs(t, y, arm.lengths, arm.masses, radius, kinetic)
        np.testing.assert_allclose(dy, ref, rtol=1e-9, atol=1e-9)


def test_kinetic_rhs_satisfies_the_lagrange_multiplier_form() -> None:
    """Mθ̈ + V_cc lies in the row space of J (eq. 7 with ρ = 0): its null-space part vanishes."""
    arm = ARMS[1]
    for _ in range(5):
        theta, theta_dot = _random_state(arm.n)
        y = np.concatenate([theta, theta_dot, [0.0]])
        tp = CircleTask.create(1.0, 0.0).kernel_parameters()
        acc = _kernel.evaluate_rhs(0.3, y, arm.lengths, arm.masses, tp, _kernel.plain_cost(arm.n, True))[arm.n : 2 * arm.n]
        residual = arm.inertia(theta) @ acc + arm.coriolis(theta, theta_dot)
        np.testing.assert_allclose(arm.null_basis(theta).T @ residual, 0.0, atol=1e-9)


def test_circle_task_derivatives_match_finite_differences() -> None:
    task = CircleTask.create(1.3, 4.0)
    t = np.linspace(0, 1, 11)
    h = 1e-6
    np.testing.assert_allclose(task.velocity(t), (task.position(t + h) - task.position(t - h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(task.acceleration(t), (task.velocity(t + h) - task.velocity(t - h)) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(task.start_point, [4.0 - 1.3, 0.0])
    np.testing.assert_allclose(task.position(1.0), task.start_point, atol=1e-12)


def test_two_link_ik_puts_the_tip_on_target_on_the_requested_branch() -> None:
    arm = ARMS[0]
    for elbow, sign in (("up", -1), ("down", 1)):
        theta = arm.two_link_ik([0.3], [5.0, 0.0], elbow=elbow)
        np.testing.assert_allclose(arm.tip(theta), [5.0, 0.0], atol=1e-12)
        assert np.sign(theta[-1]) == sign
