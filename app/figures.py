"""Plotly figures of redundancy-lab: pure functions from core results to figures.

Every builder returns a :class:`plotly.graph_objects.Figure` with axis titles and
units, a legend and a title that states the inputs. None of them imports viser: the
dashboard shows them with ``add_plotly`` and exports them as standalone HTML.

Homotopy classes have one colour each (:func:`class_color`), the same in every
figure and in the dashboard's 3D scene. ``layout.meta`` carries a small dict that
names the figure and its inputs (tests and the benchmark read it in the page).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go
from numpy.typing import NDArray
from plotly.subplots import make_subplots

from core import Problem, SearchResult, Sweep

FloatArray = NDArray[np.float64]

CLASS_COLORS: dict[int, str] = {
    0: "#1f77b4",
    1: "#d62728",
    -1: "#2ca02c",
    2: "#ff7f0e",
    -2: "#9467bd",
    3: "#8c564b",
    -3: "#e377c2",
}
"""Colour of each homotopy class (by winding number); others cycle through these."""
UNKNOWN_CLASS_COLOR = "#6b6b6b"
"""Colour of a solution whose class could not be computed."""
FIBER_COLORS = ("#9aa0a6", "#c2a05a")
"""Fiber curves at t₀ and at t₁/2."""
INVALID_COLOR = "#c0392b"
"""Text colour of the 'invalid input' notice."""
FONT = {"size": 11}
"""Base font: readable in a 440-pixel panel."""
MARGIN = {"l": 58, "r": 14, "t": 66, "b": 44}
"""Plot margins (room for a two-line title and the axis titles)."""


@dataclasses.dataclass(frozen=True)
class Solution:
    """A solution as the figures draw it (built by the dashboard from a core result)."""

    label: str
    """Short name shown in legends, e.g. ``"S1"``."""
    mu: float
    """μ_f (the first component for n > 3)."""
    E: float
    """Σᵢ |θᵢ(t₁) − θᵢ(t₀)| at μ_f."""
    r: float
    """Cost r = ∫p dt at μ_f."""
    homotopy_class: int | None
    """Winding number of the joint loop, ``None`` where it could not be computed."""
    theta: FloatArray | None = None
    """θ(t) over one period, shape (T, n), for the phase portrait."""
    converged: bool = True
    """Whether the search closed the cycle (an unconverged one is drawn hollow)."""


def class_color(value: int | None) -> str:
    """The colour of a homotopy class (hex), grey for an unknown class."""
    if value is None:
        return UNKNOWN_CLASS_COLOR
    if value in CLASS_COLORS:
        return CLASS_COLORS[value]
    palette = list(CLASS_COLORS.values())
    return palette[value % len(palette)]


def class_rgb(value: int | None) -> tuple[int, int, int]:
    """:func:`class_color` as an (r, g, b) tuple of 0–255 ints (for the 3D scene)."""
    h = class_color(value).lstrip("#")
    return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)


def class_label(value: int | None) -> str:
    """'class 0', 'class +1', … or 'class ?'."""
    if value is None:
        return "class ?"
    return f"class {value:+d}" if value else "class 0"


def cost_unit(cost: str) -> str:
    """Unit of r for a cost name (lengths and masses in the arm's units)."""
    return "rad²/s" if cost == "velocity" else "mass·length²/s"


def describe_inputs(problem: Problem) -> str:
    """Short statement of the inputs for titles."""
    lengths = ",".join(f"{v:g}" for v in problem.arm.lengths)
    th = ", ".join(f"{v:.3f}" for v in problem.theta0)
    return f"R={problem.task.radius:g}, C={problem.task.center:g}, l=({lengths}), {problem.cost} cost, θ(t₀)=({th})"


def _meta(kind: str, problem: Problem | None, **extra: Any) -> dict[str, Any]:
    meta: dict[str, Any] = {"kind": kind, "valid": problem is not None}
    if problem is not None:
        meta.update(
            R=problem.task.radius,
            C=problem.task.center,
            cost=problem.cost,
            theta0=[float(v) for v in problem.theta0],
            lengths=[float(v) for v in problem.arm.lengths],
        )
    meta.update(extra)
    return meta


def _layout(fig: go.Figure, title: str, meta: dict[str, Any], *, legend_y: float = -0.2, bottom: int | None = None) -> go.Figure:
    fig.update_layout(
        title={
            "text": title,
            "font": {"size": 12},
            "x": 0.01,
            "xanchor": "left",
            "y": 0.975,
            "yanchor": "top",
            "yref": "container",
        },
        font=FONT,
        margin=MARGIN if bottom is None else {**MARGIN, "b": bottom},
        template="plotly_white",
        legend={"orientation": "h", "x": 0.0, "y": legend_y, "yanchor": "top", "font": {"size": 10}},
        meta=meta,
        hovermode="closest",
    )
    return fig


def sweep_figure(
    sweep: Sweep,
    problem: Problem,
    *,
    mu0: float | None = None,
    solutions: Sequence[Solution] = (),
    selected: str | None = None,
    search_mu_f: float | None = None,
    traps: Sequence[tuple[float, float]] = (),
    request: int | None = None,
) -> go.Figure:
    """E(μ) and r(μ) over [−M_m, M_m] (the paper's Fig. 2), E above and r below.

    r is drawn on its own axis, unscaled (the paper scales it by 0.02 to share E's
    axis). Failed samples are gaps in both curves, and marked with an x at E = 0 whose
    hover text says why the integration failed.

    Args:
        sweep: The sampled μ with E and r.
        problem: The problem swept (for the title and units).
        mu0: The search's initial μ₀, drawn as a dashed vertical line.
        solutions: Found solutions, marked at (μ_f, E) and (μ_f, r) in their class colour.
        selected: Label of the solution drawn larger.
        search_mu_f: μ_f of the last search (stored in ``layout.meta`` only).
        traps: (μ, E) where the paper's iteration gets stuck (Zᵀe = 0, e ≠ 0), from the catalog.
        request: Serial number of the request this answers (stored in ``layout.meta``).
    """
    mu = sweep.mu
    shots = sweep.shots
    E = np.where(shots.ok, shots.E, np.nan)
    r = np.where(shots.ok, shots.r, np.nan)
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.06, row_heights=[0.58, 0.42])
    fig.add_trace(
        go.Scatter(x=mu, y=E, mode="lines", name="E(μ)", line={"color": "#222", "width": 1.4}, connectgaps=False), row=1, col=1
    )
    fig.add_trace(
        go.Scatter(x=mu, y=r, mode="lines", name="r(μ)", line={"color": "#555", "width": 1.2, "dash": "dot"}, connectgaps=False),
        row=2,
        col=1,
    )
    failed = ~shots.ok
    n_failed = int(failed.sum())
    if n_failed:
        reasons = [f or "" for f, bad in zip(shots.failed, failed, strict=True) if bad]
        fig.add_trace(
            go.Scatter(
                x=mu[failed],
                y=np.zeros(n_failed),
                mode="markers",
                name=f"failed shots ({n_failed})",
                marker={"symbol": "x-thin", "size": 6, "color": INVALID_COLOR, "line": {"width": 1, "color": INVALID_COLOR}},
                hovertext=reasons,
                hoverinfo="x+text",
            ),
            row=1,
            col=1,
        )
    if traps:
        fig.add_trace(
            go.Scatter(
                x=[t[0] for t in traps],
                y=[t[1] for t in traps],
                mode="markers",
                name="traps of eq. (22): Zᵀe=0, e≠0",
                marker={"symbol": "triangle-down", "size": 8, "color": "#e67e22", "line": {"color": "#a04000", "width": 1}},
            ),
            row=1,
            col=1,
        )
    for sol in solutions:
        color = class_color(sol.homotopy_class)
        big = sol.label == selected
        marker = {
            "color": color if sol.converged else "white",
            "size": 11 if big else 8,
            "line": {"color": color, "width": 2},
            "symbol": "circle",
        }
        name = f"{sol.label}: μ_f={sol.mu:.5g} ({class_label(sol.homotopy_class)})"
        fig.add_trace(
            go.Scatter(
                x=[sol.mu],
                y=[sol.E],
                mode="markers+text",
                name=name,
                marker=marker,
                text=[sol.label],
                textposition="top center",
                legendgroup=sol.label,
                showlegend=False,
                hovertext=[name],
                hoverinfo="text",
                textfont={"color": color, "size": 10},
            ),
            row=1,
            col=1,
        )
        fig.add_trace(
            go.Scatter(x=[sol.mu], y=[sol.r], mode="markers", name=name, marker=marker, legendgroup=sol.label, showlegend=False),
            row=2,
            col=1,
        )
    for klass in sorted({sol.homotopy_class for sol in solutions}, key=lambda k: (k is None, abs(k or 0), k or 0)):
        fig.add_trace(
            go.Scatter(
                x=[None], y=[None], mode="markers", name=class_label(klass), marker={"color": class_color(klass), "size": 8}
            ),
            row=1,
            col=1,
        )
    if mu0 is not None and math.isfinite(mu0):
        for row in (1, 2):
            fig.add_vline(x=mu0, line={"color": "#888", "dash": "dash", "width": 1}, row=row, col=1)
        fig.add_annotation(
            x=mu0,
            y=1.0,
            yref="y domain",
            text="μ₀",
            showarrow=False,
            yanchor="bottom",
            font={"size": 10, "color": "#666"},
            row=1,
            col=1,
        )
    lo, hi = sweep.mu_range
    fig.update_xaxes(range=[lo, hi], row=1, col=1)
    fig.update_xaxes(title_text="μ (null-space parameter of θ̇(t₀), rad/s)", range=[lo, hi], row=2, col=1)
    fig.update_yaxes(title_text="E [rad]", rangemode="tozero", row=1, col=1)
    fig.update_yaxes(title_text=f"r [{cost_unit(problem.cost)}]", row=2, col=1)
    title = (
        f"E(μ) and r(μ) on [−M_m, M_m], M_m={problem.manipulability:.3g}, {len(mu)} samples"
        f"{f', {n_failed} failed' if n_failed else ''}<br><span style='font-size:10px'>{describe_inputs(problem)}</span>"
    )
    meta = _meta(
        "sweep",
        problem,
        samples=len(mu),
        failed=n_failed,
        request=request,
        mu0=mu0,
        search_mu_f=search_mu_f,
        solutions=[{"label": s.label, "mu": s.mu, "class": s.homotopy_class} for s in solutions],
    )
    return _layout(fig, title, meta, legend_y=-0.2, bottom=72)


