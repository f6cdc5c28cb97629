"""The tab "Joint trajectories": θᵢ(t), θ̇ᵢ(t), p(t) (the paper's Figs. 3, 5, 6) and the motion of the arm (Fig. 7).

Both figures are drawn from the trajectories the engine already computed for
playback (:data:`~._model.TRAJECTORY_SAMPLES` samples per period, θ and θ̇ straight
from the integrator); only the cost rate p = ½θ̇ᵀM(θ)θ̇ + ρg(θ) (eq. 6) is evaluated
(by the core's :func:`~redundancy_lab.core.cost_rate`, as for the CLI's trajectory CSV),
for whatever cost the session's :class:`~redundancy_lab.core.Problem` has.
The two renderers are parts of :data:`~._render.PARTS`, so they follow the selection
and the compared solution like every other plot. The Export folder gets a CSV of each
(:func:`joint_trajectories_csv`, :func:`stroboscope_csv`); the HTML pages go through
the folder's figure dropdown.

The joint-trajectories figure carries a time marker: a vertical line in each of its
three rows at the Playback folder's task time t (``layout.meta["time"]``). It follows
the t slider and the animation by :func:`move_time_marker`, which moves only those
lines on the figure already drawn (no trace is rebuilt); viser sends a plotly figure
whole, so the moves are throttled to one per :data:`MARKER_INTERVAL_S`.
"""

from __future__ import annotations

import dataclasses
import math
import re
import threading
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import plotly.graph_objects as go
import viser
from numpy.typing import NDArray

from redundancy_lab.core import Problem, cost_rate, trajectory

from .. import figures
from ._export import NothingToExport, _number, csv_text
from ._model import Found
from ._scene import GHOSTS
from ._text import plain_words

if TYPE_CHECKING:
    from ._controls import Ui
    from ._engine import State
    from ._render import Context, Wait
    from ._session import Session

FloatArray = NDArray[np.float64]

TRAJECTORIES_PART = "joint_trajectories"
"""Part (and HTML file stem) of θᵢ(t), θ̇ᵢ(t), p(t)."""
STROBOSCOPE_PART = "stroboscope"
"""Part (and HTML file stem) of the stroboscopic plot."""
CACHE_SIZE = 16
"""Trajectories (with their cost rate) kept per process, newest last."""
_SAFE = re.compile(r"[^A-Za-z0-9_-]+")
MARKER = "time marker"
"""``name`` of the joint-trajectories figure's shapes that mark the playback time t."""
MARKER_LINE = {"color": "rgba(40, 40, 40, 0.7)", "width": 1.5, "dash": "dot"}
"""How the time marker is drawn."""
MARKER_ROWS = 3
"""Rows of the joint-trajectories figure (θᵢ, θ̇ᵢ, p): one marker line each."""
MARKER_INTERVAL_S = 0.2
"""Smallest interval between two moves of the time marker (each resends the figure: viser has no partial update)."""


@dataclasses.dataclass(frozen=True)
class TrajectoryTab:
    """The tab's handles."""

    trajectories: viser.GuiPlotlyHandle
    """θᵢ(t), θ̇ᵢ(t) and p(t) of the selected and the compared solution."""
    stroboscope: viser.GuiPlotlyHandle
    """The arm at evenly spaced instants (Fig. 7)."""
    strobe_compare: viser.GuiCheckboxHandle
    """Whether the stroboscope also draws the compared solution."""


@dataclasses.dataclass(frozen=True)
class TrajectoryExports:
    """The tab's buttons in the Export folder."""

    trajectories_csv: viser.GuiButtonHandle
    """Download t, θ, θ̇, p and its parts of the selected (and compared) solution."""
    stroboscope_csv: viser.GuiButtonHandle
    """Download the link joints' coordinates at each drawn instant."""


