"""Tracking one periodic solution while a task or arm parameter moves (core._track, `redundancy-lab track`)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from redundancy_lab.app.cli import main
from redundancy_lab.core import (
    PAPER,
    Arm,
    CircleTask,
    Problem,
    RedundancyError,
    Track,
    TrackPoint,
    _shoot,
    catalog,
    fiber_coordinate,
    homotopy_class,
    shoot_many,
    start_configuration,
    track,
)
from redundancy_lab.core._fiber import fiber_coordinates
from redundancy_lab.core._track import CORRECTOR_TOLERANCE, SINGULAR_FRACTION, _singular_note

TIGHT = 1e-13
"""rtol = atol of the reference integration that checks the tracked points' E."""
INTEGRATION_ERROR = 2e-9
"""Largest gap between E at the default tolerance and at TIGHT measured at Task 1's roots of classes −2…+2."""


def _problem(
    radius: float = 1.0, center: float = 6.0, *, arm: Arm | None = None, cost: str = "velocity", **ik: object
) -> Problem:
    arm = PAPER.arm() if arm is None else arm
    task = CircleTask.create(radius, center)
    theta1 = ik.get("theta1", PAPER.theta1_ab)
    elbow = str(ik.get("elbow", "up"))
    return Problem.create(arm, task, start_configuration(arm, task, theta1, elbow=elbow), cost=cost)


def _at(problem: Problem, radius: float, center: float) -> Problem:
    """The same arm, cost and θ₁/elbow start at another circle."""
    return _problem(radius, center, arm=problem.arm, cost=problem.cost, theta1=problem.theta0[0])


def _tight_E(problem: Problem, mu: float) -> float:
    saved = _shoot.TOLERANCE
    try:
        _shoot.TOLERANCE = TIGHT
        return float(shoot_many(problem, np.array([mu])).E[0])
    finally:
        _shoot.TOLERANCE = saved


def _assert_periodic_and_same_class(path: Track, klass: int) -> None:
    assert path.homotopy_class == klass
    assert [q.solution.homotopy_class.value for q in path.points] == [klass] * len(path.points)
    assert all(q.solution.E <= CORRECTOR_TOLERANCE for q in path.points)
    params = path.param_values
    assert np.all(np.diff(params) * np.sign(path.to - path.start) > 0)  # no fold: p moves one way


def _catalog_solution(problem: Problem, klass: int) -> float:
    found = catalog(problem).by_class(klass)
    assert len(found) == 1, found
    return float(found[0].solution.mu[0])


@pytest.fixture(scope="module", params=[(0.0, 0), (5.0, -1)], ids=["A", "B"])
def a_or_b(request: pytest.FixtureRequest) -> tuple[float, int, Track, Track]:
    """Solution A (μ₀ = 0, class 0) or B (μ₀ = 5, class −1): C 6 → 5.5, then R 1 → 1.5 at C = 5.5."""
    mu0, klass = request.param
    first = track(_problem(), "center", 5.5, mu0=mu0)
    second = track(_problem(1.0, 5.5), "radius", 1.5, mu0=first.points[-1].solution.mu[0])
    return mu0, klass, first, second


def test_a_and_b_keep_their_class_and_stay_periodic(a_or_b: tuple[float, int, Track, Track]) -> None:
    _, klass, first, second = a_or_b
    for path, to in ((first, 5.5), (second, 1.5)):
        assert path.complete and path.events == ()
        assert path.points[-1].param == to
        _assert_periodic_and_same_class(path, klass)
    assert second.points[0].solution.mu[0] == pytest.approx(
        first.points[-1].solution.mu[0], abs=1e-9
    )  # the second leg starts where the first ended


