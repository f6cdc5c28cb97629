"""The task chooser of the Task folder: which closed path, its parameters, time law, direction, a csv upload.

The ``task`` dropdown offers the paper's circle about (C, 0) (the default: the R and C
sliders, exactly as before) and the families of the CLI's ``--task`` (circle anywhere,
ellipse, figure-eight, Lissajous, a path from a csv file). Each family's parameters are
number boxes in a sub-folder shown only while that family is chosen (the R and C sliders
only for the default circle). A csv path file is uploaded with the button of its
sub-folder: refused by its announced size before it is buffered (:mod:`._upload`),
then read and fitted by the core (:meth:`~redundancy_lab.core.Task.from_csv_text`, the
errors of ``--task csv:PATH``); a bad file gives a one-line message and the task stays
as it was. What the controls describe becomes :class:`~._model.Inputs` fields
(:func:`extend_inputs`), built into a core task by :func:`~._task_choice.task_of`.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import viser

from redundancy_lab.core import TIME_LAWS, RedundancyError

from .. import figures
from ._model import Inputs
from ._task_choice import (
    CHOICES,
    CSV_UPLOAD_BYTES,
    DEFAULT_CHOICE,
    INTEGER_PARAMETERS,
    PARAMETERS,
    choice_of,
    csv_task,
    describe,
    family_of,
    fit_of,
    spec_of,
    task_of,
    values_of,
)
from ._text import escape_markdown as md
from ._upload import refuse_large_uploads

if TYPE_CHECKING:
    from ._session import Session

CSV_HINT = (
    "one point a row, x,y or t,x,y (t uniform), the last row repeating the first; fitted by the fewest "
    f"Fourier harmonics that meet the core's accuracy; at most {CSV_UPLOAD_BYTES:,} bytes"
)
"""The upload button's hint."""


@dataclasses.dataclass
class TaskChooser:
    """The handles of the chooser and the csv fit uploaded last (mutable: an upload replaces it)."""

    choice: viser.GuiDropdownHandle[str]
    """The task family (:data:`~._task_choice.CHOICES`)."""
    folders: dict[str, viser.GuiFolderHandle] = dataclasses.field(default_factory=dict)
    """Each family's sub-folder of parameters (and the csv upload)."""
    numbers: dict[str, list[viser.GuiNumberHandle[float]]] = dataclasses.field(default_factory=dict)
    """Each analytic family's parameter boxes, in ``--task`` order."""
    time_law: viser.GuiDropdownHandle[str] | None = None
    """constant / rest-to-rest."""
    clockwise: viser.GuiCheckboxHandle | None = None
    """Trace the path clockwise."""
    upload: viser.GuiUploadButtonHandle | None = None
    """Upload a csv path file."""
    csv_info: viser.GuiMarkdownHandle | None = None
    """What the last upload gave (harmonics, residual) or why it was refused."""
    circle: tuple[Any, ...] = ()
    """The R and C sliders (shown only for the circle about (C, 0))."""
    csv_name: str = ""
    """Name of the csv file of :attr:`fit`."""
    fit: tuple[float, ...] = ()
    """The csv fit (``Inputs.task_fit``) of the last good upload."""
    workspace: viser.GuiPlotlyHandle | None = None
    """The plot panel's Workspace tab: the annulus, the critical radii and the task over them."""
    drawn: tuple[Any, ...] | None = None
    """What the workspace plot shows now (arm lengths, task series, validity)."""


def build_choice(gui: viser.GuiApi) -> TaskChooser:
    """The ``task`` dropdown (first in the Task folder)."""
    choice = gui.add_dropdown(
        "task",
        CHOICES,
        initial_value=DEFAULT_CHOICE,
        hint="the closed path the tip traces: the paper's circle about (C, 0), or any family of the CLI's --task",
    )
    return TaskChooser(choice=choice)


def build_families(gui: viser.GuiApi, chooser: TaskChooser, circle: tuple[Any, ...]) -> None:
    """Each family's parameters (hidden until chosen), the csv upload, the time law and the direction."""
    chooser.circle = circle
    for family, params in PARAMETERS.items():
        folder = gui.add_folder(f"{family} parameters", visible=False)
        with folder:
            boxes = []
            for name, default, hint in params:
                if name in INTEGER_PARAMETERS:
                    boxes.append(gui.add_number(name, int(default), min=1, max=64, step=1, hint=hint))
                else:
                    boxes.append(gui.add_number(name, round(default, 4), step=0.01, hint=hint))
        chooser.folders[family] = folder
        chooser.numbers[family] = boxes
    folder = gui.add_folder("csv path", visible=False)
    with folder:
        chooser.upload = gui.add_upload_button("Upload path CSV", icon=viser.Icon.UPLOAD, mime_type="*/*", hint=CSV_HINT)
        chooser.csv_info = gui.add_markdown("no path file yet")
    chooser.folders["csv"] = folder
    chooser.time_law = gui.add_dropdown(
        "time law", TIME_LAWS, initial_value="constant", hint="constant: uniform speed; rest-to-rest: starts and stops at rest"
    )
    chooser.clockwise = gui.add_checkbox("clockwise", False, hint="trace the path in the opposite sense (same start)")


def show_family(chooser: TaskChooser) -> None:
    """Show the chosen family's sub-folder and hide the others (R and C only for the circle about (C, 0))."""
    family = family_of(str(chooser.choice.value))
    for name, folder in chooser.folders.items():
        if folder.visible != (name == family):
            folder.visible = name == family
    for slider in chooser.circle:
        if slider.visible != (family is None):
            slider.visible = family is None


