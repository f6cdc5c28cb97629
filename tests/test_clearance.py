"""Exact link-to-disc geometry (core._clearance), checked against brute force on sampled link points."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy_lab.core import (
    PAPER,
    Arm,
    CircleTask,
    RedundancyError,
    Task,
    link_clearance,
    link_ends,
    link_inside,
    obstacle_hits,
)
from redundancy_lab.core._clearance import task_points_at_distance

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


# Any closed task: the roots of |x(t)| = ρ, then the same test per configuration. -----------------

ELLIPSE = Task.from_spec("ellipse:2,0.5,3.5,1,0.3")  # tilted, off the x axis, the base inside its evolute:
# |x(t)| has four extremes a period, so |x(t)| = ρ has up to four roots
DISCS = np.array([[3.0, 2.0, 0.6], [4.0, -2.5, 0.8], [1.0, -1.0, 0.5]])


def _grid(points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    axis = np.linspace(-np.pi, np.pi, points)
    t2, t3 = np.meshgrid(axis, axis, indexing="ij")
    return axis, t2, t3


@pytest.mark.parametrize(("center", "radius"), [(6.0, 1.0), (5.0, 2.0), (4.5, 0.7), (-3.0, 1.5)])
def test_the_general_map_on_the_circle_is_the_circles_closed_form(center: float, radius: float) -> None:
    closed = CircleTask.create(radius, center)  # the two points of the circle at distance ρ, in closed form
    general = Task.circle(center, 0.0, radius)  # the same circle as a series: roots of |x(t)| = ρ
    assert not isinstance(general, CircleTask)
    _, t2, t3 = _grid(121)
    rng = np.random.default_rng(7)
    marked = 0
    for _ in range(4):
        discs = np.column_stack([rng.uniform(-6, 6, 3), rng.uniform(-6, 6, 3), rng.uniform(0.3, 2.5, 3)])
        old = obstacle_hits(ARM, closed, discs, t2, t3)
        new = obstacle_hits(ARM, general, discs, t2, t3)
        assert np.array_equal(old, new)
        marked += int(np.count_nonzero(old))
    assert marked > 0


def test_every_point_of_a_path_at_a_distance_is_found_as_a_dense_scan_finds_it() -> None:
    rho = np.linspace(0.3, 6.5, 125)
    which, x = task_points_at_distance(ELLIPSE, rho)
    assert np.allclose(np.hypot(x[:, 0], x[:, 1]), rho[which], rtol=0.0, atol=1e-12)  # at distance ρ
    t = np.linspace(0.0, 1.0, 200_001)
    dense = ELLIPSE.position(t)
    dist = np.hypot(dense[:, 0], dense[:, 1])
    counts = np.bincount(which, minlength=rho.size)
    for k, r in enumerate(rho):
        f = dist - r
        assert counts[k] == np.count_nonzero(f[:-1] * f[1:] < 0), r  # as many as the scan's sign changes
        if counts[k]:  # and each is on the path: near a scanned point
            gap = np.min(np.linalg.norm(dense[None, :, :] - x[which == k][:, None, :], axis=-1), axis=1)
            assert np.all(gap < 1e-4)
    assert counts.max() == 4 and counts.min() == 0  # several per ρ, none outside the path's range


def _hits_brute_on(task: Task, theta2: float, theta3: float, discs: np.ndarray, x: np.ndarray, t: np.ndarray) -> bool:
    """The configurations with these (θ₂, θ₃): t where |x(t)| = ρ from a dense scan, linearly interpolated."""
    tip = link_ends(ARM.lengths, np.array([0.0, theta2, theta3]))[-1]
    rho = float(np.hypot(*tip))
    f = np.hypot(x[:, 0], x[:, 1]) - rho
    i = np.flatnonzero(f[:-1] * f[1:] < 0)
    if i.size == 0:
        return False
    roots = task.position(t[i] + (t[i + 1] - t[i]) * f[i] / (f[i] - f[i + 1]))
    theta1 = np.arctan2(roots[:, 1], roots[:, 0]) - np.arctan2(tip[1], tip[0])
    theta = np.column_stack([theta1, np.full(i.size, theta2), np.full(i.size, theta3)])
    return bool(np.any(link_clearance(ARM, theta, discs) < 0.0))


def test_an_ellipses_map_is_the_dense_scan_of_its_times_at_every_grid_point() -> None:
    axis, t2, t3 = _grid(41)
    hit = obstacle_hits(ARM, ELLIPSE, DISCS, t2, t3)
    assert 0 < np.count_nonzero(hit) < hit.size
    t = np.linspace(0.0, 1.0, 100_001)
    x = ELLIPSE.position(t)
    brute = np.array([[_hits_brute_on(ELLIPSE, a, b, DISCS, x, t) for b in axis] for a in axis])
    assert np.array_equal(hit, brute)
    # the time law only reparametrises the path: the same map
    slow = Task.from_spec("ellipse:2,0.5,3.5,1,0.3", time_law="rest-to-rest", clockwise=True)
    assert np.array_equal(obstacle_hits(ARM, slow, DISCS, t2, t3), hit)


def _fiber_configurations(x: np.ndarray, wrist_angles: np.ndarray) -> np.ndarray:
    """Configurations θ with f(θ) = x: the last link at each absolute angle φ, the first two by the 2R inverse."""
    l1, l2, l3 = ARM.lengths
    w = x - l3 * np.column_stack([np.cos(wrist_angles), np.sin(wrist_angles)])
    dw = np.hypot(w[:, 0], w[:, 1])
    c2 = (dw * dw - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    ok = np.abs(c2) < 1.0
    out = []
    for sign in (1.0, -1.0):
        th2 = sign * np.arccos(c2[ok])
        th1 = np.arctan2(w[ok, 1], w[ok, 0]) - np.arctan2(l2 * np.sin(th2), l1 + l2 * np.cos(th2))
        out.append(np.column_stack([th1, th2, wrist_angles[ok] - th1 - th2]))
    return np.concatenate(out)


def test_every_configuration_of_an_ellipse_with_a_link_inside_a_disc_is_marked() -> None:
    # dense times and the fiber of each: a configuration of the task inside a disc is marked at its (θ₂, θ₃),
    # and one clear of every disc at an unmarked (θ₂, θ₃) — the converse, for the configurations sampled
    configs = [_fiber_configurations(x, np.linspace(-np.pi, np.pi, 361)) for x in ELLIPSE.position(np.linspace(0, 1, 121))]
    theta = np.concatenate(configs)
    clear = np.min(link_clearance(ARM, theta, DISCS), axis=(1, 2))
    hit = obstacle_hits(ARM, ELLIPSE, DISCS, theta[:, 1], theta[:, 2])
    inside = clear < -1e-9
    assert np.count_nonzero(inside) > 1000 and np.count_nonzero(clear > 1e-9) > 1000
    assert np.all(hit[inside])
    assert np.count_nonzero(~hit) > 1000 and np.all(clear[~hit] > -1e-9)


def test_a_figure_eight_and_a_lissajous_curve_are_marked_as_their_dense_scans() -> None:
    axis, t2, t3 = _grid(25)
    t = np.linspace(0.0, 1.0, 100_001)
    for task in (Task.from_spec("figure8:5,1,1.5,1"), Task.from_spec("lissajous:5,0,1.5,1,3,2")):
        hit = obstacle_hits(ARM, task, DISCS, t2, t3)
        assert 0 < np.count_nonzero(hit) < hit.size, task.describe()
        x = task.position(t)
        brute = np.array([[_hits_brute_on(task, a, b, DISCS, x, t) for b in axis] for a in axis])
        assert np.array_equal(hit, brute), task.describe()


def test_a_circle_about_the_base_given_as_a_series_marks_its_whole_ring() -> None:
    # |x(t)| = R at every t: the stretch at constant distance counts at every breakpoint
    general = Task.circle(0.0, 0.0, 5.0)
    tip_at = link_ends(ARM.lengths, np.array([0.0, 0.3, 1.9]))[-1]
    rho = float(np.hypot(*tip_at))
    which, x = task_points_at_distance(general, np.array([rho, 5.0]))
    assert np.all(which == 1) and x.shape[0] > 1000  # only ρ = R, and all round the ring
    assert np.allclose(np.hypot(x[:, 0], x[:, 1]), 5.0, atol=1e-12)
    assert float(np.ptp(np.unwrap(np.sort(np.arctan2(x[:, 1], x[:, 0]))))) > 2 * np.pi - 0.01