def test_endpoint_is_the_direct_solution_at_the_final_task(a_or_b: tuple[float, int, Track, Track]) -> None:
    _, klass, first, second = a_or_b
    for path, final in ((first, _problem(1.0, 5.5)), (second, _problem(1.5, 5.5))):
        end = path.points[-1]
        assert end.solution.mu[0] == pytest.approx(_catalog_solution(final, klass), abs=1e-7)
        assert homotopy_class(final, end.solution.mu[0]).value == klass
        assert np.allclose(end.solution.theta0, final.theta0, atol=1e-12)
        assert (
            _tight_E(final, end.solution.mu[0]) <= CORRECTOR_TOLERANCE + INTEGRATION_ERROR
        )  # periodic in truth, not only to the integrator


def test_forward_then_back_returns_to_the_start() -> None:
    forward = track(_problem(), "center", 5.5, mu0=5.0)
    back = track(_problem(1.0, 5.5), "center", 6.0, mu0=forward.points[-1].solution.mu[0])
    assert back.complete and back.homotopy_class == forward.homotopy_class == -1
    assert back.points[-1].solution.mu[0] == pytest.approx(forward.points[0].solution.mu[0], abs=1e-7)


def test_stepping_r_does_not_turn_class_2_into_class_3() -> None:
    """The issue's regression: R 1.2 → 1.3 from the class-+2 solution at the A/B start."""
    start = _problem(1.2)
    mu2 = _catalog_solution(start, 2)
    path = track(start, "radius", 1.3, mu0=mu2, method="newton", steps=1)
    assert path.complete
    _assert_periodic_and_same_class(path, 2)
    assert path.points[-1].solution.mu[0] == pytest.approx(_catalog_solution(_problem(1.3), 2), abs=1e-7)


def test_towards_the_workspace_edge_the_branch_is_lost_not_swapped() -> None:
    """C = 6 and R → 1.6: the circle reaches the arm's full reach 7.5 at R = 1.5."""
    path = track(_problem(), "radius", 1.6, mu0=0.0)
    assert not path.complete
    assert [e.kind for e in path.events] == ["lost"]
    assert 1.49 < path.events[0].param < 1.5
    assert "no step down to" in path.events[0].reason
    assert "runs into a singular configuration" in path.events[0].reason  # the arm stretched at t = 1/2
    assert path.points[-1].solution.min_singular_value < SINGULAR_FRACTION * path.points[0].solution.min_singular_value
    assert {q.solution.homotopy_class.value for q in path.points} == {0}
    assert all(q.solution.E <= CORRECTOR_TOLERANCE for q in path.points)


def test_a_branch_that_meets_a_singular_configuration_says_so() -> None:
    """l₁ → l₂ = 2.5: solution A's motion comes ever closer to aligning all three links (σ_min(J) → 0), and the
    branch is lost there; the reason names it (and where), not only the last failed corrector step."""
    path = track(_problem(), "link1", 2.5, mu0=0.0)
    assert not path.complete
    (event,) = path.events
    assert event.kind == "lost" and 2.5 < event.param < 2.51
    assert "σ_min(J) along the solution fell from" in event.reason and "singular configuration" in event.reason
    assert all(q.solution.homotopy_class.value == 0 for q in path.points)


def test_a_branch_lost_elsewhere_does_not_blame_a_singularity() -> None:
    """The note is only for a σ_min(J) that collapsed: none on a healthy branch (R 1 → 1.2, σ_min barely moves)."""
    path = track(_problem(), "radius", 1.2, mu0=0.0)
    assert path.complete
    assert _singular_note(list(path.points), "radius") == ""
    assert "singular configuration" in _singular_note([path.points[0], _squeezed(path.points[-1])], "radius")


def _squeezed(point: TrackPoint) -> TrackPoint:
    """``point`` with its σ_min(J) at 1 % of the seed's."""
    return dataclasses.replace(
        point, solution=dataclasses.replace(point.solution, min_singular_value=0.01 * point.solution.min_singular_value)
    )


