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
import html
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go
from numpy.typing import NDArray

from redundancy_lab.core import Arm, CircleTask, Problem, SearchResult, Sweep, Task, cost_unit, critical_distances, wrap_angle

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
OBSTACLE_SHADE = "rgba(214, 39, 40, 0.28)"
"""Fill of the phase portrait's configurations that hit an obstacle."""
OBSTACLE_TEXT = "rgb(214, 39, 40)"
"""Colour of the obstacle shading's caption mark."""
"""Fiber curves at t₀ and at t₁/2."""
TRAP_COLOR = "#17becf"
"""Colour of the traps of the paper's iteration (no class uses it: classes cycle through :data:`CLASS_COLORS`)."""
PLOT_CONFIG = {"displayModeBar": False, "displaylogo": False}
"""Plotly config of the dashboard's figures: no mode bar over the titles (drag zooms, double-click resets)."""
MAX_LOG_TICKS = 6
"""Largest number of labelled decades on a log axis."""
INVALID_COLOR = "#c0392b"
"""Text colour of the 'invalid input' notice."""
FONT = {"size": 11}
"""Base font: readable in a 440-pixel panel."""
MARGIN = {"l": 58, "r": 14, "t": 66, "b": 44}
"""Plot margins (room for a two-line title and the axis titles)."""
GRID = "#e6e6e6"
"""Colour of grid lines (the look of plotly's 'plotly_white' template, without its cost)."""
VALIDATE = False
"""Whether figures are validated by plotly when built. Off for speed (building a validated
figure costs 30–60 ms, most of the dashboard's reaction time); the tests switch it on."""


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
    t: FloatArray | None = None
    """Times of ``theta``, shape (T,), for the winding count."""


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


def describe_inputs(problem: Problem) -> str:
    """Short statement of the inputs for titles."""
    lengths = ",".join(f"{v:g}" for v in problem.arm.lengths)
    th = ", ".join(f"{v:.3f}" for v in problem.theta0)
    return f"{_task_words(problem.task)}, l=({lengths}), {problem.cost_spec.describe()} cost, θ(t₀)=({th})"


def _task_words(task: Task) -> str:
    """'R=1, C=6' for eq. (24)'s circle, else the task's one-line description."""
    return f"R={task.radius:g}, C={task.center:g}" if isinstance(task, CircleTask) else task.describe()


def _meta(kind: str, problem: Problem | None, **extra: Any) -> dict[str, Any]:
    meta: dict[str, Any] = {"kind": kind, "valid": problem is not None}
    if problem is not None:
        circle = isinstance(problem.task, CircleTask)
        meta.update(
            R=problem.task.radius if circle else None,
            C=problem.task.center if circle else None,
            task=problem.task.spec(),
            cost=problem.cost,
            theta0=[float(v) for v in problem.theta0],
            lengths=[float(v) for v in problem.arm.lengths],
            rho=problem.cost_spec.rho,
            potential=problem.cost_spec.potential,
            obstacles=problem.cost_spec.obstacles.tolist(),
        )
    meta.update(extra)
    return meta


class _Spec:
    """A figure as plain dicts: traces and layout, with rows of subplots sharing one x axis."""

    def __init__(self, rows: Sequence[float] = (1.0,), *, spacing: float = 0.06) -> None:
        self.data: list[dict[str, Any]] = []
        self.shapes: list[dict[str, Any]] = []
        self.annotations: list[dict[str, Any]] = []
        self.layout: dict[str, Any] = {}
        total = float(sum(rows))
        free = 1.0 - spacing * (len(rows) - 1)
        top = 1.0
        for i, h in enumerate(rows, start=1):
            height = free * h / total
            last = i == len(rows)
            self.layout[self.axis("y", i)] = {
                "domain": [max(0.0, top - height), top],
                "gridcolor": GRID,
                "zerolinecolor": "#cccccc",
            }
            self.layout[self.axis("x", i)] = {
                "anchor": f"y{'' if i == 1 else i}",
                "gridcolor": GRID,
                "zerolinecolor": "#cccccc",
                "showticklabels": last,
                **({} if i == 1 else {"matches": "x"}),
            }
            top -= height + spacing

    @staticmethod
    def axis(letter: str, row: int) -> str:
        """Layout key of a row's axis: ``xaxis``, ``yaxis2``, …"""
        return f"{letter}axis{'' if row == 1 else row}"

    def trace(self, row: int = 1, **trace: Any) -> None:
        """Add a scatter trace to ``row``."""
        ref = "" if row == 1 else str(row)
        self.data.append({"type": "scatter", "xaxis": f"x{ref}", "yaxis": f"y{ref}", **trace})

    def vline(self, x: float, row: int = 1, **line: Any) -> None:
        """A vertical line across ``row``."""
        ref = "" if row == 1 else str(row)
        self.shapes.append(
            {"type": "line", "xref": f"x{ref}", "yref": f"y{ref} domain", "x0": x, "x1": x, "y0": 0, "y1": 1, "line": line}
        )

    def hline(self, y: float, row: int = 1, **line: Any) -> None:
        """A horizontal line across ``row``."""
        ref = "" if row == 1 else str(row)
        self.shapes.append(
            {"type": "line", "xref": f"x{ref} domain", "yref": f"y{ref}", "x0": 0, "x1": 1, "y0": y, "y1": y, "line": line}
        )

    def set(self, letter: str, row: int, **props: Any) -> None:
        """Set properties of a row's x or y axis (``title`` is a string)."""
        if "title" in props:
            props["title"] = {"text": props["title"]}
        self.layout[self.axis(letter, row)].update(props)

    def figure(
        self, title: str, meta: dict[str, Any], *, legend_y: float = -0.2, bottom: int | None = None, per_row: int = 2
    ) -> go.Figure:
        """The finished figure: title, fonts, margins, legend below, ``meta``."""
        layout = {
            **self.layout,
            "title": {
                "text": title,
                "font": {"size": 12},
                "x": 0.01,
                "xanchor": "left",
                "y": 0.975,
                "yanchor": "top",
                "yref": "container",
            },
            "font": FONT,
            "margin": MARGIN if bottom is None else {**MARGIN, "b": bottom},
            "paper_bgcolor": "white",
            "plot_bgcolor": "white",
            "legend": {
                "orientation": "h",
                "x": 0.0,
                "y": legend_y,
                "yanchor": "top",
                "font": {"size": 10},
                "entrywidth": 1.0 / per_row - 0.01,
                "traceorder": "normal",
                "entrywidthmode": "fraction",
            },
            "meta": meta,
            "hovermode": "closest",
            "shapes": self.shapes,
            "annotations": self.annotations,
        }
        return go.Figure(data=self.data, layout=layout, _validate=VALIDATE)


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
    preview: bool = False,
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
        preview: The sweep is the numpy preview shown while the solver compiles (said in the title).
    """
    mu = sweep.mu
    shots = sweep.shots
    E = np.where(shots.ok, shots.E, np.nan)
    r = np.where(shots.ok, shots.r, np.nan)
    spec = _Spec((0.58, 0.42))
    spec.trace(1, x=mu, y=E, mode="lines", name="E(μ)", line={"color": "#222", "width": 1.4}, connectgaps=False)
    spec.trace(2, x=mu, y=r, mode="lines", name="r(μ)", line={"color": "#555", "width": 1.2, "dash": "dot"}, connectgaps=False)
    failed = ~shots.ok
    n_failed = int(failed.sum())
    if n_failed:
        reasons = [f or "" for f, bad in zip(shots.failed, failed, strict=True) if bad]
        spec.trace(
            1,
            x=mu[failed],
            y=np.zeros(n_failed),
            mode="markers",
            name=f"failed shots ({n_failed})",
            hovertext=reasons,
            hoverinfo="x+text",
            marker={"symbol": "x-thin", "size": 6, "color": INVALID_COLOR, "line": {"width": 1, "color": INVALID_COLOR}},
        )
    if traps:
        spec.trace(
            1,
            x=[t[0] for t in traps],
            y=[t[1] for t in traps],
            mode="markers",
            name="traps (Zᵀe=0)",
            marker={"symbol": "triangle-down", "size": 8, "color": TRAP_COLOR, "line": {"color": "#0b5c63", "width": 1}},
        )
    for sol in solutions:
        color = class_color(sol.homotopy_class)
        marker = {
            "color": color if sol.converged else "white",
            "size": 11 if sol.label == selected else 8,
            "line": {"color": color, "width": 2},
            "symbol": "circle",
        }
        name = f"{sol.label}: μ<sub>f</sub>={sol.mu:.5g} ({class_label(sol.homotopy_class)})"
        spec.trace(
            1,
            x=[sol.mu],
            y=[sol.E],
            mode="markers+text",
            name=name,
            marker=marker,
            text=[sol.label],
            textposition="top center",
            showlegend=False,
            hovertext=[name],
            hoverinfo="text",
            textfont={"color": color, "size": 10},
        )
        spec.trace(
            2,
            x=[sol.mu],
            y=[sol.r],
            mode="markers",
            name=name,
            marker=marker,
            showlegend=False,
            hovertext=[name],
            hoverinfo="text",
        )
    for klass in sorted({sol.homotopy_class for sol in solutions}, key=lambda k: (k is None, abs(k or 0), k or 0)):
        spec.trace(
            1, x=[None], y=[None], mode="markers", name=class_label(klass), marker={"color": class_color(klass), "size": 8}
        )
    if mu0 is not None and math.isfinite(mu0):
        for row in (1, 2):
            spec.vline(mu0, row, color="#888", dash="dash", width=1)
        spec.annotations.append(
            {
                "x": mu0,
                "y": 1.0,
                "xref": "x",
                "yref": "y domain",
                "text": "μ₀",
                "showarrow": False,
                "yanchor": "bottom",
                "font": {"size": 10, "color": "#666"},
            }
        )
    lo, hi = sweep.mu_range
    spec.set("x", 1, range=[lo, hi])
    spec.set("x", 2, range=[lo, hi], title="μ (null-space parameter of θ̇(t₀), rad/s)")
    spec.set("y", 1, title="E [rad]", rangemode="tozero")
    spec.set("y", 2, title=f"r [{cost_unit(problem.cost)}]", rangemode="tozero")
    title = (
        f"E(μ) and r(μ) on [−M<sub>m</sub>, M<sub>m</sub>], M<sub>m</sub>={problem.manipulability:.3g}, {len(mu)} samples"
        f"{f', {n_failed} failed' if n_failed else ''}<br><span style='font-size:10px'>{describe_inputs(problem)}</span>"
    )
    if preview:
        note = "preview (numpy) while the solver compiles; solutions follow"
        title += f"<br><span style='font-size:10px;color:#a15c00'>{note}</span>"
    meta = _meta(
        "sweep",
        problem,
        samples=len(mu),
        failed=n_failed,
        request=request,
        mu0=mu0,
        search_mu_f=search_mu_f,
        solutions=[{"label": s.label, "mu": s.mu, "class": s.homotopy_class} for s in solutions],
        preview=preview,
    )
    return spec.figure(title, meta, legend_y=-0.2, bottom=72, per_row=4)


def invalid_figure(kind: str, title: str, message: str, *, plain: str | None = None, request: int | None = None) -> go.Figure:
    """Empty axes that say why there is no result (instead of a stale one).

    Args:
        kind: The figure this stands in for (``"sweep"``, ``"phase"``, ``"history"``, …).
        title: What the figure would show.
        message: Why it cannot: the solver's message (shown on hover when ``plain`` is given).
        plain: The same in plain words, with what to try (shown instead of ``message``).
        request: Serial number of the request this answers.
    """
    spec = _Spec()
    wrapped = "<br>".join(_wrap_text(message if plain is None else plain, 60))
    spec.annotations.append(
        {
            "x": 0.5,
            "y": 0.5,
            "xref": "paper",
            "yref": "paper",
            "showarrow": False,
            "text": f"<b>no result: invalid input</b><br>{wrapped}",
            "font": {"color": INVALID_COLOR, "size": 12},
            "bordercolor": INVALID_COLOR,
            "borderwidth": 1,
            "borderpad": 6,
            "bgcolor": "#fff5f4",
            **({} if plain is None else {"hovertext": message, "captureevents": True}),
        }
    )
    spec.set("x", 1, visible=False)
    spec.set("y", 1, visible=False)
    return spec.figure(f"{title}: invalid input", {"kind": kind, "valid": False, "message": message, "request": request})


def placeholder_figure(kind: str, title: str, message: str) -> go.Figure:
    """Empty axes with a neutral note (e.g. 'computing…' or 'no search yet')."""
    spec = _Spec()
    spec.annotations.append(
        {
            "x": 0.5,
            "y": 0.5,
            "xref": "paper",
            "yref": "paper",
            "showarrow": False,
            "text": message,
            "font": {"color": "#666", "size": 12},
        }
    )
    spec.set("x", 1, visible=False)
    spec.set("y", 1, visible=False)
    return spec.figure(title, {"kind": kind, "valid": None})


def log_ticks(values: Sequence[float] | FloatArray) -> dict[str, Any]:
    """Ticks of a log axis: one label per decade, or per few decades, at most :data:`MAX_LOG_TICKS`.

    Plotly's automatic log ticks label 2 and 5 between decades, which crowd a small panel.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    decades = float(np.log10(v.max()) - np.log10(v.min())) if v.size else 1.0
    step = max(1, math.ceil(decades / MAX_LOG_TICKS))
    return {"dtick": step, "exponentformat": "power", "minor": {"showgrid": False, "ticks": ""}}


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


