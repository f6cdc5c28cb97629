"""The computation behind one session: requests in, immutable :class:`State` out.

:class:`Engine` owns a :class:`~app.dashboard._worker.Worker`. Requests
(:meth:`Engine.set_inputs`, :meth:`Engine.run_search`, …) only queue work and
return; the worker builds the problem, sweeps E(μ) and r(μ), follows the solutions
found so far to the new problem, re-runs the last search and publishes each step
as a new :class:`State` to a :class:`View` (the viser session, or a recorder in
tests). Nothing here imports viser.

Requests are the typed dataclasses of :mod:`._requests`; long jobs are dispatched
by type through :attr:`Engine.JOB_HANDLERS`. What changed between two states is
computed by :func:`changed_fields` (the view is told the names of the ``State``
fields that differ), never kept by hand.

Newest request wins: a sweep is abandoned at its next chunk once a newer problem
waits; searches and long jobs likewise. Bad input never raises out of the worker:
it becomes ``State.error`` with the solver's message, the figures say "invalid",
and ``State.shown`` keeps the last valid problem for the 3D arm.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable
from types import NoneType
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray

from redundancy_lab.core import (
    Arm,
    Cancelled,
    Catalog,
    CatalogND,
    CircleTask,
    Continuation,
    HomotopyClass,
    LocalVersusGlobal,
    PeriodicOptimum,
    PreviewSweep,
    Problem,
    RedundancyError,
    SearchResult,
    Sweep,
    Task,
    catalog,
    compare,
    continue_class,
    fiber_coordinate,
    fiber_curve,
    fiber_points,
    homotopy_class,
    optimize_start,
    search,
    start_configuration,
    start_on_fiber,
    sweep,
    track,
    trajectory,
    wrap_angle,
)

from . import _four_link as four_link
from ._discs import create_problem, same_cost
from ._loaded import loaded_track
from ._model import (
    MAX_SOLUTIONS,
    TRAJECTORY_SAMPLES,
    Found,
    Inputs,
    LoadedSession,
    SearchParams,
    check_inputs,
    check_search,
)
from ._preview import PREVIEW_NOTE, preview_fields
from ._requests import (
    LOCAL_GRADIENTS,
    MAX_LOCAL_CYCLES,
    CancelRequest,
    CatalogRequest,
    ClearRequest,
    JobRequest,
    LiftRequest,
    LoadRequest,
    LocalRequest,
    OptimizeRequest,
    ProblemRequest,
    Request,
    SearchRequest,
)
from ._task_choice import describe as describe_task
from ._task_choice import task_of
from ._text import plain_words, with_detail
from ._warmup import WARMUP, Warmup
from ._worker import Batch, Worker

FloatArray = NDArray[np.float64]

PROGRESS_INTERVAL_S = 0.1
"""Smallest interval between progress updates sent to the view."""
SAME_ROOT = 1e-6
"""Two μ_f closer than this (relative to 1 + |μ|) are the same solution."""
TRACK_MAX_ITER = 60
"""Iterations allowed when following a solution to a changed problem."""
LIFT_STEPS = 72
"""Continuation steps once around the start fiber."""
TRACK_STEPS = 3
"""Nominal continuation steps when a solution is tracked to a changed task parameter (folds refine it)."""
PARAM_SYMBOLS = {"radius": "R", "center": "C", "link1": "l₁", "link2": "l₂", "link3": "l₃", "blend": "task blend w"}
"""How the tracked parameters are named in messages."""
MU0_SLACK = 0.01
"""How far beyond ±M_m a search may start (the μ₀ slider's range is ±M_m rounded to 0.01)."""


@dataclasses.dataclass(frozen=True)
class Status:
    """The status line: what runs now and how long the last job took."""

    running: str | None = None
    """What is running (``None`` when idle)."""
    progress: float | None = None
    """Progress of the running job in [0, 1], if known."""
    last: str | None = None
    """What the last finished job did and how long it took."""
    compiling: bool = False
    """Whether the solver is still compiling (first run only)."""


@dataclasses.dataclass(frozen=True)
class State:
    """Everything a session shows; replaced as a whole on every change."""

    request: int = 0
    """Serial number of the inputs this state answers."""
    inputs: Inputs = dataclasses.field(default_factory=Inputs)
    """The inputs of the current (possibly invalid) problem."""
    problem: Problem | None = None
    """The current problem; ``None`` while the inputs are invalid (see ``error``)."""
    error: str | None = None
    """Why the inputs give no result (the solver's message)."""
    notes: tuple[str, ...] = ()
    """Remarks about the inputs (e.g. a typed θ(t₀) projected onto the fiber)."""
    shown: Problem | None = None
    """The last valid problem: the 3D arm keeps showing it while the inputs are invalid."""
    fiber_s: float | None = None
    """Fiber coordinate s of θ(t₀), if the start fiber is a simple closed curve."""
    sweep: Sweep | None = None
    """E(μ), r(μ) of the current problem (``None`` until computed)."""
    fibers: tuple[tuple[str, FloatArray], ...] = ()
    """Fiber curves (name, θ (K, 3)) at t₀ and t₁/2 for the phase portrait."""
    search_params: SearchParams = dataclasses.field(default_factory=SearchParams)
    """Settings of the last search run."""
    last_search: SearchResult | None = None
    """The last search on the current problem."""
    last_search_label: str | None = None
    """Label of the solution the last search found (if it converged)."""
    solutions: tuple[Found, ...] = ()
    """Solutions of the current problem found so far."""
    selected: str | None = None
    """Label of the solution shown in 3D and highlighted in the plots."""
    compare: str | None = None
    """Label of a second solution shown beside the selected one."""
    catalog: Catalog | None = None
    """Every periodic solution for the current start (after "find all classes")."""
    lifting: tuple[Continuation, ...] = ()
    """Classes followed once around the start fiber (same arm, task and cost)."""
    optimum: PeriodicOptimum | None = None
    """The truly periodic optimum of a class (θ(t₀) free on the start fiber)."""
    optima: tuple[PeriodicOptimum, ...] = ()
    """The optimum of every class optimised on this task (the last one is ``optimum``)."""
    local: LocalVersusGlobal | None = None
    """The local scheme (eq. 18) over K cycles beside the global solution."""
    plane: four_link.MuPlane | None = None
    """E over the μ-plane of a 4-link arm (the heat map; ``None`` for 3 links or until computed)."""
    catalog_nd: CatalogND | None = None
    """The n ≥ 4 catalog of the current 4-link problem (its roots ranked by r)."""
    status: Status = dataclasses.field(default_factory=Status)
    """The status line."""
    messages: tuple[str, ...] = ()
    """Messages of the last job for the panel (a stalled search, a lost solution, …)."""

    def solution(self, label: str | None) -> Found | None:
        """The solution with ``label``, if any."""
        return next((f for f in self.solutions if f.label == label), None)


STATE_FIELDS = tuple(f.name for f in dataclasses.fields(State))
"""Names of the fields of :class:`State`, in order."""
_COMPARED_BY_VALUE = (NoneType, bool, int, float, str, Status, Inputs, SearchParams)
"""Field types cheap to compare by value; any other field counts as changed when its object is replaced."""


def _same(a: Any, b: Any) -> bool:
    if a is b:
        return True
    if isinstance(a, _COMPARED_BY_VALUE) and type(a) is type(b):
        return bool(a == b)
    if isinstance(a, tuple) and isinstance(b, tuple) and all(isinstance(v, str) for v in (*a, *b)):
        return a == b  # notes, messages (and two empty tuples)
    return False


def changed_fields(old: State, new: State) -> frozenset[str]:
    """Names of the :class:`State` fields that differ between ``old`` and ``new``.

    Small values (numbers, strings, :class:`Status`, :class:`Inputs`, tuples of strings)
    are compared by value; results holding arrays (problems, sweeps, solutions, …) by
    identity, which is exact because a state only ever changes by replacing a field's object.
    """
    return frozenset(name for name in STATE_FIELDS if not _same(getattr(old, name), getattr(new, name)))


class View(Protocol):
    """Receives every new :class:`State` (from the worker thread or a GUI thread)."""

    def update(self, state: State, changed: frozenset[str]) -> None:
        """Show what changed: ``changed`` names the :class:`State` fields that differ from the previous state."""


def project_onto_fiber(arm: Arm, task: CircleTask, theta: tuple[float, float, float]) -> tuple[FloatArray, str | None]:
    """The point of the start fiber nearest to a typed θ(t₀) (angles modulo 2π).

    Returns the projected θ(t₀) (the representative nearest the typed angles) and a
    note saying how far it moved, or ``None`` when the typed θ(t₀) already was on
    the fiber.
    """
    typed = np.asarray(theta, dtype=float)
    x = task.start_point
    curve = fiber_curve(arm, x, samples=1441)
    dist = np.linalg.norm(wrap_angle(curve.theta - typed[None, :]), axis=1)
    i = int(np.argmin(dist))
    ds = curve.s[1] - curve.s[0]
    grid = np.linspace(curve.s[i] - ds, curve.s[i] + ds, 201)
    pts = fiber_points(arm, x, grid)
    j = int(np.argmin(np.linalg.norm(wrap_angle(pts - typed[None, :]), axis=1)))
    projected = typed + wrap_angle(pts[j] - typed)
    moved = float(np.linalg.norm(wrap_angle(projected - typed)))
    if moved < 1e-7:
        return projected, None
    miss = float(np.linalg.norm(arm.tip(typed) - x))
    shown = ", ".join(f"{v:.4f}" for v in typed)
    proj = ", ".join(f"{v:.4f}" for v in projected)
    note = (
        f"The typed θ(t₀) = ({shown}) puts the tip {miss:.3g} away from the start point; "
        f"it was projected onto the start fiber: θ(t₀) = ({proj}), {moved:.3g} rad away."
    )
    return projected, note


def build_problem(inputs: Inputs) -> tuple[Problem, tuple[str, ...], float | None]:
    """The validated problem, notes about the start, and the fiber coordinate of θ(t₀).

    Raises:
        RedundancyError: The solver's message for bad input (circle outside the
            workspace, start near a singularity, …).
    """
    check_inputs(inputs)
    arm = Arm.create(inputs.lengths, inputs.masses)
    task = task_of(inputs)
    task.check_workspace(arm)
    start = inputs.start
    notes: list[str] = [f"Task {describe_task(task)}."] if task.family == "csv" else []
    if start.mode == "theta1":
        theta0 = start_configuration(arm, task, start.theta1, elbow=start.elbow)
    elif start.mode == "fiber":
        theta0 = start_on_fiber(arm, task, start.s)
    else:
        if start.theta0 is None:
            raise RedundancyError("no θ(t₀) was typed")
        theta0, note = project_onto_fiber(arm, task, start.theta0)
        if note:
            notes.append(note)
    problem, disc_notes = create_problem(arm, task, theta0, inputs)
    notes.extend(disc_notes)
    try:
        s: float | None = fiber_coordinate(arm, task, problem.theta0)
    except RedundancyError as exc:
        s = None
        notes.append(f"No fiber coordinate for this start: {exc}")
    return problem, tuple(notes), s


def fiber_set(problem: Problem) -> tuple[tuple[tuple[str, FloatArray], ...], tuple[str, ...]]:
    """The fibers at t₀ and t₁/2 (Fig. 4) and notes on any that cannot be drawn."""
    task = problem.task
    out: list[tuple[str, FloatArray]] = []
    notes: list[str] = []
    for name, t in (("fiber at t₀", task.t0), ("fiber at t₁/2", 0.5 * (task.t0 + task.t1))):
        try:
            out.append((name, fiber_curve(problem.arm, task.position(t), samples=361).theta))
        except RedundancyError as exc:
            notes.append(f"The {name} is not drawn: {exc}")
    return tuple(out), tuple(notes)


def classify(problem: Problem, result: SearchResult) -> HomotopyClass:
    """Homotopy class of a solution (winding number), with the reason where it cannot be computed."""
    return homotopy_class(problem, result.shot)


def parameter_path(old: Problem, new: Problem) -> list[tuple[str, float]] | None:
    """The task or arm parameters to move, one at a time, from ``old`` to ``new`` (``None``: not by tracking).

    Tracking (:func:`~redundancy_lab.core.track`) moves R, C and the link lengths;
    a change of the masses, the cost or the number of links is not a path it follows.
    """
    if old.arm.n != 3 or new.arm.n != 3 or old.cost != new.cost or not np.array_equal(old.arm.masses, new.arm.masses):
        return None
    if not same_cost(old, new):  # ρ, the potential or a disc moved: search from the old μ_f
        return None
    path: list[tuple[str, float]] = []
    if not (isinstance(old.task, CircleTask) and isinstance(new.task, CircleTask)):
        return task_path(old, new)
    values = [("radius", old.task.radius, new.task.radius), ("center", old.task.center, new.task.center)]
    values += [(f"link{i + 1}", a, b) for i, (a, b) in enumerate(zip(old.arm.lengths, new.arm.lengths, strict=True))]
    for name, a, b in values:
        if float(a) != float(b):
            path.append((name, float(b)))
    return path


def same_path(a: Task, b: Task) -> bool:
    """Whether two tasks trace the same x(t) (offset, series and time law)."""
    return a.offset == b.offset and a.coefficients == b.coefficients and a.time_law == b.time_law


def task_path(old: Problem, new: Problem) -> list[tuple[str, float]] | None:
    """The parameters to move from ``old`` to ``new`` when a task is not eq. (24)'s circle: the blend weight w
    from the old task to the new one (:func:`~redundancy_lab.core.blend_tasks`; only with the same time law),
    then the link lengths; ``None``: not by tracking."""
    path: list[tuple[str, float]] = []
    if not same_path(old.task, new.task):
        if old.task.time_law != new.task.time_law:
            return None
        path.append(("blend", 1.0))
    for i, (a, b) in enumerate(zip(old.arm.lengths, new.arm.lengths, strict=True)):
        if float(a) != float(b):
            path.append((f"link{i + 1}", float(b)))
    return path


def moved(problem: Problem, param: str, value: float, theta0: FloatArray, *, into: Task | None = None) -> Problem:
    """``problem`` with one parameter set to ``value`` and the start ``theta0`` (a tracked point's).

    ``into``: the new task when ``param`` is ``blend`` (w = ``value`` = 1 puts it in place).
    """
    task, arm = problem.task, problem.arm
    if param == "blend" or not isinstance(task, CircleTask):
        lengths = list(arm.lengths)
        if param.startswith("link"):
            lengths[int(param[4:]) - 1] = value
        new_task = into if param == "blend" and into is not None else task
        return Problem.create(Arm.create(lengths, arm.masses), new_task, np.asarray(theta0), cost=problem.cost_spec)
    radius, center = (value, task.center) if param == "radius" else (task.radius, value if param == "center" else task.center)
    lengths = list(arm.lengths)
    if param.startswith("link"):
        lengths[int(param[4:]) - 1] = value
    return Problem.create(
        Arm.create(lengths, arm.masses), CircleTask.create(radius, center), np.asarray(theta0), cost=problem.cost_spec
    )


def figures_class(value: int | None) -> str:
    """'class 0', 'class +1', … or 'class ?' (as the figures write it)."""
    if value is None:
        return "class ?"
    return f"class {value:+d}" if value else "class 0"


def same_task(a: Inputs, b: Inputs) -> bool:
    """Whether two inputs differ at most in the start (the start fiber and its classes are the same)."""
    return dataclasses.replace(a, start=b.start, samples=b.samples) == b


class Engine:
    """The solver side of one session.

    Args:
        view: Receives every new state.
        warmup: The process-wide compile warm-up to wait for before the first job.
        name: Name of the worker thread.
    """

    def __init__(self, view: View, *, warmup: Warmup = WARMUP, name: str = "session") -> None:
        self._view = view
        self._warmup = warmup.start()
        self._lock = threading.RLock()
        self._state = State()
        self._serial = 0
        self._labels = 0
        self._track: list[tuple[str, float]] = []
        self._track_problem: Problem | None = None
        """The problem at which the μ of ``_track`` are solutions (``None``: unknown, e.g. loaded)."""
        self._classes: dict[str, int | None] = {}
        """The last known class of each label (a solution searched for anew on a new task must keep it)."""
        self._last_progress = 0.0
        self.worker = Worker(self._handle, name=f"{name}-worker", on_error=self._crashed)

    # Requests: called from GUI threads; they never block. -------------------------

    @property
    def state(self) -> State:
        """The newest state."""
        with self._lock:
            return self._state

    def set_inputs(self, inputs: Inputs, *, also_track: tuple[tuple[float, str], ...] = (), preview: bool = False) -> int:
        """Recompute for new inputs; returns the request's serial number.

        Args:
            inputs: The new inputs.
            also_track: (μ, origin) of further solutions to search for on the new problem.
            preview: A drag's intermediate inputs: sweep and follow the solutions, but do not re-run
                the user's search (the next drag update would wait for it; the drag's end re-runs it).
        """
        serial = self._next_serial()
        self.submit(ProblemRequest(serial, inputs, also_track, preview))
        return serial

    def submit(self, request: Request) -> None:
        """Queue a request; it replaces a waiting one of the same ``kind``."""
        self.worker.submit(request.kind, request)

    def run_job(self, request: JobRequest) -> None:
        """Start a long job (catalog, lift, optimize, local); a newer one replaces it."""
        if type(request) not in self.JOB_HANDLERS:
            raise TypeError(f"not a job request: {request!r}")
        self.submit(request)

    def cancel_job(self) -> None:
        """Abandon the running long job at its next chunk."""
        self.submit(CancelRequest())

    def run_search(self, params: SearchParams) -> None:
        """Search μ_f from ``params.mu0`` on the current problem and add what it finds."""
        self.submit(SearchRequest(params))

    def load(self, loaded: LoadedSession) -> int:
        """Replace inputs, search settings and solutions by a loaded session (re-solved)."""
        serial = self._next_serial()
        self.submit(LoadRequest(serial, loaded))
        return serial

    def _next_serial(self) -> int:
        with self._lock:
            self._serial += 1
            return self._serial

    def select(self, label: str | None) -> None:
        """Show another solution (no computation: trajectories are kept)."""
        self._set(selected=label)

    def set_compare(self, label: str | None) -> None:
        """Show a second solution beside the selected one (``None``: none)."""
        self._set(compare=label)

    def clear_solutions(self) -> None:
        """Forget all solutions (queued, so it cannot race with a running job)."""
        self.submit(ClearRequest())

    def close(self) -> None:
        """Stop the worker; running work abandons itself at its next chunk."""
        self.worker.close(timeout=2.0)

    # Worker side. --------------------------------------------------------------------

    def _set(self, **fields: Any) -> State:
        with self._lock:
            old = self._state
            self._state = dataclasses.replace(old, **fields)
            state = self._state
        changed = changed_fields(old, state)
        if changed:
            self._view.update(state, changed)
        return state

    def _status(
        self, running: str | None, *, progress: float | None = None, last: str | None = None, compiling: bool = False
    ) -> None:
        old = self.state.status
        self._set(
            status=Status(running=running, progress=progress, last=old.last if last is None else last, compiling=compiling),
        )

    def _progress(self, what: str) -> Callable[[float], None]:
        def report(fraction: float) -> None:
            now = time.monotonic()
            if now - self._last_progress >= PROGRESS_INTERVAL_S and fraction < 1.0:
                self._last_progress = now
                self._status(what, progress=fraction)

        return report

    def _crashed(self, exc: BaseException) -> None:
        import traceback

        traceback.print_exception(exc)
        self._set(
            status=Status(last=f"internal error: {type(exc).__name__}: {exc}"),
            messages=(f"Internal error (the server keeps serving): {type(exc).__name__}: {exc}",),
        )

    def _preview(self, batch: Batch) -> bool:
        """Show the numpy preview of a waiting problem request while the solver compiles (see :mod:`._preview`)."""
        if ProblemRequest.kind not in batch or LoadRequest.kind in batch or self._warmup.wait(0):
            return False
        req: ProblemRequest = batch.requests[ProblemRequest.kind]
        st = self._warmup.status()
        self._set(status=Status(running=st.describe(), progress=st.fraction, compiling=True))
        fields = preview_fields(req.inputs)
        if fields is None:
            return False
        self._set(request=req.serial, **fields)
        return True

    def _compile_status(self) -> None:
        """Keep the compile status moving (its own thread: the worker may be busy with the preview)."""
        while not self._warmup.wait(0.25) and not self.worker.closed:
            st = self._warmup.status()
            with self._lock:  # never after the worker's "compiled" status (set under the same lock)
                if st.visible and not self._warmup.wait(0):
                    note = f" · {PREVIEW_NOTE}" if isinstance(self._state.sweep, PreviewSweep) else ""
                    self._set(status=Status(running=st.describe() + note, progress=st.fraction, compiling=True))

    def _await_warmup(self, batch: Batch | None = None) -> bool:
        if not self._warmup.wait(0) and getattr(self, "_ticker", None) is None:
            self._ticker = threading.Thread(target=self._compile_status, name="dashboard-compile-status", daemon=True)
            self._ticker.start()
        previewed = batch is not None and self._preview(batch)
        while not self._warmup.wait(0.25):
            if self.worker.closed:
                return False
            if previewed and self.worker.superseded(ProblemRequest.kind, LoadRequest.kind):
                return False  # newer inputs: this batch is handed back (newest wins) and previewed again
        with self._lock:
            if self.state.status.compiling:
                st = self._warmup.status()
                self._set(status=Status(last=f"compiled the solver in {st.elapsed_s:.1f} s (first run only)"))
        return True

    def _handle(self, batch: Batch) -> None:
        if not self._await_warmup(batch):
            return
        tic = time.perf_counter()
        done: list[str] = []
        messages: list[str] = []
        try:
            if ClearRequest.kind in batch:
                batch.take(ClearRequest.kind)
                self._track = []
                self._track_problem = None
                self._set(solutions=(), selected=None, compare=None, last_search_label=None)
                done.append("cleared the solutions")
            if LoadRequest.kind in batch:
                load: LoadRequest = batch.take(LoadRequest.kind)
                self._classes = {}
                self._track, self._track_problem = loaded_track(
                    load.loaded,
                    tol=load.loaded.search.tol,
                    max_iter=TRACK_MAX_ITER,
                    stop=self.worker.stopper("problem", "load"),
                    messages=messages,
                )
                self._set(search_params=load.loaded.search, selected=load.loaded.selected)
                batch.drop(ProblemRequest.kind)
                done.extend(self._problem(load.serial, load.loaded.inputs, rerun=True, messages=messages))
            if CancelRequest.kind in batch:
                batch.take(CancelRequest.kind)
                batch.drop("job")
            if ProblemRequest.kind in batch:
                req: ProblemRequest = batch.take(ProblemRequest.kind)
                rerun = SearchRequest.kind not in batch and not req.preview
                done.extend(self._problem(req.serial, req.inputs, rerun=rerun, messages=messages, extra=req.also_track))
            if SearchRequest.kind in batch:
                done.extend(self._search(batch.take(SearchRequest.kind).params, messages=messages, origin="search"))
            if "job" in batch:
                done.extend(self._job(batch.take("job"), messages))
            for kind in batch.kinds:
                batch.drop(kind)
        except Cancelled:
            self._status(
                None, last="cancelled" if self.worker.superseded(CancelRequest.kind) else "superseded by a newer request"
            )
            return
        elapsed = time.perf_counter() - tic
        if done:
            self._set(status=Status(last=f"{'; '.join(done)}: {elapsed:.2f} s"), messages=tuple(messages))

    def _problem(
        self, serial: int, inputs: Inputs, *, rerun: bool, messages: list[str], extra: tuple[tuple[float, str], ...] = ()
    ) -> list[str]:
        if four_link.links_of(inputs) == 4:  # the μ-plane, the n ≥ 4 catalog (see _four_link)
            return four_link.problem(self, serial, inputs, rerun=rerun, messages=messages, extra=extra)
        self._track = [(lbl, mu) for lbl, mu in self._track if isinstance(mu, float)]  # drop 4-link μ
        self._status("building the problem")
        if not same_task(self.state.inputs, inputs):
            self._set(lifting=(), optimum=None, optima=())
        try:
            problem, notes, s = build_problem(inputs)
        except RedundancyError as exc:
            self._set(
                request=serial,
                inputs=inputs,
                problem=None,
                error=str(exc),
                notes=(),
                sweep=None,
                fibers=(),
                fiber_s=None,
                last_search=None,
                last_search_label=None,
                solutions=(),
                catalog=None,
                local=None,
                plane=None,
                catalog_nd=None,
            )
            return ["invalid input"]
        self._classes.update({f.label: f.solution.homotopy_class.value for f in self.state.solutions})
        # Nothing of the previous problem may be drawn with this one's inputs: its sweep,
        # fibers, solutions and search are cleared until recomputed (figures keep showing
        # the last result, labelled with its own inputs, meanwhile).
        self._set(
            request=serial,
            inputs=inputs,
            problem=problem,
            shown=problem,
            error=None,
            notes=notes,
            fiber_s=s,
            sweep=None,
            fibers=(),
            solutions=(),
            last_search=None,
            last_search_label=None,
            catalog=None,
            local=None,
            plane=None,
            catalog_nd=None,
        )
        stop = self.worker.stopper("problem", "load")
        self._status(f"sweep of {inputs.samples} samples", progress=0.0)
        result = sweep(
            problem, samples=inputs.samples, should_stop=stop, progress=self._progress(f"sweep of {inputs.samples} samples")
        )
        fibers, fiber_notes = fiber_set(problem)
        if not bool(np.any(result.shots.ok)):
            reasons = [f for f in result.shots.failed if f]
            common = max(set(reasons), key=reasons.count) if reasons else "unknown"
            self._set(
                error=f"Every shot of the sweep failed (mostly: {common}).",
                sweep=None,
                fibers=fibers,
            )
            return [f"sweep of {inputs.samples} samples (all failed)"]
        self._set(sweep=result, fibers=fibers, notes=notes + fiber_notes)
        done = [f"sweep of {inputs.samples} samples"]
        if problem.task.family == "csv":  # the harmonics the fit chose, in the status line too
            done.insert(0, f"csv path of {problem.task.harmonics} harmonic{'s' if problem.task.harmonics > 1 else ''}")
        if stop():
            raise Cancelled("superseded")
        tracked = self._follow(problem, stop, messages)
        if tracked:
            done.append(f"followed {tracked} solution{'s' if tracked > 1 else ''}")
        chosen: str | None = None
        for mu, origin in extra:
            res = search(
                problem, mu, method="newton", tol=self.state.search_params.tol, max_iter=TRACK_MAX_ITER, should_stop=stop
            )
            if res.converged:
                chosen = self._add(problem, res, origin)
                self._set(selected=chosen)
            else:
                messages.append(with_detail(f"No solution found from μ = {mu:.6g} ({origin}).", res.message))
        if rerun:
            params = self.state.search_params
            done.extend(self._search(params, messages=messages, origin="search", quiet=True))
            if chosen is not None:
                self._set(selected=chosen)  # the solution asked for stays selected (e.g. the optimum's class)
        return done

    def _follow(self, problem: Problem, stop: Callable[[], bool], messages: list[str]) -> int:
        """Follow the solutions of the previous problem to this one, keeping their labels.

        When only R, C or the link lengths changed, each solution is tracked along
        its branch (:func:`~redundancy_lab.core.track`, one parameter at a time), so
        it keeps its homotopy class; a fold or a lost branch is announced. Otherwise
        (or where tracking cannot start) it is searched for from its old μ_f.
        """
        params = self.state.search_params
        old = self._track_problem
        path = None if old is None else parameter_path(old, problem)
        if path is None and old is not None and self._track and old.task.time_law != problem.task.time_law:
            messages.append(
                f"The time law changed ({old.task.time_law} → {problem.task.time_law}): the solutions cannot be tracked "
                "(a blend of two tasks needs one time law), so each is searched for anew from its μ_f and kept only in its class."
            )
        hold = "s" if self.state.inputs.start.mode == "fiber" else "theta1"
        found: list[Found] = []
        kept: list[tuple[str, float]] = []
        for label, mu in self._track:
            if stop():
                raise Cancelled("superseded")
            start, origin = mu, f"followed from μ_f = {mu:.6g}"
            klass: int | None = None
            if old is not None and path:
                tracked = self._track_one(old, path, label, mu, hold, stop, messages, into=problem.task)
                if tracked is None:
                    continue  # folded or lost: announced
                if tracked is not False:
                    start, klass = tracked
                    origin = f"tracked from μ_f = {mu:.6g} ({', '.join(PARAM_SYMBOLS[n] for n, _ in path)} moved)"
            circles = old is not None and isinstance(old.task, CircleTask) and isinstance(problem.task, CircleTask)
            if klass is None and old is not None and not circles and not same_path(old.task, problem.task):
                klass = self._classes.get(label)  # searched for anew on another path: it must keep its class
            res = search(
                problem, start, sigma=params.sigma, tol=params.tol, max_iter=TRACK_MAX_ITER, method="newton", should_stop=stop
            )
            if not res.converged:
                messages.append(
                    with_detail(
                        f"{label} was lost: it could not be found again on the new task.",
                        f"from its old μ_f = {mu:.6g} the search {res.status}: {res.message}",
                    )
                )
                continue
            twin = next((f for f in found if self._same(float(f.solution.mu[0]), float(res.mu_f[0]))), None)
            if twin is not None:
                messages.append(f"{label} is now the same solution as {twin.label} (μ_f = {float(res.mu_f[0]):.6g}); dropped.")
                continue
            sol = self._found(problem, label, res, origin)
            landed = sol.solution.homotopy_class.value
            if klass is not None and landed != klass:
                messages.append(
                    f"{label} ({figures_class(klass)}) is lost: the tracked branch ends in "
                    f"{figures_class(landed)} on the new task."
                )
                continue
            found.append(sol)
            kept.append((label, float(sol.solution.mu[0])))
        self._track = kept
        self._track_problem = problem
        state = self.state
        selected = state.selected if any(f.label == state.selected for f in found) else (found[0].label if found else None)
        compare = state.compare if any(f.label == state.compare for f in found) else None
        self._set(solutions=tuple(found), selected=selected, compare=compare)
        return len(found)

    def _track_one(
        self,
        old: Problem,
        path: list[tuple[str, float]],
        label: str,
        mu: float,
        hold: str,
        stop: Callable[[], bool],
        messages: list[str],
        *,
        into: Task | None = None,
    ) -> tuple[float, int] | bool | None:
        """Track one solution along ``path``: (μ_f, class) at the end, ``None`` if it folds or is lost
        (announced in ``messages``), ``False`` if tracking cannot start (search from the old μ_f instead)."""
        at = old
        klass: int | None = None
        for param, to in path:
            try:
                blend = {"into": into} if param == "blend" else {}
                tr = track(at, param, to, mu0=mu, hold=hold, method="newton", steps=TRACK_STEPS, should_stop=stop, **blend)
            except RedundancyError as exc:
                if param == "blend":  # the new task is not reachable from the old by blending: say so, search anew
                    messages.append(with_detail(f"{label} could not be tracked to the new task; searched for anew.", exc))
                return False
            klass = tr.homotopy_class
            name = f"{label} ({figures_class(klass)})"
            sym = PARAM_SYMBOLS[param]
            for event in tr.events:
                if event.kind == "fold":
                    messages.append(
                        f"{name} ends at {sym} = {event.param:.4g}: its branch folds (it meets another solution "
                        f"of its class and both vanish beyond)."
                    )
                else:
                    messages.append(with_detail(f"{name} could not be followed beyond {sym} = {event.param:.4g}.", event.reason))
            if not tr.complete:
                if not tr.events:
                    messages.append(f"{name} could not be followed beyond {sym} = {tr.points[-1].param:.4g}.")
                return None
            last = tr.points[-1].solution
            mu = float(last.mu[0])
            at = moved(at, param, to, last.theta0, into=into)
        assert klass is not None
        return mu, klass

    @staticmethod
    def _same(a: float, b: float) -> bool:
        return abs(a - b) <= SAME_ROOT * (1.0 + abs(a))

    def _found(
        self, problem: Problem, label: str, result: SearchResult, origin: str, klass: HomotopyClass | None = None
    ) -> Found:
        t, theta, theta_dot, _ = trajectory(problem, result.mu_f, samples=TRAJECTORY_SAMPLES)
        labelled = classify(problem, result) if klass is None else klass
        return Found(
            label=label,
            solution=dataclasses.replace(result.shot.solution, homotopy_class=labelled),
            result=result,
            t=t,
            theta=theta,
            origin=origin,
            theta_dot=theta_dot,
        )

    def _new_label(self) -> str:
        used = {f.label for f in self.state.solutions} | {lbl for lbl, _ in self._track}
        while True:
            self._labels += 1
            label = f"S{self._labels}"
            if label not in used:
                return label

    def _search(self, params: SearchParams, *, messages: list[str], origin: str, quiet: bool = False) -> list[str]:
        state = self.state
        problem = state.problem
        if problem is not None and problem.arm.n >= 4:
            return four_link.run_search(self, params, messages=messages, origin=origin, quiet=quiet)
        if problem is None:
            messages.append("No search: the inputs are invalid." if state.error else "No search: no problem yet.")
            return []
        self._status(f"search from μ₀ = {params.mu0:.4g} ({params.method})")
        try:
            check_search(params)
            mm = problem.manipulability
            if abs(params.mu0) > mm + MU0_SLACK:
                raise RedundancyError(
                    f"μ₀ = {params.mu0:.6g} is outside [−M_m, M_m] = [{-mm:.4g}, {mm:.4g}] (the range of its slider)"
                )
            res = search(
                problem,
                params.mu0,
                sigma=params.sigma,
                tol=params.tol,
                max_iter=params.max_iter,
                method=params.method,
                should_stop=self.worker.stopper("problem", "load", "search"),  # newest wins
            )
        except RedundancyError as exc:
            messages.append(with_detail(f"Search not run: {plain_words(str(exc))}", exc))
            self._set(search_params=params, last_search=None, last_search_label=None)
            return ["search (bad settings)"]
        if not res.converged:
            messages.append(
                with_detail(
                    f"The search from μ₀ = {params.mu0:.4g} did not close the loop. Try another μ₀ (E(μ) shows where "
                    "E dips to 0) or the method newton.",
                    f"{res.status}: {res.message}",
                )
            )
            self._set(search_params=params, last_search=res, last_search_label=None)
            return [f"search {res.status}"]
        label = self._add(problem, res, f"{origin} from μ₀ = {params.mu0:.4g} ({params.method})")
        self._set(search_params=params, last_search=res, last_search_label=label, selected=label)
        return [] if quiet else [f"search converged in {res.iterations} iterations"]

    def _add(self, problem: Problem, res: SearchResult, origin: str, klass: HomotopyClass | None = None) -> str:
        """Add a converged result as a solution (or refresh the one it equals); its label."""
        mu = float(res.mu_f[0])
        sols = list(self.state.solutions)
        for i, f in enumerate(sols):
            if self._same(float(f.solution.mu[0]), mu):
                sols[i] = self._found(problem, f.label, res, f.origin, klass)
                self._set(solutions=tuple(sols))
                return f.label
        label = self._new_label()
        sols.append(self._found(problem, label, res, origin, klass))
        if len(sols) > MAX_SOLUTIONS:
            sols = sols[-MAX_SOLUTIONS:]
        self._track = [(f.label, float(f.solution.mu[0])) for f in sols]
        self._track_problem = problem
        self._set(solutions=tuple(sols))
        return label

    # Long jobs. ---------------------------------------------------------------------

    def _job_stop(self) -> Callable[[], bool]:
        return self.worker.stopper("problem", "load", "job", "cancel")

    def _job_progress(self, what: str) -> Callable[[float], None]:
        """Progress reporter that also cancels (for core functions without ``should_stop``)."""
        stop = self._job_stop()
        report = self._progress(what)

        def progress(fraction: float) -> None:
            if stop():
                raise Cancelled(f"{what} cancelled")
            report(fraction)

        return progress

    def _job(self, request: JobRequest, messages: list[str]) -> list[str]:
        name = request.name
        problem = self.state.problem
        if problem is None:
            messages.append(f"No {name}: the inputs are invalid." if self.state.error else f"No {name}: no problem yet.")
            return []
        try:
            return self.JOB_HANDLERS[type(request)](self, problem, request, messages)
        except RedundancyError as exc:
            messages.append(with_detail(f"The {name} could not run: {plain_words(str(exc))}", exc))
            return [f"{name} (not possible)"]

    def _job_catalog(self, problem: Problem, request: CatalogRequest, messages: list[str]) -> list[str]:
        if problem.arm.n >= 4:
            return four_link.job_catalog(self, problem, messages)
        what = "catalog: every periodic solution on [−M_m, M_m]"
        self._status(what, progress=0.0)
        cat = catalog(problem, should_stop=self._job_stop(), progress=self._job_progress(what))
        tol = self.state.search_params.tol
        for sol in cat.solutions:
            mu = sol.solution.mu
            res = search(problem, mu, method="newton", tol=tol, max_iter=TRACK_MAX_ITER, should_stop=self._job_stop())
            if res.converged:
                self._add(problem, res, "catalog", sol.solution.homotopy_class)
        classes = cat.classes
        klass = f"classes {', '.join(f'{k:+d}' if k else '0' for k in classes)}" if classes else "no classes"
        text = f"Catalog: {len(cat.solutions)} periodic solutions ({klass}), {len(cat.traps)} traps of the paper's iteration"
        text += (
            f" (Zᵀe = 0, e ≠ 0), {len(cat.gaps)} gaps" + (f": {'; '.join(g.reason for g in cat.gaps)}" if cat.gaps else "") + "."
        )
        messages.append(text)
        messages.extend(cat.warnings)
        self._set(catalog=cat)
        return [f"catalog of {len(cat.solutions)} solutions"]

    def _job_lift(self, problem: Problem, request: LiftRequest, messages: list[str]) -> list[str]:
        sel = self.state.solution(request.label or self.state.selected)
        if sel is None:
            messages.append("Select a solution to follow around the start fiber.")
            return []
        what = f"following {sel.label} around the start fiber"
        self._status(what, progress=0.0)
        path = continue_class(
            problem,
            mu0=float(sel.solution.mu[0]),
            steps=LIFT_STEPS,
            should_stop=self._job_stop(),
            progress=self._job_progress(what),
            listing=self.state.catalog,
        )
        kept = tuple(c for c in self.state.lifting if c.homotopy_class != path.homotopy_class)
        if path.failure:
            messages.append(
                with_detail(
                    f"Following {sel.label} around the start fiber stopped part of the way round (there it may meet "
                    "another solution of its class).",
                    path.failure,
                )
            )
        elif path.closes is False:
            messages.append(f"The continuation of {sel.label} went once round but did not come back to its μ_f.")
        if path.folds and path.closes:
            where = ", ".join(f"s = {s:.4f}" for s, _ in path.folds)
            round_or_loop = "went once round the fiber" if path.winding else "is a loop beside the fiber's turn"
            messages.append(
                f"The branch of {sel.label} turns back in s at {len(path.folds)} folds ({where}; diamonds in the "
                f"lifting plot), where two solutions of its class meet; followed through them, it {round_or_loop} "
                "and came back to its start."
            )
        self._set(lifting=(*kept, path))
        return [f"followed {sel.label} around the fiber ({len(path.points)} points)"]

    def _job_optimize(self, problem: Problem, request: OptimizeRequest, messages: list[str]) -> list[str]:
        klass = request.klass
        if klass is None:
            sel = self.state.solution(self.state.selected)
            klass = sel.solution.homotopy_class.value if sel is not None else None
            klass = 0 if klass is None else klass
        what = f"optimising the start of class {klass} over the start fiber"
        self._status(what, progress=0.0)
        opt = optimize_start(problem, int(klass), progress=self._job_progress(what), listing=self.state.catalog)
        p, star, given = opt.optimum.point, opt.optimum.point.solution, opt.given.solution
        gain = 100.0 * (1.0 - star.r / given.r) if given.r else 0.0
        compared = (
            f"{gain:.2f}% lower"
            if gain >= 0.0
            else f"{-gain:.2f}% higher: the scan stopped before coming back round to the given start, so the class's "
            "cheapest start may lie on the unscanned side of it"
        )
        th = ", ".join(f"{v:.4f}" for v in star.theta0)
        messages.append(
            f"Optimal start of class {klass}: s* = {p.s:.5f}, θ(t₀)* = ({th}), r = {star.r:.6g} "
            f"vs {given.r:.6g} at the given start ({compared}); ‖θ̇(t₁) − θ̇(t₀)‖ = {star.velocity_mismatch:.2e} "
            f"there (vs {given.velocity_mismatch:.2e}); "
            f"closure after 5 periods {opt.closure_error_5:.2e} rad. Press 'Go to the optimal start' to go there."
        )
        lifting = tuple(c for c in self.state.lifting if c.homotopy_class != opt.continuation.homotopy_class)
        optima = tuple(o for o in self.state.optima if o.homotopy_class.value != opt.homotopy_class.value)
        self._set(optimum=opt, optima=(*optima, opt), lifting=(*lifting, opt.continuation))
        return [f"optimal start of class {klass}"]

    def _job_local(self, problem: Problem, request: LocalRequest, messages: list[str]) -> list[str]:
        cycles, gradient = request.cycles, request.gradient
        if isinstance(cycles, bool) or not isinstance(cycles, int) or not 1 <= cycles <= MAX_LOCAL_CYCLES:
            raise RedundancyError(f"cycles K must be an integer in [1, {MAX_LOCAL_CYCLES}], got {cycles!r}")
        if gradient not in LOCAL_GRADIENTS:
            raise RedundancyError(f"criterion y must be one of {', '.join(LOCAL_GRADIENTS)}, got {gradient!r}")
        what = f"local scheme (eq. 18) for {cycles} cycles"
        self._status(what, progress=0.0)
        mu0 = self.state.solution(self.state.selected)
        result = compare(
            problem,
            cycles,
            gradient=gradient,
            mu0=np.zeros(problem.n_mu) if mu0 is None else mu0.result.mu_f,
            progress=self._job_progress(what),
        )
        messages.append(
            f"Local scheme (y = {gradient}): drift after {cycles} cycles {result.local.drift[-1]:.3g} rad; "
            f"global solution re-planned each cycle: {result.global_.drift[-1]:.2e} rad."
        )
        self._set(local=result)
        return [f"local scheme over {cycles} cycles"]

    JOB_HANDLERS: ClassVar[dict[type, Callable[..., list[str]]]] = {
        CatalogRequest: _job_catalog,
        LiftRequest: _job_lift,
        OptimizeRequest: _job_optimize,
        LocalRequest: _job_local,
    }
    """Long job type → its handler ``(engine, problem, request, messages) -> what it did``."""
