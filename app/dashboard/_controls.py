"""The GUI of one tab, one builder per folder, each returning its handles.

Each ``build_*`` function adds one folder (or panel) to a tab's ``client.gui`` and
returns a small frozen dataclass of the handles it made; :class:`Ui` holds them
all. Nothing here reacts to events: :class:`~._session.Session` wires the handles to
its engine, the renderers of :mod:`._render` write to them; :func:`read_inputs`
and :func:`read_search` read what the controls describe, :func:`show_inputs` shows
loaded inputs in them.
"""

from __future__ import annotations

import dataclasses
import math

import viser

from redundancy_lab.core import METHODS, PAPER

from .. import figures
from . import _four_link as four_link
from . import _task_chooser as task_chooser
from ._export import FIGURE_FILES
from ._model import BOUNDS, Inputs, SearchParams, Start, StartMode
from ._obstacles import ObstacleControls, build_obstacle_controls
from ._requests import LOCAL_GRADIENTS, MAX_LOCAL_CYCLES
from ._task_chooser import TaskChooser
from ._trajectories import TrajectoryExports, TrajectoryTab, build_trajectory_exports, build_trajectory_tab

CONTROL_WIDTH = 340
"""Width of the docked control panel [px]."""
PLOT_WIDTH = 470
"""Width of the docked plot panel [px]."""
TOLERANCES = ("1e-6", "1e-8", "1e-10")
"""Offered tolerances on E."""
FIGURE_NAMES = tuple(FIGURE_FILES)
"""Figures offered for HTML export (the Export folder's names of :data:`~._export.FIGURE_FILES`, in its order)."""
NONE = "none"
"""Dropdown entry for 'no solution'."""


@dataclasses.dataclass(frozen=True)
class Header:
    """The top of the control panel."""

    status: viser.GuiMarkdownHandle
    """What runs and how long the last job took."""
    progress: viser.GuiProgressBarHandle
    """Progress of the running job (hidden when idle)."""
    message: viser.GuiMarkdownHandle
    """Errors and notes about the inputs."""


@dataclasses.dataclass(frozen=True)
class TaskControls:
    """Folder "Task": the circle, the arm, the cost and the sweep."""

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
    obstacles: ObstacleControls
    """The potential, ρ and the obstacle discs (see :mod:`._obstacles`)."""
    chooser: TaskChooser | None = None
    """The task dropdown, each family's parameters, the csv upload, time law, direction (see :mod:`._task_chooser`)."""


@dataclasses.dataclass(frozen=True)
class StartControls:
    """Folder "Start θ(t₀)"."""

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


@dataclasses.dataclass(frozen=True)
class SearchControls:
    """Folder "Search"."""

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
    run: viser.GuiButtonHandle
    """Run the search."""
    result: viser.GuiMarkdownHandle
    """The last search's result."""


@dataclasses.dataclass(frozen=True)
class SolutionControls:
    """Folder "Solutions": the list and the long jobs."""

    selected: viser.GuiDropdownHandle[str]
    """Solution shown in 3D."""
    compare: viser.GuiDropdownHandle[str]
    """Second solution shown beside it."""
    table: viser.GuiMarkdownHandle
    """The table of solutions."""
    find_all: viser.GuiButtonHandle
    """Catalog: every periodic solution on [−M_m, M_m]."""
    lift: viser.GuiButtonHandle
    """Follow the shown solution's class around the start fiber."""
    optimize: viser.GuiButtonHandle
    """Optimise the start over the fiber within the shown class."""
    optimum: viser.GuiMarkdownHandle
    """What the optimisation found: θ₀*, s*, r*, the velocity mismatch (hidden until it ran)."""
    go_optimum: viser.GuiButtonHandle
    """Move the start to the optimum, keeping its class selected (hidden until it ran)."""
    cancel: viser.GuiButtonHandle
    """Cancel the running long job."""
    clear: viser.GuiButtonHandle
    """Forget the solutions."""


@dataclasses.dataclass(frozen=True)
class PlaybackControls:
    """Folder "Playback"."""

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


@dataclasses.dataclass(frozen=True)
class ExportControls:
    """Folder "Export": downloads and loading a session."""

    session: viser.GuiButtonHandle
    """Download the session JSON."""
    trajectories: viser.GuiButtonHandle
    """Download the trajectories CSV."""
    sweep: viser.GuiButtonHandle
    """Download the sweep CSV."""
    figure: viser.GuiDropdownHandle[str]
    """Which figure to export."""
    figure_html: viser.GuiButtonHandle
    """Download that figure as HTML."""
    load: viser.GuiUploadButtonHandle
    """Load a session JSON."""
    motion: TrajectoryExports
    """The joint-trajectories and stroboscope CSV buttons."""


