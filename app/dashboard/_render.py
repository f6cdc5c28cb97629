"""Renderers: one per part of a tab, each a function of the newest :class:`State`.

A renderer reads the state (and the few per-tab facts in :class:`Context`) and
writes to the tab's handles; it never submits work. :data:`PARTS` is the one
table "part → the ``State`` fields it depends on → renderer": a tab re-renders
exactly the parts whose fields are among those that changed
(:func:`~._engine.changed_fields`). Every piece of markdown built from data goes
through :func:`~._text.escape_markdown`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
import plotly.graph_objects as go

from redundancy_lab.core import PreviewSweep, cost_unit

from .. import figures
from . import _four_link as four_link
from ._class_text import class_cell, reason_footnotes
from ._controls import NONE, Ui, task_band
from ._discs import shading_of, shading_waits
from ._engine import STATE_FIELDS, State
from ._model import Found, StartMode
from ._playback import Playback, pose_at
from ._scene import GHOSTS, ArmScene, forward
from ._task_choice import critical_radii, path_points
from ._task_chooser import render_workspace
from ._text import DETAIL, folded, hint, plain_words
from ._text import escape_markdown as md
from ._trajectories import render_joint_trajectories, render_stroboscope


@dataclasses.dataclass
class Context:
    """What a tab's renderers need besides the state and the handles."""

    scene: ArmScene
    """The tab's 3D scene."""
    playback: Playback
    """The tab's playback (time, playing)."""
    show_time: Callable[[float], None]
    """Poses the arm(s) at a task time."""
    busy: Callable[[], bool]
    """Whether the engine has work running or waiting."""
    start_mode: StartMode = "theta1"
    """How the controls choose θ(t₀) (``theta1``, ``fiber`` or ``theta0``; the last touched)."""
    mu_range: float | None = None
    """The μ₀ slider's range ±M_m as last set (rounded)."""
    figures: dict[str, go.Figure] = dataclasses.field(default_factory=dict)
    """The last figure drawn of each figure part (for export)."""


class Wait:
    """What a renderer returns to keep showing the last result while the engine recomputes it."""

    def __bool__(self) -> bool:
        return False

    def __repr__(self) -> str:
        return "WAIT"


WAIT = Wait()
"""Nothing new to draw yet: keep what is shown and try again on the next state change."""
Renderer = Callable[[State, Ui, Context], "bool | Wait"]
"""Draws one part: True when it sent something, False when the state has nothing to draw, or :data:`WAIT`."""


def _recomputing(state: State) -> bool:
    """Whether the engine is rebuilding the problem's results (cleared, not yet found again)."""
    return state.status.running is not None and state.error is None


def figure_solution(found: Found) -> figures.Solution:
    """The figure-side view of a solution."""
    sol = found.solution
    return figures.Solution(
        label=found.label,
        mu=float(sol.mu[0]),
        E=sol.E,
        r=sol.r,
        homotopy_class=sol.homotopy_class.value,
        theta=found.theta,
        converged=found.result.converged,
        t=found.t,
    )


def describe(found: Found) -> str:
    """One line for the solution dropdowns (plain text: dropdowns do not render markdown)."""
    sol = found.solution
    if len(sol.mu) > 1:  # 4 links: no class, μ_f has two components
        return f"{found.label}: μ_f={four_link.mu_text(found)}, r={sol.r:.5g}"
    return f"{found.label}: {figures.class_label(sol.homotopy_class.value)}, μ_f={sol.mu[0]:.6g}, r={sol.r:.5g}"


def label_of(entry: str) -> str | None:
    """The solution label of a dropdown entry made by :func:`describe` (``None`` for 'none')."""
    return None if entry == NONE else entry.split(":", 1)[0]


def ordered(solutions: Iterable[Found]) -> list[Found]:
    """Solutions by class (unknown last), then by cost r: the order of the table and the dropdowns."""
    sols = tuple(solutions)
    if any(len(f.solution.mu) > 1 for f in sols):  # 4 links: no classes, ranked by r
        return four_link.ranked(sols)

    def key(f: Found) -> tuple[bool, int, float, str]:
        value = f.solution.homotopy_class.value
        return value is None, value or 0, f.solution.r, f.label

    return sorted(sols, key=key)


def _solutions(state: State) -> list[figures.Solution]:
    return [figure_solution(f) for f in state.solutions]


