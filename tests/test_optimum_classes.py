"""Every class's periodic optimum from one joint scan (issue 7, item 6): the same answers as class by class.

:func:`scan_classes` runs the correctors of all classes in lockstep at each start of the
scan (one compiled call per round); the kernel's lanes are independent, so each class's
path must equal ``continue_class``'s bit for bit, and so must every optimum.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from redundancy_lab.core import Problem, RedundancyError, catalog, continue_class, optimize_classes, scan_classes
from redundancy_lab.core._optimum import SCAN_STEPS, SEARCH_TOL, optimize_start


def _classes(listing) -> list[int]:
    return list(listing.classes)


def _same_record(p, q, path: str = "") -> None:
    """Field by field (into nested records such as a point's PeriodicSolution and HomotopyClass), NaN equal to NaN."""
    for field in dataclasses.fields(p):
        x, y = getattr(p, field.name), getattr(q, field.name)
        if dataclasses.is_dataclass(x):
            _same_record(x, y, f"{path}{field.name}.")
        elif x is None or isinstance(x, str):
            assert x == y, (path + field.name, x, y)
        else:
            assert np.array_equal(x, y, equal_nan=True), (path + field.name, x, y)


def _same_path(a, b) -> None:
    assert len(a.points) == len(b.points)
    for p, q in zip(a.points, b.points, strict=True):
        _same_record(p, q)
    assert (a.complete, a.closes, a.failure, a.shots, a.s_range) == (b.complete, b.closes, b.failure, b.shots, b.s_range)


@pytest.mark.parametrize("which", ["problem_ab", "problem_cd_kinetic"])
def test_joint_scan_equals_each_class_followed_alone(which: str, request: pytest.FixtureRequest) -> None:
    if which == "problem_cd_kinetic":
        cd = request.getfixturevalue("problem_cd")
        problem = Problem.create(cd.arm, cd.task, cd.theta0, cost="kinetic")
    else:
        problem = request.getfixturevalue(which)
    listing = catalog(problem)
    classes = _classes(listing)
    assert len(classes) >= 3
    joint = scan_classes(problem, classes, listing=listing)
    assert list(joint) == classes
    for k in classes:
        alone = continue_class(problem, klass=k, steps=SCAN_STEPS, tol=SEARCH_TOL, listing=listing)
        _same_path(joint[k], alone)
        assert joint[k].complete and joint[k].closes


def test_a_step_too_long_for_the_lockstep_is_left_to_continue_class(problem_ab: Problem) -> None:
    # three steps round the fiber: some class's step of 2π/3 fails, so that class is followed alone (halving)
    listing = catalog(problem_ab)
    classes = [-2, 1, 2]
    joint = scan_classes(problem_ab, classes, steps=3, listing=listing)
    halved = 0
    for k in classes:
        alone = continue_class(problem_ab, klass=k, steps=3, tol=SEARCH_TOL, listing=listing)
        halved += len(alone.points) > 4
        _same_path(joint[k], alone)
    assert halved >= 1  # measured: classes +1 and +2 halve, −2 does not


def test_optimize_classes_equals_optimize_start(problem_ab: Problem) -> None:
    listing = catalog(problem_ab)
    every = optimize_classes(problem_ab, listing=listing)
    assert list(every) == _classes(listing)
    for k, joint in every.items():
        alone = optimize_start(problem_ab, k, listing=listing)
        assert joint.homotopy_class.value == alone.homotopy_class.value == k
        assert [m.point.solution.r for m in joint.minima] == [m.point.solution.r for m in alone.minima]
        assert [m.point.s for m in joint.minima] == [m.point.s for m in alone.minima]
        assert joint.optimum.point.solution.r == alone.optimum.point.solution.r
        np.testing.assert_array_equal(joint.optimum.point.solution.theta0, alone.optimum.point.solution.theta0)
        np.testing.assert_array_equal(joint.closure_errors, alone.closure_errors)
        np.testing.assert_array_equal(joint.return_map, alone.return_map)
        assert joint.given.solution.r == alone.given.solution.r
    # mirror classes: equal r* (θ → −θ with time reversed)
    assert every[1].optimum.point.solution.r == pytest.approx(every[-1].optimum.point.solution.r, rel=1e-9)
    assert every[2].optimum.point.solution.r == pytest.approx(every[-2].optimum.point.solution.r, rel=1e-9)


def test_bad_classes_are_refused(problem_ab: Problem) -> None:
    listing = catalog(problem_ab)
    with pytest.raises(RedundancyError, match="each class once"):
        scan_classes(problem_ab, [0, 0], listing=listing)
    with pytest.raises(RedundancyError, match="integers"):
        scan_classes(problem_ab, [0.5], listing=listing)
    with pytest.raises(RedundancyError, match="no periodic solution of class 40"):
        optimize_classes(problem_ab, [0, 40], listing=listing)