def extend_inputs(chooser: TaskChooser | None, inputs: Inputs) -> Inputs:
    """``inputs`` with the task the chooser describes (unchanged without a chooser)."""
    if chooser is None:
        return inputs
    family = family_of(str(chooser.choice.value))
    law = str(chooser.time_law.value) if chooser.time_law is not None else "constant"
    clockwise = bool(chooser.clockwise.value) if chooser.clockwise is not None else False
    if family is None:
        spec, fit = "", ()
    elif family == "csv":
        spec, fit = f"csv:{chooser.csv_name or 'upload.csv'}", chooser.fit
    else:
        spec, fit = spec_of(family, [float(b.value) for b in chooser.numbers[family]]), ()
    return dataclasses.replace(inputs, task=spec, time_law=law, clockwise=clockwise, task_fit=fit)


def show_task(chooser: TaskChooser | None, inputs: Inputs) -> None:
    """Put a loaded task into the chooser (Python assignments start no computation)."""
    if chooser is None:
        return
    chooser.choice.value = choice_of(inputs)
    if chooser.time_law is not None:
        chooser.time_law.value = inputs.time_law
    if chooser.clockwise is not None:
        chooser.clockwise.value = inputs.clockwise
    parsed = values_of(inputs.task)
    if parsed is not None:
        family, given = parsed
        params = PARAMETERS[family]
        values = [*given, *(d for _, d, _ in params[len(given) :])]
        for box, (name, _, _), v in zip(chooser.numbers[family], params, values, strict=True):
            box.value = int(v) if name in INTEGER_PARAMETERS else v
    if inputs.task.startswith("csv:"):
        chooser.csv_name, chooser.fit = inputs.task[4:], inputs.task_fit
        if chooser.csv_info is not None:
            chooser.csv_info.content = f"loaded from the session: {md(inputs.task[4:])}"
    show_family(chooser)


def wire_task_chooser(session: Session) -> None:
    """Recompute when the task changes; read, fit and report csv uploads (a bad file: one line, no change)."""
    chooser = session.ui.task.chooser
    if chooser is None:
        return

    def changed(event: viser.GuiEvent) -> None:
        if event.client is not None:
            show_family(chooser)
            session.engine.set_inputs(session.inputs())

    handles: list[Any] = [chooser.choice, chooser.time_law, chooser.clockwise]
    handles += [b for boxes in chooser.numbers.values() for b in boxes]
    for handle in handles:
        if handle is not None:
            handle.on_update(changed)
    panel = session.ui.plots.panel
    if panel is not None:
        gui = session.client.gui
        with panel.add_tab("Workspace", viser.Icon.CHART_CIRCLES):
            gui.add_markdown(
                "The reachable annulus, the **critical radii** |l₁ ± l₂ ± l₃| (dashed: where the task crosses one, the "
                "self-motion fiber changes shape and homotopy classes are not defined) and the task over them; the same "
                "circles are drawn about the base in the 3D scene."
            )
            chooser.workspace = gui.add_plotly(
                figures.placeholder_figure("workspace", "Workspace", "computing…"), config=figures.PLOT_CONFIG, aspect=1.0
            )
    upload = chooser.upload
    if upload is None:
        return

    def refused(name: str, size: int) -> None:
        why = f"the file has {size:,} bytes; a path file may have at most {CSV_UPLOAD_BYTES:,} (refused before upload)"
        _report(session, chooser, f"Could not use {name}: {why}", bad=True)

    session.csv_guard = refuse_large_uploads(session.client, upload, limit=CSV_UPLOAD_BYTES, refused=refused)

    @upload.on_upload
    def _(event: viser.GuiEvent) -> None:
        upload_csv(session, upload.value.name, upload.value.content)


def upload_csv(session: Session, name: str, content: bytes) -> None:
    """Fit an uploaded csv path file and make it the task (a bad file gives a one-line message only)."""
    chooser = session.ui.task.chooser
    assert chooser is not None
    try:
        if len(content) > CSV_UPLOAD_BYTES:
            raise RedundancyError(f"csv task {name}: more than the limit of {CSV_UPLOAD_BYTES} bytes")
        try:
            text = bytes(content).decode("utf-8")
        except UnicodeDecodeError:
            raise RedundancyError(f"csv task {name}: the file is not UTF-8 text") from None
        task = csv_task(text, name)
    except RedundancyError as exc:
        _report(session, chooser, f"Could not use {name}: {exc}", bad=True)
        return
    chooser.csv_name, chooser.fit = name, fit_of(task)
    chooser.choice.value = "csv file"
    show_family(chooser)
    _report(session, chooser, f"Path {describe(task)}.", bad=False)
    session.engine.set_inputs(session.inputs())


def render_workspace(chooser: TaskChooser | None, state: Any, drawn: dict[str, Any] | None = None) -> None:
    """Draw the workspace figure (:func:`app.figures.workspace_figure`) of the shown arm and the inputs' task.

    ``drawn``: the tab's last figure of each part (``Context.figures``), where it is kept for the Export folder.
    """
    if chooser is None or chooser.workspace is None or state.shown is None:
        return
    try:
        task = task_of(state.inputs)
    except RedundancyError:
        return
    arm = state.shown.arm
    key = (tuple(float(v) for v in arm.lengths), task.offset, task.coefficients, task.time_law, state.error is None)
    if key == chooser.drawn:
        return
    chooser.drawn = key
    fig = figures.workspace_figure(arm, task)
    chooser.workspace.figure = fig
    if drawn is not None:
        drawn["workspace"] = fig


def _report(session: Session, chooser: TaskChooser, text: str, *, bad: bool) -> None:
    line = text.splitlines()[0] if text else text
    if chooser.csv_info is not None:
        chooser.csv_info.content = f"**{md(line)}**" if bad else md(line)
    session._note(f"**{md(line)}**" if bad else md(line), alert=line if bad else None)