@dataclasses.dataclass(frozen=True)
class Plots:
    """The plot panel: figures in tabs, with the local scheme's controls."""

    sweep: viser.GuiPlotlyHandle
    """E(μ) and r(μ) (Fig. 2)."""
    phase: viser.GuiPlotlyHandle
    """θ₃–θ₂ phase portrait (Fig. 4)."""
    winding_show: viser.GuiCheckboxHandle
    """Show the winding count (angle around the stretched configuration over t)."""
    winding: viser.GuiPlotlyHandle
    """The winding count (hidden until ``winding_show`` is ticked)."""
    history: viser.GuiPlotlyHandle
    """Search history."""
    lifting: viser.GuiPlotlyHandle
    """Classes followed around the start fiber."""
    local: viser.GuiPlotlyHandle
    """Local scheme vs global solution."""
    local_cycles: viser.GuiNumberHandle[int]
    """Cycles of the local scheme."""
    local_gradient: viser.GuiDropdownHandle[str]
    """Criterion y of eq. (18)."""
    local_run: viser.GuiButtonHandle
    """Run the local scheme beside the global solution."""
    motion: TrajectoryTab
    """The tab "Joint trajectories" (Figs. 3, 5, 6 and the stroboscope, Fig. 7)."""
    panel: viser.GuiPanelHandle | None = None
    """The panel itself (more tabs are added to it, e.g. the Atlas tab; its width follows the page's, see :mod:`._layout`)."""

    def handle(self, part: str) -> viser.GuiPlotlyHandle:
        """The figure handle of a part (``sweep``, ``phase``, ``winding``, ``history``, ``lifting``, ``local``)."""
        return getattr(self, part)


@dataclasses.dataclass(frozen=True)
class Ui:
    """Every handle of one tab."""

    header: Header
    """Status and messages."""
    task: TaskControls
    """Folder "Task"."""
    start: StartControls
    """Folder "Start θ(t₀)"."""
    search: SearchControls
    """Folder "Search"."""
    solutions: SolutionControls
    """Folder "Solutions"."""
    playback: PlaybackControls
    """Folder "Playback"."""
    export: ExportControls
    """Folder "Export"."""
    plots: Plots
    """The plot panel."""
    links: four_link.LinkControls
    """Folder "Links": 3 or 4 links (l₄, m₄, θ₂ of the start, μ₀,₂)."""


BAND_MARGIN = 0.01
"""How far inside the workspace's edges the R and C sliders stop (one slider step)."""


