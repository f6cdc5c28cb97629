"""The catalog of all periodic solutions (core._catalog)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from redundancy_lab.core import Problem, search
from redundancy_lab.core._catalog import Catalog, catalog
from redundancy_lab.core._errors import STATUS_SINGULAR
from redundancy_lab.core._homotopy import homotopy_class
from redundancy_lab.core._shoot import Shots, shoot_many


@pytest.fixture(scope="module")
def catalog_ab(problem_ab: Problem) -> Catalog:
    """The catalog of the A/B start over [−M_m, M_m]."""
    return catalog(problem_ab)


@pytest.fixture(scope="module")
def catalog_cd(problem_cd: Problem) -> Catalog:
    """The catalog of the C/D start over [−M_m, M_m]."""
    return catalog(problem_cd)


def _paper_mu_f(problem: Problem, mu0: float) -> float:
    result = search(problem, mu0, sigma=0.5, tol=1e-10, max_iter=400)
    assert result.converged, result.message
    return float(result.mu_f[0])


def _one(cat: Catalog, mu: float) -> object:
    near = [s for s in cat.solutions if abs(s.solution.mu[0] - mu) < 1e-7]
    assert len(near) == 1, (mu, [s.solution.mu[0] for s in cat.solutions])
    return near[0]


def test_recovers_a_and_b_and_the_classes_of_fig2(problem_ab: Problem, catalog_ab: Catalog) -> None:
    a = _one(catalog_ab, _paper_mu_f(problem_ab, 0.0))
    b = _one(catalog_ab, _paper_mu_f(problem_ab, 5.0))
    assert round(a.solution.mu[0], 4) == -0.0345 and round(b.solution.mu[0], 5) == 4.88272
    assert a.solution.homotopy_class.value == 0 and b.solution.homotopy_class.value == -1
    classes = [s.solution.homotopy_class.value for s in catalog_ab.solutions]
    assert classes == [2, 1, 0, -1, -2]  # one solution per class, μ and class in opposite order
    near_105 = [s for s in catalog_ab.solutions if 10.0 < abs(s.solution.mu[0]) < 11.0]
    assert sorted(s.solution.homotopy_class.value for s in near_105) == [-2, 2]  # Fig. 2's solutions near μ = ±10.5
    assert not catalog_ab.gaps and not catalog_ab.warnings


def test_recovers_c_and_d(problem_cd: Problem, catalog_cd: Catalog) -> None:
    c = _one(catalog_cd, _paper_mu_f(problem_cd, 0.0))
    d = _one(catalog_cd, _paper_mu_f(problem_cd, -6.0))
    assert c.solution.homotopy_class.value == 0 and d.solution.homotopy_class.value == 1
    assert [s.solution.homotopy_class.value for s in catalog_cd.solutions] == [1, 0, -1]


def test_every_solution_is_closed_and_labelled(catalog_ab: Catalog, catalog_cd: Catalog) -> None:
    for cat in (catalog_ab, catalog_cd):
        for s in cat.solutions:
            assert s.solution.E < 1e-10
            assert s.level == s.solution.homotopy_class.value
            assert abs(s.solution.homotopy_class.winding - s.solution.homotopy_class.value) < 1e-7
            assert s.solution.velocity_mismatch > 1e-3  # θ̇(t₁) ≠ θ̇(t₀) although θ(t₁) = θ(t₀) (section 3 claims otherwise)
            assert s.solution.min_singular_value > 0.5
            assert s.solution.mu.shape == (1,) and np.array_equal(s.solution.theta0, cat.start)
        assert np.all(np.isfinite(cat.lifted))
        assert cat.classes == tuple(sorted(s.solution.homotopy_class.value for s in cat.solutions))


def test_complete_against_a_fine_grid(problem_ab: Problem, catalog_ab: Catalog) -> None:
    """Independent cross-check: every near-zero local minimum of E on a fine grid, polished by Gauss–Newton."""
    lo, hi = catalog_ab.mu_range
    mus = np.linspace(lo, hi, 6001)
    E = shoot_many(problem_ab, mus).E
    minima = np.flatnonzero((E[1:-1] < E[:-2]) & (E[1:-1] < E[2:]) & (E[1:-1] < 0.2)) + 1
    roots = []
    for i in minima:
        result = search(problem_ab, mus[i], method="newton", tol=1e-10, max_iter=50)
        if result.shot.solution.E < 1e-8 and lo <= result.mu_f[0] <= hi:
            roots.append(float(result.mu_f[0]))
    roots = sorted(set(np.round(roots, 7)))
    assert roots == pytest.approx([s.solution.mu[0] for s in catalog_ab.solutions], abs=2e-7)


def test_a_coarse_grid_finds_the_same_solutions(problem_ab: Problem, catalog_ab: Catalog) -> None:
    coarse = catalog(problem_ab, samples=9)  # 4 μ apart: the bisection and the lifted quantity do the work
    assert [s.solution.mu[0] for s in coarse.solutions] == pytest.approx(
        [s.solution.mu[0] for s in catalog_ab.solutions], abs=1e-8
    )


def test_traps_are_where_zte_vanishes_with_e_nonzero(problem_ab: Problem, catalog_ab: Catalog) -> None:
    assert catalog_ab.traps
    mus = np.array([t.mu for t in catalog_ab.traps])
    shots = shoot_many(problem_ab, mus)
    g = shots.e @ problem_ab.Z[:, 0]
    assert np.max(np.abs(g)) < 1e-8 * np.max(np.linalg.norm(shots.e, axis=1))
    assert np.all(shots.E > 1e-3)
    # between neighbouring solutions the end point goes once round the fiber: one trap each
    sol = [s.solution.mu[0] for s in catalog_ab.solutions]
    for left, right in itertools.pairwise(sol):
        assert sum(left < m < right for m in mus) >= 1


def test_kinetic_cost(problem_ab_kinetic: Problem) -> None:
    cat = catalog(problem_ab_kinetic)
    zero = cat.by_class(0)
    assert len(zero) == 1 and zero[0].solution.mu[0] == pytest.approx(0.00971, abs=5e-6)
    assert homotopy_class(problem_ab_kinetic, zero[0].solution.mu[0]).value == 0
    assert all(s.solution.E < 1e-10 for s in cat.solutions)


def test_failed_samples_split_the_range(problem_ab: Problem, catalog_ab: Catalog, monkeypatch: pytest.MonkeyPatch) -> None:
    """Pretend the arm hits a singularity for μ ∈ [4, 6]: the gap is reported, the rest still catalogued."""

    def failing(problem: Problem, mus: object) -> Shots:
        shots = shoot_many(problem, mus)
        bad = (shots.mu[:, 0] >= 4.0) & (shots.mu[:, 0] <= 6.0)
        for name in ("theta1", "theta_dot1", "e"):
            getattr(shots, name)[bad] = np.nan
        for name in ("E", "r", "velocity_mismatch"):
            getattr(shots, name)[bad] = np.nan
        shots.status[bad] = STATUS_SINGULAR
        return shots

    monkeypatch.setattr("redundancy_lab.core._catalog.shoot_many", failing)
    cat = catalog(problem_ab)
    assert len(cat.gaps) == 1
    lo, hi = cat.gaps[0].mu_range
    assert 3.99 < lo <= 4.0 and 6.0 <= hi < 6.01
    assert "singular" in cat.gaps[0].reason
    assert [s.solution.homotopy_class.value for s in cat.solutions] == [2, 1, 0, -2]  # B (in the gap) is missing, nothing else


def test_a_second_catalog_finds_the_same_solutions(problem_ab: Problem, catalog_ab: Catalog) -> None:
    # its speed is measured by tests/benchmarks/bench_catalog_nd.py, not here
    cat = catalog(problem_ab)
    assert cat.elapsed_s > 0
    again = [(s.solution.homotopy_class.value, s.solution.mu[0]) for s in cat.solutions]
    first = [(s.solution.homotopy_class.value, s.solution.mu[0]) for s in catalog_ab.solutions]
    assert [k for k, _ in again] == [k for k, _ in first]
    np.testing.assert_allclose([m for _, m in again], [m for _, m in first], rtol=0, atol=1e-9)
