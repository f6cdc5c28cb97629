"""Compile the solver once per process, in the background, and say how far it got.

On a cold numba cache the kernel needs about 40 s of CPU before a 3-link problem can be
solved, and another minute for 4 and more links (core's compile stages, in order:
kinematics, the batch shooter for 3 links, the trajectory integrator, then the shooters
for 4 and n links). :class:`Warmup` runs the kinematics here (seconds) and, when they
had to be compiled, the rest in a helper process (``python -m redundancy_lab.core._warm``)
that writes the compiled code to the disk cache, so compiling holds neither this
server's interpreter lock nor its CPU; then this process loads what it needs from the
cache and is ready (:meth:`Warmup.wait`), while the helper goes on with the 4- and
n-link shooters at a lower priority. Meanwhile sessions show E(μ) from the numpy
preview (:func:`~redundancy_lab.core.preview_sweep`).

Progress is measured in CPU seconds, not guessed in wall seconds: each stage's cold
compile costs a nearly fixed amount of CPU (stored after every cold compile in
``compile-times.json`` under the user cache directory; the first time, the CPU times
measured on the project's 2-core machine), and the bar moves with the CPU the helper
process has really spent (read from ``/proc``), so it advances whenever the compiler
runs, however loaded the machine. The time left is the CPU still to spend divided by
the CPU share the helper got over the last seconds.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from redundancy_lab.core import COMPILE_STAGES, cache_notes

STAGES = tuple(s.name for s in COMPILE_STAGES)
"""What each stage compiles (core's compile stages, in the order they run)."""
NEEDED = sum(s.needed for s in COMPILE_STAGES)
"""How many leading stages are compiled before the solver is ready (the rest follows in the background)."""
DEFAULT_S = tuple(s.expected_cpu_s for s in COMPILE_STAGES)
"""Cold compile CPU time of each stage measured on the project's 2-core machine [s] (until this machine has its own)."""
HELPER_START_CPU_S = 2.5
"""CPU the helper process spends importing before its first stage [s] (counted in stage 2)."""
COMPILED_CPU_S = 1.0
"""A stage that took at least this much CPU was compiled (its time is stored); less: loaded from the cache."""
RATE_WINDOW_S = 15.0
"""The helper's CPU share is measured over this many seconds (for the time left)."""
SHOW_AFTER_S = 0.4
"""Warm-ups shorter than this are not announced (the cache was warm)."""
WARM_STAGE_S = 1.5
"""A kinematics stage faster than this loaded from the cache: the rest is loaded here, no helper process."""
TIMINGS_FILE = "compile-times.json"
"""Measured cold compile CPU times [s] per stage name, in :func:`timings_dir`."""
HELPER = (sys.executable, "-m", "redundancy_lab.core._warm")
"""The helper process that compiles stages into the disk cache."""


def timings_dir() -> Path:
    """Where this machine's compile times are kept (``$XDG_CACHE_HOME/redundancy-lab``, else ``~/.cache/...``)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "redundancy-lab"


def load_timings() -> dict[str, float]:
    """Stored cold compile times per stage name (empty if none or unreadable)."""
    try:
        data = json.loads((timings_dir() / TIMINGS_FILE).read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    return {k: float(v) for k, v in data.items() if isinstance(v, int | float) and math.isfinite(v) and 0 < v < 3600}


def save_timings(measured: dict[str, float]) -> None:
    """Merge ``measured`` into the stored times (failures to write are ignored: estimates only)."""
    if not measured:
        return
    with contextlib.suppress(OSError):
        folder = timings_dir()
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{TIMINGS_FILE}.{os.getpid()}"
        tmp.write_text(json.dumps({**load_timings(), **measured}, indent=1, sort_keys=True))
        tmp.replace(folder / TIMINGS_FILE)


def stage_fraction(elapsed: float, expected: float) -> float:
    """How far into a stage of ``expected`` (CPU) seconds ``elapsed`` seconds of work are, in [0, 1).

    Linear up to 90 % at the expected work, then approaching 1 ever more slowly (a stage
    that overruns still moves, by a tenth of what is left per expected amount).
    """
    if expected <= 0:
        return 0.0
    x = elapsed / expected
    if x <= 1.0:
        return 0.9 * x
    return 1.0 - 0.1 * math.exp(-(x - 1.0))


@dataclasses.dataclass(frozen=True)
class WarmupStatus:
    """A snapshot of the warm-up."""

    done: bool
    """Whether the solver is ready (every stage it needs has finished)."""
    stage: int
    """Index of the running stage (``NEEDED`` or more when ready)."""
    elapsed_s: float
    """Time since the warm-up started (until ready)."""
    stage_elapsed_s: float
    """Time since the running stage started."""
    error: str | None
    """Why the warm-up failed, if it did (the solver will report it again on use)."""
    expected_s: tuple[float, ...] = DEFAULT_S
    """Estimated work of each stage [CPU s]."""
    measured: bool = False
    """Whether the estimates are this machine's own measured times (else the project machine's)."""
    stage_work_s: float | None = None
    """CPU seconds spent in the running stage (``None``: unknown, ``stage_elapsed_s`` counts)."""
    rate: float | None = None
    """CPU seconds the compiler got per second lately (``None``: unknown, a whole core is assumed)."""
    background: str | None = None
    """What still compiles in the background once ready (``None``: nothing)."""

    @property
    def fraction(self) -> float:
        """Estimated progress towards ready, in [0, 1]."""
        if self.done:
            return 1.0
        expected = self.expected_s[:NEEDED]
        stage = min(self.stage, NEEDED - 1)
        before = sum(expected[:stage])
        return (before + expected[stage] * stage_fraction(self._work, expected[stage])) / sum(expected)

    @property
    def _work(self) -> float:
        return self.stage_elapsed_s if self.stage_work_s is None else self.stage_work_s

    @property
    def remaining_s(self) -> float:
        """Estimated seconds until ready."""
        if self.done:
            return 0.0
        stage = min(self.stage, NEEDED - 1)
        work = max(0.0, self.expected_s[stage] - self._work) + sum(self.expected_s[stage + 1 : NEEDED])
        rate = self.rate if self.rate is not None and self.rate > 0.02 else 1.0
        return work / rate

    @property
    def visible(self) -> bool:
        """Whether sessions should announce the compilation."""
        return not self.done and self.elapsed_s >= SHOW_AFTER_S

    def describe(self) -> str:
        """E.g. 'compiling the solver (first run only): batch shooter for 3 links, stage 2/3, 7 s, ≈ 25 s left'."""
        if self.done:
            return "solver ready" if self.error is None else f"solver warm-up failed: {self.error}"
        stage = min(self.stage, NEEDED - 1)
        left = self.remaining_s
        source = "this machine's last compile" if self.measured else "a 2-core machine's"
        when = f"≈ {left:.0f} s left" if left >= 1.0 else "nearly done"
        share = "" if self.rate is None else f", getting {100 * self.rate:.0f}% of a CPU"
        return (
            f"compiling the solver (first run only): {STAGES[stage]}, stage {stage + 1}/{NEEDED}, "
            f"{self.elapsed_s:.0f} s, {when} (CPU time measured on {source}{share})"
        )


def process_cpu_s(pid: int) -> float | None:
    """CPU seconds (user + system) process ``pid`` has used so far; ``None`` where ``/proc`` cannot tell."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


