"""The dashboard's 4-link arms: the μ-plane, the catalog's roots ranked by r, the joint loops.

With four links μ ∈ R² (the null space of J is 2-D), so E(μ) is a surface over the
μ-plane, drawn as a heat map (:func:`app.figures.mu_plane_figure`). For each new
problem the worker

1. shoots a coarse :data:`COARSE_SAMPLES` × :data:`COARSE_SAMPLES` grid over the catalog's box
   (:func:`~redundancy_lab.core.catalog_grid`, the same box [−M_m, M_m]² and grid as the catalog)
   and shows it at once;
2. runs the n ≥ 4 catalog (:func:`~redundancy_lab.core.catalog_nd`, its default 51 × 51 grid
   of seeds and Levenberg–Marquardt from the promising ones); its own grid replaces the
   coarse one and its roots, ranked by r, become the session's solutions (the cheapest
   :data:`~._model.MAX_SOLUTIONS`; a root keeps the label of the previous task's solution it
   lies within :data:`MATCH_CELLS` grid spacings of, nearest first);
3. re-runs the search from μ₀ = (μ₀,₁, μ₀,₂).

*Find all (catalog)* re-runs the catalog on a finer :data:`FINE_SAMPLES`-per-axis grid.
Every step polls the worker, so a newer slider value abandons it (newest wins).

What the core does not do for n = 4, the dashboard disables with a hint: homotopy
classes (``class_support``), tracking a solution along R, C or a length (``track``),
following a class around the start fiber, optimising the start over the fiber, and the
fiber coordinate s and the typed θ(t₀) (the start fiber is 2-D). The local scheme
(eq. 18) works for any n.

Nothing here imports viser at module level except for the control builder's types.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import viser
from numpy.typing import NDArray

from redundancy_lab.core import (
    Arm,
    Cancelled,
    CatalogND,
    Problem,
    RedundancyError,
    SearchResult,
    catalog_grid,
    catalog_nd,
    search,
    shoot_many,
    start_configuration,
)

from .. import figures
from ._discs import create_problem
from ._model import BOUNDS, FOUR_LINK_THETA2, LINK_COUNTS, MAX_SOLUTIONS, Found, Inputs, SearchParams, check_inputs, check_search
from ._task_choice import task_of
from ._text import escape_markdown as md
from ._text import plain_words, with_detail

if TYPE_CHECKING:
    from ._controls import Ui
    from ._engine import Engine, State
    from ._session import Session

FloatArray = NDArray[np.float64]

COARSE_SAMPLES = 31
"""Grid points per axis of the quick heat map (961 shots, ~0.05 s for Task 1's neighbourhood)."""
FINE_SAMPLES = 101
"""Grid points per axis of the catalog run by *Find all (catalog)* for 4 links (10,201 seeds, ~3 s)."""
CHUNK = 256
"""Shots per batch of the coarse grid (the worker is polled between batches)."""
MATCH_CELLS = 2.0
"""A new root keeps an old solution's label when it lies within this many grid spacings of its μ (∞-norm)."""
SAME_ROOT = 1e-6
"""Two μ_f closer than this (relative to 1 + ‖μ‖∞) are the same solution."""
MU0_SLACK = 0.01
"""How far beyond ±M_m a search may start (the μ₀ sliders span ±M_m rounded to 0.01)."""
NOT_FOR_FOUR = (
    "for 3 links only: with 4 links the start fiber is a surface, and the core's tracking, lifting "
    "and start optimisation follow one μ"
)
"""The hint of the controls a 4-link arm disables."""


def links_of(inputs: Inputs) -> int:
    """The number of links of ``inputs`` (the count of its lengths)."""
    return len(inputs.lengths)


@dataclasses.dataclass(frozen=True)
class MuPlane:
    """E and r over a grid of the μ-plane (n = 4), drawn as the heat map."""

    mu1: FloatArray
    """Grid values of μ₁, shape (S,)."""
    mu2: FloatArray
    """Grid values of μ₂, shape (S,)."""
    E: FloatArray
    """E = Σ|θ(t₁) − θ(t₀)| at (μ₁[i], μ₂[j]), shape (S, S); NaN where the shot failed."""
    r: FloatArray
    """r = ∫p dt there, shape (S, S); NaN where the shot failed."""
    coarse: bool
    """Whether this is the quick coarse grid (the catalog's grid follows)."""
    elapsed_s: float
    """Time to shoot it (for the catalog: the whole catalog)."""

    @property
    def samples(self) -> int:
        """Grid points per axis."""
        return int(self.mu1.size)


def coarse_plane(problem: Problem, *, samples: int = COARSE_SAMPLES, should_stop: Callable[[], bool] | None = None) -> MuPlane:
    """Shoot the catalog's box on a ``samples`` × ``samples`` grid (batches of :data:`CHUNK`; polls ``should_stop``).

    Raises:
        Cancelled: When ``should_stop`` says so between batches.
    """
    tic = time.perf_counter()
    _, axes, seeds = catalog_grid(problem, samples=samples)
    E = np.full(len(seeds), np.nan)
    r = np.full(len(seeds), np.nan)
    for start in range(0, len(seeds), CHUNK):
        if should_stop is not None and should_stop():
            raise Cancelled("superseded")
        shots = shoot_many(problem, seeds[start : start + CHUNK])
        E[start : start + CHUNK] = np.where(shots.ok, shots.E, np.nan)
        r[start : start + CHUNK] = np.where(shots.ok, shots.r, np.nan)
    shape = (axes[0].size, axes[1].size)
    return MuPlane(axes[0], axes[1], E.reshape(shape), r.reshape(shape), True, time.perf_counter() - tic)


def catalog_plane(cat: CatalogND) -> MuPlane:
    """The catalog's own grid of seeds as a :class:`MuPlane` (seeds are in ``meshgrid(indexing="ij")`` order)."""
    s = cat.samples
    mu = cat.mu.reshape(s, s, 2)
    return MuPlane(mu[:, 0, 0].copy(), mu[0, :, 1].copy(), cat.E.reshape(s, s), cat.r.reshape(s, s), False, cat.elapsed_s)


def build_problem(inputs: Inputs) -> tuple[Problem, tuple[str, ...]]:
    """The 4-link problem of ``inputs``: θ(t₀) from θ₁, θ₂ and the elbow (θ₄'s sign), and notes.

    A start mode of the 3-link arm (fiber s, a typed θ(t₀)) is not defined here; it is
    replaced by θ₁, θ₂ with a note.

    Raises:
        RedundancyError: The solver's message for bad input.
    """
    check_inputs(inputs)
    arm = Arm.create(inputs.lengths, inputs.masses)
    task = task_of(inputs)
    task.check_workspace(arm)
    notes: list[str] = []
    start = inputs.start
    if start.mode != "theta1":
        notes.append(
            "With 4 links the start is set by θ₁, θ₂ and the elbow (the fiber coordinate s and a typed θ(t₀) are for 3 links)."
        )
    theta0 = start_configuration(arm, task, (start.theta1, start.theta2), elbow=start.elbow)
    problem, disc_notes = create_problem(arm, task, theta0, inputs)  # the cost with ρ, the potential and the discs
    return problem, (*notes, *disc_notes)


def _same(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return max(abs(x - y) for x, y in zip(a, b, strict=True)) <= SAME_ROOT * (1.0 + max(abs(v) for v in a))


def _vector(mu: float | tuple[float, ...]) -> tuple[float, ...]:
    return tuple(float(v) for v in np.atleast_1d(np.asarray(mu, dtype=float)))


def problem(
    engine: Engine,
    serial: int,
    inputs: Inputs,
    *,
    rerun: bool,
    messages: list[str],
    extra: tuple[tuple[float, str], ...] = (),
) -> list[str]:
    """The worker's steps for new 4-link inputs (module docstring): heat map, catalog, solutions, search."""
    engine._status("building the problem")
    cleared: dict[str, Any] = dict(
        sweep=None,
        fibers=(),
        fiber_s=None,
        last_search=None,
        last_search_label=None,
        solutions=(),
        catalog=None,
        local=None,
        lifting=(),
        optimum=None,
        optima=(),
        plane=None,
        catalog_nd=None,
    )
    try:
        prob, notes = build_problem(inputs)
    except RedundancyError as exc:
        engine._set(request=serial, inputs=inputs, problem=None, error=str(exc), notes=(), **cleared)
        return ["invalid input"]
    engine._set(request=serial, inputs=inputs, problem=prob, shown=prob, error=None, notes=notes, **cleared)
    stop = engine.worker.stopper("problem", "load")
    what = f"E over the μ-plane ({COARSE_SAMPLES}×{COARSE_SAMPLES})"
    engine._status(what, progress=0.0)
    plane = coarse_plane(prob, should_stop=stop)
    if not bool(np.any(np.isfinite(plane.E))):
        engine._set(error="Every shot of the μ-plane failed: the integration blows up for every μ of the box.", plane=None)
        return ["μ-plane (all shots failed)"]
    engine._set(plane=plane)
    done = [f"μ-plane {COARSE_SAMPLES}² in {plane.elapsed_s:.2f} s"]
    done.extend(_catalog(engine, prob, None, stop, messages))
    for mu, origin in extra:
        res = search(prob, _vector(mu), method="newton", tol=engine.state.search_params.tol, max_iter=60, should_stop=stop)
        if res.converged:
            engine._set(selected=add(engine, prob, res, origin))
    if rerun:
        done.extend(run_search(engine, engine.state.search_params, messages=messages, origin="search", quiet=True))
    return done


def _catalog(engine: Engine, prob: Problem, samples: int | None, stop: Callable[[], bool], messages: list[str]) -> list[str]:
    """Run the n ≥ 4 catalog, show its grid and roots, and make its cheapest roots the solutions."""
    per_axis = samples or 51
    what = f"catalog of the μ-plane ({per_axis}×{per_axis} seeds, Levenberg–Marquardt)"
    engine._status(what, progress=0.0)

    def progress(fraction: float) -> None:
        if stop():
            raise Cancelled("superseded")
        engine._progress(what)(fraction)

    cat = catalog_nd(prob, samples=samples, should_stop=stop, progress=progress)
    old = list(engine._track)
    spacing = float(np.max(cat.spacing))
    found: list[Found] = []
    used: set[str] = set()
    tol = engine.state.search_params.tol
    for sol in cat.solutions[:MAX_SOLUTIONS]:
        res = search(prob, sol.solution.mu, method="newton", tol=tol, max_iter=30, should_stop=stop)
        if not res.converged:
            continue
        mu = tuple(float(v) for v in res.mu_f)
        near = [
            (max(abs(a - b) for a, b in zip(_vector(m), mu, strict=True)), lbl)
            for lbl, m in old
            if lbl not in used and len(_vector(m)) == len(mu)
        ]
        near = [c for c in near if c[0] <= MATCH_CELLS * spacing]
        label = min(near)[1] if near else None
        if label is None:
            label = _fresh_label(engine, used | {lbl for lbl, _ in old})
        used.add(label)
        found.append(engine._found(prob, label, res, f"catalog (rank {len(found) + 1} in r)"))
    engine._track = [(f.label, _vector(f.solution.mu)) for f in found]
    engine._track_problem = prob
    state = engine.state
    selected = state.selected if any(f.label == state.selected for f in found) else (found[0].label if found else None)
    compare = state.compare if any(f.label == state.compare for f in found) else None
    engine._set(plane=catalog_plane(cat), catalog_nd=cat, solutions=tuple(found), selected=selected, compare=compare)
    lost = len(cat.solutions) - len(found)
    text = (
        f"Catalog of the μ-plane: {len(cat.solutions)} periodic solutions in [−M_m, M_m]², ranked by r "
        f"(cheapest r = {cat.solutions[0].solution.r:.5g})"
        if cat.solutions
        else "Catalog of the μ-plane: no periodic solution in the box"
    )
    if lost > 0:
        text += f"; the table keeps the {len(found)} cheapest"
    messages.append(text + ". Homotopy classes are not defined for 4 links, so solutions are ranked by r.")
    if cat.warnings:
        messages.append(
            with_detail(f"{len(cat.warnings)} of the roots close only to about 1e-10 rad (listed).", "; ".join(cat.warnings))
        )
    return [f"catalog of {len(cat.solutions)} roots in {cat.elapsed_s:.2f} s"]


def _fresh_label(engine: Engine, taken: set[str]) -> str:
    while True:
        label = engine._new_label()
        if label not in taken:
            return label


def add(engine: Engine, prob: Problem, res: SearchResult, origin: str) -> str:
    """Add a converged 4-link result as a solution (or refresh the one it equals); its label."""
    mu = tuple(float(v) for v in res.mu_f)
    sols = list(engine.state.solutions)
    for i, f in enumerate(sols):
        if _same(_vector(f.solution.mu), mu):
            sols[i] = engine._found(prob, f.label, res, f.origin)
            engine._set(solutions=tuple(sols))
            return f.label
    label = engine._new_label()
    sols.append(engine._found(prob, label, res, origin))
    sols = sorted(sols, key=lambda f: f.solution.r)[:MAX_SOLUTIONS] if len(sols) > MAX_SOLUTIONS else sols
    engine._track = [(f.label, _vector(f.solution.mu)) for f in sols]
    engine._track_problem = prob
    engine._set(solutions=tuple(sols))
    return label


def mu0_of(params: SearchParams, n_mu: int) -> tuple[float, ...]:
    """μ₀ as n − 2 numbers (missing components are 0)."""
    parts = (params.mu0, *params.mu0_rest)
    return tuple(float(v) for v in (*parts[:n_mu], *([0.0] * max(0, n_mu - len(parts)))))


def run_search(engine: Engine, params: SearchParams, *, messages: list[str], origin: str, quiet: bool = False) -> list[str]:
    """Search μ_f from μ₀ = (μ₀,₁, μ₀,₂) on the current 4-link problem (newest wins)."""
    state = engine.state
    prob = state.problem
    if prob is None:
        messages.append("No search: the inputs are invalid." if state.error else "No search: no problem yet.")
        return []
    mu0 = mu0_of(params, prob.n_mu)
    params = dataclasses.replace(params, mu0=mu0[0], mu0_rest=mu0[1:])  # stored with all n − 2 components
    shown = ", ".join(f"{v:.4g}" for v in mu0)
    engine._status(f"search from μ₀ = ({shown}) ({params.method})")
    try:
        check_search(params)
        mm = prob.manipulability
        if max(abs(v) for v in mu0) > mm + MU0_SLACK:
            raise RedundancyError(f"μ₀ = ({shown}) is outside [−M_m, M_m]² = [{-mm:.4g}, {mm:.4g}]² (the range of its sliders)")
        res = search(
            prob,
            mu0,
            sigma=params.sigma,
            tol=params.tol,
            max_iter=params.max_iter,
            method=params.method,
            should_stop=engine.worker.stopper("problem", "load", "search"),
        )
    except RedundancyError as exc:
        messages.append(with_detail(f"Search not run: {plain_words(str(exc))}", exc))
        engine._set(search_params=params, last_search=None, last_search_label=None)
        return ["search (bad settings)"]
    if not res.converged:
        messages.append(
            with_detail(
                f"The search from μ₀ = ({shown}) did not close the loop. Try another μ₀ (the heat map shows where "
                "E is dark) or the method newton.",
                f"{res.status}: {res.message}",
            )
        )
        engine._set(search_params=params, last_search=res, last_search_label=None)
        return [f"search {res.status}"]
    label = add(engine, prob, res, f"{origin} from μ₀ = ({shown}) ({params.method})")
    engine._set(search_params=params, last_search=res, last_search_label=label, selected=label)
    return [] if quiet else [f"search converged in {res.iterations} iterations"]


def job_catalog(engine: Engine, prob: Problem, messages: list[str]) -> list[str]:
    """*Find all (catalog)* for 4 links: the catalog on the finer :data:`FINE_SAMPLES` grid."""
    return _catalog(engine, prob, FINE_SAMPLES, engine._job_stop(), messages)


# Controls. ------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class LinkControls:
    """Folder "Links": the number of links and what a fourth link adds."""

    links: viser.GuiDropdownHandle[str]
    """``3`` or ``4`` links."""
    length4: viser.GuiSliderHandle[float]
    """l₄ (shown for 4 links)."""
    mass4: viser.GuiSliderHandle[float]
    """m₄ (shown for 4 links)."""
    theta2: viser.GuiSliderHandle[float]
    """θ₂ of the start (with θ₁; shown for 4 links)."""
    mu0_2: viser.GuiSliderHandle[float]
    """μ₀,₂, the second component of the search's μ₀ (shown for 4 links)."""
    note: viser.GuiMarkdownHandle
    """What changes with 4 links."""
    hints: dict[int, str | None] = dataclasses.field(default_factory=dict)
    """The 3-link hint of each :func:`three_only` control (by ``id``), restored when going back to 3 links."""

    def four(self) -> bool:
        """Whether 4 links are chosen."""
        return str(self.links.value) == "4"


FOUR_LINK_NOTE = (
    "With 4 links μ = (μ₁, μ₂): the plot shows E over the μ-plane with the catalog's roots, ranked by r "
    "(homotopy classes are defined for 3 links only). The search starts from (μ₀, μ₀,₂)."
)


def build_link_controls(gui: viser.GuiApi) -> LinkControls:
    """Folder "Links": 3 or 4 links, and l₄, m₄, θ₂ of the start and μ₀,₂ for 4 links (hidden for 3)."""
    with gui.add_folder("Links"):
        links = gui.add_dropdown(
            "links", tuple(str(n) for n in LINK_COUNTS), initial_value="3", hint="number of links: 3 (the paper's) or 4"
        )
        lo, hi = BOUNDS["lengths"]
        length4 = gui.add_slider("l₄", lo, hi, 0.01, 1.0, hint="length of the fourth link", visible=False)
        lo, hi = BOUNDS["masses"]
        mass4 = gui.add_slider("m₄", lo, hi, 0.01, 1.0, hint="point mass at the end of the fourth link", visible=False)
        theta2 = gui.add_slider(
            "θ₂ (start)",
            -3.1416,
            3.1416,
            0.001,
            FOUR_LINK_THETA2,
            hint="θ₂ of θ(t₀) for 4 links (with θ₁); θ₃, θ₄ by inverse kinematics",
            visible=False,
        )
        mu0_2 = gui.add_slider(
            "μ₀,₂",
            -15.24,
            15.24,
            0.01,
            0.0,
            hint="second component of the search's μ₀ for 4 links (μ ∈ R²: two directions of self-motion)",
            visible=False,
        )
        note = gui.add_markdown(FOUR_LINK_NOTE, visible=False)
    return LinkControls(links=links, length4=length4, mass4=mass4, theta2=theta2, mu0_2=mu0_2, note=note)


def extend_inputs(c: LinkControls, inputs: Inputs) -> Inputs:
    """``inputs`` read from the 3-link controls, with l₄, m₄ and θ₂ added when 4 links are chosen."""
    if not c.four():
        return inputs
    return dataclasses.replace(
        inputs,
        lengths=(*inputs.lengths[:3], float(c.length4.value)),
        masses=(*inputs.masses[:3], float(c.mass4.value)),
        start=dataclasses.replace(inputs.start, mode="theta1", theta2=float(c.theta2.value)),
    )


def extend_search(c: LinkControls, params: SearchParams) -> SearchParams:
    """``params`` with μ₀,₂ when 4 links are chosen."""
    return dataclasses.replace(params, mu0_rest=(float(c.mu0_2.value),) if c.four() else ())


def show_links(ui: Ui, inputs: Inputs, params: SearchParams) -> None:
    """Put loaded inputs into the link controls (Python assignments start no computation)."""
    c = ui.links
    four = links_of(inputs) == 4
    c.links.value = "4" if four else "3"
    if four:
        c.length4.value = float(inputs.lengths[3])
        c.mass4.value = float(inputs.masses[3])
        c.theta2.value = round(float(inputs.start.theta2), 4)
        c.mu0_2.value = float(params.mu0_rest[0]) if params.mu0_rest else 0.0
    set_mode(ui, four)


def three_only(ui: Ui) -> tuple[Any, ...]:
    """The controls of what the core does for 3 links only (disabled for 4)."""
    s, sol = ui.start, ui.solutions
    return (s.fiber_s, s.typed, s.use_typed, sol.lift, sol.optimize, sol.go_optimum, ui.plots.winding_show)


def set_mode(ui: Ui, four: bool) -> None:
    """Show the 4-link controls, and disable the 3-link-only ones with a plain-words hint, when ``four``."""
    c = ui.links
    for handle in (c.length4, c.mass4, c.theta2, c.mu0_2, c.note):
        if handle.visible != four:
            handle.visible = four
    for handle in three_only(ui):
        if handle.disabled == four:
            continue
        if four:
            c.hints[id(handle)] = handle.hint
            handle.hint = f"{NOT_FOR_FOUR}" + (f" ({handle.hint})" if handle.hint else "")
        else:
            handle.hint = c.hints.pop(id(handle), handle.hint)
        handle.disabled = four
    if four and ui.plots.winding_show.value:
        ui.plots.winding_show.value = False
        ui.plots.winding.visible = False


def wire(session: Session) -> None:
    """Bind the link controls: the link count, l₄, m₄ and θ₂ recompute the problem; μ₀,₂ re-runs the search (live)."""
    c = session.ui.links

    def on_links(event: viser.GuiEvent) -> None:
        if event.client is None:
            return
        four = c.four()
        set_mode(session.ui, four)
        if four:
            session.ctx.start_mode = "theta1"
        session.engine.set_inputs(session.inputs())

    def on_input(event: viser.GuiEvent) -> None:
        if event.client is not None and c.four():
            session.engine.set_inputs(session.inputs())

    def on_mu0(event: viser.GuiEvent) -> None:
        if event.client is not None and c.four():
            session.engine.run_search(session.search_params())

    c.links.on_update(on_links)
    for handle in (c.length4, c.mass4, c.theta2):
        handle.on_update(on_input)
    c.mu0_2.on_update(on_mu0)


# Rendering. -----------------------------------------------------------------------------


def mu_text(found: Found, digits: int = 5) -> str:
    """μ_f as text: a number for 3 links, ``(μ₁, μ₂)`` for 4."""
    mu = _vector(found.solution.mu)
    if len(mu) == 1:
        return f"{mu[0]:.{digits}g}"
    return "(" + ", ".join(f"{v:.{digits}g}" for v in mu) + ")"


def ranked(solutions: tuple[Found, ...]) -> list[Found]:
    """Solutions ranked by r (the 4-link table's and dropdowns' order)."""
    return sorted(solutions, key=lambda f: (f.solution.r, f.label))


def solutions_markdown(state: State, unit: str, hint: Callable[[str], str]) -> str:
    """The 4-link Solutions table: rank by r, label, μ_f = (μ₁, μ₂), r, E, ‖Δθ̇‖."""
    rows = [f"| # | | μ_f = (μ₁, μ₂) | r | E | {hint('‖Δθ̇‖')} |", "|---|---|---|---|---|---|"]
    for k, f in enumerate(ranked(state.solutions), start=1):
        sol = f.solution
        mark = "▶" if f.label == state.selected else ""
        rows.append(f"| {k} | {mark}{md(f.label)} | {mu_text(f, 4)} | {sol.r:.4g} | {sol.E:.1e} | {sol.velocity_mismatch:.1e} |")
    return (
        "\n".join(rows) + f"\n\nranked by r (in {unit}); homotopy classes are not defined for 4 links; "
        "‖Δθ̇‖ = ‖θ̇(t₁) − θ̇(t₀)‖ [rad/s]"
    )


def plane_roots(state: State) -> list[figures.Root]:
    """The catalog's roots (all of them, ranked by r), labelled where they are listed solutions."""
    cat = state.catalog_nd
    if cat is None:
        return [
            figures.Root(mu=(_vector(f.solution.mu)[0], _vector(f.solution.mu)[1]), r=f.solution.r, rank=k, label=f.label)
            for k, f in enumerate(ranked(state.solutions), start=1)
        ]
    out = []
    for k, sol in enumerate(cat.solutions, start=1):
        mu = (float(sol.solution.mu[0]), float(sol.solution.mu[1]))
        label = next(
            (f.label for f in state.solutions if _same(_vector(f.solution.mu), mu) or _close(_vector(f.solution.mu), mu, cat)),
            None,
        )
        out.append(figures.Root(mu=mu, r=float(sol.solution.r), rank=k, label=label))
    extra = [f for f in state.solutions if not any(q.label == f.label for q in out)]
    for f in extra:  # found by a search, not in the catalog's box or list
        out.append(
            figures.Root(
                mu=(_vector(f.solution.mu)[0], _vector(f.solution.mu)[1]), r=f.solution.r, rank=len(out) + 1, label=f.label
            )
        )
    return out


def _close(a: tuple[float, ...], b: tuple[float, ...], cat: CatalogND) -> bool:
    """Whether a re-solved solution (to the search's tolerance) is the catalog's root (within 1e-4 spacing)."""
    return max(abs(x - y) for x, y in zip(a, b, strict=True)) <= 1e-4 * float(np.max(cat.spacing))


def plane_figure(state: State) -> Any:
    """The heat map of the state's μ-plane (``None`` until the plane is computed)."""
    plane = state.plane
    if plane is None or state.problem is None:
        return None
    mu0 = None
    if state.last_search is not None:
        mu0 = mu0_of(state.search_params, 2)
    return figures.mu_plane_figure(
        plane.mu1,
        plane.mu2,
        plane.E,
        state.problem,
        roots=plane_roots(state),
        selected=state.selected,
        mu0=mu0,
        coarse=plane.coarse,
        request=state.request,
    )


def plane_csv(plane: MuPlane) -> str:
    """The μ-plane grid as CSV, one row per grid point: ``mu1,mu2,E,r`` (empty cells where a shot failed)."""
    lines = ["mu1,mu2,E,r"]

    def num(v: float) -> str:
        return "" if not math.isfinite(float(v)) else format(float(v), ".12g")

    for i, a in enumerate(plane.mu1):
        for j, b in enumerate(plane.mu2):
            lines.append(f"{num(a)},{num(b)},{num(plane.E[i, j])},{num(plane.r[i, j])}")
    return "\n".join(lines) + "\n"
