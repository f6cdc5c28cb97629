"""The catalog for redundancy above one (n ≥ 4): a box of μ ∈ Rⁿ⁻², grid seeds, Levenberg–Marquardt."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from redundancy_lab.app.cli import main
from redundancy_lab.core import (
    Arm,
    CatalogND,
    CircleTask,
    Problem,
    RedundancyError,
    catalog,
    catalog_nd,
    search,
    shoot_many,
    start_configuration,
)
from redundancy_lab.core._homotopy import CLOSED_TOLERANCE
from redundancy_lab.core._reference import reference_shoot


def _problem(links, theta1, *, cost="velocity", elbow="up", radius=1.0, center=6.0) -> Problem:
    arm = Arm.create(list(links))
    task = CircleTask.create(radius, center)
    return Problem.create(arm, task, start_configuration(arm, task, np.array(theta1), elbow=elbow), cost=cost)


@pytest.fixture(scope="module")
def four_link() -> Problem:
    """l = (3, 2.5, 2, 1) on Task 1 (R = 1, C = 6), θ₁, θ₂ = 0.5, −0.5, elbow up, velocity cost."""
    return _problem((3.0, 2.5, 2.0, 1.0), (0.5, -0.5))


@pytest.fixture(scope="module")
def listing(four_link: Problem) -> CatalogND:
    return catalog(four_link)


def test_catalog_dispatches_to_the_box_search_for_four_links(four_link: Problem, listing: CatalogND) -> None:
    assert isinstance(listing, CatalogND)
    M = four_link.manipulability
    np.testing.assert_allclose(listing.box, [[-M, M], [-M, M]])
    assert listing.seeds == listing.samples**2 == listing.mu.shape[0]
    np.testing.assert_allclose(listing.spacing, 2 * M / (listing.samples - 1))
    assert listing.solutions, listing.missed
    assert all(s.solution.homotopy_class.value is None and s.solution.homotopy_class.reason for s in listing.solutions)
    assert "spacing" in listing.missed and str(listing.outcomes.stalled) in listing.missed
    o = listing.outcomes
    assert o.converged + o.outside + o.stalled + o.left_box + o.failed + o.max_iter == listing.promising
    assert sum(s.seeds for s in listing.solutions) == o.converged


def test_every_listed_solution_is_periodic_distinct_in_the_box_and_ranked_by_r(four_link: Problem, listing) -> None:
    mus = np.array([s.solution.mu for s in listing.solutions])
    assert mus.shape == (len(listing.solutions), 2)
    again = shoot_many(four_link, mus)  # independent re-shot of every μ_f
    assert np.all(again.ok)
    assert np.all(again.E < CLOSED_TOLERANCE)
    warned = [w for w in listing.warnings if "reaches only" in w]
    assert np.sum(again.E >= 1e-10) <= len(warned)  # every root above the tolerance is named in a warning
    np.testing.assert_allclose(again.r, [s.solution.r for s in listing.solutions], rtol=1e-9)
    assert all(a.solution.r <= b.solution.r for a, b in itertools.pairwise(listing.solutions))
    lo, hi = listing.box[:, 0], listing.box[:, 1]
    assert np.all((mus >= lo - 1e-9) & (mus <= hi + 1e-9))
    for a, b in itertools.combinations(mus, 2):
        assert np.abs(a - b).max() > 1e-4 * (1 + np.abs(a).max())
    # the cheapest closes under the independent solve_ivp integrator as well
    best = listing.solutions[0]
    y1 = reference_shoot(
        four_link.theta0,
        four_link.theta_dot0(best.solution.mu),
        four_link.arm.lengths,
        four_link.arm.masses,
        four_link.task.radius,
        four_link.kinetic,
    )
    assert np.abs(y1[:4] - four_link.theta0).sum() < 1e-7
    assert y1[-1] == pytest.approx(best.solution.r, rel=1e-7)


def test_solutions_found_by_search_from_random_starts_are_in_the_catalog(four_link: Problem, listing) -> None:
    """The "could have been missed" check: μ_f of searches from random μ₀ in the box.

    Measured on this problem (50 random μ₀): the paper's iteration closed 8 cycles in the
    box, all catalogued; Gauss–Newton (25 iterations) closed 30, two of them (r ≈ 257 and
    314) not catalogued: a miss rate of 1/15, all among the expensive solutions.
    """
    rng = np.random.default_rng(7)
    M = four_link.manipulability
    known = np.array([s.solution.mu for s in listing.solutions])
    found: list[float] = []
    missed = 0
    for _ in range(16):
        result = search(four_link, rng.uniform(-M, M, 2), method="paper", max_iter=150)
        if not result.converged or np.any(np.abs(result.mu_f) > M):
            continue
        found.append(result.shot.solution.r)
        missed += not np.any(np.abs(known - result.mu_f).max(axis=1) < 1e-6 * (1 + np.abs(result.mu_f).max()))
    assert len(found) >= 2
    assert missed <= len(found) // 10
    # no search found a cycle cheaper than the catalog's cheapest
    assert listing.solutions[0].solution.r <= min(found) * (1 + 1e-9)


def test_the_issues_case_solve_stalls_at_r_144_while_a_cheap_periodic_solution_exists(capsys) -> None:
    """l = (2, 2, 2, 2), Task 1, θ₁, θ₂ = 0.4, π/4 (elbow down), kinetic energy: the paper's
    search stops at r ≈ 144.1 (uphill, formerly called a trap) and the catalog lists a
    periodic solution costing about a quarter of that."""
    argv = ["solve", "--links", "2,2,2,2", "--theta1", "0.4,0.7853981633974483", "--elbow", "down", "--cost", "kinetic"]
    assert main([*argv, "--json"]) == 1  # a failed search exits 1, in --json mode too
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "stalled" and out["stall_kind"] == "uphill"
    assert out["r"] == pytest.approx(144.1, abs=0.05)
    known = out["cheaper_known"]
    assert known is not None and known["r"] < out["r"] / 3
    problem = _problem((2.0, 2.0, 2.0, 2.0), (0.4, np.pi / 4), cost="kinetic", elbow="down")
    shot = shoot_many(problem, np.array([known["mu_f"]]))
    assert shot.E[0] < CLOSED_TOLERANCE and shot.r[0] == pytest.approx(known["r"], rel=1e-9)
    assert out["catalog_check"]["ran"] and out["catalog_check"]["solutions"] >= 1


def test_solve_names_a_cheaper_periodic_solution_after_a_converged_search(capsys, listing) -> None:
    """Gauss–Newton from μ₀ = 0 closes the cycle at r ≈ 127.6; the catalog's cheapest has r ≈ 3.34."""
    assert main(["solve", "--links", "3,2.5,2,1", "--theta1", "0.5,-0.5", "--method", "newton"]) == 0
    text = capsys.readouterr().out
    assert "a cheaper periodic solution is known" in text
    assert f"{listing.solutions[0].solution.r:.6g}" in text
    assert main(["solve", "--links", "3,2.5,2,1", "--theta1", "0.5,-0.5", "--method", "newton", "--no-catalog"]) == 0
    assert "cheaper" not in capsys.readouterr().out


def test_catalog_cli_for_four_links(capsys) -> None:
    assert main(["catalog", "--links", "3,2.5,2,1", "--theta1", "0.5,-0.5", "--samples", "11", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["samples"] == 11 and out["seeds"] == 121 and len(out["spacing"]) == 2
    assert all(len(s["mu_f"]) == 2 and s["E"] < CLOSED_TOLERANCE for s in out["solutions"])
    assert "missed" in out and out["traps"] is None


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"samples": 2}, "at least 3 samples"),
        ({"mu_min": 1.0, "mu_max": -1.0}, "mu_min < mu_max"),
        ({"mu_min": [0.0, 1.0, 2.0]}, "1 or 2 values"),
        ({"tol": 0.0}, "positive"),
    ],
)
def test_bad_input_is_a_clear_error(four_link: Problem, kwargs, message) -> None:
    with pytest.raises(RedundancyError, match=message):
        catalog_nd(four_link, **kwargs)


def test_three_links_are_refused_by_the_box_search(problem_ab) -> None:
    with pytest.raises(RedundancyError, match="n ≥ 4"):
        catalog_nd(problem_ab)