def invalid_figure(kind: str, title: str, message: str, *, request: int | None = None) -> go.Figure:
    """Empty axes that say why there is no result (instead of a stale one).

    Args:
        kind: The figure this stands in for (``"sweep"``, ``"phase"``, ``"history"``, …).
        title: What the figure would show.
        message: Why it cannot: the solver's message.
        request: Serial number of the request this answers.
    """
    fig = go.Figure()
    wrapped = "<br>".join(_wrap_text(message, 60))
    fig.add_annotation(
        x=0.5,
        y=0.5,
        xref="paper",
        yref="paper",
        showarrow=False,
        text=f"<b>no result: invalid input</b><br>{wrapped}",
        font={"color": INVALID_COLOR, "size": 12},
        bordercolor=INVALID_COLOR,
        borderwidth=1,
        borderpad=6,
        bgcolor="#fff5f4",
    )
    fig.update_xaxes(visible=False)
    fig.update_yaxes(visible=False)
    meta = {"kind": kind, "valid": False, "message": message, "request": request}
    return _layout(fig, f"{title}: invalid input", meta)


def placeholder_figure(kind: str, title: str, message: str) -> go.Figure:
    """Empty axes with a neutral note (e.g. 'compiling the solver' or 'no search yet')."""
    fig = go.Figure()
    fig.add_annotation(
        x=0.5, y=0.5, xref="paper", yref="paper", showarrow=False, text=message, font={"color": "#666", "size": 12}
    )
    fig.update_xaxes(visible=False)
    fig.update_yaxes(visible=False)
    return _layout(fig, title, {"kind": kind, "valid": None})


