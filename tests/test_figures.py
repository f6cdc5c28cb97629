"""The plotly figure builders: content, gaps, colours per class, titles and units."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from redundancy_lab.app import figures
from redundancy_lab.app.dashboard._trajectories import cost_rate, joint_trajectories_csv, stroboscope_csv
from redundancy_lab.core import Arm, CircleTask, Problem, Sweep, homotopy_class, search, shoot, sweep, trajectory
from redundancy_lab.core._fiber import fiber_curve


@pytest.fixture(autouse=True)
def validated(monkeypatch: pytest.MonkeyPatch) -> None:
    """Build every figure with plotly's validation on (the dashboard skips it for speed)."""
    monkeypatch.setattr(figures, "VALIDATE", True)


@pytest.fixture(scope="module")
def small_sweep(problem_ab: Problem) -> Sweep:
    return sweep(problem_ab, samples=65)


@pytest.fixture(scope="module")
def solutions(problem_ab: Problem) -> list[figures.Solution]:
    out = []
    for label, mu0, klass in (("A", 0.0, 0), ("B", 5.0, -1)):
        res = search(problem_ab, mu0)
        _, theta, _, _ = trajectory(problem_ab, res.mu_f, samples=121)
        out.append(figures.Solution(label, float(res.mu_f[0]), res.shot.solution.E, res.shot.solution.r, klass, theta))
    return out


def _with_failures(sw: Sweep, idx: list[int]) -> Sweep:
    status = sw.shots.status.copy()
    status[idx] = 3
    E = sw.shots.E.copy()
    E[idx] = np.nan
    return dataclasses.replace(sw, shots=dataclasses.replace(sw.shots, status=status, E=E))


def test_sweep_figure_has_both_curves_units_and_the_inputs(problem_ab: Problem, small_sweep: Sweep, solutions: list) -> None:
    fig = figures.sweep_figure(small_sweep, problem_ab, mu0=0.0, solutions=solutions, selected="A", search_mu_f=-0.0345)
    names = [t.name for t in fig.data]
    assert names[:2] == ["E(μ)", "r(μ)"]
    assert len(fig.data[0].x) == 65
    assert "E [rad]" in fig.layout.yaxis.title.text and "rad²/s" in fig.layout.yaxis2.title.text
    assert "μ" in fig.layout.xaxis2.title.text
    title = fig.layout.title.text
    assert "R=1" in title and "C=6" in title and "θ(t₀)=(0.785" in title and "65 samples" in title
    meta = fig.layout.meta
    assert meta["kind"] == "sweep" and meta["valid"] and meta["R"] == 1.0 and meta["search_mu_f"] == -0.0345
    assert [s["label"] for s in meta["solutions"]] == ["A", "B"]
    assert "class 0" in names and "class -1" in names  # one legend entry per class


def test_failed_samples_are_gaps_and_marked(problem_ab: Problem, small_sweep: Sweep) -> None:
    sw = _with_failures(small_sweep, [10, 11, 40])
    fig = figures.sweep_figure(sw, problem_ab)
    E = np.asarray(fig.data[0].y, dtype=float)
    assert np.isnan(E[[10, 11, 40]]).all() and np.isfinite(np.delete(E, [10, 11, 40])).all()
    assert fig.data[0].connectgaps is False
    failed = next(t for t in fig.data if t.name.startswith("failed shots"))
    assert len(failed.x) == 3 and "blew up" in failed.hovertext[0]
    assert fig.layout.meta["failed"] == 3


def test_one_colour_per_class_in_every_figure(problem_ab: Problem, small_sweep: Sweep, solutions: list) -> None:
    sw = figures.sweep_figure(small_sweep, problem_ab, solutions=solutions)
    curve = fiber_curve(problem_ab.arm, problem_ab.task.start_point, samples=91)
    ph = figures.phase_figure(problem_ab, [("fiber at t₀", curve.theta)], solutions=solutions, selected="A")
    for sol in solutions:
        color = figures.class_color(sol.homotopy_class)
        assert any(t.marker.color == color for t in sw.data if t.text == (sol.label,))
        assert any(t.line.color == color for t in ph.data if t.name and t.name.startswith(sol.label))
    assert figures.class_color(0) != figures.class_color(1) != figures.class_color(-1)
    assert figures.class_color(None) == figures.UNKNOWN_CLASS_COLOR
    assert figures.class_rgb(0) == (31, 119, 180)


