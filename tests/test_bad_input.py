"""Every bad input gets one exception type with a message that says what is wrong."""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundancy_lab.app.cli import main
from redundancy_lab.core import Arm, CircleTask, Problem, RedundancyError, search, shoot_many, start_configuration, sweep

pytestmark = pytest.mark.filterwarnings("error")  # a bad input gets a RedundancyError, never a warning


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


def build(
    *,
    links: tuple[float, ...] = (3.0, 2.5, 2.0),
    masses: tuple[float, ...] | None = None,
    radius: float = 1.0,
    center: float = 6.0,
    theta1: float | str = math.pi / 4,
    theta0: tuple[float, ...] | None = None,
) -> Problem:
    """The CLI's path from its inputs to a Problem (workspace check before the IK)."""
    arm = Arm.create(links, masses)
    task = CircleTask.create(radius, center)
    task.check_workspace(arm)
    return Problem.create(arm, task, start_configuration(arm, task, theta1) if theta0 is None else theta0)


REACH = r"outside \[0\.001, 10000\] where the solver's absolute length tolerances hold"


@pytest.mark.parametrize(
    ("inputs", "match"),
    [
        # issue 8: a contradictory "leaves the workspace" message, then a ZeroDivisionError in _task.py
        ({"links": (1e-9, 1e-9, 1e-9), "radius": 1e-10, "center": 1.5e-9}, r"reach \(sum of link lengths\) is 3e-09, " + REACH),
        ({"links": (1e-300, 1e-300, 1e-300), "radius": 1e-301, "center": 1.5e-300}, r"is 3e-300, " + REACH),
        ({"links": (3e-4, 2.5e-4, 2e-4), "radius": 1e-4, "center": 6e-4}, r"is 0\.00075, " + REACH),
        ({"links": (3e4, 2.5e4, 2e4), "radius": 1e4, "center": 6e4}, r"is 75000, " + REACH),
        ({"links": (1e300, 1e300, 1e300), "radius": 1e299, "center": 1.5e300}, r"is 3e\+300, " + REACH),
        ({"links": (5e-324, 5e-324, 5e-324)}, r"is 1\.4822e-323, " + REACH),
        ({"radius": 1e-300}, r"R=1e-300 is below 0\.001 of the arm's reach 7\.5 \(R ≥ 0\.0075\)"),
        ({"radius": 5e-324}, r"R=4\.94066e-324 is below 0\.001 of the arm's reach 7\.5"),
        ({"radius": 0.0074, "center": 5.0}, r"R=0\.0074 is below 0\.001 of the arm's reach 7\.5"),
        ({"radius": 1e308}, r"R=1e\+308, C=6\) leaves the workspace of reach 7\.5: .* t = 0\.0000"),
        ({"center": -1e308}, r"C=-1e\+308\) leaves the workspace of reach 7\.5"),
        # issue 8: --theta1 1e308 leaked a numpy RuntimeWarning (np.round overflowed)
        ({"theta1": 1e308}, r"θ₁\.\.θₙ₋₂ = \[1e\+308\]: joint angles must lie within ±1000 rad, got \|θ\| = 1e\+308"),
        ({"theta1": -1001.0}, r"within ±1000 rad, got \|θ\| = 1001"),
        ({"theta1": "π/4"}, r"θ₁\.\.θₙ₋₂: cannot read 'π/4' as numbers"),
        ({"theta0": (1e308, 0.0, 0.0)}, r"θ\(t₀\) = \[1e\+308, 0\.0, 0\.0\]: joint angles must lie within ±1000 rad"),
        ({"masses": (1e-300, 1e-300, 1e-300)}, r"masses must lie within \[1e-50, 1e\+50\]"),
        ({"masses": (1e300, 1e300, 1e300)}, r"masses must lie within \[1e-50, 1e\+50\]"),
        ({"masses": (1.0, 1e12, 1.0)}, r"the heaviest mass is 1e\+12 times the lightest, more than 1e\+06"),
    ],
)
def test_tiny_and_huge_inputs_get_a_message_quoting_the_value_and_the_limit(inputs, match) -> None:
    with pytest.raises(RedundancyError, match=match) as info:
        build(**inputs)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("links", "masses"), [((3e-3 / 7.5, 2.5e-3 / 7.5, 2e-3 / 7.5), None), ((3e4 / 7.5, 2.5e4 / 7.5, 2e4 / 7.5), None)]
)
def test_the_ends_of_the_reach_range_are_accepted(links, masses) -> None:
    """Reach 1e-3 and 1e4: Task 1 scaled to the limits still builds (the same θ(t₀), scale-free)."""
    s = sum(links) / 7.5
    problem = build(links=links, masses=masses, radius=s, center=6.0 * s)
    reference = build()
    assert problem.theta0 == pytest.approx(reference.theta0, abs=1e-12)
    assert problem.manipulability / s**2 == pytest.approx(reference.manipulability, rel=1e-12)


