"""The dashboard's task: which closed path the tip traces, as plain data (no viser).

:class:`~._model.Inputs` carries the task as text, the CLI's ``--task`` SPEC
(``circle:CX,CY,R[,PHASE]``, ``ellipse:…``, ``figure8:…``, ``lissajous:…``), or ``""``
for the paper's circle about (C, 0) from the R and C sliders (the default, Task 1);
plus the time law and the direction. A path from a csv file is ``csv:NAME`` with the
Fourier series of its fit in ``Inputs.task_fit`` (the file itself is not kept: the
series is what the solver uses, and it fits in a session file). :func:`task_of` builds
the core :class:`~redundancy_lab.core.Task` the same way the CLI does
(:func:`app._arguments.task_from_spec`, with its bounds), so one spec means one task
everywhere.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from redundancy_lab.core import (
    FAMILIES,
    TIME_LAWS,
    Arm,
    CircleTask,
    RedundancyError,
    Task,
    critical_distances,
    series_task,
)

from .._arguments import task_from_spec
from ._model import Inputs

FloatArray = NDArray[np.float64]

CHOICES: tuple[str, ...] = (
    "circle about (C, 0)",
    "circle",
    "ellipse",
    "figure8",
    "lissajous",
    "csv file",
)
"""The task dropdown's entries: the paper's circle (R, C sliders; the default), then the families of ``--task``."""
DEFAULT_CHOICE = CHOICES[0]
"""The paper's Task 1: the circle about (C, 0), its R and C from the sliders."""
PARAMETERS: dict[str, tuple[tuple[str, float, str], ...]] = {
    "circle": (
        ("CX", 6.0, "centre x"),
        ("CY", 0.0, "centre y"),
        ("R", 1.0, "radius"),
        ("PHASE", math.pi, "angle of the start point seen from the centre [rad] (π: (CX − R, CY))"),
    ),
    "ellipse": (
        ("CX", 5.5, "centre x"),
        ("CY", 0.0, "centre y"),
        ("A", 1.2, "semi-axis along TILT"),
        ("B", 0.6, "the other semi-axis"),
        ("TILT", 0.0, "direction of the A axis [rad]"),
        ("PHASE", math.pi, "angle of the start point seen from the centre [rad]"),
    ),
    "figure8": (
        ("CX", 5.5, "centre (the crossing) x"),
        ("CY", 0.0, "centre y"),
        ("A", 1.0, "half-width"),
        ("B", 0.8, "half-height"),
    ),
    "lissajous": (
        ("CX", 5.5, "centre x"),
        ("CY", 0.0, "centre y"),
        ("A", 0.8, "x amplitude"),
        ("B", 0.8, "y amplitude"),
        ("P", 3.0, "x frequency (whole number)"),
        ("Q", 2.0, "y frequency (whole number)"),
        ("DELTA", math.pi / 2, "x phase [rad]"),
    ),
}
"""Each family's parameters in ``--task`` order: (name, default, hint)."""
INTEGER_PARAMETERS = ("P", "Q")
"""Parameters that are whole numbers."""
CSV_UPLOAD_BYTES = 500_000
"""Largest csv path file the dashboard accepts (refused before it is buffered; ~25 000 rows of two numbers)."""
CSV_UPLOAD_ROWS = 20_000
"""Most rows of an uploaded csv path file (its Fourier fit then takes a few ms)."""
MAX_SPEC_CHARS = 200
"""Longest task spec in a session file."""


def family_of(choice: str) -> str | None:
    """The ``--task`` family of a dropdown entry (``None``: the circle about (C, 0) of the sliders)."""
    if choice == DEFAULT_CHOICE:
        return None
    return "csv" if choice == "csv file" else choice


def choice_of(inputs: Inputs) -> str:
    """The dropdown entry of the inputs' task."""
    if not inputs.task:
        return DEFAULT_CHOICE
    family = inputs.task.partition(":")[0]
    return "csv file" if family == "csv" else family


def spec_of(family: str, values: Sequence[float]) -> str:
    """The ``--task`` SPEC of a family and its parameter values (in :data:`PARAMETERS` order)."""
    names = PARAMETERS[family]
    text = []
    for (name, _, _), v in zip(names, values, strict=True):
        text.append(str(int(v)) if name in INTEGER_PARAMETERS and float(v) == int(v) else repr(float(v)))
    return f"{family}:" + ",".join(text)