def _broken(x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Wrapped angle curves with NaN inserted where they jump across ±π (so no false lines)."""
    xw, yw = wrap_angle(x), wrap_angle(y)
    jump = (np.abs(np.diff(xw)) > math.pi) | (np.abs(np.diff(yw)) > math.pi)
    if not jump.any():
        return xw, yw
    idx = np.flatnonzero(jump) + 1
    return np.insert(xw, idx, np.nan), np.insert(yw, idx, np.nan)


PI_TICKS = {"tickvals": [-math.pi, -math.pi / 2, 0.0, math.pi / 2, math.pi], "ticktext": ["−π", "−π/2", "0", "π/2", "π"]}
"""Axis ticks at multiples of π/2."""


STRETCHED_COLOR = "#111111"
"""Colour of the stretched configuration's marker in the phase portrait."""
ARROWS_PER_LOOP = 4
"""Direction arrows drawn along each joint loop of the phase portrait."""
ARROW_LENGTH = 0.2
"""Shortest drawn arrow (rad on both axes, ≈ 13 px on a 400 px plot): plotly leaves an arrow out when its
head lies inside the annotation's (empty) text box at the tail, which a slow stretch of a small loop gives."""
_TIMES = {1: "once", 2: "twice"}


def winding_words(value: int | None) -> str:
    """How a loop of class ``value`` winds around the stretched configuration, in words.

    E.g. ``"class +1: winds once counter-clockwise"``, ``"class 0: does not wind around it"``.
    """
    if value is None:
        return "class ?: winding not known"
    if value == 0:
        return "class 0: does not wind around it"
    times = _TIMES.get(abs(value), f"{abs(value)} times")
    return f"{class_label(value)}: winds {times} {'counter-clockwise' if value > 0 else 'clockwise'}"


def winding_turns(theta: FloatArray) -> FloatArray:
    """Angle swept around the stretched configuration up to each sample, in turns, shape (T,).

    The angle is atan2(θ₂ − c₂, θ₃ − c₃) around the copy c of (θ₂, θ₃) = (0, 0) nearest
    θ(t₀) (θ₃ horizontal, θ₂ vertical as in Fig. 4, counter-clockwise positive),
    accumulated from wrapped increments; at the end of a closed loop it is its class.

    Args:
        theta: θ(t) over one period, shape (T, 3).
    """
    th = np.asarray(theta, dtype=float)
    c2 = 2 * math.pi * round(float(th[0, 1]) / (2 * math.pi))
    c3 = 2 * math.pi * round(float(th[0, 2]) / (2 * math.pi))
    angle = np.arctan2(th[:, 1] - c2, th[:, 2] - c3)
    steps = wrap_angle(np.diff(angle))
    return np.concatenate(([0.0], np.cumsum(steps))) / (2 * math.pi)


def _loop_arrows(theta: FloatArray, color: str, opacity: float, count: int = ARROWS_PER_LOOP) -> list[dict[str, Any]]:
    """Arrow annotations along a loop (θ₃ across, θ₂ up), pointing the way t runs.

    Each arrow's head is a sample of the loop and its tail the latest earlier sample at least
    :data:`ARROW_LENGTH` away (at most a quarter of the closed loop back; a loop too small for
    that gets its tail on the same chord, further out), so that plotly draws every arrow with its head.
    """
    n = len(theta)
    if n < 8:
        return []
    loop = wrap_angle(np.asarray(theta, dtype=float)[:, [2, 1]])
    out = []
    for k in range(count):
        i = round((k + 0.5) * (n - 1) / count)
        head = loop[i]
        back = head - loop[(i - np.arange(1, n // 4)) % (n - 1)]  # minus the earlier samples (the loop closes)
        jump = np.flatnonzero(np.any(np.abs(back) > 1.0, axis=1))
        back = back[: jump[0]] if jump.size else back  # up to where the loop crosses ±π (drawn in pieces)
        if not len(back):
            continue
        length = np.hypot(back[:, 0], back[:, 1])
        far = np.flatnonzero(length >= ARROW_LENGTH)
        j = int(far[0]) if far.size else len(back) - 1
        if length[j] < 1e-9:
            continue  # it stands still
        tail = head - back[j] * max(1.0, ARROW_LENGTH / float(length[j]))
        out.append(
            {
                "x": float(head[0]),
                "y": float(head[1]),
                "ax": float(tail[0]),
                "ay": float(tail[1]),
                "xref": "x",
                "yref": "y",
                "axref": "x",
                "ayref": "y",
                "showarrow": True,
                "arrowhead": 2,
                "arrowsize": 1.3,
                "arrowwidth": 1.6,
                "arrowcolor": color,
                "opacity": opacity,
                "text": "",
                "font": {"size": 1},  # the empty text box at the tail as small as it goes (see ARROW_LENGTH)
                "borderpad": 0,
                "name": "direction",
            }
        )
    return out


def _turns(sol: Solution) -> str:
    """A short winding label: ``"S2 · +2 ↺↺"`` (one arrow per turn, ↺ counter-clockwise, ↻ clockwise)."""
    k = sol.homotopy_class
    if k is None:
        return f"{sol.label} · ?"
    if k == 0:
        return f"{sol.label} · 0 (no turn)"
    return f"{sol.label} · {k:+d} {('↺' if k > 0 else '↻') * min(abs(k), 4)}"


def _loop_label(theta: FloatArray, text: str, color: str, opacity: float, where: float) -> dict[str, Any]:
    """A label on a loop, at the point seen from ★ in the direction ``where`` (a fraction of a turn from up),
    pushed away from ★ (so the labels of several loops spread around it)."""
    pts = wrap_angle(np.stack([theta[:, 2], theta[:, 1]], axis=1))
    target = math.pi / 2 + 2 * math.pi * where
    angles = np.arctan2(pts[:, 1], pts[:, 0])
    i = int(np.argmin(np.abs(wrap_angle(angles - target))))
    x, y = float(pts[i, 0]), float(pts[i, 1])
    norm = math.hypot(x, y) or 1.0
    return {
        "x": x,
        "y": y,
        "xref": "x",
        "yref": "y",
        "text": text,
        "showarrow": True,
        "arrowhead": 0,
        "arrowwidth": 0.8,
        "arrowcolor": color,
        "ax": 34 * x / norm,
        "ay": -34 * y / norm,
        "font": {"size": 9, "color": color},
        "bgcolor": "rgba(255,255,255,0.8)",
        "opacity": opacity,
        "name": "winding label",
    }


def phase_figure(
    problem: Problem,
    fibers: Sequence[tuple[str, FloatArray]],
    *,
    solutions: Sequence[Solution] = (),
    selected: str | None = None,
    compare: str | None = None,
    point: tuple[float, float] | None = None,
    compare_point: tuple[float, float] | None = None,
    time: float | None = None,
    note: str | None = None,
    request: int | None = None,
    shading: tuple[FloatArray, FloatArray, str] | None = None,
) -> go.Figure:
    """θ₃–θ₂ phase portrait (the paper's Fig. 4): fibers and the joint loops, drawn to teach homotopy.

    The stretched configuration (θ₂, θ₃) = (0, 0), which no loop can cross, is marked;
    each loop carries direction arrows (the way t runs) and a label saying how often
    it winds around that point (its class). The selected loop is bold, the compared
    one dashed, the others faded. Angles are wrapped into (−π, π]; a loop that winds
    around the torus is drawn in pieces.

    Args:
        problem: The problem (for the title).
        fibers: (name, θ (K, 3)) of the fiber curves to draw, e.g. at t₀ and t₁/2.
        solutions: Solutions with ``theta``; each loop in its class colour.
        selected: Label of the selected solution (bold; the others faded).
        compare: Label of the solution compared with the selected one (dashed).
        point: (θ₃, θ₂) of the selected solution's moving point during playback.
        compare_point: (θ₃, θ₂) of the compared solution's moving point.
        time: t of ``point`` (for its legend entry).
        note: A line under the title (e.g. why fibers are missing).
        request: Serial number of the request this answers.
        shading: (axis (G,), hit (G, G) indexed [θ₂, θ₃], what it means) of configurations to shade
            (those that hit an obstacle), drawn under everything else.
    """
    spec = _Spec()
    shaded = 0
    if shading is not None:
        axis, hit, words = shading
        shaded = int(np.count_nonzero(hit))
        z = np.where(hit, 1.0, np.nan)
        spec.data.append(
            {
                "type": "heatmap",
                "x": np.round(axis, 4),
                "y": np.round(axis, 4),
                "z": z.astype(np.float32),  # NaN: not shaded (a typed array: small and fast to build)
                "colorscale": [[0.0, OBSTACLE_SHADE], [1.0, OBSTACLE_SHADE]],
                "showscale": False,
                "zmin": 0,
                "zmax": 1,
                "name": "hits an obstacle",
                "hovertemplate": f"θ₃ = %{{x:.2f}}, θ₂ = %{{y:.2f}}<br>{words}<extra></extra>",
                "xaxis": "x",
                "yaxis": "y",
            }
        )
    for (name, theta), color in zip(fibers, FIBER_COLORS * 4, strict=False):
        x, y = _broken(theta[:, 2], theta[:, 1])
        spec.trace(x=x, y=y, mode="lines", name=name, line={"color": color, "width": 2.5}, hoverinfo="name")
    drawn = [sol for sol in solutions if sol.theta is not None]
    arrows: dict[str, int] = {}
    labels: dict[str, str] = {}
    for j, sol in enumerate(drawn):
        assert sol.theta is not None
        color = class_color(sol.homotopy_class)
        focus = sol.label == selected
        compared = sol.label == compare and not focus
        faded = selected is not None and not focus and not compared
        opacity = 0.3 if faded else 1.0
        words = winding_words(sol.homotopy_class)
        x, y = _broken(sol.theta[:, 2], sol.theta[:, 1])
        spec.trace(
            x=x,
            y=y,
            mode="lines",
            name=f"{sol.label} ({class_label(sol.homotopy_class)})",
            line={"color": color, "width": 4 if focus else 2 if compared else 1.4, "dash": "dash" if compared else "solid"},
            opacity=opacity,
            hovertext=f"{sol.label}: {words}",
            hoverinfo="text",
        )
        marks = _loop_arrows(sol.theta, color, opacity)
        spec.annotations.extend(marks)
        arrows[sol.label] = len(marks)
        text = f"<b>{sol.label}</b> · {words}" if focus else f"{sol.label} · {words}" if compared else _turns(sol)
        labels[sol.label] = f"{sol.label} · {words}"
        label = _loop_label(sol.theta, text, color, 1.0 if not faded else 0.55, j / len(drawn))
        spec.annotations.append({**label, "hovertext": labels[sol.label]})
    spec.trace(
        x=[0.0],
        y=[0.0],
        mode="markers",
        name="★ stretched (θ₂ = θ₃ = 0)",
        marker={"symbol": "star", "size": 13, "color": STRETCHED_COLOR, "line": {"color": "white", "width": 1}},
        hovertext="the stretched arm (θ₂ = θ₃ = 0): no loop can pass it, the class counts how often a loop winds around it",
        hoverinfo="text",
    )
    spec.annotations.append(
        {
            "x": 0.0,
            "y": 0.0,
            "xref": "x",
            "yref": "y",
            "text": "stretched",
            "showarrow": False,
            "yshift": -13,
            "font": {"size": 9, "color": STRETCHED_COLOR},
            "name": "stretched",
        }
    )
    th0 = wrap_angle(problem.theta0)
    spec.trace(x=[th0[2]], y=[th0[1]], mode="markers", name="θ(t₀)", marker={"symbol": "diamond", "size": 10, "color": "#111"})
    if point is not None:
        p = wrap_angle(np.asarray(point))
        label = "θ(t)" if time is None else f"θ(t), t={time:.2f}"
        spec.trace(
            x=[p[0]],
            y=[p[1]],
            mode="markers",
            name=label,
            marker={"size": 12, "color": "#f1c40f", "line": {"color": "#111", "width": 1.5}},
        )
    if compare_point is not None:
        p = wrap_angle(np.asarray(compare_point))
        spec.trace(
            x=[p[0]],
            y=[p[1]],
            mode="markers",
            name=f"{compare} at t" if compare else "compared θ(t)",
            marker={"size": 10, "color": "white", "symbol": "circle", "line": {"color": "#111", "width": 2}},
        )
    spec.set("x", 1, title="θ₃ [rad]", range=[-math.pi, math.pi], zeroline=True, **PI_TICKS)
    spec.set("y", 1, title="θ₂ [rad]", range=[-math.pi, math.pi], zeroline=True, scaleanchor="x", scaleratio=1, **PI_TICKS)
    sub = describe_inputs(problem) if note is None else note
    title = f"θ₃–θ₂ phase portrait (Fig. 4): class = turns around ★<br><span style='font-size:10px'>{sub}</span>"
    meta = _meta(
        "phase",
        problem,
        request=request,
        point=None if point is None else [float(v) for v in point],
        compare_point=None if compare_point is None else [float(v) for v in compare_point],
        time=time,
        stretched=[0.0, 0.0],
        arrows=arrows,
        labels=labels,
        selected=selected,
        obstacle_shaded=None if shading is None else shaded,
        obstacle_grid=None if shading is None else len(shading[0]),
    )
    if shading is not None:
        spec.annotations.append(
            {
                "x": 0.01,
                "y": 0.99,
                "xref": "x domain",
                "yref": "y domain",
                "xanchor": "left",
                "yanchor": "top",
                "showarrow": False,
                "text": f"<span style='color:{OBSTACLE_TEXT}'>■</span> hits an obstacle "
                f"({100.0 * shaded / max(np.size(shading[1]), 1):.0f}% of the square; hover)",
                "hovertext": shading[2],
                "font": {"size": 9, "color": "#333"},
                "bgcolor": "rgba(255,255,255,0.7)",
                "name": "obstacle shading",
            }
        )
    return spec.figure(title, meta, legend_y=-0.14)


def winding_figure(
    problem: Problem,
    solutions: Sequence[Solution],
    *,
    selected: str | None = None,
    compare: str | None = None,
    time: float | None = None,
    request: int | None = None,
) -> go.Figure:
    """The angle around the stretched configuration accumulated over t, in turns: the class as a count.

    Each loop's curve starts at 0 and ends at its class (an integer for a closed loop);
    horizontal lines mark whole turns. The selected loop is bold, the others faded.

    Args:
        problem: The problem (for the title and the time axis).
        solutions: Solutions with ``theta`` and ``t``.
        selected: Label of the selected solution.
        compare: Label of the compared solution (dashed).
        time: Playback time, drawn as a vertical line.
        request: Serial number of the request this answers.
    """
    spec = _Spec()
    ends: dict[str, float] = {}
    lo, hi = 0.0, 0.0
    for sol in solutions:
        if sol.theta is None or sol.t is None:
            continue
        turns = winding_turns(sol.theta)
        ends[sol.label] = float(turns[-1])
        lo, hi = min(lo, float(turns.min())), max(hi, float(turns.max()))
        color = class_color(sol.homotopy_class)
        focus = sol.label == selected
        compared = sol.label == compare and not focus
        faded = selected is not None and not focus and not compared
        spec.trace(
            x=sol.t,
            y=turns,
            mode="lines",
            name=f"{sol.label}: {turns[-1]:+.2f} turns",
            line={"color": color, "width": 3.5 if focus else 1.4, "dash": "dash" if compared else "solid"},
            opacity=0.3 if faded else 1.0,
        )
    for k in range(math.floor(lo), math.ceil(hi) + 1):
        spec.hline(float(k), 1, color="#bbbbbb", width=1, dash="dot")
    if time is not None:
        spec.vline(time, 1, color="#888", dash="dash", width=1)
    task = problem.task
    spec.set("x", 1, title="t [s]", range=[task.t0, task.t1])
    spec.set("y", 1, title="angle around ★ ÷ 2π [turns]", dtick=1, range=[math.floor(lo) - 0.25, math.ceil(hi) + 0.25])
    title = (
        "Winding count: angle around ★ accumulated over t"
        "<br><span style='font-size:10px'>a closed loop ends on a whole number of turns: its class</span>"
    )
    meta = _meta("winding", problem, request=request, ends=ends, time=time)
    return spec.figure(title, meta, legend_y=-0.22)


def history_figure(
    result: SearchResult, problem: Problem, *, mu0: float, sigma: float, method: str, tol: float, request: int | None = None
) -> go.Figure:
    """H_k (log scale) and σ_k against k: why a search converged or stalled (subscripts drawn as HTML).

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
    spec = _Spec((0.62, 0.38), spacing=0.08)
    spec.trace(
        1,
        x=k,
        y=np.maximum(H, 1e-300),
        mode="lines+markers",
        name="H<sub>k</sub> = ½‖e<sub>k</sub>‖²",
        marker={"size": 5},
        line={"color": "#1f77b4"},
        hovertext=[f"μ={m:.8g}" for m in mus],
    )
    h_tol = 0.5 * tol**2 / problem.arm.n
    spec.hline(h_tol, 1, color="#2ca02c", dash="dot", width=1)
    spec.annotations.append(
        {
            "x": 0.99,
            "xref": "x domain",
            "y": math.log10(h_tol),
            "yref": "y",
            "text": "≈ H at E = tol",
            "showarrow": False,
            "xanchor": "right",
            "yanchor": "bottom",
            "font": {"size": 9, "color": "#2ca02c"},
        }
    )
    label = "σ<sub>k</sub> (step factor)" if method == "paper" else "backtracking factor"
    spec.trace(2, x=k, y=s, mode="lines+markers", name=label, marker={"size": 5}, line={"color": "#ff7f0e", "shape": "hv"})
    spec.set("y", 1, title="H<sub>k</sub> [rad²]", type="log", **log_ticks(np.append(np.maximum(H, 1e-300), h_tol)))
    spec.set("y", 2, title="σ<sub>k</sub> [1]", rangemode="tozero")
    spec.set("x", 2, title="iteration k")
    status = {"converged": "converged", "stalled": "stalled", "max_iter": "hit max_iter", "failed": "failed"}[result.status]
    title = (
        f"Search ({method}) from μ₀={mu0:.4g}, σ={sigma:g}, tol={tol:g}: {status} after {result.iterations} iterations, "
        f"μ<sub>f</sub>={float(result.mu_f[0]):.6g}<br><span style='font-size:10px'>{describe_inputs(problem)}</span>"
    )
    meta = _meta(
        "history", problem, request=request, status=result.status, mu_f=float(result.mu_f[0]), iterations=result.iterations
    )
    return spec.figure(title, meta, legend_y=-0.14)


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
    folds: tuple[tuple[float, float], ...] = ()
    """(s, μ_f) of each fold passed, where the class's branch turns back in s."""


@dataclasses.dataclass(frozen=True)
class Minimum:
    """A local minimum of r(s) of one class along the start fiber, for :func:`lifting_figure`."""

    homotopy_class: int | None
    """The class."""
    s: float
    """Fiber coordinate s* of the minimiser."""
    r: float
    """r at s*."""
    velocity_mismatch: float
    """‖θ̇(t₁) − θ̇(t₀)‖ at s* (≈ 0: the truly periodic solution)."""
    best: bool = False
    """Whether it is the class's optimum (lowest r)."""


def lifting_figure(
    curves: Sequence[ClassCurve],
    problem: Problem,
    *,
    s_now: float | None = None,
    minima: Sequence[Minimum] = (),
    request: int | None = None,
) -> go.Figure:
    """μ_f(s), r(s) and ‖θ̇(t₁) − θ̇(t₀)‖(s) of each class around the start fiber (lifting / continuation).

    s is wrapped into (−π, π]; a path that goes once round is drawn in pieces. A path that passed folds runs
    back and forth in s; each fold is marked on the μ_f row (an open diamond: the branch turns back there).

    Args:
        curves: One per class followed.
        problem: The current problem (its start is marked at ``s_now``).
        s_now: Fiber coordinate of the current start.
        minima: Minima of r(s) to mark on the r row (a star for each class's optimum).
        request: Serial number of the request this answers.
    """
    rows = 3 if any(c.velocity_mismatch is not None for c in curves) else 2
    spec = _Spec((1.0,) * rows)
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
            spec.trace(
                row,
                x=x,
                y=np.insert(y, cut, np.nan),
                mode="lines",
                name=name,
                line={"color": color},
                legendgroup=name,
                showlegend=row == 1,
                connectgaps=False,
            )
        if c.folds:
            fold_s = [float(wrap_angle(np.array([s]))[0]) for s, _ in c.folds]
            fold_mu = [mu for _, mu in c.folds]
            spec.trace(
                1,
                x=fold_s,
                y=fold_mu,
                mode="markers",
                name=f"{name}: folds",
                marker={"symbol": "diamond-open", "size": 9, "color": color},
                hovertext=[
                    f"{name} fold at s = {s:.4f}, μ_f = {mu:.4g}: the branch turns back in s"
                    for s, mu in zip(fold_s, fold_mu, strict=True)
                ],
                hoverinfo="text",
                legendgroup=name,
                showlegend=False,
            )
    for m in minima:
        color = class_color(m.homotopy_class)
        text = f"{class_label(m.homotopy_class)} minimum: s* = {m.s:.4f}, r* = {m.r:.5g}, ‖Δθ̇‖ = {m.velocity_mismatch:.2e}"
        spec.trace(
            2,
            x=[float(wrap_angle(np.array([m.s]))[0])],
            y=[m.r],
            mode="markers",
            name=f"{class_label(m.homotopy_class)}: {'optimum' if m.best else 'local minimum'} of r",
            marker={
                "symbol": "star" if m.best else "star-open",
                "size": 14 if m.best else 10,
                "color": color,
                "line": {"color": "#111", "width": 1},
            },
            hovertext=[text],
            hoverinfo="text",
            showlegend=m.best,
        )
    if s_now is not None:
        for row in range(1, rows + 1):
            spec.vline(s_now, row, color="#888", dash="dash", width=1)
    spec.set("y", 1, title="μ<sub>f</sub> [rad/s]")
    spec.set("y", 2, title=f"r [{cost_unit(problem.cost)}]")
    if rows == 3:
        mismatch = np.concatenate([c.velocity_mismatch for c in curves if c.velocity_mismatch is not None])
        spec.set("y", 3, title="‖θ̇(t₁)−θ̇(t₀)‖ [rad/s]", type="log", **log_ticks(mismatch))
    for row in range(1, rows + 1):
        spec.set("x", row, range=[-math.pi, math.pi])
    spec.set("x", rows, title="fiber coordinate s of θ(t₀) [rad]")
    title = (
        "Classes followed once around the start fiber (lifting)"
        f"<br><span style='font-size:10px'>{_task_words(problem.task)}, "
        f"{problem.cost} cost; dashed: the current start</span>"
    )
    meta = _meta(
        "lifting",
        problem,
        request=request,
        minima=[{"class": m.homotopy_class, "s": m.s, "r": m.r, "best": m.best} for m in minima],
    )
    return spec.figure(title, meta, legend_y=-0.12)


def local_figure(
    cycles: Sequence[int], local_drift: Sequence[float], global_drift: Sequence[float], problem: Problem, *, gradient: str
) -> go.Figure:
    """Drift ‖θ(k t₁) − θ(t₀)‖ per cycle of the local scheme (eq. 18) beside the global solution."""
    spec = _Spec()
    spec.trace(
        x=list(cycles),
        y=list(local_drift),
        mode="lines+markers",
        name=f"local, eq. (18), y={gradient}",
        line={"color": "#d62728"},
    )
    spec.trace(
        x=list(cycles),
        y=np.maximum(np.asarray(global_drift, dtype=float), 1e-16),
        mode="lines+markers",
        name="global (periodic), re-planned each cycle",
        line={"color": "#1f77b4"},
    )
    drifts = np.concatenate([np.asarray(local_drift, dtype=float), np.maximum(np.asarray(global_drift, dtype=float), 1e-16)])
    spec.set("y", 1, title="drift ‖θ(k t₁) − θ(t₀)‖ [rad]", type="log", **log_ticks(drifts))
    spec.set("x", 1, title="cycle k", dtick=1)
    title = f"Local vs global over {len(cycles)} cycles<br><span style='font-size:10px'>{describe_inputs(problem)}</span>"
    return spec.figure(title, _meta("local", problem), legend_y=-0.2, per_row=1)


def to_html(fig: go.Figure) -> str:
    """A standalone HTML page of ``fig`` (plotly.js inlined: opens offline)."""
    return fig.to_html(include_plotlyjs=True, full_html=True)


# Joint trajectories (the paper's Figs. 3, 5, 6) and the motions of the arm (Fig. 7). ------------


@dataclasses.dataclass(frozen=True)
class JointTrajectory:
    """One solution over one period as the joint-trajectory figures draw it (all arrays share T)."""

    label: str
    """Short name shown in legends, e.g. ``"S1"``."""
    homotopy_class: int | None
    """Winding number of the joint loop (its colour), ``None`` where unknown."""
    t: FloatArray
    """Sample times over one period, shape (T,)."""
    theta: FloatArray
    """θ(t), shape (T, n)."""
    theta_dot: FloatArray
    """θ̇(t), shape (T, n)."""
    p_motion: FloatArray
    """½θ̇ᵀM(θ)θ̇ at each sample (the metric part of p, eq. 6), shape (T,)."""
    p_potential: FloatArray
    """ρ g(θ) at each sample (the potential part of p; zeros without a potential), shape (T,)."""
    mu: float = math.nan
    """μ_f (first component), for the title."""
    r: float = math.nan
    """r = ∫p dt as the integrator accumulated it, for the title."""
    mu_vector: tuple[float, ...] = ()
    """μ_f with all its n − 2 components (empty: only ``mu`` is known), for the title and the CSV."""

    @property
    def mu_text(self) -> str:
        """μ_f as the title writes it: ``1.2345`` for 3 links, ``(1.2345, -0.5)`` for 4."""
        if len(self.mu_vector) > 1:
            return "(" + ", ".join(f"{v:.5g}" for v in self.mu_vector) + ")"
        return f"{self.mu:.5g}"

    @property
    def class_text(self) -> str:
        """'class 0', … for 3 links; for 4 links 'ranked by r' (homotopy classes are defined for 3 links only)."""
        return "ranked by r" if self.theta.shape[1] >= 4 else class_label(self.homotopy_class)

    @property
    def p(self) -> FloatArray:
        """The cost rate p = ½θ̇ᵀMθ̇ + ρg (eq. 6), shape (T,)."""
        return self.p_motion + self.p_potential


SUBSCRIPTS = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")
"""Digits → subscript digits (for θ₁, θ₂, … in legends)."""
STROBE_POSES = 12
"""Arm poses of the stroboscopic plot (the paper's Fig. 7; the 3D ghosts use the same count)."""
TITLE3_TOP = 82
"""Top margin [px] of a figure with a three-line title."""


def _text(value: object) -> str:
    """Text from data (a label) for a plotly string: its HTML specials as entities, so no tag forms."""
    return html.escape(str(value), quote=True)


def _shade(color: str, amount: float) -> str:
    """``color`` mixed towards black (amount < 0) or white (amount > 0), as hex."""
    h = color.lstrip("#")
    rgb = [int(h[i : i + 2], 16) for i in (0, 2, 4)]
    target = 0 if amount < 0 else 255
    a = abs(amount)
    return "#" + "".join(f"{round(c + (target - c) * a):02x}" for c in rgb)


def joint_shades(color: str, n: int) -> list[str]:
    """One shade of a class colour per joint: joint 1 darkest, joint n lightest."""
    return [_shade(color, float(a)) for a in np.linspace(-0.45, 0.5, n)] if n > 1 else [color]


def rate_unit(cost: str) -> str:
    """Unit of the cost rate p for a cost name: the unit of r = ∫p dt per second."""
    unit = cost_unit(cost)
    return unit[: -len("/s")] + "/s²" if unit.endswith("/s") else f"{unit}/s"


def joint_trajectories_figure(
    selected: JointTrajectory,
    compare: JointTrajectory | None = None,
    *,
    problem: Problem | None = None,
    potential: str = "none",
    request: int | None = None,
) -> go.Figure:
    """θᵢ(t), θ̇ᵢ(t) and the cost rate p(t) with its two parts over one period (the paper's Figs. 3, 5, 6).

    Three rows share the time axis: the joint angles, the joint velocities and
    p = ½θ̇ᵀMθ̇ + ρg (eq. 6) with the metric part and the potential part. Every trace of
    a solution is in its class colour (joint 1 darkest); the compared solution is
    dashed. Each trace's ``meta`` says what it is (``solution``, ``quantity`` =
    ``theta``/``theta_dot``/``p``/``p_motion``/``p_potential``, ``joint``); ``layout.meta``
    lists the solutions with ∫p dt by the trapezoidal rule on the drawn samples.

    Args:
        selected: The selected solution's trajectory.
        compare: A second solution drawn dashed beside it (``None``: none).
        problem: The problem (for the title, the units and ``layout.meta``).
        potential: The potential's name for the legend (``"none"``: ρg is drawn as 0).
        request: Serial number of the request this answers.
    """
    spec = _Spec((0.36, 0.36, 0.28), spacing=0.05)
    listed: list[dict[str, Any]] = []
    cost = "velocity" if problem is None else problem.cost
    drawn = [(selected, False)] + ([(compare, True)] if compare is not None and compare.label != selected.label else [])
    for traj, dashed in drawn:
        n = traj.theta.shape[1]
        color = class_color(traj.homotopy_class)
        dash = "dash" if dashed else "solid"
        width = 1.5 if dashed else 2.0
        label = _text(traj.label)
        for j, shade in enumerate(joint_shades(color, n)):
            sub = str(j + 1).translate(SUBSCRIPTS)
            group = f"{traj.label}/joint{j + 1}"
            line = {"color": shade, "width": width, "dash": dash}
            spec.trace(
                1,
                x=traj.t,
                y=traj.theta[:, j],
                mode="lines",
                name=f"{label} θ{sub}",
                legendgroup=group,
                line=line,
                meta={"solution": traj.label, "quantity": "theta", "joint": j + 1},
            )
            spec.trace(
                2,
                x=traj.t,
                y=traj.theta_dot[:, j],
                mode="lines",
                name=f"{label} θ̇{sub}",
                legendgroup=group,
                showlegend=False,
                line=line,
                meta={"solution": traj.label, "quantity": "theta_dot", "joint": j + 1},
            )
        parts = (
            ("p", traj.p, f"{label} p", color, width + 0.5),
            ("p_motion", traj.p_motion, f"{label} ½θ̇ᵀMθ̇", _shade(color, 0.45), width),
            (
                "p_potential",
                traj.p_potential,
                f"{label} ρg" + ("" if potential != "none" else " = 0"),
                _shade(color, -0.5),
                width,
            ),
        )
        for quantity, y, name, shade, w in parts:
            spec.trace(
                3,
                x=traj.t,
                y=y,
                mode="lines",
                name=name,
                line={"color": shade, "width": w, "dash": dash if quantity == "p" else ("dot" if dashed else "dashdot")},
                meta={"solution": traj.label, "quantity": quantity},
            )
        p = traj.p
        listed.append(
            {
                "label": traj.label,
                "class": traj.homotopy_class,
                "role": "compare" if dashed else "selected",
                "joints": n,
                "samples": len(traj.t),
                "r_trapezoid": float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(traj.t))),
            }
        )
    t0, t1 = float(selected.t[0]), float(selected.t[-1])
    spec.set("x", 1, range=[t0, t1])
    spec.set("x", 2, range=[t0, t1])
    spec.set("x", 3, range=[t0, t1], title="t [s]")
    spec.set("y", 1, title="θᵢ [rad]")
    spec.set("y", 2, title="θ̇ᵢ [rad/s]")
    spec.set("y", 3, title=f"p [{rate_unit(cost)}]")

    def said(traj: JointTrajectory) -> str:
        return f"{_text(traj.label)} ({traj.class_text}, μ<sub>f</sub>={traj.mu_text}, r={traj.r:.5g})"

    versus = f" · dashed: {said(compare)}" if len(drawn) > 1 and compare is not None else ""
    inputs = "" if problem is None else f"<br><span style='font-size:10px'>{describe_inputs(problem)}</span>"
    title = (
        "Joint trajectories θᵢ(t), θ̇ᵢ(t) and the cost rate p(t) (Figs. 3, 5, 6)"
        f"<br><span style='font-size:10px'>{said(selected)}{versus}</span>{inputs}"
    )
    meta = _meta("trajectories", problem, request=request, solutions=listed, potential=potential)
    fig = spec.figure(title, meta, legend_y=-0.12, bottom=120, per_row=3)
    fig.layout.margin.t = TITLE3_TOP
    return fig


def arm_points(lengths: Sequence[float] | FloatArray, theta: FloatArray) -> FloatArray:
    """Base, joints and tip of the poses θ (T, n) in the plane, shape (T, n+1, 2) (absolute angles = cumsum θ)."""
    th = np.atleast_2d(np.asarray(theta, dtype=float))
    phi = np.cumsum(th, axis=1)
    ell = np.asarray(lengths, dtype=float)[None, :]
    steps = np.stack([ell * np.cos(phi), ell * np.sin(phi)], axis=2)
    return np.concatenate([np.zeros((th.shape[0], 1, 2)), np.cumsum(steps, axis=1)], axis=1)


def strobe_indices(samples: int, poses: int = STROBE_POSES) -> NDArray[np.int64]:
    """Indices of ``poses`` instants evenly spaced over one period of ``samples`` samples (t₁ = t₀ left out)."""
    return np.linspace(0, samples - 1, poses + 1)[:-1].round().astype(np.int64)


def stroboscope_figure(
    lengths: Sequence[float] | FloatArray,
    selected: JointTrajectory,
    compare: JointTrajectory | None = None,
    *,
    poses: int = STROBE_POSES,
    problem: Problem | None = None,
    request: int | None = None,
) -> go.Figure:
    """The arm drawn at evenly spaced instants over one period, the tip path and the base (the paper's Fig. 7).

    Each pose is a polyline base → joints → tip in the solution's class colour, paler
    early and darker late (the first, at t₀, is labelled); the tip path and the paths
    of the inner joints are drawn over the whole period. The compared solution, if
    given, is drawn the same way, dashed. Axes are to scale. Each pose trace's
    ``meta`` is ``{"solution", "quantity": "pose", "t"}``.

    Args:
        lengths: Link lengths, shape (n,).
        selected: The selected solution's trajectory.
        compare: A second solution drawn dashed (``None``: none).
        poses: Number of poses per solution.
        problem: The problem (for the task circle, the title and ``layout.meta``).
        request: Serial number of the request this answers.
    """
    spec = _Spec()
    if problem is not None:
        task = problem.task
        path = task.position(np.linspace(task.t0, task.t1, 181))
        spec.trace(
            x=path[:, 0],
            y=path[:, 1],
            mode="lines",
            name="task circle" if isinstance(task, CircleTask) else "task path",
            line={"color": "#bbbbbb", "width": 1, "dash": "dot"},
            hoverinfo="name",
        )
    spec.trace(
        x=[0.0],
        y=[0.0],
        mode="markers",
        name="base",
        marker={"symbol": "square", "size": 10, "color": "#222"},
        meta={"quantity": "base"},
    )
    counts: dict[str, int] = {}
    times: dict[str, list[float]] = {}
    drawn = [(selected, False)] + ([(compare, True)] if compare is not None and compare.label != selected.label else [])
    for traj, dashed in drawn:
        pts = arm_points(lengths, traj.theta)
        color = class_color(traj.homotopy_class)
        dash = "dash" if dashed else "solid"
        label = _text(traj.label)
        idx = strobe_indices(len(traj.t), poses)
        for k, i in enumerate(idx):
            alpha = 0.3 + 0.7 * k / max(1, len(idx) - 1)
            spec.trace(
                x=pts[i, :, 0],
                y=pts[i, :, 1],
                mode="lines+markers",
                name=f"{label}: arm at {len(idx)} instants",
                legendgroup=f"{traj.label}/poses",
                showlegend=k == 0,
                opacity=alpha,
                line={"color": color, "width": 1.6 if dashed else 2.2, "dash": dash},
                marker={"size": 4, "color": color},
                hovertext=f"{label} at t = {traj.t[i]:.3f} s",
                hoverinfo="text",
                meta={"solution": traj.label, "quantity": "pose", "t": float(traj.t[i])},
            )
        for j in range(1, pts.shape[1] - 1):
            spec.trace(
                x=pts[:, j, 0],
                y=pts[:, j, 1],
                mode="lines",
                name=f"{label}: joint paths",
                legendgroup=f"{traj.label}/joints",
                showlegend=j == 1,
                line={"color": _shade(color, 0.55), "width": 1, "dash": dash},
                hoverinfo="name",
                meta={"solution": traj.label, "quantity": "joint_path", "joint": j + 1},
            )
        spec.trace(
            x=pts[:, -1, 0],
            y=pts[:, -1, 1],
            mode="lines",
            name=f"{label}: tip path",
            line={"color": _shade(color, -0.3), "width": 2.5, "dash": dash},
            hoverinfo="name",
            meta={"solution": traj.label, "quantity": "tip_path"},
        )
        first = pts[idx[0], -1]
        spec.annotations.append(
            {
                "x": float(first[0]),
                "y": float(first[1]),
                "text": "t₀",
                "showarrow": False,
                "xanchor": "right",
                "yanchor": "bottom",
                "font": {"size": 10, "color": color},
            }
        )
        counts[traj.label] = len(idx)
        times[traj.label] = [float(traj.t[i]) for i in idx]
    spec.set("x", 1, title="x")
    spec.set("y", 1, title="y", scaleanchor="x", scaleratio=1)

    def said(traj: JointTrajectory) -> str:
        return f"{_text(traj.label)} ({traj.class_text})"

    versus = f" · dashed: {said(compare)}" if len(drawn) > 1 and compare is not None else ""
    inputs = "" if problem is None else f"<br><span style='font-size:10px'>{describe_inputs(problem)}</span>"
    title = (
        f"Motion of the arm (Fig. 7): {poses} instants over one period"
        f"<br><span style='font-size:10px'>{said(selected)}{versus}; pale early, dark late</span>{inputs}"
    )
    meta = _meta("stroboscope", problem, request=request, poses=counts, times=times)
    fig = spec.figure(title, meta, legend_y=-0.14, per_row=2)
    fig.layout.margin.t = TITLE3_TOP
    return fig


ROOT_EDGE = "#111111"
"""Outline of a root marker on the μ-plane heat map."""
SELECTED_ROOT_COLOR = "#f1c40f"
"""Fill of the selected root's marker (the playback point's yellow)."""
PLANE_FLOOR = 1e-12
"""Smallest E drawn on the heat map's log scale (a root's E is ~1e-10 or below)."""


@dataclasses.dataclass(frozen=True)
class Root:
    """A periodic solution marked on the μ-plane (n = 4)."""

    mu: tuple[float, float]
    """(μ₁, μ₂) of the root."""
    r: float
    """Its cost r = ∫p dt."""
    rank: int
    """Its place when all roots are ranked by r (1 = cheapest)."""
    label: str | None = None
    """The dashboard's label when it is a listed solution (``S3``), else ``None``."""
    homotopy_class: int | None = None
    """Its class where one is defined (never for 4 links: then roots are marked by rank)."""


def mu_plane_figure(
    mu1: Sequence[float] | FloatArray,
    mu2: Sequence[float] | FloatArray,
    E: FloatArray,
    problem: Problem,
    *,
    roots: Sequence[Root] = (),
    selected: str | None = None,
    mu0: Sequence[float] | None = None,
    coarse: bool = False,
    note: str | None = None,
    request: int | None = None,
) -> go.Figure:
    """E(μ₁, μ₂) over the μ box of a 4-link arm as a heat map (log colour scale), with the roots.

    The n = 4 analogue of Fig. 2: θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17) with μ ∈ R², and
    E = Σ|θᵢ(t₁) − θᵢ(t₀)| (eq. 20) at each grid point; the periodic solutions are the
    points where E = 0 (dark). The colour is log₁₀ E (E below :data:`PLANE_FLOOR` drawn at
    it; failed shots are gaps). Homotopy classes are not defined for 4 links, so each root
    is marked by its rank in r (1 = cheapest), in its class colour only where a class is given.

    Args:
        mu1: Grid values of μ₁, shape (S₁,).
        mu2: Grid values of μ₂, shape (S₂,).
        E: E at the grid, shape (S₁, S₂), ``E[i, j]`` at (μ₁[i], μ₂[j]); NaN where a shot failed.
        problem: The problem (for the title).
        roots: The roots to mark (e.g. the catalog's).
        selected: Label of the selected solution, highlighted.
        mu0: The search's μ₀ = (μ₀,₁, μ₀,₂), marked with a cross.
        coarse: Whether this is the quick coarse grid (the finer catalog grid follows).
        note: A line under the title.
        request: Serial number of the request this answers (stored in ``layout.meta``).
    """
    x = np.asarray(mu1, dtype=float)
    y = np.asarray(mu2, dtype=float)
    values = np.asarray(E, dtype=float)
    if values.shape != (x.size, y.size):
        raise ValueError(f"E must have shape ({x.size}, {y.size}), got {values.shape}")
    logE = np.log10(np.maximum(values, PLANE_FLOOR))  # NaN stays NaN: a gap
    finite = logE[np.isfinite(logE)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
    ticks = np.arange(math.floor(lo), math.ceil(hi) + 1)
    step = max(1, math.ceil(len(ticks) / MAX_LOG_TICKS))
    ticks = ticks[::step]
    data: list[dict[str, Any]] = [
        {
            "type": "heatmap",
            "x": x,
            "y": y,
            "z": logE.T,
            "colorscale": "Viridis",
            "zmin": lo,
            "zmax": hi,
            "name": "log₁₀ E",
            "hovertemplate": "μ₁=%{x:.4g}<br>μ₂=%{y:.4g}<br>log₁₀ E=%{z:.2f}<extra></extra>",
            "colorbar": {
                "title": {"text": "E [rad]", "side": "right"},
                "tickvals": ticks.tolist(),
                "ticktext": [f"10<sup>{int(k)}</sup>" for k in ticks],
                "thickness": 12,
                "len": 0.9,
            },
        }
    ]
    ranked = sorted(roots, key=lambda q: q.rank)
    for q in ranked:
        chosen = q.label is not None and q.label == selected
        color = ROOT_EDGE if q.homotopy_class is None else class_color(q.homotopy_class)
        name = f"#{q.rank}{f' {q.label}' if q.label else ''}: μ=({q.mu[0]:.4g}, {q.mu[1]:.4g}), r={q.r:.4g}"
        data.append(
            {
                "type": "scatter",
                "x": [q.mu[0]],
                "y": [q.mu[1]],
                "mode": "markers+text",
                "name": name,
                "text": [str(q.rank)],
                "textposition": "top center",
                "textfont": {"size": 9, "color": "white"},
                "marker": {
                    "symbol": "circle",
                    "size": 14 if chosen else 8,
                    "color": SELECTED_ROOT_COLOR if chosen else "white",
                    "line": {"color": color, "width": 2.5 if chosen else 1.5},
                },
                "hovertext": [name],
                "hoverinfo": "text",
                "showlegend": False,
            }
        )
    data.append(
        {
            "type": "scatter",
            "x": [None],
            "y": [None],
            "mode": "markers",
            "name": "root (E = 0): its rank in r",
            "marker": {"color": "white", "size": 8, "line": {"color": ROOT_EDGE, "width": 1.5}},
        }
    )
    if selected is not None and any(q.label == selected for q in ranked):
        data.append(
            {
                "type": "scatter",
                "x": [None],
                "y": [None],
                "mode": "markers",
                "name": f"selected {selected}",
                "marker": {"color": SELECTED_ROOT_COLOR, "size": 12, "line": {"color": ROOT_EDGE, "width": 2}},
            }
        )
    if mu0 is not None:
        data.append(
            {
                "type": "scatter",
                "x": [float(mu0[0])],
                "y": [float(mu0[1])],
                "mode": "markers",
                "name": "μ₀",
                "marker": {"symbol": "x-thin", "size": 11, "color": "#ff4136", "line": {"width": 2, "color": "#ff4136"}},
            }
        )
    grid = f"{x.size}×{y.size}{' (coarse)' if coarse else ''}"
    sub = describe_inputs(problem) if note is None else note
    title = (
        f"E(μ₁, μ₂) on [−M<sub>m</sub>, M<sub>m</sub>]², {grid}: {len(ranked)} roots ranked by r"
        f"<br><span style='font-size:10px'>M<sub>m</sub>={problem.manipulability:.3g}, {sub}</span>"
    )
    meta = _meta(
        "plane",
        problem,
        request=request,
        samples=[int(x.size), int(y.size)],
        coarse=coarse,
        selected=selected,
        log_range=[lo, hi],
        roots=[{"mu": [float(q.mu[0]), float(q.mu[1])], "r": q.r, "rank": q.rank, "label": q.label} for q in ranked],
        classes="homotopy classes are not defined for 4 links: roots are marked by their rank in r",
    )
    layout = {
        "title": {"text": title, "font": {"size": 12}, "x": 0.01, "xanchor": "left", "y": 0.975, "yanchor": "top"},
        "font": FONT,
        "margin": {**MARGIN, "b": 70, "r": 10},
        "paper_bgcolor": "white",
        "plot_bgcolor": "white",
        "xaxis": {"title": {"text": "μ₁ [rad/s]"}, "range": [float(x[0]), float(x[-1])], "constrain": "domain"},
        "yaxis": {"title": {"text": "μ₂ [rad/s]"}, "range": [float(y[0]), float(y[-1])], "scaleanchor": "x", "scaleratio": 1},
        "legend": {"orientation": "h", "x": 0.0, "y": -0.3, "yanchor": "top", "font": {"size": 10}},
        "meta": meta,
        "hovermode": "closest",
    }
    return go.Figure(data=data, layout=layout, _validate=VALIDATE)


LOOP_PAIRS = ((2, 1), (3, 2))
"""The two projections of the 4-link joint loops, as (across, up) indices of θ: θ₃–θ₂ and θ₄–θ₃."""


def joint_loops_figure(
    problem: Problem,
    solutions: Sequence[Solution],
    *,
    selected: str | None = None,
    compare: str | None = None,
    point: Sequence[float] | None = None,
    compare_point: Sequence[float] | None = None,
    time: float | None = None,
    request: int | None = None,
) -> go.Figure:
    """The joint loops of a 4-link arm's solutions: θ₃ vs θ₂ and θ₄ vs θ₃ side by side.

    The n = 4 analogue of the θ₃–θ₂ phase portrait (Fig. 4). The tip distance of the
    arm depends only on the relative angles θ₂, θ₃, θ₄ (θ₁ turns the whole arm), so a
    periodic solution is a closed loop in the (θ₂, θ₃, θ₄) torus; the left panel is its
    projection onto the plane of Fig. 4 (θ₃ across, θ₂ up), the right one onto
    (θ₄ across, θ₃ up), which shows what the fourth joint does. The two share θ₃, so
    together they fix the loop. Angles are wrapped to (−π, π]; a loop is broken where
    it crosses ±π.

    Args:
        problem: The problem (4 links).
        solutions: The solutions (with ``theta`` of shape (T, 4)).
        selected: Label of the solution drawn bold (the others faded).
        compare: Label of a compared solution (dashed).
        point: θ(t) of the selected solution at the playback time, shape (4,).
        compare_point: θ(t) of the compared solution at that time.
        time: The playback time t (for the legend).
        request: Serial number of the request this answers (stored in ``layout.meta``).
    """
    data: list[dict[str, Any]] = []
    drawn = [s for s in solutions if s.theta is not None and s.theta.shape[1] >= 4]
    order = {s.label: k for k, s in enumerate(sorted(drawn, key=lambda s: s.r), start=1)}
    for panel, (a, b) in enumerate(LOOP_PAIRS, start=1):
        axes = {"xaxis": "x" if panel == 1 else "x2", "yaxis": "y" if panel == 1 else "y2"}
        for sol in drawn:
            assert sol.theta is not None
            focus = sol.label == selected
            compared = sol.label == compare and not focus
            faded = selected is not None and not focus and not compared
            x, y = _broken(sol.theta[:, a], sol.theta[:, b])
            data.append(
                {
                    "type": "scatter",
                    **axes,
                    "x": x,
                    "y": y,
                    "mode": "lines",
                    "name": f"#{order[sol.label]} {sol.label} (r={sol.r:.4g})",
                    "legendgroup": sol.label,
                    "showlegend": panel == 1 and (focus or compared or (selected is None and order[sol.label] <= 4)),
                    "line": {
                        "color": class_color(sol.homotopy_class) if sol.homotopy_class is not None else "#1f77b4",
                        "width": 4 if focus else 2 if compared else 1.2,
                        "dash": "dash" if compared else "solid",
                    },
                    "opacity": 0.25 if faded else 1.0,
                    "hovertext": f"{sol.label}: rank {order[sol.label]} in r",
                    "hoverinfo": "text",
                }
            )
        th0 = wrap_angle(problem.theta0)
        data.append(
            {
                "type": "scatter",
                **axes,
                "x": [th0[a]],
                "y": [th0[b]],
                "mode": "markers",
                "name": "θ(t₀)",
                "showlegend": panel == 1,
                "legendgroup": "theta0",
                "marker": {"symbol": "diamond", "size": 9, "color": "#111"},
            }
        )
        for p, name, marker in (
            (point, "θ(t)" if time is None else f"θ(t), t={time:.2f}", {"size": 11, "color": "#f1c40f"}),
            (compare_point, f"{compare} at t" if compare else "compared θ(t)", {"size": 9, "color": "white"}),
        ):
            if p is None:
                continue
            w = wrap_angle(np.asarray(p, dtype=float))
            data.append(
                {
                    "type": "scatter",
                    **axes,
                    "x": [float(w[a])],
                    "y": [float(w[b])],
                    "mode": "markers",
                    "name": name,
                    "legendgroup": name,
                    "showlegend": panel == 1,
                    "marker": {**marker, "line": {"color": "#111", "width": 1.5}},
                }
            )
    sym = "₁₂₃₄"
    faint = sum(1 for s in drawn if s.label not in (selected, compare)) if selected is not None else 0
    others = f"; {faint} more faint" if faint else ""
    layout: dict[str, Any] = {
        "title": {
            "text": f"Joint loops (4 links): θ₃–θ₂ (as Fig. 4) and θ₄–θ₃{others}"
            f"<br><span style='font-size:10px'>{describe_inputs(problem)}</span>",
            "font": {"size": 12},
            "x": 0.01,
            "xanchor": "left",
            "y": 0.975,
            "yanchor": "top",
        },
        "font": FONT,
        "margin": {**MARGIN, "b": 70},
        "paper_bgcolor": "white",
        "plot_bgcolor": "white",
        "legend": {"orientation": "h", "x": 0.0, "y": -0.3, "yanchor": "top", "font": {"size": 10}},
        "hovermode": "closest",
    }
    for panel, (a, b) in enumerate(LOOP_PAIRS, start=1):
        suffix = "" if panel == 1 else "2"
        domain = [0.0, 0.46] if panel == 1 else [0.54, 1.0]
        layout[f"xaxis{suffix}"] = {
            "domain": domain,
            "title": {"text": f"θ{sym[a]} [rad]"},
            "range": [-math.pi, math.pi],
            "gridcolor": GRID,
            "anchor": f"y{suffix}",
            **PI_TICKS,
        }
        layout[f"yaxis{suffix}"] = {
            "title": {"text": f"θ{sym[b]} [rad]"},
            "range": [-math.pi, math.pi],
            "gridcolor": GRID,
            "anchor": f"x{suffix}",
            "scaleanchor": f"x{suffix}",
            "scaleratio": 1,
            **PI_TICKS,
        }
    layout["meta"] = _meta(
        "loops",
        problem,
        request=request,
        pairs=[[f"theta{a + 1}", f"theta{b + 1}"] for a, b in LOOP_PAIRS],
        selected=selected,
        compare=compare,
        point=None if point is None else [float(v) for v in point],
        time=time,
        ranks=order,
    )
    return go.Figure(data=data, layout=layout, _validate=VALIDATE)


WORKSPACE_SAMPLES = 721
"""Points of the task's path in :func:`workspace_figure`."""
CRITICAL_COLOR = "#8e44ad"
"""Colour of the critical radii |l₁ ± l₂ ± l₃| in :func:`workspace_figure`."""


def workspace_figure(arm: Arm, task: Task, *, title: str | None = None) -> go.Figure:
    """The fiber-topology picture: the reachable annulus, the critical radii |l₁ ± l₂ ± l₃| (3 links)
    as circles about the base, and the task's path over them, with its start, its direction and
    the points where it crosses a critical radius (there the self-motion fiber changes shape and
    homotopy classes are not defined)."""
    spec = _Spec()
    inner, outer = arm.reach
    a = np.linspace(0.0, 2.0 * math.pi, 361)
    circles: list[tuple[float, str, str, str]] = [(outer, "reach l₁+…+lₙ", "#444444", "solid")]
    if inner > 0:
        circles.append((inner, "inner edge of the workspace", "#444444", "solid"))
    if arm.n == 3:
        for d in critical_distances(arm)[1:]:
            if d > 0 and not any(abs(d - c[0]) <= 1e-12 * outer for c in circles):
                circles.append((float(d), f"critical radius {d:.4g}", CRITICAL_COLOR, "dash"))
    for radius, name, color, dash in circles:
        spec.trace(
            x=radius * np.cos(a),
            y=radius * np.sin(a),
            mode="lines",
            name=name,
            line={"color": color, "dash": dash, "width": 1.2},
            hoverinfo="name",
        )
    t = np.linspace(task.t0, task.t1, WORKSPACE_SAMPLES)
    x = task.position(t)
    spec.trace(
        x=x[:, 0],
        y=x[:, 1],
        mode="lines",
        name=f"task {task.describe()}",
        line={"color": "#1f77b4", "width": 2.5},
        customdata=t,
        hovertemplate="t = %{customdata:.4f}<br>x = (%{x:.4f}, %{y:.4f})<extra></extra>",
    )
    start = task.start_point
    spec.trace(x=[start[0]], y=[start[1]], mode="markers", name="start x(t₀)", marker={"color": "#1f77b4", "size": 9})
    k = max(1, WORKSPACE_SAMPLES // 12)
    spec.annotations.append(
        {"x": x[k, 0], "y": x[k, 1], "ax": x[k - 1, 0], "ay": x[k - 1, 1], "xref": "x", "yref": "y", "axref": "x",
         "ayref": "y", "showarrow": True, "arrowhead": 3, "arrowsize": 1.5, "arrowcolor": "#1f77b4", "text": ""}
    )  # fmt: skip
    crossings = [(d, tc) for d, _, color, _ in circles if color == CRITICAL_COLOR for tc in task.crossings(d)]
    if crossings:
        pts = task.position(np.array([tc for _, tc in crossings]))
        spec.trace(
            x=pts[:, 0],
            y=pts[:, 1],
            mode="markers",
            name="crosses a critical radius",
            marker={"color": CRITICAL_COLOR, "size": 8, "symbol": "x"},
            text=[f"|x| = {d:.4g} at t = {tc:.4f}" for d, tc in crossings],
            hoverinfo="text",
        )
    spec.trace(x=[0.0], y=[0.0], mode="markers", name="base", marker={"color": "#444444", "size": 7, "symbol": "square"})
    spec.set("x", 1, title="x [length]", scaleanchor="y", scaleratio=1, zeroline=False)
    spec.set("y", 1, title="y [length]", zeroline=False)
    lengths = ",".join(f"{v:g}" for v in arm.lengths)
    heading = title or "Workspace, critical radii and the task"
    full = f"{heading}<br><span style='font-size:10px'>l=({lengths}); task {task.describe()}</span>"
    meta = _meta("workspace", None, task=task.spec(), crossings=[[d, tc] for d, tc in crossings], valid=True)
    return spec.figure(full, meta, legend_y=-0.2, per_row=2)
