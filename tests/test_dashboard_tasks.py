"""The dashboard's task chooser over a websocket: every family, csv uploads, sessions, followed solutions.

GUI events are sent the way the page sends them (:class:`Page` of test_dashboard_session);
the answers are read from the session's state, its figures and its scene.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

from redundancy_lab.app.dashboard import Session, session_from_json
from redundancy_lab.app.dashboard import _export as export
from redundancy_lab.app.dashboard._class_text import SHORT_REASON, class_cell, reason_footnotes, short_reason
from redundancy_lab.app.dashboard._task_choice import CSV_UPLOAD_BYTES, PARAMETERS, critical_radii, task_of
from redundancy_lab.app.dashboard._text import escape_markdown as md
from redundancy_lab.core import PAPER, CircleTask, Task, blend_tasks, critical_distances, series_task

from .test_dashboard_session import Page, server, tab, wait_for

__all__ = ["server", "tab"]  # the fixtures (a viser server per module, a fresh tab per test), shared

FAMILIES = ("circle", "ellipse", "figure8", "lissajous")


def _settled_on(session: Session, prefix: str, timeout: float = 240.0) -> None:
    """Wait until the state answers inputs whose task starts with ``prefix`` and the tab is idle."""

    def done() -> bool:
        st = session.engine.state
        return st.inputs.task.startswith(prefix) and session.settled() and (st.sweep is not None or st.error is not None)

    wait_for(done, timeout)


def _choose(session: Session, page: Page, choice: str) -> None:
    chooser = session.ui.task.chooser
    assert chooser is not None
    page.set_value(chooser.choice, choice)


def _box(session: Session, family: str, name: str) -> Any:
    chooser = session.ui.task.chooser
    assert chooser is not None
    names = [n for n, _, _ in PARAMETERS[family]]
    return chooser.numbers[family][names.index(name)]


def _scene_path(session: Session) -> np.ndarray:
    mesh = session.scene._meshes["/task/circle"]
    v = np.asarray(mesh.vertices, dtype=float)
    return 0.5 * (v[0::2, :2] + v[1::2, :2])  # the ribbon's centre line


def _ellipse_csv(rows: int = 256, *, close: bool = True) -> bytes:
    task = Task.ellipse(5.5, 0.0, 1.2, 0.6)
    u = np.linspace(0.0, 1.0, rows + 1)
    pts = task.path(u)
    if not close:
        pts[-1] += 0.05
    return ("x,y\n" + "\n".join(f"{float(x)!r},{float(y)!r}" for x, y in pts)).encode()


@pytest.mark.parametrize("family", FAMILIES)
def test_each_family_gives_its_sweep_its_classes_and_its_path_in_the_scene(tab: tuple[Session, Page], family: str) -> None:
    session, page = tab
    chooser = session.ui.task.chooser
    assert chooser is not None and not chooser.folders[family].visible and session.ui.task.radius.visible
    _choose(session, page, family)
    _settled_on(session, f"{family}:")
    state = session.engine.state
    assert state.error is None, state.error
    assert chooser.folders[family].visible and not session.ui.task.radius.visible  # only this family's boxes
    assert all(not f.visible for name, f in chooser.folders.items() if name != family)
    task = state.problem.task
    assert task.family == family and task.spec() == task_of(state.inputs).spec()
    assert state.sweep is not None and int(np.sum(state.sweep.shots.ok)) > 0.5 * state.inputs.samples
    for part in ("sweep", "phase"):  # the plots are of this task
        meta = session.ctx.figures[part].layout.meta
        assert meta["valid"] and meta["task"] == task.spec(), (part, meta.get("task"))
    # the path drawn in the scene is x(t) of the task, starting at its start point
    drawn = _scene_path(session)
    exact = task.position(np.linspace(0.0, 1.0, len(drawn)))
    assert float(np.max(np.linalg.norm(drawn - exact, axis=1))) < 1e-5
    start = session.scene._start.position
    assert np.allclose(start[:2], task.start_point, atol=1e-6)
    for f in state.solutions:  # a class where it is defined, else the core's reason
        assert (f.solution.homotopy_class.value is None) == (f.solution.homotopy_class.reason is not None)
    # the Workspace tab: the annulus, the critical radii and this task over them
    names = [tr.name for tr in chooser.workspace.figure.data]
    assert f"task {task.describe()}" in names
    assert sum(1 for n in names if n.startswith("critical radius")) == len(critical_radii(state.problem.arm.lengths))


def test_the_critical_radii_are_drawn_about_the_base_and_follow_the_links(tab: tuple[Session, Page]) -> None:
    session, page = tab
    expected = [float(d) for d in critical_distances(PAPER.arm())[1:]]
    assert list(session.scene._critical_key) == pytest.approx(expected)
    assert len(session.scene._critical_labels) == len(expected)
    page.set_value(session.ui.task.lengths, (3.0, 2.5, 1.8))
    wait_for(lambda: session.engine.state.inputs.lengths == (3.0, 2.5, 1.8) and session.settled(), 240)
    assert list(session.scene._critical_key) == pytest.approx(critical_radii((3.0, 2.5, 1.8)))
    assert session.scene._critical_key != tuple(expected)


def test_an_ellipse_outside_the_workspace_is_said_in_one_line_and_the_tab_keeps_working(tab: tuple[Session, Page]) -> None:
    session, page = tab
    _choose(session, page, "ellipse")
    _settled_on(session, "ellipse:")
    page.set_value(_box(session, "ellipse", "A"), 3.0)
    wait_for(lambda: session.engine.state.inputs.task.startswith("ellipse:5.5,0.0,3.0") and session.settled(), 60)
    state = session.engine.state
    assert state.problem is None and "leaves the workspace" in (state.error or "")
    assert "leaves the workspace" in session.ui.header.message.content or "leaves the workspace" in str(
        session.ui.start.theta0.content
    )
    assert "\n" not in state.error
    page.set_value(_box(session, "ellipse", "A"), 1.0)
    wait_for(lambda: session.engine.state.inputs.task.startswith("ellipse:5.5,0.0,1.0") and session.settled(), 240)
    assert session.engine.state.error is None and session.engine.state.sweep is not None


def test_a_csv_upload_is_fitted_and_its_harmonics_reported(tab: tuple[Session, Page]) -> None:
    session, page = tab
    chooser = session.ui.task.chooser
    assert chooser is not None and chooser.upload is not None
    page.upload(chooser.upload, "ellipse.csv", _ellipse_csv())
    _settled_on(session, "csv:ellipse.csv")
    state = session.engine.state
    assert state.error is None, state.error
    task = state.problem.task
    assert task.family == "csv" and task.harmonics == 1  # an ellipse: one harmonic
    t = np.linspace(0.0, 1.0, 50)
    assert float(np.max(np.abs(task.position(t) - Task.ellipse(5.5, 0.0, 1.2, 0.6).position(t)))) < 1e-9
    assert "fitted by 1 harmonic" in chooser.csv_info.content
    assert any("fitted by 1 harmonic" in n for n in state.notes)
    assert "csv path of 1 harmonic" in (state.status.last or "") and "csv path of 1 harmonic" in session.ui.header.status.content
    assert chooser.choice.value == "csv file" and chooser.folders["csv"].visible


@pytest.mark.parametrize(
    ("content", "says"),
    [
        (_ellipse_csv(close=False), "does not close"),
        (b"x,y\n1,2\n3,4\n1,2\n", "at least 8 are needed"),
        (b"x,y\n" + b"1,2\n" * 4 + b"one,2\n" + b"1,2\n" * 4, "is not a number"),
    ],
)
def test_a_bad_csv_gives_the_cores_message_and_the_task_stays(tab: tuple[Session, Page], content: bytes, says: str) -> None:
    session, page = tab
    chooser = session.ui.task.chooser
    assert chooser is not None and chooser.upload is not None
    before = session.engine.state.inputs
    page.upload(chooser.upload, "bad.csv", content)
    wait_for(lambda: says in chooser.csv_info.content, 30)
    assert says in session.ui.header.message.content
    assert session.engine.state.inputs == before and chooser.choice.value != "csv file"
    assert session.settled() and session.engine.state.error is None  # still serving the old task


def test_an_oversized_csv_is_refused_before_it_is_buffered(tab: tuple[Session, Page]) -> None:
    session, page = tab
    chooser = session.ui.task.chooser
    assert chooser is not None and chooser.upload is not None and session.csv_guard
    before = session.engine.state.inputs
    page.upload(chooser.upload, "huge.csv", b"1,2\n" * 8, announced=CSV_UPLOAD_BYTES + 1)
    wait_for(lambda: "refused before upload" in chooser.csv_info.content, 30)
    assert f"at most {CSV_UPLOAD_BYTES:,}" in session.ui.header.message.content
    assert session.engine.state.inputs == before
    page.upload(chooser.upload, "ellipse.csv", _ellipse_csv())  # the tab still takes a good file
    _settled_on(session, "csv:ellipse.csv")
    assert session.engine.state.error is None


def test_a_session_with_an_ellipse_saves_and_loads(tab: tuple[Session, Page]) -> None:
    session, page = tab
    _choose(session, page, "ellipse")
    _settled_on(session, "ellipse:")
    page.set_value(session.ui.task.chooser.clockwise, True)
    wait_for(lambda: session.engine.state.inputs.clockwise and session.settled(), 240)
    state = session.engine.state
    assert state.error is None and state.solutions, state.messages
    saved = export.session_bytes(state)
    doc = json.loads(saved)
    assert doc["version"] == 3 and doc["inputs"]["task"].startswith("ellipse:") and doc["inputs"]["clockwise"] is True
    loaded = session_from_json(saved)
    assert loaded.inputs == state.inputs
    mus = {f.label: float(f.solution.mu[0]) for f in state.solutions}
    _choose(session, page, "circle about (C, 0)")  # go elsewhere, then load
    wait_for(lambda: session.engine.state.inputs.task == "" and session.settled(), 240)
    session.load_upload("s.json", saved)
    wait_for(lambda: session.engine.state.inputs == state.inputs and session.settled(), 240)
    after = session.engine.state
    assert session.ui.task.chooser.choice.value == "ellipse" and session.ui.task.chooser.clockwise.value is True
    assert after.problem is not None and after.problem.task.spec() == state.problem.task.spec()
    for f in after.solutions:
        if f.label in mus:
            assert f.solution.mu[0] == pytest.approx(mus[f.label], abs=1e-6)
    assert {f.label for f in after.solutions} & set(mus)


def test_a_csv_session_round_trip_keeps_the_fitted_path() -> None:
    task = Task.from_csv_text(_ellipse_csv().decode(), name="e.csv")
    from redundancy_lab.app.dashboard import Inputs, SearchParams, session_to_json
    from redundancy_lab.app.dashboard._task_choice import fit_of

    inputs = Inputs(task="csv:e.csv", task_fit=fit_of(task), time_law="rest-to-rest")
    text = session_to_json(inputs, SearchParams(), (), theta0=None, manipulability=None, last_search=None, selected=None)
    loaded = session_from_json(text)
    assert loaded.inputs == inputs
    back = task_of(loaded.inputs)
    assert back.coefficients == task.coefficients and back.time_law == "rest-to-rest" and back.harmonics == 1


def test_a_followed_solution_keeps_its_class_across_a_family_change_or_is_said_lost(tab: tuple[Session, Page]) -> None:
    session, page = tab
    before = {f.label: f.solution.homotopy_class.value for f in session.engine.state.solutions}
    assert before and all(k is not None for k in before.values())
    _choose(session, page, "ellipse")
    _settled_on(session, "ellipse:")
    state = session.engine.state
    assert state.error is None
    now = {f.label: f for f in state.solutions}
    text = " ".join(state.messages)
    kept = 0
    for label, klass in before.items():
        if label in now:
            assert now[label].solution.homotopy_class.value == klass, (label, klass, now[label].solution.homotopy_class)
            assert "tracked" in now[label].origin and "task blend w" in now[label].origin
            kept += 1
        else:
            assert label in text, (label, text)  # lost, folded or merged: said per solution
    assert kept >= 1


def test_blending_two_tasks_is_each_task_at_its_end_and_the_series_in_between() -> None:
    a = CircleTask.create(1.0, 6.0)
    b = Task.figure8(5.5, 0.0, 1.0, 0.8)
    assert blend_tasks(a, b, 0.0) is a and blend_tasks(a, b, 1.0) is b
    mid = blend_tasks(a, b, 0.25)
    u = np.linspace(0.0, 1.0, 33)
    assert np.allclose(mid.path(u), 0.75 * a.path(u) + 0.25 * b.path(u), atol=1e-14)
    assert mid.harmonics == 2
    with pytest.raises(Exception, match="different time laws"):
        blend_tasks(a, Task.circle(6.0, 0.0, 1.0, time_law="rest-to-rest"), 0.5)
    fitted = Task.from_csv_text(_ellipse_csv().decode(), name="e.csv")
    again = series_task(fitted.offset, fitted.coefficients, name="e.csv", rows=257, residual=fitted.fit_residual or 0.0)
    assert again.coefficients == fitted.coefficients and again.spec() == "csv:e.csv"
    reverse = series_task(fitted.offset, fitted.coefficients, name="e", rows=257, residual=0.0, clockwise=True)
    assert reverse.start_point == pytest.approx(fitted.start_point) and reverse.clockwise


def test_the_default_task_is_the_papers_circle_exactly() -> None:
    from redundancy_lab.app.dashboard import Inputs

    task = task_of(Inputs())
    assert isinstance(task, CircleTask) and task.radius == 1.0 and task.center == 6.0
    assert task_of(Inputs(radius=1.2, center=5.0)) == CircleTask.create(1.2, 5.0)
    other = task_of(Inputs(clockwise=True))  # as the CLI's --clockwise with --radius/--center
    assert not isinstance(other, CircleTask) and other.start_point == pytest.approx(task.start_point)


def test_catalog_optimise_and_exports_work_on_a_figure_eight(tab: tuple[Session, Page], monkeypatch: Any) -> None:
    session, page = tab
    _choose(session, page, "figure8")
    _settled_on(session, "figure8:")
    page.set_value(session.ui.solutions.find_all, True)
    wait_for(lambda: session.engine.state.catalog is not None and session.settled(), 600)
    state = session.engine.state
    cat = state.catalog
    assert cat.solutions and state.problem.task.family == "figure8"
    for sol in cat.solutions:
        hc = sol.solution.homotopy_class
        assert hc is not None and (hc.value is None) == (hc.reason is not None)
    assert len(state.solutions) >= len([s for s in cat.solutions if s.solution.homotopy_class.value is not None])
    page.set_value(session.ui.solutions.optimize, True)
    wait_for(lambda: session.engine.state.optimum is not None and session.settled(), 900)
    opt = session.engine.state.optimum
    # the optimum over the start fiber is no worse than the given start
    assert opt.optimum.point.solution.r <= opt.given.solution.r + 1e-9
    state = session.engine.state
    rows = export.trajectories_bytes(state).decode().splitlines()
    assert len(rows) > 1 and export.sweep_bytes(state)
    assert json.loads(export.session_bytes(state))["inputs"]["task"].startswith("figure8:")
    wait_for(lambda: session.ctx.figures["joint_trajectories"].layout.meta["valid"], 30)


def test_a_path_across_a_critical_radius_loses_the_followed_classes_and_says_why(tab: tuple[Session, Page]) -> None:
    session, page = tab
    _choose(session, page, "ellipse")
    _settled_on(session, "ellipse:")
    before = [f.label for f in session.engine.state.solutions]
    assert before
    page.set_value(_box(session, "ellipse", "CX"), 4.6)  # |x(t)| now dips to 3.4, below the critical radius 3.5
    wait_for(lambda: session.engine.state.inputs.task.startswith("ellipse:4.6,") and session.settled(), 240)
    state = session.engine.state
    assert state.error is None and state.problem is not None
    text = " ".join(state.messages)
    for label in before:  # each followed solution is said lost: its class is not defined on the new path
        assert label not in {f.label for f in state.solutions}
        assert f"{label} (class" in text and "could not be followed beyond task blend w" in text
    assert state.solutions, "the search on the new path finds a solution"
    for f in state.solutions:
        hc = f.solution.homotopy_class
        assert hc.value is None and "crosses the critical radius 3.5" in (hc.reason or "")
    wait_for(lambda: "path crosses the critical radius 3" in session.ui.search.result.content, 30)  # the reason is shown
    # the Solutions table: "—" as the CLI writes it, the reason shortened in the cell, whole on hover and below
    wait_for(lambda: "no homotopy class" in session.ui.solutions.table.content, 30)
    table = session.ui.solutions.table.content
    rows = [line for line in table.splitlines() if line.startswith("| ") and "■" in line]
    assert len(rows) == len(state.solutions)
    for row in rows:
        cell = row.split("|")[2].strip()
        assert cell.startswith("— (<abbr title='the path crosses the critical radius 3.5 at t = ")
        assert "crosses the critical radius 3\\.5 at t \\= " in cell and "?" not in cell
    assert f"— no homotopy class: {md(state.solutions[0].solution.homotopy_class.reason)}" in table


def test_a_time_law_change_searches_anew_and_keeps_each_class_or_says_it_is_lost(tab: tuple[Session, Page]) -> None:
    session, page = tab
    before = {f.label: f.solution.homotopy_class.value for f in session.engine.state.solutions}
    assert before
    page.set_value(session.ui.task.chooser.time_law, "rest-to-rest")
    wait_for(lambda: session.engine.state.inputs.time_law == "rest-to-rest" and session.settled(), 240)
    state = session.engine.state
    assert state.error is None and state.problem.task.time_law == "rest-to-rest"
    assert float(np.linalg.norm(state.problem.task.velocity(0.0))) == 0.0  # it starts at rest
    text = " ".join(state.messages)
    assert "The time law changed (constant → rest-to-rest)" in text
    now = {f.label: f for f in state.solutions}
    for label, klass in before.items():
        if label in now:
            assert now[label].solution.homotopy_class.value == klass
        else:
            assert label in text


def test_the_atlas_says_a_task_other_than_its_circle_differs() -> None:
    from redundancy_lab.app._atlas_source import bundled_source
    from redundancy_lab.app.dashboard import Inputs
    from redundancy_lab.app.dashboard._atlas_tab import differences
    from redundancy_lab.app.dashboard._task_choice import CHOICES

    assert CHOICES[0] == "circle about (C, 0)"
    spec = bundled_source().data.spec
    assert not any("task" in d for d in differences(spec, Inputs()))
    said = differences(spec, Inputs(task="ellipse:5.5,0,1.2,0.6"))
    assert any(d.startswith("task ellipse:5.5,0,1.2,0.6 here") for d in said)
    assert any("clockwise" in d for d in differences(spec, Inputs(clockwise=True)))


@pytest.mark.parametrize(
    "spec", ["circle:5.5,0.5,1", "ellipse:5.5,0,1.2,0.6,0.4", "figure8:5.5,0,1,0.8", "lissajous:5.5,0,0.8,0.8,3,2,1.5708"]
)
def test_the_phase_portrait_is_shaded_for_every_task_as_the_core_maps_it(spec: str) -> None:
    from redundancy_lab.app import figures
    from redundancy_lab.app.dashboard import Inputs
    from redundancy_lab.app.dashboard._discs import SHADING_GRID, shading_of
    from redundancy_lab.app.dashboard._engine import build_problem
    from redundancy_lab.core import obstacle_hits

    discs = ((4.0, -2.5, 0.8), (3.0, 2.0, 0.6))
    inputs = Inputs(task=spec, potential="obstacles", rho=1.0, obstacles=discs)
    problem, notes, _ = build_problem(inputs)
    assert not any("shading" in n for n in notes)  # no "circle only" note any more
    shading = shading_of(problem, inputs)
    assert shading is not None
    axis, hit, _ = shading
    assert axis.size == SHADING_GRID
    t2, t3 = np.meshgrid(axis, axis, indexing="ij")
    assert np.array_equal(hit, obstacle_hits(problem.arm, task_of(inputs), discs, t2, t3))
    assert 0 < np.count_nonzero(hit) < hit.size
    fig = figures.phase_figure(problem, (), shading=shading)
    assert fig.layout.meta["obstacle_shaded"] == int(np.count_nonzero(hit))


def test_a_disc_added_on_an_ellipse_shades_its_phase_portrait(tab: tuple[Session, Page]) -> None:
    from redundancy_lab.core import obstacle_hits

    session, page = tab
    _choose(session, page, "ellipse")
    _settled_on(session, "ellipse:")
    page.set_value(session.ui.task.obstacles.add, True)  # the default disc
    wait_for(lambda: session.engine.state.inputs.obstacles != () and session.settled(), 180)
    state = session.engine.state
    assert state.error is None and state.problem.task.family == "ellipse"
    axis = np.linspace(-np.pi, np.pi, 121)
    t2, t3 = np.meshgrid(axis, axis, indexing="ij")
    expected = int(np.count_nonzero(obstacle_hits(state.problem.arm, state.problem.task, state.inputs.obstacles, t2, t3)))
    assert expected > 0  # the default disc meets some configurations of the ellipse
    wait_for(lambda: session.ctx.figures["phase"].layout.meta.get("obstacle_shaded") == expected, 60)
    assert "circle about (C, 0) only" not in session.ui.header.message.content


def test_the_workspace_figure_is_offered_as_figure_html_and_is_the_shown_tasks(
    tab: tuple[Session, Page], monkeypatch: Any
) -> None:
    session, page = tab
    sent: list[tuple[str, bytes]] = []
    monkeypatch.setattr(session.client, "send_file_download", lambda name, content, **kw: sent.append((name, content)))
    export_ui = session.ui.export
    assert "workspace" in export_ui.figure.options
    _choose(session, page, "figure8")
    _settled_on(session, "figure8:")
    spec = session.engine.state.problem.task.spec()
    wait_for(lambda: session.ctx.figures.get("workspace") is not None, 30)
    page.set_value(export_ui.figure, "workspace")
    wait_for(lambda: export_ui.figure.value == "workspace", 10)
    page.set_value(export_ui.figure_html, True)
    wait_for(lambda: len(sent) == 1, 20)
    name, content = sent[0]
    html = content.decode()
    assert name == "workspace.html" and html.lstrip().lower().startswith(("<!doctype html>", "<html>"))
    assert '"kind":"workspace"' in html and f'"task":"{spec}"' in html  # the figure of the task shown now
    assert session.ctx.figures["workspace"] is session.ui.task.chooser.workspace.figure


def test_a_missing_class_is_a_dash_with_its_reason_short_in_the_cell_and_whole_on_hover_and_below() -> None:
    why = (
        "the path crosses the critical radius 3.5 at t = 0.1300: the fibers do not all encircle the stretched "
        "configuration: |x(t)| comes down to 3.4"
    )
    assert short_reason(why) == "crosses the critical radius 3.5 at t = 0.1300"
    cell = class_cell(None, why)
    assert cell.startswith("— (<abbr title='the path crosses")
    assert "&#124;x(t)&#124;" in cell and "|" not in cell  # a | would split the table row
    assert cell.endswith(f">{md('crosses the critical radius 3.5 at t = 0.1300')}</abbr>)")
    assert class_cell(None, None) == "—" and class_cell(0, None) == "0" and class_cell(-2, None) == "-2"
    long = short_reason("homotopy classes are implemented for 3 links (one degree of redundancy), not 4")
    assert len(long) == SHORT_REASON and long.endswith("…")
    notes = reason_footnotes([why, None, why, "the integration failed"])
    assert notes.count("— no homotopy class:") == 2 and md(why) in notes
    assert reason_footnotes([None, None]) == ""
    many = reason_footnotes([f"reason {k}" for k in range(5)])
    assert many.count("— no homotopy class:") == 3 and "and 2 other reasons" in many
