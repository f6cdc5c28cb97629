"""The dashboard's background worker and session engine, without a browser.

The worker must run only the newest request of each kind, keep what a cancelled
batch did not reach, and survive a crashing handler; the engine must answer bad
input with a message (and no stale result), follow solutions to a changed task and
keep no backlog under a burst of slider events.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

from redundancy_lab.app.dashboard import (
    CatalogRequest,
    Engine,
    Inputs,
    LiftRequest,
    SearchParams,
    SessionFileError,
    Start,
    State,
    Worker,
    session_from_json,
    session_to_json,
)
from redundancy_lab.app.dashboard._warmup import WarmupStatus
from redundancy_lab.app.dashboard._worker import Batch


class Recorder:
    """A View that keeps every (changed, state) it is given."""

    def __init__(self) -> None:
        self.updates: list[tuple[frozenset[str], State]] = []
        self.lock = threading.Lock()

    def update(self, state: State, changed: frozenset[str]) -> None:
        with self.lock:
            self.updates.append((changed, state))

    def count(self, part: str) -> int:
        with self.lock:
            return sum(part in changed for changed, _ in self.updates)


@pytest.fixture()
def engine() -> Engine:
    eng = Engine(Recorder(), name="test")
    eng.set_inputs(Inputs())
    eng.run_search(SearchParams())
    assert eng.worker.wait_idle(120), "the first job did not finish"
    yield eng
    eng.close()


# The worker. ---------------------------------------------------------------------


def test_worker_runs_only_the_newest_request_of_a_kind() -> None:
    seen: list[dict] = []
    gate = threading.Event()

    def handler(batch: Batch) -> None:
        gate.wait(5)
        seen.append({k: batch.take(k) for k in batch.kinds})

    w = Worker(handler)
    try:
        w.submit("problem", 0)  # the worker takes this one and blocks on the gate
        time.sleep(0.05)
        for i in range(1, 50):
            w.submit("problem", i)
        w.submit("search", "s")
        gate.set()
        assert w.wait_idle(5)
        assert seen == [{"problem": 0}, {"problem": 49, "search": "s"}]
    finally:
        w.close()


def test_worker_keeps_requests_a_cancelled_batch_did_not_reach() -> None:
    seen: list[tuple[str, object]] = []
    first = threading.Event()

    def handler(batch: Batch) -> None:
        if "problem" in batch:
            value = batch.take("problem")
            seen.append(("problem", value))
            if value == 1:
                first.set()
                while not w.superseded("problem"):  # a sweep polling should_stop
                    time.sleep(0.005)
                return  # abandoned: the search of this batch is not reached
        if "search" in batch:
            seen.append(("search", batch.take("search")))

    w = Worker(handler)
    try:
        w.submit("problem", 1)
        w.submit("search", "s")
        assert first.wait(5)
        w.submit("problem", 2)
        assert w.wait_idle(5)
        assert seen == [("problem", 1), ("problem", 2), ("search", "s")]
    finally:
        w.close()


def test_worker_survives_a_crashing_handler() -> None:
    errors: list[BaseException] = []
    calls: list[int] = []

    def handler(batch: Batch) -> None:
        value = batch.take("x")
        calls.append(value)
        if value == 1:
            raise RuntimeError("boom")

    w = Worker(handler, on_error=errors.append)
    try:
        w.submit("x", 1)
        assert w.wait_idle(5)
        w.submit("x", 2)
        assert w.wait_idle(5)
        assert calls == [1, 2] and isinstance(errors[0], RuntimeError)
    finally:
        w.close()


def test_closed_worker_stops_and_reports_superseded() -> None:
    w = Worker(lambda batch: None)
    w.close()
    assert w.closed and w.superseded("anything")
    w.submit("x", 1)  # ignored, does not raise


# The engine. ---------------------------------------------------------------------


def test_first_state_is_the_papers_task_1_from_solution_a(engine: Engine) -> None:
    s = engine.state
    assert s.error is None and s.problem is not None
    np.testing.assert_allclose(s.problem.theta0, [0.7854, -0.8488, -1.3143], atol=1e-4)
    assert abs(s.problem.manipulability - 15.24) < 0.01
    assert len(s.sweep.mu) == 1001
    assert s.last_search.converged
    assert abs(float(s.last_search.mu_f[0]) - (-0.0345)) < 1e-4
    assert [f.label for f in s.solutions] == ["S1"] and s.selected == "S1"
    assert s.solutions[0].theta.shape == (241, 3)
    assert s.status.running is None and "s" in s.status.last


def test_second_search_adds_solution_b_and_a_repeat_adds_nothing(engine: Engine) -> None:
    engine.run_search(SearchParams(mu0=5.0))
    assert engine.worker.wait_idle(30)
    mus = [f.solution.mu[0] for f in engine.state.solutions]
    assert len(mus) == 2 and abs(mus[1] - 4.88272) < 1e-4
    engine.run_search(SearchParams(mu0=4.9, method="newton"))
    assert engine.worker.wait_idle(30)
    assert len(engine.state.solutions) == 2
    assert engine.state.selected == "S2"


def test_unreachable_circle_gives_a_message_and_no_stale_result(engine: Engine) -> None:
    engine.set_inputs(Inputs(radius=3.0))
    assert engine.worker.wait_idle(30)
    s = engine.state
    assert s.problem is None and s.sweep is None and s.last_search is None and s.solutions == ()
    assert "leaves the workspace" in s.error
    assert s.shown is not None  # the last valid arm is kept for the 3D view
    engine.set_inputs(Inputs())  # back to a valid task: S1 is found again
    assert engine.worker.wait_idle(30)
    assert engine.state.error is None and [f.label for f in engine.state.solutions] == ["S1"]


def test_start_near_a_singularity_is_reported() -> None:
    eng = Engine(Recorder(), name="test")
    try:
        # x(t₀) = (C − R, 0) = (−7.49999, 0) just inside the reach 7.5: θ(t₀) is nearly stretched.
        eng.set_inputs(Inputs(radius=1.49999, center=-6.0, start=Start(theta1=math.pi)))
        assert eng.worker.wait_idle(60)
        assert eng.state.problem is None and "singular" in eng.state.error
    finally:
        eng.close()


def test_typed_start_is_projected_onto_the_fiber_with_a_note(engine: Engine) -> None:
    engine.set_inputs(Inputs(start=Start(mode="theta0", theta0=(0.8, -0.8, -1.3))))
    assert engine.worker.wait_idle(30)
    s = engine.state
    assert s.error is None and any("projected onto the start fiber" in n for n in s.notes)
    tip = s.problem.arm.tip(s.problem.theta0)
    np.testing.assert_allclose(tip, [5.0, 0.0], atol=1e-9)
    assert np.linalg.norm(s.problem.theta0 - np.array([0.8, -0.8, -1.3])) < 0.1


def test_fiber_coordinate_start_matches_theta1_start(engine: Engine) -> None:
    s_ab = engine.state.fiber_s
    engine.set_inputs(Inputs(start=Start(mode="fiber", s=s_ab)))
    assert engine.worker.wait_idle(30)
    np.testing.assert_allclose(engine.state.problem.theta0, [math.pi / 4, -0.8488, -1.3143], atol=1e-4)


def test_solutions_follow_a_change_of_the_task(engine: Engine) -> None:
    engine.run_search(SearchParams(mu0=5.0))
    assert engine.worker.wait_idle(30)
    engine.set_inputs(Inputs(radius=1.1))
    assert engine.worker.wait_idle(30)
    s = engine.state
    assert [f.label for f in s.solutions] == ["S1", "S2"]
    assert all(f.result.converged for f in s.solutions)
    assert s.inputs.radius == 1.1 and s.sweep is not None


def test_burst_of_slider_events_leaves_no_backlog(engine: Engine) -> None:
    t_end = time.monotonic() + 2.0
    i = 0
    while time.monotonic() < t_end:  # ~500 changes per second: faster than any sweep
        serial = engine.set_inputs(Inputs(radius=1.0 + 0.002 * (i % 50)))
        i += 1
        time.sleep(0.002)
    last = Inputs(radius=1.0 + 0.002 * ((i - 1) % 50))
    view: Recorder = engine._view  # type: ignore[assignment]  # the fixture's Recorder
    with view.lock:
        during = len(view.updates)
    assert engine.worker.wait_idle(30)
    s = engine.state
    assert s.request == serial and s.inputs == last and s.sweep is not None and s.error is None
    # newest request wins: once the burst ended, at most the request then running finishes before the
    # last one (a backlog would work through the stale requests one by one)
    with view.lock:
        answered = [st.request for changed, st in view.updates[during:] if "sweep" in changed and st.sweep is not None]
    assert answered and answered[-1] == serial, answered
    assert len(set(answered) - {serial}) <= 1, answered
    with view.lock:
        sweeps = {st.request for changed, st in view.updates if "sweep" in changed}
    assert len(sweeps) < i // 2, (len(sweeps), i)


def test_session_json_round_trip(engine: Engine) -> None:
    s = engine.state
    text = session_to_json(
        s.inputs,
        s.search_params,
        s.solutions,
        theta0=s.problem.theta0,
        manipulability=s.problem.manipulability,
        last_search=s.last_search,
        selected=s.selected,
    )
    loaded = session_from_json(text)
    assert loaded.inputs == s.inputs and loaded.search == s.search_params
    assert [lbl for lbl, _ in loaded.solutions] == ["S1"]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"{not json", "not valid JSON"),
        (b'{"format": "other"}', "not a redundancy-lab session"),
        (b'{"format": "redundancy-lab-session", "version": 9}', "unsupported session version"),
        (
            b'{"format": "redundancy-lab-session", "version": 1, "inputs": {"radius": "big", "center": 6}}',
            "inputs.radius must be a number",
        ),
        (
            b'{"format": "redundancy-lab-session", "version": 1, "inputs": {"radius": 1, "center": 6},'
            b' "solutions": [{"label": "S1", "mu_f": [1e400]}]}',
            "must be finite",
        ),
        (b" " * 1_000_001, "at most 1,000,000"),
    ],
)
def test_bad_session_files_are_refused_with_a_clear_message(content: bytes, message: str) -> None:
    with pytest.raises(SessionFileError, match=message):
        session_from_json(content)


def test_loading_a_session_re_solves_its_solutions(engine: Engine) -> None:
    engine.run_search(SearchParams(mu0=5.0))
    assert engine.worker.wait_idle(30)
    s = engine.state
    text = session_to_json(
        s.inputs, s.search_params, s.solutions, theta0=None, manipulability=None, last_search=None, selected="S2"
    )
    other = Engine(Recorder(), name="other")
    try:
        other.load(session_from_json(text))
        assert other.worker.wait_idle(60)
        t = other.state
        assert [f.label for f in t.solutions][:2] == ["S1", "S2"]
        assert abs(t.solutions[1].solution.mu[0] - 4.88272) < 1e-4 and t.selected in ("S1", "S2")
    finally:
        other.close()


def test_classes_of_a_and_b_and_the_catalog(engine: Engine) -> None:
    engine.run_search(SearchParams(mu0=5.0))
    assert engine.worker.wait_idle(30)
    assert [f.solution.homotopy_class.value for f in engine.state.solutions] == [0, -1]
    engine.run_job(CatalogRequest())
    assert engine.worker.wait_idle(60)
    s = engine.state
    assert s.catalog is not None and {f.solution.homotopy_class.value for f in s.solutions} >= {-2, -1, 0, 1, 2}
    assert len(s.solutions) == len({round(f.solution.mu[0], 6) for f in s.solutions})  # A and B were not added twice
    assert any("Catalog:" in m for m in s.messages)


def test_following_a_class_through_its_folds_says_so() -> None:
    """Kinetic energy at R = 1.5, C = 5.5: the class −1 solution's branch has two folds (tests/test_folds.py).
    Follow passes them, and the message says where the branch turns back and that it came back round."""
    eng = Engine(Recorder(), name="test-folds")
    try:
        eng.set_inputs(Inputs(radius=1.5, center=5.5, cost="kinetic"))
        eng.run_search(SearchParams(mu0=0.9, method="newton"))
        assert eng.worker.wait_idle(120)
        sel = eng.state.solution(eng.state.selected)
        assert sel is not None and sel.solution.homotopy_class.value == -1
        eng.run_job(LiftRequest())
        assert eng.worker.wait_idle(120)
        s = eng.state
        assert s.error is None
        path = s.lifting[-1]
        assert path.closes and len(path.folds) == 2
        assert any("turns back in s at 2 folds" in m and "went once round the fiber" in m for m in s.messages)
    finally:
        eng.close()


def test_long_jobs_are_cancelled_by_a_new_task(engine: Engine) -> None:
    engine.run_job(LiftRequest())
    time.sleep(0.05)
    engine.set_inputs(Inputs(radius=1.05))
    assert engine.worker.wait_idle(60)
    s = engine.state
    assert s.inputs.radius == 1.05 and s.error is None and s.sweep is not None
    assert s.lifting == () or all(len(c.points) > 1 for c in s.lifting)


class SlowWarmup:
    """A warm-up that pretends to compile for ``seconds``."""

    def __init__(self, seconds: float) -> None:
        self.t0 = time.monotonic()
        self.seconds = seconds

    def start(self) -> SlowWarmup:
        return self

    def wait(self, timeout: float | None = None) -> bool:
        time.sleep(min(timeout or 0.0, max(0.0, self.t0 + self.seconds - time.monotonic())))
        return time.monotonic() >= self.t0 + self.seconds

    def status(self) -> WarmupStatus:
        elapsed = time.monotonic() - self.t0
        return WarmupStatus(done=elapsed >= self.seconds, stage=1, elapsed_s=elapsed, stage_elapsed_s=elapsed - 0.1, error=None)


def test_a_cold_compile_is_announced_with_progress_and_then_the_work_is_done() -> None:
    view = Recorder()
    eng = Engine(view, warmup=SlowWarmup(1.2), name="cold")  # type: ignore[arg-type]
    try:
        eng.set_inputs(Inputs())
        assert eng.worker.wait_idle(60)
        statuses = [st.status for changed, st in view.updates if "status" in changed]
        compiling = [s for s in statuses if s.compiling]
        assert compiling and "compiling the solver (first run only)" in compiling[0].running
        assert all(0.0 < s.progress < 1.0 for s in compiling)
        assert eng.state.sweep is not None
        assert any("compiled the solver" in (s.last or "") for s in statuses)
    finally:
        eng.close()


def _classes(state: State) -> dict[str, int | None]:
    return {f.label: f.solution.homotopy_class.value for f in state.solutions}


def test_a_change_of_r_tracks_each_solution_in_its_class(engine: Engine) -> None:
    engine.set_inputs(Inputs(radius=1.2))
    engine.run_job(CatalogRequest())
    assert engine.worker.wait_idle(120)
    before = _classes(engine.state)
    label = next(lbl for lbl, k in before.items() if k == 2)
    engine.set_inputs(Inputs(radius=1.3))
    assert engine.worker.wait_idle(60)
    s = engine.state
    after = _classes(s)
    assert after[label] == 2, (before, after, s.messages)
    assert s.solution(label) is not None and "tracked" in s.solution(label).origin  # type: ignore[union-attr]
    assert after == {k: v for k, v in before.items() if k in after}  # every label kept its class
    lost = set(before) - set(after)
    for gone in lost:  # anything not kept is announced in words
        assert any(m.startswith(f"{gone} (") for m in s.messages), (gone, s.messages)


def test_seven_typed_r_edits_keep_every_solution(engine: Engine) -> None:
    engine.run_job(CatalogRequest())
    assert engine.worker.wait_idle(120)
    before = _classes(engine.state)
    assert len(before) >= 5
    for radius in (1.3, 0.8, 1.4, 1.1, 0.9, 1.35, 1.2):
        engine.set_inputs(Inputs(radius=radius))
        assert engine.worker.wait_idle(60)
    s = engine.state
    after = _classes(s)
    assert after == before, s.messages
    assert max(int(lbl[1:]) for lbl in after) <= len(before) + 1  # labels do not climb


def test_the_table_is_sorted_by_class_then_r(engine: Engine) -> None:
    from redundancy_lab.app.dashboard._render import ordered, solutions_markdown

    engine.run_job(CatalogRequest())
    assert engine.worker.wait_idle(120)
    s = engine.state
    rows = [line for line in solutions_markdown(s).splitlines() if line.startswith("| ") and "■" in line]
    classes = [int(line.split("|")[2].strip().replace("+", "")) for line in rows]
    assert classes == sorted(classes) and len(set(classes)) >= 5
    keys = [(f.solution.homotopy_class.value, f.result.shot.solution.r) for f in ordered(s.solutions)]
    assert keys == sorted(keys)
