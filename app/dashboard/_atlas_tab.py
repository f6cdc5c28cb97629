"""The plot panel's "Atlas" tab: an atlas over tasks (R, C), and moving the dashboard's task to one of its points.

The tab shows one dataset at a time: the bundled atlas of Task 1's neighbourhood (read
from its JSON form, so the core install needs no pyarrow) and, with
``redundancy-lab dashboard --atlas DIR``, the user's Parquet dataset (read by the atlas
loader, which needs the ``atlas`` extra, then checked column by column like the JSON
form: nothing in it is trusted). It draws the count or r* heat map of the chosen class
with the fold curves (:mod:`..atlas_figures`), the session's current task (an orange
star) and the chosen grid point (a black ring).

viser cannot pass a click on a plotly figure back to Python, so the point is chosen in
two number boxes, *atlas R* and *atlas C*, which snap to the dataset's grid, and moved
to with *Go to (R, C)*: that sets the Task folder's R and C and submits the inputs
exactly as typing them does (the search re-runs, followed solutions are tracked). It
refuses while the session's arm, cost or start differ from the dataset's (it says
which); *Use the atlas's arm, cost and start* switches the session to them. A point
outside the workspace is refused with its reason. For a dataset made with
``--start optimal`` the start differs from point to point: going there also sets the
start to that point's θ(t₀) (as a typed θ(t₀)).
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import plotly.graph_objects as go
import viser

from .. import figures
from .._atlas import AtlasSpec
from .._atlas_source import AtlasSource
from ..atlas_figures import count_figure, optimum_figure
from ._model import Inputs
from ._task_chooser import show_task
from ._text import escape_markdown as md

if TYPE_CHECKING:
    from ._session import Session

MAPS = ("solution count", "r* (class optimum)")
"""The heat maps offered."""
ALL = "all classes"
"""Class chooser entry of the count over every class."""
TASK_COLOR = "#ff7f00"
"""The current task's star."""
CHOSEN_COLOR = "#000000"
"""The chosen grid point's ring."""
TOL = 1e-9
"""Link lengths, masses and θ₁ agree with the dataset's to this."""


def differences(spec: AtlasSpec, inputs: Inputs) -> list[str]:
    """What about the session's arm, cost and start differs from the dataset's (empty: they match).

    The masses count only for the kinetic-energy cost; a dataset made with the optimal
    start has a start of its own at each point (going there sets it), so its start is not compared.
    """
    out: list[str] = []

    def vec(v: Sequence[float]) -> str:
        return "(" + ", ".join(f"{x:g}" for x in v) + ")"

    if inputs.task or inputs.time_law != "constant" or inputs.clockwise:
        way = ", ".join(w for w, on in (("clockwise", inputs.clockwise), (inputs.time_law, inputs.time_law != "constant")) if on)
        here = (inputs.task or "the circle about (C, 0)") + (f" ({way})" if way else "")
        out.append(f"task {here} here, the circle about (C, 0) at constant speed counter-clockwise in the atlas")
    lengths = tuple(float(v) for v in inputs.lengths)
    if len(lengths) != len(spec.links) or not np.allclose(lengths, spec.links, atol=TOL, rtol=0):
        out.append(f"link lengths {vec(lengths)} here, {vec(spec.links)} in the atlas")
    if inputs.cost != spec.cost:
        out.append(f"cost {inputs.cost} here, {spec.cost} in the atlas")
    masses = tuple(float(v) for v in inputs.masses)
    if spec.cost == "kinetic" and (len(masses) != len(spec.masses) or not np.allclose(masses, spec.masses, atol=TOL, rtol=0)):
        out.append(f"masses {vec(masses)} here, {vec(spec.masses)} in the atlas")
    if not spec.start.optimal:
        start, want = inputs.start, f"θ₁ = {spec.start.theta1:.6g}, elbow {spec.start.elbow}"
        if start.mode != "theta1":
            how = {"fiber": "the fiber coordinate s", "theta0": "a typed θ(t₀)"}.get(start.mode, start.mode)
            out.append(f"start set by {how} here, by {want} in the atlas")
        elif abs(start.theta1 - spec.start.theta1) > TOL or start.elbow != spec.start.elbow:
            out.append(f"start θ₁ = {start.theta1:.6g}, elbow {start.elbow} here, {want} in the atlas")
    return out


def snap(values: np.ndarray, x: float) -> float:
    """The grid value nearest x."""
    return float(values[int(np.argmin(np.abs(values - x)))])