def test_phase_portrait_wraps_angles_without_false_lines(problem_ab: Problem, solutions: list) -> None:
    curve = fiber_curve(problem_ab.arm, problem_ab.task.start_point, samples=91)
    fig = figures.phase_figure(problem_ab, [("fiber at t₀", curve.theta)], solutions=solutions, point=(0.1, 0.2), time=0.5)
    b = next(t for t in fig.data if t.name.startswith("B"))
    x = np.asarray(b.x, dtype=float)
    finite = x[np.isfinite(x)]
    assert finite.min() >= -math.pi and finite.max() <= math.pi
    steps = np.abs(np.diff(x))
    assert np.nanmax(steps) < math.pi  # every jump across ±π was cut with a NaN
    assert fig.layout.xaxis.title.text == "θ₃ [rad]" and fig.layout.yaxis.title.text == "θ₂ [rad]"
    assert any(t.name == "θ(t), t=0.50" for t in fig.data)


def test_history_figure_uses_a_log_axis_for_h(problem_ab: Problem) -> None:
    res = search(problem_ab, 0.0)
    fig = figures.history_figure(res, problem_ab, mu0=0.0, sigma=0.5, method="paper", tol=1e-8)
    assert fig.layout.yaxis.type == "log" and "H<sub>k</sub>" in fig.layout.yaxis.title.text
    assert "σ<sub>k</sub>" in fig.layout.yaxis2.title.text and fig.layout.xaxis2.title.text == "iteration k"
    assert "_" not in fig.layout.yaxis.title.text + fig.data[0].name + fig.data[1].name  # subscripts rendered, no "H_k"
    H = np.array([h.H for h in res.history])
    decades = math.log10(H.max()) - math.log10(max(H.min(), 1e-300))
    assert decades / fig.layout.yaxis.dtick <= figures.MAX_LOG_TICKS + 1  # readable: at most a few labelled decades
    assert fig.layout.yaxis.minor.showgrid is False
    assert len(fig.data[0].x) == res.iterations + 1 and "converged" in fig.layout.title.text


def test_invalid_figure_says_why(problem_ab: Problem) -> None:
    fig = figures.invalid_figure("sweep", "E(μ) and r(μ)", "the circle leaves the workspace")
    assert fig.layout.meta["valid"] is False and "leaves the workspace" in fig.layout.annotations[0].text
    assert "invalid input" in fig.layout.title.text


def test_unvalidated_figures_equal_validated_ones(problem_ab: Problem, small_sweep: Sweep, solutions: list) -> None:
    checked = figures.sweep_figure(small_sweep, problem_ab, mu0=0.0, solutions=solutions).to_plotly_json()
    figures.VALIDATE = False
    quick = figures.sweep_figure(small_sweep, problem_ab, mu0=0.0, solutions=solutions).to_plotly_json()
    assert [t["name"] for t in quick["data"]] == [t["name"] for t in checked["data"]]
    assert quick["layout"]["meta"] == checked["layout"]["meta"]


def test_lifting_and_local_figures_and_html(problem_ab: Problem) -> None:
    s = np.linspace(-0.77, -0.77 + 2 * math.pi, 40)
    curve = figures.ClassCurve(0, s, np.sin(s), 3 + np.cos(s), np.abs(np.sin(s)) + 1e-3)
    fig = figures.lifting_figure([curve], problem_ab, s_now=-0.77)
    x = np.asarray(fig.data[0].x, dtype=float)
    assert np.isnan(x).sum() == 1 and np.nanmax(np.abs(x)) <= math.pi
    loc = figures.local_figure([1, 2, 3], [0.01, 0.02, 0.03], [1e-12, 2e-12, 3e-12], problem_ab, gradient="none")
    assert loc.layout.yaxis.type == "log"
    html = figures.to_html(loc)
    assert "<html>" in html[:200] and "plotly" in html.lower() and len(html) > 1_000_000


