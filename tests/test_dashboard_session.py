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
import json
import queue
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from typing import Any

import msgspec
import numpy as np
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
    session_from_json,
    session_to_json,
)
from redundancy_lab.app.dashboard import _export as export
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
    assert parts_for({"compare"}) == ["phase", "winding", "solutions", "motion", "joint_trajectories", "stroboscope"]
    assert parts_for({"selected"}) == ["sweep", "phase", "winding", "solutions", "motion", "joint_trajectories", "stroboscope"]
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
    assert spy.take() == {"phase", "winding", "solutions", "motion", "joint_trajectories", "stroboscope"}
    engine.select(None)
    wait_for(session.settled)
    time.sleep(0.6)
    assert spy.take() == {"sweep", "phase", "winding", "solutions", "motion", "joint_trajectories", "stroboscope"}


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
    wait_for(lambda: session.settled() and engine.state.solution(engine.state.selected).solution.homotopy_class.value == 0, 60)
    other = next(f for f in engine.state.solutions if f.solution.homotopy_class.value == -1)
    engine.select(other.label)
    page.set_value(ui.solutions.optimize, True)
    wait_for(lambda: engine.state.optimum is not None and session.settled(), 120)
    opt = engine.state.optimum
    assert opt is not None and opt.homotopy_class.value == -1
    p = opt.optimum.point
    text = ui.solutions.optimum.content
    assert ui.solutions.optimum.visible and ui.solutions.go_optimum.visible
    assert f"{p.solution.theta0[0]:.4f}" in text and f"{p.solution.r:.6g}" in text and "‖θ̇(t₁) − θ̇(t₀)‖" in text
    assert "Go to the optimal start" in text
    minima = session.ctx.figures["lifting"].layout.meta["minima"]
    assert any(m["best"] and m["class"] == -1 and abs(m["s"] - p.s) < 1e-9 for m in minima)
    engine.run_job(OptimizeRequest(klass=0))  # a second class: both classes' minima are marked
    wait_for(lambda: len(engine.state.optima) == 2 and session.settled(), 120)
    wait_for(lambda: len(session.ctx.figures["lifting"].layout.meta["minima"]) > len(minima), 30)
    minima = session.ctx.figures["lifting"].layout.meta["minima"]
    assert {m["class"] for m in minima if m["best"]} == {-1, 0}
    engine.run_job(OptimizeRequest(klass=-1))  # go there below uses the last optimum: class −1 again
    wait_for(lambda: engine.state.optimum.homotopy_class.value == -1 and session.settled(), 120)
    page.set_value(ui.solutions.go_optimum, True)
    wait_for(lambda: engine.state.inputs.start.mode == "fiber" and session.settled(), 120)
    wait_for(session.settled, 60)
    state = engine.state
    sel = state.solution(state.selected)
    assert sel is not None and sel.solution.homotopy_class.value == -1, [
        (f.label, f.solution.homotopy_class.value) for f in state.solutions
    ]
    assert abs(sel.result.shot.solution.r - p.solution.r) < 1e-6 * p.solution.r
    assert max(abs(a - b) for a, b in zip(ui.start.typed.value, p.solution.theta0, strict=True)) < 1e-4  # typed box followed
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
    assert state.solution(state.last_search_label).solution.homotopy_class.value == -1  # μ₀ = 5 finds solution B's class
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


# The tab "Joint trajectories" (Figs. 3, 5, 6 and the stroboscope, Fig. 7). -----------------------


def _trace_y(fig: Any, solution: str, quantity: str) -> list[list[float]]:
    return [list(t.y) for t in fig.data if t.meta and t.meta.get("solution") == solution and t.meta.get("quantity") == quantity]


