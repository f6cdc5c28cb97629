"""Plotly figures of an atlas over tasks: pure functions from :class:`app._atlas.AtlasData` to figures.

The plane is the task's (C, R): x = centre C, y = radius R of the circle (eq. 24).
Over the heat maps every figure draws where the task's geometry changes:

- the **workspace limits**: the circle's farthest point |C| + R reaches the reach
  l₁ + l₂ + l₃ (R = l₁ + l₂ + l₃ − |C|), and, if the arm has an unreachable inner
  disc, its nearest point |C| − R reaches it;
- the **critical distances** d = |l₁ ± l₂ ± l₃| of the tip distance: the circle's
  nearest point reaches d (R = |C| − d) or its farthest point does (R = d − |C|).
  Between such lines the fibers keep their topology along the task.

Fold curves (where a class's count changes, located by ``track``) are drawn from the
``folds`` argument when given; the atlas does not compute them yet.

None of this imports viser or dask; a dashboard tab can show these figures as they are.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go
from numpy.typing import NDArray

from redundancy_lab.core import Arm, cost_unit, critical_distances

from ._atlas import AtlasData
from .figures import class_color, class_label

FloatArray = NDArray[np.float64]

LIMIT_COLOR = "#111111"
"""Workspace limits."""
CRITICAL_COLOR = "#7f7f7f"
"""Critical distances."""
FOLD_COLOR = "#e31a1c"
"""Fold markers."""
STATUS_CODES = {"reachable": 0, "topology_change": 1, "unreachable": 2}
"""Heat-map value of each workspace status."""
STATUS_COLORS = ("#d9f0d3", "#fee8c8", "#d9d9d9")
"""Colour of each status (reachable, topology change, unreachable)."""


def grid(data: AtlasData, values: Sequence[float] | FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(radii (NR,), centers (NC,), Z (NR, NC)): per-point ``values`` on the (R, C) grid, NaN where no point."""
    radii = np.unique(data.radius)
    centers = np.unique(data.center)
    z = np.full((radii.size, centers.size), np.nan)
    z[np.searchsorted(radii, data.radius), np.searchsorted(centers, data.center)] = np.asarray(values, dtype=float)
    return radii, centers, z


def _arm(data: AtlasData) -> Arm:
    return Arm.create(data.spec.links, data.spec.masses)


def _lines(data: AtlasData, radii: FloatArray, centers: FloatArray) -> list[go.Scatter]:
    """Workspace limits and critical distances over the plotted (C, R) range."""
    arm = _arm(data)
    inner, outer = arm.reach
    pad_c = 0.5 * (centers[-1] - centers[0]) / max(1, centers.size - 1) if centers.size > 1 else 0.5
    c = np.linspace(centers[0] - pad_c, centers[-1] + pad_c, 401)
    r_lo = 0.0
    r_hi = radii[-1] + (0.5 * (radii[-1] - radii[0]) / max(1, radii.size - 1) if radii.size > 1 else 0.5)
    traces: list[go.Scatter] = []

    def add(r: FloatArray, name: str, color: str, dash: str, group: str, show: bool) -> None:
        r = np.where((r >= r_lo) & (r <= r_hi), r, np.nan)
        if not np.any(np.isfinite(r)):
            return
        traces.append(
            go.Scatter(
                x=c,
                y=r,
                mode="lines",
                name=name,
                legendgroup=group,
                showlegend=show,
                line={"color": color, "dash": dash, "width": 1.5},
                hoverinfo="name",
            )
        )

    add(outer - np.abs(c), f"workspace limit |x| = {outer:g}", LIMIT_COLOR, "solid", "limit", True)
    if inner > 0:
        add(np.abs(c) - inner, f"workspace limit |x| = {inner:g}", LIMIT_COLOR, "solid", "limit-inner", True)
    for d in sorted(float(v) for v in critical_distances(arm)):
        if not (inner < d < outer):
            continue
        name = f"critical distance {d:g}"
        add(np.abs(c) - d, name, CRITICAL_COLOR, "dash", f"crit-{d:g}", True)
        add(d - np.abs(c), name, CRITICAL_COLOR, "dash", f"crit-{d:g}", False)
    return traces


def _folds(folds: Sequence[tuple[float, float]]) -> list[go.Scatter]:
    if not folds:
        return []
    c, r = zip(*folds, strict=True)
    return [go.Scatter(x=list(c), y=list(r), mode="markers", name="folds", marker={"color": FOLD_COLOR, "size": 6})]


def _figure(
    data: AtlasData,
    z_values: FloatArray,
    *,
    title: str,
    colorbar: str,
    kind: str,
    folds: Sequence[tuple[float, float]],
    heat: dict[str, Any] | None = None,
    text: list[list[str]] | None = None,
    meta: dict[str, Any] | None = None,
) -> go.Figure:
    radii, centers, z = grid(data, z_values)
    options: dict[str, Any] = {
        "colorbar": {"title": {"text": colorbar}},
        "hovertemplate": "C = %{x:.4g}<br>R = %{y:.4g}<br>" + colorbar + " = %{z}<extra></extra>",
        **(heat or {}),
    }
    heatmap = go.Heatmap(x=centers, y=radii, z=z, **options)
    if text is not None:
        heatmap.update(text=text, hovertemplate="C = %{x:.4g}<br>R = %{y:.4g}<br>%{text}<extra></extra>")
    fig = go.Figure([heatmap, *_lines(data, radii, centers), *_folds(folds)])
    fig.update_layout(
        title={"text": f"{title}<br><sup>{data.spec.describe()}; {len(data)} tasks</sup>"},
        xaxis={"title": {"text": "circle centre C"}},
        yaxis={"title": {"text": "circle radius R"}, "rangemode": "tozero"},
        legend={"orientation": "h", "y": -0.18},
        margin={"l": 58, "r": 14, "t": 66, "b": 44},
        meta={"kind": kind, "points": len(data), **(meta or {})},
    )
    if radii.size:
        fig.update_yaxes(range=[0.0, float(radii[-1]) + (float(radii[-1] - radii[0]) / max(1, radii.size - 1) or 0.5)])
    return fig