def values_of(spec: str) -> tuple[str, tuple[float, ...]] | None:
    """(family, values) of an analytic SPEC (``None`` for ``""`` and csv, or unreadable numbers)."""
    family, _, rest = spec.partition(":")
    if family not in PARAMETERS:
        return None
    try:
        return family, tuple(float(v) for v in rest.split(","))
    except ValueError:
        return None


def fit_of(task: Task) -> tuple[float, ...]:
    """``Inputs.task_fit`` of a csv task read counter-clockwise: (rows, residual, c_x, c_y, a₁ₓ, a₁ᵧ, b₁ₓ, b₁ᵧ, …)."""
    params = dict(task.parameters)
    return (params["rows"], float(task.fit_residual or 0.0), *task.offset, *task.coefficients)


def csv_task(text: str, name: str) -> Task:
    """The csv path of an upload fitted by the core (its errors: not closing, too short, not numbers, too big).

    Raises:
        RedundancyError: The core's one-line message.
    """
    return Task.from_csv_text(text, name=name, max_bytes=CSV_UPLOAD_BYTES, max_rows=CSV_UPLOAD_ROWS)


def task_of(inputs: Inputs) -> Task:
    """The core task of the inputs (not yet checked against the arm's workspace).

    ``""``: eq. (24)'s circle :class:`CircleTask` from R and C, as the CLI's ``--radius/--center``
    (a :class:`Task` circle with another time law or clockwise); a SPEC as ``--task`` reads it;
    ``csv:NAME`` from ``Inputs.task_fit``.

    Raises:
        RedundancyError: An unreadable spec or a parameter outside its bound.
    """
    law, clockwise = inputs.time_law, inputs.clockwise
    if law not in TIME_LAWS:
        raise RedundancyError(f"the time law must be one of {', '.join(TIME_LAWS)}, got {law!r}")
    if not inputs.task:
        if law == "constant" and not clockwise:
            return CircleTask.create(inputs.radius, inputs.center)
        return Task.circle(inputs.center, 0.0, inputs.radius, time_law=law, clockwise=clockwise)
    family, _, rest = inputs.task.partition(":")
    if family == "csv":
        fit = inputs.task_fit
        if len(fit) < 8:
            raise RedundancyError("csv task: no path file uploaded yet (Task → upload path CSV)")
        return series_task(
            fit[2:4], fit[4:], name=rest or "upload.csv", rows=int(fit[0]), residual=fit[1], time_law=law, clockwise=clockwise
        )
    if family not in FAMILIES:
        raise RedundancyError(f"a task is FAMILY:PARAMETERS with FAMILY one of {', '.join(FAMILIES)}, got {inputs.task[:60]!r}")
    return task_from_spec(inputs.task, time_law=law, clockwise=clockwise)


def critical_radii(lengths: Sequence[float]) -> tuple[float, ...]:
    """The critical radii |l₁ ± l₂ ± l₃| inside the reach (3 links; ``()`` otherwise), descending, positive."""
    if len(lengths) != 3:
        return ()
    values = critical_distances(Arm.create(list(lengths), [1.0, 1.0, 1.0]))
    return tuple(float(d) for d in values[1:] if d > 1e-9)


def describe(task: Task) -> str:
    """One line for the status: the task and, for a csv path, the harmonics chosen and the fit's residual."""
    if task.family == "csv":
        many = "harmonic" if task.harmonics == 1 else "harmonics"
        return (
            f"{task.spec()} fitted by {task.harmonics} {many} (the fewest that fit its rows; "
            f"largest residual {task.fit_residual:.2g})"
        )
    return task.describe()


def path_points(inputs: Inputs) -> FloatArray | None:
    """The task path x(t) at points over one period, shape (N + 1, 2), the first the start x(t₀); ``None``: no task."""
    try:
        task = task_of(inputs)
    except RedundancyError:
        return None
    samples = min(2000, 160 + 60 * task.harmonics)
    return task.position(np.linspace(task.t0, task.t1, samples + 1))