def test_the_joint_trajectories_follow_the_selection_and_the_compared_solution(tab: tuple[Session, Page]) -> None:
    session, page = tab
    engine = session.engine
    engine.run_search(dataclasses.replace(session.search_params(), mu0=5.0))  # solution B beside A
    wait_for(lambda: len(engine.state.solutions) >= 2 and session.settled(), 60)
    a = next(f for f in engine.state.solutions if f.solution.homotopy_class.value == 0)
    b = next(f for f in engine.state.solutions if f.solution.homotopy_class.value == -1)
    ui = session.ui
    for chosen in (a, b):
        page.set_value(ui.solutions.selected, next(e for e in ui.solutions.selected.options if e.startswith(chosen.label + ":")))
        wait_for(lambda chosen=chosen: engine.state.selected == chosen.label and session.settled(), 30)
        wait_for(
            lambda chosen=chosen: session.ctx.figures["joint_trajectories"].layout.meta["solutions"][0]["label"] == chosen.label,
            10,
        )
        fig = session.ctx.figures["joint_trajectories"]
        assert ui.plots.motion.trajectories.figure is fig  # what the page was sent
        thetas = _trace_y(fig, chosen.label, "theta")
        assert len(thetas) == 3 and all(len(y) == len(chosen.t) for y in thetas)
        assert max(abs(y - v) for j, ys in enumerate(thetas) for y, v in zip(ys, chosen.theta[:, j], strict=True)) == 0.0
        assert chosen.theta_dot is not None  # kept from the same integration
        assert _trace_y(fig, chosen.label, "theta_dot")[2] == list(chosen.theta_dot[:, 2])
        wait_for(lambda chosen=chosen: session.ctx.figures["stroboscope"].layout.meta["poses"] == {chosen.label: 12}, 10)
    engine.set_compare(a.label)  # B selected, A compared: both drawn, A dashed
    wait_for(lambda: len(session.ctx.figures["joint_trajectories"].layout.meta["solutions"]) == 2, 30)
    fig = session.ctx.figures["joint_trajectories"]
    assert [s["label"] for s in fig.layout.meta["solutions"]] == [b.label, a.label]
    assert {t.line.dash for t in fig.data if t.meta and t.meta.get("solution") == a.label and t.meta["quantity"] == "theta"} == {
        "dash"
    }
    wait_for(lambda: set(session.ctx.figures["stroboscope"].layout.meta["poses"]) == {a.label, b.label}, 30)
    page.set_value(ui.plots.motion.strobe_compare, False)  # the stroboscope without the compared solution
    wait_for(lambda: set(session.ctx.figures["stroboscope"].layout.meta["poses"]) == {b.label}, 30)


def test_the_joint_trajectories_csv_holds_the_solutions_numbers(tab: tuple[Session, Page], monkeypatch: Any) -> None:
    import csv
    import io

    session, page = tab
    engine = session.engine
    sent: list[tuple[str, bytes]] = []
    monkeypatch.setattr(session.client, "send_file_download", lambda name, content, **kw: sent.append((name, content)))
    sel = engine.state.solution(engine.state.selected)
    assert sel is not None and sel.theta_dot is not None
    page.set_value(session.ui.export.motion.trajectories_csv, True)
    wait_for(lambda: len(sent) == 1, 10)
    name, content = sent[0]
    assert name == f"joint_trajectories_{sel.label}.csv"
    rows = list(csv.reader(io.StringIO(content.decode())))
    assert rows[0][:4] == ["label", "homotopy_class", "mu_f", "t"] and rows[0][-3:] == ["p", "p_motion", "p_potential"]
    body = rows[1:]
    assert len(body) == len(sel.t) and {r[0] for r in body} == {sel.label}
    for r, t, th, thd in zip(body, sel.t, sel.theta, sel.theta_dot, strict=True):
        values = [float(c) for c in r[3:]]
        assert abs(values[0] - t) < 1e-12
        assert max(abs(x - y) for x, y in zip(values[1:7], [*th, *thd], strict=True)) < 1e-10
        assert abs(values[-3] - 0.5 * float(thd @ thd)) < 1e-9 and values[-1] == 0.0  # velocity cost: p = ½‖θ̇‖²
    page.set_value(session.ui.export.motion.stroboscope_csv, True)
    wait_for(lambda: len(sent) == 2, 10)
    name, content = sent[1]
    assert name == f"stroboscope_{sel.label}.csv"
    rows = list(csv.reader(io.StringIO(content.decode())))
    assert len(rows) == 1 + 12 and rows[0][-2:] == ["tip_x", "tip_y"]
    for r in rows[1:]:
        tip = (float(r[-2]), float(r[-1]))
        assert abs(((tip[0] - 6.0) ** 2 + tip[1] ** 2) ** 0.5 - 1.0) < 1e-6  # the tip on Task 1's circle
    figures_offered = (
        ("joint trajectories", "joint_trajectories", "trajectories"),
        ("motion (Fig. 7)", "stroboscope", "stroboscope"),
    )
    for name, part, kind in figures_offered:
        page.set_value(session.ui.export.figure, name)
        wait_for(lambda name=name: session.ui.export.figure.value == name, 10)
        before = len(sent)
        page.set_value(session.ui.export.figure_html, True)
        wait_for(lambda before=before: len(sent) == before + 1, 10)
        filename, content = sent[-1]
        assert filename == f"{part}.html"
        html = content.decode()
        assert html.lstrip().lower().startswith(("<!doctype html>", "<html>")) and f'"kind":"{kind}"' in html
        assert f'"solution":"{sel.label}"' in html  # the traces of the selected solution
    engine.select(None)
    wait_for(session.settled)
    page.set_value(session.ui.export.motion.trajectories_csv, True)
    wait_for(lambda: "Nothing to export" in session.ui.header.message.content, 10)
    assert len(sent) == 4


