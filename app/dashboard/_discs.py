"""Obstacle discs of a session without the GUI: the cost they give, the notes, the red parts, the map.

The dashboard's discs (``Inputs.obstacles``) are always drawn in the scene; they
enter the cost (the ρ g term of eq. 6) only with the potential ``obstacles``. What
is here is plain numpy (no viser), so the engine and the renderers share it:

* :func:`cost_arguments`: the ``Problem.create`` keywords of the inputs' cost;
* :func:`create_problem`: the one ``Problem.create`` of the dashboard's inputs (3 and 4 links), with the notes;
* :func:`obstacle_notes`: a disc that covers the start configuration or the task;
* :func:`inside_pieces`: the parts of the links inside a disc (drawn red);
* :func:`phase_shading`: which (θ₂, θ₃) of the phase portrait hit a disc, for any task (cached);
  :func:`shading_waits`: whether the phase portrait should wait for the followed
  solutions before computing a new map (a dragged disc).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from redundancy_lab.core import Arm, CircleTask, Problem, Task, link_clearance, obstacle_hits, segment_inside

from ._model import Inputs

FloatArray = NDArray[np.float64]
Disc = tuple[float, float, float]

SHADING_GRID = 121
"""Points per axis of the phase portrait's obstacle map over (−π, π]² (121² configurations × 2 a map)."""
SHADING_THREE_ONLY = (
    "The phase portrait's obstacle shading is for 3 links only (with 4 the tip distance depends on θ₂, θ₃, θ₄, "
    "not on a plane); the discs are drawn in the scene and their links red."
)
"""The note with discs and a 4-link arm (the joint loops are not shaded)."""
SHADING_DEFINITION = (
    "shaded: configurations that hit an obstacle. For a 3R arm the tip distance |f(θ)| depends only on "
    "(θ₂, θ₃); a point is a configuration of the task at the times t where |x(t)| equals that distance "
    "(θ₁ then fixed by x(t)'s direction), and it is shaded if any of them has a link inside a disc"
)
"""What the phase portrait's shading means (its hover text and caption)."""


def cost_arguments(inputs: Inputs) -> dict[str, Any]:
    """``rho``, ``potential`` and ``obstacles`` for ``Problem.create`` (ρ and discs only where they count).

    ρ is passed only with a potential, the discs only with the obstacle potential:
    with ``none`` the ρ slider's value is kept but not used, and so it is with the
    obstacle potential before the first disc is added (g = 0 then; the panel says so).
    """
    if inputs.potential == "none" or (inputs.potential == "obstacles" and not inputs.obstacles):
        return {}
    out: dict[str, Any] = {"rho": float(inputs.rho), "potential": inputs.potential}
    if inputs.potential == "obstacles":
        out["obstacles"] = [list(d) for d in inputs.obstacles]
    return out


def create_problem(arm: Arm, task: Task, theta0: FloatArray, inputs: Inputs) -> tuple[Problem, tuple[str, ...]]:
    """The problem of ``inputs`` from θ(t₀) = ``theta0``, with its cost (metric, ρ, potential, discs), and the disc notes.

    The one place the dashboard creates the problem of its inputs, for any number of links.
    """
    problem = Problem.create(arm, task, theta0, cost=inputs.cost, **cost_arguments(inputs))
    return problem, obstacle_notes(arm, task, problem.theta0, inputs)


def obstacle_notes(arm: Arm, task: Task, theta0: FloatArray, inputs: Inputs) -> tuple[str, ...]:
    """Notes for the panel: discs the start configuration passes through, discs the tip cannot avoid."""
    discs = np.asarray(inputs.obstacles, dtype=float).reshape(-1, 3)
    if discs.shape[0] == 0:
        if inputs.potential == "obstacles":
            return ("Potential obstacles but no disc yet: add one (Task → Obstacles (discs)); until then g = 0.",)
        return ()
    notes: list[str] = []
    clear = link_clearance(arm, theta0, discs)  # (n, k)
    for j in np.flatnonzero(np.any(clear < 0.0, axis=0)):
        links = ", ".join(str(i + 1) for i in np.flatnonzero(clear[:, j] < 0.0))
        notes.append(
            f"Disc {j + 1} covers the start configuration (link {links} inside it): the motion starts inside the obstacle, "
            "so no periodic motion through θ(t₀) avoids it. Move the disc or choose another start."
        )
    circle = task.position(np.linspace(0.0, 1.0, 361))
    for j, (x, y, r) in enumerate(discs):
        if np.any(np.hypot(circle[:, 0] - x, circle[:, 1] - y) < r):
            what = "circle" if isinstance(task, CircleTask) else "path"
            notes.append(f"Disc {j + 1} covers part of the task {what}: the tip has to pass through it.")
    if inputs.potential != "obstacles":
        notes.append(
            f"The discs are drawn but not in the cost (potential {inputs.potential}): choose potential obstacles "
            "and a ρ ≠ 0 to add their potential ρ·g to the cost."
        )
    elif inputs.rho == 0.0:
        notes.append("ρ = 0: the obstacle potential has no weight in the cost; move ρ to add it.")
    if arm.n != 3:
        notes.append(SHADING_THREE_ONLY)
    return tuple(notes)