def test_hold_s_keeps_the_fiber_coordinate() -> None:
    start = _problem()
    s0 = fiber_coordinate(start.arm, start.task, start.theta0)
    path = track(start, "radius", 1.1, mu0=0.0, hold="s")
    assert path.complete and path.hold == "s"
    _assert_periodic_and_same_class(path, 0)
    for q in path.points:
        task = CircleTask.create(q.param, 6.0)
        assert float(fiber_coordinates(start.arm, task.start_point, q.solution.theta0[None, :])[0]) == pytest.approx(
            s0, abs=1e-12
        )
    # a different start from θ₁ held: the class-0 solution at R = 1.1 is not the same μ
    held_theta1 = track(start, "radius", 1.1, mu0=0.0)
    assert abs(held_theta1.points[-1].solution.mu[0] - path.points[-1].solution.mu[0]) > 1e-3


def test_a_link_length_moves() -> None:
    path = track(_problem(), "link1", 3.1, mu0=0.0)
    assert path.complete
    _assert_periodic_and_same_class(path, 0)
    longer = _problem(arm=Arm.create((3.1, 2.5, 2.0)))
    assert path.points[-1].solution.mu[0] == pytest.approx(_catalog_solution(longer, 0), abs=1e-7)


# A task with a fold: kinetic cost, unequal masses, elbow down. At C = 4.95 the class-0 solutions near μ = 0
# are three (the catalog's 0.0193, 0.0461, 0.1256); as C grows the first two meet at a fold and vanish.
FOLD_ARM = ((2.21, 2.87, 2.14), (0.24, 1.71, 0.38))
FOLD_START = {"theta1": -0.735, "elbow": "down"}


FloatLike = float | np.ndarray


def _fold_problem(center: float) -> Problem:
    return _problem(1.716, center, arm=Arm.create(*FOLD_ARM), cost="kinetic", **FOLD_START)


@pytest.fixture(scope="module")
def fold_roots() -> list[float]:
    roots = [s.solution.mu[0] for s in catalog(_fold_problem(4.95), mu_min=-1.0, mu_max=1.0).by_class(0)]
    assert len(roots) == 3
    return roots


@pytest.fixture(scope="module")
def fold_stop() -> Track:
    return track(_fold_problem(4.95), "center", 5.05, mu0=-0.5)


@pytest.fixture(scope="module")
def fold_turn() -> Track:
    return track(_fold_problem(4.95), "center", 5.05, mu0=-0.5, at_fold="turn")


def _fiber_offset(center: float, mu: FloatLike) -> np.ndarray:
    problem = _fold_problem(center)
    s0 = fiber_coordinate(problem.arm, problem.task, problem.theta0)
    theta1 = shoot_many(problem, np.atleast_1d(np.asarray(mu, dtype=float))).theta1
    return (fiber_coordinates(problem.arm, problem.task.start_point, theta1) - s0 + math.pi) % (2 * math.pi) - math.pi


def test_fold_is_reported_and_located(fold_stop: Track, fold_roots: list[float]) -> None:
    assert fold_stop.points[0].solution.mu[0] == pytest.approx(
        fold_roots[0], abs=1e-7
    )  # the paper's search from −0.5 finds the first
    assert not fold_stop.complete
    assert [e.kind for e in fold_stop.events] == ["fold"]
    fold = fold_stop.events[0]
    assert 4.95 < fold.param < 5.0
    assert fold_stop.points[-1].param == fold.param  # the last point is the fold itself
    assert {q.solution.homotopy_class.value for q in fold_stop.points} == {0}
    # independently, to 1e-6 in C: just before the fold δ(μ) still changes sign near the fold's μ, just after it does not
    window = (fold.mu - 0.01, fold.mu + 0.01)
    side = math.copysign(1.0, float(_fiber_offset(fold.param, fold.mu + 0.01)[0]))
    for offset, crosses in ((-1e-6, True), (1e-6, False)):
        lowest = minimize_scalar(
            lambda m, c=fold.param + offset: side * float(_fiber_offset(c, m)[0]),
            bounds=window,
            method="bounded",
            options={"xatol": 1e-10},
        )
        assert bool(lowest.fun < 0) == crosses, (offset, lowest.fun)