def test_lifting_figure_marks_the_folds_on_the_mu_row(problem_ab: Problem) -> None:
    """A path through two folds runs back in s; each fold is a marker on the μ_f row at its (wrapped) s."""
    s = np.concatenate([np.linspace(2.0, 3.6, 20), np.linspace(3.6, 3.5, 5), np.linspace(3.5, 2.0 + 2 * math.pi, 30)])
    curve = figures.ClassCurve(-1, s, np.cos(s), 3 + np.sin(s), folds=((3.6, 1.0), (3.5, -1.0)))
    fig = figures.lifting_figure([curve], problem_ab)
    markers = [t for t in fig.data if (t.name or "").endswith(": folds")]
    assert len(markers) == 1
    marker = markers[0]
    assert marker.yaxis == fig.data[0].yaxis  # the μ_f row
    np.testing.assert_allclose(marker.x, [3.6 - 2 * math.pi, 3.5 - 2 * math.pi])
    np.testing.assert_allclose(marker.y, [1.0, -1.0])
    assert all("turns back in s" in text for text in marker.hovertext)


@pytest.fixture(scope="module")
def classed(problem_ab: Problem) -> list[figures.Solution]:
    """Solutions from two starts with their class computed by the core (not typed in)."""
    out = []
    for label, mu0 in (("A", 0.0), ("B", 5.0), ("C", -5.0)):
        res = search(problem_ab, mu0, method="newton")
        assert res.converged
        t, theta, _, _ = trajectory(problem_ab, res.mu_f, samples=241)
        klass = homotopy_class(problem_ab, res.shot).value
        out.append(figures.Solution(label, float(res.mu_f[0]), res.shot.solution.E, res.shot.solution.r, klass, theta, t=t))
    return out


def test_winding_words() -> None:
    assert figures.winding_words(1) == "class +1: winds once counter-clockwise"
    assert figures.winding_words(-2) == "class -2: winds twice clockwise"
    assert figures.winding_words(3) == "class +3: winds 3 times counter-clockwise"
    assert figures.winding_words(0) == "class 0: does not wind around it"
    assert "not known" in figures.winding_words(None)


def test_accumulated_winding_ends_at_the_class_the_core_computes(classed: list[figures.Solution]) -> None:
    assert {s.homotopy_class for s in classed} - {None}, "the starts should give classified solutions"
    for sol in classed:
        assert sol.theta is not None
        turns = figures.winding_turns(sol.theta)
        assert turns.shape == (len(sol.theta),) and turns[0] == 0.0
        assert sol.homotopy_class is not None
        assert abs(turns[-1] - sol.homotopy_class) < 1e-6


def test_phase_portrait_teaches_homotopy(problem_ab: Problem, classed: list[figures.Solution]) -> None:
    curve = fiber_curve(problem_ab.arm, problem_ab.task.start_point, samples=91)
    fig = figures.phase_figure(
        problem_ab,
        [("fiber at t₀", curve.theta)],
        solutions=classed,
        selected="A",
        compare="B",
        point=(0.1, 0.2),
        compare_point=(0.3, -0.4),
        time=0.5,
    )
    meta = fig.layout.meta
    # The stretched configuration is marked at the origin.
    star = next(t for t in fig.data if t.name.startswith("★ stretched"))
    assert star.x == (0.0,) and star.y == (0.0,) and meta["stretched"] == [0.0, 0.0]
    # Each loop has direction arrows, pointing the way t runs along the loop.
    for sol in classed:
        assert meta["arrows"][sol.label] >= 3
    arrows = [a for a in fig.layout.annotations if a.name == "direction"]
    assert len(arrows) == sum(meta["arrows"].values())
    sol = classed[0]
    assert sol.theta is not None
    loop = figures.wrap_angle(sol.theta[:, [2, 1]])
    for a in arrows[: meta["arrows"]["A"]]:
        head = int(np.argmin(np.hypot(loop[:, 0] - a.x, loop[:, 1] - a.y)))
        tail = int(np.argmin(np.hypot(loop[:, 0] - a.ax, loop[:, 1] - a.ay)))
        assert 0 < (head - tail) % (len(loop) - 1) < len(loop) // 4  # the head is a little later in t (the loop closes)
    for a in arrows:  # long enough that plotly draws it with its head (it leaves a short one out)
        assert math.hypot(a.x - a.ax, a.y - a.ay) >= figures.ARROW_LENGTH - 1e-12
    # A winding label on each loop, in words.
    notes = [a for a in fig.layout.annotations if a.name == "winding label"]
    assert len(notes) == len(classed)
    for sol in classed:
        words = figures.winding_words(sol.homotopy_class)
        note = next(a for a in notes if a.hovertext.startswith(f"{sol.label} ·"))
        assert note.hovertext == meta["labels"][sol.label] == f"{sol.label} · {words}"
        if sol.label in ("A", "B"):  # selected and compared: the whole sentence on the plot
            assert words in note.text
        else:  # the others: the class and one arrow per turn, the sentence on hover
            assert sol.homotopy_class is not None
            k = sol.homotopy_class
            assert note.text.count("↺" if k > 0 else "↻") == abs(k) if k else "no turn" in note.text
    # Selected bold, compared dashed, the others faded.
    lines = {t.name.split(" ", 1)[0]: t for t in fig.data if t.name[:1] in "ABC" and t.mode == "lines"}
    assert lines["A"].line.width > lines["B"].line.width > lines["C"].line.width
    assert lines["A"].opacity == 1.0 and lines["B"].line.dash == "dash" and lines["C"].opacity < 0.5
    # A moving dot for the selected and for the compared solution.
    assert any(t.name == "θ(t), t=0.50" for t in fig.data)
    dot = next(t for t in fig.data if t.name == "B at t")
    assert dot.x[0] == pytest.approx(0.3) and dot.y[0] == pytest.approx(-0.4)