def task_band(inputs: Inputs) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The R range (at the current C) and the C range (at the current R) that keep the circle in the workspace.

    The circle about (C, 0) of radius R passes the core's workspace check when
    |C| + R < outer and, if inner > 0, |C| − R > inner (``CircleTask.check_workspace``);
    C keeps its side of the base. The ranges are rounded inwards to the sliders' step
    and clipped to :data:`BOUNDS`; ``None`` when the current inputs have no band.
    """
    lengths = [float(v) for v in inputs.lengths]
    if not all(math.isfinite(v) and v > 0 for v in lengths):
        return None
    outer = sum(lengths)
    inner = max(0.0, 2.0 * max(lengths) - outer)
    m = BAND_MARGIN
    r, c = float(inputs.radius), float(inputs.center)
    ac = abs(c)
    r_lo, r_hi = BOUNDS["radius"][0], min(BOUNDS["radius"][1], outer - ac - m)
    c_hi = outer - r - m
    c_lo = -c_hi
    if inner > 0:  # the nearest distance max(0, |C| − R) must stay above inner (as the core checks it)
        r_hi = min(r_hi, ac - inner - m)
        c_lo = r + inner + m
        c_lo, c_hi = (c_lo, c_hi) if c >= 0 else (-c_hi, -c_lo)
    c_lo, c_hi = max(c_lo, BOUNDS["center"][0]), min(c_hi, BOUNDS["center"][1])
    step = 100.0
    band = (
        (math.ceil(r_lo * step - 1e-9) / step, math.floor(r_hi * step + 1e-9) / step),
        (math.ceil(c_lo * step - 1e-9) / step, math.floor(c_hi * step + 1e-9) / step),
    )
    if band[0][0] > band[0][1] or band[1][0] > band[1][1] or not band[0][0] <= r <= band[0][1]:
        return None
    if not band[1][0] <= c <= band[1][1]:
        return None
    return band


def build_header(gui: viser.GuiApi) -> Header:
    """Theme, the docked control panel, a title, the status line and the message area."""
    gui.configure_theme(titlebar_content=None, dark_mode=False, show_logo=False)
    main = gui.main_panel
    main.dock_left()
    main.set_width(CONTROL_WIDTH)
    gui.add_markdown("**redundancy-lab** · globally optimal redundancy resolution of a 3-link arm on a cyclic circle task")
    status = gui.add_markdown("Status: starting")
    progress = gui.add_progress_bar(0.0, visible=False, animated=True)
    message = gui.add_markdown("", visible=False)
    return Header(status=status, progress=progress, message=message)


def build_task_controls(gui: viser.GuiApi) -> TaskControls:
    """Folder "Task" (circle R, C) with its sub-folder "Arm and cost"."""
    with gui.add_folder("Task"):
        chooser = task_chooser.build_choice(gui)
        radius = gui.add_slider("R", *BOUNDS["radius"], 0.01, 1.0, hint="circle radius R")
        center = gui.add_slider("C", *BOUNDS["center"], 0.01, 6.0, hint="circle centre (C, 0); start point (C − R, 0)")
        task_chooser.build_families(gui, chooser, (radius, center))
        with gui.add_folder("Arm and cost", expand_by_default=False):
            lo, hi = BOUNDS["lengths"]
            lengths = gui.add_vector3(
                "lengths", PAPER.lengths, min=(lo,) * 3, max=(hi,) * 3, step=0.01, hint="link lengths l₁, l₂, l₃"
            )
            lo, hi = BOUNDS["masses"]
            masses = gui.add_vector3(
                "masses", (1.0, 1.0, 1.0), min=(lo,) * 3, max=(hi,) * 3, step=0.01, hint="point masses at the link ends"
            )
            cost = gui.add_dropdown("cost", ("velocity", "kinetic"), initial_value="velocity", hint="p = ½‖θ̇‖² or ½θ̇ᵀMθ̇")
            lo, hi = BOUNDS["samples"]
            samples = gui.add_slider(
                "sweep samples", int(lo), int(hi), 100, 1001, hint=f"samples of E(μ), r(μ), at most {hi:,.0f}"
            )
        obstacles = build_obstacle_controls(gui)
    return TaskControls(
        radius=radius,
        center=center,
        lengths=lengths,
        masses=masses,
        cost=cost,
        samples=samples,
        obstacles=obstacles,
        chooser=chooser,
    )


def build_start_controls(gui: viser.GuiApi) -> StartControls:
    """Folder "Start θ(t₀)": fiber coordinate, θ₁ and elbow, presets, a typed θ(t₀)."""
    with gui.add_folder("Start θ(t₀)"):
        fiber_s = gui.add_slider(
            "fiber s",
            -3.1416,
            3.1416,
            0.001,
            -1.5708,
            hint="fiber coordinate s: where θ(t₀) sits on the self-motion loop of the start point (the tip stays put)",
        )
        theta1 = gui.add_slider("θ₁", -3.1416, 3.1416, 0.001, round(PAPER.theta1_ab, 4), hint="θ₁; θ₂, θ₃ by inverse kinematics")
        elbow = gui.add_dropdown("elbow", ("up", "down"), initial_value="up", hint="up: θ₃ < 0 (the paper's)")
        presets = gui.add_button_group("preset", ("A/B start", "C/D start", "optimal"))
        theta0 = gui.add_markdown("θ(t₀) = …")
        typed = gui.add_vector3(
            "type θ(t₀)", (0.7854, -0.8488, -1.3143), step=0.0001, hint="any θ(t₀); projected onto the start fiber"
        )
        use_typed = gui.add_button("Use typed θ(t₀)")
    return StartControls(
        fiber_s=fiber_s, theta1=theta1, elbow=elbow, presets=presets, theta0=theta0, typed=typed, use_typed=use_typed
    )


def build_search_controls(gui: viser.GuiApi) -> SearchControls:
    """Folder "Search": μ₀, σ, method, tolerance, iterations, the button and the result."""
    with gui.add_folder("Search"):
        mu0 = gui.add_slider(
            "μ₀",
            -15.24,
            15.24,
            0.01,
            0.0,
            hint="initial μ₀ over [−M_m, M_m]; μ is how fast the arm starts moving along its self-motion, "
            "M_m the manipulability at θ(t₀)",
        )
        sigma = gui.add_slider(
            "σ", 0.01, 0.99, 0.01, 0.5, hint="initial step factor of eq. (22): smaller steps are slower but safer"
        )
        method = gui.add_dropdown("method", tuple(METHODS), initial_value="paper")
        tol = gui.add_dropdown("tol (E)", TOLERANCES, initial_value="1e-8")
        lo, hi = BOUNDS["max_iter"]
        max_iter = gui.add_number("max iterations", 200, min=int(lo), max=int(hi), step=1)
        run = gui.add_button("Search from μ₀", color="blue")
        result = gui.add_markdown("no search yet")
    return SearchControls(mu0=mu0, sigma=sigma, method=method, tol=tol, max_iter=max_iter, run=run, result=result)


def build_solution_controls(gui: viser.GuiApi) -> SolutionControls:
    """Folder "Solutions": which to show and compare, the table, the long jobs."""
    with gui.add_folder("Solutions"):
        selected = gui.add_dropdown("show", (NONE,), initial_value=NONE)
        compare = gui.add_dropdown("compare with", (NONE,), initial_value=NONE)
        table = gui.add_markdown("none yet")
        find_all = gui.add_button("Find all classes (catalog)", hint="every periodic solution with μ in [−M_m, M_m]")
        lift = gui.add_button("Follow class around the start fiber", hint="continuation of the shown solution (lifting)")
        optimize = gui.add_button("Optimise the start (shown class)", hint="θ(t₀) free on the start fiber: θ and θ̇ periodic")
        optimum = gui.add_markdown("", visible=False)
        go_optimum = gui.add_button(
            "Go to the optimal start", visible=False, hint="move θ(t₀) to θ₀* and show the optimised class there"
        )
        cancel = gui.add_button("Cancel job", color="red")
        clear = gui.add_button("Clear solutions")
    return SolutionControls(
        selected=selected,
        compare=compare,
        table=table,
        find_all=find_all,
        lift=lift,
        optimize=optimize,
        optimum=optimum,
        go_optimum=go_optimum,
        cancel=cancel,
        clear=clear,
    )


def build_playback_controls(gui: viser.GuiApi) -> PlaybackControls:
    """Folder "Playback"."""
    with gui.add_folder("Playback"):
        play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
        time_slider = gui.add_slider("t", 0.0, 1.0, 0.001, 0.0, hint="task time t ∈ [t₀, t₁]")
        speed = gui.add_slider("speed", 0.05, 1.0, 0.05, 0.25, hint="periods per second")
        trace = gui.add_checkbox("trace", True, hint="paths of the joints and the tip")
        ghosts = gui.add_checkbox("ghosts (Fig. 7)", False, hint="stroboscopic poses over one period")
    return PlaybackControls(play=play, time=time_slider, speed=speed, trace=trace, ghosts=ghosts)


def build_export_controls(gui: viser.GuiApi) -> ExportControls:
    """Folder "Export" (collapsed): downloads and the session loader."""
    with gui.add_folder("Export", expand_by_default=False):
        session = gui.add_button("Session JSON", icon=viser.Icon.DOWNLOAD)
        trajectories = gui.add_button("Trajectories CSV", icon=viser.Icon.DOWNLOAD)
        sweep = gui.add_button("Sweep CSV", icon=viser.Icon.DOWNLOAD)
        figure = gui.add_dropdown("figure", FIGURE_NAMES, initial_value=FIGURE_NAMES[0])
        figure_html = gui.add_button("Figure HTML", icon=viser.Icon.DOWNLOAD)
        load = gui.add_upload_button("Load session JSON", icon=viser.Icon.UPLOAD, mime_type="application/json")
        motion = build_trajectory_exports(gui)
    return ExportControls(
        session=session,
        trajectories=trajectories,
        sweep=sweep,
        figure=figure,
        figure_html=figure_html,
        load=load,
        motion=motion,
    )


def build_plots(gui: viser.GuiApi) -> Plots:
    """The docked plot panel: Fig. 2 and Fig. 4, the search history, lifting, local vs global."""
    panel = gui.add_panel()
    with panel.add_tab("Fig. 2 · Fig. 4", viser.Icon.CHART_LINE):
        sweep = gui.add_plotly(
            figures.placeholder_figure("sweep", "E(μ) and r(μ)", "computing…"), config=figures.PLOT_CONFIG, aspect=0.78
        )
        phase = gui.add_plotly(
            figures.placeholder_figure("phase", "θ₃–θ₂ phase portrait", "computing…"), config=figures.PLOT_CONFIG, aspect=0.92
        )
        winding_show = gui.add_checkbox(
            "count the winding",
            False,
            hint="draw the angle around the stretched configuration (★) accumulated over t: it ends at the class",
        )
        winding = gui.add_plotly(
            figures.placeholder_figure("winding", "Winding count", "no solution yet"), config=figures.PLOT_CONFIG, aspect=0.6
        )
        winding.visible = False
    motion = build_trajectory_tab(gui, panel)
    with panel.add_tab("Search history", viser.Icon.CHART_DOTS):
        history = gui.add_plotly(
            figures.placeholder_figure("history", "Search history", "no search yet"), config=figures.PLOT_CONFIG, aspect=0.9
        )
    with panel.add_tab("Lifting", viser.Icon.ROUTE):
        gui.add_markdown(
            "Follow the shown solution's class once around the start fiber: *Solutions → Follow class around the start fiber*."
        )
        lifting = gui.add_plotly(
            figures.placeholder_figure("lifting", "Lifting", "no class followed yet"), config=figures.PLOT_CONFIG, aspect=1.0
        )
    with panel.add_tab("Local vs global", viser.Icon.REPEAT):
        local_cycles = gui.add_number("cycles K", 5, min=1, max=MAX_LOCAL_CYCLES, step=1)
        local_gradient = gui.add_dropdown("criterion y", LOCAL_GRADIENTS, initial_value="none")
        local_run = gui.add_button("Run local scheme (eq. 18)")
        local = gui.add_plotly(
            figures.placeholder_figure("local", "Local vs global", "not run yet"), config=figures.PLOT_CONFIG, aspect=0.8
        )
    panel.dock_right()
    panel.set_width(PLOT_WIDTH)
    return Plots(
        sweep=sweep,
        phase=phase,
        winding_show=winding_show,
        winding=winding,
        history=history,
        lifting=lifting,
        local=local,
        local_cycles=local_cycles,
        local_gradient=local_gradient,
        local_run=local_run,
        motion=motion,
        panel=panel,
    )


def build_ui(client: viser.ClientHandle) -> Ui:
    """The whole GUI of one tab (plot panel first, then the control panel's folders)."""
    gui = client.gui
    with client.atomic():
        plots = build_plots(gui)
        header = build_header(gui)
        return Ui(
            header=header,
            task=build_task_controls(gui),
            links=four_link.build_link_controls(gui),
            start=build_start_controls(gui),
            search=build_search_controls(gui),
            solutions=build_solution_controls(gui),
            playback=build_playback_controls(gui),
            export=build_export_controls(gui),
            plots=plots,
        )


def read_inputs(ui: Ui, *, mode: StartMode, theta1: float) -> Inputs:
    """The inputs the controls describe (θ₁ given: the session keeps a preset's exact value)."""
    t, s = ui.task, ui.start
    start = Start(
        mode=mode,
        theta1=theta1,
        elbow=str(s.elbow.value),
        s=float(s.fiber_s.value),
        theta0=tuple(float(v) for v in s.typed.value),  # type: ignore[arg-type]
    )
    inputs = Inputs(
        radius=float(t.radius.value),
        center=float(t.center.value),
        lengths=tuple(float(v) for v in t.lengths.value),  # type: ignore[arg-type]
        masses=tuple(float(v) for v in t.masses.value),  # type: ignore[arg-type]
        cost=str(t.cost.value),
        start=start,
        samples=int(t.samples.value),
    )
    return four_link.extend_inputs(ui.links, task_chooser.extend_inputs(t.chooser, inputs))


def read_search(ui: Ui) -> SearchParams:
    """The search settings the controls describe."""
    c = ui.search
    params = SearchParams(
        mu0=float(c.mu0.value),
        sigma=float(c.sigma.value),
        method=str(c.method.value),
        tol=float(c.tol.value),
        max_iter=int(c.max_iter.value),
    )
    return four_link.extend_search(ui.links, params)


def show_inputs(ui: Ui, inputs: Inputs, search: SearchParams) -> None:
    """Put loaded inputs and search settings into the controls (Python assignments start no computation)."""
    t, s, c = ui.task, ui.start, ui.search
    t.radius.value = inputs.radius
    t.center.value = inputs.center
    task_chooser.show_task(t.chooser, inputs)
    t.lengths.value = inputs.lengths[:3]
    t.masses.value = inputs.masses[:3]
    four_link.show_links(ui, inputs, search)
    t.cost.value = inputs.cost
    t.samples.value = inputs.samples
    s.theta1.value = round(inputs.start.theta1, 4)
    s.elbow.value = inputs.start.elbow
    s.fiber_s.value = round(inputs.start.s, 3)
    if inputs.start.theta0 is not None:
        s.typed.value = inputs.start.theta0
    c.mu0.value = search.mu0
    c.sigma.value = search.sigma
    c.method.value = search.method
    c.tol.value = min(TOLERANCES, key=lambda v: abs(math.log10(float(v)) - math.log10(search.tol)))
    c.max_iter.value = search.max_iter