def build_trajectory_tab(gui: viser.GuiApi, panel: viser.GuiTabGroupHandle) -> TrajectoryTab:
    """The tab "Joint trajectories" of the plot panel."""
    with panel.add_tab("Joint trajectories", viser.Icon.WAVE_SINE):
        trajectories = gui.add_plotly(
            figures.placeholder_figure(TRAJECTORIES_PART, "Joint trajectories", "no solution yet"),
            config=figures.PLOT_CONFIG,
            aspect=1.45,
        )
        strobe_compare = gui.add_checkbox(
            "stroboscope: also the compared solution", True, hint="draw the compared solution's arm too (dashed)"
        )
        stroboscope = gui.add_plotly(
            figures.placeholder_figure(STROBOSCOPE_PART, "Motion of the arm (Fig. 7)", "no solution yet"),
            config=figures.PLOT_CONFIG,
            aspect=1.0,
        )
    return TrajectoryTab(trajectories=trajectories, stroboscope=stroboscope, strobe_compare=strobe_compare)


def build_trajectory_exports(gui: viser.GuiApi) -> TrajectoryExports:
    """The tab's two CSV buttons (call inside the Export folder)."""
    return TrajectoryExports(
        trajectories_csv=gui.add_button(
            "Joint trajectories CSV", icon=viser.Icon.DOWNLOAD, hint="t, θᵢ, θ̇ᵢ, p and its two parts (shown solutions)"
        ),
        stroboscope_csv=gui.add_button(
            "Stroboscope CSV", icon=viser.Icon.DOWNLOAD, hint="the joints' (x, y) at each instant of the Fig. 7 plot"
        ),
    )


# The data: the engine's trajectories with their cost rate. -----------------------------------


_cache: list[tuple[Found, Problem, figures.JointTrajectory]] = []
_cache_lock = threading.Lock()


def joint_trajectory(problem: Problem, found: Found) -> figures.JointTrajectory:
    """A solution's trajectory with θ̇ and the cost rate, as the figures draw it.

    θ̇ is the one the engine kept from the integration (``found.theta_dot``), or, for a
    solution without it, integrated again on the same samples. Cached per (solution,
    problem) object, so a redraw on a selection change costs no integration.
    """
    with _cache_lock:
        for f, p, traj in _cache:
            if f is found and p is problem:
                return traj
    theta_dot = getattr(found, "theta_dot", None)
    if theta_dot is None:
        _, _, theta_dot, _ = trajectory(problem, found.solution.mu, samples=len(found.t))
    motion, potential = cost_rate(problem, found.theta, theta_dot)
    traj = figures.JointTrajectory(
        label=found.label,
        homotopy_class=found.solution.homotopy_class.value,
        t=found.t,
        theta=found.theta,
        theta_dot=theta_dot,
        p_motion=motion,
        p_potential=potential,
        mu=float(found.solution.mu[0]),
        r=float(found.solution.r),
        mu_vector=tuple(float(v) for v in found.solution.mu),
    )
    with _cache_lock:
        _cache.append((found, problem, traj))
        del _cache[:-CACHE_SIZE]
    return traj


def shown(state: State, *, with_compare: bool = True) -> list[figures.JointTrajectory]:
    """The selected solution's trajectory, then the compared one's (if any, and different); [] if none is selected."""
    problem = state.problem
    sel = state.solution(state.selected)
    if problem is None or sel is None or sel.theta.shape[1] != problem.arm.n:
        return []
    out = [joint_trajectory(problem, sel)]
    other = state.solution(state.compare)
    if with_compare and other is not None and other.label != sel.label and other.theta.shape[1] == problem.arm.n:
        out.append(joint_trajectory(problem, other))
    return out


# The renderers (parts of _render.PARTS). ----------------------------------------------------


def _show(part: str, handle: viser.GuiPlotlyHandle, ctx: Context, fig: object) -> bool:
    ctx.figures[part] = fig  # type: ignore[assignment]
    handle.figure = fig  # type: ignore[assignment]
    return True


def _recomputing(state: State) -> bool:
    return state.status.running is not None and state.error is None


