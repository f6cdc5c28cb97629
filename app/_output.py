"""Output for people and for machines: JSON without NaN, aligned tables, progress."""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Iterable, Sequence
from typing import Any, TextIO

import numpy as np


def jsonable(value: Any) -> Any:
    """Numbers, arrays and containers as plain JSON values; NaN and ±inf become null."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    return value


def dump_json(value: Any, stream: TextIO | None = None) -> None:
    """Write ``value`` as strict JSON (no NaN) followed by a newline."""
    out = stream or sys.stdout
    json.dump(jsonable(value), out, allow_nan=False, ensure_ascii=False)
    out.write("\n")


def fmt(value: Any, digits: int = 6) -> str:
    """A number for a table: ``digits`` significant digits, '—' for NaN/None."""
    if value is None:
        return "—"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(float(value)):
            return "—"
        return f"{float(value):.{digits}g}"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "(" + ", ".join(fmt(v, digits) for v in value) + ")"
    return str(value)


def table(headers: Sequence[str], rows: Iterable[Sequence[Any]], *, digits: int = 6) -> str:
    """An aligned plain-text table; numbers right-aligned."""
    cells = [[fmt(c, digits) for c in row] for row in rows]
    numeric = [all(_looks_numeric(r[i]) for r in cells) if cells else False for i in range(len(headers))]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(headers)]

    def line(items: Sequence[str]) -> str:
        return "  ".join(s.rjust(w) if num else s.ljust(w) for s, w, num in zip(items, widths, numeric)).rstrip()

    out = [line(list(headers)), line(["-" * w for w in widths])]
    out.extend(line(r) for r in cells)
    return "\n".join(out)


def key_values(pairs: Sequence[tuple[str, Any]], *, digits: int = 10) -> str:
    """Aligned 'name  value' lines."""
    width = max(len(k) for k, _ in pairs)
    return "\n".join(f"{k.ljust(width)}  {fmt(v, digits)}" for k, v in pairs)


def _looks_numeric(s: str) -> bool:
    try:
        float(s.strip("()").split(",")[0])
        return True
    except ValueError:
        return s == "—"


class Progress:
    """A one-line progress bar on stderr, shown for work that runs over a second.

    Silent when stderr is not a terminal (pipes, CI logs) or when ``enabled`` is False.
    """

    def __init__(self, label: str, *, enabled: bool = True, stream: TextIO | None = None) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = enabled and self.stream.isatty()
        self.start = time.perf_counter()
        self.shown = False

    def __call__(self, fraction: float) -> None:
        if not self.enabled or time.perf_counter() - self.start < 1.0:
            return
        width = 30
        done = round(width * min(max(fraction, 0.0), 1.0))
        bar = "#" * done + "." * (width - done)
        self.stream.write(f"\r{self.label} [{bar}] {100 * fraction:5.1f}% {time.perf_counter() - self.start:6.1f} s")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        """End the bar's line (if one was drawn)."""
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