# 4 links: the μ-plane, the catalog's roots ranked by r, the joint loops. -------------


def _table_rows(markdown: str) -> list[list[str]]:
    rows = [line.strip("|").split("|") for line in markdown.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in row] for row in rows[1:]]  # without the header


def test_four_links_give_the_heat_map_a_table_ranked_by_r_and_the_joint_loops(tab: tuple[Session, Page]) -> None:
    import json

    from redundancy_lab.app.dashboard import _export as export
    from redundancy_lab.app.dashboard import _four_link as four_link

    session, page = tab
    engine, ui = session.engine, session.ui
    drawn: list[dict[str, Any]] = []
    original = four_link.plane_figure

    def record(state: State) -> Any:
        fig = original(state)
        if fig is not None:
            drawn.append(dict(fig.layout.meta))
        return fig

    four_link_plane = four_link.plane_figure
    try:
        four_link.plane_figure = record  # type: ignore[assignment]
        page.set_value(ui.links.links, "4")
        wait_for(lambda: engine.state.catalog_nd is not None and session.settled(), 120)
    finally:
        four_link.plane_figure = four_link_plane  # type: ignore[assignment]
    state = engine.state
    assert state.problem is not None and state.problem.arm.n == 4 and state.error is None
    assert state.inputs.lengths == (3.0, 2.5, 2.0, 1.0) and state.inputs.start.theta2 == -0.8
    assert drawn[0]["coarse"] and drawn[0]["samples"] == [31, 31]  # the coarse grid first …
    assert not drawn[-1]["coarse"] and drawn[-1]["samples"] == [51, 51]  # … then the catalog's
    meta = session.ctx.figures["sweep"].layout.meta
    cat = state.catalog_nd
    assert meta["kind"] == "plane" and len(meta["roots"]) >= len(cat.solutions) > 3
    assert [q["rank"] for q in meta["roots"][: len(cat.solutions)]] == list(range(1, len(cat.solutions) + 1))
    assert session.ctx.figures["phase"].layout.meta["kind"] == "loops"
    rows = _table_rows(ui.solutions.table.content)
    assert [int(r[0]) for r in rows] == list(range(1, len(rows) + 1)) and len(rows) == len(state.solutions)
    rs = [float(r[3]) for r in rows]
    assert rs == sorted(rs) and rs[0] == pytest.approx(cat.solutions[0].solution.r, rel=1e-3)
    assert "ranked by r" in ui.solutions.table.content and "not defined for 4 links" in ui.solutions.table.content
    assert ui.links.length4.visible and ui.links.mu0_2.visible and ui.links.theta2.visible
    for handle in four_link.three_only(ui):
        assert handle.disabled and "for 3 links only" in handle.hint
    cheapest = rows[0][1].lstrip("▶")
    # select the second root in the dropdown, as the page does
    second = rows[1][1].lstrip("▶")
    entry = next(e for e in ui.solutions.selected.options if e.startswith(f"{second}:"))
    page.set_value(ui.solutions.selected, entry)
    wait_for(lambda: engine.state.selected == second and session.settled(), 30)
    wait_for(lambda: session.ctx.figures["sweep"].layout.meta["selected"] == second, 30)
    wait_for(lambda: session.ctx.figures["phase"].layout.meta["selected"] == second, 30)
    # μ₀,₂ re-runs the search live from (μ₀, μ₀,₂)
    page.set_value(ui.links.mu0_2, 0.5)
    wait_for(lambda: engine.state.search_params.mu0_rest == (0.5,) and session.settled(), 60)
    res = engine.state.last_search
    assert res is not None and res.mu_f.shape == (2,) and res.converged
    assert engine.state.solution(engine.state.last_search_label) is not None
    # a slider change keeps the labels of the roots that move only a little
    page.set_value(ui.links.length4, 1.02)
    wait_for(lambda: engine.state.inputs.lengths[3] == 1.02 and engine.state.catalog_nd is not None and session.settled(), 120)
    assert cheapest in {f.label for f in engine.state.solutions}
    # export: the session stores μ as arrays of shape (2,), the CSVs have the fourth angle and the plane
    doc = json.loads(export.session_bytes(engine.state))
    assert doc["inputs"]["lengths"] == [3.0, 2.5, 2.0, 1.02] and isinstance(doc["search"]["mu0"], list)
    assert len(doc["search"]["mu0"]) == 2 and all(len(s["mu_f"]) == 2 for s in doc["solutions"])
    loaded = session_from_json(json.dumps(doc))
    assert all(len(mu) == 2 for _, mu in loaded.solutions)  # type: ignore[arg-type]
    assert export.trajectories_bytes(engine.state).decode().splitlines()[0].replace('"', "").endswith("theta3,theta4")
    assert export.sweep_bytes(engine.state).decode().splitlines()[0] == "mu1,mu2,E,r"
    # back to 3 links: classes, the E(μ) sweep and the 3-link controls return
    page.set_value(ui.links.links, "3")
    wait_for(lambda: engine.state.problem.arm.n == 3 and engine.state.solutions != () and session.settled(), 120)
    assert engine.state.plane is None and engine.state.sweep is not None
    assert session.ctx.figures["sweep"].layout.meta["kind"] == "sweep"
    assert all(f.solution.homotopy_class.value is not None for f in engine.state.solutions)
    assert not any(h.disabled for h in four_link.three_only(ui)) and not ui.links.length4.visible