def _labels(state: State, *, with_compare: bool = True) -> list[str]:
    """The labels :func:`shown` draws: the selected solution's, then the compared one's if different."""
    out = [] if state.selected is None else [state.selected]
    if with_compare and state.compare is not None and state.compare != state.selected and out:
        out.append(state.compare)
    return out


def _drawn_labels(fig: object) -> list[str] | None:
    meta = getattr(getattr(fig, "layout", None), "meta", None)
    if not isinstance(meta, dict) or not meta.get("valid"):
        return None
    if "solutions" in meta:
        return [str(s["label"]) for s in meta["solutions"]]
    if "poses" in meta:
        return [str(k) for k in meta["poses"]]
    return None


def _deferred(state: State, ctx: Context, part: str, *, with_compare: bool = True) -> bool:
    """Whether to keep the drawn figure until the engine's job ends: it shows the same solutions
    (a dragged disc or a typed R recomputes them under their labels) and a job is running.

    Then the figure is drawn once, from the job's final state (its status says it ended, and a
    :data:`~._render.WAIT` part is retried on the next state), instead of on each of its
    intermediate states, whose renders would hold the render lock while E(μ) and the phase
    portrait wait for it.
    """
    if state.error is not None or state.status.running is None:
        return False
    drawn = _drawn_labels(ctx.figures.get(part))
    return drawn is not None and drawn == _labels(state, with_compare=with_compare) and bool(drawn)


def render_joint_trajectories(state: State, ui: Ui, ctx: Context) -> bool | Wait:
    """θᵢ(t), θ̇ᵢ(t) and p(t) with its parts of the selected and the compared solution (Figs. 3, 5, 6)."""
    from ._render import WAIT

    handle = ui.plots.motion.trajectories
    if state.error is not None:
        fig = figures.invalid_figure(
            TRAJECTORIES_PART, "Joint trajectories", state.error, plain=plain_words(state.error), request=state.request
        )
        return _show(TRAJECTORIES_PART, handle, ctx, fig)
    if _deferred(state, ctx, TRAJECTORIES_PART):
        return WAIT
    trajs = shown(state)
    if not trajs:
        if _recomputing(state):
            return WAIT
        fig = figures.placeholder_figure(TRAJECTORIES_PART, "Joint trajectories", "no solution selected")
        return _show(TRAJECTORIES_PART, handle, ctx, fig)
    assert state.problem is not None
    fig = figures.joint_trajectories_figure(
        trajs[0],
        trajs[1] if len(trajs) > 1 else None,
        problem=state.problem,
        potential=state.problem.cost_spec.potential if state.problem.cost_spec.has_potential else "none",
        request=state.request,
    )
    place_time_marker(fig, ctx.playback.time)
    return _show(TRAJECTORIES_PART, handle, ctx, fig)


# The time marker. ------------------------------------------------------------------------


def marker_time(fig: go.Figure, t: float) -> float:
    """Task time ``t`` wrapped into the figure's period [t₀, t₁] (the x range of its rows), as playback wraps it."""
    t0, t1 = (float(v) for v in fig.layout.xaxis.range)
    return t0 + (float(t) - t0) % (t1 - t0)


def place_time_marker(fig: go.Figure, t: float) -> None:
    """Put the vertical lines of the time marker at task time ``t`` in a joint-trajectories figure.

    Moves the lines already there (or adds them once, one per row, spanning its height)
    and sets ``layout.meta["time"]`` to the marker's t; the traces are not touched.
    """
    x = marker_time(fig, t)
    marks = [s for s in fig.layout.shapes if s.name == MARKER]
    with fig.batch_update():
        if len(marks) == MARKER_ROWS:
            for shape in marks:
                shape.x0 = x
                shape.x1 = x
        else:
            others = tuple(s for s in fig.layout.shapes if s.name != MARKER)
            fig.layout.shapes = others + tuple(_marker_shape(x, row) for row in range(1, MARKER_ROWS + 1))
        fig.layout.meta = {**fig.layout.meta, "time": x}


