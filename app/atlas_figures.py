"""Plotly figures of an atlas over tasks: pure functions from :class:`app._atlas.AtlasData` to figures.

The plane is the task's (C, R): x = centre C, y = radius R of the circle (eq. 24).
Over the heat maps every figure draws where the task's geometry changes:

- the **workspace limits**: the circle's farthest point |C| + R reaches the reach
  l₁ + l₂ + l₃ (R = l₁ + l₂ + l₃ − |C|), and, if the arm has an unreachable inner
  disc, its nearest point |C| − R reaches it;
- the **critical distances** d = |l₁ ± l₂ ± l₃| of the tip distance: the circle's
  nearest point reaches d (R = |C| − d) or its farthest point does (R = d − |C|).
  Between such lines the fibers keep their topology along the task.

Fold curves: where a class's count changes between grid neighbours, ``track`` located
a fold (``folds`` of ``atlas --json``, the dataset's ``folds.json``): a point on a grid
edge (R or C at a value, the other at its grid value). :func:`fold_curves` joins the
folds of one class into curves across grid cells the way marching squares joins the
crossings of a contour: each cell (four neighbouring grid points) links the folds on its
edges in pairs, nearest μ first (a fold curve is a curve in (R, C, μ), so its μ moves
continuously); the links chain into polylines through shared folds. They are drawn as a
white line with a black casing, which reads on every colour scale used here.

None of this imports viser or dask; a dashboard tab can show these figures as they are.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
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
FOLD_COLOR = "#ffffff"
"""Fold curves and markers (drawn over a black casing, so they read on every colour scale)."""
FOLD_CASING = "#000000"
"""The casing under the fold curves."""
FOLD_MATCH = 1e-6
"""Two folds of one class on one grid edge closer than this in the parameter are one fold."""
Fold = Mapping[str, Any]
"""A fold record: ``homotopy_class``, ``param`` (radius/center), ``value``, ``radius``, ``center``, ``mu``."""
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


def _edge(fold: Fold, radii: FloatArray, centers: FloatArray) -> tuple[str, int, int] | None:
    """The grid edge a fold lies on: (param, i, j), the edge from point (i, j) to (i + 1, j) along R or to
    (i, j + 1) along C; None if it lies on no edge of this grid."""
    r, c = float(fold["radius"]), float(fold["center"])
    along, fixed, fixed_axis, moving = (radii, c, centers, r) if fold["param"] == "radius" else (centers, r, radii, c)
    k = np.flatnonzero(np.isclose(fixed_axis, fixed, rtol=0.0, atol=1e-9))
    if k.size != 1 or along.size < 2:
        return None
    i = int(np.searchsorted(along, moving)) - 1
    if not 0 <= i < along.size - 1 or not along[i] <= moving <= along[i + 1]:
        return None
    return (str(fold["param"]), i, int(k[0])) if fold["param"] == "radius" else (str(fold["param"]), int(k[0]), i)


def _cells(edge: tuple[str, int, int], n_r: int, n_c: int) -> list[tuple[int, int]]:
    """The grid cells (i, j) = [R_i, R_i+1] × [C_j, C_j+1] that have ``edge`` as a side."""
    param, i, j = edge
    near = [(i, j - 1), (i, j)] if param == "radius" else [(i - 1, j), (i, j)]
    return [(a, b) for a, b in near if 0 <= a < n_r - 1 and 0 <= b < n_c - 1]


def fold_curves(
    folds: Sequence[Fold], radii: Sequence[float] | FloatArray, centers: Sequence[float] | FloatArray, klass: int
) -> list[list[Fold]]:
    """The folds of class ``klass`` joined into curves across the grid radii × centers.

    In every grid cell the folds on its edges are linked in pairs, nearest μ first (a
    cell with an odd number keeps one unlinked: a curve ends there); links sharing a
    fold chain into one curve. Folds that lie on no edge of this grid stay single.
    Duplicates (one fold found from both ends of a grid edge) are dropped.

    Returns:
        The curves, each the folds in order along it (a single fold is a curve of one).
    """
    r_axis, c_axis = np.unique(np.asarray(radii, dtype=float)), np.unique(np.asarray(centers, dtype=float))
    mine: list[Fold] = []
    edges: list[tuple[str, int, int] | None] = []
    for f in sorted(
        (f for f in folds if int(f["homotopy_class"]) == klass), key=lambda f: (f["param"], f["radius"], f["center"])
    ):
        edge = _edge(f, r_axis, c_axis)
        if any(
            e == edge
            and g["param"] == f["param"]
            and abs(float(g["value"]) - float(f["value"])) <= FOLD_MATCH
            and abs(float(g["mu"]) - float(f["mu"])) <= 1e-3 * max(1.0, abs(float(f["mu"])))
            for g, e in zip(mine, edges, strict=True)
        ):
            continue
        mine.append(f)
        edges.append(edge)
    by_cell: dict[tuple[int, int], list[int]] = {}
    for n, edge in enumerate(edges):
        if edge is not None:
            for cell in _cells(edge, r_axis.size, c_axis.size):
                by_cell.setdefault(cell, []).append(n)
    links: dict[int, list[int]] = {n: [] for n in range(len(mine))}
    for cell in sorted(by_cell):
        free = list(by_cell[cell])
        pairs = sorted(
            ((abs(float(mine[a]["mu"]) - float(mine[b]["mu"])), a, b) for x, a in enumerate(free) for b in free[x + 1 :]),
        )
        used: set[int] = set()
        for _, a, b in pairs:
            if a in used or b in used or edges[a] == edges[b] or b in links[a]:
                continue
            used.update((a, b))
            links[a].append(b)
            links[b].append(a)
    curves: list[list[Fold]] = []
    seen: set[int] = set()
    # open curves from their ends first, then closed loops from any fold
    for start in [n for n in links if len(links[n]) < 2] + list(links):
        if start in seen:
            continue
        path, prev, here = [start], -1, start
        seen.add(start)
        while True:
            nxt = [m for m in links[here] if m != prev and m not in seen]
            if not nxt:
                break
            prev, here = here, nxt[0]
            seen.add(here)
            path.append(here)
        curves.append([mine[n] for n in path])
    return curves


def _folds(folds: Sequence[Fold], radii: FloatArray, centers: FloatArray, klass: int | None) -> list[go.Scatter]:
    """The fold curves of class ``klass`` (every class if None): a white line on a black casing, with hover."""
    traces: list[go.Scatter] = []
    classes = sorted({int(f["homotopy_class"]) for f in folds}) if klass is None else [klass]
    for k in classes:
        curves = fold_curves(folds, radii, centers, k)
        if not curves:
            continue
        x: list[float | None] = []
        y: list[float | None] = []
        text: list[str] = []
        for curve in curves:
            for f in curve:
                x.append(float(f["center"]))
                y.append(float(f["radius"]))
                text.append(
                    f"fold of {class_label(k)}<br>R = {float(f['radius']):.7g}<br>C = {float(f['center']):.7g}"
                    f"<br>μ = {float(f['mu']):.5g}"
                )
            x.append(None)
            y.append(None)
            text.append("")
        group = f"folds {k}"
        common = {"x": x, "y": y, "legendgroup": group, "connectgaps": False}
        traces.append(
            go.Scatter(
                **common,
                mode="lines+markers",
                line={"color": FOLD_CASING, "width": 5},
                marker={"color": FOLD_CASING, "size": 10},
                hoverinfo="skip",
                showlegend=False,
                name=f"folds of {class_label(k)} (casing)",
            )
        )
        traces.append(
            go.Scatter(
                **common,
                mode="lines+markers",
                line={"color": FOLD_COLOR, "width": 2},
                marker={"color": FOLD_COLOR, "size": 6, "symbol": "diamond"},
                text=text,
                hovertemplate="%{text}<extra></extra>",
                name=f"folds of {class_label(k)}",
                meta={"kind": "folds", "class": k, "curves": len(curves)},
            )
        )
    return traces


def _figure(
    data: AtlasData,
    z_values: FloatArray,
    *,
    title: str,
    colorbar: str,
    kind: str,
    folds: Sequence[Fold],
    klass: int | None = None,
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
    fig = go.Figure([heatmap, *_lines(data, radii, centers), *_folds(folds, radii, centers, klass)])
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


def count_figure(data: AtlasData, klass: int | None = None, *, folds: Sequence[Fold] = ()) -> go.Figure:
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
        klass=klass,
        heat={"colorscale": "Viridis", "zmin": 0},
        text=text,
        meta={"class": klass},
    )


def optimum_figure(data: AtlasData, klass: int, *, folds: Sequence[Fold] = ()) -> go.Figure:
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
        klass=klass,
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


def class_figures(data: AtlasData, *, folds: Sequence[Fold] = ()) -> dict[str, go.Figure]:
    """Every figure of the atlas by name: status, all-class count, and per class its count and r*."""
    out = {"status": status_figure(data), "count": count_figure(data, folds=folds)}
    for k in data.classes():
        out[f"count {k:+d}"] = count_figure(data, k, folds=folds)
        out[f"optimum {k:+d}"] = optimum_figure(data, k, folds=folds)
    return out


def atlas_html(data: AtlasData, *, folds: Sequence[Fold] = ()) -> str:
    """Every figure of :func:`class_figures` on one stand-alone HTML page (plotly.js embedded once)."""
    parts = []
    for n, fig in enumerate(class_figures(data, folds=folds).values()):
        parts.append(fig.to_html(include_plotlyjs=n == 0, full_html=False, default_width="100%", default_height="620px"))
    title = html.escape(f"redundancy-lab atlas: {data.spec.describe()}")
    body = "\n".join(f'<div style="max-width:900px;margin:auto">{p}</div>' for p in parts)
    return f'<!DOCTYPE html>\n<html><head><meta charset="utf-8"><title>{title}</title></head><body>\n{body}\n</body></html>\n'