def test_winding_figure_reads_the_class_off_as_a_count(problem_ab: Problem, classed: list[figures.Solution]) -> None:
    fig = figures.winding_figure(problem_ab, classed, selected="B", time=0.25)
    ends = fig.layout.meta["ends"]
    for sol in classed:
        assert sol.homotopy_class is not None and round(ends[sol.label]) == sol.homotopy_class
    widths = {t.name.split(":", 1)[0]: t.line.width for t in fig.data}
    assert all(t.name.endswith(" turns") for t in fig.data)
    assert widths["B"] > widths["A"] and widths["B"] > widths["C"]
    whole = sorted(s.y0 for s in fig.layout.shapes if s.y0 == s.y1)
    assert whole == list(range(int(whole[0]), int(whole[-1]) + 1)) and 0 in whole  # a line at every whole turn
    assert fig.layout.yaxis.dtick == 1 and "turns" in fig.layout.yaxis.title.text
    assert any(s.x0 == 0.25 for s in fig.layout.shapes)


def test_log_ticks_label_whole_decades_and_at_most_a_few() -> None:
    assert figures.log_ticks([1e-3, 1.0])["dtick"] == 1
    assert figures.log_ticks([1e-16, 1.0])["dtick"] == 3  # 16 decades in labels every 3
    assert figures.log_ticks([])["dtick"] == 1


def test_traps_use_a_colour_no_class_uses(problem_ab: Problem, small_sweep: Sweep) -> None:
    fig = figures.sweep_figure(small_sweep, problem_ab, traps=[(0.5, 1.0)])
    trap = next(t for t in fig.data if t.name.startswith("traps"))
    assert trap.marker.color == figures.TRAP_COLOR
    assert figures.TRAP_COLOR not in {figures.class_color(k) for k in range(-50, 51)} | {figures.UNKNOWN_CLASS_COLOR}
    assert figures.PLOT_CONFIG["displayModeBar"] is False  # the dashboard hides the mode bar that covered the titles


def test_invalid_figure_in_plain_words_keeps_the_detail_on_hover() -> None:
    fig = figures.invalid_figure("sweep", "E(μ)", "the circle leaves the workspace", plain="Try a smaller radius R.")
    note = fig.layout.annotations[0]
    assert "Try a smaller radius R." in note.text and "leaves" not in note.text
    assert note.hovertext == "the circle leaves the workspace" and fig.layout.meta["message"] == note.hovertext


# Joint trajectories (Figs. 3, 5, 6) and the stroboscope (Fig. 7). ---------------------------

SAMPLES = 241  # the dashboard's TRAJECTORY_SAMPLES


def _joint(problem: Problem, mu: float, label: str, klass: int | None) -> figures.JointTrajectory:
    t, theta, theta_dot, _ = trajectory(problem, mu, samples=SAMPLES)
    motion, potential = cost_rate(problem, theta, theta_dot)
    return figures.JointTrajectory(label, klass, t, theta, theta_dot, motion, potential, mu=mu, r=shoot(problem, mu).solution.r)