def _put(handle: Any, attr: str, value: Any) -> None:
    """Assign a handle's property only when it differs (every assignment is a message to the page)."""
    if getattr(handle, attr) != value:
        setattr(handle, attr, value)


def _set_figure(part: str, ui: Ui, ctx: Context, fig: go.Figure) -> bool:
    ctx.figures[part] = fig
    ui.plots.handle(part).figure = fig
    return True


def render_status(state: State, ui: Ui, ctx: Context) -> bool:
    """The status line and the progress bar."""
    st = state.status
    h = ui.header
    if st.running:
        pct = "" if st.progress is None else f" ({100 * st.progress:.0f}%)"
        last = f"  \n<small>last: {md(st.last)}</small>" if st.last and not st.compiling else ""
        _put(h.status, "content", f"**Status:** ▸ {md(st.running)}{pct}{last}")
        _put(h.progress, "visible", st.progress is not None)
        if st.progress is not None:
            _put(h.progress, "value", 100.0 * st.progress)
    else:
        _put(h.status, "content", f"**Status:** ✓ idle · last: {md(st.last) if st.last else '—'}")
        _put(h.progress, "visible", False)
    return True


def messages_markdown(state: State) -> str:
    """The message area: why the inputs are invalid, notes, the last job's messages."""
    parts: list[str] = []
    if state.error:
        keep = "  \n*The 3D view keeps the last valid arm (grey).*" if state.shown else ""
        parts.append(folded(f"**⚠ Invalid input — no result.** {md(plain_words(state.error))}{keep}", state.error))
    parts.extend(f"ℹ {md(n)}" for n in state.notes)
    for m in state.messages:
        plain, sep, detail = m.partition(DETAIL)
        parts.append(folded(f"• {md(plain)}", detail) if sep else f"• {md(m)}")
    return "\n\n".join(parts)


def show_message(ui: Ui, text: str) -> None:
    """Put ready-made markdown in the message area (hidden when empty)."""
    _put(ui.header.message, "content", text)
    _put(ui.header.message, "visible", bool(text))


def render_messages(state: State, ui: Ui, ctx: Context) -> bool:
    """The message area."""
    show_message(ui, messages_markdown(state))
    return True


def render_problem(state: State, ui: Ui, ctx: Context) -> bool:
    """The circle and the arm at θ(t₀) in 3D, the θ(t₀) line, the start sliders, μ₀'s range."""
    inputs = state.inputs
    shown = state.shown
    path = path_points(inputs)
    if path is not None:
        ctx.scene.set_path(path, valid=state.error is None)
    if shown is not None:
        ctx.scene.set_workspace(*shown.arm.reach)
        ctx.scene.set_critical(critical_radii(shown.arm.lengths))
        render_workspace(ui.task.chooser, state, ctx.figures)
        sel = state.solution(state.selected)
        color = figures.class_rgb(sel.solution.homotopy_class.value if sel else 0)
        ctx.scene.set_arm(shown.arm.lengths, color, dim=state.error is not None)
        if not ctx.playback.playing or state.problem is None:
            ctx.scene.pose(shown.theta0)
    ctx.scene.set_message(None if state.error is None else "invalid input: last valid arm shown")
    band = task_band(inputs) if state.error is None else None
    if band is not None:  # a drag of R or C cannot leave the workspace
        for handle, (lo, hi) in ((ui.task.radius, band[0]), (ui.task.center, band[1])):
            _put(handle, "min", lo)
            _put(handle, "max", hi)
    problem = state.problem
    start = ui.start
    if problem is None:
        _put(start.theta0, "content", f"θ(t₀): **invalid** — {md(state.error)}")
        return True
    th = ", ".join(f"{v:.4f}" for v in problem.theta0)
    s = "—" if state.fiber_s is None else f"{state.fiber_s:.4f}"
    z = ", ".join(f"{v:.3f}" for v in problem.Z[:, 0])
    if problem.Z.shape[1] > 1:  # 4 links: two null-space directions, shown column by column
        z = "; ".join(", ".join(f"{v:.3f}" for v in col) for col in problem.Z.T)
    _put(
        start.theta0,
        "content",
        f"θ(t₀) = ({th}) rad  \n{hint('s')} = {s} · {hint('M_m')} = {problem.manipulability:.4g} · {hint('Z')} = ({z})",
    )
    if problem.arm.n == 3:  # the typed θ(t₀) box holds 3 angles (4 links: θ₁, θ₂ set the start)
        _put(start.typed, "value", tuple(round(float(v), 4) for v in problem.theta0))
    if state.fiber_s is not None:
        _put(start.fiber_s, "value", round(state.fiber_s, 3))
    if ctx.start_mode != "theta1":
        _put(start.theta1, "value", round(float(problem.theta0[0]), 4))
        _put(start.elbow, "value", "up" if problem.theta0[-1] < 0 else "down")
    mm = round(problem.manipulability, 2)
    if mm != ctx.mu_range:
        ctx.mu_range = mm
        mu0 = ui.search.mu0
        mu0.min = -mm
        mu0.max = mm
        if abs(mu0.value) > mm:
            _put(mu0, "value", float(np.clip(mu0.value, -mm, mm)))
        mu0_2 = ui.links.mu0_2  # μ₀'s second component (4 links) spans the same box
        mu0_2.min, mu0_2.max = -mm, mm
        if abs(mu0_2.value) > mm:
            _put(mu0_2, "value", float(np.clip(mu0_2.value, -mm, mm)))
    return True