class Warmup:
    """Runs the compile stages once per process in a daemon thread (start with :meth:`start`).

    Args:
        helper: Whether a cold cache is compiled in a helper process (else here, stage by stage).
    """

    def __init__(self, *, helper: bool = True) -> None:
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._helper = helper
        self._stage = 0
        self._t0: float | None = None
        self._stage_t0 = 0.0
        self._t_end: float | None = None
        self._error: str | None = None
        self._thread: threading.Thread | None = None
        stored = load_timings()
        self._measured = all(name in stored for name in STAGES[:NEEDED])
        self._base = tuple(stored.get(name, default) for name, default in zip(STAGES, DEFAULT_S, strict=True))
        self._pid: int | None = None
        self._stage_cpu0: float | None = None
        """CPU of the process compiling the running stage when it began (``None``: unknown)."""
        self._cpu_pid: int | None = None
        """Whose CPU counts for the running stage (this process's for the kinematics)."""
        self._samples: list[tuple[float, float]] = []
        """(time, CPU) of the compiling process over the last seconds (for its CPU share)."""
        self._background: str | None = None
        self.timings: dict[str, float] = {}
        """Wall seconds of each finished stage (this run; for the benchmark)."""
        self.cpu: dict[str, float] = {}
        """CPU seconds of each finished stage (this run; for the benchmark and the stored estimates)."""

    def start(self) -> Warmup:
        """Start the warm-up thread (idempotent)."""
        with self._lock:
            if self._thread is None:
                self._t0 = time.monotonic()
                self._stage_t0 = self._t0
                self._thread = threading.Thread(target=self._run, name="dashboard-warmup", daemon=True)
                self._thread.start()
        return self

    def _expected(self) -> tuple[float, ...]:
        extra = HELPER_START_CPU_S if self._pid is not None else 0.0
        return tuple(b + (extra if i == 1 else 0.0) for i, b in enumerate(self._base))

    def status(self) -> WarmupStatus:
        """Where the warm-up is (CPU of the compiling process read now)."""
        with self._lock:
            now = time.monotonic()
            t0 = self._t0 if self._t0 is not None else now
            end = self._t_end if self._t_end is not None else now
            work = rate = None
            if not self._done.is_set() and self._cpu_pid is not None and self._stage_cpu0 is not None:
                cpu = process_cpu_s(self._cpu_pid)
                if cpu is not None:
                    work = max(0.0, cpu - self._stage_cpu0)
                    self._samples = [(t, c) for t, c in self._samples if now - t <= RATE_WINDOW_S] + [(now, cpu)]
                    (ta, ca) = self._samples[0]
                    if now - ta >= 1.0:
                        rate = (cpu - ca) / (now - ta)
                    elif now - self._stage_t0 >= 1.0:  # no history yet: the share since the stage began
                        rate = work / (now - self._stage_t0)
            return WarmupStatus(
                done=self._done.is_set(),
                stage=self._stage,
                elapsed_s=end - t0,
                stage_elapsed_s=end - (self._stage_t0 or t0),
                error=self._error,
                expected_s=self._expected(),
                measured=self._measured,
                background=self._background,
                stage_work_s=work,
                rate=rate,
            )

    @property
    def ready(self) -> bool:
        """Whether the solver is ready (without waiting)."""
        return self._done.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until ready (or ``timeout``); True when ready."""
        self.start()
        return self._done.wait(timeout)

    # The thread. ---------------------------------------------------------------------

    def _begin(self, i: int, pid: int | None) -> None:
        with self._lock:
            self._stage = i
            self._stage_t0 = time.monotonic()
            self._cpu_pid = pid
            self._stage_cpu0 = None if pid is None else process_cpu_s(pid)

    def _finish(self, i: int, wall_s: float, cpu_s: float | None) -> None:
        with self._lock:
            self.timings[STAGES[i]] = wall_s
            if cpu_s is not None and math.isfinite(cpu_s):
                self.cpu[STAGES[i]] = cpu_s

    def _run(self) -> None:
        from redundancy_lab.core import COMPILE_STAGES as stages

        cold = False
        try:
            self._begin(0, os.getpid())
            tic, cpu = time.monotonic(), time.thread_time()
            stages[0].run()
            took = time.monotonic() - tic
            self._finish(0, took, time.thread_time() - cpu)
            cold = took >= WARM_STAGE_S
            use_helper = cold and self._helper and not any("no writable cache" in n for n in cache_notes())
            if use_helper:
                self._run_helper()
            for i in range(1, NEEDED):  # loads from the cache the helper filled (or compiles here)
                if STAGES[i] in self.timings:  # compiled by the helper: the bar stays where it is
                    with self._lock:
                        self._stage = NEEDED - 1
                        self._cpu_pid = None
                        self._stage_t0 = time.monotonic() - self._expected()[NEEDED - 1]
                    stages[i].run()
                    continue
                self._begin(i, None)
                tic = time.monotonic()
                stages[i].run()
                self._finish(i, time.monotonic() - tic, None)
        except Exception as exc:  # reported, and again by the first real use
            with self._lock:
                self._error = f"{type(exc).__name__}: {exc}"
        finally:
            with self._lock:
                self._stage = max(self._stage, NEEDED)
                self._t_end = time.monotonic()
            self._done.set()
            if cold:
                self._save(STAGES[:NEEDED])

    def _save(self, names: tuple[str, ...]) -> None:
        """Store the CPU times of the stages that were really compiled."""
        save_timings({n: self.cpu[n] for n in names if self.cpu.get(n, 0.0) >= COMPILED_CPU_S})

    def _run_helper(self) -> None:
        """Compile stages 1.. in the helper; returns once the needed ones are in the cache.

        The helper goes on with the other stages; a thread reads their lines and stores
        their times. If the helper fails, the remaining needed stages compile here.
        """
        try:
            proc = subprocess.Popen(
                [*HELPER, "1"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=os.environ.copy()
            )
        except OSError:
            return
        assert proc.stdout is not None
        lines = iter(proc.stdout)
        with self._lock:
            self._pid = proc.pid
        self._begin(1, proc.pid)
        with self._lock:
            self._stage_cpu0 = 0.0  # the helper's start-up counts in its first stage
        while True:
            line = next(lines, None)
            if line is None:
                return  # the helper ended early: what is missing compiles here
            try:
                rec = json.loads(line)
                i = int(rec["stage"])
            except (ValueError, KeyError, TypeError):
                continue
            if "error" in rec:
                return
            self._finish(i, time.monotonic() - self._stage_t0, float(rec.get("cpu_s", math.nan)))
            if i + 1 >= NEEDED:
                break
            self._begin(i + 1, proc.pid)
        with self._lock:
            self._background = ", ".join(STAGES[NEEDED:]) or None
        threading.Thread(target=self._read_background, args=(proc, lines), name="dashboard-warmup-bg", daemon=True).start()

    def _read_background(self, proc: subprocess.Popen[str], lines: object) -> None:
        done: list[str] = []
        tic = time.monotonic()
        for line in lines:  # type: ignore[attr-defined]
            try:
                rec = json.loads(line)
                name = STAGES[int(rec["stage"])]
                self._finish(int(rec["stage"]), time.monotonic() - tic, float(rec.get("cpu_s", math.nan)))
                done.append(name)
                tic = time.monotonic()
            except (ValueError, KeyError, TypeError, IndexError):
                continue
        proc.wait()
        with self._lock:
            self._background = None
        self._save(tuple(done))


WARMUP = Warmup()
"""The process-wide warm-up (the kernel is compiled once per process)."""
