"""The whole cost of eq. (6): p = ½θ̇ᵀMθ̇ + ρ g(θ), in the kernel and in the numpy oracle."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.integrate import simpson

from redundancy_lab.core import (
    Arm,
    CircleTask,
    Problem,
    RedundancyError,
    _cost,
    _kernel,
    _reference,
    catalog,
    search,
    shoot,
    shoot_many,
    start_configuration,
    trajectory,
)
from redundancy_lab.core._errors import STATUS_OK

THETA_TOL = 1e-8
"""|θ(t₁) − θ_ref(t₁)| allowed between kernel and oracle (rad)."""

ARM3 = Arm.create([3.0, 2.5, 2.0])
TASK3 = CircleTask.create(1.0, 6.0)
ARM4 = Arm.create([2.0, 2.0, 1.5, 1.5], [1.0, 0.8, 0.6, 0.4])
TASK4 = CircleTask.create(0.8, 5.0)

W3 = np.array([[2.0, 1.0, 1.0], [1.0, 2.0, 1.0], [1.0, 1.0, 2.0]])  # I + 𝟙𝟙ᵀ
COSTS3 = {
    "weighted-diag": dict(cost="weighted", weights=[1.0, 2.0, 0.5]),
    "weighted-full": dict(cost="weighted", weight_matrix=W3.ravel()),
    "velocity+manip": dict(cost="velocity", rho=-0.2, potential="manipulability"),
    "kinetic+manip": dict(cost="kinetic", rho=0.3, potential="manipulability"),
    "weighted+manip": dict(cost="weighted", weights=[1.0, 2.0, 0.5], rho=-0.2, potential="manipulability"),
    "velocity+obst": dict(cost="velocity", rho=0.5, potential="obstacles", obstacles=[[2.5, 3.0, 0.6], [5.0, 2.0, 0.4]]),
    "kinetic+obst": dict(cost="kinetic", rho=2.0, potential="obstacles", obstacles=[[2.5, 3.0, 0.6]]),
}


def _problem(arm: Arm, task: CircleTask, **cost: object) -> Problem:
    head = np.pi / 4 if arm.n == 3 else [0.6, -0.3]
    return Problem.create(arm, task, start_configuration(arm, task, head), **cost)  # type: ignore[arg-type]


def _oracle(problem: Problem, mu: float | np.ndarray) -> np.ndarray:
    return _reference.reference_shoot(
        problem.theta0,
        problem.theta_dot0(mu),
        problem.arm.lengths,
        problem.arm.masses,
        problem.task.radius,
        problem.kinetic,
        spec=problem.cost_spec,
    )


def _mus(problem: Problem, k: int) -> np.ndarray:
    m = 0.6 * problem.manipulability
    if problem.n_mu == 1:
        return np.linspace(-m, m, k)[:, None]
    return np.array([[-m, 0.3 * m], [0.0, 0.0], [0.5 * m, -0.4 * m]])


@pytest.mark.parametrize("name", list(COSTS3))
def test_kernel_matches_the_oracle_three_links(name: str) -> None:
    problem = _problem(ARM3, TASK3, **COSTS3[name])
    mus = _mus(problem, 5)
    shots = shoot_many(problem, mus)
    assert np.all(shots.status == STATUS_OK), shots.failed
    for i, mu in enumerate(mus):
        ref = _oracle(problem, mu)
        n = problem.arm.n
        assert np.abs(shots.theta1[i] - ref[:n]).max() < THETA_TOL
        assert shots.r[i] == pytest.approx(ref[2 * n], rel=1e-8, abs=1e-10)


@pytest.mark.parametrize("name", ["weighted-diag", "velocity+manip", "kinetic+manip", "velocity+obst", "kinetic+obst"])
def test_kernel_matches_the_oracle_four_links(name: str) -> None:
    cost = dict(COSTS3[name])
    if "weights" in cost:
        cost["weights"] = [1.0, 2.0, 0.5, 1.5]
    if "obstacles" in cost:
        cost["obstacles"] = [[2.0, 2.5, 0.5]]
    problem = _problem(ARM4, TASK4, **cost)
    mus = _mus(problem, 3)
    shots = shoot_many(problem, mus)
    assert np.all(shots.status == STATUS_OK), shots.failed
    for i, mu in enumerate(mus):
        ref = _oracle(problem, mu)
        assert np.abs(shots.theta1[i] - ref[: problem.arm.n]).max() < THETA_TOL


@pytest.mark.parametrize("potential", ["manipulability", "obstacles"])
@pytest.mark.parametrize("arm", [ARM3, ARM4], ids=["3", "4"])
def test_analytic_gradient_matches_the_complex_step(arm: Arm, potential: str) -> None:
    obstacles = [[2.0, 2.0, 0.5], [4.0, -1.0, 0.7], [1.0, 0.5, 0.3]] if potential == "obstacles" else ()
    spec = _cost.CostSpec.create(
        "velocity", n=arm.n, reach=float(arm.lengths.sum()), rho=1.0, potential=potential, obstacles=obstacles
    )
    cp = spec.kernel_parameters()
    rng = np.random.default_rng(3)
    for _ in range(40):
        theta = rng.uniform(-2.0, 2.0, arm.n)
        g, grad = _kernel.potential_terms(theta, arm.lengths, cp)
        assert g == pytest.approx(float(np.real(_reference.potential_value(theta, arm.lengths, spec))), rel=1e-12, abs=1e-14)
        np.testing.assert_allclose(grad, _reference.potential_gradient(theta, arm.lengths, spec), rtol=1e-9, atol=1e-11)


def test_manipulability_is_the_square_root_of_det_jjt() -> None:
    theta = np.array([0.3, -0.7, 1.1])
    spec = _cost.CostSpec.create("velocity", n=3, reach=7.5, rho=1.0, potential="manipulability")
    g, _ = _kernel.potential_terms(theta, ARM3.lengths, spec.kernel_parameters())
    J = ARM3.jacobian(theta)
    assert g == pytest.approx(np.sqrt(np.linalg.det(J @ J.T)), rel=1e-13)
    assert g == pytest.approx(ARM3.manipulability(theta), rel=1e-12)


def test_obstacle_potential_is_the_penalty_of_the_segment_clearance() -> None:
    """A single link along x; a disc above its middle: φ(d) with d the exact clearance."""
    arm = Arm.create([2.0, 1.0, 1.0])
    theta = np.zeros(3)  # all links along +x, from 0 to 4
    s = _cost.OBSTACLE_RANGE * 4.0
    for height, radius in [(0.5, 0.2), (0.3, 0.25), (1.0, 0.9)]:
        spec = _cost.CostSpec.create(
            "velocity", n=3, reach=4.0, rho=1.0, potential="obstacles", obstacles=[[1.0, height, radius]]
        )
        g, _ = _kernel.potential_terms(theta, arm.lengths, spec.kernel_parameters())
        d = height - radius  # link 1 passes under the centre; links 2, 3 are farther than 1 + radius
        others = sum(max(0.0, 1 - (np.hypot(x - 1.0, height) - radius) / s) ** 5 for x in (2.0, 3.0))
        assert g == pytest.approx((1 - d / s) ** 5 + others, rel=1e-12)
    far = _cost.CostSpec.create("velocity", n=3, reach=4.0, rho=1.0, potential="obstacles", obstacles=[[1.0, 5.0, 0.5]])
    assert _kernel.potential_terms(theta, arm.lengths, far.kernel_parameters())[0] == 0.0


def test_weighted_identity_equals_velocity() -> None:
    a = _problem(ARM3, TASK3)
    b = _problem(ARM3, TASK3, cost="weighted", weights=[1.0, 1.0, 1.0])
    c = _problem(ARM3, TASK3, cost="weighted", weight_matrix=np.eye(3).ravel())
    mus = np.linspace(-10, 10, 9)
    sa, sb, sc = (shoot_many(p, mus) for p in (a, b, c))
    np.testing.assert_allclose(sb.theta1, sa.theta1, rtol=0, atol=1e-10)
    np.testing.assert_allclose(sc.theta1, sa.theta1, rtol=0, atol=1e-10)
    np.testing.assert_allclose(sb.r, sa.r, rtol=1e-10)


@pytest.mark.parametrize("kind", ["velocity", "kinetic", "weighted"])
def test_rho_zero_changes_nothing(kind: str) -> None:
    weights = [1.0, 2.0, 0.5] if kind == "weighted" else None
    plain = _problem(ARM3, TASK3, cost=kind, weights=weights)
    zero = _problem(ARM3, TASK3, cost=kind, weights=weights, rho=0.0, potential="manipulability")
    mus = np.linspace(-8, 8, 7)
    a, b = shoot_many(plain, mus), shoot_many(zero, mus)
    np.testing.assert_array_equal(a.theta1, b.theta1)
    np.testing.assert_array_equal(a.r, b.r)


def test_bad_cost_input_is_refused() -> None:
    th = start_configuration(ARM3, TASK3, np.pi / 4)
    cases = [
        (dict(cost="weighted"), "either weights"),
        (dict(cost="weighted", weights=[1, 2]), "need 3 weights"),
        (dict(cost="weighted", weights=[1, -2, 1]), "positive"),
        (dict(cost="weighted", weight_matrix=[1, 2, 3, 4]), "needs 9 numbers"),
        (dict(cost="weighted", weight_matrix=[1, 2, 0, 0, 1, 0, 0, 0, 1]), "not symmetric"),
        (dict(cost="weighted", weight_matrix=[1, 2, 0, 2, 1, 0, 0, 0, 1]), "not positive definite"),
        (dict(cost="velocity", weights=[1, 1, 1]), "weights are for the weighted cost"),
        (dict(cost="velocity", rho=1.0), "needs a potential"),
        (dict(cost="velocity", rho=1.0, potential="obstacles"), "at least one obstacle"),
        (dict(cost="velocity", rho=1.0, potential="obstacles", obstacles=[[1, 1, -0.5]]), "radius must be positive"),
        (dict(cost="velocity", potential="bogus"), "potential must be one of"),
    ]
    for kwargs, message in cases:
        with pytest.raises(RedundancyError, match=message):
            Problem.create(ARM3, TASK3, th, **kwargs)  # type: ignore[arg-type]


def _cost_of_path(problem: Problem, theta: np.ndarray, theta_dot: np.ndarray, t: np.ndarray) -> float:
    spec = problem.cost_spec
    p = np.empty(len(t))
    for i, (q, v) in enumerate(zip(theta, theta_dot, strict=True)):
        M = problem.metric(q)
        g = float(np.real(_reference.potential_value(q, problem.arm.lengths, spec))) if spec.has_potential else 0.0
        p[i] = 0.5 * v @ M @ v + spec.rho * g
    return float(simpson(p, x=t))


@pytest.mark.parametrize("name", ["velocity", "weighted-full", "velocity+manip", "kinetic+manip", "velocity+obst", "kinetic"])
def test_r_is_stationary_under_null_space_perturbations_with_fixed_ends(name: str) -> None:
    """θ_ε(t) = θ*(t) + ε η(t), η ∈ null J(θ*) with η(t₀) = η(t₁) = 0, then projected back
    onto the task f(θ) = x(t): r(ε) − r(0) = O(ε²) (ratio at ε and ε/2 near 4)."""
    cost = {"velocity": dict(cost="velocity"), "kinetic": dict(cost="kinetic")}.get(name) or COSTS3[name]
    problem = _problem(ARM3, TASK3, **cost)
    sol = search(problem, 0.0, tol=1e-11, max_iter=100)
    assert sol.shot.solution.ok
    t, theta, _, _ = trajectory(problem, sol.mu_f, samples=4001)
    arm, task = problem.arm, problem.task

    def path(eps: float) -> tuple[np.ndarray, np.ndarray]:
        out = np.empty_like(theta)
        for i, (ti, q) in enumerate(zip(t, theta, strict=True)):
            z = arm.null_basis(q)[:, 0]
            qe = q + eps * np.sin(np.pi * ti) ** 2 * z
            for _ in range(8):  # back onto f(θ) = x(t) (minimum-norm Newton)
                qe = qe - np.linalg.pinv(arm.jacobian(qe)) @ (arm.tip(qe) - task.position(ti))
            out[i] = qe
        dt = t[1] - t[0]
        vel = np.gradient(out, dt, axis=0, edge_order=2)
        return out, vel

    base_theta, base_vel = path(0.0)
    r0 = _cost_of_path(problem, base_theta, base_vel, t)
    diffs = []
    for eps in (2e-2, 1e-2):
        th_e, v_e = path(eps)
        diffs.append(_cost_of_path(problem, th_e, v_e, t) - r0)
    assert r0 == pytest.approx(sol.shot.solution.r, abs=1e-4)  # the difference quotient's error on θ̇
    ratio = diffs[0] / diffs[1]
    assert 3.5 < ratio < 4.5, f"r changes as ε^{np.log2(abs(ratio)):.2f}, not ε²"


def _clearance(problem: Problem, mu: np.ndarray, disc: tuple[float, float, float]) -> float:
    """Smallest distance from any link point to the disc's centre, minus its radius, over one period."""
    _, theta, _, _ = trajectory(problem, mu, samples=1001)
    s = np.linspace(0.0, 1.0, 101)
    worst = np.inf
    for q in theta:
        pts = problem.arm.joint_positions(q)
        for a_, b_ in itertools.pairwise(pts):
            seg = a_[None, :] + s[:, None] * (b_ - a_)[None, :]
            worst = min(worst, float(np.min(np.hypot(seg[:, 0] - disc[0], seg[:, 1] - disc[1]))) - disc[2])
    return worst