def test_turning_at_the_fold_reaches_the_neighbouring_solution(
    fold_turn: Track, fold_stop: Track, fold_roots: list[float]
) -> None:
    assert [e.kind for e in fold_turn.events] == ["fold"]
    assert fold_turn.events[0].param == pytest.approx(fold_stop.events[0].param, abs=1e-9)
    assert {q.solution.homotopy_class.value for q in fold_turn.points} == {0}  # the class does stay the same round the turn
    end = fold_turn.points[-1]
    assert end.param == 4.95 and not fold_turn.complete  # back at the starting C after one turn
    assert end.solution.mu[0] == pytest.approx(fold_roots[1], abs=1e-7)  # on the other branch: the neighbouring class-0 solution
    p = fold_turn.param_values
    k = int(np.argmax(p))
    assert np.all(np.diff(p[: k + 1]) > 0) and np.all(np.diff(p[k:]) < 0)  # out to the fold, then back


def test_bad_input() -> None:
    problem = _problem()
    with pytest.raises(RedundancyError, match="param must be one of"):
        track(problem, "mass1", 2.0)
    with pytest.raises(RedundancyError, match="at_fold must be one of"):
        track(problem, "radius", 1.1, at_fold="jump")
    with pytest.raises(RedundancyError, match="differ from the current radius"):
        track(problem, "radius", 1.0)
    with pytest.raises(RedundancyError, match="does not close the cycle"):
        track(_fold_problem(4.95), "center", 5.0, mu0=0.05)  # the paper's iteration stalls there (a trap)
    arm4 = Arm.create((2.0, 2.0, 1.5, 1.0))
    task = CircleTask.create(1.0, 4.0)
    four = Problem.create(arm4, task, start_configuration(arm4, task, [0.3, 0.2], elbow="up"))
    with pytest.raises(RedundancyError, match="3 links"):
        track(four, "radius", 1.1)


def test_cli_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["track", "--param", "center", "--to", "5.9", "--mu0", "5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["complete"] is True and out["events"] == [] and out["homotopy_class"] == -1
    assert {"param", "mu_f", "r", "E", "homotopy_class"} <= set(out["points"][0])
    assert out["points"][-1]["param"] == 5.9
    assert all(q["homotopy_class"] == -1 and q["E"] <= CORRECTOR_TOLERANCE for q in out["points"])


def test_cli_fold_json_and_text(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["track", "--links", "2.21,2.87,2.14", "--masses", "0.24,1.71,0.38", "--radius", "1.716", "--center", "4.95"]
    args += ["--cost", "kinetic", "--theta1", "-0.735", "--elbow", "down", "--mu0", "-0.5", "--param", "center", "--to", "5.05"]
    assert main([*args, "--json"]) == 1  # stopped at the fold: --to not reached
    out = json.loads(capsys.readouterr().out)
    assert [e["kind"] for e in out["events"]] == ["fold"]
    assert set(out["events"][0]) >= {"kind", "param", "reason"}
    assert 4.95 < out["events"][0]["param"] < 5.0
    assert main([*args, "--steps", "40"]) == 1
    text = capsys.readouterr().out
    assert "fold at center = 4.98" in text and "did not reach center = 5.05" in text
    assert main([*args, "--at-fold", "turn"]) == 1
    assert "came back to center = 4.95 on another branch" in capsys.readouterr().out


def test_cli_hold_s_and_bad_input(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["track", "--param", "radius", "--to", "1.05", "--hold-s", "-1.0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["hold"] == "s" and out["complete"] is True
    assert main(["track", "--param", "radius", "--to", "1.05", "--hold-s", "-1", "--theta1", "0.5"]) == 2
    assert "not both" in capsys.readouterr().err
    assert main(["track", "--param", "radius", "--to", "nan"]) == 2
    assert "finite" in capsys.readouterr().err
    four_links = ["--links", "2,2,1.5,1", "--center", "4", "--theta1", "0.3,0.2"]
    assert main(["track", "--param", "radius", "--to", "1.2", *four_links]) == 2
    assert "3 links" in capsys.readouterr().err