def render_sweep(state: State, ui: Ui, ctx: Context) -> bool:
    """E(μ) and r(μ) (Fig. 2) with the solutions, the last search and the catalog's traps."""
    if state.error is not None:
        return _set_figure(
            "sweep",
            ui,
            ctx,
            figures.invalid_figure("sweep", "E(μ) and r(μ)", state.error, plain=plain_words(state.error), request=state.request),
        )
    if state.problem is not None and state.problem.arm.n >= 4:  # E over the μ-plane (heat map)
        fig = four_link.plane_figure(state)
        return False if fig is None else _set_figure("sweep", ui, ctx, fig)
    if state.sweep is None or state.problem is None:
        return False
    mu0 = state.search_params.mu0 if state.last_search is not None else None
    mu_f = None if state.last_search is None else float(state.last_search.mu_f[0])
    traps = () if state.catalog is None else tuple((t.mu, t.E) for t in state.catalog.traps)
    fig = figures.sweep_figure(
        state.sweep,
        state.problem,
        mu0=mu0,
        solutions=_solutions(state),
        selected=state.selected,
        search_mu_f=mu_f,
        traps=traps,
        request=state.request,
        preview=isinstance(state.sweep, PreviewSweep),
    )
    return _set_figure("sweep", ui, ctx, fig)


def render_phase(state: State, ui: Ui, ctx: Context) -> bool:
    """The θ₃–θ₂ phase portrait (Fig. 4) with the fibers, the solutions and the playback point."""
    if state.error is not None:
        fig = figures.invalid_figure(
            "phase", "θ₃–θ₂ phase portrait", state.error, plain=plain_words(state.error), request=state.request
        )
        return _set_figure("phase", ui, ctx, fig)
    if state.problem is not None and state.problem.arm.n >= 4:
        return _render_loops(state, ui, ctx)
    if state.problem is None or state.sweep is None:
        return False  # the fibers come with the sweep
    if shading_waits(state):
        return WAIT  # a new obstacle map after the followed solutions (see _discs.shading_waits)
    at = None
    other_at = None
    t = None
    sel = state.solution(state.selected)
    if sel is not None:
        t = ctx.playback.time
        th = pose_at(sel.t, sel.theta, t)
        at = (float(th[2]), float(th[1]))
        other = state.solution(state.compare)
        if other is not None and other.label != sel.label:
            th = pose_at(other.t, other.theta, t)
            other_at = (float(th[2]), float(th[1]))
    fig = figures.phase_figure(
        state.problem,
        state.fibers,
        solutions=_solutions(state),
        selected=state.selected,
        compare=state.compare,
        point=at,
        compare_point=other_at,
        time=t,
        note=None if state.fibers else "no fiber curves: the fibers of this task are not simple closed curves",
        request=state.request,
        shading=shading_of(state.problem, state.inputs),
    )
    return _set_figure("phase", ui, ctx, fig)