@pytest.fixture(scope="module")
def a_and_b(problem_ab: Problem) -> list[figures.JointTrajectory]:
    out = []
    for label, mu0 in (("A", 0.0), ("B", 5.0)):
        res = search(problem_ab, mu0)
        assert res.converged
        klass = homotopy_class(problem_ab, res.mu_f).value
        out.append(_joint(problem_ab, float(res.mu_f[0]), label, klass))
    return out


def _traces(fig: object, solution: str, quantity: str) -> list:
    return [t for t in fig.data if t.meta and t.meta.get("solution") == solution and t.meta.get("quantity") == quantity]  # type: ignore[attr-defined]


def test_joint_trajectories_draw_theta_its_derivative_and_p_of_both_solutions(
    problem_ab: Problem, a_and_b: list[figures.JointTrajectory]
) -> None:
    a, b = a_and_b
    fig = figures.joint_trajectories_figure(a, b, problem=problem_ab)
    n = problem_ab.arm.n
    for traj, dash in ((a, "solid"), (b, "dash")):
        thetas = sorted(_traces(fig, traj.label, "theta"), key=lambda tr: tr.meta["joint"])
        rates = sorted(_traces(fig, traj.label, "theta_dot"), key=lambda tr: tr.meta["joint"])
        assert len(thetas) == n and len(rates) == n
        t = np.asarray(thetas[0].x, dtype=float)
        assert t[0] == problem_ab.task.t0 and t[-1] == problem_ab.task.t1 and len(t) == SAMPLES
        theta = np.column_stack([np.asarray(tr.y, dtype=float) for tr in thetas])
        theta_dot = np.column_stack([np.asarray(tr.y, dtype=float) for tr in rates])
        # θ̇ drawn is the derivative of θ drawn (central differences, O(h²) with h = 1/240)
        fd = np.gradient(theta, t, axis=0, edge_order=2)
        assert np.max(np.abs(fd - theta_dot)) < 2e-3 * np.max(np.abs(theta_dot)), np.max(np.abs(fd - theta_dot))
        # the period closes: θ(t₁) = θ(t₀) (E < 1e-8 at μ_f)
        assert np.sum(np.abs(theta[-1] - theta[0])) < 1e-7
        # colours: the class colour's shades, the compared one dashed
        shades = figures.joint_shades(figures.class_color(traj.homotopy_class), n)
        assert [tr.line.color for tr in thetas] == shades and {tr.line.dash for tr in thetas} == {dash}
        p, motion, potential = (
            np.asarray(_traces(fig, traj.label, q)[0].y, dtype=float) for q in ("p", "p_motion", "p_potential")
        )
        assert np.allclose(motion + potential, p, rtol=0, atol=1e-12)
        assert np.allclose(motion, 0.5 * np.sum(theta_dot**2, axis=1), rtol=1e-12)  # velocity cost: ½‖θ̇‖²
        assert np.all(potential == 0.0)
        # ∫p dt of the drawn samples is the integrator's r
        listed = next(s for s in fig.layout.meta["solutions"] if s["label"] == traj.label)
        assert abs(listed["r_trapezoid"] - traj.r) < 1e-4 * traj.r, (listed["r_trapezoid"], traj.r)
    assert fig.layout.meta["kind"] == "trajectories"
    assert [s["role"] for s in fig.layout.meta["solutions"]] == ["selected", "compare"]
    assert "t [s]" in fig.layout.xaxis3.title.text and "rad²/s²" in fig.layout.yaxis3.title.text
    alone = figures.joint_trajectories_figure(a, a, problem=problem_ab)  # comparing with itself draws it once
    assert len(alone.data) == 2 * n + 3


def test_joint_trajectories_of_the_kinetic_energy_solution(problem_ab_kinetic: Problem) -> None:
    res = search(problem_ab_kinetic, 0.0)
    assert res.converged
    traj = _joint(problem_ab_kinetic, float(res.mu_f[0]), "K", 0)
    fig = figures.joint_trajectories_figure(traj, problem=problem_ab_kinetic)
    motion = np.asarray(_traces(fig, "K", "p_motion")[0].y, dtype=float)
    arm = problem_ab_kinetic.arm
    expected = [0.5 * v @ arm.inertia(q) @ v for q, v in zip(traj.theta, traj.theta_dot, strict=True)]
    assert np.allclose(motion, expected, rtol=1e-12)
    assert abs(fig.layout.meta["solutions"][0]["r_trapezoid"] - res.shot.solution.r) < 1e-4 * res.shot.solution.r
    assert "mass·length²/s²" in fig.layout.yaxis3.title.text