def _marker_shape(x: float, row: int) -> dict[str, Any]:
    ref = "" if row == 1 else str(row)
    return {
        "type": "line",
        "name": MARKER,
        "xref": f"x{ref}",
        "yref": f"y{ref} domain",
        "x0": x,
        "x1": x,
        "y0": 0.0,
        "y1": 1.0,
        "line": MARKER_LINE,
        "layer": "above",
    }


def move_time_marker(session: Session) -> bool:
    """Move the shown joint-trajectories figure's time marker to the playback's t and resend the figure.

    False (nothing sent) when the figure has no marker (no solution shown) or it is
    already at that t. Called through the session's throttle on every playback frame
    and t-slider change.
    """
    with session._render_lock:
        fig = session.ctx.figures.get(TRAJECTORIES_PART)
        meta = fig.layout.meta if fig is not None else None
        if not isinstance(meta, dict) or meta.get("time") is None:
            return False
        if marker_time(fig, session.playback.time) == meta["time"]:
            return False
        place_time_marker(fig, session.playback.time)
        session.ui.plots.motion.trajectories.figure = fig
        return True


def render_stroboscope(state: State, ui: Ui, ctx: Context) -> bool | Wait:
    """The arm at :data:`~._scene.GHOSTS` instants over one period, the tip path, the base (Fig. 7)."""
    from ._render import WAIT

    tab = ui.plots.motion
    if state.error is not None:
        fig = figures.invalid_figure(
            STROBOSCOPE_PART, "Motion of the arm (Fig. 7)", state.error, plain=plain_words(state.error), request=state.request
        )
        return _show(STROBOSCOPE_PART, tab.stroboscope, ctx, fig)
    if _deferred(state, ctx, STROBOSCOPE_PART, with_compare=bool(tab.strobe_compare.value)):
        return WAIT
    trajs = shown(state, with_compare=bool(tab.strobe_compare.value))
    if not trajs:
        if _recomputing(state):
            return WAIT
        fig = figures.placeholder_figure(STROBOSCOPE_PART, "Motion of the arm (Fig. 7)", "no solution selected")
        return _show(STROBOSCOPE_PART, tab.stroboscope, ctx, fig)
    assert state.problem is not None
    fig = figures.stroboscope_figure(
        state.problem.arm.lengths,
        trajs[0],
        trajs[1] if len(trajs) > 1 else None,
        poses=GHOSTS,
        problem=state.problem,
        request=state.request,
    )
    return _show(STROBOSCOPE_PART, tab.stroboscope, ctx, fig)


# The exports. ---------------------------------------------------------------------------


def joint_trajectories_csv(trajs: Sequence[figures.JointTrajectory]) -> str:
    """One row per sample: ``label,homotopy_class,mu_f,t,theta1..n,theta_dot1..n,p,p_motion,p_potential``.

    The same columns after ``mu_f`` as ``redundancy-lab solve --trajectory-csv``; the
    label is a quoted text cell (a formula-like start neutralised). With 4 links μ_f has
    two components: ``mu_f,mu_f2`` (as in the Export folder's trajectories CSV).
    """
    n = trajs[0].theta.shape[1] if trajs else 3
    mus = ("mu_f", *(f"mu_f{k}" for k in range(2, n - 1)))
    header = (
        "label",
        "homotopy_class",
        *mus,
        "t",
        *(f"theta{i + 1}" for i in range(n)),
        *(f"theta_dot{i + 1}" for i in range(n)),
        "p",
        "p_motion",
        "p_potential",
    )
    lines = [",".join(csv_text(h) for h in header)]
    for tr in trajs:
        mu = tr.mu_vector if len(tr.mu_vector) == len(mus) else (tr.mu, *([math.nan] * (len(mus) - 1)))
        head = (csv_text(tr.label), "" if tr.homotopy_class is None else str(int(tr.homotopy_class)), *map(_number, mu))
        p = tr.p
        for i in range(len(tr.t)):
            cells = (
                _number(tr.t[i]),
                *(_number(v) for v in tr.theta[i]),
                *(_number(v) for v in tr.theta_dot[i]),
                _number(p[i]),
                _number(tr.p_motion[i]),
                _number(tr.p_potential[i]),
            )
            lines.append(",".join((*head, *cells)))
    return "\n".join(lines) + "\n"


