"""Every bad input gets one exception type with a message that says what is wrong."""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.core import Arm, CircleTask, Problem, RedundancyError, search, shoot_many, start_configuration, sweep


@pytest.mark.parametrize(
    ("lengths", "masses", "match"),
    [
        ([3.0, 2.5], None, "at least 3 links"),
        ([3.0, -2.5, 2.0], None, "positive"),
        ([3.0, 0.0, 2.0], None, "positive"),
        ([3.0, math.nan, 2.0], None, "finite"),
        ([3.0, 2.5, 2.0], [1.0, 0.0, 1.0], "masses must be positive"),
        ([3.0, 2.5, 2.0], [1.0, 1.0], "3 masses"),
        (["a", 2.5, 2.0], None, "cannot read"),
    ],
)
def test_bad_arm(lengths, masses, match) -> None:
    with pytest.raises(RedundancyError, match=match):
        Arm.create(lengths, masses)


@pytest.mark.parametrize(
    ("radius", "center", "match"), [(0.0, 6.0, "positive"), (-1.0, 6.0, "positive"), (math.inf, 6.0, "finite")]
)
def test_bad_task(radius, center, match) -> None:
    with pytest.raises(RedundancyError, match=match):
        CircleTask.create(radius, center)


def test_circle_leaving_the_workspace_says_when(arm) -> None:
    task = CircleTask.create(1.0, 7.0)  # reaches 8 > 7.5
    with pytest.raises(RedundancyError, match=r"leaves the workspace.*t = 0\.\d+") as info:
        Problem.create(arm, task, [0.0, 0.0, 0.0])
    # |x(t)|² = R² + C² − 2RC cos 2πt = 7.5² at the reported t
    t = float(str(info.value).split("t = ")[1].split()[0])
    assert math.hypot(*task.position(t)) == pytest.approx(7.5, abs=5e-3)


def test_start_off_the_start_point_says_by_how_much(arm, task1) -> None:
    with pytest.raises(RedundancyError, match=r"6\.89e-05 away from the start point"):
        Problem.create(arm, task1, [-0.47124, 1.7875, -1.8734])


def test_unreachable_start_from_theta1(arm, task1) -> None:
    with pytest.raises(RedundancyError, match="cannot reach the start point"):
        start_configuration(arm, task1, math.pi)


def test_singular_start(arm) -> None:
    """θ = (0, 0, π) puts all links on one line (tip at 3 + 2.5 − 2 = 3.5): J loses rank."""
    task = CircleTask.create(1.0, 4.5)
    with pytest.raises(RedundancyError, match="singular"):
        Problem.create(arm, task, [0.0, 0.0, math.pi])


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_numbers(problem_ab, value) -> None:
    with pytest.raises(RedundancyError, match="finite"):
        search(problem_ab, value)
    with pytest.raises(RedundancyError, match="finite"):
        Problem.create(problem_ab.arm, problem_ab.task, [value, 0.0, 0.0])
    with pytest.raises(RedundancyError, match="finite"):
        shoot_many(problem_ab, [0.0, value])


@pytest.mark.parametrize("sigma", [0.0, 1.0, -0.5, 1.5, math.nan])
def test_sigma_outside_the_open_unit_interval(problem_ab, sigma) -> None:
    with pytest.raises(RedundancyError, match=r"σ must lie in \(0, 1\)"):
        search(problem_ab, 0.0, sigma=sigma)


@pytest.mark.parametrize("samples", [1, 0, -3])
def test_sweep_needs_two_samples(problem_ab, samples) -> None:
    with pytest.raises(RedundancyError, match="at least 2 samples"):
        sweep(problem_ab, samples=samples)


def test_empty_or_reversed_sweep_range(problem_ab) -> None:
    with pytest.raises(RedundancyError, match="mu_min < mu_max"):
        sweep(problem_ab, samples=5, mu_min=1.0, mu_max=-1.0)


def test_wrong_dimensions(problem_ab) -> None:
    with pytest.raises(RedundancyError, match="needs 1 values"):
        search(problem_ab, [0.0, 1.0])
    with pytest.raises(RedundancyError, match="3 angles"):
        Problem.create(problem_ab.arm, problem_ab.task, [0.1, 0.2])


def test_a_mu_that_blows_up_the_ode_is_marked_not_raised(problem_ab) -> None:
    shots = shoot_many(problem_ab, np.array([0.0, 1e5, -0.0345]))
    assert shots.status[0] == 0 and shots.status[2] == 0
    assert shots.status[1] != 0
    assert np.isnan(shots.E[1]) and shots.failed[1] is not None
    assert np.isfinite(shots.E[[0, 2]]).all()