def test_the_potential_part_is_rho_g_and_the_parts_integrate_to_r(arm: Arm, task1: CircleTask, theta0_ab: np.ndarray) -> None:
    rho = -0.5
    problem = Problem.create(arm, task1, theta0_ab, rho=rho, potential="manipulability")
    traj = _joint(problem, 0.3, "P", None)  # any μ: the parts do not need a periodic motion
    fig = figures.joint_trajectories_figure(traj, problem=problem, potential="manipulability")
    potential = np.asarray(_traces(fig, "P", "p_potential")[0].y, dtype=float)
    w = [math.sqrt(np.linalg.det(arm.jacobian(q) @ arm.jacobian(q).T)) for q in traj.theta]  # w = √det(JJᵀ)
    assert np.allclose(potential, rho * np.asarray(w), rtol=1e-10)
    p = np.asarray(_traces(fig, "P", "p")[0].y, dtype=float)
    motion = np.asarray(_traces(fig, "P", "p_motion")[0].y, dtype=float)
    assert np.allclose(p, motion + potential, rtol=0, atol=1e-12) and np.any(potential != 0)
    assert abs(fig.layout.meta["solutions"][0]["r_trapezoid"] - traj.r) < 1e-4 * abs(traj.r)
    assert fig.layout.meta["potential"] == "manipulability"
    assert any("ρg" in t.name and "no potential" not in t.name for t in _traces(fig, "P", "p_potential"))


def test_stroboscope_draws_the_arm_at_evenly_spaced_instants_on_the_task(
    problem_ab: Problem, a_and_b: list[figures.JointTrajectory]
) -> None:
    a, b = a_and_b
    lengths = problem_ab.arm.lengths
    fig = figures.stroboscope_figure(lengths, a, b, poses=12, problem=problem_ab)
    task = problem_ab.task
    for traj in (a, b):
        poses = _traces(fig, traj.label, "pose")
        assert len(poses) == 12 and fig.layout.meta["poses"][traj.label] == 12
        times = np.array([tr.meta["t"] for tr in poses])
        assert np.allclose(np.diff(times), (task.t1 - task.t0) / 12, atol=1e-12) and times[0] == task.t0
        for tr in poses:
            xy = np.column_stack([np.asarray(tr.x, dtype=float), np.asarray(tr.y, dtype=float)])
            assert xy.shape == (problem_ab.arm.n + 1, 2) and np.all(xy[0] == 0.0)  # from the base
            assert np.allclose(np.linalg.norm(np.diff(xy, axis=0), axis=1), lengths, atol=1e-12)  # rigid links
            assert abs(np.hypot(xy[-1, 0] - task.center, xy[-1, 1]) - task.radius) < 1e-6  # tip on the circle
            i = int(np.argmin(np.abs(traj.t - tr.meta["t"])))
            assert np.allclose(xy[1:], np.vstack(problem_ab.arm.joint_positions(traj.theta[i])[1:]), atol=1e-12)
        (tip,) = _traces(fig, traj.label, "tip_path")
        tx, ty = np.asarray(tip.x, dtype=float), np.asarray(tip.y, dtype=float)
        assert len(tx) == SAMPLES and abs(tx[-1] - tx[0]) + abs(ty[-1] - ty[0]) < 1e-6  # the path closes
        assert {tr.line.dash for tr in poses} == {"dash" if traj is b else "solid"}
        assert {tr.line.color for tr in poses} == {figures.class_color(traj.homotopy_class)}
    assert fig.layout.yaxis.scaleanchor == "x"  # to scale
    assert any(t.meta and t.meta.get("quantity") == "base" for t in fig.data)
    alone = figures.stroboscope_figure(lengths, a, problem=problem_ab)
    assert len([t for t in alone.data if t.meta and t.meta.get("quantity") == "pose"]) == figures.STROBE_POSES


