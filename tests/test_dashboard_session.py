"""A dashboard tab below the browser: a real :class:`Session` on a real viser client.

A viser server runs on a free port and a plain websocket client connects to it
(as the page would, without drawing anything), which gives a real ``ClientHandle``.
GUI events are sent over that websocket the way the page sends them
(``GuiUpdateMessage``, the upload messages), so they travel viser's own path to the
session's callbacks. The tests check the layers: a state change re-renders exactly
the parts whose fields changed, every request type reaches its handler, uploads
are refused by their announced size, and markdown built from data is escaped.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from typing import Any

import msgspec
import pytest
import viser
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from redundancy_lab.app.dashboard import (
    PARTS,
    CancelRequest,
    CatalogRequest,
    ClearRequest,
    Engine,
    LiftRequest,
    LocalRequest,
    OptimizeRequest,
    Part,
    ProblemRequest,
    SearchRequest,
    Session,
    State,
    Status,
    changed_fields,
    escape_markdown,
    parts_for,
    session_to_json,
)
from redundancy_lab.app.dashboard._engine import STATE_FIELDS
from redundancy_lab.app.dashboard._model import MAX_SESSION_BYTES


def wait_for(condition: Callable[[], bool], timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


class Page:
    """A websocket client speaking viser's protocol (reads and drops what the server sends)."""

    def __init__(self, port: int) -> None:
        self.ws = connect(f"ws://127.0.0.1:{port}", subprotocols=[f"viser-v{viser.__version__}"], max_size=None)
        self.received = 0
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        # viser counts a client as connected once its first camera message arrives.
        self.send(
            "ViewerCameraMessage",
            wxyz=(1.0, 0.0, 0.0, 0.0),
            position=(0.0, 0.0, 10.0),
            fov=1.0,
            near=0.01,
            far=1000.0,
            image_height=800,
            image_width=1280,
            look_at=(0.0, 0.0, 0.0),
            up_direction=(0.0, 0.0, 1.0),
        )

    def _read(self) -> None:
        try:
            while True:
                self.ws.recv()
                self.received += 1
        except (ConnectionClosed, OSError):
            return

    def send(self, message_type: str, **fields: Any) -> None:
        self.ws.send(msgspec.msgpack.encode({"type": message_type, **fields}))

    def set_value(self, handle: Any, value: Any) -> None:
        """What the page sends when the user changes a control (or clicks a button: ``True``)."""
        self.send("GuiUpdateMessage", uuid=handle._impl.uuid, updates={"value": value})

    def upload(self, button: Any, name: str, content: bytes, *, announced: int | None = None) -> None:
        """What the page's upload button sends: a start message, then parts of 512 KB."""
        part = 512 * 1024
        parts = [content[i : i + part] for i in range(0, len(content), part)]
        transfer = str(uuid.uuid4())
        button_id = button._impl.uuid
        self.send(
            "FileTransferStartUpload",
            source_component_uuid=button_id,
            transfer_uuid=transfer,
            filename=name,
            mime_type="application/json",
            part_count=len(parts),
            size_bytes=len(content) if announced is None else announced,
        )
        for i, chunk in enumerate(parts):
            self.send("FileTransferPart", source_component_uuid=button_id, transfer_uuid=transfer, part_index=i, content=chunk)

    def close(self) -> None:
        self.ws.close()


@pytest.fixture(scope="module")
def server() -> Iterator[tuple[viser.ViserServer, queue.Queue[viser.ClientHandle]]]:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    clients: queue.Queue[viser.ClientHandle] = queue.Queue()
    srv.on_client_connect(clients.put)
    yield srv, clients
    srv.stop()


@pytest.fixture()
def tab(server: tuple[viser.ViserServer, queue.Queue[viser.ClientHandle]]) -> Iterator[tuple[Session, Page]]:
    srv, clients = server
    page = Page(srv.get_port())
    client = clients.get(timeout=10)
    session = Session(client)
    wait_for(lambda: session.settled() and session.engine.state.solutions != (), 180)
    yield session, page
    session.close()
    page.close()