def test_a_four_link_session_file_loads_and_is_re_solved(tab: tuple[Session, Page]) -> None:
    from redundancy_lab.app.dashboard._model import Inputs as In
    from redundancy_lab.app.dashboard._model import SearchParams as Sp

    session, page = tab
    engine = session.engine
    doc = {
        "format": "redundancy-lab-session",
        "version": 1,
        "inputs": {**dataclasses.asdict(In(lengths=(3.0, 2.5, 2.0, 1.0), masses=(1.0,) * 4))},
        "search": {"mu0": [0.0, 0.0], "sigma": 0.5, "method": "newton", "tol": 1e-8, "max_iter": 100},
        "solutions": [{"label": "mine", "mu_f": [6.3224, -1.0867]}],
        "selected": "mine",
    }
    doc["inputs"]["lengths"] = list(doc["inputs"]["lengths"])
    doc["inputs"]["masses"] = list(doc["inputs"]["masses"])
    import json

    page.upload(session.ui.export.load, "four.json", json.dumps(doc).encode())
    wait_for(lambda: engine.state.catalog_nd is not None and session.settled(), 120)
    state = engine.state
    assert session.ui.links.links.value == "4" and session.ui.links.length4.value == 1.0
    mine = state.solution("mine")
    assert mine is not None and tuple(mine.solution.mu) == pytest.approx((6.3224, -1.0867), abs=1e-3)  # the label is kept
    assert Sp().mu0_rest == ()
    engine.run_job(CatalogRequest())  # "find all" for 4 links: the catalog on the finer grid
    wait_for(lambda: engine.state.catalog_nd is not None and engine.state.catalog_nd.samples == 101 and session.settled(), 180)
    assert session.ctx.figures["sweep"].layout.meta["samples"] == [101, 101]
    assert len(engine.state.catalog_nd.solutions) >= len(state.catalog_nd.solutions) - 3
    engine.run_job(LocalRequest(cycles=2, gradient="none"))  # the local scheme works for any n
    wait_for(lambda: engine.state.local is not None and session.settled(), 120)
    assert len(engine.state.local.local.drift) == 2
    engine.run_job(LiftRequest())  # not for 4 links: said in plain words, nothing breaks
    wait_for(lambda: any("could not run" in m for m in engine.state.messages) and session.settled(), 60)
    assert any("3 links" in m for m in engine.state.messages) and engine.state.lifting == ()


