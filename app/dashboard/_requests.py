"""Typed requests a session sends its :class:`~redundancy_lab.app.dashboard.Engine`.

Each request is a small frozen dataclass. Its class attribute ``kind`` names the
worker's queue slot (the newest request of a kind replaces a waiting one), so all
long jobs share the kind ``job``: a newer job replaces the running one. The engine
dispatches a job by its type through one table (type → handler).
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from ._model import Inputs, LoadedSession, SearchParams

MAX_LOCAL_CYCLES = 50
"""Most cycles of the local scheme a session may ask for."""
LOCAL_GRADIENTS = ("none", "manipulability", "home")
"""Criteria y of eq. (18) offered by the dashboard."""


@dataclasses.dataclass(frozen=True)
class ProblemRequest:
    """Recompute everything for new inputs."""

    kind: ClassVar[str] = "problem"
    serial: int
    """Serial number of these inputs (``State.request`` once answered)."""
    inputs: Inputs
    """The new inputs."""
    also_track: tuple[tuple[float, str], ...] = ()
    """(μ, origin) of further solutions to search for on the new problem."""
    preview: bool = False
    """A drag's intermediate inputs: the user's search is not re-run (the drag's end submits the full request)."""


@dataclasses.dataclass(frozen=True)
class SearchRequest:
    """Search μ_f on the current problem and add what it finds."""

    kind: ClassVar[str] = "search"
    params: SearchParams
    """The search settings."""


@dataclasses.dataclass(frozen=True)
class LoadRequest:
    """Replace inputs, search settings and solutions by a loaded session (re-solved)."""

    kind: ClassVar[str] = "load"
    serial: int
    """Serial number of the loaded inputs."""
    loaded: LoadedSession
    """The validated session file."""


@dataclasses.dataclass(frozen=True)
class ClearRequest:
    """Forget all solutions."""

    kind: ClassVar[str] = "clear"


@dataclasses.dataclass(frozen=True)
class CancelRequest:
    """Abandon the running long job at its next chunk."""

    kind: ClassVar[str] = "cancel"


@dataclasses.dataclass(frozen=True)
class CatalogRequest:
    """Every periodic solution on [−M_m, M_m] (the catalog)."""

    kind: ClassVar[str] = "job"
    name: ClassVar[str] = "catalog"


@dataclasses.dataclass(frozen=True)
class LiftRequest:
    """Follow a solution's class once around the start fiber (continuation)."""

    kind: ClassVar[str] = "job"
    name: ClassVar[str] = "lift"
    label: str | None = None
    """The solution to follow (``None``: the selected one)."""


@dataclasses.dataclass(frozen=True)
class OptimizeRequest:
    """The truly periodic optimum of a class (θ(t₀) free on the start fiber)."""

    kind: ClassVar[str] = "job"
    name: ClassVar[str] = "optimize"
    klass: int | None = None
    """The homotopy class (``None``: the selected solution's, else 0)."""


@dataclasses.dataclass(frozen=True)
class LocalRequest:
    """The local scheme (eq. 18) over K cycles beside the global solution."""

    kind: ClassVar[str] = "job"
    name: ClassVar[str] = "local"
    cycles: int = 5
    """Cycles K, in [1, :data:`MAX_LOCAL_CYCLES`]."""
    gradient: str = "none"
    """Criterion y of eq. (18), one of :data:`LOCAL_GRADIENTS`."""


JobRequest = CatalogRequest | LiftRequest | OptimizeRequest | LocalRequest
"""A long job (cancellable, with progress)."""
Request = ProblemRequest | SearchRequest | LoadRequest | ClearRequest | CancelRequest | JobRequest
"""Anything a session asks its engine for."""
