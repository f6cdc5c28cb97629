"""The redundancy-lab dashboard: a live viser + plotly lab for homotopy classes.

``redundancy-lab`` (no command) calls :func:`serve`, which starts a viser server on
the paper's Task 1 from solution A's start. Each browser tab gets its own
:class:`Session` (controls, plots, 3D scene) backed by its own :class:`Engine`, whose
background :class:`Worker` computes only the newest request.

Use :func:`start` to run the server in-process (tests, scripts), :func:`serve`
to block until interrupted, and :func:`attach` to add the dashboard to a viser server
of your own.
"""

from ._engine import Engine, State, Status, View, build_problem, project_onto_fiber
from ._model import Found, Inputs, LoadedSession, SearchParams, SessionFileError, Start, session_from_json, session_to_json
from ._server import Dashboard, PortBusyError, attach, serve, start
from ._session import Session
from ._warmup import WARMUP, Warmup
from ._worker import Batch, Worker

__all__ = [
    "WARMUP",
    "Batch",
    "Dashboard",
    "Engine",
    "Found",
    "Inputs",
    "LoadedSession",
    "PortBusyError",
    "SearchParams",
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
    "project_onto_fiber",
    "serve",
    "session_from_json",
    "session_to_json",
    "start",
]