AVOIDABLE_DISC = (2.845, 0.95, 0.12)
"""A small disc that solution A's elbow (joint one) sweeps through near t = 0.45 on Task 1, clear of
the start; an arm that keeps θ₁ a few degrees higher there misses it."""


def test_large_rho_keeps_the_links_outside_the_obstacle() -> None:
    """Large ρ with an obstacle: the cheapest periodic solution of the catalog (μ in [−M_m, M_m],
    the fixed start of Task 1) keeps every link point outside a disc that solution A passes through."""
    disc = AVOIDABLE_DISC
    plain = _problem(ARM3, TASK3)
    a = search(plain, 0.0, tol=1e-10, max_iter=100)
    assert a.shot.solution.ok
    assert _clearance(plain, a.mu_f, disc) < 0.0  # the plain solution hits the disc
    assert np.min(np.hypot(*(ARM3.joint_positions(plain.theta0)[:, None, :] - np.array(disc[:2])).T)) > disc[2]
    guarded = _problem(ARM3, TASK3, rho=50.0, potential="obstacles", obstacles=[disc])
    found = catalog(guarded)
    assert found.solutions
    cheapest = min(found.solutions, key=lambda sol: sol.solution.r)
    assert _clearance(guarded, cheapest.solution.mu, disc) > 0.0


