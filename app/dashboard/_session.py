"""One browser tab: its controls, plots and 3D scene, bound to its own :class:`Engine`.

Everything is built on ``client.gui`` and ``client.scene``, so two tabs never see
each other's state. GUI callbacks only read their handles and submit a request to
the engine (they never compute); the engine's worker thread calls :meth:`Session.update`
with each new state, which re-renders the parts that changed.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import plotly.graph_objects as go
import viser

from redundancy_lab.core import METHODS, PAPER, Arm, CircleTask, cost_unit, start_configuration

from .. import figures
from ._engine import Engine, State
from ._model import (
    Inputs,
    SearchParams,
    SessionFileError,
    Start,
    session_from_json,
    session_to_json,
    sweep_csv,
    trajectories_csv,
)
from ._playback import Playback, pose_at
from ._scene import GHOSTS, ArmScene, forward
from ._throttle import Throttle

CONTROL_WIDTH = 340
"""Width of the docked control panel [px]."""
PLOT_WIDTH = 470
"""Width of the docked plot panel [px]."""
PHASE_POINT_INTERVAL_S = 0.25
"""Smallest interval between moving-point updates of the phase portrait during playback."""
RENDER_INTERVAL_S = {
    "status": 0.2,
    "messages": 0.2,
    "problem": 0.1,
    "sweep": 0.15,
    "phase": 0.3,
    "history": 0.5,
    "solutions": 0.25,
    "motion": 0.25,
    "lifting": 0.5,
    "local": 0.5,
}
"""Smallest interval between two sends of each figure (the last result is always sent)."""
TIME_SLIDER_INTERVAL_S = 0.1
"""Smallest interval between time-slider updates during playback."""
TOLERANCES = ("1e-6", "1e-8", "1e-10")
"""Offered tolerances on E."""
FIGURE_NAMES = ("E(μ) and r(μ)", "phase portrait", "search history", "lifting", "local vs global")
"""Figures offered for HTML export."""
NONE = "none"
"""Dropdown entry for 'no solution'."""


def _user(event: viser.GuiEvent) -> bool:
    """Whether a GUI event came from the browser (assignments from Python have no client)."""
    return event.client is not None


@dataclasses.dataclass
class Controls:
    """The typed handles of one tab's control panel."""

    status: viser.GuiMarkdownHandle
    """What runs and how long the last job took."""
    progress: viser.GuiProgressBarHandle
    """Progress of the running job (hidden when idle)."""
    message: viser.GuiMarkdownHandle
    """Errors and notes about the inputs."""
    radius: viser.GuiSliderHandle[float]
    """Circle radius R."""
    center: viser.GuiSliderHandle[float]
    """Circle centre C."""
    lengths: viser.GuiVector3Handle
    """Link lengths."""
    masses: viser.GuiVector3Handle
    """Point masses."""
    cost: viser.GuiDropdownHandle[str]
    """velocity / kinetic."""
    samples: viser.GuiSliderHandle[int]
    """Samples of the sweep."""
    fiber_s: viser.GuiSliderHandle[float]
    """Fiber coordinate s of θ(t₀)."""
    theta1: viser.GuiSliderHandle[float]
    """θ₁ of θ(t₀)."""
    elbow: viser.GuiDropdownHandle[str]
    """Elbow branch."""
    presets: viser.GuiButtonGroupHandle
    """The paper's starts."""
    theta0: viser.GuiMarkdownHandle
    """The resulting θ(t₀)."""
    typed: viser.GuiVector3Handle
    """A typed θ(t₀)."""
    use_typed: viser.GuiButtonHandle
    """Apply the typed θ(t₀) (projected onto the fiber)."""
    mu0: viser.GuiSliderHandle[float]
    """Initial μ₀ over [−M_m, M_m]."""
    sigma: viser.GuiSliderHandle[float]
    """Initial σ."""
    method: viser.GuiDropdownHandle[str]
    """paper / newton."""
    tol: viser.GuiDropdownHandle[str]
    """Tolerance on E."""
    max_iter: viser.GuiNumberHandle[int]
    """Largest number of iterations."""
    search: viser.GuiButtonHandle
    """Run the search."""
    result: viser.GuiMarkdownHandle
    """The last search's result."""
    selected: viser.GuiDropdownHandle[str]
    """Solution shown in 3D."""
    compare: viser.GuiDropdownHandle[str]
    """Second solution shown beside it."""
    solutions: viser.GuiMarkdownHandle
    """The list of solutions."""
    clear: viser.GuiButtonHandle
    """Forget the solutions."""
    find_all: viser.GuiButtonHandle
    """Catalog: every periodic solution on [−M_m, M_m]."""
    lift: viser.GuiButtonHandle
    """Follow the shown solution's class around the start fiber."""
    optimize: viser.GuiButtonHandle
    """Optimise the start over the fiber within the shown class."""
    cancel: viser.GuiButtonHandle
    """Cancel the running long job."""
    local_cycles: viser.GuiNumberHandle[int]
    """Cycles of the local scheme."""
    local_gradient: viser.GuiDropdownHandle[str]
    """Criterion y of eq. (18)."""
    local_run: viser.GuiButtonHandle
    """Run the local scheme beside the global solution."""
    play: viser.GuiButtonHandle
    """Play / pause."""
    time: viser.GuiSliderHandle[float]
    """Task time t."""
    speed: viser.GuiSliderHandle[float]
    """Periods per second."""
    trace: viser.GuiCheckboxHandle
    """Show the joint paths."""
    ghosts: viser.GuiCheckboxHandle
    """Show stroboscopic poses."""
    export_session: viser.GuiButtonHandle
    """Download the session JSON."""
    export_trajectories: viser.GuiButtonHandle
    """Download the trajectories CSV."""
    export_sweep: viser.GuiButtonHandle
    """Download the sweep CSV."""
    figure: viser.GuiDropdownHandle[str]
    """Which figure to export."""
    export_figure: viser.GuiButtonHandle
    """Download that figure as HTML."""
    load: viser.GuiUploadButtonHandle
    """Load a session JSON."""


