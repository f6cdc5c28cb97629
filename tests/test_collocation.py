"""optimize_start against an independent method: periodic Fourier collocation with CasADi + IPOPT (issue 7 item 5).

For every homotopy class the catalog lists on Task 1 (A/B start), both costs, ``optimize_start``'s
optimum is re-solved by :mod:`tests.collocation` (no shooting, no fiber, no
Euler–Lagrange equations: min Σp/N over θ at N nodes, tip on the circle at every node, θ(0) free,
periodic by construction), seeded from the trajectory (core's ``trajectory``) of the class's
periodic solution from the start 0.05 along the fiber from optimize_start's θ₀*, so IPOPT has to
move θ(0) to the optimum itself.

Discretisation error: N is raised along 64, 96, 128, 192, 256, 384, 512 (the same seed at each N)
until r and θ₀ change by less than 10% of the tolerances checked (1e-9 in r, 1e-7 in θ₀); the
comparison uses that N. Class 0 (velocity) needs N = 96 (N = 32 is off by 7.5e-9 in θ₀, N = 48
agrees with N = 128 to 2e-12); faster motions need more: kinetic class −2 (r* = 296) changes r by
3e-6 from N = 128 to 192, kinetic +3 (r* = 661.9) by 8e-8 from 256 to 384. A class whose motion the
largest N cannot resolve fails the test (with its r(N) history), never compared with a loosened tolerance.
Then, seeded from the class's solution at the *given* start instead (θ(t₀) of solution A,
where θ̇ does not close), IPOPT must find one of optimize_start's listed minima by itself.

Measured: every class is compared, velocity −2…+2 and kinetic −2…+3. |Δr*|, |Δθ₀*| (N): velocity 0:
1.8e-13, 7e-12 (96); ±1: 1.4e-12 / 3.1e-12, 1.2e-13 / 1.1e-13 (128); ±2: 1.7e-12 / 4.3e-13, 1.8e-11
(256); kinetic 0: 2.7e-11, 2.4e-11 (96); ±1: 3.0e-12 / 1.6e-12, 5.1e-11 (96); ±2: 3.4e-10 / 3.1e-10,
1.8e-10 (256); +3: 4.7e-11, 1.0e-13 (512). The two slow classes (±2 kinetic, +3) set the test's time.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("casadi", reason="casadi is a test dependency: pip install -e .[test]")

from redundancy_lab.core import Problem, RedundancyError, catalog, optimize_start
from redundancy_lab.core._optimum import periodic_at
from tests.collocation import Unresolved, cached_collocation, refined, seed_from

R_TOL = 1e-8
"""|r_collocation − r*| allowed."""
THETA_TOL = 1e-6
"""max |θ₀,collocation − θ₀*| allowed."""
REFINE = 0.1
"""N is raised until r and θ₀ change by less than this fraction of the tolerances (the discretisation error)."""
SEED_OFFSET = 0.05
"""The seed's start is the class's solution at s* + this (fiber coordinate), not at the optimum itself."""
MUST_COMPARE = {"velocity": {-2, -1, 0, 1, 2}, "kinetic": {-2, -1, 0, 1, 2, 3}}
"""The classes the catalog lists at Task 1's A/B start: every one must be compared."""


def catalog_classes(problem: Problem) -> list[int]:
    return list(catalog(problem).classes)


