"""Exact link-to-disc geometry (core._clearance), checked against brute force on sampled link points."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy_lab.core import (
    PAPER,
    Arm,
    CircleTask,
    RedundancyError,
    link_clearance,
    link_ends,
    link_inside,
    obstacle_hits,
)

ARM = Arm.create(PAPER.lengths, PAPER.masses)
TASK = CircleTask.create(1.0, 6.0)


def _sampled_links(theta: np.ndarray, samples: int = 4001) -> np.ndarray:
    """Points along every link, shape (..., n, samples, 2)."""
    pts = link_ends(ARM.lengths, theta)
    u = np.linspace(0.0, 1.0, samples)[:, None]
    a, b = pts[..., :-1, None, :], pts[..., 1:, None, :]
    return a + u * (b - a)


def test_link_ends_are_the_arms_own_forward_kinematics() -> None:
    rng = np.random.default_rng(1)
    for theta in rng.uniform(-np.pi, np.pi, (5, 3)):
        assert np.allclose(link_ends(ARM.lengths, theta), ARM.joint_positions(theta), atol=1e-12)


def test_link_clearance_is_the_distance_to_the_nearest_link_point_minus_the_radius() -> None:
    rng = np.random.default_rng(2)
    theta = rng.uniform(-np.pi, np.pi, (20, 3))
    discs = np.column_stack([rng.uniform(-6, 6, 7), rng.uniform(-6, 6, 7), rng.uniform(0.1, 2.0, 7)])
    got = link_clearance(ARM, theta, discs)  # (20, 3, 7)
    pts = _sampled_links(theta)  # (20, 3, S, 2)
    brute = np.min(np.linalg.norm(pts[:, :, :, None, :] - discs[:, :2], axis=-1), axis=2) - discs[:, 2]
    assert got.shape == (20, 3, 7)
    assert np.all(got <= brute + 1e-12)
    assert np.allclose(got, brute, atol=2e-3)  # the sampled points are at most 3/4000 apart


def test_link_inside_is_exactly_the_sampled_points_inside_the_disc() -> None:
    rng = np.random.default_rng(3)
    theta = rng.uniform(-np.pi, np.pi, (30, 3))
    discs = np.column_stack([rng.uniform(-5, 5, 5), rng.uniform(-5, 5, 5), rng.uniform(0.3, 2.5, 5)])
    u = link_inside(ARM, theta, discs)  # (30, 3, 5, 2)
    pts = _sampled_links(theta)
    s = np.linspace(0.0, 1.0, pts.shape[2])
    inside = np.linalg.norm(pts[:, :, :, None, :] - discs[:, :2], axis=-1) < discs[:, 2]  # (30, 3, S, 5)
    inside = np.moveaxis(inside, 2, -1)  # (30, 3, 5, S)
    within = (s >= u[..., :1] - 1e-9) & (s <= u[..., 1:] + 1e-9)
    within[np.isnan(u[..., 0])] = False
    assert np.any(inside), "the random discs should meet some links"
    assert not np.any(inside & ~within)  # every sampled point inside lies in the interval
    margin = (s >= u[..., :1] + 1e-3) & (s <= u[..., 1:] - 1e-3)
    assert not np.any(margin & ~inside)  # and the interval (off its ends) is inside


def _hits_brute(theta2: float, theta3: float, discs: np.ndarray) -> bool:
    """Every configuration of the task with these (θ₂, θ₃): θ₁ from a dense scan of the circle."""
    x = TASK.position(np.linspace(0.0, 1.0, 200_001))
    tip = link_ends(ARM.lengths, np.array([0.0, theta2, theta3]))[-1]
    rho = float(np.hypot(*tip))
    dist = np.hypot(x[:, 0], x[:, 1])
    near = np.flatnonzero(np.abs(dist - rho) < 2e-5)
    if near.size == 0:
        return False
    theta1 = np.arctan2(x[near, 1], x[near, 0]) - np.arctan2(tip[1], tip[0])
    theta = np.column_stack([theta1, np.full(near.size, theta2), np.full(near.size, theta3)])
    return bool(np.any(link_clearance(ARM, theta, discs) < 0.0))


def test_obstacle_hits_marks_exactly_the_task_configurations_with_a_link_inside_a_disc() -> None:
    discs = np.array([[3.0, 2.0, 0.6], [4.0, -2.5, 0.8]])
    axis = np.linspace(-np.pi, np.pi, 41)
    t2, t3 = np.meshgrid(axis, axis, indexing="ij")
    hit = obstacle_hits(ARM, TASK, discs, t2, t3)
    assert hit.shape == (41, 41)
    assert 0 < np.count_nonzero(hit) < hit.size
    rng = np.random.default_rng(4)
    picks = [*zip(*np.nonzero(hit), strict=True)]
    misses = [*zip(*np.nonzero(~hit), strict=True)]
    chosen = [picks[i] for i in rng.choice(len(picks), 12, replace=False)]
    chosen += [misses[i] for i in rng.choice(len(misses), 12, replace=False)]
    for i, j in chosen:
        assert _hits_brute(axis[i], axis[j], discs) == bool(hit[i, j]), (axis[i], axis[j])


def test_a_point_the_task_never_reaches_is_never_marked() -> None:
    # θ₂ = θ₃ = 0 is the stretched arm, tip at 7.5 > C + R = 7: no configuration of the task
    big = np.array([[0.0, 0.0, 12.0]])  # a disc covering the whole workspace
    assert not obstacle_hits(ARM, TASK, big, 0.0, 0.0)
    assert obstacle_hits(ARM, TASK, big, -0.8488, -1.3143)  # θ(t₀)'s (θ₂, θ₃) is on the task, inside the disc


def test_no_discs_mark_nothing_and_bad_discs_are_refused() -> None:
    assert not np.any(obstacle_hits(ARM, TASK, [], np.zeros(3), np.zeros(3)))
    with pytest.raises(RedundancyError, match="radius must be positive"):
        link_clearance(ARM, np.zeros(3), [(1.0, 1.0, 0.0)])
    with pytest.raises(RedundancyError, match="finite"):
        link_clearance(ARM, np.zeros(3), [(np.nan, 1.0, 1.0)])
    four = Arm.create((1.0, 1.0, 1.0, 1.0), (1.0, 1.0, 1.0, 1.0))
    with pytest.raises(RedundancyError, match="3-link arms"):
        obstacle_hits(four, TASK, [(1.0, 1.0, 1.0)], 0.0, 0.0)
