"""Every homotopy class, every task (issue 7, items 1–3).

For every class the catalog lists, on Task 1 from both paper starts and both costs,
R = 1.5/C = 5.5 (both costs: with kinetic energy class −1's branch has two folds, passed
on the way), links (2, 2, 2) with R = 0.8/C = 4, and R = 1/C = 6.4 (close to the
workspace edge: thirteen classes), the class is followed once round the start fiber
(complete, closes, class kept at every point) and ``optimize_start`` returns its truly
periodic optimum: θ and θ̇ periodic to 1e-8, every local minimum of r(s) listed with
the lowest first, and periodic over 5 periods to 1e-8 — or, for an unstable solution,
to what its Floquet multiplier allows (see ``test_optimum_is_periodic_over_5_periods``).
The optima come from ``optimize_classes`` (every class of a task from one joint scan), which
tests/test_optimum_classes.py shows equal to ``optimize_start`` class by class.

Every task here is a circle centred on the x-axis, so the problem is symmetric under
θ → −θ with time reversed: classes ±K have equal r* and mirror-image optima.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.core import (
    Arm,
    CircleTask,
    PeriodicOptimum,
    Problem,
    catalog,
    optimize_classes,
    optimize_start,
    shoot_many,
    start_configuration,
)

TASKS = {
    "task1-AB-velocity": ((3.0, 2.5, 2.0), 1.0, 6.0, math.pi / 4, "velocity", range(-2, 3)),
    "task1-AB-kinetic": ((3.0, 2.5, 2.0), 1.0, 6.0, math.pi / 4, "kinetic", range(-2, 4)),
    "task1-CD-velocity": ((3.0, 2.5, 2.0), 1.0, 6.0, -0.15 * math.pi, "velocity", range(-1, 2)),
    "task1-CD-kinetic": ((3.0, 2.5, 2.0), 1.0, 6.0, -0.15 * math.pi, "kinetic", range(-2, 3)),
    "R1.5-C5.5": ((3.0, 2.5, 2.0), 1.5, 5.5, math.pi / 4, "velocity", range(-2, 3)),
    "R1.5-C5.5-kinetic": ((3.0, 2.5, 2.0), 1.5, 5.5, math.pi / 4, "kinetic", range(-3, 4)),
    "links222": ((2.0, 2.0, 2.0), 0.8, 4.0, math.pi / 4, "velocity", range(0, 1)),
    "edge-C6.4": ((3.0, 2.5, 2.0), 1.0, 6.4, math.pi / 4, "velocity", range(-6, 7)),
}
"""name → (links, R, C, θ₁ of the start (elbow up), cost, the classes the catalog lists there)."""

SLOW = {"task1-AB-kinetic", "task1-CD-kinetic", "R1.5-C5.5-kinetic", "edge-C6.4"}

_problems: dict[str, Problem] = {}
_catalogs: dict[str, object] = {}
_optima: dict[tuple[str, int], PeriodicOptimum] = {}


def _problem(name: str) -> Problem:
    if name not in _problems:
        links, radius, center, theta1, cost, _ = TASKS[name]
        arm = Arm.create(links)
        task = CircleTask.create(radius, center)
        _problems[name] = Problem.create(arm, task, start_configuration(arm, task, theta1), cost=cost)
    return _problems[name]


def _catalog(name: str):
    if name not in _catalogs:
        _catalogs[name] = catalog(_problem(name))
    return _catalogs[name]


def _classes(name: str) -> list[int]:
    return list(TASKS[name][5])


def _optimum(name: str, klass: int) -> PeriodicOptimum:
    # every class of the task at once, from one joint scan (equal to optimize_start class by class:
    # tests/test_optimum_classes.py); optimize_start itself for a class outside the listing
    if (name, klass) not in _optima:
        if klass in _classes(name):
            every = optimize_classes(_problem(name), _classes(name), listing=_catalog(name))
            _optima.update({(name, k): result for k, result in every.items()})
        else:
            _optima[name, klass] = optimize_start(_problem(name), klass, listing=_catalog(name))
    return _optima[name, klass]


def _cases() -> list:
    cases = []
    for name, spec in TASKS.items():
        classes = list(spec[5])
        marks = [pytest.mark.slow] if name in SLOW else []
        cases += [pytest.param(name, k, id=f"{name}-K{k:+d}", marks=marks) for k in classes]
    return cases


@pytest.mark.parametrize("name", [pytest.param(n, marks=[pytest.mark.slow] if n in SLOW else []) for n in TASKS])
def test_catalog_classes(name: str) -> None:
    listing = _catalog(name)
    found = sorted({s.solution.homotopy_class.value for s in listing.solutions})
    assert None not in found
    assert found == list(TASKS[name][5])
    assert not listing.warnings
    # every catalogued E holds with its error bar: compared with the kernel at the tightest tolerance
    tight = shoot_many(_problem(name).with_integrator_tol(1e-13), np.array([s.solution.mu for s in listing.solutions]))
    for sol, E_true, r_true in zip(listing.solutions, tight.E, tight.r, strict=True):
        assert sol.solution.E < 1e-10
        assert abs(E_true - sol.solution.E) <= sol.E_error
        assert abs(r_true - sol.solution.r) <= sol.r_error


@pytest.mark.parametrize(("name", "klass"), _cases())
def test_class_goes_round_and_its_optimum_is_periodic(name: str, klass: int) -> None:
    result = _optimum(name, klass)
    scan = result.continuation
    # the continuation once round the start fiber, closing on itself, class kept at every point
    assert scan.complete and scan.failure is None
    assert scan.closes is True
    assert scan.s[-1] - scan.s[0] == pytest.approx(2 * math.pi)
    assert {p.solution.homotopy_class.value for p in scan.points} == {klass}
    # the truly periodic optimum of the class
    star = result.optimum.point
    assert result.homotopy_class.value == klass
    assert star.solution.E < 1e-8 and star.solution.E + star.E_error < 1e-8
    assert star.solution.velocity_mismatch < 1e-8 and star.solution.velocity_mismatch + star.velocity_error < 1e-8
    # every local minimum, lowest first; the optimum is the lowest (mirror-image ties allowed)
    r = [m.point.solution.r for m in result.minima]
    assert r == sorted(r)
    assert star.solution.r <= r[0] * (1 + 1e-9)
    for m in result.minima:
        assert m.curvature > 0
        assert m.point.solution.velocity_mismatch < 1e-8
        assert abs(m.s_brent - m.point.s) < 1e-5  # the parabola through values of r alone agrees
    # the scan's r never dips below the lowest minimum
    assert scan.r.min() >= star.solution.r - 1e-9 * (1 + star.solution.r)


@pytest.mark.parametrize(("name", "klass"), _cases())
def test_optimum_is_periodic_over_5_periods(name: str, klass: int) -> None:
    result = _optimum(name, klass)
    worst = max(result.closure_error_5, float(result.velocity_closure_errors[-1]))
    growth = float(np.abs(result.multipliers[0]))
    assert growth >= 1.0  # a periodic orbit of this Hamiltonian-like flow: a multiplier ≥ 1
    if worst >= 1e-8:
        # Unstable: each period's integration error (≈ 1e-10, the estimated true error even at τ = 1e-13)
        # grows ×|λ_max| per period (λ_max ≈ 4–17 here), so 1e-8 after 5 periods is out of float64's
        # reach. The closure must be of the size λ_max explains; closure_floor is an order-of-magnitude
        # model (a complex pair of multipliers and the monodromy's non-normality add transient growth:
        # class −6 at C = 6.4 grows ×12, ×7, ×6, ×5 over periods 1→5 with |λ_max| = 3.9), hence the 10.
        assert growth > 2.0
        assert worst <= 10.0 * result.closure_floor
        assert max(result.closure_errors[0], result.velocity_closure_errors[0]) < 1e-10  # the first period: solved to the floor


@pytest.mark.parametrize("name", [pytest.param(n, marks=[pytest.mark.slow] if n in SLOW else []) for n in TASKS])
def test_mirror_classes_have_equal_cost_and_mirrored_optima(name: str) -> None:
    classes = _classes(name)
    pairs = [k for k in classes if k > 0 and -k in classes]
    for k in pairs:
        a, b = _optimum(name, k), _optimum(name, -k)
        assert a.optimum.point.solution.r == pytest.approx(b.optimum.point.solution.r, rel=1e-9)
        mirrored = [m for m in b.minima if np.allclose(m.point.solution.theta0, -a.optimum.point.solution.theta0, atol=1e-7)]
        assert mirrored, f"no minimum of class {-k} mirrors the optimum of class {k}"
        assert mirrored[0].point.solution.mu[0] == pytest.approx(-a.optimum.point.solution.mu[0], abs=1e-7)