def test_trajectory_csvs_hold_the_drawn_numbers_and_quote_labels(
    problem_ab: Problem, a_and_b: list[figures.JointTrajectory]
) -> None:
    import csv
    import io

    a, b = a_and_b
    hostile = dataclasses.replace(b, label='=HYPERLINK("x")<b>')
    rows = list(csv.reader(io.StringIO(joint_trajectories_csv([a, hostile]))))
    n = problem_ab.arm.n
    assert rows[0] == ["label", "homotopy_class", "mu_f", "t", "theta1", "theta2", "theta3",
                       "theta_dot1", "theta_dot2", "theta_dot3", "p", "p_motion", "p_potential"]  # fmt: skip
    body = rows[1:]
    assert len(body) == 2 * SAMPLES
    numbers = np.array([[float(c) for c in r[3:]] for r in body])
    for k, traj in enumerate((a, hostile)):
        part = numbers[k * SAMPLES : (k + 1) * SAMPLES]
        assert np.allclose(part[:, 0], traj.t, rtol=1e-11)
        assert np.allclose(part[:, 1 : 1 + n], traj.theta, rtol=1e-11, atol=1e-13)
        assert np.allclose(part[:, 1 + n : 1 + 2 * n], traj.theta_dot, rtol=1e-11, atol=1e-13)
        assert np.allclose(part[:, -3], traj.p, rtol=1e-11) and np.allclose(part[:, -2] + part[:, -1], part[:, -3], rtol=1e-11)
    assert body[SAMPLES][0] == '\'=HYPERLINK("x")<b>'  # quoted, the formula neutralised
    strobe = list(csv.reader(io.StringIO(stroboscope_csv(problem_ab.arm.lengths, [a], 12))))
    assert strobe[0][:6] == ["label", "homotopy_class", "pose", "t", "joint1_x", "joint1_y"] and strobe[0][-2:] == [
        "tip_x",
        "tip_y",
    ]
    fig = figures.stroboscope_figure(problem_ab.arm.lengths, a, problem=problem_ab)
    for row, tr in zip(strobe[1:], _traces(fig, "A", "pose"), strict=True):
        xy = np.array([float(c) for c in row[4:]]).reshape(-1, 2)
        assert float(row[3]) == pytest.approx(tr.meta["t"], abs=1e-12)
        assert np.allclose(xy[:, 0], tr.x, atol=1e-11) and np.allclose(xy[:, 1], tr.y, atol=1e-11)
    named = figures.joint_trajectories_figure(hostile, problem=problem_ab)
    assert all("<b>" not in t.name for t in named.data) and "&lt;b&gt;" in named.data[0].name
    page = figures.to_html(named)
    assert "&lt;b&gt;" in page and 'HYPERLINK(\\"x\\")<b>' not in page  # the label reaches the HTML page as text only


# 4 links: the μ-plane heat map and the joint loops. -------------------------------


@pytest.fixture(scope="module")
def problem4() -> Problem:
    from redundancy_lab.core import Arm, CircleTask, start_configuration

    arm = Arm.create((3.0, 2.5, 2.0, 1.0), (1.0, 1.0, 1.0, 1.0))
    task = CircleTask.create(1.0, 6.0)
    return Problem.create(arm, task, start_configuration(arm, task, (math.pi / 4, -0.8)))


@pytest.fixture(scope="module")
def catalog4(problem4: Problem):  # type: ignore[no-untyped-def]
    from redundancy_lab.core import catalog_nd

    return catalog_nd(problem4)


