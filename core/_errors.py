"""The one exception type of the core, and the messages of failed integrations."""

from __future__ import annotations


class RedundancyError(ValueError):
    """Bad input to the solver: the message says what is wrong and by how much.

    Every check in :mod:`core` raises this type (a :class:`ValueError`), so a caller
    needs one ``except`` clause to report any bad input without a traceback.
    """


# Status codes returned by the compiled integrator (see ``core._kernel``).
STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_UNDERFLOW = 2
STATUS_NONFINITE = 3
STATUS_SINGULAR = 4
STATUS_DRIFT = 5

FAILURE_REASONS: dict[int, str] = {
    STATUS_MAX_STEPS: "too many integration steps (the motion is too fast to follow)",
    STATUS_STEP_UNDERFLOW: "step size fell below the resolution of t (the ODE blows up)",
    STATUS_NONFINITE: "non-finite joint state (the ODE blew up)",
    STATUS_SINGULAR: "the arm reached a singular configuration (J loses rank)",
    STATUS_DRIFT: "the tip drifted off the circle (integration inaccurate)",
}


def failure_reason(status: int) -> str | None:
    """The human-readable reason of an integration status, ``None`` for success."""
    if status == STATUS_OK:
        return None
    return FAILURE_REASONS.get(int(status), f"unknown integrator status {status}")


def require(condition: bool, message: str) -> None:
    """Raise :class:`RedundancyError` with ``message`` unless ``condition`` holds."""
    if not condition:
        raise RedundancyError(message)


def distinct(value: float, limit: float) -> tuple[str, str]:
    """``value`` and ``limit`` formatted with enough significant digits (3 or more) that they read differently.

    A message such as "E = 1e-06 > 1e-06" (both rounded to three digits) says nothing;
    this gives ("1.0004e-06", "1e-06").
    """
    for digits in range(3, 18):
        a, b = f"{value:.{digits}g}", f"{limit:.{digits}g}"
        if a != b:
            return a, b
    return repr(value), repr(limit)