@dataclasses.dataclass
class Plots:
    """The plotly handles of one tab."""

    sweep: viser.GuiPlotlyHandle
    """E(μ) and r(μ) (Fig. 2)."""
    phase: viser.GuiPlotlyHandle
    """θ₃–θ₂ phase portrait (Fig. 4)."""
    history: viser.GuiPlotlyHandle
    """Search history."""
    lifting: viser.GuiPlotlyHandle
    """Classes followed around the start fiber."""
    local: viser.GuiPlotlyHandle
    """Local scheme vs global solution."""


class Session:
    """The dashboard in one browser tab.

    Args:
        client: The tab's viser client.
    """

    def __init__(self, client: viser.ClientHandle) -> None:
        self.client = client
        self._render_lock = threading.RLock()
        self._closed = False
        self._figures: dict[str, go.Figure] = {}
        self._throttle = Throttle()
        self._last_time_sync = 0.0
        self._mm: float | None = None
        self._start_mode = "theta1"
        """How the controls choose θ(t₀): ``theta1``, ``fiber`` or ``theta0`` (the last one touched)."""
        self._preset_theta1: float | None = PAPER.theta1_ab
        """The exact θ₁ of the last preset (the slider shows it rounded)."""
        self._apply_optimum = False
        """Whether to move the start to the optimum once the running optimisation ends."""
        self.renders: dict[str, int] = {}
        """Count of renders per part (for tests)."""
        client.camera.position = (3.3, -3.2, 12.5)
        client.camera.look_at = (3.3, 0.6, 0.0)
        client.camera.up_direction = (0.0, 0.0, 1.0)
        self.scene = ArmScene(client.scene)
        self._draw_start(Inputs())
        with client.atomic():
            self.plots, local = self._build_plots()
            self.controls = self._build_controls(local)
        self.playback = Playback(self._show_time, name=f"client{client.client_id}-playback")
        self.engine = Engine(self, name=f"client{client.client_id}")
        self._bind()
        self.engine.set_inputs(self.inputs())
        self.engine.run_search(self.search_params())

    # Building. -----------------------------------------------------------------------

    def _draw_start(self, inputs: Inputs) -> None:
        """Circle and arm at θ(t₀) before the solver is ready (no compiled code needed)."""
        arm = Arm.create(inputs.lengths, inputs.masses)
        task = CircleTask.create(inputs.radius, inputs.center)
        theta0 = start_configuration(arm, task, inputs.start.theta1, elbow=inputs.start.elbow)
        self.scene.set_task(inputs.radius, inputs.center, valid=True)
        self.scene.set_workspace(*arm.reach)
        self.scene.set_arm(arm.lengths, figures.class_rgb(0))
        self.scene.pose(theta0)

    def _build_controls(self, local: dict[str, Any]) -> Controls:
        gui = self.client.gui
        gui.configure_theme(titlebar_content=None, dark_mode=False, show_logo=False)
        main = gui.main_panel
        main.dock_left()
        main.set_width(CONTROL_WIDTH)
        gui.add_markdown("**redundancy-lab** · globally optimal redundancy resolution of a 3-link arm on a cyclic circle task")
        status = gui.add_markdown("Status: starting")
        progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        message = gui.add_markdown("", visible=False)
        with gui.add_folder("Task"):
            radius = gui.add_slider("R", 0.05, 4.0, 0.01, 1.0, hint="circle radius R")
            center = gui.add_slider("C", -8.0, 8.0, 0.01, 6.0, hint="circle centre (C, 0); start point (C − R, 0)")
            with gui.add_folder("Arm and cost", expand_by_default=False):
                lengths = gui.add_vector3(
                    "lengths",
                    PAPER.lengths,
                    min=(0.05, 0.05, 0.05),
                    max=(10.0, 10.0, 10.0),
                    step=0.01,
                    hint="link lengths l₁, l₂, l₃",
                )
                masses = gui.add_vector3(
                    "masses",
                    (1.0, 1.0, 1.0),
                    min=(0.01, 0.01, 0.01),
                    max=(100.0, 100.0, 100.0),
                    step=0.01,
                    hint="point masses at the link ends",
                )
                cost = gui.add_dropdown("cost", ("velocity", "kinetic"), initial_value="velocity", hint="p = ½‖θ̇‖² or ½θ̇ᵀMθ̇")
                samples = gui.add_slider("sweep samples", 101, 4001, 100, 1001, hint="samples of E(μ), r(μ)")
        with gui.add_folder("Start θ(t₀)"):
            fiber_s = gui.add_slider(
                "fiber s", -3.1416, 3.1416, 0.001, -1.5708, hint="position along the self-motion manifold of the start point"
            )
            theta1 = gui.add_slider(
                "θ₁", -3.1416, 3.1416, 0.001, round(PAPER.theta1_ab, 4), hint="θ₁; θ₂, θ₃ by inverse kinematics"
            )
            elbow = gui.add_dropdown("elbow", ("up", "down"), initial_value="up", hint="up: θ₃ < 0 (the paper's)")
            presets = gui.add_button_group("preset", ("A/B start", "C/D start", "optimal"))
            theta0 = gui.add_markdown("θ(t₀) = …")
            typed = gui.add_vector3(
                "type θ(t₀)", (0.7854, -0.8488, -1.3143), step=0.0001, hint="any θ(t₀); projected onto the start fiber"
            )
            use_typed = gui.add_button("Use typed θ(t₀)")
        with gui.add_folder("Search"):
            mu0 = gui.add_slider("μ₀", -15.24, 15.24, 0.01, 0.0, hint="initial μ₀ over [−M_m, M_m]")
            sigma = gui.add_slider("σ", 0.01, 0.99, 0.01, 0.5, hint="initial step factor of eq. (22)")
            method = gui.add_dropdown("method", tuple(METHODS), initial_value="paper")
            tol = gui.add_dropdown("tol (E)", TOLERANCES, initial_value="1e-8")
            max_iter = gui.add_number("max iterations", 200, min=1, max=5000, step=1)
            search = gui.add_button("Search from μ₀", color="blue")
            result = gui.add_markdown("no search yet")
        with gui.add_folder("Solutions"):
            selected = gui.add_dropdown("show", (NONE,), initial_value=NONE)
            compare = gui.add_dropdown("compare with", (NONE,), initial_value=NONE)
            solutions = gui.add_markdown("none yet")
            find_all = gui.add_button("Find all classes (catalog)", hint="every periodic solution with μ in [−M_m, M_m]")
            lift = gui.add_button("Follow class around the start fiber", hint="continuation of the shown solution (lifting)")
            optimize = gui.add_button("Optimise the start (shown class)", hint="θ(t₀) free on the start fiber: θ and θ̇ periodic")
            cancel = gui.add_button("Cancel job", color="red")
            clear = gui.add_button("Clear solutions")
        with gui.add_folder("Playback"):
            play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            time_slider = gui.add_slider("t", 0.0, 1.0, 0.001, 0.0, hint="task time t ∈ [t₀, t₁]")
            speed = gui.add_slider("speed", 0.05, 1.0, 0.05, 0.25, hint="periods per second")
            trace = gui.add_checkbox("trace", True, hint="paths of the joints and the tip")
            ghosts = gui.add_checkbox("ghosts (Fig. 7)", False, hint="stroboscopic poses over one period")
        with gui.add_folder("Export", expand_by_default=False):
            export_session = gui.add_button("Session JSON", icon=viser.Icon.DOWNLOAD)
            export_trajectories = gui.add_button("Trajectories CSV", icon=viser.Icon.DOWNLOAD)
            export_sweep = gui.add_button("Sweep CSV", icon=viser.Icon.DOWNLOAD)
            figure = gui.add_dropdown("figure", FIGURE_NAMES, initial_value=FIGURE_NAMES[0])
            export_figure = gui.add_button("Figure HTML", icon=viser.Icon.DOWNLOAD)
            load = gui.add_upload_button("Load session JSON", icon=viser.Icon.UPLOAD, mime_type="application/json")
        return Controls(
            status=status,
            progress=progress,
            message=message,
            radius=radius,
            center=center,
            lengths=lengths,
            masses=masses,
            cost=cost,
            samples=samples,
            fiber_s=fiber_s,
            theta1=theta1,
            elbow=elbow,
            presets=presets,
            theta0=theta0,
            typed=typed,
            use_typed=use_typed,
            mu0=mu0,
            sigma=sigma,
            method=method,
            tol=tol,
            max_iter=max_iter,
            search=search,
            result=result,
            selected=selected,
            compare=compare,
            solutions=solutions,
            clear=clear,
            find_all=find_all,
            lift=lift,
            optimize=optimize,
            cancel=cancel,
            play=play,
            time=time_slider,
            speed=speed,
            trace=trace,
            ghosts=ghosts,
            export_session=export_session,
            export_trajectories=export_trajectories,
            export_sweep=export_sweep,
            figure=figure,
            export_figure=export_figure,
            load=load,
            **local,
        )

    def _build_plots(self) -> tuple[Plots, dict[str, Any]]:
        gui = self.client.gui
        panel = gui.add_panel()
        waiting = figures.placeholder_figure("sweep", "E(μ) and r(μ)", "computing…")
        with panel.add_tab("Fig. 2 · Fig. 4", viser.Icon.CHART_LINE):
            sweep = gui.add_plotly(waiting, aspect=0.78)
            phase = gui.add_plotly(figures.placeholder_figure("phase", "θ₃–θ₂ phase portrait", "computing…"), aspect=0.92)
        with panel.add_tab("Search history", viser.Icon.CHART_DOTS):
            history = gui.add_plotly(figures.placeholder_figure("history", "Search history", "no search yet"), aspect=0.9)
        with panel.add_tab("Lifting", viser.Icon.ROUTE):
            gui.add_markdown(
                "Follow the shown solution's class once around the start fiber: "
                "*Solutions → Follow class around the start fiber*."
            )
            lifting = gui.add_plotly(figures.placeholder_figure("lifting", "Lifting", "no class followed yet"), aspect=1.0)
        with panel.add_tab("Local vs global", viser.Icon.REPEAT):
            local = {
                "local_cycles": gui.add_number("cycles K", 5, min=1, max=50, step=1),
                "local_gradient": gui.add_dropdown("criterion y", ("none", "manipulability", "home"), initial_value="none"),
                "local_run": gui.add_button("Run local scheme (eq. 18)"),
            }
            local_plot = gui.add_plotly(figures.placeholder_figure("local", "Local vs global", "not run yet"), aspect=0.8)
        panel.dock_right()
        panel.set_width(PLOT_WIDTH)
        return Plots(sweep=sweep, phase=phase, history=history, lifting=lifting, local=local_plot), local

    def _bind(self) -> None:
        c = self.controls

        def on_inputs(event: viser.GuiEvent) -> None:
            if _user(event):
                self.engine.set_inputs(self.inputs())

        for handle in (c.radius, c.center, c.lengths, c.masses, c.cost, c.samples):
            handle.on_update(on_inputs)

        def start_changed(mode: str) -> Callable[[viser.GuiEvent], None]:
            def cb(event: viser.GuiEvent) -> None:
                if _user(event):
                    self._start_mode = mode
                    self.engine.set_inputs(self.inputs())

            return cb

        c.fiber_s.on_update(start_changed("fiber"))
        c.theta1.on_update(start_changed("theta1"))
        c.elbow.on_update(start_changed("theta1"))
        c.use_typed.on_click(start_changed("theta0"))

        @c.presets.on_click
        def _(event: viser.GuiEvent) -> None:
            if c.presets.value == "optimal":
                self._go_to_optimum(run_if_unknown=True)
                return
            theta1 = PAPER.theta1_ab if c.presets.value == "A/B start" else PAPER.theta1_cd
            c.theta1.value = round(theta1, 4)
            c.elbow.value = "up"
            self._start_mode = "theta1"
            self._preset_theta1 = theta1
            self.engine.set_inputs(self.inputs())

        @c.search.on_click
        def _(event: viser.GuiEvent) -> None:
            self.engine.run_search(self.search_params())

        @c.selected.on_update
        def _(event: viser.GuiEvent) -> None:
            if _user(event):
                self.engine.select(self._label_of(c.selected.value))

        @c.compare.on_update
        def _(event: viser.GuiEvent) -> None:
            if _user(event):
                self.engine.set_compare(self._label_of(c.compare.value))

        @c.clear.on_click
        def _(event: viser.GuiEvent) -> None:
            self.engine.clear_solutions()

        c.find_all.on_click(lambda event: self.engine.run_job("catalog"))
        c.lift.on_click(lambda event: self.engine.run_job("lift"))
        c.optimize.on_click(lambda event: self.engine.run_job("optimize"))
        c.cancel.on_click(lambda event: self.engine.cancel_job())
        c.local_run.on_click(
            lambda event: self.engine.run_job("local", cycles=int(c.local_cycles.value), gradient=str(c.local_gradient.value))
        )

        @c.play.on_click
        def _(event: viser.GuiEvent) -> None:
            if self.playback.playing:
                self.playback.pause()
                c.play.label = "Play"
                c.play.icon = viser.Icon.PLAYER_PLAY
                self._later("phase", lambda st: self._render_phase(st, point=True))
            else:
                self.playback.speed = float(c.speed.value)
                self.playback.play()
                c.play.label = "Pause"
                c.play.icon = viser.Icon.PLAYER_PAUSE

        @c.time.on_update
        def _(event: viser.GuiEvent) -> None:
            if _user(event):
                self.playback.seek(float(c.time.value))
                self._later("phase", lambda st: self._render_phase(st, point=True))

        @c.speed.on_update
        def _(event: viser.GuiEvent) -> None:
            self.playback.speed = float(c.speed.value)

        for box in (c.trace, c.ghosts):
            box.on_update(lambda event: self._render_motion(self.engine.state))

        c.export_session.on_click(lambda event: self._download(event, "redundancy-lab-session.json", self.session_json))
        c.export_trajectories.on_click(lambda event: self._download(event, "trajectories.csv", self._trajectories_csv))
        c.export_sweep.on_click(lambda event: self._download(event, "sweep.csv", self._sweep_csv))
        c.export_figure.on_click(lambda event: self._download(event, self._figure_filename(), self._figure_html))

        @c.load.on_upload
        def _(event: viser.GuiEvent) -> None:
            upload = c.load.value
            try:
                loaded = session_from_json(upload.content)
            except SessionFileError as exc:
                self._note(f"**Could not load {upload.name}:** {exc}", error=True)
                return
            self._sync_inputs(loaded.inputs, loaded.search)
            self.engine.load(loaded)
            self._note(f"Loaded {upload.name}: {len(loaded.solutions)} solutions to re-solve.")

    def _go_to_optimum(self, *, run_if_unknown: bool) -> None:
        """Move the start to the optimum of the shown class (computing it first if needed)."""
        state = self.engine.state
        opt = state.optimum
        sel = state.solution(state.selected)
        klass = 0 if sel is None or sel.homotopy_class is None else sel.homotopy_class
        if opt is None or (opt.homotopy_class is not None and opt.homotopy_class != klass):
            if run_if_unknown:
                self._apply_optimum = True
                self.engine.run_job("optimize", klass=klass)
            return
        self._apply_optimum = False
        point = opt.optimum.point
        self._start_mode = "fiber"
        self.controls.fiber_s.value = round(point.s, 3)
        inputs = dataclasses.replace(self.inputs(), start=Start(mode="fiber", s=point.s))
        origin = f"optimal start of {figures.class_label(opt.homotopy_class)}"
        self.engine.set_inputs(inputs, also_track=((float(point.mu_f[0]), origin),))

    # Reading the controls. -----------------------------------------------------------

    def inputs(self) -> Inputs:
        """The inputs the controls describe now."""
        c = self.controls
        theta1 = float(c.theta1.value)
        if self._preset_theta1 is not None and abs(theta1 - round(self._preset_theta1, 4)) < 1e-9:
            theta1 = self._preset_theta1  # the exact preset, not the slider's rounding
        else:
            self._preset_theta1 = None
        start = Start(
            mode=self._start_mode,  # type: ignore[arg-type]
            theta1=theta1,
            elbow=str(c.elbow.value),
            s=float(c.fiber_s.value),
            theta0=tuple(float(v) for v in c.typed.value),  # type: ignore[arg-type]
        )
        return Inputs(
            radius=float(c.radius.value),
            center=float(c.center.value),
            lengths=tuple(float(v) for v in c.lengths.value),  # type: ignore[arg-type]
            masses=tuple(float(v) for v in c.masses.value),  # type: ignore[arg-type]
            cost=str(c.cost.value),
            start=start,
            samples=int(c.samples.value),
        )

    def search_params(self) -> SearchParams:
        """The search settings the controls describe now."""
        c = self.controls
        return SearchParams(
            mu0=float(c.mu0.value),
            sigma=float(c.sigma.value),
            method=str(c.method.value),
            tol=float(c.tol.value),
            max_iter=int(c.max_iter.value),
        )

    def _label_of(self, entry: str) -> str | None:
        return None if entry == NONE else entry.split(":", 1)[0]

    def _sync_inputs(self, inputs: Inputs, search: SearchParams) -> None:
        """Show loaded inputs in the controls (Python assignments do not trigger recomputes)."""
        c = self.controls
        c.radius.value = inputs.radius
        c.center.value = inputs.center
        c.lengths.value = inputs.lengths
        c.masses.value = inputs.masses
        c.cost.value = inputs.cost
        c.samples.value = inputs.samples
        c.theta1.value = round(inputs.start.theta1, 4)
        c.elbow.value = inputs.start.elbow
        c.fiber_s.value = round(inputs.start.s, 3)
        if inputs.start.theta0 is not None:
            c.typed.value = inputs.start.theta0
        self._start_mode = inputs.start.mode
        self._preset_theta1 = inputs.start.theta1
        c.mu0.value = search.mu0
        c.sigma.value = search.sigma
        c.method.value = search.method
        c.tol.value = min(TOLERANCES, key=lambda s: abs(math.log10(float(s)) - math.log10(search.tol)))
        c.max_iter.value = search.max_iter

    # Rendering (View protocol). -------------------------------------------------------

    def update(self, state: State, changed: frozenset[str]) -> None:
        """Re-render what changed (called from the worker or a GUI thread).

        Text and the arm at θ(t₀) are updated at once; figures and the motion go
        through :class:`Throttle`, so a burst of results costs the browser a bounded
        number of redraws and the newest result is always drawn last.
        """
        if self._closed:
            return
        if "optimum" in changed and state.optimum is not None and self._apply_optimum:
            self._go_to_optimum(run_if_unknown=False)
        if "status" in changed:
            self._later("status", self._render_status)
        if changed & {"messages", "error", "problem"}:
            self._later("messages", self._render_messages)
        if changed & {"problem", "error"}:
            self._later("problem", self._render_problem)
        if changed & {"sweep", "error", "solutions", "selection", "search", "catalog"}:
            self._later("sweep", self._render_sweep)
        if changed & {"sweep", "error", "solutions", "selection"}:
            self._later("phase", lambda st: self._render_phase(st, point=True))
        if changed & {"search", "error"}:
            self._later("history", self._render_search)
        if changed & {"solutions", "selection", "error"}:
            self._later("solutions", self._render_solutions)
            self._later("motion", self._render_motion)
        if changed & {"lifting", "problem"}:
            self._later("lifting", self._render_lifting)
        if "local" in changed:
            self._later("local", self._render_local)

    def _later(self, key: str, render: Callable[[State], bool | None]) -> None:
        """Render ``key`` from the newest state, at most once per :data:`RENDER_INTERVAL_S` entry.

        ``render`` returns False when the state has nothing to draw for ``key`` yet.
        """

        def run() -> bool | None:
            if self._closed:
                return False
            with self._render_lock:
                return render(self.engine.state)

        self._throttle(key, RENDER_INTERVAL_S[key], run)

    def settled(self) -> bool:
        """Whether the worker is idle and every render has been sent (for tests and benchmarks)."""
        return not self.engine.worker.busy and self._throttle.idle()

    def _count(self, part: str) -> None:
        self.renders[part] = self.renders.get(part, 0) + 1

    def _render_status(self, state: State) -> None:
        st = state.status
        c = self.controls
        if st.running:
            pct = "" if st.progress is None else f" ({100 * st.progress:.0f}%)"
            c.status.content = f"**Status:** ▸ {st.running}{pct}" + (
                f"  \n<small>last: {st.last}</small>" if st.last and not st.compiling else ""
            )
            c.progress.visible = st.progress is not None
            if st.progress is not None:
                c.progress.value = 100.0 * st.progress
        else:
            c.status.content = f"**Status:** ✓ idle · last: {st.last or '—'}"
            c.progress.visible = False
        self._count("status")

    def _render_messages(self, state: State) -> None:
        parts: list[str] = []
        if state.error:
            parts.append(
                f"**⚠ Invalid input — no result.** {state.error}"
                + ("  \n*The 3D view keeps the last valid arm (grey).*" if state.shown else "")
            )
        parts.extend(f"ℹ {n}" for n in state.notes)
        parts.extend(f"• {m}" for m in state.messages)
        self._note("\n\n".join(parts))

    def _note(self, text: str, *, error: bool = False) -> None:
        c = self.controls
        c.message.content = text
        c.message.visible = bool(text)
        if error and text:
            self.client.add_notification("redundancy-lab", text.replace("**", ""), color="red", auto_close_seconds=8.0)

    def _render_problem(self, state: State) -> None:
        c = self.controls
        inputs = state.inputs
        shown = state.shown
        self.scene.set_task(inputs.radius, inputs.center, valid=state.error is None)
        if shown is not None:
            self.scene.set_workspace(*shown.arm.reach)
            sel = state.solution(state.selected)
            color = figures.class_rgb(sel.homotopy_class if sel else 0)
            self.scene.set_arm(shown.arm.lengths, color, dim=state.error is not None)
            if not self.playback.playing or state.problem is None:
                self.scene.pose(shown.theta0)
        self.scene.set_message(None if state.error is None else "invalid input: last valid arm shown")
        problem = state.problem
        if problem is None:
            c.theta0.content = f"θ(t₀): **invalid** — {state.error}"
            self._count("problem")
            return
        th = ", ".join(f"{v:.4f}" for v in problem.theta0)
        s = "—" if state.fiber_s is None else f"{state.fiber_s:.4f}"
        z = ", ".join(f"{v:.3f}" for v in problem.Z[:, 0])
        c.theta0.content = f"θ(t₀) = ({th}) rad  \ns = {s} · M_m = {problem.manipulability:.4g} · Z = ({z})"
        if state.fiber_s is not None:
            c.fiber_s.value = round(state.fiber_s, 3)
        c.theta1.value = round(float(problem.theta0[0]), 4) if self._start_mode != "theta1" else c.theta1.value
        if self._start_mode != "theta1":
            c.elbow.value = "up" if problem.theta0[2] < 0 else "down"
        mm = round(problem.manipulability, 2)
        if mm != self._mm:
            self._mm = mm
            c.mu0.min = -mm
            c.mu0.max = mm
            if abs(c.mu0.value) > mm:
                c.mu0.value = float(np.clip(c.mu0.value, -mm, mm))
        self._count("problem")

    def _solutions(self, state: State) -> list[figures.Solution]:
        return [f.for_figures() for f in state.solutions]

    def _set_figure(self, key: str, handle: viser.GuiPlotlyHandle, fig: go.Figure) -> None:
        self._figures[key] = fig
        handle.figure = fig
        self._count(key)

    def _render_sweep(self, state: State) -> bool:
        if state.error is not None:
            self._set_figure(
                "sweep", self.plots.sweep, figures.invalid_figure("sweep", "E(μ) and r(μ)", state.error, request=state.request)
            )
            return True
        if state.sweep is None or state.problem is None:
            return False
        mu0 = state.search_params.mu0 if state.last_search is not None else None
        mu_f = None if state.last_search is None else float(state.last_search.mu_f[0])
        traps = () if state.catalog is None else tuple((t.mu, t.E) for t in state.catalog.traps)
        fig = figures.sweep_figure(
            state.sweep,
            state.problem,
            mu0=mu0,
            solutions=self._solutions(state),
            selected=state.selected,
            search_mu_f=mu_f,
            traps=traps,
            request=state.request,
        )
        self._set_figure("sweep", self.plots.sweep, fig)
        return True

    def _render_phase(self, state: State, *, point: bool) -> bool:
        if state.error is not None:
            self._set_figure(
                "phase",
                self.plots.phase,
                figures.invalid_figure("phase", "θ₃–θ₂ phase portrait", state.error, request=state.request),
            )
            return True
        if state.problem is None or state.sweep is None:
            return False  # the fibers come with the sweep
        at = None
        t = None
        sel = state.solution(state.selected)
        if point and sel is not None:
            t = self.playback.time
            th = pose_at(sel.t, sel.theta, t)
            at = (float(th[2]), float(th[1]))
        fig = figures.phase_figure(
            state.problem,
            state.fibers,
            solutions=self._solutions(state),
            selected=state.selected,
            compare=state.compare,
            point=at,
            time=t,
            note=None if state.fibers else "no fiber curves: the fibers of this task are not simple closed curves",
            request=state.request,
        )
        self._set_figure("phase", self.plots.phase, fig)
        return True

    def _render_lifting(self, state: State) -> bool:
        if not state.lifting or state.problem is None:
            return False
        curves = [
            figures.ClassCurve(homotopy_class=c.homotopy_class, s=c.s, mu=c.mu_f, r=c.r, velocity_mismatch=c.velocity_mismatch)
            for c in state.lifting
        ]
        self._set_figure("lifting", self.plots.lifting, figures.lifting_figure(curves, state.problem, s_now=state.fiber_s))
        return True

    def _render_local(self, state: State) -> bool:
        if state.local is None or state.problem is None:
            return False
        run = state.local
        k = [c.k for c in run.local.cycles]
        fig = figures.local_figure(k, run.local.drift, run.global_.drift, state.problem, gradient=run.local.gradient)
        self._set_figure("local", self.plots.local, fig)
        return True

    def _render_search(self, state: State) -> bool:
        c = self.controls
        res = state.last_search
        if state.error is not None:
            c.result.content = "**no result** (invalid input)"
            self._set_figure(
                "history",
                self.plots.history,
                figures.invalid_figure("history", "Search history", state.error, request=state.request),
            )
            return True
        if res is None or state.problem is None:
            c.result.content = "searching…" if self.engine.worker.busy else "no search yet"
            return False
        p = state.search_params
        shot = res.shot
        found = state.solution(state.last_search_label)
        klass = figures.class_label(found.homotopy_class) if found else "—"
        reason = f" ({found.class_reason})" if found and found.class_reason else ""
        unit = cost_unit(state.problem.cost)
        c.result.content = (
            f"**{res.status}** after {res.iterations} iterations ({res.shots} shots){' → ' + found.label if found else ''}  \n"
            f"μ_f = **{float(res.mu_f[0]):.6g}** · E = {shot.E:.3g} rad · r = {shot.r:.5g} {unit}  \n"
            f"{klass}{reason} · ‖θ̇(t₁) − θ̇(t₀)‖ = {shot.velocity_mismatch:.3g} rad/s"
            + ("" if res.converged else f"  \n*{res.message}*")
        )
        self._set_figure(
            "history",
            self.plots.history,
            figures.history_figure(
                res, state.problem, mu0=p.mu0, sigma=p.sigma, method=p.method, tol=p.tol, request=state.request
            ),
        )
        return True

    def _render_solutions(self, state: State) -> None:
        c = self.controls
        entries = [f.describe() for f in state.solutions]
        options = (NONE, *entries)
        c.selected.options = options
        c.compare.options = options
        sel = next((e for f, e in zip(state.solutions, entries, strict=True) if f.label == state.selected), NONE)
        cmp_ = next((e for f, e in zip(state.solutions, entries, strict=True) if f.label == state.compare), NONE)
        c.selected.value = sel
        c.compare.value = cmp_
        if not state.solutions:
            c.solutions.content = "none yet" if state.error is None else "none (invalid input)"
            return
        unit = cost_unit(state.problem.cost) if state.problem else ""
        rows = ["| | class | μ_f | r | E | ‖Δθ̇‖ |", "|---|---|---|---|---|---|"]
        for f in state.solutions:
            shot = f.result.shot
            mark = "▶" if f.label == state.selected else ""
            color = figures.class_color(f.homotopy_class)
            klass = figures.class_label(f.homotopy_class).removeprefix("class ")
            rows.append(
                f"| {mark}<span style='color:{color}'>■</span> {f.label} | {klass} | {f.mu:.5g} | {shot.r:.4g} | "
                f"{shot.E:.1e} | {shot.velocity_mismatch:.1e} |"
            )
        c.solutions.content = "\n".join(rows) + f"\n\nr in {unit}; ‖Δθ̇‖ = ‖θ̇(t₁) − θ̇(t₀)‖ [rad/s]"
        self._count("solutions")

    def _render_motion(self, state: State) -> None:
        """Trace, ghosts, compare arm and the current pose of the selected solution."""
        sel = state.solution(state.selected)
        problem = state.problem
        if sel is None or problem is None:
            self.scene.set_trace(None, (0, 0, 0))
            self.scene.set_ghosts(None, (0, 0, 0))
            self.scene.set_compare(None)
            return
        color = figures.class_rgb(sel.homotopy_class)
        lengths = problem.arm.lengths
        self.scene.set_arm(lengths, color)
        joints = forward(lengths, sel.theta)
        self.scene.set_trace(joints if self.controls.trace.value else None, color)
        if self.controls.ghosts.value:
            idx = np.linspace(0, len(sel.t) - 1, GHOSTS + 1)[:-1].round().astype(int)
            self.scene.set_ghosts(joints[idx], color)
        else:
            self.scene.set_ghosts(None, color)
        other = state.solution(state.compare)
        if other is not None and other.label != sel.label:
            self.scene.set_compare(lengths, figures.class_rgb(other.homotopy_class))
        else:
            self.scene.set_compare(None)
        self._show_time(self.playback.time)
        self._count("motion")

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
                self.controls.time.value = round(t, 3)
            self._throttle(
                "point", PHASE_POINT_INTERVAL_S, lambda: self._later("phase", lambda st: self._render_phase(st, point=True))
            )

    # Export. ---------------------------------------------------------------------------

    def session_json(self) -> bytes:
        """The session file of this tab."""
        state = self.engine.state
        return session_to_json(
            state.inputs,
            state.search_params,
            state.solutions,
            theta0=None if state.problem is None else state.problem.theta0,
            manipulability=None if state.problem is None else state.problem.manipulability,
            last_search=state.last_search,
            selected=state.selected,
            extra={"error": state.error, "notes": list(state.notes)},
        ).encode()

    def _trajectories_csv(self) -> bytes:
        return trajectories_csv(self.engine.state.solutions).encode()

    def _sweep_csv(self) -> bytes:
        sw = self.engine.state.sweep
        if sw is None:
            raise SessionFileError("there is no sweep to export (invalid input or still computing)")
        s = sw.shots
        return sweep_csv(sw.mu, s.E, s.r, s.failed, s.velocity_mismatch, s.min_singular_value).encode()

    def _figure_filename(self) -> str:
        name = str(self.controls.figure.value)
        names = {
            "E(μ) and r(μ)": "sweep",
            "phase portrait": "phase",
            "search history": "history",
            "lifting": "lifting",
            "local vs global": "local",
        }
        return names[name] + ".html"

    def _figure_html(self) -> bytes:
        key = self._figure_filename().removesuffix(".html")
        fig = self._figures.get(key)
        if fig is None:
            raise SessionFileError("that figure has not been drawn yet")
        return figures.to_html(fig).encode()

    def _download(self, event: viser.GuiEvent, filename: str, make: Callable[[], bytes]) -> None:
        try:
            content = make()
        except SessionFileError as exc:
            self._note(f"**Nothing to export:** {exc}", error=True)
            return
        self.client.send_file_download(filename, content, save_immediately=True)

    # Lifecycle. ------------------------------------------------------------------------

    def close(self) -> None:
        """Stop this tab's work (the tab was closed)."""
        self._closed = True
        self._throttle.close()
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