def test_a_circle_just_inside_the_edge_is_refused_without_saying_it_leaves(arm) -> None:
    """Farthest point 7.4999995 < 7.5: it does not leave the workspace, it comes within the 1e-6 margin."""
    task = CircleTask.create(1.0, 6.4999995)
    with pytest.raises(RedundancyError, match=r"comes within 1e-06 of the edge of the workspace \(reach 7\.5\)") as info:
        task.check_workspace(arm)
    assert "leaves" not in str(info.value) and "7.4999995 from the base" in str(info.value)


def test_a_circle_just_outside_the_unreachable_disc_is_refused_without_saying_it_enters() -> None:
    """l = (3, 1, 1): an unreachable disc of radius 1; the circle's nearest point is 1.0000005 from the base."""
    arm = Arm.create([3.0, 1.0, 1.0])
    task = CircleTask.create(1.0, 2.0000005)
    with pytest.raises(RedundancyError, match=r"comes within 1e-06 of the unreachable disc of radius 1") as info:
        task.check_workspace(arm)
    assert "enters" not in str(info.value)
    with pytest.raises(RedundancyError, match=r"enters the unreachable disc of radius 1 around the base, first at t = 0\.\d+"):
        CircleTask.create(1.0, 1.9).check_workspace(arm)


@pytest.mark.parametrize("scale", [1e-300, 1e-160, 1.0, 1e150, 1e300])
def test_first_time_at_distance_is_scale_free(scale) -> None:
    """|x(t)|² = R² + C² − 2RC cos 2πt; at 1e-300 R·C underflowed to 0 (ZeroDivisionError)."""
    task = CircleTask.create(1.0 * scale, 1.5 * scale)
    t = task.first_time_at_distance(2.0 * scale)
    assert 0.0 < t < 0.5
    assert math.cos(2 * math.pi * t) == pytest.approx((1.0 + 2.25 - 4.0) / 3.0, abs=1e-12)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--links", "1e-9,1e-9,1e-9", "--radius", "1e-10", "--center", "1.5e-9"],
            "--links must hold lengths between 0.001 and 1000, got 1e-09",
        ),
        (
            ["--links", "1e-300,1e-300,1e-300", "--radius", "1e-301", "--center", "1.5e-300"],
            "--links must hold lengths between 0.001 and 1000, got 1e-300",
        ),
        (["--theta1", "1e308"], "--theta1 must hold angles (rad) between -1000 and 1000, got 1e+308"),
        (["--theta0", "1e308,0,0"], "--theta0 must hold angles (rad) between -1000 and 1000, got 1e+308"),
        (["--radius", "1e-300"], "--radius must be between 0.001 and 1000, got 1e-300"),
        (["--masses", "1e-300,1e-300,1e-300", "--cost", "kinetic"], "--masses must hold masses between 0.001 and 1000"),
        # within the CLI's per-flag bounds, the core's own scale checks speak
        (["--radius", "0.001", "--center", "5"], "R=0.001 is below 0.001 of the arm's reach"),
    ],
)
def test_the_cli_reports_tiny_and_huge_inputs_in_one_line(capsys, argv, message) -> None:
    assert main(["solve", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err and "Warning" not in err and len(err.strip().splitlines()) == 1


def test_a_value_and_its_limit_never_read_the_same() -> None:
    """Messages compare a value with its limit: "E = 1e-06 > 1e-06" would say nothing."""
    from redundancy_lab.core._errors import distinct

    assert distinct(1.0004e-6, 1e-6) == ("1.0004e-06", "1e-06")
    assert distinct(1.07e-8, 1.01e-10) == ("1.07e-08", "1.01e-10")
    a, b = distinct(0.1 + 0.2, 0.3)
    assert a != b and float(a) == 0.1 + 0.2
