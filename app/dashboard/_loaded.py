"""Solutions of a loaded session file: re-solved at their own task, then tracked to the session's.

A version 2 session file saves, with each solution, the task it was solved at (arm,
cost, circle, start). :func:`loaded_track` re-solves each μ_f there (Newton from the
saved root), so the engine knows where the solutions are solutions and follows them to
the session's task with core's ``track`` like any other change of R, C or the link
lengths: labels and homotopy classes survive, and a fold on the way is announced.
Solutions of a version 1 file (no task), or of several different tasks, are searched
for on the session's task from their μ_f, as before.
"""

from __future__ import annotations

from collections.abc import Callable

from redundancy_lab.core import Problem, RedundancyError, search

from ._model import LoadedSession
from ._text import with_detail


def loaded_track(
    loaded: LoadedSession, *, tol: float, max_iter: int, stop: Callable[[], bool], messages: list[str]
) -> tuple[list[tuple[str, float]], Problem | None]:
    """(label, μ_f) of the loaded solutions and the problem where they are solutions (``None``: unknown).

    Args:
        loaded: The validated session file.
        tol: Search tolerance of the re-solve.
        max_iter: Iterations allowed for each re-solve.
        stop: Abandons the re-solve (raises ``Cancelled``) when a newer request waits.
        messages: Receives what could not be re-solved.
    """
    from ._engine import build_problem  # (the engine imports this module)

    as_saved = list(loaded.solutions)
    tasks = loaded.tasks
    if not as_saved or len(tasks) != len(as_saved) or any(t is None for t in tasks) or len(set(tasks)) != 1:
        return as_saved, None
    try:
        problem, _, _ = build_problem(tasks[0])  # type: ignore[arg-type]
    except RedundancyError as exc:
        messages.append(with_detail("The task saved with the solutions is not valid here: they are searched for anew.", exc))
        return as_saved, None
    kept: list[tuple[str, float]] = []
    for label, mu in as_saved:
        res = search(problem, mu, method="newton", tol=tol, max_iter=max_iter, should_stop=stop)
        if not res.converged:
            messages.append(
                with_detail(f"{label} did not re-solve at its saved task: all solutions are searched for anew.", res.message)
            )
            return as_saved, None
        kept.append((label, float(res.mu_f[0])))
    return kept, problem