@pytest.mark.slow
@pytest.mark.timeout(1200)
@pytest.mark.parametrize("fixture", ["problem_ab", "problem_ab_kinetic"])
def test_collocation_agrees_with_optimize_start_for_every_class(request: pytest.FixtureRequest, fixture: str) -> None:
    problem: Problem = request.getfixturevalue(fixture)
    classes = catalog_classes(problem)
    assert 0 in classes
    compared: dict[int, tuple[int, float, float]] = {}
    skipped: dict[int, str] = {}
    unresolved: dict[int, str] = {}
    for klass in classes:
        try:
            result = optimize_start(problem, klass)
        except RedundancyError as exc:  # a class optimize_start cannot do yet (issue 7 item 2)
            skipped[klass] = str(exc)
            continue
        star, given = result.optimum.point, result.given
        # seeded from the class's periodic solution a little way along the fiber from optimize_start's optimum
        # (so IPOPT has to move θ(0) itself), N raised until the discretisation error is far below the tolerances
        near = periodic_at(problem, star.s + SEED_OFFSET, star.solution.mu)
        assert near is not None, f"class {klass}: no periodic solution at s* + {SEED_OFFSET}"
        at_near = problem.with_start(near.solution.theta0)
        try:
            ref = refined(
                problem,
                lambda nodes, at=at_near, mu=near.solution.mu: seed_from(at, mu, nodes),
                r_tol=REFINE * R_TOL,
                theta_tol=REFINE * THETA_TOL,
            )
        except Unresolved as exc:  # too fast a motion for N ≤ 256: said, not hidden
            unresolved[klass] = str(exc)
            warnings.warn(f"{problem.cost} class {klass} (r* = {star.solution.r:.6g}) not checked: {exc}", stacklevel=1)
            continue
        got = ref.result
        assert got.constraint_violation < 1e-10 and got.derivative_mismatch < 1e-9  # IPOPT constr_viol_tol = 1e-11
        dr = abs(got.r - star.solution.r)
        dtheta = float(np.abs(got.theta0 - star.solution.theta0).max())
        assert dr < R_TOL, f"class {klass}: r = {got.r!r} by collocation (N = {ref.nodes}), {star.solution.r!r} by optimize_start"
        assert dtheta < THETA_TOL, f"class {klass}: θ₀ = {got.theta0} by collocation, {star.solution.theta0} by optimize_start"
        # seeded at the given start instead (θ̇ not periodic there), IPOPT must find one of the listed minima itself
        start = problem.with_start(given.solution.theta0)
        free = cached_collocation(problem, ref.nodes).solve(seed_from(start, given.solution.mu, ref.nodes))
        assert free.success, f"class {klass}: IPOPT {free.status} from the given start"
        nearest = min(result.minima, key=lambda m: float(np.abs(m.point.solution.theta0 - free.theta0).max()))
        assert abs(free.r - nearest.point.solution.r) < R_TOL
        assert np.abs(free.theta0 - nearest.point.solution.theta0).max() < THETA_TOL
        compared[klass] = (ref.nodes, dr, dtheta)
    assert set(classes) == MUST_COMPARE[problem.cost]
    assert not skipped, f"optimize_start failed for {skipped}"
    assert not unresolved, f"the collocation did not resolve {unresolved}"
    assert compared.keys() == set(classes)


def test_fourier_collocation_is_periodic_and_exact_on_trigonometric_data() -> None:
    from tests.collocation import fourier_differentiation

    for nodes in (15, 16):
        t = np.arange(nodes) / nodes
        D = fourier_differentiation(nodes)
        f = np.sin(2 * np.pi * t) + 0.3 * np.cos(6 * np.pi * t)
        df = 2 * np.pi * np.cos(2 * np.pi * t) - 0.3 * 6 * np.pi * np.sin(6 * np.pi * t)
        np.testing.assert_allclose(f @ D, df, atol=1e-12)
        np.testing.assert_allclose(np.ones(nodes) @ D, 0.0, atol=1e-12)


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_the_obstacle_minimiser_at_large_rho_avoids_the_disc() -> None:
    """The fixed-start collocation (θ(0) = Task 1's start, ρ = 50, the disc of
    ``tests/test_cost.py::AVOIDABLE_DISC``), seeded with solution A itself, which passes through the
    disc, converges to a path that keeps every link point outside it: the catalog's cheapest solution.

    Its r is at least the catalog's (the smooth periodic paths are a subset of the paths shooting
    minimises over, which close θ but not θ̇) and within 5e-3 of it: measured 2.2e-3 at N = 128,
    1.7e-3 at N = 256, the kink of θ̇ at t₀ that a Fourier interpolant resolves only slowly."""
    import itertools

    from redundancy_lab.core import Arm, CircleTask, _cost, search, start_configuration
    from tests.collocation import PeriodicCollocation
    from tests.test_cost import AVOIDABLE_DISC

    arm, task = Arm.create([3.0, 2.5, 2.0]), CircleTask.create(1.0, 6.0)
    theta0 = start_configuration(arm, task, np.pi / 4)
    plain = Problem.create(arm, task, theta0)
    a = search(plain, 0.0, tol=1e-10, max_iter=100)
    guarded = Problem.create(arm, task, theta0, rho=50.0, potential="obstacles", obstacles=[AVOIDABLE_DISC])
    cheapest = min(catalog(guarded).solutions, key=lambda sol: sol.solution.r)
    nodes = 128
    nlp = PeriodicCollocation(
        arm.lengths, arm.masses, task.radius, task.center, cost="velocity", nodes=nodes, rho=50.0,
        obstacles=np.array([AVOIDABLE_DISC]), obstacle_range=_cost.OBSTACLE_RANGE * float(arm.lengths.sum()), start=theta0,
    )  # fmt: skip
    result = nlp.solve(seed_from(plain, a.mu_f, nodes))
    assert result.success, result.status
    assert np.abs(result.theta0 - theta0).max() < 1e-9
    s = np.linspace(0.0, 1.0, 101)[:, None]
    cx, cy, radius = AVOIDABLE_DISC
    clearance = min(
        float(np.min(np.hypot(*(p + s * (q - p) - np.array([cx, cy])).T))) - radius
        for theta in result.theta
        for p, q in itertools.pairwise(arm.joint_positions(theta))
    )
    assert clearance > 0.1
    assert cheapest.solution.r - 1e-9 <= result.r < cheapest.solution.r + 5e-3
