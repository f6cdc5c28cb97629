"""Every closed task (core._task.Task): families, phase, direction, time law, csv fit, geometry and invariances."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from redundancy_lab.core import (
    Arm,
    CircleTask,
    Problem,
    RedundancyError,
    Task,
    _kernel,
    _reference,
    homotopy_class,
    search,
    shoot,
    shoot_many,
    start_configuration,
    trajectory,
)
from redundancy_lab.core._catalog import SINGULAR_MARGIN, catalog
from redundancy_lab.core._homotopy import class_support

FAMILY_SPECS = [
    "circle:6,0,1",
    "circle:1,5,1.2,0.3",
    "ellipse:5,1,1.3,0.6,0.4",
    "ellipse:5,1,1.3,0.6,0.4,2.0",
    "figure8:5,0.5,1.2,0.7",
    "lissajous:4,2,1,0.8,3,2,0.5",
]


def _tasks() -> list[Task]:
    return [
        Task.from_spec(s, time_law=law, clockwise=cw)
        for s in FAMILY_SPECS
        for law in ("constant", "rest-to-rest")
        for cw in (False, True)
    ]


# --------------------------------------------------------------------------- the series


def test_circle_spec_with_default_phase_is_eq_24_exactly() -> None:
    circle = CircleTask.create(1.0, 6.0)
    spec = Task.from_spec("circle:6,0,1")
    np.testing.assert_array_equal(spec.kernel_parameters(), circle.kernel_parameters())
    t = np.linspace(0, 1, 101)
    for f in ("position", "velocity", "acceleration"):
        np.testing.assert_allclose(getattr(spec, f)(t), getattr(circle, f)(t), rtol=0, atol=1e-13)
        # the general series of the CircleTask itself equals its closed forms
        np.testing.assert_allclose(getattr(Task, f)(circle, t), getattr(circle, f)(t), rtol=0, atol=1e-13)


@pytest.mark.parametrize("task", _tasks(), ids=lambda t: t.describe())
def test_derivatives_match_finite_differences(task: Task) -> None:
    t = np.linspace(0.0, 1.0, 37)
    h = 1e-6
    scale = max(1.0, float(np.abs(task.velocity(t)).max()))
    np.testing.assert_allclose(task.velocity(t), (task.position(t + h) - task.position(t - h)) / (2 * h), atol=1e-6 * scale)
    scale = max(1.0, float(np.abs(task.acceleration(t)).max()))
    np.testing.assert_allclose(task.acceleration(t), (task.velocity(t + h) - task.velocity(t - h)) / (2 * h), atol=1e-6 * scale)
    np.testing.assert_allclose(task.position(1.0), task.position(0.0), atol=1e-12)  # closed


@pytest.mark.parametrize("task", _tasks(), ids=lambda t: t.describe())
def test_kernel_evaluates_the_same_series(task: Task) -> None:
    tp = task.kernel_parameters()
    for t in np.linspace(0, 1, 23):
        for order, f in enumerate((task.position, task.velocity, task.acceleration)):
            np.testing.assert_allclose(_kernel.task_point(tp, float(t), order), f(t), rtol=0, atol=1e-11)


def test_phase_is_the_angle_of_the_start_seen_from_the_centre() -> None:
    for phase in (0.0, 0.7, math.pi, -2.0):
        c = Task.from_spec(f"circle:1,2,0.5,{phase}")
        np.testing.assert_allclose(c.start_point, [1 + 0.5 * math.cos(phase), 2 + 0.5 * math.sin(phase)], atol=1e-15)
        e = Task.ellipse(1, 2, 1.5, 0.5, 0.3, phase)
        d = e.start_point - [1, 2]
        assert math.atan2(d[1], d[0]) == pytest.approx(math.atan2(math.sin(phase), math.cos(phase)), abs=1e-12)
    np.testing.assert_allclose(Task.from_spec("ellipse:5,1,2,1").start_point, [3, 1], atol=1e-15)
    np.testing.assert_allclose(Task.from_spec("figure8:5,1,2,1").start_point, [3, 1], atol=1e-15)


def test_counter_clockwise_unless_clockwise() -> None:
    ccw, cw = Task.from_spec("ellipse:5,1,2,1,0.5"), Task.from_spec("ellipse:5,1,2,1,0.5", clockwise=True)
    t = np.linspace(0, 1, 50)
    np.testing.assert_allclose(cw.position(t), ccw.position(1 - t), atol=1e-13)
    np.testing.assert_allclose(cw.start_point, ccw.start_point, atol=1e-15)
    x, v = ccw.position(t) - [5, 1], ccw.velocity(t)
    assert np.all(x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0] > 0)  # angular momentum about the centre
    assert cw.describe().endswith("(clockwise)")


def test_rest_to_rest_stops_at_both_ends_and_keeps_the_path() -> None:
    const, rest = Task.from_spec("figure8:5,0.5,1.2,0.7"), Task.from_spec("figure8:5,0.5,1.2,0.7", time_law="rest-to-rest")
    for t in (0.0, 1.0):
        np.testing.assert_allclose(rest.velocity(t), 0.0, atol=1e-12)
        np.testing.assert_allclose(rest.acceleration(t), 0.0, atol=1e-10)
    np.testing.assert_allclose(rest.position(0.5), const.position(0.5), atol=1e-14)  # s(½) = ½
    u = rest.time_law_terms(np.linspace(0, 1, 200))[0]
    np.testing.assert_allclose(rest.position(np.linspace(0, 1, 200)), const.position(u), atol=1e-14)
    assert np.all(np.diff(u) > 0)
    assert rest.time_of(0.3) == pytest.approx(0.3 + (rest.time_of(0.3) - rest.time_law_terms(rest.time_of(0.3))[0]), abs=1e-12)
    assert float(rest.time_law_terms(rest.time_of(0.3))[0]) == pytest.approx(0.3, abs=1e-12)


def test_harmonics_of_the_families() -> None:
    assert Task.from_spec("circle:6,0,1").harmonics == 1
    assert Task.from_spec("ellipse:6,0,1,2").harmonics == 1
    assert Task.from_spec("figure8:6,0,1,2").harmonics == 2
    assert Task.from_spec("lissajous:6,0,1,2,3,5").harmonics == 5
    j = Task.from_spec("lissajous:6,0,1,2,3,5,0.2").to_json()
    assert j["family"] == "lissajous" and j["parameters"]["P"] == 3 and j["harmonics"] == 5
    assert j["time_law"] == "constant" and j["direction"] == "counter-clockwise"


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("square:1,2", "FAMILY:PARAMETERS"),
        ("circle:1,2", "takes 3 to 4 numbers"),
        ("circle:1,2,x", "comma-separated numbers"),
        ("circle:1,2,-1", "must be positive"),
        ("ellipse:1,2,1,0", "must be positive"),
        ("lissajous:1,2,1,1,1.5,2", "whole number"),
        ("lissajous:1,2,1,1,0,2", "whole number"),
        ("circle:1,2,nan", "finite"),
        ("csv:", "csv:PATH"),
    ],
)
def test_bad_specs_are_refused(spec: str, message: str) -> None:
    with pytest.raises(RedundancyError, match=message):
        Task.from_spec(spec)


# --------------------------------------------------------------------------- csv


def _write(tmp_path: Path, rows: list[str], name: str = "path.csv") -> str:
    p = tmp_path / name
    p.write_text("\n".join(rows) + "\n")
    return str(p)


def _circle_rows(n: int = 256, with_t: bool = False) -> list[str]:
    task = CircleTask.create(1.0, 6.0)
    t = np.arange(n) / (n - 1)
    x = task.position(t)
    return [(f"{ti:.17g},{xi:.17g},{yi:.17g}" if with_t else f"{xi:.17g},{yi:.17g}") for ti, (xi, yi) in zip(t, x, strict=True)]


def test_csv_fits_a_sampled_circle_with_one_harmonic(tmp_path: Path) -> None:
    for with_t in (False, True):
        task = Task.from_csv(_write(tmp_path, ["# Task 1", "t,x,y" if with_t else "x,y", *_circle_rows(256, with_t)]))
        assert task.harmonics == 1 and task.fit_residual < 1e-12
        np.testing.assert_allclose(
            task.position(np.linspace(0, 1, 33)), CircleTask.create(1.0, 6.0).position(np.linspace(0, 1, 33)), atol=1e-13
        )
        assert task.to_json()["parameters"]["harmonics"] == 1


def test_csv_harmonics_are_the_fewest_meeting_the_accuracy(tmp_path: Path) -> None:
    src = Task.from_spec("lissajous:4,2,1,0.8,3,2,0.5")
    t = np.arange(301) / 300
    rows = [f"{x:.17g},{y:.17g}" for x, y in src.position(t)]
    fit = Task.from_csv(_write(tmp_path, rows))
    assert fit.harmonics == 3 and fit.fit_residual <= 1e-9 * fit.size
    np.testing.assert_allclose(fit.position(np.linspace(0, 1, 77)), src.position(np.linspace(0, 1, 77)), atol=1e-9)


def _row(t: float) -> str:
    return f"{t},{math.cos(2 * math.pi * t)},{math.sin(2 * math.pi * t)}"


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        (["1,0", "0,1", "-1,0", "0,-1", "1,0"], "at least 8 are needed"),
        ([f"{math.cos(a)},{math.sin(a)}" for a in np.linspace(0, 6, 20)], "does not close"),
        (["1,0", "0,one", *["0,0"] * 8], "'one' is not a number"),
        (["1,0", "0,1,2", *["0,0"] * 8], "has 3 fields, the first row 2"),
        (["1", *["0,0"] * 8], "expected x,y or t,x,y"),
        (["1,0", "inf,0", *["0,0"] * 8], "non-finite"),
        (
            [
                f"{t},{math.cos(6.283185307179586 * t)},{math.sin(6.283185307179586 * t)}"
                for t in [0, 0.1, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
            ],
            "not uniform",
        ),
        (
            [f"{t},{math.cos(6.283185307179586 * t)},{math.sin(6.283185307179586 * t)}" for t in np.linspace(1, 0, 10)],
            "must increase",
        ),
        (["2,2"] * 10, "the same point"),
    ],
)
def test_csv_errors(tmp_path: Path, rows: list[str], message: str) -> None:
    with pytest.raises(RedundancyError, match=message):
        Task.from_csv(_write(tmp_path, rows))


def test_csv_limits_and_missing_file(tmp_path: Path) -> None:
    path = _write(tmp_path, _circle_rows(256))
    with pytest.raises(RedundancyError, match="more than the limit of 100 bytes"):
        Task.from_csv(path, max_bytes=100)
    with pytest.raises(RedundancyError, match="more than the limit of 50 rows"):
        Task.from_csv(path, max_rows=50)
    with pytest.raises(RedundancyError, match="cannot read"):
        Task.from_csv(str(tmp_path / "nothing.csv"))
    rng = np.random.default_rng(0)
    noisy = rng.normal(size=(300, 2))
    noisy[-1] = noisy[0]
    with pytest.raises(RedundancyError, match="harmonics fit the path only to"):
        Task.from_csv(_write(tmp_path, [f"{x:.17g},{y:.17g}" for x, y in noisy], "noise.csv"))


# --------------------------------------------------------------------------- geometry


def _brute_first(task: Task, inside) -> float:
    t = np.linspace(0, 1, 500_001)
    x = task.position(t)
    d = np.hypot(x[:, 0], x[:, 1])
    return float(t[np.argmax(~inside(d))])


@pytest.mark.parametrize(
    "spec", ["ellipse:5.5,1,2.5,0.8,0.6", "figure8:5,2,2.8,1", "lissajous:5,1,2.5,1,3,2,0.4", "circle:2,3,1.6,0.2"]
)
@pytest.mark.parametrize("law", ["constant", "rest-to-rest"])
def test_first_exit_from_the_workspace_against_brute_force(spec: str, law: str) -> None:
    arm = Arm.create([3.0, 2.5, 2.0])  # reach 7.5, inner 0
    task = Task.from_spec(spec, time_law=law)
    near, far = task.distance_range()
    t = np.linspace(0, 1, 400_001)
    d = np.linalg.norm(task.position(t), axis=1)
    assert near == pytest.approx(d.min(), abs=1e-9) and far == pytest.approx(d.max(), abs=1e-9)
    assert near <= d.min() + 1e-12 and far >= d.max() - 1e-12
    level = 0.5 * (near + far)  # a level the path surely crosses
    expected = _brute_first(task, lambda r: r < level if d[0] < level else r > level)
    assert task.first_time_at_distance(level) == pytest.approx(expected, abs=2e-6)
    if far > 7.5:
        with pytest.raises(
            RedundancyError, match=r"leaves the workspace of reach 7\.5: \|x\(t\)\| reaches 7\.5 first at t = "
        ) as exc:
            task.check_workspace(arm)
        t_exit = float(str(exc.value).split("first at t = ")[1][:6])
        assert t_exit == pytest.approx(_brute_first(task, lambda r: r < 7.5), abs=6e-5)


def test_circle_closed_forms_agree_with_the_general_root_finding() -> None:
    circle = CircleTask.create(1.0, 6.0)
    for d in (5.2, 5.5, 6.3, 6.9):
        assert Task.first_time_at_distance(circle, d) == pytest.approx(circle.first_time_at_distance(d), abs=1e-12)
    near, far = Task.distance_range(circle)
    assert (near, far) == pytest.approx((5.0, 7.0), abs=1e-13)


def test_size_floor_and_inner_disc() -> None:
    arm = Arm.create([3.0, 1.0, 1.0])  # inner radius 1
    with pytest.raises(RedundancyError, match=r"below 0\.001 of the arm's reach"):
        Task.from_spec("ellipse:3,0,0.001,0.002").check_workspace(arm)
    task = Task.from_spec("ellipse:1.5,0,1.2,0.5")
    with pytest.raises(RedundancyError, match=r"enters the unreachable disc of radius 1 around the base, first at t = 0\.\d+"):
        task.check_workspace(arm)
    Task.from_spec("ellipse:3,0,1,0.5").check_workspace(arm)


def test_homotopy_class_null_where_the_path_crosses_a_critical_radius(arm: Arm) -> None:
    task = Task.from_spec("ellipse:4.5,0,1.5,0.5")  # |x| ∈ [3, 6]: crosses the critical radius 3.5 = l₁ + l₂ − l₃
    theta0 = start_configuration(arm, task, math.pi / 4)
    problem = Problem.create(arm, task, theta0)
    reason = class_support(problem) or ""
    t_cross = float(reason.split(" at t = ")[1][:6])
    assert reason.startswith("the path crosses the critical radius 3.5 at t = ")
    assert t_cross == pytest.approx(_brute_first(task, lambda r: r < 3.5), abs=6e-5)
    hc = homotopy_class(problem, 0.0)
    assert hc.value is None and hc.reason == reason


def test_homotopy_class_of_an_ellipse_and_a_figure_eight(arm: Arm) -> None:
    for spec in ("ellipse:5.8,0.4,1.1,0.6,0.3", "figure8:5.8,0.3,0.9,0.5"):
        task = Task.from_spec(spec)
        problem = Problem.create(arm, task, start_configuration(arm, task, math.pi / 4))
        assert class_support(problem) is None
        res = search(problem, 0.0)
        assert res.converged
        hc = homotopy_class(problem, res.shot)
        assert hc.value is not None and abs(hc.winding - hc.value) < 1e-3


def test_a_path_round_the_base_has_no_class(arm: Arm) -> None:
    task = Task.from_spec("circle:0.2,0,6")  # |x| ∈ [5.8, 6.2] but round the base
    problem = Problem.create(arm, task, start_configuration(arm, task, math.pi))
    assert task.base_winding() == 1
    assert "winds +1 times round the base" in (class_support(problem) or "")


# --------------------------------------------------------------------------- invariances


@pytest.fixture(scope="module")
def solution_a(problem_ab: Problem):
    res = search(problem_ab, 0.0)
    assert res.converged
    return res.shot.solution


@pytest.mark.parametrize("alpha", [0.4, -1.3, 2.5])
def test_rotated_task_1_gives_the_same_solution(arm: Arm, theta0_ab: np.ndarray, solution_a, alpha: float) -> None:
    task = Task.circle(6 * math.cos(alpha), 6 * math.sin(alpha), 1.0, math.pi + alpha)
    theta0 = theta0_ab + np.array([alpha, 0.0, 0.0])
    res = search(Problem.create(arm, task, theta0), 0.0)
    assert res.converged
    assert float(res.shot.solution.mu[0]) == pytest.approx(float(solution_a.mu[0]), abs=1e-9)
    assert res.shot.solution.r == pytest.approx(solution_a.r, abs=1e-9)


def test_ellipse_with_equal_axes_is_the_circle(arm: Arm, theta0_ab: np.ndarray, problem_ab: Problem, solution_a) -> None:
    ellipse = Task.from_spec("ellipse:6,0,1,1,0.7")  # any tilt: the start stays at the phase π
    t = np.linspace(0, 1, 41)
    np.testing.assert_allclose(ellipse.position(t), problem_ab.task.position(t), atol=1e-14)
    np.testing.assert_allclose(ellipse.acceleration(t), problem_ab.task.acceleration(t), atol=1e-12)
    res = search(Problem.create(arm, ellipse, theta0_ab), 0.0)
    assert float(res.shot.solution.mu[0]) == pytest.approx(float(solution_a.mu[0]), abs=1e-9)
    assert res.shot.solution.r == pytest.approx(solution_a.r, abs=1e-9)


def test_task_1_read_through_csv_gives_solution_a(tmp_path: Path, arm: Arm, theta0_ab: np.ndarray, solution_a) -> None:
    task = Task.from_spec(f"csv:{_write(tmp_path, _circle_rows(256))}")
    res = search(Problem.create(arm, task, theta0_ab), 0.0)
    assert res.converged
    assert float(res.shot.solution.mu[0]) == pytest.approx(float(solution_a.mu[0]), abs=1e-7)
    assert res.shot.solution.r == pytest.approx(solution_a.r, abs=1e-7)


@pytest.mark.parametrize("spec", ["ellipse:5.8,0.4,1.1,0.6,0.3", "figure8:5.8,0.3,0.9,0.5"])
@pytest.mark.parametrize("law", ["constant", "rest-to-rest"])
@pytest.mark.parametrize("kinetic", [False, True], ids=["velocity", "kinetic"])
def test_compiled_shots_match_the_numpy_reference(arm: Arm, spec: str, law: str, kinetic: bool) -> None:
    task = Task.from_spec(spec, time_law=law, clockwise=law == "rest-to-rest")
    problem = Problem.create(arm, task, start_configuration(arm, task, math.pi / 4), cost="kinetic" if kinetic else "velocity")
    for mu in (-2.0, 0.5):
        shot = shoot(problem, mu)
        assert shot.solution.ok
        ref = _reference.reference_shoot(problem.theta0, problem.theta_dot0(mu), arm.lengths, arm.masses, task, kinetic)
        np.testing.assert_allclose(shot.theta1, ref[:3], atol=1e-8)
        assert shot.solution.r == pytest.approx(ref[6], rel=1e-8)
    _, theta, _, _ = trajectory(problem, 0.5, samples=21)
    tips = np.array([arm.tip(th) for th in theta])
    np.testing.assert_allclose(tips, task.position(np.linspace(0, 1, 21)), atol=1e-7)


# --------------------------------------------------------------------------- the fixed-orientation 4R benchmark

PHI = -1.0472
"""The held end-effector orientation (rad)."""
LINKS_4R = (7.0, 7.0, 4.0, 1.5)
PHASE_4R = 0.79
"""Start of the circle (its angle from the centre): near the wrist's farthest point from the base, where
|x(t₀)| = 11.46 > |l₁ + l₂ − l₃| = 10 and the start fiber is one simple closed curve (the catalog needs that)."""


def wrist_task() -> Task:
    """The wrist's circle: the end effector's circle (R = 4 about (6, 4)) shifted by −l₄(cos φ, sin φ)."""
    return Task.circle(6.0 - 1.5 * math.cos(PHI), 4.0 - 1.5 * math.sin(PHI), 4.0, PHASE_4R)


def test_fixed_orientation_4r_reduces_to_the_weighted_3r_problem() -> None:
    arm3 = Arm.create(LINKS_4R[:3])
    task = wrist_task()
    problem = Problem.create(arm3, task, start_configuration(arm3, task, 1.0), cost="weighted",
                             weight_matrix=(np.eye(3) + 1.0).ravel())  # fmt: skip
    mus = np.linspace(-problem.manipulability, problem.manipulability, 201)
    shots = shoot_many(problem, mus)
    res = search(problem, float(mus[np.nanargmin(shots.E)]), method="newton")
    assert res.converged
    n = 4001
    t, theta, theta_dot, _ = trajectory(problem, res.shot.solution.mu, samples=n)
    theta4 = np.column_stack([theta, PHI - theta.sum(axis=1)])  # θ₄ = φ − θ₁ − θ₂ − θ₃
    theta4_dot = np.column_stack([theta_dot, -theta_dot.sum(axis=1)])
    arm4 = Arm.create(LINKS_4R)
    tips = np.array([arm4.tip(th) for th in theta4])
    a = 2 * np.pi * t + PHASE_4R
    end_effector = np.column_stack([6.0 + 4.0 * np.cos(a), 4.0 + 4.0 * np.sin(a)])
    np.testing.assert_allclose(tips, end_effector, atol=1e-7)
    np.testing.assert_allclose(theta4.sum(axis=1), PHI, atol=1e-12)
    power = 0.5 * np.einsum("ij,ij->i", theta4_dot, theta4_dot)  # ½‖θ̇‖² of the 4R path
    h = 1.0 / (n - 1)
    simpson = h / 3 * (power[0] + power[-1] + 4 * power[1:-1:2].sum() + 2 * power[2:-1:2].sum())
    assert simpson == pytest.approx(res.shot.solution.r, rel=1e-8)


def test_workspace_figure_draws_the_critical_radii_and_the_crossings(arm: Arm) -> None:
    from redundancy_lab.app.figures import workspace_figure

    task = Task.from_spec("ellipse:4.5,0,1.5,0.5")
    fig = workspace_figure(arm, task)
    names = [tr.name for tr in fig.data]
    assert "reach l₁+…+lₙ" in names and "critical radius 3.5" in names and "critical radius 2.5" in names
    crossed = next(tr for tr in fig.data if tr.name == "crosses a critical radius")
    assert len(crossed.x) == 2  # |x| ∈ [3, 6] crosses 3.5 twice, no other critical radius
    np.testing.assert_allclose(np.hypot(crossed.x, crossed.y), 3.5, atol=1e-9)
    assert fig.layout.meta["kind"] == "workspace" and len(fig.layout.meta["crossings"]) == 2


def test_the_catalog_ends_where_the_4r_motions_pass_a_singularity() -> None:
    # Near μ* ≈ 9.1008 the reduced arm's motion passes through a singular configuration: θ(t₁) winds
    # ever faster as μ → μ*, so periodic solutions accumulate there (each costlier, r → ∞). The catalog
    # leaves that neighbourhood out as a gap that says so, and lists the solutions around it.
    arm3 = Arm.create(LINKS_4R[:3])
    task = wrist_task()
    problem = Problem.create(arm3, task, start_configuration(arm3, task, 1.0), cost="weighted",
                             weight_matrix=(np.eye(3) + 1.0).ravel())  # fmt: skip
    cat = catalog(problem, mu_min=9.05, mu_max=9.35, samples=61)
    singular = [g for g in cat.gaps if "singular configuration" in g.reason]
    assert len(singular) == 1
    lo, hi = singular[0].mu_range
    mus = np.linspace(9.05, 9.35, 1201)
    sigma = shoot_many(problem, mus).min_singular_value
    floor = SINGULAR_MARGIN * sum(LINKS_4R[:3])
    assert lo <= mus[np.argmin(sigma)] <= hi and sigma.min() < 0.2 * floor  # it holds the near-singular μ
    assert np.all(sigma[(mus < lo - 1e-3) | (mus > hi + 1e-3)] >= 0.5 * floor)  # and not much more
    res = search(problem, 9.2, method="newton", tol=1e-10)
    assert res.converged
    near = [s.solution for s in cat.solutions if abs(s.solution.mu[0] - res.mu_f[0]) < 1e-7]
    assert len(near) == 1 and near[0].r == pytest.approx(res.shot.solution.r, rel=1e-9)


@pytest.mark.parametrize(("mu_f", "r"), [(-4.1905522, 16.4370), (3.6093266, 19.2919)])
def test_the_readme_lists_the_two_cheapest_4r_solutions(mu_f: float, r: float) -> None:
    # the README's table of the reduced 4R problem's periodic solutions (its two cheapest rows), recomputed
    # by a catalog over a short range around each
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    assert f"| {mu_f:.7f} | — | {r:.4f} |" in text
    arm3 = Arm.create(LINKS_4R[:3])
    task = wrist_task()
    problem = Problem.create(arm3, task, start_configuration(arm3, task, 1.0), cost="weighted",
                             weight_matrix=(np.eye(3) + 1.0).ravel())  # fmt: skip
    cat = catalog(problem, mu_min=mu_f - 0.1, mu_max=mu_f + 0.1, samples=41)
    near = [s.solution for s in cat.solutions if abs(s.solution.mu[0] - mu_f) < 1e-6]
    assert len(near) == 1 and near[0].homotopy_class is not None and near[0].homotopy_class.value is None
    assert near[0].r == pytest.approx(r, abs=1e-4)