def test_four_link_sliders_newest_wins(tab: tuple[Session, Page]) -> None:
    session, page = tab
    engine, ui = session.engine, session.ui
    page.set_value(ui.links.links, "4")
    wait_for(lambda: engine.state.catalog_nd is not None and session.settled(), 120)
    values = (1.01, 1.02, 1.03, 1.04, 1.05)
    for v in values:  # a drag of l₄
        page.set_value(ui.links.length4, v)
        time.sleep(0.01)
    wait_for(lambda: engine.state.inputs.lengths[3] == 1.05 and engine.state.catalog_nd is not None and session.settled(), 120)
    meta = session.ctx.figures["sweep"].layout.meta
    assert meta["lengths"] == [3.0, 2.5, 2.0, 1.05] and not meta["coarse"]
    assert session.ctx.figures["phase"].layout.meta["lengths"] == [3.0, 2.5, 2.0, 1.05]
    assert engine.state.problem is not None and engine.state.problem.arm.lengths[3] == 1.05


# Obstacle discs: the Task folder's potential, ρ and discs, and the disc gizmos. -----------


def drag(page: Page, session: Session, index: int, path: list[tuple[float, float]]) -> None:
    """What the page's transform gizmo sends while disc ``index`` is dragged along ``path``."""
    name = session.obstacles.gizmo(index).name
    owner = str(session.client.client_id)
    page.send("TransformControlsDragStartMessage", name=name, owner=owner)
    for x, y in path:
        page.send("TransformControlsUpdateMessage", name=name, wxyz=(1.0, 0.0, 0.0, 0.0), position=(x, y, 0.0), owner=owner)
        time.sleep(0.03)
    page.send("TransformControlsDragEndMessage", name=name, owner=owner)