class Spy:
    """Replaces every renderer of :data:`PARTS` by one that records its part, then draws."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.calls: list[str] = []
        self.lock = threading.Lock()
        for name, part in list(PARTS.items()):
            monkeypatch.setitem(PARTS, name, Part(part.fields, self._wrap(name, part.render), part.interval_s))

    def _wrap(self, name: str, render: Any) -> Any:
        def spy(state: State, ui: Any, ctx: Any) -> bool:
            with self.lock:
                self.calls.append(name)
            return render(state, ui, ctx)

        return spy

    def take(self) -> set[str]:
        with self.lock:
            out = set(self.calls)
            self.calls.clear()
        return out


# The layers without a client. -------------------------------------------------------


def test_the_parts_table_names_only_state_fields_and_covers_every_field() -> None:
    used = {f for part in PARTS.values() for f in part.fields}
    assert used <= set(STATE_FIELDS)
    assert set(STATE_FIELDS) == used  # the optimum is drawn too (its panel and its minima on r(s))


def test_changed_fields_is_the_diff_of_two_states() -> None:
    old = State()
    assert changed_fields(old, old) == frozenset()
    assert changed_fields(old, dataclasses.replace(old, status=Status(last="x"))) == {"status"}
    assert changed_fields(old, dataclasses.replace(old, status=Status())) == frozenset()  # equal value: no change
    assert changed_fields(old, dataclasses.replace(old, selected="S1", compare="S2")) == {"selected", "compare"}
    assert changed_fields(old, dataclasses.replace(old, solutions=(), notes=())) == frozenset()


def test_parts_for_follows_the_table() -> None:
    assert parts_for({"status"}) == ["status"]
    assert parts_for({"compare"}) == ["phase", "winding", "solutions", "motion"]
    assert parts_for({"selected"}) == ["sweep", "phase", "winding", "solutions", "motion"]
    assert parts_for({"local"}) == ["local"]
    assert parts_for(set()) == []
    assert parts_for(STATE_FIELDS) == list(PARTS)


# A session on a real client. --------------------------------------------------------


def test_a_state_change_re_renders_exactly_the_parts_of_its_fields(tab: tuple[Session, Page], monkeypatch: Any) -> None:
    session, _ = tab
    spy = Spy(monkeypatch)
    engine = session.engine
    label = engine.state.selected
    assert label is not None
    engine.select(label)  # no change: nothing is drawn
    time.sleep(0.6)
    assert spy.take() == set()
    engine.set_compare(label)
    wait_for(session.settled)
    time.sleep(0.6)
    assert spy.take() == {"phase", "winding", "solutions", "motion"}
    engine.select(None)
    wait_for(session.settled)
    time.sleep(0.6)
    assert spy.take() == {"sweep", "phase", "winding", "solutions", "motion"}


def test_every_request_type_reaches_its_handler(tab: tuple[Session, Page], monkeypatch: Any) -> None:
    session, page = tab
    engine = session.engine
    submitted: list[Any] = []
    real_submit = engine.submit

    def submit(request: Any) -> None:
        submitted.append(request)
        real_submit(request)

    monkeypatch.setattr(engine, "submit", submit)
    handled: list[Any] = []

    def fake(eng: Engine, problem: Any, request: Any, messages: list[str]) -> list[str]:
        handled.append(request)
        messages.append(f"handled {type(request).__name__}")
        return [request.name]

    for kind in (CatalogRequest, LiftRequest, OptimizeRequest, LocalRequest):
        monkeypatch.setitem(Engine.JOB_HANDLERS, kind, fake)
    ui = session.ui
    clicks = [
        (ui.solutions.find_all, CatalogRequest()),
        (ui.solutions.lift, LiftRequest()),
        (ui.solutions.optimize, OptimizeRequest()),
        (ui.plots.local_run, LocalRequest(cycles=5, gradient="none")),
    ]
    for button, expected in clicks:
        page.set_value(button, True)
        wait_for(lambda expected=expected: expected in handled and not engine.worker.busy, 30)
        assert any(f"handled {type(expected).__name__}" in m for m in engine.state.messages)
    page.set_value(ui.solutions.cancel, True)
    page.set_value(ui.search.run, True)
    page.set_value(ui.solutions.clear, True)
    page.set_value(ui.task.radius, 1.1)
    wait_for(lambda: len(submitted) >= 8 and session.settled(), 60)
    kinds = [type(r) for r in submitted]
    assert kinds[:4] == [CatalogRequest, LiftRequest, OptimizeRequest, LocalRequest]
    assert {CancelRequest, SearchRequest, ClearRequest, ProblemRequest} <= set(kinds[4:])
    problem = next(r for r in submitted if isinstance(r, ProblemRequest))
    assert problem.inputs.radius == 1.1
    wait_for(lambda: engine.state.inputs.radius == 1.1 and session.settled(), 60)
    assert engine.state.sweep is not None


def test_a_job_request_of_another_type_is_refused(tab: tuple[Session, Page]) -> None:
    session, _ = tab
    with pytest.raises(TypeError, match="not a job request"):
        session.engine.run_job(SearchRequest(session.search_params()))  # type: ignore[arg-type]


def test_a_local_scheme_beyond_its_bound_is_refused_with_the_bound(tab: tuple[Session, Page]) -> None:
    session, page = tab
    page.set_value(session.ui.plots.local_cycles, 1308)  # what the box sends for a typed "1e308"
    page.set_value(session.ui.plots.local_run, True)
    wait_for(lambda: any("cycles K" in m for m in session.engine.state.messages), 30)
    assert any("[1, 50], got 1308" in m for m in session.engine.state.messages)
    assert session.engine.state.local is None


def test_sweep_samples_beyond_the_bound_give_a_message_with_the_bound(tab: tuple[Session, Page]) -> None:
    session, page = tab
    page.set_value(session.ui.task.samples, 99_999_999)
    wait_for(lambda: session.engine.state.error is not None and session.settled(), 30)
    error = session.engine.state.error
    assert "sweep samples = 99,999,999 is outside [101, 4001]" in error
    content = session.ui.header.message.content
    assert "A value is out of its allowed range" in content  # plain words first
    assert "<details><summary>technical detail</summary>" in content and "outside [101, 4001]" in content


def test_an_upload_announced_too_large_is_refused_before_its_parts_are_buffered(tab: tuple[Session, Page]) -> None:
    session, page = tab
    assert session.upload_guard
    transfers = session.client.gui._current_file_upload_states
    big = b" " * (MAX_SESSION_BYTES + 600_000)  # 3 parts
    page.upload(session.ui.export.load, "big.json", big)
    wait_for(lambda: "refused before upload" in session.ui.header.message.content, 10)
    time.sleep(0.3)  # the parts arrive after the start message
    assert transfers == {}
    assert escape_markdown("1,600,000 bytes; a session file may have at most 1,000,000") in session.ui.header.message.content
    assert session.engine.state.inputs.radius == 1.0  # the session is untouched


def test_a_small_upload_loads_through_viser_and_a_crafted_label_is_escaped(tab: tuple[Session, Page]) -> None:
    session, page = tab
    state = session.engine.state
    label = "<img src=x onerror=alert(1)>"
    text = session_to_json(
        dataclasses.replace(state.inputs, radius=1.05),
        state.search_params,
        [dataclasses.replace(state.solutions[0], label=label[:32])],
        theta0=None,
        manipulability=None,
        last_search=None,
        selected=label[:32],
    )
    page.upload(session.ui.export.load, "<b>x</b>.json", text.encode())
    wait_for(lambda: session.engine.state.inputs.radius == 1.05 and session.engine.state.solutions != (), 60)
    wait_for(session.settled)
    table = session.ui.solutions.table.content
    assert "&lt;img src\\=x onerror\\=alert\\(1\\)&gt;" in table
    assert "<img" not in table


def test_optimise_shows_what_it_found_and_go_there_keeps_its_class(tab: tuple[Session, Page]) -> None:
    session, page = tab
    engine = session.engine
    ui = session.ui
    engine.run_search(dataclasses.replace(session.search_params(), mu0=5.0))
    wait_for(lambda: len(engine.state.solutions) >= 2 and session.settled(), 60)
    engine.run_search(session.search_params())  # μ₀ = 0 again: class 0 is selected and μ₀ = 0 is the last search
    wait_for(lambda: session.settled() and engine.state.solution(engine.state.selected).homotopy_class == 0, 60)
    other = next(f for f in engine.state.solutions if f.homotopy_class == -1)
    engine.select(other.label)
    page.set_value(ui.solutions.optimize, True)
    wait_for(lambda: engine.state.optimum is not None and session.settled(), 120)
    opt = engine.state.optimum
    assert opt is not None and opt.homotopy_class == -1
    p = opt.optimum.point
    text = ui.solutions.optimum.content
    assert ui.solutions.optimum.visible and ui.solutions.go_optimum.visible
    assert f"{p.theta0[0]:.4f}" in text and f"{p.r:.6g}" in text and "‖θ̇(t₁) − θ̇(t₀)‖" in text
    assert "Go to the optimal start" in text
    minima = session.ctx.figures["lifting"].layout.meta["minima"]
    assert any(m["best"] and m["class"] == -1 and abs(m["s"] - p.s) < 1e-9 for m in minima)
    engine.run_job(OptimizeRequest(klass=0))  # a second class: both classes' minima are marked
    wait_for(lambda: len(engine.state.optima) == 2 and session.settled(), 120)
    wait_for(lambda: len(session.ctx.figures["lifting"].layout.meta["minima"]) > len(minima), 30)
    minima = session.ctx.figures["lifting"].layout.meta["minima"]
    assert {m["class"] for m in minima if m["best"]} == {-1, 0}
    engine.run_job(OptimizeRequest(klass=-1))  # go there below uses the last optimum: class −1 again
    wait_for(lambda: engine.state.optimum.homotopy_class == -1 and session.settled(), 120)
    page.set_value(ui.solutions.go_optimum, True)
    wait_for(lambda: engine.state.inputs.start.mode == "fiber" and session.settled(), 120)
    wait_for(session.settled, 60)
    state = engine.state
    sel = state.solution(state.selected)
    assert sel is not None and sel.homotopy_class == -1, [(f.label, f.homotopy_class) for f in state.solutions]
    assert abs(sel.result.shot.r - p.r) < 1e-6 * p.r
    assert max(abs(a - b) for a, b in zip(ui.start.typed.value, p.theta0, strict=True)) < 1e-4  # typed box followed
    assert "You are at the optimal start" in ui.solutions.optimum.content


def test_mu0_and_sigma_re_run_the_search_live_and_the_newest_wins(tab: tuple[Session, Page]) -> None:
    session, page = tab
    engine = session.engine
    wait_for(session.settled, 60)
    for mu0 in (1.0, 2.0, 3.0, 4.0, 5.0):  # a drag of the μ₀ slider
        page.set_value(session.ui.search.mu0, mu0)
        time.sleep(0.01)
    wait_for(lambda: engine.state.search_params.mu0 == 5.0 and session.settled(), 60)
    state = engine.state
    assert state.last_search is not None and state.last_search.converged
    assert state.solution(state.last_search_label).homotopy_class == -1  # μ₀ = 5 finds solution B's class
    page.set_value(session.ui.search.sigma, 0.3)
    wait_for(lambda: engine.state.search_params.sigma == 0.3 and session.settled(), 60)
    assert engine.state.search_params.mu0 == 5.0 and engine.state.last_search is not None


def test_failures_are_said_in_plain_words_with_the_detail_folded_away() -> None:
    from redundancy_lab.app.dashboard._render import messages_markdown
    from redundancy_lab.app.dashboard._text import DEFAULT_WORDS, folded, plain_words, with_detail

    assert "smaller radius R" in plain_words("the circle (R=3, C=6) leaves the workspace of reach 9: …")
    assert "straight or folded" in plain_words("θ(t₀) is at or near a singular configuration: σ_min(J) = 1e-9")
    assert plain_words("something nobody foresaw") == DEFAULT_WORDS
    text = folded("**plain**", "<img src=x onerror=alert(1)> a\n\nb")
    assert "<img" not in text and "&lt;img src=x onerror=alert(1)&gt; a b</details>" in text
    assert text.startswith("**plain**\n\n<details><summary>technical detail</summary>")
    state = State(
        error="the circle (R=3, C=6) leaves the workspace of reach 9",
        messages=(with_detail("S3 was lost: it could not be found again on the new task.", "stalled: no step down to 1e-7"),),
    )
    shown = messages_markdown(state)
    assert "Invalid input" in shown and "smaller radius R" in shown
    assert shown.index("smaller radius R") < shown.index("<details>")  # plain words first, detail folded below
    assert "S3 was lost" in shown and "<summary>technical detail</summary>stalled: no step down to 1e-7</details>" in shown


def test_jargon_has_hover_hints(tab: tuple[Session, Page]) -> None:
    from redundancy_lab.app.dashboard._text import HINTS, hint

    session, _ = tab
    wait_for(lambda: session.settled() and bool(session.engine.state.solutions), 60)
    ui = session.ui
    for term in ("s", "M_m", "Z"):
        assert hint(term) in ui.start.theta0.content
    assert hint("‖Δθ̇‖") in ui.solutions.table.content
    assert hint("‖θ̇(t₁) − θ̇(t₀)‖") in ui.search.result.content
    assert all(h.hint for h in (ui.start.fiber_s, ui.search.mu0, ui.search.sigma))
    assert "M_m" in ui.search.mu0.hint and "<" not in "".join(HINTS.values())  # plain text titles


@pytest.mark.parametrize(
    "inputs",
    [
        {},
        {"radius": 1.4},
        {"center": -5.0, "radius": 2.0},
        {"radius": 0.5, "center": 2.5, "lengths": (3.0, 1.0, 1.0)},  # an arm with an unreachable disc (inner 1)
        {"radius": 0.4, "center": -3.0, "lengths": (3.0, 1.0, 1.0)},  # the same on the other side of the base
    ],
)
def test_the_r_and_c_bands_are_exactly_the_circles_in_the_workspace(inputs: dict[str, Any]) -> None:
    from redundancy_lab.app.dashboard import Inputs
    from redundancy_lab.app.dashboard._controls import task_band
    from redundancy_lab.core import Arm, CircleTask, RedundancyError

    base = Inputs(**inputs)
    arm = Arm.create(base.lengths)

    def check(radius: float, center: float) -> None:
        CircleTask.create(radius, center).check_workspace(arm)

    check(base.radius, base.center)  # the current circle is in the workspace
    band = task_band(base)
    assert band is not None
    (r_lo, r_hi), (c_lo, c_hi) = band
    assert r_lo <= base.radius <= r_hi and c_lo <= base.center <= c_hi
    for r in (r_lo, r_hi, 0.5 * (r_lo + r_hi)):
        check(r, base.center)  # every R of the band is valid at this C
    for c in (c_lo, c_hi, 0.5 * (c_lo + c_hi)):
        check(base.radius, c)  # every C of the band is valid at this R
    beyond = [(r, base.center) for r in (r_lo - 0.02, r_hi + 0.02) if r >= 0.05]
    beyond += [(base.radius, c) for c in (c_lo - 0.02, c_hi + 0.02)]
    for r, c in beyond:  # just beyond the band: outside the workspace
        with pytest.raises(RedundancyError):
            check(r, c)


def test_no_band_for_a_circle_outside_the_workspace() -> None:
    from redundancy_lab.app.dashboard import Inputs
    from redundancy_lab.app.dashboard._controls import task_band

    assert task_band(Inputs(radius=3.0)) is None
    assert task_band(Inputs(radius=3.0, center=0.5, lengths=(3.0, 1.0, 1.0))) is None  # round the unreachable disc


def test_the_r_slider_follows_c(tab: tuple[Session, Page]) -> None:
    session, page = tab
    wait_for(session.settled, 60)
    assert session.ui.task.radius.max == 1.49 and session.ui.task.center.max == 6.49
    page.set_value(session.ui.task.center, 6.4)
    wait_for(lambda: session.engine.state.inputs.center == 6.4 and session.settled(), 60)
    assert session.ui.task.radius.max == 1.09  # with C = 6.4 a circle of R > 1.1 leaves the reach 7.5


# A loaded session: solutions re-solved at their own task, then tracked. -----------------


class _Quiet:
    """A view that only keeps the newest state."""

    def update(self, state: State, changed: frozenset[str]) -> None:
        self.state = state


def test_a_loaded_solution_is_re_solved_at_its_own_task_and_tracked_in_its_class() -> None:
    from redundancy_lab.app.dashboard import Inputs, SearchParams, session_from_json

    first = Engine(_Quiet(), name="saved")
    try:
        first.set_inputs(Inputs(radius=1.0))
        first.run_search(SearchParams(mu0=5.0))
        assert first.worker.wait_idle(120)
        saved = first.state
        assert saved.solutions and saved.solutions[0].homotopy_class is not None
        label, klass = saved.solutions[0].label, saved.solutions[0].homotopy_class
        # the session's task is R = 1.05; the solution was solved at R = 1.0 (its own task)
        text = session_to_json(
            dataclasses.replace(saved.inputs, radius=1.05),
            saved.search_params,
            saved.solutions,
            theta0=saved.problem.theta0,
            manipulability=None,
            last_search=None,
            selected=label,
            task=saved.inputs,
        )
    finally:
        first.close()
    loaded = session_from_json(text)
    assert loaded.tasks == (saved.inputs,)
    other = Engine(_Quiet(), name="loaded")
    try:
        other.load(loaded)
        assert other.worker.wait_idle(120)
        s = other.state
        sol = s.solution(label)
        assert s.inputs.radius == 1.05 and sol is not None
        assert sol.homotopy_class == klass
        assert "tracked from" in sol.origin and "R moved" in sol.origin
    finally:
        other.close()
