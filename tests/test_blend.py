"""Tracking a periodic solution from one task into another along the blend of their Fourier series."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy_lab.core import (
    PAPER,
    CircleTask,
    Problem,
    RedundancyError,
    Task,
    homotopy_class,
    search,
    start_configuration,
    track,
)


def _problem(task: Task) -> Problem:
    arm = PAPER.arm()
    return Problem.create(arm, task, start_configuration(arm, task, PAPER.theta1_ab, elbow="up"))


def test_a_blend_between_two_circles_ends_where_tracking_the_centre_ends() -> None:
    old = _problem(CircleTask.create(1.0, 6.0))
    by_centre = track(old, "center", 5.8, mu0=0.0, method="newton", steps=3)
    by_blend = track(old, "blend", 1.0, mu0=0.0, method="newton", steps=3, into=CircleTask.create(1.0, 5.8))
    assert by_centre.complete and by_blend.complete
    assert by_blend.homotopy_class == by_centre.homotopy_class == 0
    assert by_blend.points[-1].param == 1.0
    assert by_blend.points[-1].solution.mu[0] == pytest.approx(by_centre.points[-1].solution.mu[0], abs=1e-7)


@pytest.mark.parametrize("mu0", [0.0, 4.88])
def test_a_solution_followed_into_an_ellipse_is_a_periodic_solution_of_its_class_there(mu0: float) -> None:
    old = _problem(CircleTask.create(1.0, 6.0))
    ellipse = Task.ellipse(5.5, 0.0, 1.2, 0.6)
    tr = track(old, "blend", 1.0, mu0=mu0, method="newton", steps=3, into=ellipse)
    assert tr.complete and not tr.events
    end = tr.points[-1].solution
    new = Problem.create(old.arm, ellipse, end.theta0)
    assert np.allclose(PAPER.arm().tip(end.theta0), ellipse.start_point, atol=1e-9)  # the start follows the task
    res = search(new, float(end.mu[0]), method="newton")
    assert res.converged and float(res.mu_f[0]) == pytest.approx(end.mu[0], abs=1e-6)
    assert homotopy_class(new, res.shot).value == tr.homotopy_class == end.homotopy_class.value


def test_a_blend_needs_its_target_and_one_time_law() -> None:
    old = _problem(CircleTask.create(1.0, 6.0))
    with pytest.raises(RedundancyError, match="into="):
        track(old, "blend", 1.0)
    with pytest.raises(RedundancyError, match="into="):
        track(old, "radius", 1.1, into=CircleTask.create(1.1, 6.0))
    with pytest.raises(RedundancyError, match="different time laws"):
        track(old, "blend", 1.0, into=Task.circle(6.0, 0.0, 1.0, time_law="rest-to-rest"))