def test_a_disc_over_the_start_is_said_its_links_drawn_red_and_its_configurations_shaded(tab: tuple[Session, Page]) -> None:
    session, page = tab
    c = session.ui.task.obstacles
    phase0 = session.ctx.figures["phase"].layout.meta
    assert phase0["obstacle_shaded"] is None  # no discs: no map
    page.set_value(c.add, True)
    wait_for(lambda: session.engine.state.inputs.obstacles == ((4.5, -1.5, 0.5),) and session.settled(), 60)
    assert session.obstacles.discs == [(4.5, -1.5, 0.5)]
    assert "disc 1 | 4.500 | -1.500 | 0.500" in c.table.content
    state = session.engine.state
    assert state.problem is not None and not state.problem.cost_spec.has_potential  # potential none: drawn only
    assert any("not in the cost (potential none)" in n for n in state.notes)
    page.set_value(c.x, 1.0)  # the boxes edit the disc: over link 1 at θ(t₀) = (π/4, …)
    page.set_value(c.y, 1.0)
    wait_for(lambda: session.engine.state.inputs.obstacles == ((1.0, 1.0, 0.5),) and session.settled(), 60)
    notes = session.engine.state.notes
    assert any("Disc 1 covers the start configuration (link 1 inside it)" in n for n in notes), notes
    assert "Disc 1 covers the start configuration" in session.ui.header.message.content
    wait_for(lambda: session.obstacles.red_pieces["arm"] >= 1, 10)
    assert session.obstacles.gizmo(0).position[:2].tolist() == [1.0, 1.0]
    assert session.obstacles.red_pieces["ghosts"] == 0  # ghosts hidden
    page.set_value(session.ui.playback.ghosts, True)
    wait_for(lambda: session.obstacles.red_pieces["ghosts"] >= 1, 10)  # the ghost at t₀ is θ(t₀): link 1 in the disc
    page.set_value(session.ui.playback.ghosts, False)
    wait_for(lambda: session.obstacles.red_pieces["ghosts"] == 0, 10)
    meta = session.ctx.figures["phase"].layout.meta
    assert meta["obstacle_shaded"] > 0 and meta["obstacle_grid"] == 121
    page.set_value(c.delete, True)
    wait_for(lambda: session.engine.state.inputs.obstacles == () and session.settled(), 60)
    wait_for(lambda: session.obstacles.red_pieces["arm"] == 0, 10)
    assert session.ctx.figures["phase"].layout.meta["obstacle_shaded"] is None
    assert c.table.content == "no discs"


def test_dragging_a_disc_previews_the_sweep_then_sweeps_in_full_and_follows_the_solutions(tab: tuple[Session, Page]) -> None:
    session, page = tab
    c = session.ui.task.obstacles
    before = session.engine.state.sweep
    assert before is not None
    labels = {f.label for f in session.engine.state.solutions}
    page.set_value(c.potential, "obstacles")
    page.set_value(c.rho, 2.0)
    page.set_value(c.add, True)
    wait_for(lambda: session.engine.state.inputs.obstacles != () and session.settled(), 120)
    first = session.engine.state
    assert first.problem is not None and first.problem.cost_spec.has_potential
    assert first.problem.cost_spec.obstacles.tolist() == [[4.5, -1.5, 0.5]]
    seen: list[tuple[int, bool]] = []
    searched: list[int] = []
    real, real_search = session.engine.set_inputs, session.engine._search

    def spy(inputs: Any, **kw: Any) -> int:
        seen.append((inputs.samples, kw.get("preview", False)))
        return real(inputs, **kw)

    def spy_search(params: Any, **kw: Any) -> list[str]:
        searched.append(session.engine.state.inputs.samples)
        return real_search(params, **kw)

    session.engine.set_inputs = spy  # type: ignore[method-assign]
    session.engine._search = spy_search  # type: ignore[method-assign]
    try:
        drag(page, session, 0, [(4.5 - 0.1 * k, -1.5 - 0.05 * k) for k in range(1, 8)])
        wait_for(lambda: session.engine.state.inputs.samples == 1001 and session.settled(), 120)
    finally:
        session.engine.set_inputs = real  # type: ignore[method-assign]
        session.engine._search = real_search  # type: ignore[method-assign]
    assert (251, True) in seen and seen[-1] == (1001, False)  # previews while dragging, the full sweep at release
    # the user's search is re-run for the released disc only, not for each preview (the next update would wait)
    assert searched and set(searched) == {1001}
    assert session.engine.state.last_search is not None
    state = session.engine.state
    x, y, r = state.inputs.obstacles[0]
    assert (round(x, 9), round(y, 9), r) == (3.8, -1.85, 0.5)
    assert session.obstacles.discs[0][:2] == (x, y)
    assert c.x.value == x and c.y.value == y  # the boxes show the dragged disc
    assert not np.array_equal(state.sweep.shots.E, first.sweep.shots.E)  # the cost moved with the disc
    assert {f.label for f in state.solutions} & labels  # the solutions are followed, keeping their labels
    assert session.ctx.figures["sweep"].layout.meta["obstacles"] == [[x, y, 0.5]]


