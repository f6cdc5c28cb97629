"""The redundancy-lab dashboard: a live viser + plotly lab for homotopy classes.

``redundancy-lab`` (no command) calls :func:`serve`, which starts a viser server on
the paper's Task 1 from solution A's start. Each browser tab gets its own
:class:`Session` (controls, plots, 3D scene) backed by its own :class:`Engine`, whose
background :class:`Worker` computes only the newest request.

Use :func:`start` to run the server in-process (tests, scripts), :func:`serve`
to block until interrupted, and :func:`attach` to add the dashboard to a viser server
of your own.
"""

from ._engine import Engine, State, Status, View, build_problem, changed_fields, project_onto_fiber
from ._export import NothingToExport, sweep_csv, trajectories_csv
from ._model import (
    BOUNDS,
    Found,
    Inputs,
    LoadedSession,
    SearchParams,
    SessionFileError,
    Start,
    session_from_json,
    session_to_json,
)
from ._render import PARTS, Part, parts_for
from ._requests import (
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
from ._server import Dashboard, PortBusyError, attach, serve, start
from ._session import Session
from ._text import escape_markdown
from ._warmup import WARMUP, Warmup
from ._worker import Batch, Worker

__all__ = [
    "BOUNDS",
    "PARTS",
    "WARMUP",
    "Batch",
    "CancelRequest",
    "CatalogRequest",
    "ClearRequest",
    "Dashboard",
    "Engine",
    "Found",
    "Inputs",
    "JobRequest",
    "LiftRequest",
    "LoadRequest",
    "LoadedSession",
    "LocalRequest",
    "NothingToExport",
    "OptimizeRequest",
    "Part",
    "PortBusyError",
    "ProblemRequest",
    "Request",
    "SearchParams",
    "SearchRequest",
    "Session",
    "SessionFileError",
    "Start",
    "State",
    "Status",
    "View",
    "Warmup",
    "Worker",
    "attach",
    "build_problem",
    "changed_fields",
    "escape_markdown",
    "parts_for",
    "project_onto_fiber",
    "serve",
    "session_from_json",
    "session_to_json",
    "start",
    "sweep_csv",
    "trajectories_csv",
]