def _render_loops(state: State, ui: Ui, ctx: Context) -> bool:
    """The joint loops of a 4-link arm (θ₃–θ₂ and θ₄–θ₃) with the playback point."""
    assert state.problem is not None
    at = other_at = t = None
    sel = state.solution(state.selected)
    if sel is not None:
        t = ctx.playback.time
        at = [float(v) for v in pose_at(sel.t, sel.theta, t)]
        other = state.solution(state.compare)
        if other is not None and other.label != sel.label:
            other_at = [float(v) for v in pose_at(other.t, other.theta, t)]
    fig = figures.joint_loops_figure(
        state.problem,
        _solutions(state),
        selected=state.selected,
        compare=state.compare,
        point=at,
        compare_point=other_at,
        time=t,
        request=state.request,
    )
    return _set_figure("phase", ui, ctx, fig)


def render_winding(state: State, ui: Ui, ctx: Context) -> bool:
    """The winding count (angle around the stretched configuration over t), when its checkbox is on."""
    if not ui.plots.winding_show.value:
        return False
    if state.error is not None:
        fig = figures.invalid_figure(
            "winding", "Winding count", state.error, plain=plain_words(state.error), request=state.request
        )
        return _set_figure("winding", ui, ctx, fig)
    if state.problem is None or not state.solutions or state.problem.arm.n >= 4:  # no classes for 4 links
        return False
    t = ctx.playback.time if state.selected is not None else None
    fig = figures.winding_figure(
        state.problem, _solutions(state), selected=state.selected, compare=state.compare, time=t, request=state.request
    )
    return _set_figure("winding", ui, ctx, fig)


def render_result(state: State, ui: Ui, ctx: Context) -> bool | Wait:
    """The last search's result line (status, μ_f, E, r, class of what it found)."""
    result = ui.search.result
    res = state.last_search
    if state.error is not None:
        _put(result, "content", "**no result** (invalid input)")
        return True
    if res is None or state.problem is None:
        if _recomputing(state):
            return WAIT  # keep the last result until the search is run again
        _put(result, "content", "no search yet")
        return True
    sol = res.shot.solution
    found = state.solution(state.last_search_label)
    hc = found.solution.homotopy_class if found else None
    klass = figures.class_label(hc.value) if hc else "—"
    reason = f" ({md(hc.reason)})" if hc and hc.reason else ""
    unit = cost_unit(state.problem.cost)
    arrow = f" → {md(found.label)}" if found else ""
    text = (
        f"**{md(res.status)}** after {res.iterations} iterations ({res.shots} shots){arrow}  \n"
        f"μ_f = **{', '.join(f'{float(v):.6g}' for v in res.mu_f)}** · E = {sol.E:.3g} rad · r = {sol.r:.5g} {unit}  \n"
        f"{klass}{reason} · {hint('‖θ̇(t₁) − θ̇(t₀)‖')} = {sol.velocity_mismatch:.3g} rad/s"
    )
    if not res.converged:
        text = folded(
            f"{text}  \n*The search did not close the loop from this μ₀. Try another μ₀ (E(μ) shows where E dips "
            "to 0) or the method newton.*",
            res.message,
        )
    _put(result, "content", text)
    return True


def render_history(state: State, ui: Ui, ctx: Context) -> bool:
    """The last search's history figure."""
    res = state.last_search
    if state.error is not None:
        fig = figures.invalid_figure(
            "history", "Search history", state.error, plain=plain_words(state.error), request=state.request
        )
        return _set_figure("history", ui, ctx, fig)
    if res is None or state.problem is None:
        return False
    p = state.search_params
    fig = figures.history_figure(res, state.problem, mu0=p.mu0, sigma=p.sigma, method=p.method, tol=p.tol, request=state.request)
    return _set_figure("history", ui, ctx, fig)


