"""Compile the solver once per process, in the background, and say how far it got.

The compiled kernel (numba) may need 10–30 s on its first call when its cache is
cold. :class:`Warmup` makes that first call on a tiny problem in its own thread as
soon as the server starts, one stage at a time, so sessions can show "compiling
(first run only)" with progress instead of looking frozen. With a warm cache it
finishes in well under a second and nobody sees it.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable

EXPECTED_S = (4.0, 12.0, 8.0)
"""Rough cold-cache compile time of each stage [s] (for the progress estimate only)."""
STAGES = ("kinematics", "batch shooter", "trajectory integrator")
"""What each stage compiles."""
SHOW_AFTER_S = 0.4
"""Warm-ups shorter than this are not announced (the cache was warm)."""


@dataclasses.dataclass(frozen=True)
class WarmupStatus:
    """A snapshot of the warm-up."""

    done: bool
    """Whether every stage has finished."""
    stage: int
    """Index of the running stage (``len(STAGES)`` when done)."""
    elapsed_s: float
    """Time since the warm-up started."""
    stage_elapsed_s: float
    """Time since the running stage started."""
    error: str | None
    """Why the warm-up failed, if it did (the solver will report it again on use)."""

    @property
    def fraction(self) -> float:
        """Estimated progress in [0, 1]."""
        if self.done:
            return 1.0
        before = sum(EXPECTED_S[: self.stage])
        return (before + min(self.stage_elapsed_s, 0.9 * EXPECTED_S[self.stage])) / sum(EXPECTED_S)

    @property
    def visible(self) -> bool:
        """Whether sessions should announce the compilation."""
        return not self.done and self.elapsed_s >= SHOW_AFTER_S

    def describe(self) -> str:
        """E.g. 'compiling the solver (first run only): batch shooter, stage 2/3, 7 s'."""
        if self.done:
            return "solver ready" if self.error is None else f"solver warm-up failed: {self.error}"
        return (
            f"compiling the solver (first run only): {STAGES[self.stage]}, stage {self.stage + 1}/{len(STAGES)}, "
            f"{self.elapsed_s:.0f} s"
        )


class Warmup:
    """Runs the three compile stages once in a daemon thread (start with :meth:`start`)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._stage = 0
        self._t0: float | None = None
        self._stage_t0 = 0.0
        self._t_end: float | None = None
        self._error: str | None = None
        self._thread: threading.Thread | None = None

    def start(self) -> Warmup:
        """Start the warm-up thread (idempotent)."""
        with self._lock:
            if self._thread is None:
                self._t0 = time.monotonic()
                self._thread = threading.Thread(target=self._run, name="dashboard-warmup", daemon=True)
                self._thread.start()
        return self

    def status(self) -> WarmupStatus:
        """Where the warm-up is."""
        with self._lock:
            t0 = self._t0 if self._t0 is not None else time.monotonic()
            end = self._t_end if self._t_end is not None else time.monotonic()
            return WarmupStatus(
                done=self._done.is_set(),
                stage=self._stage,
                elapsed_s=end - t0,
                stage_elapsed_s=end - (self._stage_t0 or t0),
                error=self._error,
            )

    def wait(self, timeout: float | None = None) -> bool:
        """Block until done (or ``timeout``); True when done."""
        self.start()
        return self._done.wait(timeout)

    def _run(self) -> None:
        steps: list[Callable[[], object]] = []
        try:
            from redundancy_lab.core import PAPER, CircleTask, Problem, shoot, shoot_many, start_configuration

            arm = PAPER.arm()
            task = CircleTask.create(1.0, 6.0)
            holder: dict[str, Problem] = {}

            def kinematics() -> None:
                holder["p"] = Problem.create(arm, task, start_configuration(arm, task, 0.785, elbow="up"))

            steps = [kinematics, lambda: shoot_many(holder["p"], [0.0, 1.0]), lambda: shoot(holder["p"], 0.0, samples=3)]
            for i, step in enumerate(steps):
                with self._lock:
                    self._stage = i
                    self._stage_t0 = time.monotonic()
                step()
        except Exception as exc:  # reported, and again by the first real use
            with self._lock:
                self._error = f"{type(exc).__name__}: {exc}"
        finally:
            with self._lock:
                self._stage = len(STAGES)
                self._t_end = time.monotonic()
            self._done.set()


WARMUP = Warmup()
"""The process-wide warm-up (the kernel is compiled once per process)."""
