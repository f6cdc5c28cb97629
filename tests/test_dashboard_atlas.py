"""The dashboard's Atlas tab below the browser: a real :class:`Session` on a real viser client.

As in tests/test_dashboard_session.py, a plain websocket client speaks viser's protocol,
so the tab's number boxes and buttons are driven by the messages the page sends. The
tab shows the bundled atlas of Task 1's neighbourhood (read from its JSON form) and, in
one test, a user's Parquet dataset; *Go to (R, C)* moves the session's task the way
typing R and C does, and refuses while the arm, cost or start differ from the atlas's.
"""

from __future__ import annotations

import queue
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import viser

from redundancy_lab.app._atlas_source import BUNDLED_NAME, bundled_source, open_source
from redundancy_lab.app.cli import main
from redundancy_lab.app.dashboard import Inputs, Session, Start
from redundancy_lab.app.dashboard._atlas_tab import MAPS, differences
from redundancy_lab.core import RedundancyError

from .test_dashboard_session import Page, wait_for

ROOT = Path(__file__).resolve().parents[1]
PARQUET = ROOT / "static" / "atlas_task1.parquet"


@pytest.fixture(scope="module")
def server() -> Iterator[tuple[viser.ViserServer, queue.Queue[viser.ClientHandle]]]:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    clients: queue.Queue[viser.ClientHandle] = queue.Queue()
    srv.on_client_connect(clients.put)
    yield srv, clients
    srv.stop()


def _open(server, **kwargs) -> tuple[Session, Page]:
    srv, clients = server
    page = Page(srv.get_port())
    session = Session(clients.get(timeout=10), **kwargs)
    wait_for(lambda: session.settled() and session.engine.state.solutions != (), 180)
    return session, page


@pytest.fixture()
def tab(server) -> Iterator[tuple[Session, Page]]:
    session, page = _open(server)
    yield session, page
    session.close()
    page.close()


def plain(handle) -> str:
    """A markdown handle's text with the escapes of :func:`escape_markdown` taken out."""
    return handle.content.replace("\\", "")


def _traces(fig, kind: str) -> list:
    return [t for t in fig.data if isinstance(t.meta, dict) and t.meta.get("kind") == kind]


def test_the_tab_shows_the_bundled_count_map_with_the_task_and_the_chosen_point(tab: tuple[Session, Page]) -> None:
    session, _ = tab
    atlas = session.atlas
    assert atlas.ui.dataset.value == BUNDLED_NAME
    fig = atlas.ui.figure.figure
    meta = fig.layout.meta
    assert meta["kind"] == "atlas-count" and meta["points"] == 30 and meta["differences"] == []
    assert meta["task"] == [1.0, 6.0] and meta["chosen"] == [1.0, 6.0]  # the chosen point starts at the task
    (task,) = _traces(fig, "task")
    (chosen,) = _traces(fig, "chosen")
    assert (task.x[0], task.y[0]) == (6.0, 1.0) and (chosen.x[0], chosen.y[0]) == (6.0, 1.0)
    heat = fig.data[0]
    assert heat.z[2][3] == 5  # R = 1 (third of 0.5 … 1.5), C = 6 (fourth of 4.5 … 7): five solutions, one per class
    assert "5 solutions" in heat.text[2][3]
    assert "class 0: 1" in plain(atlas.ui.info) and "reachable" in plain(atlas.ui.info)
    assert set(atlas.ui.klass.options) >= {"all classes", "class 0", "class +1", "class -1"}


def test_the_map_and_class_choosers_switch_the_heat_map(tab: tuple[Session, Page]) -> None:
    session, page = tab
    atlas = session.atlas
    page.set_value(atlas.ui.kind, MAPS[1])
    wait_for(lambda: atlas.ui.figure.figure.layout.meta["kind"] == "atlas-optimum", 20)
    assert atlas.ui.figure.figure.layout.meta["class"] == 0  # r* of "all classes" shows class 0 and says so
    assert "r* is per class" in plain(atlas.ui.info)
    page.set_value(atlas.ui.klass, "class -1")
    wait_for(lambda: atlas.ui.figure.figure.layout.meta["class"] == -1, 20)
    data = bundled_source().data
    i = data.index()[(1.0, 6.0)]
    assert atlas.ui.figure.figure.data[0].z[2][3] == pytest.approx(data.optimum(-1)[i])