def stroboscope_csv(lengths: Sequence[float] | FloatArray, trajs: Sequence[figures.JointTrajectory], poses: int) -> str:
    """One row per drawn pose: ``label,homotopy_class,pose,t,joint1_x,joint1_y,…,jointn_x,jointn_y,tip_x,tip_y``.

    joint1 is the base (0, 0), joint i+1 the end of link i, the tip the end of link n:
    the polyline the stroboscopic plot draws at each instant.
    """
    n = len(lengths)
    coords = [*(f"joint{i + 1}" for i in range(n)), "tip"]
    header = ("label", "homotopy_class", "pose", "t", *(f"{c}_{xy}" for c in coords for xy in "xy"))
    lines = [",".join(csv_text(h) for h in header)]
    for tr in trajs:
        pts = figures.arm_points(lengths, tr.theta)
        klass = "" if tr.homotopy_class is None else str(int(tr.homotopy_class))
        for k, i in enumerate(figures.strobe_indices(len(tr.t), poses)):
            cells = (csv_text(tr.label), klass, str(k), _number(tr.t[i]), *(_number(v) for v in pts[i].ravel()))
            lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def _stem(trajs: Sequence[figures.JointTrajectory]) -> str:
    """The solutions' labels for a file name (anything but letters, digits, ``_`` and ``-`` becomes ``_``)."""
    return "_vs_".join(_SAFE.sub("_", t.label).strip("_")[:32] or "solution" for t in trajs)


def trajectories_filename(state: State) -> str:
    """``joint_trajectories_S1.csv``, ``joint_trajectories_S1_vs_S2.csv`` (``joint_trajectories.csv`` with nothing shown)."""
    trajs = shown(state)
    return f"joint_trajectories_{_stem(trajs)}.csv" if trajs else "joint_trajectories.csv"


def trajectories_bytes(state: State) -> bytes:
    """The joint-trajectories CSV of the solutions shown (:class:`NothingToExport` without a selection)."""
    trajs = shown(state)
    if not trajs:
        raise NothingToExport("no solution is selected (Solutions → show)")
    return joint_trajectories_csv(trajs).encode()


def stroboscope_filename(state: State, *, with_compare: bool) -> str:
    """``stroboscope_S1.csv``, ``stroboscope_S1_vs_S2.csv`` (``stroboscope.csv`` with nothing shown)."""
    trajs = shown(state, with_compare=with_compare)
    return f"stroboscope_{_stem(trajs)}.csv" if trajs else "stroboscope.csv"


def stroboscope_bytes(state: State, *, with_compare: bool) -> bytes:
    """The stroboscope's poses as drawn, as CSV (:class:`NothingToExport` without a selection)."""
    trajs = shown(state, with_compare=with_compare)
    if not trajs or state.problem is None:
        raise NothingToExport("no solution is selected (Solutions → show)")
    return stroboscope_csv(state.problem.arm.lengths, trajs, GHOSTS).encode()


def wire_trajectories(session: Session) -> None:
    """Connect the tab's checkbox and its Export buttons to a session."""
    tab = session.ui.plots.motion
    buttons = session.ui.export.motion
    tab.strobe_compare.on_update(lambda event: session._later(STROBOSCOPE_PART))

    @buttons.trajectories_csv.on_click
    def _(event: viser.GuiEvent) -> None:
        state = session.engine.state
        session._download(trajectories_filename(state), lambda: trajectories_bytes(state))

    @buttons.stroboscope_csv.on_click
    def _(event: viser.GuiEvent) -> None:
        state = session.engine.state
        both = bool(tab.strobe_compare.value)
        session._download(stroboscope_filename(state, with_compare=both), lambda: stroboscope_bytes(state, with_compare=both))
