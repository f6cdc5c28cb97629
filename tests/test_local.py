"""The local resolved-rate scheme of eq. (18) against the global solution (issue 3).

Measured on Task 1 from the A/B start (θ₁ = π/4): with y = 0 the pseudoinverse drifts
0.0119 rad in the first cycle and a little more each cycle (0.0653 after 5, 0.149 after
10; it settles near 3.48 after about 50 cycles, on the other elbow branch), because
eq. (18) has no term that brings θ back. The global solution closes to the kernel's
round-off, and re-planned every cycle its drift stays below 1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest

from redundancy_lab.core import (
    Arm,
    CircleTask,
    Problem,
    RedundancyError,
    fiber_coordinate,
    local_limit_cycle,
    start_configuration,
)
from redundancy_lab.core._fiber import fiber_coordinates, fiber_points
from redundancy_lab.core._local import (
    criterion_gradient,
    global_cycles,
    local_scheme,
    manipulability_gradient,
    manipulability_gradient_closed_form,
    manipulability_measure,
)
from redundancy_lab.core._local_cycle import _ReturnMap
from tests.conftest import PAPER_LINKS

CYCLES = 5


@pytest.fixture(scope="module")
def pseudoinverse_run(problem_ab: Problem):
    """y = 0 for 5 cycles."""
    return local_scheme(problem_ab, CYCLES, samples_per_cycle=2)


def test_pseudoinverse_drifts_and_the_drift_grows(pseudoinverse_run) -> None:
    drift = pseudoinverse_run.drift
    assert drift[0] == pytest.approx(0.01187, abs=2e-5)
    assert drift[-1] == pytest.approx(0.06532, abs=2e-5)
    # the arm walks along the start fiber in one direction: the drift grows every cycle
    assert np.all(np.diff(drift) > 0.01)


def test_local_scheme_is_integrated_accurately(problem_ab: Problem, pseudoinverse_run) -> None:
    # no task feedback in eq. (18): the tip error is the integration error alone
    assert max(c.tip_error for c in pseudoinverse_run.cycles) < 1e-11
    coarse = local_scheme(problem_ab, 2, rtol=1e-10, samples_per_cycle=2)
    assert np.abs(coarse.drift - pseudoinverse_run.drift[:2]).max() < 1e-9
    assert coarse.cycles[0].cost_velocity == pytest.approx(pseudoinverse_run.cycles[0].cost_velocity, rel=1e-9)


def test_local_costs_are_above_the_global_ones(problem_ab: Problem, pseudoinverse_run) -> None:
    glob = global_cycles(problem_ab, 2)
    assert glob.r == pytest.approx(2.633963, abs=1e-6)
    # the quadrature of the other cost (Simpson on 2001 samples) agrees with the README's Conventions (≈37.09)
    assert glob.cost_kinetic == pytest.approx(37.0929, abs=1e-3)
    assert pseudoinverse_run.cycles[0].cost_velocity > glob.cost_velocity


@pytest.mark.parametrize("fixture", ["problem_ab", "problem_ab_kinetic"])
def test_global_solution_drift_is_its_closure_error(request: pytest.FixtureRequest, fixture: str) -> None:
    problem = request.getfixturevalue(fixture)
    glob = global_cycles(problem, CYCLES)
    assert glob.E < 1e-9
    per_cycle = np.diff(np.concatenate([[0.0], glob.drift]))
    assert np.all(np.abs(per_cycle) <= 1e-7)
    assert glob.drift[-1] <= 1e-7
    # θ̇(t₁) ≠ θ̇(t₀), so integrating on without a restart leaves the cycle
    assert glob.velocity_mismatch > 0.1
    assert glob.drift_continued[0] < 1e-9
    assert glob.drift_continued[1] > 0.1


def test_fixed_mu_restart_amplifies_the_closure_error(problem_ab: Problem) -> None:
    glob = global_cycles(problem_ab, 8)
    ratio = glob.drift_fixed_mu[-1] / glob.drift_fixed_mu[-2]
    assert 1.3 < ratio < 2.2  # measured ≈ 1.72 per cycle: the return map at fixed μ_f is unstable
    assert glob.drift_fixed_mu[-1] < 1e-8


def test_manipulability_gradient_is_exact_and_raises_w(problem_ab: Problem) -> None:
    lengths = problem_ab.arm.lengths
    theta = problem_ab.theta0
    assert float(np.real(manipulability_measure(theta, lengths))) == pytest.approx(problem_ab.manipulability, rel=1e-12)
    grad = manipulability_gradient(theta, lengths)
    h = 1e-6

    def w(th: np.ndarray) -> float:
        return float(np.real(manipulability_measure(th, lengths)))

    fd = np.array([(w(theta + h * e) - w(theta - h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(grad, fd, rtol=1e-7, atol=1e-8)
    grad_h = criterion_gradient("manipulability")(theta, lengths)
    Z = problem_ab.Z[:, 0]
    step = -(Z * (Z @ grad_h))  # −α(I − J⁺J)∇H with α = 1
    assert step @ grad > 0.0  # the null-space motion raises w


def test_gradient_variants_differ_from_the_pseudoinverse(problem_ab: Problem, pseudoinverse_run) -> None:
    manip = local_scheme(problem_ab, 2, gradient="manipulability", gain=1.0, samples_per_cycle=2)
    assert abs(manip.drift[0] - pseudoinverse_run.drift[0]) > 0.1  # measured 0.431 against 0.0119
    assert manip.cycles[0].min_manipulability > pseudoinverse_run.cycles[0].min_manipulability
    home = local_scheme(problem_ab, 2, gradient="home", gain=1.0, samples_per_cycle=2)
    assert np.all(home.drift < 0.2 * pseudoinverse_run.drift[:2])  # held near θ_home = θ(t₀): 0.0014, 0.0018
    np.testing.assert_allclose(home.home, problem_ab.theta0)


def test_kinetic_cost_uses_the_inertia_weighted_pseudoinverse(problem_ab: Problem, problem_ab_kinetic: Problem) -> None:
    from redundancy_lab.core._local import _rate, criterion_gradient

    grad_h = criterion_gradient("none")
    plain, M = _rate(0.0, problem_ab.theta0, problem_ab, grad_h, 0.0, False)
    weighted, _ = _rate(0.0, problem_ab.theta0, problem_ab, grad_h, 0.0, True)
    J = problem_ab.arm.jacobian(problem_ab.theta0)
    np.testing.assert_allclose(J @ weighted, J @ plain, atol=1e-12)  # both track ẋ(t₀)
    assert weighted @ M @ weighted < plain @ M @ plain  # J_M⁺ẋ has the least kinetic energy
    assert plain @ plain < weighted @ weighted  # J⁺ẋ the least ‖θ̇‖
    run = local_scheme(problem_ab_kinetic, 1, samples_per_cycle=2)
    assert run.weighted
    # measured: the instantaneous kinetic-energy minimiser walks 3.37 rad along the fiber in one cycle
    assert run.cycles[0].drift == pytest.approx(3.368, abs=2e-3)
    assert run.cycles[0].tip_error < 1e-11


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gradient": "nope"}, "gradient must be one of"),
        ({"gradient": "manipulability", "gain": -1.0}, "gain"),
        ({"gradient": "home", "home": [1.0, 2.0]}, "needs 3 values"),
        ({"gradient": "none", "home": [1.0, 2.0, 3.0]}, "only used by the home"),
        ({"cycles": 0}, "positive integer"),
    ],
)
def test_bad_input(problem_ab: Problem, kwargs: dict, match: str) -> None:
    kwargs = {"cycles": 1, **kwargs}
    cycles = kwargs.pop("cycles")
    with pytest.raises(RedundancyError, match=match):
        local_scheme(problem_ab, cycles, **kwargs)


# --- the limit cycle of eq. (18): a fixed point of the return map on the start fiber (issue 7 item 8) ---


def wrapped(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def brute_force(problem: Problem, gradient: str, *, until: float, max_cycles: int, chunk: int = 50) -> np.ndarray:
    """θ(k t₁), k = 0..K, of eq. (18) iterated until ‖θ(k t₁) − θ((k−1) t₁)‖ (mod 2π) < ``until``; shape (K+1, n)."""
    home = problem.theta0 if gradient == "home" else None
    thetas = [problem.theta0.copy()]
    start = problem
    while len(thetas) <= max_cycles:
        run = local_scheme(start, chunk, gradient=gradient, home=home, samples_per_cycle=2)
        for c in run.cycles:
            thetas.append(c.theta)
            if np.linalg.norm(wrapped(thetas[-1] - thetas[-2])) < until:
                return np.array(thetas)
        start = problem.with_start(thetas[-1])
    return np.array(thetas)


def step_sizes(thetas: np.ndarray) -> np.ndarray:
    return np.linalg.norm(wrapped(np.diff(thetas, axis=0)), axis=1)


def observed_rates(steps: np.ndarray, lo: float = 1e-8, hi: float = 1e-4) -> np.ndarray:
    """Ratios of successive steps while both lie in [lo, hi] (near the cycle, above the integration noise)."""
    keep = (steps[:-1] >= lo) & (steps[:-1] <= hi) & (steps[1:] >= lo) & (steps[1:] <= hi)
    return (steps[1:] / steps[:-1])[keep]


def test_closed_form_manipulability_gradient_matches_the_complex_step() -> None:
    rng = np.random.default_rng(7)
    for n in (3, 4, 5):
        theta, lengths = rng.normal(size=n), rng.uniform(1.0, 3.0, size=n)
        np.testing.assert_allclose(
            manipulability_gradient_closed_form(theta, lengths).real, manipulability_gradient(theta, lengths), atol=1e-12
        )


@pytest.mark.slow
def test_limit_cycle_of_the_pseudoinverse_agrees_with_brute_force(problem_ab: Problem) -> None:
    """y = 0 from A's start: Newton after a march, against about 470 cycles of eq. (18).

    Measured: the scheme walks from s = −0.771 through s = ±π and settles at s* = 2.4874010 (elbow
    down) with multiplier λ = 0.96137 (26 cycles per e-fold); Newton needs 22 one-period integrations.
    """
    cycle = local_limit_cycle(problem_ab)
    assert cycle.method == "march+newton" and cycle.stable
    assert cycle.closure < 1e-11 and cycle.tip_error < 1e-11
    lam = float(cycle.multipliers[0].real)
    assert abs(cycle.multipliers[0].imag) == 0.0 and 0.9 < lam < 0.99
    thetas = brute_force(problem_ab, "none", until=1e-9, max_cycles=800)
    steps = step_sizes(thetas)
    assert steps[-1] < 1e-9  # it did settle
    # a contraction by λ per cycle leaves θ_K at λ/(1−λ) times its last step from the fixed point
    tail = steps[-1] * lam / (1.0 - lam)
    gap = np.abs(wrapped(thetas[-1] - cycle.theta0)).max()
    assert gap < 1.5 * tail + 1e-10
    extrapolated = thetas[-1] + wrapped(thetas[-1] - thetas[-2]) * lam / (1.0 - lam)
    assert np.abs(wrapped(extrapolated - cycle.theta0)).max() < 2e-10
    assert fiber_coordinate(problem_ab.arm, problem_ab.task, thetas[-1]) == pytest.approx(cycle.s, abs=1.5 * tail + 1e-10)
    # the multiplier is the observed rate at which the brute-force drift per cycle shrinks
    rates = observed_rates(steps)
    assert rates.size >= 100
    np.testing.assert_allclose(rates, lam, rtol=1e-4)
    # and the cost of one cycle is the brute force's last cycle's
    last = local_scheme(problem_ab.with_start(thetas[-1]), 1, samples_per_cycle=2)
    assert last.cycles[0].cost_velocity == pytest.approx(cycle.r, abs=1e-7)


@pytest.mark.parametrize(
    ("fixture", "gradient"),
    [("problem_ab", "manipulability"), ("problem_ab", "home"), ("problem_ab_kinetic", "none")],
)
def test_limit_cycle_agrees_with_brute_force(request: pytest.FixtureRequest, fixture: str, gradient: str) -> None:
    """The other criteria (and J_M⁺ for the kinetic energy) settle fast: λ = 0.0328, 0.311 and 0.210."""
    problem = request.getfixturevalue(fixture)
    cycle = local_limit_cycle(problem, gradient=gradient)
    assert cycle.stable and cycle.closure < 1e-11
    thetas = brute_force(problem, gradient, until=1e-11, max_cycles=60)
    steps = step_sizes(thetas)
    assert steps[-1] < 1e-11
    lam = float(cycle.multipliers[0].real)
    np.testing.assert_allclose(wrapped(thetas[-1] - cycle.theta0), 0.0, atol=1e-10 + 2 * steps[-1] / (1 - lam))
    rates = observed_rates(steps)
    assert rates.size >= 2
    np.testing.assert_allclose(rates, lam, rtol=2e-3)
    assert local_scheme(problem.with_start(thetas[-1]), 1, gradient=gradient, home=cycle_home(problem, gradient)).cycles[
        0
    ].cost_kinetic == pytest.approx(cycle.cost_kinetic, abs=1e-8)


def cycle_home(problem: Problem, gradient: str) -> np.ndarray | None:
    return problem.theta0 if gradient == "home" else None


def test_return_map_jacobian_keeps_the_tip_error(problem_ab: Problem) -> None:
    """Φ = DP at the cycle: J(θ*)Φ = J(θ*) (the tip error is conserved), so its eigenvalues are 1, 1 and λ."""
    cycle = local_limit_cycle(problem_ab, gradient="home")
    pmap = _ReturnMap(problem_ab, gradient="home", gain=1.0, home=problem_ab.theta0, weighted=False, rtol=1e-12)
    _, Phi, _, _ = pmap(cycle.theta0, np.eye(3))
    J = problem_ab.arm.jacobian(cycle.theta0)
    np.testing.assert_allclose(J @ Phi, J, atol=1e-9)
    eig = np.sort(np.linalg.eigvals(Phi).real)
    np.testing.assert_allclose(eig, np.sort([1.0, 1.0, cycle.multipliers[0].real]), atol=1e-8)
    # the complex-step derivative against central differences of the map itself
    Z = problem_ab.arm.null_basis(cycle.theta0)[:, 0]
    h = 1e-5
    fd = (pmap(cycle.theta0 + h * Z)[0] - pmap(cycle.theta0 - h * Z)[0]) / (2 * h)
    np.testing.assert_allclose(Phi @ Z, fd, atol=1e-7)


def test_four_links_limit_cycle_agrees_with_brute_force() -> None:
    """n = 4: the fiber is two-dimensional, two multipliers; the map-and-Newton iteration (manipulability, α = 1).

    (With y = 0 this arm needs about 1400 brute-force cycles to settle; the iteration found the same
    cycle, λ = 0.982 and 0.960, in 90 integrations.)
    """
    arm = Arm.create((2.0, 2.0, 2.0, 2.0))
    task = CircleTask.create(1.0, 5.0)
    problem = Problem.create(arm, task, start_configuration(arm, task, [np.pi / 4, -0.5]))
    cycle = local_limit_cycle(problem, gradient="manipulability")
    assert cycle.method == "iterate+newton" and cycle.s is None
    assert cycle.multipliers.shape == (2,) and cycle.stable and cycle.closure < 1e-11
    thetas = brute_force(problem, "manipulability", until=1e-11, max_cycles=60)
    steps = step_sizes(thetas)
    assert steps[-1] < 1e-11
    np.testing.assert_allclose(wrapped(thetas[-1] - cycle.theta0), 0.0, atol=1e-10)
    rates = observed_rates(steps)
    assert rates.size >= 2
    np.testing.assert_allclose(rates, abs(cycle.multipliers[0]), rtol=2e-2)


def test_no_fixed_point_is_reported(problem_ab: Problem, monkeypatch: pytest.MonkeyPatch) -> None:
    """A return map that moves every start 0.3 along the fiber (a rotation) has no fixed point: said so."""
    arm, x0 = problem_ab.arm, problem_ab.task.start_point

    def rotation(self, theta, directions=None):
        s = fiber_coordinates(arm, x0, theta)[0]
        return fiber_points(arm, x0, s + 0.3), None, 0.0, 0.0

    monkeypatch.setattr(_ReturnMap, "__call__", rotation)
    with pytest.raises(RedundancyError, match="no limit cycle here: its return map moves every start"):
        local_limit_cycle(problem_ab)


def test_a_scheme_that_walks_round_is_reported() -> None:
    """R = 1, C = 4: the start fiber has the folded bound active (not a simple curve), and eq. (18) with
    y = 0 walks round it (θ₃ passes π after about 240 cycles and goes on): no cycle, a clear message."""
    arm = Arm.create(PAPER_LINKS)
    task = CircleTask.create(1.0, 4.0)
    problem = Problem.create(arm, task, start_configuration(arm, task, np.pi / 4))
    with pytest.raises(RedundancyError, match="did not settle within 20 cycles"):
        local_limit_cycle(problem, max_cycles=20)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gradient": "nope"}, "gradient must be one of"),
        ({"gain": -1.0, "gradient": "home"}, "gain"),
        ({"home": [1.0, 2.0, 3.0]}, "only used by the home"),
        ({"tol": 0.0}, "tol must be"),
        ({"max_cycles": 0}, "max_cycles"),
    ],
)
def test_limit_cycle_bad_input(problem_ab: Problem, kwargs: dict, match: str) -> None:
    with pytest.raises(RedundancyError, match=match):
        local_limit_cycle(problem_ab, **kwargs)