def _no_catalog(data: AtlasData) -> NDArray[np.bool_]:
    return np.array([reason is not None for reason in data.catalog_reason], dtype=bool)


def count_figure(data: AtlasData, klass: int | None = None, *, folds: Sequence[tuple[float, float]] = ()) -> go.Figure:
    """Heat map of the number of periodic solutions (of class ``klass``, or all) over (C, R).

    Points without a catalog (outside the workspace, fibers that change topology, no
    start) are left blank; hovering names the reason.
    """
    counts = data.counts(klass).astype(float)
    blank = _no_catalog(data)
    counts[blank] = np.nan
    radii, centers, _ = grid(data, counts)
    text = [["" for _ in centers] for _ in radii]
    for i, (r, c) in enumerate(zip(data.radius, data.center, strict=True)):
        a, b = int(np.searchsorted(radii, r)), int(np.searchsorted(centers, c))
        text[a][b] = f"{data.status[i]}: {data.catalog_reason[i]}" if blank[i] else f"{int(counts[i])} solutions"
    label = "all classes" if klass is None else class_label(klass)
    return _figure(
        data,
        counts,
        title=f"Periodic solutions from the start, {label}",
        colorbar="solutions",
        kind="atlas-count",
        folds=folds,
        heat={"colorscale": "Viridis", "zmin": 0},
        text=text,
        meta={"class": klass},
    )


def optimum_figure(data: AtlasData, klass: int, *, folds: Sequence[tuple[float, float]] = ()) -> go.Figure:
    """Heat map of the class's periodic optimum r* over (C, R); blank where absent or not found (hover: why)."""
    r_star = data.optimum(klass)
    radii, centers, _ = grid(data, r_star)
    text = [["" for _ in centers] for _ in radii]
    reasons: dict[int, str | None] = {}
    for j in np.flatnonzero(data.optimum_class == klass):
        reasons[int(data.optimum_point[j])] = data.optimum_reason[j]
    for i, (r, c) in enumerate(zip(data.radius, data.center, strict=True)):
        a, b = int(np.searchsorted(radii, r)), int(np.searchsorted(centers, c))
        if math.isfinite(r_star[i]):
            text[a][b] = f"r* = {r_star[i]:.6g}"
        elif i in reasons:
            text[a][b] = f"not found: {reasons[i]}"
        else:
            text[a][b] = f"no {class_label(klass)} solution" + (f" ({data.catalog_reason[i]})" if data.catalog_reason[i] else "")
    unit = cost_unit(data.spec.cost)
    return _figure(
        data,
        r_star,
        title=f"Periodic optimum r* of {class_label(klass)}",
        colorbar=f"r* [{unit}]",
        kind="atlas-optimum",
        folds=folds,
        heat={"colorscale": [[0.0, "#ffffff"], [1.0, class_color(klass)]]},
        text=text,
        meta={"class": klass, "found": int(np.sum(np.isfinite(r_star)))},
    )


def status_figure(data: AtlasData) -> go.Figure:
    """The workspace status over (C, R): reachable, fibers change topology, unreachable."""
    codes = np.array([STATUS_CODES[s] for s in data.status], dtype=float)
    radii, centers, _ = grid(data, codes)
    text = [["" for _ in centers] for _ in radii]
    for i, (r, c) in enumerate(zip(data.radius, data.center, strict=True)):
        text[int(np.searchsorted(radii, r))][int(np.searchsorted(centers, c))] = data.status[i] + (
            f": {data.status_reason[i]}" if data.status_reason[i] else ""
        )
    scale = []
    for k, color in enumerate(STATUS_COLORS):
        scale += [[k / 3, color], [(k + 1) / 3, color]]
    return _figure(
        data,
        codes,
        title="Workspace status of the task",
        colorbar="status",
        kind="atlas-status",
        folds=(),
        heat={
            "colorscale": scale,
            "zmin": -0.5,
            "zmax": 2.5,
            "colorbar": {"title": {"text": "status"}, "tickvals": [0, 1, 2], "ticktext": list(STATUS_CODES)},
        },
        text=text,
    )


def class_figures(data: AtlasData, *, folds: Sequence[tuple[float, float]] = ()) -> dict[str, go.Figure]:
    """Every figure of the atlas by name: status, all-class count, and per class its count and r*."""
    out = {"status": status_figure(data), "count": count_figure(data, folds=folds)}
    for k in data.classes():
        out[f"count {k:+d}"] = count_figure(data, k, folds=folds)
        out[f"optimum {k:+d}"] = optimum_figure(data, k, folds=folds)
    return out