def inside_pieces(points: FloatArray, discs: Sequence[Disc]) -> list[FloatArray]:
    """The parts of polylines (arms: base, joints, tip; shape (..., m+1, 2)) inside the discs, each (2, 2): its ends."""
    if not discs:
        return []
    pts = np.asarray(points, dtype=float)
    pts = pts.reshape(-1, *pts.shape[-2:])
    u = segment_inside(pts, discs)  # (P, m, k, 2)
    a, b = pts[:, :-1, None, None, :], pts[:, 1:, None, None, :]
    ends = a + u[..., None] * (b - a)  # (P, m, k, 2, 2)
    keep = ~np.isnan(u[..., 0])
    return list(ends[keep])


@functools.lru_cache(maxsize=16)
def _shading(lengths: tuple[float, ...], task: Task, discs: tuple[Disc, ...]) -> FloatArray:
    arm = Arm.create(list(lengths), [1.0] * len(lengths))
    axis = np.linspace(-np.pi, np.pi, SHADING_GRID)
    t2, t3 = np.meshgrid(axis, axis, indexing="ij")
    hit = obstacle_hits(arm, task, discs, t2, t3)
    hit.setflags(write=False)
    return hit


def _shading_key(lengths: Sequence[float], task: Task, discs: Sequence[Disc]) -> tuple[tuple[float, ...], Task, tuple[Disc, ...]]:
    return (tuple(float(v) for v in lengths), task, tuple(tuple(float(v) for v in d) for d in discs))  # type: ignore[misc]


_mapped: dict[tuple[tuple[float, ...], Task, tuple[Disc, ...]], None] = {}
"""Keys of the maps computed lately (those :func:`_shading` holds, oldest first)."""


def phase_shading(lengths: Sequence[float], task: Task, discs: Sequence[Disc]) -> tuple[FloatArray, Any]:
    """(axis (G,), hit (G, G) indexed [θ₂, θ₃]) of the phase portrait's obstacle map (cached per arm, task and discs).

    Any closed task (:func:`~redundancy_lab.core.obstacle_hits`: the times where |x(t)| equals the tip distance).
    """
    axis = np.linspace(-np.pi, np.pi, SHADING_GRID)
    key = _shading_key(lengths, task, discs)
    hit = _shading(*key)
    _mapped.pop(key, None)
    _mapped[key] = None
    while len(_mapped) > 16:  # the lru_cache's size
        del _mapped[next(iter(_mapped))]
    return axis, hit


def shading_waits(state: Any) -> bool:
    """Whether the phase portrait of ``state`` (an engine ``State``) should wait: its obstacle map is
    not computed yet, and a job that will follow the solutions is running with none followed yet.

    The map costs tens of milliseconds (far more than the rest of the portrait); a disc
    dragged in the 3D view changes it on every update. Computed right after the sweep it
    delays the search that follows the solutions; so the portrait is drawn once they are
    followed (or the job ends), and E(μ) shows the new sweep and then the followed
    solutions first.
    """
    problem, inputs = state.problem, state.inputs
    if problem is None or not inputs.obstacles or problem.arm.n != 3 or state.solutions:
        return False
    if state.status.running is None or state.error is not None:
        return False
    return _shading_key(problem.arm.lengths, problem.task, inputs.obstacles) not in _mapped


def same_cost(a: Any, b: Any) -> bool:
    """Whether two problems have the same ρ, potential and discs (their cost specs' potential term)."""
    sa, sb = a.cost_spec, b.cost_spec
    return sa.rho == sb.rho and sa.potential == sb.potential and np.array_equal(sa.obstacles, sb.obstacles)


def shading_of(problem: Any, inputs: Inputs) -> tuple[FloatArray, Any, str] | None:
    """The phase portrait's ``shading`` argument for a problem and the discs of its inputs (``None``: no discs, or n ≠ 3)."""
    if problem is None or not inputs.obstacles or problem.arm.n != 3:
        return None
    axis, hit = phase_shading(problem.arm.lengths, problem.task, inputs.obstacles)
    return axis, hit, SHADING_DEFINITION