def test_mu_plane_heat_map_is_log_e_on_the_catalog_grid_with_the_roots_by_rank(problem4: Problem, catalog4) -> None:  # type: ignore[no-untyped-def]
    s = catalog4.samples
    grid = catalog4.mu.reshape(s, s, 2)
    mu1, mu2 = grid[:, 0, 0], grid[0, :, 1]
    E = catalog4.E.reshape(s, s).copy()
    E[3, 5] = np.nan  # a failed shot
    roots = [
        figures.Root(mu=(float(q.solution.mu[0]), float(q.solution.mu[1])), r=q.solution.r, rank=k)
        for k, q in enumerate(catalog4.solutions, 1)
    ]
    roots[0] = dataclasses.replace(roots[0], label="S1")
    fig = figures.mu_plane_figure(mu1, mu2, E, problem4, roots=roots[::-1], selected="S1", mu0=(0.0, 0.0))
    heat = fig.data[0]
    assert heat.type == "heatmap"
    z = np.array(heat.z, dtype=float)
    assert z.shape == (s, s)  # rows are μ₂, columns μ₁
    expected = np.log10(np.maximum(E, figures.PLANE_FLOOR)).T
    assert np.allclose(z[np.isfinite(expected)], expected[np.isfinite(expected)])
    assert math.isnan(z[5, 3])  # the failed shot is a gap, not a colour
    assert np.allclose(heat.x, mu1) and np.allclose(heat.y, mu2)
    assert heat.zmin == pytest.approx(np.nanmin(expected)) and heat.zmax == pytest.approx(np.nanmax(expected))
    assert all(t.startswith("10<sup>") for t in heat.colorbar.ticktext)
    markers = [t for t in fig.data[1:] if t.text is not None]
    assert [int(t.text[0]) for t in markers] == list(range(1, len(roots) + 1))  # drawn in rank order
    rs = [float(t.name.rsplit("r=", 1)[1]) for t in markers]
    assert rs == sorted(rs)  # rank 1 is the cheapest
    for t, q in zip(markers, catalog4.solutions, strict=True):
        assert t.x[0] == pytest.approx(q.solution.mu[0]) and t.y[0] == pytest.approx(q.solution.mu[1])
        i, j = int(np.argmin(np.abs(mu1 - q.solution.mu[0]))), int(np.argmin(np.abs(mu2 - q.solution.mu[1])))
        if t.text[0] in ("1", "2", "3"):  # the cheap roots (wide basins) sit in dark valleys of E
            assert expected[j, i] < np.nanpercentile(expected, 25)
    chosen = markers[0]
    assert chosen.marker.color == figures.SELECTED_ROOT_COLOR and chosen.marker.size > markers[1].marker.size
    meta = fig.layout.meta
    assert meta["kind"] == "plane" and meta["samples"] == [s, s] and len(meta["roots"]) == len(roots)
    assert "not defined for 4 links" in meta["classes"] and "ranked by r" in fig.layout.title.text
    with pytest.raises(ValueError, match="shape"):
        figures.mu_plane_figure(mu1, mu2, E[:, :-1], problem4)


def test_joint_loops_are_the_two_projections_of_each_periodic_loop(problem4: Problem, catalog4) -> None:  # type: ignore[no-untyped-def]
    sols = []
    for k, q in enumerate(catalog4.solutions[:3]):
        t, theta, _, _ = trajectory(problem4, q.solution.mu, samples=121)
        assert np.allclose(theta[0], theta[-1], atol=1e-6)  # a periodic solution: a closed loop
        sols.append(figures.Solution(f"S{k + 1}", float(q.solution.mu[0]), q.solution.E, q.solution.r, None, theta, t=t))
    at = sols[1].theta[40]
    fig = figures.joint_loops_figure(problem4, sols, selected="S2", compare="S3", point=at, time=0.33)
    loops = [t for t in fig.data if t.mode == "lines"]
    assert len(loops) == 2 * len(sols)
    for panel, (a, b) in enumerate(figures.LOOP_PAIRS):
        axis = "x" if panel == 0 else "x2"
        mine = [t for t in loops if t.xaxis == axis]
        for trace, sol in zip(mine, sols, strict=True):
            x = np.array(trace.x, dtype=float)
            y = np.array(trace.y, dtype=float)
            keep = np.isfinite(x)
            assert np.allclose(np.sort(x[keep]), np.sort(np.angle(np.exp(1j * sol.theta[:, a]))), atol=1e-9)
            assert np.allclose(np.sort(y[keep]), np.sort(np.angle(np.exp(1j * sol.theta[:, b]))), atol=1e-9)
        widths = {t.name.split()[1]: t.line.width for t in mine}
        assert widths["S2"] > widths["S3"] > widths["S1"]  # selected bold, compared dashed, the rest faded
        dots = [t for t in fig.data if t.xaxis == axis and t.name.startswith("θ(t),")]
        assert len(dots) == 1
        assert dots[0].x[0] == pytest.approx(np.angle(np.exp(1j * at[a]))) and dots[0].y[0] == pytest.approx(
            np.angle(np.exp(1j * at[b]))
        )
    assert fig.layout.xaxis.title.text.startswith("θ₃") and fig.layout.yaxis.title.text.startswith("θ₂")
    assert fig.layout.xaxis2.title.text.startswith("θ₄") and fig.layout.yaxis2.title.text.startswith("θ₃")
    ranks = fig.layout.meta["ranks"]
    assert ranks == {"S1": 1, "S2": 2, "S3": 3}  # ranked by r
