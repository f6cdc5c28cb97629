"""Every class's periodic optimum from one joint scan (issue 7, item 6): the same answers as class by class.

:func:`scan_classes` runs the scans of all classes in lockstep (one compiled call per round and
tolerance); each class's path must be ``continue_class``'s on the same s grid, to the corrector's
accuracy (follower lanes, so not bit for bit), and ``optimize_classes`` must give each class the
optimum ``optimize_start`` gives it, bit for bit (the same generators, run together or alone).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from redundancy_lab.core import Problem, RedundancyError, catalog, continue_class, optimize_classes, optimize_start, scan_classes
from redundancy_lab.core._optimum import SCAN_STEPS, SEARCH_TOL

from .helpers import assert_same_optimum


def _classes(listing) -> list[int]:
    return list(listing.classes)


def _same_record(p, q, path: str = "", *, exact: bool = True) -> None:
    """Field by field (into nested records such as a point's PeriodicSolution and HomotopyClass), NaN equal to NaN;
    numbers bit for bit, or (``exact=False``) to 1e-5 relative / 1e-10 absolute, except what the corrector's stopping
    decides: a residual E below its goal (checked by :func:`_same_path`), the goal itself (it scales with the accepted
    shot's DOP853 steps) and the iteration count (one more where E lands beside its goal); and what the accepted shot's
    step sequence decides, which last bits can change (an accept/reject of DOP853's controller that flips): its step
    count (``samples``) to 5 %, and σ_min, the smallest σ at those steps, to 2e-3 relative (a minimum sampled with
    steps h is off by up to ½σ''(h/2)²; measured on an AMD Zen 5: 166 against 163 steps, σ_min 1.9e-4 apart)."""
    for field in dataclasses.fields(p):
        x, y = getattr(p, field.name), getattr(q, field.name)
        if dataclasses.is_dataclass(x):
            _same_record(x, y, f"{path}{field.name}.", exact=exact)
        elif x is None or isinstance(x, str):
            assert x == y, (path + field.name, x, y)
        elif not exact and field.name == "E":
            continue
        elif not exact and field.name == "newton_iterations":
            assert abs(x - y) <= 1, (path + field.name, x, y)
        elif not exact and field.name == "accepted_E":
            assert np.allclose(x, y, rtol=0.05, atol=0.0, equal_nan=True), (path + field.name, x, y)
        elif not exact and field.name == "samples":
            assert abs(x - y) <= max(2, 0.05 * max(x, y)), (path + field.name, x, y)
        elif not exact and field.name == "min_singular_value":
            assert np.allclose(x, y, rtol=2e-3, atol=0.0, equal_nan=True), (path + field.name, x, y)
        elif exact or isinstance(x, (bool, int)):
            assert np.array_equal(x, y, equal_nan=True), (path + field.name, x, y)
        elif field.name == "mu_slope":  # a follower-lane difference against a forward difference of two shots
            assert np.allclose(x, y, rtol=1e-3, atol=1e-8, equal_nan=True), (path + field.name, x, y)
        else:
            assert np.allclose(x, y, rtol=1e-5, atol=1e-10, equal_nan=True), (path + field.name, x, y)


def _same_path(a, b, *, exact: bool = True) -> None:
    """Every point (as :func:`_same_record`), and the outcome (not the timings).

    Not bit for bit (``exact=False``), each point's E only has to be below its goal on both paths, and the shots may
    differ by the corrector iterations (three lanes each) that the two paths' iteration counts differ by."""
    assert len(a.points) == len(b.points)
    extra = 0
    for p, q in zip(a.points, b.points, strict=True):
        _same_record(p, q, exact=exact)
        if not exact:
            for point in (p, q):
                goal = max(point.accepted_E, SEARCH_TOL) if np.isfinite(point.accepted_E) else SEARCH_TOL
                closure = point.solution.E
                assert closure <= goal, (point.s, closure, goal)
            extra += abs(p.newton_iterations - q.newton_iterations)
    assert (a.complete, a.closes, a.failure, a.s_range) == (b.complete, b.closes, b.failure, b.s_range)
    assert abs(a.shots - b.shots) <= 3 * extra, (a.shots, b.shots, extra)


def _same_class_round_the_fiber(a, b) -> None:
    """The same class followed once round the fiber from the same first point (to the corrector's accuracy); a
    step one path halves the other need not (the lockstep corrector's bracket is not continue_class's)."""
    assert (a.complete, a.closes, a.failure, a.s_range) == (b.complete, b.closes, b.failure, b.s_range)
    assert {p.solution.homotopy_class.value for p in a.points} == {p.solution.homotopy_class.value for p in b.points}
    assert abs(a.points[0].solution.mu[0] - b.points[0].solution.mu[0]) < 1e-8
    assert a.points[-1].s == pytest.approx(b.points[-1].s, abs=1e-12)


@pytest.mark.parametrize("which", ["problem_ab", "problem_cd_kinetic"])
def test_joint_scan_is_each_class_s_optimize_start_scan(which: str, request: pytest.FixtureRequest) -> None:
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
        # bit for bit for the velocity cost; the kinetic kernel's arithmetic differs in the last bits between
        # lanes in a vectorized chunk and the scalar remainder (one shot alone vs in a 4-lane batch: 1.6e-14 in
        # θ(t₁)), which the scan's finite differences amplify (measured: a slope 2e-7, σ_min 1.4e-6 relative)
        _same_path(joint[k], optimize_start(problem, k, listing=listing).continuation, exact=not problem.kinetic)
        _same_class_round_the_fiber(joint[k], continue_class(problem, klass=k, steps=SCAN_STEPS, tol=SEARCH_TOL, listing=listing))
        assert joint[k].complete and joint[k].closes


def test_a_coarse_joint_scan_halves_its_steps(problem_ab: Problem) -> None:
    # three steps round the fiber: some class's step of 2π/3 fails and is halved, in the lockstep as alone
    listing = catalog(problem_ab)
    classes = [-2, 1, 2]
    joint = scan_classes(problem_ab, classes, steps=3, listing=listing)
    halved = 0
    for k in classes:
        halved += len(joint[k].points) > 4
        _same_path(joint[k], scan_classes(problem_ab, [k], steps=3, listing=listing)[k])  # together as alone
        _same_class_round_the_fiber(joint[k], continue_class(problem_ab, klass=k, steps=3, tol=SEARCH_TOL, listing=listing))
    assert halved >= 1  # measured: classes +1 and +2 halve, −2 does not


@pytest.mark.parametrize("which", ["problem_ab", "problem_ab_kinetic"])
def test_optimize_classes_finds_what_optimize_start_finds(which: str, request: pytest.FixtureRequest) -> None:
    # the same optimum to the direct solve's accuracy (together, the scans skip the look-ahead brackets, so the
    # seeds differ in the last digits; the velocity cost's given solution is the same shot)
    problem_ab = request.getfixturevalue(which)
    listing = catalog(problem_ab)
    every = optimize_classes(problem_ab, listing=listing)
    assert list(every) == _classes(listing)
    for k, joint in every.items():
        alone = optimize_start(problem_ab, k, listing=listing)
        assert joint.homotopy_class.value == alone.homotopy_class.value == k
        assert_same_optimum(joint, alone)
        assert joint.closure_error_5 < 1e-8 or joint.closure_error_5 < 10 * joint.closure_floor
        assert joint.given.solution.r == pytest.approx(alone.given.solution.r, rel=1e-10)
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


def test_a_class_without_an_optimum_does_not_lose_the_others(
    problem_ab: Problem, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """One class whose scan fails on both paths (forced here; a disc potential does it for real, e.g. class 1 with
    the disc (4.5, −1.5, 0.5) at ρ = 1) is reported in ``failed``, and the others keep their optima."""
    from redundancy_lab.app.cli import main
    from redundancy_lab.core import _optimum_fast

    listing = catalog(problem_ab)
    real_optimum = _optimum_fast._optimum

    def failing(problem, klass, *args, **kwargs):
        if klass == 1:
            raise _optimum_fast._Fallback("forced")
        return (yield from real_optimum(problem, klass, *args, **kwargs))

    def scanned(problem, klass, **kwargs):
        raise RedundancyError(f"r(s) has no minimum along the continuation of class {klass} (forced)")

    monkeypatch.setattr(_optimum_fast, "_optimum", failing)
    monkeypatch.setattr(_optimum_fast, "optimize_scanned", scanned)
    every = optimize_classes(problem_ab, listing=listing)
    assert every.failed == {1: "r(s) has no minimum along the continuation of class 1 (forced)"}
    assert list(every) == [k for k in listing.classes if k != 1]
    assert all(every[k].homotopy_class.value == k for k in every)
    capsys.readouterr()
    assert main(["optimize-start", "--all-classes", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["failed"] == [{"homotopy_class": 1, "reason": "r(s) has no minimum along the continuation of class 1 (forced)"}]
    assert 1 not in [c["homotopy_class"] for c in out["classes"]] and len(out["classes"]) == len(listing.classes) - 1
    with pytest.raises(RedundancyError, match="forced"):  # one class asked for alone still raises
        optimize_start(problem_ab, 1, listing=listing)


def test_every_optimum_is_below_its_scan_and_mirror_classes_agree_kinetic_r15() -> None:
    """Kinetic cost, R = 1.5, C = 5.5 (symmetric about the x-axis): the periodic solve from some seeds of r(s)'s
    minima does not converge (class −3) or lands in another class (class −2), and those classes reported optima
    at r* = 871.7 and 438.2 while their scans passed r = 801.4 and 374.5. Such a seed is now first moved to the zero
    of dr/ds along its branch (Brent), so each optimum lies at or below every point of its scan, and the mirror
    classes ±K have equal r*."""
    from redundancy_lab.core import PAPER, CircleTask, start_configuration

    arm, task = PAPER.arm(), CircleTask.create(1.5, 5.5)
    problem = Problem.create(arm, task, start_configuration(arm, task, PAPER.theta1_ab), cost="kinetic")
    every = optimize_classes(problem)
    assert sorted(every) == [-3, -2, -1, 0, 1, 2, 3] and not every.failed
    for k, result in every.items():
        star = result.optimum.point.solution
        assert star.r <= float(np.min(result.continuation.r)) + 1e-9 * star.r, (k, star.r, np.min(result.continuation.r))
        assert star.velocity_mismatch < 1e-8 and result.homotopy_class.value == k
    for k in (1, 2, 3):
        a, b = every[k].optimum.point.solution.r, every[-k].optimum.point.solution.r
        assert abs(a - b) <= 1e-8 * a, (k, a, b)
