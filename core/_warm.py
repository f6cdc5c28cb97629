"""Compile (or load) the kernel one entry point at a time, first what a 3-link sweep needs.

A cold numba cache costs about 2 minutes of CPU on this project's 2-core machine, nearly
all of it in the batched shooter's three specialisations (3 links, 4 links, any n; see
:func:`core._shoot._shoot_batch`). :data:`STAGES` splits the work so that a caller can
show progress per stage and use the solver for three links before the rest is compiled.

Run as a program (``python -m redundancy_lab.core._warm [FIRST [LAST]]``), it runs the
stages FIRST..LAST (default: all) and prints one JSON line per finished stage:
``{"stage": i, "name": ..., "wall_s": ..., "cpu_s": ...}``, or
``{"stage": i, "error": ...}`` and exit status 1 if one fails. The compiled code lands
in the disk cache (``NUMBA_CACHE_DIR`` or the package's ``__pycache__``), where the
calling process then loads it in well under a second; the dashboard runs it so that
compiling holds neither its interpreter lock nor its CPU time.
"""

from __future__ import annotations

import dataclasses
import json
import os
import resource
import sys
import time
from collections.abc import Callable

import numpy as np

from ._arm import Arm
from ._paper import PAPER
from ._problem import Problem, start_configuration
from ._shoot import shoot, shoot_many
from ._task import CircleTask


def _problem(n: int) -> Problem:
    """A small valid problem of ``n`` links (the paper's arm for n = 3)."""
    if n == 3:
        arm = PAPER.arm()
        task = CircleTask.create(1.0, 6.0)
        return Problem.create(arm, task, start_configuration(arm, task, 0.785, elbow="up"))
    arm = Arm.create([2.0] * n, [1.0] * n)
    task = CircleTask.create(0.5, float(n))
    return Problem.create(arm, task, start_configuration(arm, task, [0.3] * (n - 2), elbow="up"))


def _kinematics() -> None:
    _problem(3)


def _shooter(n: int) -> Callable[[], None]:
    def run() -> None:
        shoot_many(_problem(n), np.zeros((0, n - 2)))  # compiles (or loads) without integrating

    return run


def _trajectory() -> None:
    shoot(_problem(3), 0.0, samples=3)


@dataclasses.dataclass(frozen=True)
class Stage:
    """One compile stage."""

    name: str
    """What it compiles, in words."""
    run: Callable[[], None]
    """Compiles (or loads) it."""
    expected_cpu_s: float
    """Its cold-cache compile time [CPU s] measured on the project's 2-core machine (the default estimate)."""
    needed: bool
    """Whether the dashboard needs it before it can solve for three links (the rest compiles afterwards)."""


STAGES: tuple[Stage, ...] = (
    Stage("kinematics", _kinematics, 2.2, True),
    Stage("batch shooter for 3 links", _shooter(3), 40.0, True),
    Stage("trajectory integrator", _trajectory, 10.0, True),
    Stage("batch shooter for 4 links", _shooter(4), 40.0, False),
    Stage("batch shooter for n links", _shooter(5), 30.0, False),
)
"""The stages in the order they run; the ``needed`` ones come first."""
NEEDED = sum(s.needed for s in STAGES)
"""How many leading stages the dashboard waits for."""


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run_stage(i: int) -> dict[str, float | int | str]:
    """Run stage ``i``; its JSON record (wall and CPU seconds)."""
    tic, cpu = time.perf_counter(), _cpu()
    STAGES[i].run()
    return {"stage": i, "name": STAGES[i].name, "wall_s": time.perf_counter() - tic, "cpu_s": _cpu() - cpu}


def main(argv: list[str] | None = None) -> int:
    """Run stages FIRST..LAST, one JSON line each (see the module docstring)."""
    args = sys.argv[1:] if argv is None else argv
    first = int(args[0]) if args else 0
    last = int(args[1]) if len(args) > 1 else len(STAGES) - 1
    for i in range(first, last + 1):
        if i == NEEDED and hasattr(os, "nice"):
            os.nice(10)  # what nobody waits for yet yields to the rest of the machine
        try:
            record = run_stage(i)
        except Exception as exc:
            print(json.dumps({"stage": i, "error": f"{type(exc).__name__}: {exc}"}), flush=True)
            return 1
        print(json.dumps(record), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