@dataclasses.dataclass(frozen=True)
class AtlasControls:
    """The handles of the tab."""

    dataset: viser.GuiDropdownHandle[str]
    """Which dataset."""
    kind: viser.GuiDropdownHandle[str]
    """Which heat map (count or r*)."""
    klass: viser.GuiDropdownHandle[str]
    """Which class."""
    figure: viser.GuiPlotlyHandle
    """The heat map with the fold curves, the current task and the chosen point."""
    radius: viser.GuiNumberHandle[float]
    """R of the chosen grid point (snapped to the grid)."""
    center: viser.GuiNumberHandle[float]
    """C of the chosen grid point (snapped to the grid)."""
    go: viser.GuiButtonHandle
    """Move the dashboard's task to the chosen point."""
    switch: viser.GuiButtonHandle
    """Switch the session to the dataset's arm, cost and start (shown while they differ)."""
    info: viser.GuiMarkdownHandle
    """The dataset, what differs from the session, the chosen point's classes and r*."""
    message: viser.GuiMarkdownHandle
    """The last go's outcome."""


def _user(event: viser.GuiEvent) -> bool:
    return event.client is not None


class AtlasTab:
    """The Atlas tab of one session.

    Args:
        session: The tab's session (its controls, inputs and engine).
        panel: The plot panel to add the tab to.
        sources: The datasets offered (the first is shown first).
    """

    def __init__(self, session: Session, panel: Any, sources: Sequence[AtlasSource]) -> None:
        self.session = session
        self.sources = list(sources)
        self._lock = threading.RLock()
        self._figures: dict[tuple[int, str, str], go.Figure] = {}
        self._drawn_task: tuple[float, float] | None = None
        self.renders = 0
        """Figures sent (for tests)."""
        gui = session.client.gui
        names = [s.name for s in self.sources] or ["none"]
        with session.client.atomic(), panel.add_tab("Atlas", viser.Icon.LAYOUT_GRID):
            gui.add_markdown(
                "An atlas of periodic solutions over tasks (R, C). Choose a grid point and go there: the Task folder's "
                "R and C move to it."
            )
            dataset = gui.add_dropdown("atlas", names, initial_value=names[0], hint="the dataset shown")
            kind = gui.add_dropdown("map", MAPS, initial_value=MAPS[0], hint="number of periodic solutions, or a class's r*")
            klass = gui.add_dropdown("class", (ALL,), initial_value=ALL, hint="homotopy class of the map")
            figure = gui.add_plotly(
                figures.placeholder_figure("atlas", "Atlas", "no dataset"), config=figures.PLOT_CONFIG, aspect=0.95
            )
            radius = gui.add_number("atlas R", 1.0, step=0.0001, hint="R of the grid point to go to (snaps to the grid)")
            center = gui.add_number("atlas C", 6.0, step=0.0001, hint="C of the grid point to go to (snaps to the grid)")
            go_button = gui.add_button("Go to (R, C)", color="blue", hint="move the dashboard's task there")
            switch = gui.add_button(
                "Use the atlas's arm, cost and start", visible=False, hint="set the session's arm, cost and start to the atlas's"
            )
            info = gui.add_markdown("")
            message = gui.add_markdown("", visible=False)
        self.ui = AtlasControls(dataset, kind, klass, figure, radius, center, go_button, switch, info, message)
        self._wire()
        if self.sources:
            self._dataset_changed()
        else:
            info.content = "No atlas dataset could be read."

    # Wiring. ------------------------------------------------------------------------------

    def _wire(self) -> None:
        u = self.ui
        u.dataset.on_update(lambda event: self._dataset_changed() if _user(event) else None)
        u.kind.on_update(lambda event: self.render() if _user(event) else None)
        u.klass.on_update(lambda event: self.render() if _user(event) else None)
        for handle in (u.radius, u.center):
            handle.on_update(lambda event: self._snap_chosen() if _user(event) else None)
        u.go.on_click(lambda event: self.go())
        u.switch.on_click(lambda event: self.switch())

    @property
    def source(self) -> AtlasSource | None:
        """The dataset shown."""
        names = [s.name for s in self.sources]
        name = str(self.ui.dataset.value)
        return self.sources[names.index(name)] if name in names else None

    def _dataset_changed(self) -> None:
        with self._lock:
            src = self.source
            if src is None:
                return
            options = (ALL, *(figures.class_label(k) for k in src.data.classes()))
            self.ui.klass.options = options
            if self.ui.klass.value not in options:
                self.ui.klass.value = ALL
            radii, centers = src.axes()
            inputs = self.session.engine.state.inputs
            for handle, axis, now in ((self.ui.radius, radii, inputs.radius), (self.ui.center, centers, inputs.center)):
                handle.min, handle.max = float(axis[0]), float(axis[-1])
                handle.value = snap(axis, float(now))
            self.render()

    def _snap_chosen(self) -> None:
        with self._lock:
            src = self.source
            if src is None:
                return
            for handle, axis in zip((self.ui.radius, self.ui.center), src.axes(), strict=True):
                v = snap(axis, float(handle.value))
                if v != handle.value:
                    handle.value = v
            self.render()

    def chosen(self) -> tuple[float, float]:
        """The chosen grid point (R, C)."""
        src = self.source
        r, c = float(self.ui.radius.value), float(self.ui.center.value)
        if src is None:
            return r, c
        radii, centers = src.axes()
        return snap(radii, r), snap(centers, c)

    # Rendering. ---------------------------------------------------------------------------

    def _class(self, src: AtlasSource) -> tuple[int | None, str | None]:
        """(class of the map, a note when r* was asked of all classes)."""
        label = str(self.ui.klass.value)
        classes = src.data.classes()
        by_label = {figures.class_label(k): k for k in classes}
        klass = by_label.get(label)
        if str(self.ui.kind.value) == MAPS[1] and klass is None:
            if not classes:
                return None, "no class has an optimum in this atlas"
            klass = min(classes, key=lambda k: (abs(k), k))
            return klass, f"r* is per class: {figures.class_label(klass)} shown (choose another in *class*)"
        return klass, None

    def _base(self, index: int, src: AtlasSource) -> tuple[go.Figure, str | None]:
        klass, note = self._class(src)
        key = (index, str(self.ui.kind.value), str(klass))
        if key not in self._figures:
            if str(self.ui.kind.value) == MAPS[1] and klass is not None:
                fig = optimum_figure(src.data, klass, folds=src.folds)
            else:
                fig = count_figure(src.data, klass, folds=src.folds)
            fig.update_layout(font=figures.FONT, height=None)
            self._figures[key] = fig
        return self._figures[key], note

    def figure(self) -> go.Figure | None:
        """The heat map as the tab shows it now (with the current task and the chosen point)."""
        src = self.source
        if src is None:
            return None
        base, _ = self._base(self.sources.index(src), src)
        fig = go.Figure(base)
        inputs = self.session.engine.state.inputs
        task = (float(inputs.radius), float(inputs.center))
        chosen = self.chosen()
        fig.add_trace(
            go.Scatter(
                x=[chosen[1]],
                y=[chosen[0]],
                mode="markers",
                name="chosen point",
                marker={"symbol": "circle-open", "size": 18, "color": CHOSEN_COLOR, "line": {"width": 3}},
                hovertemplate=f"chosen: R = {chosen[0]:.6g}, C = {chosen[1]:.6g}<extra></extra>",
                meta={"kind": "chosen"},
            )
        )
        fig.add_trace(
            go.Scatter(
                x=[task[1]],
                y=[task[0]],
                mode="markers",
                name="current task",
                marker={"symbol": "star", "size": 16, "color": TASK_COLOR, "line": {"color": "#000000", "width": 1.5}},
                hovertemplate=f"current task: R = {task[0]:.6g}, C = {task[1]:.6g}<extra></extra>",
                meta={"kind": "task"},
            )
        )
        meta = dict(base.layout.meta or {})
        meta.update(
            {
                "dataset": src.name,
                "task": list(task),
                "chosen": list(chosen),
                "folds": len(src.folds),
                "differences": differences(src.data.spec, inputs),
            }
        )
        fig.update_layout(meta=meta)
        return fig

    def render(self) -> None:
        """Send the heat map and the info text for the current dataset, map, class, task and chosen point."""
        with self._lock:
            src = self.source
            if src is None:
                return
            fig = self.figure()
            assert fig is not None
            inputs = self.session.engine.state.inputs
            self._drawn_task = (float(inputs.radius), float(inputs.center))
            self.ui.info.content = self._info(src, inputs)
            self.ui.switch.visible = bool(differences(src.data.spec, inputs))
            self.ui.figure.figure = fig  # last: whoever waits for the figure finds the text written
            self.renders += 1

    def _info(self, src: AtlasSource, inputs: Inputs) -> str:
        data = src.data
        lines = [f"**{md(src.name)}**: {md(data.spec.describe())}; {len(data)} tasks, {len(src.folds)} folds located"]
        diff = differences(data.spec, inputs)
        if diff:
            lines.append("**Differs from this session:** " + md("; ".join(diff)) + ". *Go* refuses until they match.")
        _, note = self._class(src)
        if note:
            lines.append(md(note))
        r, c = self.chosen()
        i = src.point(r, c)
        if i is None:
            lines.append(f"(R, C) = ({r:g}, {c:g}): not in the dataset")
        else:
            rec = data.record(i)
            classes = ", ".join(f"{figures.class_label(int(k))}: {n}" for k, n in rec["classes"].items()) or "none"
            optimum = ", ".join(
                f"{figures.class_label(int(k))}: {v:.5g}" for k, v in rec["optimum"].items() if v is not None and math.isfinite(v)
            )
            lines.append(f"(R, C) = ({r:g}, {c:g}): {md(rec['status'])}; periodic solutions {md(classes)}")
            if optimum:
                lines.append(f"r* {md(optimum)}")
            reason = rec["status_reason"] or rec["catalog_reason"]
            if reason:
                lines.append(md(reason))
        return "  \n".join(lines)

    def task_moved(self) -> None:
        """Redraw the current task's star if the session's (R, C) changed (called on every new state)."""
        inputs = self.session.engine.state.inputs
        if (float(inputs.radius), float(inputs.center)) != self._drawn_task or self.ui.switch.visible != bool(
            self.source is not None and differences(self.source.data.spec, inputs)
        ):
            self.render()

    # Actions. ----------------------------------------------------------------------------

    def _say(self, text: str) -> None:
        self.ui.message.content = text
        self.ui.message.visible = True

    def go(self) -> bool:
        """Move the dashboard's task to the chosen grid point; False (with the reason shown) if refused."""
        with self._lock:
            src = self.source
            if src is None:
                return False
            s = self.session
            r, c = self.chosen()
            i = src.point(r, c)
            inputs = s.inputs()
            diff = differences(src.data.spec, inputs)
            if i is None:
                self._say(f"**Not moved:** (R, C) = ({r:g}, {c:g}) is not a point of the atlas.")
                return False
            if diff:
                self._say("**Not moved:** the atlas was made with another " + md("; ".join(diff)) + ".")
                return False
            if src.data.status[i] == "unreachable":
                self._say(f"**Not moved:** (R, C) = ({r:g}, {c:g}) is outside the workspace: {md(src.data.status_reason[i])}")
                return False
            theta0 = src.data.theta0[i]
            if src.data.spec.start.optimal and not np.all(np.isfinite(theta0)):
                self._say(f"**Not moved:** the atlas has no start at (R, C) = ({r:g}, {c:g}): {md(src.data.start_reason[i])}")
                return False
            t = s.ui.task
            for handle, v in ((t.radius, r), (t.center, c)):  # the sliders span the band of the current task
                if v < handle.min:
                    handle.min = v
                if v > handle.max:
                    handle.max = v
                handle.value = v
            if src.data.spec.start.optimal:
                s.ui.start.typed.value = tuple(float(v) for v in theta0)
                s.ctx.start_mode = "theta0"
            s.engine.set_inputs(s.inputs())  # what typing R and C does (Session._wire_task)
            self._say(f"Moved the task to (R, C) = ({r:g}, {c:g}).")
            return True

    def switch(self) -> None:
        """Set the session's arm, cost and start to the dataset's (the task becomes the circle about (C, 0); R and C stay)."""
        with self._lock:
            src = self.source
            if src is None:
                return
            spec, s = src.data.spec, self.session
            t, st = s.ui.task, s.ui.start
            t.lengths.value = spec.links
            t.masses.value = spec.masses
            t.cost.value = spec.cost
            show_task(t.chooser, Inputs())  # the atlas's task: the circle about (C, 0), the R and C sliders
            if not spec.start.optimal:
                st.theta1.value = round(spec.start.theta1, 4)
                st.elbow.value = spec.start.elbow
                s.ctx.start_mode = "theta1"
                s._preset_theta1 = spec.start.theta1  # the exact θ₁, as a preset keeps it
            s.engine.set_inputs(s.inputs())
            self._say(f"Switched to the atlas's {md(spec.describe())}.")
            self.render()