def test_a_disc_on_the_path_joint_one_must_take_cannot_be_avoided() -> None:
    """Why no ρ keeps the arm of Task 1's start (θ₁ = π/4) off the disc (3, 1, 0.3): joint one lies
    inside it for θ₁ in about [13.7°, 23.1°] whatever the other joints do, and at t = 1/2 (tip at
    (7, 0)) every configuration with θ₁ above that band meets it too, so θ₁(t), continuous from 45°
    (and confined to |θ₁| < 76° by the reach), must cross the band: every path of the task from
    that start enters the disc."""
    c, radius = np.array([3.0, 1.0]), 0.3
    l1, l2, l3 = ARM3.lengths
    s = np.linspace(0.0, 1.0, 401)[:, None]

    def clearance(points: np.ndarray) -> float:
        return min(float(np.min(np.hypot(*(a + s * (b - a) - c).T))) for a, b in itertools.pairwise(points)) - radius

    band = np.radians(np.linspace(13.8, 23.0, 93))
    assert all(np.hypot(l1 * np.cos(t) - c[0], l1 * np.sin(t) - c[1]) < radius for t in band)
    tip = TASK3.position(0.5)
    assert np.allclose(tip, [7.0, 0.0])
    reachable = []
    for t1 in np.radians(np.linspace(13.8, 40.0, 525)):
        j1 = l1 * np.array([np.cos(t1), np.sin(t1)])
        d = float(np.linalg.norm(tip - j1))
        if d > l2 + l3:
            continue
        reachable.append(t1)
        base = np.arctan2(tip[1] - j1[1], tip[0] - j1[0])
        off = np.arccos((l2**2 + d**2 - l3**2) / (2 * l2 * d))
        for j2 in (j1 + l2 * np.array([np.cos(base + sg * off), np.sin(base + sg * off)]) for sg in (1.0, -1.0)):
            assert clearance(np.array([[0.0, 0.0], j1, j2, tip])) < 0.0
    assert np.degrees(max(reachable)) < 26.0  # beyond, the tip at (7, 0) is out of reach
    assert ARM3.joint_positions(start_configuration(ARM3, TASK3, np.pi / 4))[1, 1] > c[1] + radius


def test_shot_cost_parts_add_up() -> None:
    problem = _problem(ARM3, TASK3, rho=0.5, potential="obstacles", obstacles=[[2.5, 3.0, 0.6]])
    shot = shoot(problem, 1.0)
    from redundancy_lab.core import cost_parts

    motion, potential = cost_parts(problem, 1.0)
    assert motion + potential == pytest.approx(shot.solution.r, rel=1e-9)
    assert potential > 0.0