@pytest.mark.parametrize(
    ("control", "value", "message"),
    [
        ("radius", 0.0, "disc 1: radius = 0 is outside [0.05, 4]"),
        ("radius", 1e6, "disc 1: radius = 1e+06 is outside [0.05, 4]"),
        ("x", float("nan"), "disc 1: x = nan is outside [-12, 12]"),
        ("rho", 1e6, "ρ = 1e+06 is outside [-100, 100]"),
    ],
    ids=["radius-0", "radius-huge", "nan", "rho-extreme"],
)
def test_a_bad_disc_or_rho_gives_its_message_and_the_tab_keeps_working(
    tab: tuple[Session, Page], control: str, value: float, message: str
) -> None:
    session, page = tab
    c = session.ui.task.obstacles
    page.set_value(c.add, True)
    if control == "rho":
        page.set_value(c.potential, "manipulability")  # with no potential ρ is not used (nothing is recomputed)
    wait_for(lambda: session.engine.state.inputs.obstacles != () and session.settled(), 60)
    page.set_value(getattr(c, control), value)
    wait_for(lambda: session.engine.state.error is not None and session.settled(), 60)
    assert message in session.engine.state.error
    assert "outside" in session.ui.header.message.content
    good = {"radius": 0.5, "x": 4.5, "rho": 0.0}[control]
    page.set_value(getattr(c, control), good)
    wait_for(lambda: session.engine.state.error is None and session.engine.state.sweep is not None and session.settled(), 60)


def test_at_most_32_discs_and_a_33rd_is_refused_with_a_message(tab: tuple[Session, Page]) -> None:
    session, page = tab
    c = session.ui.task.obstacles
    for _ in range(32):
        page.set_value(c.add, True)
    wait_for(lambda: len(session.engine.state.inputs.obstacles) == 32 and session.settled(), 120)
    assert c.add.disabled  # the page cannot click it any more
    assert session.obstacles.add() is False  # and a 33rd from code is refused
    assert "At most 32 discs" in session.ui.header.message.content
    assert len(session.obstacles.discs) == 32


def test_the_discs_and_the_potential_are_saved_and_loaded_with_the_session(tab: tuple[Session, Page]) -> None:
    session, page = tab
    c = session.ui.task.obstacles
    page.set_value(c.potential, "obstacles")
    page.set_value(c.rho, 1.5)
    page.set_value(c.add, True)
    page.set_value(c.add, True)
    wait_for(lambda: len(session.engine.state.inputs.obstacles) == 2 and session.settled(), 120)
    doc = json.loads(export.session_bytes(session.engine.state))
    assert doc["inputs"]["obstacles"] == [[4.5, -1.5, 0.5], [5.1, -1.5, 0.5]]
    assert doc["inputs"]["potential"] == "obstacles" and doc["inputs"]["rho"] == 1.5
    doc["inputs"]["obstacles"] = [[2.0, -3.0, 0.75]]
    page.upload(session.ui.export.load, "discs.json", json.dumps(doc).encode())
    wait_for(lambda: session.engine.state.inputs.obstacles == ((2.0, -3.0, 0.75),) and session.settled(), 120)
    assert session.obstacles.discs == [(2.0, -3.0, 0.75)]
    assert session.obstacles.gizmo(0).position[:2].tolist() == [2.0, -3.0]
    assert c.potential.value == "obstacles" and c.rho.value == 1.5 and c.radius.value == 0.75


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
        assert saved.solutions and saved.solutions[0].solution.homotopy_class.value is not None
        label, klass = saved.solutions[0].label, saved.solutions[0].solution.homotopy_class.value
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
        assert sol.solution.homotopy_class.value == klass
        assert "tracked from" in sol.origin and "R moved" in sol.origin
    finally:
        other.close()