def solutions_markdown(state: State) -> str:
    """The Solutions table (labels escaped: they may come from a loaded file)."""
    if not state.solutions:
        return "none yet" if state.error is None else "none (invalid input)"
    unit = cost_unit(state.problem.cost) if state.problem else ""
    if any(len(f.solution.mu) > 1 for f in state.solutions):  # 4 links: ranked by r
        return four_link.solutions_markdown(state, unit, hint)
    rows = [f"| | class | μ_f | r | E | {hint('‖Δθ̇‖')} |", "|---|---|---|---|---|---|"]
    for f in ordered(state.solutions):
        sol = f.solution
        mark = "▶" if f.label == state.selected else ""
        color = figures.class_color(sol.homotopy_class.value)
        klass = class_cell(sol.homotopy_class.value, sol.homotopy_class.reason)
        rows.append(
            f"| {mark}<span style='color:{color}'>■</span> {md(f.label)} | {klass} | {sol.mu[0]:.5g} | {sol.r:.4g} | "
            f"{sol.E:.1e} | {sol.velocity_mismatch:.1e} |"
        )
    notes = reason_footnotes(
        f.solution.homotopy_class.reason for f in ordered(state.solutions) if f.solution.homotopy_class.value is None
    )
    notes = f"\n\n{notes}" if notes else ""
    return "\n".join(rows) + f"\n\nr in {unit}; ‖Δθ̇‖ = ‖θ̇(t₁) − θ̇(t₀)‖ [rad/s]{notes}"


def render_solutions(state: State, ui: Ui, ctx: Context) -> bool | Wait:
    """The show / compare dropdowns and the Solutions table."""
    c = ui.solutions
    if not state.solutions and _recomputing(state):
        return WAIT  # keep the list until the solutions are followed to the new problem
    sols = ordered(state.solutions)
    entries = [describe(f) for f in sols]
    options = (NONE, *entries)
    _put(c.selected, "options", options)
    _put(c.compare, "options", options)
    _put(c.selected, "value", next((e for f, e in zip(sols, entries, strict=True) if f.label == state.selected), NONE))
    _put(c.compare, "value", next((e for f, e in zip(sols, entries, strict=True) if f.label == state.compare), NONE))
    _put(c.table, "content", solutions_markdown(state))
    return True


def render_motion(state: State, ui: Ui, ctx: Context) -> bool | Wait:
    """Trace, ghosts, the compare arm and the current pose of the selected solution."""
    scene = ctx.scene
    sel = state.solution(state.selected)
    problem = state.problem
    if sel is None or problem is None:
        if _recomputing(state):
            return WAIT  # keep the last motion until the solutions are followed to the new problem
        scene.set_trace(None, (0, 0, 0))
        scene.set_ghosts(None, (0, 0, 0))
        scene.set_compare(None)
        return True
    color = figures.class_rgb(sel.solution.homotopy_class.value)
    lengths = problem.arm.lengths
    scene.set_arm(lengths, color)
    joints = forward(lengths, sel.theta)
    scene.set_trace(joints if ui.playback.trace.value else None, color)
    if ui.playback.ghosts.value:
        idx = np.linspace(0, len(sel.t) - 1, GHOSTS + 1)[:-1].round().astype(int)
        scene.set_ghosts(joints[idx], color)
    else:
        scene.set_ghosts(None, color)
    other = state.solution(state.compare)
    if other is not None and other.label != sel.label:
        scene.set_compare(lengths, figures.class_rgb(other.solution.homotopy_class.value))
    else:
        scene.set_compare(None)
    ctx.show_time(ctx.playback.time)
    return True


def render_lifting(state: State, ui: Ui, ctx: Context) -> bool:
    """The classes followed around the start fiber, with the minima of r(s) of every optimised class."""
    if not state.lifting or state.problem is None:
        return False
    curves = [
        figures.ClassCurve(
            homotopy_class=c.homotopy_class, s=c.s, mu=c.mu_f, r=c.r, velocity_mismatch=c.velocity_mismatch, folds=c.folds
        )
        for c in state.lifting
    ]
    minima: list[figures.Minimum] = []
    for opt in state.optima:
        for m in opt.minima:
            p = m.point
            best = abs(p.s - opt.optimum.point.s) < 1e-9
            minima.append(figures.Minimum(opt.homotopy_class.value, p.s, p.solution.r, p.solution.velocity_mismatch, best))
    fig = figures.lifting_figure(curves, state.problem, s_now=state.fiber_s, minima=minima, request=state.request)
    return _set_figure("lifting", ui, ctx, fig)


