"""Homotopy classes of periodic solutions (core._homotopy)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.core import Arm, CircleTask, Problem, search, start_configuration
from redundancy_lab.core._homotopy import (
    class_support,
    homotopy_class,
    lifted_turns,
    open_winding,
    swept_turns,
)
from redundancy_lab.core._search import SearchResult


@pytest.fixture(scope="module")
def solutions(problem_ab: Problem, problem_cd: Problem) -> dict[str, tuple[Problem, SearchResult]]:
    """The paper's A, B (μ₀ = 0, 5) and C, D (μ₀ = 0, −6), by the paper's iteration (eqs. 21–22)."""
    runs = {"A": (problem_ab, 0.0), "B": (problem_ab, 5.0), "C": (problem_cd, 0.0), "D": (problem_cd, -6.0)}
    out = {}
    for name, (problem, mu0) in runs.items():
        result = search(problem, mu0, sigma=0.5, tol=1e-10, max_iter=400)
        assert result.shot.solution.E < 1e-8, (name, result.message)
        out[name] = (problem, result)
    return out


def test_paper_mu_f_recomputed(solutions: dict[str, tuple[Problem, SearchResult]]) -> None:
    # the printed digits (D comes out −6.47615, printed −6.4765: README, Conventions)
    printed = {"A": (-0.0345, 4), "B": (4.88272, 5), "C": (-0.004345, 6), "D": (-6.4761, 4)}
    for name, (value, digits) in printed.items():
        assert round(float(solutions[name][1].mu_f[0]), digits) == pytest.approx(value, abs=10.0**-digits), name


def test_class_labels_of_a_b_c_d(solutions: dict[str, tuple[Problem, SearchResult]]) -> None:
    classes = {name: homotopy_class(problem, result.shot) for name, (problem, result) in solutions.items()}
    for hc in classes.values():
        assert hc.ok and hc.reason is None
        assert abs(hc.winding - hc.value) < 1e-7  # an integer to round-off (the gap is of the order of E)
    assert classes["A"].value == 0 and classes["C"].value == 0
    assert classes["B"].value != 0 and classes["D"].value != 0
    assert classes["B"].value == -classes["D"].value
    # with the counter-clockwise convention of Fig. 4: B winds clockwise once, D counter-clockwise
    assert classes["B"].value == -1 and classes["D"].value == 1


def test_invariant_under_refining_the_time_grid(solutions: dict[str, tuple[Problem, SearchResult]]) -> None:
    problem, result = solutions["B"]
    values = [homotopy_class(problem, result.mu_f, samples=n) for n in (17, 129, 1025, 8193)]
    assert {v.value for v in values} == {-1}
    assert max(v.winding for v in values) - min(v.winding for v in values) < 1e-9


def test_sampler_refines_a_coarse_grid(
    solutions: dict[str, tuple[Problem, SearchResult]], monkeypatch: pytest.MonkeyPatch
) -> None:
    problem, result = solutions["B"]
    monkeypatch.setattr("redundancy_lab.core._homotopy.MAX_INCREMENT", 0.01)  # demand < 0.01 rad between samples
    fine = homotopy_class(problem, result.mu_f, samples=17)
    assert fine.samples > 600 and fine.value == -1


def test_sign_convention_counter_clockwise_positive() -> None:
    t = np.linspace(0.0, 1.0, 101)
    ccw = np.stack([np.zeros_like(t), np.sin(2 * math.pi * t), np.cos(2 * math.pi * t)], axis=1)  # θ₃ = cos, θ₂ = sin
    assert swept_turns(ccw, (0.0, 0.0))[0] == pytest.approx(1.0)
    assert swept_turns(ccw[::-1], (0.0, 0.0))[0] == pytest.approx(-1.0)
    shifted = ccw + np.array([0.0, 2 * math.pi, -2 * math.pi])
    assert swept_turns(shifted, (2 * math.pi, -2 * math.pi))[0] == pytest.approx(1.0)


def test_open_path_is_not_given_a_class(problem_ab: Problem) -> None:
    hc = homotopy_class(problem_ab, 2.0)
    assert hc.value is None and "does not close" in (hc.reason or "")
    assert math.isfinite(hc.winding) and hc.E > 1e-3


def test_lifted_quantity_is_the_class_at_solutions_and_continuous(
    solutions: dict[str, tuple[Problem, SearchResult]], problem_ab: Problem
) -> None:
    for problem, result in solutions.values():
        lifted = lifted_turns(problem, result.mu_f)
        assert lifted.turns == pytest.approx(homotopy_class(problem, result.shot).value, abs=1e-7)
        assert abs(lifted.residual) < 1e-9
    mus = np.linspace(-1.0, 6.0, 41)
    values = np.array([lifted_turns(problem_ab, m).turns for m in mus])
    assert np.max(np.abs(np.diff(values))) < 0.2  # no jumps of ±1 where δ wraps through ±π
    assert values[0] > 0 > values[-1]  # from above class 0 (near A) to below class −1 (B)


def test_kinetic_cost_class(problem_ab_kinetic: Problem) -> None:
    result = search(problem_ab_kinetic, 0.0, tol=1e-10, max_iter=400)
    assert result.mu_f[0] == pytest.approx(0.00971, abs=5e-6)
    assert homotopy_class(problem_ab_kinetic, result.shot).value == 0


def test_undefined_cases_return_none_with_reason(arm: Arm) -> None:
    near_base = CircleTask.create(0.5, 2.75)  # |x(t)| ∈ [2.25, 3.25]: below the critical value 3.5
    problem = Problem.create(arm, near_base, start_configuration(arm, near_base, 0.3))
    assert "critical value" in (class_support(problem) or "")
    hc = homotopy_class(problem, 0.0)
    assert hc.value is None and "encircle" in (hc.reason or "")

    four = Arm.create([3.0, 2.5, 2.0, 1.0])
    task = CircleTask.create(1.0, 6.0)
    problem4 = Problem.create(four, task, start_configuration(four, task, [0.5, -0.2]))
    hc4 = homotopy_class(problem4, [0.0, 0.0])
    assert hc4.value is None and "3 links" in (hc4.reason or "")


def test_winding_of_the_solution_loop_stays_off_the_hole(solutions: dict[str, tuple[Problem, SearchResult]]) -> None:
    for problem, result in solutions.values():
        w = open_winding(problem, result.mu_f)
        radius = np.hypot(w.theta[:, 1] - w.center[0], w.theta[:, 2] - w.center[1])
        assert radius.min() > 0.1  # the stretched configuration is never approached