def test_go_snaps_to_the_grid_and_moves_the_task_as_typing_does(tab: tuple[Session, Page]) -> None:
    session, page = tab
    atlas = session.atlas
    before = session.engine.state.sweep
    page.set_value(atlas.ui.radius, 1.27)
    page.set_value(atlas.ui.center, 5.4)
    wait_for(lambda: atlas.ui.radius.value == 1.25 and atlas.ui.center.value == 5.5, 20)  # the nearest grid point
    wait_for(lambda: atlas.ui.figure.figure.layout.meta["chosen"] == [1.25, 5.5], 20)  # the ring moved there
    page.set_value(atlas.ui.go, True)
    wait_for(lambda: session.engine.state.inputs.radius == 1.25 and session.engine.state.inputs.center == 5.5, 30)
    wait_for(lambda: session.settled() and session.engine.state.sweep is not before and session.engine.state.solutions != (), 180)
    state = session.engine.state
    assert session.ui.task.radius.value == 1.25 and session.ui.task.center.value == 5.5
    assert state.error is None and state.problem.task.radius == 1.25 and state.problem.task.center == 5.5
    assert state.last_search is not None  # the search re-ran on the new task
    wait_for(lambda: atlas.ui.figure.figure.layout.meta["task"] == [1.25, 5.5], 20)  # the star moved with it
    assert "Moved the task to (R, C) = (1.25, 5.5)" in plain(atlas.ui.message)


def test_go_refuses_while_the_cost_differs_and_switching_fixes_it(tab: tuple[Session, Page]) -> None:
    session, page = tab
    atlas = session.atlas
    page.set_value(session.ui.task.cost, "kinetic")
    wait_for(lambda: session.engine.state.inputs.cost == "kinetic" and session.settled(), 120)
    wait_for(lambda: atlas.ui.switch.visible, 20)
    assert "cost kinetic here, velocity in the atlas" in plain(atlas.ui.info)
    page.set_value(atlas.ui.radius, 0.75)
    wait_for(lambda: atlas.ui.radius.value == 0.75, 20)
    page.set_value(atlas.ui.go, True)
    wait_for(lambda: "Not moved" in plain(atlas.ui.message), 20)
    assert "cost kinetic here, velocity in the atlas" in plain(atlas.ui.message)
    assert session.engine.state.inputs.radius == 1.0  # refused: the task stayed
    page.set_value(atlas.ui.switch, True)
    wait_for(lambda: session.engine.state.inputs.cost == "velocity" and not atlas.ui.switch.visible, 60)
    page.set_value(atlas.ui.go, True)
    wait_for(lambda: session.engine.state.inputs.radius == 0.75, 30)


def test_a_point_outside_the_workspace_is_refused_with_its_reason(tab: tuple[Session, Page]) -> None:
    session, page = tab
    atlas = session.atlas
    page.set_value(atlas.ui.radius, 1.5)
    page.set_value(atlas.ui.center, 7.0)
    wait_for(lambda: atlas.ui.radius.value == 1.5 and atlas.ui.center.value == 7.0, 20)
    page.set_value(atlas.ui.go, True)
    wait_for(lambda: "Not moved" in plain(atlas.ui.message), 20)
    assert "outside the workspace" in plain(atlas.ui.message) and "7.5" in plain(atlas.ui.message)
    assert session.engine.state.inputs.center == 6.0


def test_differences_name_what_differs() -> None:
    spec = bundled_source().data.spec
    assert differences(spec, Inputs()) == []
    assert differences(spec, Inputs(lengths=(3.0, 2.5, 2.1))) == ["link lengths (3, 2.5, 2.1) here, (3, 2.5, 2) in the atlas"]
    assert differences(spec, Inputs(masses=(2.0, 1.0, 1.0))) == []  # the velocity cost has no masses
    (start,) = differences(spec, Inputs(start=Start(mode="fiber")))
    assert "fiber coordinate s here" in start and "θ₁ = 0.785398, elbow up in the atlas" in start
    (elbow,) = differences(spec, Inputs(start=Start(elbow="down")))
    assert "elbow down here" in elbow