def _wrap_text(text: str, width: int) -> list[str]:
    lines: list[str] = []
    line = ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    if line:
        lines.append(line)
    return lines or [""]


def wrap_angle(a: FloatArray) -> FloatArray:
    """Angles into (−π, π]."""
    out = (np.asarray(a, dtype=float) + math.pi) % (2 * math.pi) - math.pi
    return np.where(out == -math.pi, math.pi, out)


def _broken(x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Wrapped angle curves with NaN inserted where they jump across ±π (so no false lines)."""
    xw, yw = wrap_angle(x), wrap_angle(y)
    jump = (np.abs(np.diff(xw)) > math.pi) | (np.abs(np.diff(yw)) > math.pi)
    if not jump.any():
        return xw, yw
    idx = np.flatnonzero(jump) + 1
    return np.insert(xw, idx, np.nan), np.insert(yw, idx, np.nan)


def phase_figure(
    problem: Problem,
    fibers: Sequence[tuple[str, FloatArray]],
    *,
    solutions: Sequence[Solution] = (),
    selected: str | None = None,
    compare: str | None = None,
    point: tuple[float, float] | None = None,
    time: float | None = None,
    note: str | None = None,
    request: int | None = None,
) -> go.Figure:
    """θ₃–θ₂ phase portrait (the paper's Fig. 4): fibers and the joint loops of the solutions.

    Angles are wrapped into (−π, π]; a loop that winds around the torus is drawn in
    pieces.

    Args:
        problem: The problem (for the title).
        fibers: (name, θ (K, 3)) of the fiber curves to draw, e.g. at t₀ and t₁/2.
        solutions: Solutions with ``theta``; each loop in its class colour.
        selected: Label of the selected solution (drawn thicker, others thinner).
        compare: Label of the solution compared with the selected one (drawn dashed).
        point: (θ₃, θ₂) of the moving point during playback.
        time: t of ``point`` (for its legend entry).
        note: A line under the title (e.g. why fibers are missing).
        request: Serial number of the request this answers.
    """
    fig = go.Figure()
    for (name, theta), color in zip(fibers, FIBER_COLORS * 4, strict=False):
        x, y = _broken(theta[:, 2], theta[:, 1])
        fig.add_trace(go.Scatter(x=x, y=y, mode="lines", name=name, line={"color": color, "width": 2.5}, hoverinfo="name"))
    for sol in solutions:
        if sol.theta is None:
            continue
        color = class_color(sol.homotopy_class)
        focus = sol.label == selected
        x, y = _broken(sol.theta[:, 2], sol.theta[:, 1])
        fig.add_trace(
            go.Scatter(
                x=x,
                y=y,
                mode="lines",
                name=f"{sol.label} ({class_label(sol.homotopy_class)})",
                line={"color": color, "width": 3 if focus else 1.6, "dash": "dash" if sol.label == compare else "solid"},
                opacity=1.0 if focus or sol.label == compare or selected is None else 0.55,
            )
        )
    th0 = wrap_angle(problem.theta0)
    fig.add_trace(
        go.Scatter(
            x=[th0[2]], y=[th0[1]], mode="markers", name="θ(t₀)", marker={"symbol": "diamond", "size": 10, "color": "#111"}
        )
    )
    if point is not None:
        p = wrap_angle(np.asarray(point))
        label = "θ(t)" if time is None else f"θ(t), t={time:.2f}"
        fig.add_trace(
            go.Scatter(
                x=[p[0]],
                y=[p[1]],
                mode="markers",
                name=label,
                marker={"size": 12, "color": "#f1c40f", "line": {"color": "#111", "width": 1.5}},
            )
        )
    ticks = [-math.pi, -math.pi / 2, 0.0, math.pi / 2, math.pi]
    labels = ["−π", "−π/2", "0", "π/2", "π"]
    fig.update_xaxes(title_text="θ₃ [rad]", range=[-math.pi, math.pi], tickvals=ticks, ticktext=labels, zeroline=True)
    fig.update_yaxes(
        title_text="θ₂ [rad]",
        range=[-math.pi, math.pi],
        tickvals=ticks,
        ticktext=labels,
        zeroline=True,
        scaleanchor="x",
        scaleratio=1,
    )
    sub = describe_inputs(problem) if note is None else note
    title = f"θ₃–θ₂ phase portrait (Fig. 4): fibers and joint loops<br><span style='font-size:10px'>{sub}</span>"
    meta = _meta("phase", problem, request=request, point=None if point is None else [float(v) for v in point], time=time)
    return _layout(fig, title, meta, legend_y=-0.14)


def history_figure(
    result: SearchResult, problem: Problem, *, mu0: float, sigma: float, method: str, tol: float, request: int | None = None
) -> go.Figure:
    """H_k (log scale) and σ_k against k: why a search converged or stalled.

    Args:
        result: The search (its ``history`` of accepted iterates).
        problem: The problem searched (for the title).
        mu0: The initial μ₀.
        sigma: The initial σ.
        method: ``"paper"`` or ``"newton"``.
        tol: The tolerance on E.
        request: Serial number of the request this answers.
    """
    k = np.array([h.k for h in result.history])
    H = np.array([h.H for h in result.history])
    s = np.array([h.sigma for h in result.history])
    mus = np.array([float(h.mu[0]) for h in result.history])
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08, row_heights=[0.62, 0.38])
    fig.add_trace(
        go.Scatter(
            x=k,
            y=np.maximum(H, 1e-300),
            mode="lines+markers",
            name="H_k = ½‖e_k‖²",
            marker={"size": 5},
            line={"color": "#1f77b4"},
            hovertext=[f"μ={m:.8g}" for m in mus],
        ),
        row=1,
        col=1,
    )
    fig.add_hline(y=0.5 * tol**2 / problem.arm.n, line={"color": "#2ca02c", "dash": "dot", "width": 1}, row=1, col=1)
    fig.add_annotation(
        x=0.99,
        xref="x domain",
        y=math.log10(0.5 * tol**2 / problem.arm.n),
        text="≈ H at E = tol",
        showarrow=False,
        xanchor="right",
        yanchor="bottom",
        font={"size": 9, "color": "#2ca02c"},
        row=1,
        col=1,
    )
    label = "σ_k (step factor)" if method == "paper" else "backtracking factor"
    fig.add_trace(
        go.Scatter(x=k, y=s, mode="lines+markers", name=label, marker={"size": 5}, line={"color": "#ff7f0e", "shape": "hv"}),
        row=2,
        col=1,
    )
    fig.update_yaxes(title_text="H_k [rad²]", type="log", exponentformat="power", row=1, col=1)
    fig.update_yaxes(title_text="σ_k [1]", rangemode="tozero", row=2, col=1)
    fig.update_xaxes(title_text="iteration k", row=2, col=1)
    status = {"converged": "converged", "stalled": "stalled", "max_iter": "hit max_iter", "failed": "failed"}[result.status]
    title = (
        f"Search ({method}) from μ₀={mu0:.4g}, σ={sigma:g}, tol={tol:g}: {status} after {result.iterations} iterations, "
        f"μ_f={float(result.mu_f[0]):.6g}<br><span style='font-size:10px'>{describe_inputs(problem)}</span>"
    )
    meta = _meta(
        "history", problem, request=request, status=result.status, mu_f=float(result.mu_f[0]), iterations=result.iterations
    )
    return _layout(fig, title, meta, legend_y=-0.14)


@dataclasses.dataclass(frozen=True)
class ClassCurve:
    """One class followed around the start fiber (continuation), for :func:`lifting_figure`."""

    homotopy_class: int | None
    """The class followed."""
    s: FloatArray
    """Fiber coordinate of the start, shape (K,)."""
    mu: FloatArray
    """μ_f at each start (NaN where continuation failed), shape (K,)."""
    r: FloatArray
    """r at each start, shape (K,)."""
    velocity_mismatch: FloatArray | None = None
    """‖θ̇(t₁) − θ̇(t₀)‖ at each start, shape (K,), if known."""


def lifting_figure(
    curves: Sequence[ClassCurve], problem: Problem, *, s_now: float | None = None, request: int | None = None
) -> go.Figure:
    """μ_f(s), r(s) and ‖θ̇(t₁) − θ̇(t₀)‖(s) of each class around the start fiber (lifting / continuation).

    s is wrapped into (−π, π]; a path that goes once round is drawn in pieces.

    Args:
        curves: One per class followed.
        problem: The current problem (its start is marked at ``s_now``).
        s_now: Fiber coordinate of the current start.
        request: Serial number of the request this answers.
    """
    rows = 3 if any(c.velocity_mismatch is not None for c in curves) else 2
    fig = make_subplots(rows=rows, cols=1, shared_xaxes=True, vertical_spacing=0.06)
    for c in curves:
        color = class_color(c.homotopy_class)
        name = class_label(c.homotopy_class)
        x = wrap_angle(c.s)
        cut = np.flatnonzero(np.abs(np.diff(x)) > math.pi) + 1
        x = np.insert(x, cut, np.nan)
        ys = [c.mu, c.r] + ([c.velocity_mismatch] if rows == 3 else [])
        for row, y in enumerate(ys, start=1):
            if y is None:
                continue
            fig.add_trace(
                go.Scatter(
                    x=x,
                    y=np.insert(y, cut, np.nan),
                    mode="lines",
                    name=name,
                    line={"color": color},
                    legendgroup=name,
                    showlegend=row == 1,
                    connectgaps=False,
                ),
                row=row,
                col=1,
            )
    if s_now is not None:
        for row in range(1, rows + 1):
            fig.add_vline(x=s_now, line={"color": "#888", "dash": "dash", "width": 1}, row=row, col=1)
    fig.update_yaxes(title_text="μ_f [rad/s]", row=1, col=1)
    fig.update_yaxes(title_text=f"r [{cost_unit(problem.cost)}]", row=2, col=1)
    if rows == 3:
        fig.update_yaxes(title_text="‖θ̇(t₁)−θ̇(t₀)‖ [rad/s]", type="log", exponentformat="power", row=3, col=1)
    fig.update_xaxes(range=[-math.pi, math.pi])
    fig.update_xaxes(title_text="fiber coordinate s of θ(t₀) [rad]", row=rows, col=1)
    title = (
        "Classes followed once around the start fiber (lifting)"
        f"<br><span style='font-size:10px'>R={problem.task.radius:g}, C={problem.task.center:g}, "
        f"{problem.cost} cost; dashed: the current start</span>"
    )
    return _layout(fig, title, _meta("lifting", problem, request=request), legend_y=-0.12)


def local_figure(
    cycles: Sequence[int], local_drift: Sequence[float], global_drift: Sequence[float], problem: Problem, *, gradient: str
) -> go.Figure:
    """Drift ‖θ(k t₁) − θ(t₀)‖ per cycle of the local scheme (eq. 18) beside the global solution."""
    fig = go.Figure()
    fig.add_trace(
        go.Scatter(
            x=list(cycles),
            y=list(local_drift),
            mode="lines+markers",
            name=f"local, eq. (18), y={gradient}",
            line={"color": "#d62728"},
        )
    )
    fig.add_trace(
        go.Scatter(
            x=list(cycles),
            y=np.maximum(np.asarray(global_drift, dtype=float), 1e-16),
            mode="lines+markers",
            name="global (periodic)",
            line={"color": "#1f77b4"},
        )
    )
    fig.update_yaxes(title_text="drift ‖θ(k t₁) − θ(t₀)‖ [rad]", type="log", exponentformat="power")
    fig.update_xaxes(title_text="cycle k", dtick=1)
    title = f"Local vs global over {len(cycles)} cycles<br><span style='font-size:10px'>{describe_inputs(problem)}</span>"
    return _layout(fig, title, _meta("local", problem), legend_y=-0.2)


def to_html(fig: go.Figure) -> str:
    """A standalone HTML page of ``fig`` (plotly.js inlined: opens offline)."""
    return fig.to_html(include_plotlyjs=True, full_html=True)
