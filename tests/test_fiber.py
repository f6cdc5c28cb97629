"""Self-motion fibers and the fiber coordinate (core._fiber)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.core import Arm, CircleTask, RedundancyError
from redundancy_lab.core._fiber import (
    critical_distances,
    fiber_coordinate,
    fiber_coordinates,
    fiber_curve,
    fiber_points,
    hole_band,
    start_on_fiber,
)


def _inside(point: np.ndarray, polygon: np.ndarray) -> bool:
    """Even–odd rule: is ``point`` inside the closed polyline ``polygon`` (rows (x, y))?"""
    x, y = point
    xs, ys = polygon[:-1, 0], polygon[:-1, 1]
    xe, ye = polygon[1:, 0], polygon[1:, 1]
    crosses = ((ys > y) != (ye > y)) & (x < xs + (y - ys) * (xe - xs) / (ye - ys + 1e-300))
    return bool(np.count_nonzero(crosses) % 2)


@pytest.mark.parametrize("t", [0.0, 0.125, 0.5, 0.8])
def test_fiber_is_closed_and_on_the_task_point(arm: Arm, task1: CircleTask, t: float) -> None:
    x = task1.position(t)
    fiber = fiber_curve(arm, x, samples=361)
    assert fiber.closed
    assert fiber.theta.shape == (361, 3)
    tips = np.array([arm.tip(q) for q in fiber.theta])
    assert np.max(np.abs(tips - x)) < 1e-9
    # both branches present and joined where θ₃ = 0
    assert np.all(fiber.elbow_up[:, 2] < 0) and np.all(fiber.elbow_down[:, 2] > 0)
    lo, hi = fiber.theta1_range
    assert fiber.theta[:, 0].min() == pytest.approx(lo) and fiber.theta[:, 0].max() == pytest.approx(hi)
    # a regular curve: neighbouring samples are close everywhere, including the joins
    step = np.linalg.norm(np.diff(fiber.theta, axis=0), axis=1)
    assert step.max() < 3.0 * np.median(step)


def test_fiber_coordinate_is_smooth_through_the_joining_points(arm: Arm, task1: CircleTask) -> None:
    x = task1.start_point
    for s_join in (0.0, math.pi):
        h = 1e-3
        s = s_join + h * np.arange(-3, 4)
        q = fiber_points(arm, x, s)
        second = q[2:] - 2 * q[1:-1] + q[:-2]
        assert np.max(np.abs(second)) < 10 * h * h  # C² with a modest second derivative
        assert np.max(np.abs(q[4] - q[2])) > 1e-4  # and regular (non-zero velocity)


def test_fig4_inner_curve_inside_outer_around_the_stretched_point(arm: Arm, task1: CircleTask) -> None:
    outer = fiber_curve(arm, task1.position(task1.t0))
    inner = fiber_curve(arm, task1.position(0.5 * (task1.t0 + task1.t1)))
    plane_outer = outer.theta[:, [2, 1]]  # (θ₃, θ₂): θ₃ horizontal, θ₂ vertical as in Fig. 4
    plane_inner = inner.theta[:, [2, 1]]
    assert outer.hole == (0.0, 0.0) and inner.hole == (0.0, 0.0)
    assert _inside(np.zeros(2), plane_outer) and _inside(np.zeros(2), plane_inner)
    assert all(_inside(p, plane_outer) for p in plane_inner[::10])
    assert not any(_inside(p, plane_inner) for p in plane_outer[::10])
    # s runs counter-clockwise around the hole
    assert outer.orientation == 1 and inner.orientation == 1


def test_paper_starts_are_elbow_up_and_round_trip(
    arm: Arm, task1: CircleTask, theta0_ab: np.ndarray, theta0_cd: np.ndarray
) -> None:
    for theta0 in (theta0_ab, theta0_cd):
        s = fiber_coordinate(arm, task1, theta0)
        assert -math.pi < s < 0.0
        assert np.allclose(start_on_fiber(arm, task1, s), theta0, atol=1e-12)


@pytest.mark.parametrize("s", [-math.pi + 1e-12, -2.0, -1e-10, 0.0, 1e-10, 1.3, math.pi - 1e-12, math.pi])
def test_round_trip_everywhere_including_joins(arm: Arm, task1: CircleTask, s: float) -> None:
    theta0 = start_on_fiber(arm, task1, s)
    assert np.linalg.norm(arm.tip(theta0) - task1.start_point) < 1e-12
    back = fiber_coordinate(arm, task1, theta0)
    assert abs(math.remainder(back - s, 2 * math.pi)) < 1e-12


def test_coordinates_of_a_curve_match_its_parameter(arm: Arm, task1: CircleTask) -> None:
    x = task1.position(0.3)
    fiber = fiber_curve(arm, x, samples=101)
    s = fiber_coordinates(arm, x, fiber.theta)
    assert np.max(np.abs(np.remainder(s - fiber.s + math.pi, 2 * math.pi) - math.pi)) < 1e-12
    assert np.isnan(fiber_coordinates(arm, x, np.full((1, 3), np.nan))[0])


def test_angles_are_taken_modulo_two_pi(arm: Arm, task1: CircleTask, theta0_ab: np.ndarray) -> None:
    shifted = theta0_ab + 2 * math.pi * np.array([1.0, -1.0, 2.0])
    assert fiber_coordinate(arm, task1, shifted) == pytest.approx(fiber_coordinate(arm, task1, theta0_ab), abs=1e-12)


def test_critical_values_and_hole_band(arm: Arm) -> None:
    assert critical_distances(arm).tolist() == pytest.approx([7.5, 3.5, 2.5, 1.5])
    assert hole_band(arm) == pytest.approx((3.5, 7.5))


def test_points_off_the_fiber_are_rejected(arm: Arm, task1: CircleTask, theta0_ab: np.ndarray) -> None:
    with pytest.raises(RedundancyError, match="not on the fiber"):
        fiber_coordinate(arm, task1, theta0_ab + np.array([0.01, 0.0, 0.0]))
    with pytest.raises(RedundancyError, match="3 values"):
        fiber_coordinate(arm, task1, theta0_ab[:2])


@pytest.mark.parametrize(
    ("x", "match"),
    [
        ((7.5, 0.0), "workspace boundary"),
        ((3.2, 0.0), "folded bound"),
        ((1.0, 0.0), "all the way round"),
    ],
)
def test_non_simple_fibers_raise(arm: Arm, x: tuple[float, float], match: str) -> None:
    with pytest.raises(RedundancyError, match=match):
        fiber_curve(arm, x)


def test_only_three_links() -> None:
    with pytest.raises(RedundancyError, match="3 links"):
        fiber_curve(Arm.create([1.0, 1.0, 1.0, 1.0]), (2.0, 0.0))


def test_fiber_below_the_hole_band_has_no_hole(arm: Arm) -> None:
    fiber = fiber_curve(arm, (2.0, 0.5))  # |x| < 3.5: a simple curve, but not around (0, 0)
    assert fiber.hole is None and fiber.orientation == 0
    assert np.max(np.abs(np.array([arm.tip(q) for q in fiber.theta]) - (2.0, 0.5))) < 1e-9