@pytest.mark.slow
def test_a_user_dataset_is_offered_beside_the_bundled_one(server, tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    copy = tmp_path / "mine.parquet"
    shutil.copytree(PARQUET, copy)
    user = open_source(copy)
    assert user.name == str(copy) and len(user.data) == 30
    session, page = _open(server, atlas=[bundled_source(), user])
    try:
        atlas = session.atlas
        assert atlas.ui.dataset.options == (BUNDLED_NAME, str(copy))
        page.set_value(atlas.ui.dataset, str(copy))
        wait_for(lambda: atlas.ui.figure.figure.layout.meta["dataset"] == str(copy), 20)
    finally:
        session.close()
        page.close()


def test_a_damaged_user_dataset_is_refused_with_a_clear_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("pyarrow")
    with pytest.raises(RedundancyError, match="no atlas dataset at"):
        open_source(tmp_path / "missing")
    copy = tmp_path / "partial.parquet"
    shutil.copytree(PARQUET, copy)
    (part,) = (copy / "optima").glob("part-*.parquet")
    part.unlink()
    with pytest.raises(RedundancyError, match="has its points file but no optima file"):
        open_source(copy)
    (copy / "folds.json").write_text('{"a": {"folds": [{"homotopy_class": 0}]}}')
    shutil.copytree(PARQUET / "optima", copy / "optima", dirs_exist_ok=True)
    with pytest.raises(RedundancyError, match=r"folds\.json cannot be read"):
        open_source(copy)
    assert main(["dashboard", "--port", "0", "--atlas", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err
    assert "no atlas dataset at" in err and "Traceback" not in err


def test_dashboard_atlas_without_the_extra_says_how_to_install() -> None:
    code = (
        "import sys\n"
        "sys.modules['pyarrow'] = None\n"
        "from redundancy_lab.app.cli import main\n"
        f"sys.exit(main(['dashboard', '--port', '0', '--atlas', {str(PARQUET)!r}]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180)
    assert proc.returncode == 2, proc.stderr
    assert "pip install 'redundancy-lab[atlas]'" in proc.stderr and "Traceback" not in proc.stderr


FOLD_DATA = ROOT / "tests" / "data" / "atlas_fold.parquet"
"""The kinetic arm's 1 × 2 atlas with one fold (see tests/browser/test_atlas_browser.py)."""


@pytest.mark.slow
def test_switching_to_a_user_atlas_arm_cost_and_start_then_going_there(server) -> None:
    pytest.importorskip("pyarrow")
    user = open_source(FOLD_DATA)
    assert len(user.folds) == 1
    session, page = _open(server, atlas=[bundled_source(), user])
    try:
        atlas = session.atlas
        page.set_value(atlas.ui.dataset, str(FOLD_DATA))
        wait_for(lambda: atlas.ui.figure.figure.layout.meta["dataset"] == str(FOLD_DATA), 20)
        diff = atlas.ui.figure.figure.layout.meta["differences"]
        assert len(diff) == 4 and "link lengths (3, 2.5, 2) here, (2.21, 2.87, 2.14) in the atlas" in diff
        assert any("masses" in d for d in diff) and any("elbow up here" in d and "elbow down in the atlas" in d for d in diff)
        (fold,) = [t for t in atlas.ui.figure.figure.data if isinstance(t.meta, dict) and t.meta.get("kind") == "folds"]
        assert fold.y[0] == 1.716 and fold.x[0] == pytest.approx(4.9817033, abs=2e-6)
        page.set_value(atlas.ui.switch, True)
        wait_for(lambda: session.engine.state.inputs.cost == "kinetic" and not atlas.ui.switch.visible, 60)
        inputs = session.engine.state.inputs
        assert inputs.lengths == (2.21, 2.87, 2.14) and inputs.masses == (0.24, 1.71, 0.38)
        assert inputs.start.mode == "theta1" and inputs.start.theta1 == -0.735 and inputs.start.elbow == "down"
        assert (inputs.radius, inputs.center) == (1.0, 6.0)  # the switch leaves the task
        page.set_value(atlas.ui.center, 5.0)
        wait_for(lambda: atlas.ui.center.value == 5.0 and atlas.ui.radius.value == 1.716, 20)
        page.set_value(atlas.ui.go, True)
        wait_for(lambda: (session.engine.state.inputs.radius, session.engine.state.inputs.center) == (1.716, 5.0), 30)
        wait_for(lambda: session.settled() and session.engine.state.problem is not None, 240)
        assert session.engine.state.error is None
        assert session.engine.state.problem.theta0[0] == pytest.approx(-0.735)  # the atlas's start θ₁ at the new task
    finally:
        session.close()
        page.close()
