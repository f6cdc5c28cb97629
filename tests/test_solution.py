"""One record of a solution from μ: every result holds a PeriodicSolution, and a Shot is one row of Shots."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from redundancy_lab.app.dashboard._model import Found
from redundancy_lab.core import (
    CatalogSolution,
    ContinuationPoint,
    FiberPoint,
    HomotopyClass,
    LiftEnd,
    PeriodicSolution,
    Problem,
    Shot,
    Shots,
    SolutionND,
    TrackPoint,
    catalog,
    continue_class,
    lift,
    shoot,
    shoot_many,
)
from redundancy_lab.core._optimum import periodic_at
from redundancy_lab.core._preview import preview_shots

RECORDS = (Shot, CatalogSolution, SolutionND, ContinuationPoint, LiftEnd, FiberPoint, TrackPoint, Found)
"""Every record of one solution (the dashboard's too)."""
SOLUTION_FIELDS = ({f.name for f in dataclasses.fields(PeriodicSolution)} - {"status"}) | {"mu_f", "class_reason", "winding"}
"""Names a record would repeat if it kept its own copy of μ, E, r, … or of the class (a lift end's ``status`` is its
search's outcome, not the integrator's)."""


@pytest.mark.parametrize("record", RECORDS, ids=lambda r: r.__name__)
def test_every_record_holds_one_solution_and_repeats_none_of_its_fields(record: type) -> None:
    fields = {f.name: f for f in dataclasses.fields(record)}
    assert fields["solution"].type in ("PeriodicSolution", PeriodicSolution)
    assert not (set(fields) - {"solution"}) & SOLUTION_FIELDS, sorted(set(fields) & SOLUTION_FIELDS)


def _same(a: object, b: object) -> None:
    for field in dataclasses.fields(a):  # type: ignore[arg-type]
        x, y = getattr(a, field.name), getattr(b, field.name)
        if dataclasses.is_dataclass(x):
            _same(x, y)
        elif x is None or isinstance(x, (str, int)):
            assert x == y, field.name
        else:
            np.testing.assert_array_equal(x, y, err_msg=field.name)


def test_a_shot_is_its_row_of_the_batch(problem_ab: Problem) -> None:
    batch = shoot_many(problem_ab, np.array([[0.3], [5.0], [-1.0]]))
    one = shoot(problem_ab, 5.0)
    _same(one, batch.row(1, problem_ab))
    sol = one.solution
    assert sol.mu.shape == (1,) and sol.mu[0] == 5.0
    np.testing.assert_array_equal(sol.theta0, problem_ab.theta0)
    assert sol.ok and sol.reason is None and sol.homotopy_class is None  # a shot's class is not computed
    assert (sol.E, sol.r, sol.velocity_mismatch) == (batch.E[1], batch.r[1], batch.velocity_mismatch[1])
    part = batch.rows(slice(1, 3))
    assert isinstance(part, Shots) and len(part) == 2
    for f in dataclasses.fields(Shots):
        np.testing.assert_array_equal(getattr(part, f.name), getattr(batch, f.name)[1:3])


def test_the_preview_builds_its_shots_the_same_way(problem_ab: Problem) -> None:
    mus = np.array([[0.0], [4.9]])
    kernel, preview = shoot_many(problem_ab, mus), preview_shots(problem_ab, mus)
    np.testing.assert_allclose(preview.E, np.abs(preview.theta1 - problem_ab.theta0).sum(axis=1), rtol=0, atol=0)
    np.testing.assert_allclose(preview.theta1, kernel.theta1, atol=1e-6)
    np.testing.assert_allclose(preview.velocity_mismatch, kernel.velocity_mismatch, atol=1e-5)


def test_the_records_of_task_1_carry_mu_as_an_array_and_their_class(problem_ab: Problem, theta0_cd: np.ndarray) -> None:
    found = catalog(problem_ab, mu_min=-1.0, mu_max=1.0).solutions
    assert len(found) == 1  # solution A
    a = found[0].solution
    assert a.mu.shape == (1,) and isinstance(a.homotopy_class, HomotopyClass) and a.homotopy_class.value == 0
    path = continue_class(problem_ab, mu0=float(a.mu[0]), steps=2, turns=0.02)
    for p in path.points:
        assert p.solution.mu.shape == (1,) and p.solution.homotopy_class is not None and p.solution.homotopy_class.value == 0
        assert p.solution.theta0.shape == (3,)
    assert path.mu_f[0] == pytest.approx(a.mu[0], abs=1e-9)
    ends = lift(problem_ab, 0.0, theta0_cd, continuation_steps=0)
    for end in (ends.source, ends.target):
        assert end.solution.mu.shape == (1,) and end.solution.homotopy_class is not None
    np.testing.assert_array_equal(ends.target.solution.theta0, theta0_cd)
    point = periodic_at(problem_ab, path.points[0].s, a.mu)
    assert point is not None and point.solution.mu.shape == (1,)
    assert point.solution.r == pytest.approx(a.r, rel=1e-9)
