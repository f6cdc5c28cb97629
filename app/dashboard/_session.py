"""One browser tab: its controls, plots and 3D scene, bound to its own :class:`Engine`.

Everything is built on ``client.gui`` and ``client.scene``, so two tabs never see
each other's state. :class:`Session` only wires the layers together:

* the handles come from the builders of :mod:`._controls` (one per folder);
* GUI callbacks read their handles and submit a typed request (:mod:`._requests`)
  to the engine (they never compute);
* the engine's worker calls :meth:`Session.update` with each new state and the
  names of the fields that changed; the parts depending on them
  (:data:`~._render.PARTS`) are re-rendered by the pure renderers of :mod:`._render`;
* downloads are built by :mod:`._export`.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import viser

from redundancy_lab.core import PAPER, Arm, start_configuration

from .. import figures
from .._atlas_source import AtlasSource, bundled_source
from . import _export as export
from . import _four_link as four_link
from ._atlas_tab import AtlasTab
from ._controls import CONTROL_WIDTH, PLOT_WIDTH, Ui, build_ui, read_inputs, read_search, show_inputs
from ._engine import Engine, State
from ._layout import PanelFit
from ._model import MAX_SESSION_BYTES, Inputs, SearchParams, SessionFileError, Start, session_from_json
from ._obstacles import Obstacles, preview_inputs
from ._playback import Playback, pose_at
from ._render import PARTS, WAIT, Context, label_of, messages_markdown, parts_for, show_message
from ._requests import CatalogRequest, LiftRequest, LocalRequest, OptimizeRequest
from ._scene import ArmScene
from ._task_choice import critical_radii, task_of
from ._task_chooser import wire_task_chooser
from ._text import escape_markdown as md
from ._throttle import Throttle
from ._trajectories import MARKER_INTERVAL_S, move_time_marker, wire_trajectories
from ._upload import refuse_large_uploads

PHASE_POINT_INTERVAL_S = 0.25
"""Smallest interval between moving-point updates of the phase portrait during playback."""
TIME_SLIDER_INTERVAL_S = 0.1
"""Smallest interval between time-slider updates during playback."""
RENDER_INTERVAL_S = {name: part.interval_s for name, part in PARTS.items()}
"""Smallest interval between two sends of each part (the last result is always sent)."""


def _user(event: viser.GuiEvent) -> bool:
    """Whether a GUI event came from the browser (assignments from Python have no client)."""
    return event.client is not None


class Session:
    """The dashboard in one browser tab.

    Args:
        client: The tab's viser client.
        atlas: The datasets of the Atlas tab (default: the bundled atlas of Task 1's neighbourhood).
    """

    def __init__(self, client: viser.ClientHandle, *, atlas: Sequence[AtlasSource] | None = None) -> None:
        self.client = client
        self._render_lock = threading.RLock()
        self._closed = False
        self._throttle = Throttle()
        self._last_time_sync = 0.0
        self._preset_theta1: float | None = PAPER.theta1_ab
        """The exact θ₁ of the last preset (the slider shows it rounded)."""
        self._apply_optimum = False
        """Whether to move the start to the optimum once the running optimisation ends."""
        self._waiting: set[str] = set()
        """Parts whose last render answered WAIT (tried again on the next state)."""
        self.renders: dict[str, int] = {}
        """Count of renders sent per part (for tests)."""
        client.camera.position = (3.3, -3.2, 12.5)
        client.camera.look_at = (3.3, 0.6, 0.0)
        client.camera.up_direction = (0.0, 0.0, 1.0)
        self.scene = ArmScene(client.scene)
        self._draw_start(Inputs())
        self.ui: Ui = build_ui(client)
        self.obstacles = Obstacles(
            client.scene,
            self.scene,
            self.ui.task.obstacles,
            changed=lambda preview: self.engine.set_inputs(
                preview_inputs(self.inputs()) if preview else self.inputs(), preview=preview
            ),
            refused=lambda text: self._note(f"**{md(text)}**", alert=text),
        )
        self.panel_fit = PanelFit(client, self.ui.plots.panel, control_width=CONTROL_WIDTH, default=PLOT_WIDTH)
        """Keeps the plot panel's width in step with the page's (see :mod:`._layout`)."""
        self.playback = Playback(self._show_time, name=f"client{client.client_id}-playback")
        self.engine = Engine(self, name=f"client{client.client_id}")
        self.ctx = Context(
            scene=self.scene, playback=self.playback, show_time=self._show_time, busy=lambda: self.engine.worker.busy
        )
        self.upload_guard = refuse_large_uploads(client, self.ui.export.load, limit=MAX_SESSION_BYTES, refused=self._refused)
        """Whether oversized uploads are refused before they are buffered (see :mod:`._upload`)."""
        self.csv_guard = False
        """The same for the csv path upload of the task chooser (set when it is wired)."""
        self._wire_task()
        wire_task_chooser(self)
        self._wire_start()
        self._wire_search()
        self._wire_solutions()
        self._wire_playback()
        self._wire_export()
        wire_trajectories(self)
        four_link.wire(self)
        self.atlas = AtlasTab(self, self.ui.plots.panel, [bundled_source()] if atlas is None else atlas)
        """The plot panel's Atlas tab."""
        self.engine.set_inputs(self.inputs())
        self.engine.run_search(self.search_params())

    def _draw_start(self, inputs: Inputs) -> None:
        """Circle and arm at θ(t₀) before the solver is ready (no compiled code needed)."""
        arm = Arm.create(inputs.lengths, inputs.masses)
        task = task_of(inputs)
        theta0 = start_configuration(arm, task, inputs.start.theta1, elbow=inputs.start.elbow)
        self.scene.set_path(task.position(np.linspace(task.t0, task.t1, 221)), valid=True)
        self.scene.set_workspace(*arm.reach)
        self.scene.set_critical(critical_radii(arm.lengths))
        self.scene.set_arm(arm.lengths, figures.class_rgb(0))
        self.scene.pose(theta0)

    # Wiring: handles → requests. --------------------------------------------------------

    def _wire_task(self) -> None:
        t = self.ui.task

        def on_inputs(event: viser.GuiEvent) -> None:
            if _user(event):
                self.engine.set_inputs(self.inputs())

        for handle in (t.radius, t.center, t.lengths, t.masses, t.cost, t.samples):
            handle.on_update(on_inputs)

    def _wire_start(self) -> None:
        s = self.ui.start

        def start_changed(mode: str) -> Callable[[viser.GuiEvent], None]:
            def cb(event: viser.GuiEvent) -> None:
                if _user(event):
                    self.ctx.start_mode = mode
                    self.engine.set_inputs(self.inputs())

            return cb

        s.fiber_s.on_update(start_changed("fiber"))
        s.theta1.on_update(start_changed("theta1"))
        s.elbow.on_update(start_changed("theta1"))
        s.use_typed.on_click(start_changed("theta0"))

        @s.presets.on_click
        def _(event: viser.GuiEvent) -> None:
            if s.presets.value == "optimal":
                self._go_to_optimum(run_if_unknown=True)
                return
            theta1 = PAPER.theta1_ab if s.presets.value == "A/B start" else PAPER.theta1_cd
            s.theta1.value = round(theta1, 4)
            s.elbow.value = "up"
            self.ctx.start_mode = "theta1"
            self._preset_theta1 = theta1
            self.engine.set_inputs(self.inputs())

    def _wire_search(self) -> None:
        c = self.ui.search
        c.run.on_click(lambda event: self.engine.run_search(self.search_params()))

        def live(event: viser.GuiEvent) -> None:
            if _user(event):  # μ₀ and σ re-run the search as they move (a newer search replaces the running one)
                self.engine.run_search(self.search_params())

        for handle in (c.mu0, c.sigma):
            handle.on_update(live)

    def _wire_solutions(self) -> None:
        c = self.ui.solutions

        @c.selected.on_update
        def _(event: viser.GuiEvent) -> None:
            if _user(event):
                self.engine.select(label_of(c.selected.value))

        @c.compare.on_update
        def _(event: viser.GuiEvent) -> None:
            if _user(event):
                self.engine.set_compare(label_of(c.compare.value))

        c.clear.on_click(lambda event: self.engine.clear_solutions())
        c.find_all.on_click(lambda event: self.engine.run_job(CatalogRequest()))
        c.lift.on_click(lambda event: self.engine.run_job(LiftRequest()))
        c.optimize.on_click(lambda event: self.engine.run_job(OptimizeRequest()))
        c.cancel.on_click(lambda event: self.engine.cancel_job())
        c.go_optimum.on_click(lambda event: self._go_to_optimum(run_if_unknown=False, any_class=True))
        p = self.ui.plots

        @p.winding_show.on_update
        def _(event: viser.GuiEvent) -> None:
            p.winding.visible = bool(p.winding_show.value)
            self._later("winding")

        p.local_run.on_click(
            lambda event: self.engine.run_job(
                LocalRequest(cycles=int(p.local_cycles.value), gradient=str(p.local_gradient.value))
            )
        )

    def _wire_playback(self) -> None:
        c = self.ui.playback

        @c.play.on_click
        def _(event: viser.GuiEvent) -> None:
            if self.playback.playing:
                self.playback.pause()
                c.play.label = "Play"
                c.play.icon = viser.Icon.PLAYER_PLAY
                self._later("phase")
                self._later("winding")
            else:
                self.playback.speed = float(c.speed.value)
                self.playback.play()
                c.play.label = "Pause"
                c.play.icon = viser.Icon.PLAYER_PAUSE

        @c.time.on_update
        def _(event: viser.GuiEvent) -> None:
            if _user(event):
                self.playback.seek(float(c.time.value))
                self._later("phase")
                self._later("winding")

        @c.speed.on_update
        def _(event: viser.GuiEvent) -> None:
            self.playback.speed = float(c.speed.value)

        for box in (c.trace, c.ghosts):
            box.on_update(lambda event: self._later("motion"))

    def _wire_export(self) -> None:
        e = self.ui.export
        e.session.on_click(lambda event: self._download(export.SESSION_FILE, lambda: export.session_bytes(self.engine.state)))
        e.trajectories.on_click(
            lambda event: self._download(export.TRAJECTORIES_FILE, lambda: export.trajectories_bytes(self.engine.state))
        )
        e.sweep.on_click(lambda event: self._download(export.SWEEP_FILE, lambda: export.sweep_bytes(self.engine.state)))
        e.figure_html.on_click(
            lambda event: self._download(
                export.figure_filename(str(e.figure.value)), lambda: export.figure_bytes(self.ctx.figures, str(e.figure.value))
            )
        )
        e.load.on_upload(lambda event: self.load_upload(e.load.value.name, e.load.value.content))

    # Requests from the controls. ----------------------------------------------------------

    def load_upload(self, name: str, content: bytes) -> None:
        """Load an uploaded session file (a bad file only gives a message)."""
        try:
            loaded = session_from_json(content)
        except SessionFileError as exc:
            self._note(f"**Could not load {md(name)}:** {md(exc)}", alert=f"Could not load {name}: {exc}")
            return
        self._sync_inputs(loaded.inputs, loaded.search)
        self.engine.load(loaded)
        self._note(f"Loaded {md(name)}: {len(loaded.solutions)} solutions to re-solve.")

    def _refused(self, name: str, size: int) -> None:
        why = f"the file has {size:,} bytes; a session file may have at most {MAX_SESSION_BYTES:,} (refused before upload)"
        self._note(f"**Could not load {md(name)}:** {md(why)}", alert=f"Could not load {name}: {why}")

    def _go_to_optimum(self, *, run_if_unknown: bool, any_class: bool = False) -> None:
        """Move the start to the optimum of the shown class (computing it first if needed).

        ``any_class``: go to the last optimum whatever class is shown (the "go there" button).
        """
        state = self.engine.state
        opt = state.optimum
        sel = state.solution(state.selected)
        klass = 0 if sel is None or sel.solution.homotopy_class.value is None else sel.solution.homotopy_class.value
        if any_class and opt is not None:
            klass = opt.homotopy_class.value if opt.homotopy_class.ok else klass
        if opt is None or (opt.homotopy_class.ok and opt.homotopy_class.value != klass):
            if run_if_unknown:
                self._apply_optimum = True
                self.engine.run_job(OptimizeRequest(klass=klass))
            return
        self._apply_optimum = False
        point = opt.optimum.point
        self.ctx.start_mode = "fiber"
        self.ui.start.fiber_s.value = round(point.s, 3)
        inputs = dataclasses.replace(self.inputs(), start=Start(mode="fiber", s=point.s))
        origin = f"optimal start of {figures.class_label(opt.homotopy_class.value)}"
        self.engine.set_inputs(inputs, also_track=((float(point.solution.mu[0]), origin),))

    def inputs(self) -> Inputs:
        """The inputs the controls describe now."""
        theta1 = float(self.ui.start.theta1.value)
        if self._preset_theta1 is not None and abs(theta1 - round(self._preset_theta1, 4)) < 1e-9:
            theta1 = self._preset_theta1  # the exact preset, not the slider's rounding
        else:
            self._preset_theta1 = None
        return dataclasses.replace(read_inputs(self.ui, mode=self.ctx.start_mode, theta1=theta1), **self.obstacles.fields())

    def search_params(self) -> SearchParams:
        """The search settings the controls describe now."""
        return read_search(self.ui)

    def _sync_inputs(self, inputs: Inputs, search: SearchParams) -> None:
        """Show loaded inputs in the controls (Python assignments do not trigger recomputes)."""
        show_inputs(self.ui, inputs, search)
        self.obstacles.show(inputs)
        self.ctx.start_mode = inputs.start.mode
        self._preset_theta1 = inputs.start.theta1

    # Rendering (View protocol). -------------------------------------------------------

    def update(self, state: State, changed: frozenset[str]) -> None:
        """Re-render the parts whose ``State`` fields changed (called from the worker or a GUI thread).

        Every part goes through :class:`Throttle`, so a burst of results costs the
        browser a bounded number of redraws and the newest result is always drawn last.
        """
        if self._closed:
            return
        if "optimum" in changed and state.optimum is not None and self._apply_optimum:
            self._go_to_optimum(run_if_unknown=False)
        with self._render_lock:
            waiting = set(self._waiting)
        due = parts_for(changed)
        for part in [*due, *(p for p in PARTS if p in waiting and p not in due)]:
            self._later(part)
        if "inputs" in changed and hasattr(self, "atlas"):  # the star marks the task on the Atlas tab
            self.atlas.task_moved()

    def _later(self, part: str) -> None:
        """Render ``part`` from the newest state, at most once per its interval."""
        render = PARTS[part].render

        def run() -> bool:
            if self._closed:
                return False
            with self._render_lock:
                sent = render(self.engine.state, self.ui, self.ctx)
                if sent is WAIT:
                    self._waiting.add(part)
                    return False
                self._waiting.discard(part)
                if sent:
                    self.renders[part] = self.renders.get(part, 0) + 1
                    if part == "sweep":
                        self.client.flush()  # E(μ) goes out now, before the followed solutions are computed
                return sent

        self._throttle(part, PARTS[part].interval_s, run)

    def settled(self) -> bool:
        """Whether the worker is idle and every render has been sent (for tests and benchmarks)."""
        return not self.engine.worker.busy and self._throttle.idle()

    def _note(self, text: str, *, alert: str | None = None) -> None:
        """Show ready-made markdown in the message area (data in it escaped by the caller).

        ``alert``, plain text (notifications do not render markdown), also pops up in red.
        """
        show_message(self.ui, text)
        if alert:
            self.client.add_notification("redundancy-lab", alert, color="red", auto_close_seconds=8.0)

    def message_markdown(self) -> str:
        """The message area's markdown for the newest state (for tests)."""
        return messages_markdown(self.engine.state)

    def _show_time(self, t: float) -> None:
        """Pose the arm(s) at task time t (playback thread or a GUI thread)."""
        if self._closed:
            return
        state = self.engine.state
        sel = state.solution(state.selected)
        if sel is None or state.problem is None:
            return
        theta = pose_at(sel.t, sel.theta, t)
        other = state.solution(state.compare)
        with self.client.atomic():
            self.scene.pose(theta)
            if other is not None and other.label != sel.label:
                self.scene.pose_compare(pose_at(other.t, other.theta, t))
        now = time.monotonic()
        if self.playback.playing:
            if now - self._last_time_sync >= TIME_SLIDER_INTERVAL_S:
                self._last_time_sync = now
                self.ui.playback.time.value = round(t, 3)
            self._throttle("point", PHASE_POINT_INTERVAL_S, self._render_point)
        self._throttle("marker", MARKER_INTERVAL_S, lambda: move_time_marker(self))

    def _render_point(self) -> None:
        self._later("phase")
        if self.ui.plots.winding_show.value:
            self._later("winding")

    # Downloads. ------------------------------------------------------------------------

    def _download(self, filename: str, make: Callable[[], bytes]) -> None:
        try:
            content = make()
        except export.NothingToExport as exc:
            self._note(f"**Nothing to export:** {md(exc)}", alert=f"Nothing to export: {exc}")
            return
        self.client.send_file_download(filename, content, save_immediately=True)

    # Lifecycle. ------------------------------------------------------------------------

    def close(self) -> None:
        """Stop this tab's work (the tab was closed)."""
        self._closed = True
        self._throttle.close()
        self.panel_fit.close()
        self.obstacles.close()
        self.playback.close()
        self.engine.close()

    def info(self) -> dict[str, Any]:
        """A small summary (for tests)."""
        state = self.engine.state
        return {
            "request": state.request,
            "error": state.error,
            "solutions": [f.label for f in state.solutions],
            "renders": dict(self.renders),
        }