def optimum_markdown(state: State) -> str:
    """What the last optimisation of the start found (empty when none ran for this task)."""
    opt = state.optimum
    if opt is None or state.problem is None:
        return ""
    p = opt.optimum.point
    star, given = p.solution, opt.given.solution
    unit = cost_unit(state.problem.cost)
    th = ", ".join(f"{v:.4f}" for v in star.theta0)
    gain = 100.0 * (1.0 - star.r / given.r) if given.r else 0.0
    here = state.fiber_s is not None and abs(float(np.angle(np.exp(1j * (state.fiber_s - p.s))))) < 2e-3
    where = "**You are at the optimal start.**" if here else "Press *Go to the optimal start* to move θ(t₀) there."
    return (
        f"**Optimal start of {figures.class_label(opt.homotopy_class.value)}** (r minimised over the start fiber)  \n"
        f"θ₀* = ({th}) rad · s* = {p.s:.4f}  \n"
        f"r* = **{star.r:.6g}** {unit} ({gain:.2f}% below {given.r:.6g} at the given start)  \n"
        f"{hint('‖θ̇(t₁) − θ̇(t₀)‖')} = {star.velocity_mismatch:.1e} rad/s there (vs {given.velocity_mismatch:.1e}): "
        f"θ̇ repeats too, so the motion is periodic from cycle to cycle  \n{where}"
    )


def render_optimum(state: State, ui: Ui, ctx: Context) -> bool:
    """The optimisation's result and the 'go there' button."""
    text = optimum_markdown(state)
    _put(ui.solutions.optimum, "content", text)
    _put(ui.solutions.optimum, "visible", bool(text))
    _put(ui.solutions.go_optimum, "visible", bool(text))
    return True


def render_local(state: State, ui: Ui, ctx: Context) -> bool:
    """The local scheme's drift beside the global solution's."""
    if state.local is None or state.problem is None:
        return False
    run = state.local
    k = [c.k for c in run.local.cycles]
    fig = figures.local_figure(k, run.local.drift, run.global_.drift, state.problem, gradient=run.local.gradient)
    return _set_figure("local", ui, ctx, fig)


@dataclasses.dataclass(frozen=True)
class Part:
    """One part of a tab: what it depends on, how it is drawn, how often at most."""

    fields: frozenset[str]
    """The :class:`State` fields it depends on."""
    render: Renderer
    """Draws it from the newest state."""
    interval_s: float
    """Smallest interval between two sends (the last result is always sent)."""


def _part(fields: str, render: Renderer, interval_s: float) -> Part:
    return Part(frozenset(fields.split()), render, interval_s)


PARTS: dict[str, Part] = {
    "status": _part("status", render_status, 0.2),
    "messages": _part("messages error notes shown", render_messages, 0.2),
    "problem": _part("request inputs problem error shown fiber_s", render_problem, 0.1),
    "sweep": _part(
        "request problem error sweep search_params last_search solutions selected catalog plane catalog_nd", render_sweep, 0.1
    ),
    "phase": _part("request problem error sweep fibers solutions selected compare", render_phase, 0.3),
    "winding": _part("request problem error solutions selected compare", render_winding, 0.3),
    "result": _part("problem error last_search last_search_label solutions", render_result, 0.25),
    "history": _part("request problem error search_params last_search", render_history, 0.5),
    "solutions": _part("problem error solutions selected compare", render_solutions, 0.25),
    "motion": _part("problem solutions selected compare", render_motion, 0.5),
    "lifting": _part("problem lifting fiber_s optima", render_lifting, 0.5),
    "optimum": _part("problem optimum fiber_s", render_optimum, 0.25),
    "local": _part("problem local", render_local, 0.5),
    "joint_trajectories": _part("request problem error solutions selected compare", render_joint_trajectories, 0.3),
    "stroboscope": _part("request problem error solutions selected compare", render_stroboscope, 0.3),
}
"""Part → the ``State`` fields it depends on → renderer (drawn in this order).

A part whose renderer answered :data:`WAIT` is tried again on the next state change
(each job ends by changing ``status``), so what it keeps showing is never left stale."""
FIGURE_PARTS = ("sweep", "phase", "winding", "history", "lifting", "local", "joint_trajectories", "stroboscope")
"""Parts drawn as a plotly figure (exportable as HTML)."""

_unknown = {f for p in PARTS.values() for f in p.fields} - set(STATE_FIELDS)
assert not _unknown, f"PARTS names fields State does not have: {_unknown}"


def parts_for(changed: Iterable[str]) -> list[str]:
    """The parts to re-render when the ``State`` fields ``changed`` changed (in :data:`PARTS` order)."""
    fields = frozenset(changed)
    return [name for name, part in PARTS.items() if part.fields & fields]
