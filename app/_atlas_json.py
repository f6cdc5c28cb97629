"""An atlas dataset as one JSON document: the bundled atlas, readable without pyarrow.

The Parquet dataset (:mod:`._atlas`) is the atlas's format; pyarrow is in the optional
``atlas`` extra. So that the core install can show the bundled atlas of Task 1's
neighbourhood (the dashboard's "Atlas" tab), ``static/make_atlas.py`` also writes it as
JSON, package data in ``app/data/``: the points, solutions and optima tables column by
column, plus the located folds. Python's JSON writes each float by ``repr`` and reads it
back exactly, so the JSON form loads to the same :class:`~._atlas.AtlasData` as the
Parquet one (a test checks that they agree).

:func:`atlas_from_json` trusts nothing: every column is checked for its type, length,
finiteness and range, and anything off is a one-line :class:`RedundancyError`.
"""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from redundancy_lab.core import ATLAS_STATUSES, RedundancyError

from ._atlas import AtlasData, AtlasSpec, point_key

FORMAT = "redundancy-lab atlas json"
"""The document's ``format``."""
VERSION = 1
"""The document's ``version`` (a reader refuses a newer one)."""
BUNDLED = "atlas_task1.json"
"""File name of the bundled atlas of Task 1's neighbourhood in ``redundancy_lab.app``'s ``data/``."""
MAX_BYTES = 20_000_000
"""Largest JSON atlas read."""
FOLD_KEYS = ("homotopy_class", "param", "value", "radius", "center", "mu")
"""The keys of a fold record."""


def _nan(v: float) -> float | None:
    return None if not math.isfinite(v) else float(v)


def atlas_to_json(data: AtlasData, folds: list[dict[str, Any]]) -> dict[str, Any]:
    """The document for ``data`` and its located ``folds`` (records as ``atlas --json`` lists them)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "spec": data.spec.manifest(),
        "points": {
            "radius": data.radius.tolist(),
            "center": data.center.tolist(),
            "status": list(data.status),
            "status_reason": list(data.status_reason),
            "start_reason": list(data.start_reason),
            "catalog_reason": list(data.catalog_reason),
            "theta0": [[_nan(v) for v in row] for row in data.theta0.tolist()],
            "elapsed_s": [_nan(v) for v in data.elapsed_s.tolist()],
            "cpu_s": [_nan(v) for v in data.cpu_s.tolist()],
        },
        "solutions": {
            "point": data.solution_point.tolist(),
            "homotopy_class": [None if not math.isfinite(k) else int(k) for k in data.solution_class.tolist()],
            "mu_f": data.solution_mu_f.tolist(),
            "r": [_nan(v) for v in data.solution_r.tolist()],
        },
        "optima": {
            "point": data.optimum_point.tolist(),
            "homotopy_class": data.optimum_class.tolist(),
            "r_star": [_nan(v) for v in data.optimum_r.tolist()],
            "reason": list(data.optimum_reason),
            "theta0_star": [[_nan(v) for v in row] for row in data.optimum_theta0.tolist()],
        },
        "folds": [{k: f[k] for k in FOLD_KEYS} for f in folds],
    }


class _Check:
    """Validation with one message format: ``<where> is damaged: <what>``."""

    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, what: str) -> RedundancyError:
        return RedundancyError(f"the atlas {self.where} is damaged: {what}")

    def table(self, doc: dict[str, Any], name: str, columns: tuple[str, ...]) -> tuple[dict[str, list[Any]], int]:
        t = doc.get(name)
        if not isinstance(t, dict):
            raise self.fail(f"it has no {name} table")
        missing = [c for c in columns if not isinstance(t.get(c), list)]
        if missing:
            raise self.fail(f"its {name} table lacks the columns {', '.join(missing)}")
        sizes = {len(t[c]) for c in columns}
        if len(sizes) != 1:
            raise self.fail(f"the columns of its {name} table differ in length")
        return t, sizes.pop()

    def floats(self, values: list[Any], what: str, *, finite: bool = True) -> np.ndarray:
        out = []
        for v in values:
            if v is None and not finite:
                out.append(math.nan)
            elif isinstance(v, bool) or not isinstance(v, int | float) or (finite and not math.isfinite(v)):
                raise self.fail(f"{what} has {v!r}, not a finite number")
            else:
                out.append(float(v))
        return np.array(out, dtype=float)

    def ints(self, values: list[Any], what: str, *, nullable: bool = False, below: int | None = None) -> np.ndarray:
        out = []
        for v in values:
            if v is None and nullable:
                out.append(math.nan)
                continue
            if isinstance(v, bool) or not isinstance(v, int) or (below is not None and not 0 <= v < below):
                bound = "" if below is None else f" in 0 … {below - 1}"
                raise self.fail(f"{what} has {v!r}, not a whole number{bound}")
            out.append(v)
        return np.array(out, dtype=float if nullable else np.int64)

    def texts(self, values: list[Any], what: str) -> tuple[str | None, ...]:
        for v in values:
            if v is not None and not isinstance(v, str):
                raise self.fail(f"{what} has {v!r}, not a text")
        return tuple(values)

    def vectors(self, values: list[Any], what: str) -> np.ndarray:
        rows = []
        for v in values:
            if not isinstance(v, list) or len(v) != 3:
                raise self.fail(f"{what} has {v!r}, not three angles")
            rows.append(self.floats(v, what, finite=False))
        return np.array(rows, dtype=float).reshape(-1, 3)


def atlas_from_json(doc: Any, *, where: str = "JSON document") -> tuple[AtlasData, list[dict[str, Any]]]:
    """The dataset and folds of a document made by :func:`atlas_to_json`; checked column by column.

    Raises:
        RedundancyError: Not such a document, a newer version, or any column of the wrong type, length or range.
    """
    check = _Check(where)
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise RedundancyError(f"the {where} is not an atlas: it does not say format {FORMAT!r}")
    version = doc.get("version")
    if not isinstance(version, int) or version > VERSION:
        raise RedundancyError(f"the atlas {where} has version {version!r}; this redundancy-lab reads up to {VERSION}")
    try:
        spec = AtlasSpec.from_manifest(doc["spec"])
    except (KeyError, TypeError, ValueError) as exc:
        raise check.fail(f"its spec lacks or garbles {exc}") from None
    if len(spec.links) != 3 or len(spec.masses) != 3 or not all(math.isfinite(v) and v > 0 for v in spec.links):
        raise check.fail(f"its arm {spec.links} is not three positive link lengths")
    p, n_p = check.table(
        doc,
        "points",
        ("radius", "center", "status", "status_reason", "start_reason", "catalog_reason", "theta0", "elapsed_s", "cpu_s"),
    )
    if n_p == 0:
        raise check.fail("it has no points")
    radius, center = check.floats(p["radius"], "radius"), check.floats(p["center"], "center")
    if np.any(radius <= 0):
        raise check.fail("a radius R is not positive")
    keys = {point_key(r, c) for r, c in zip(radius, center, strict=True)}
    if len(keys) != n_p:
        raise check.fail("a grid point (R, C) appears twice")
    status = check.texts(p["status"], "status")
    bad = [s for s in status if s not in ATLAS_STATUSES]
    if bad:
        raise check.fail(f"status {bad[0]!r} is none of {', '.join(ATLAS_STATUSES)}")
    s, _ = check.table(doc, "solutions", ("point", "homotopy_class", "mu_f", "r"))
    o, _ = check.table(doc, "optima", ("point", "homotopy_class", "r_star", "reason", "theta0_star"))
    folds = doc.get("folds")
    if not isinstance(folds, list):
        raise check.fail("it has no folds list")
    for f in folds:
        if not isinstance(f, dict) or any(k not in f for k in FOLD_KEYS):
            raise check.fail(f"a fold lacks one of {', '.join(FOLD_KEYS)}")
        check.ints([f["homotopy_class"]], "a fold's class")
        check.floats([f["value"], f["radius"], f["center"], f["mu"]], "a fold")
        if f["param"] not in ("radius", "center"):
            raise check.fail(f"a fold's param is {f['param']!r}, not radius or center")
    data = AtlasData(
        spec=spec,
        radius=radius,
        center=center,
        status=status,
        status_reason=check.texts(p["status_reason"], "status_reason"),
        start_reason=check.texts(p["start_reason"], "start_reason"),
        catalog_reason=check.texts(p["catalog_reason"], "catalog_reason"),
        theta0=check.vectors(p["theta0"], "theta0"),
        elapsed_s=check.floats(p["elapsed_s"], "elapsed_s", finite=False),
        cpu_s=check.floats(p["cpu_s"], "cpu_s", finite=False),
        solution_point=check.ints(s["point"], "a solution's point", below=n_p),
        solution_class=check.ints(s["homotopy_class"], "a solution's class", nullable=True),
        solution_mu_f=check.floats(s["mu_f"], "μ_f"),
        solution_r=check.floats(s["r"], "r", finite=False),
        optimum_point=check.ints(o["point"], "an optimum's point", below=n_p),
        optimum_class=check.ints(o["homotopy_class"], "an optimum's class"),
        optimum_r=check.floats(o["r_star"], "r*", finite=False),
        optimum_reason=check.texts(o["reason"], "an optimum's reason"),
        optimum_theta0=check.vectors(o["theta0_star"], "θ₀*"),
    )
    return data, [{k: f[k] for k in FOLD_KEYS} for f in folds]


def read_atlas_json(path: str | Path) -> tuple[AtlasData, list[dict[str, Any]]]:
    """:func:`atlas_from_json` of a file (at most :data:`MAX_BYTES`)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise RedundancyError(f"the atlas {path} has {size:,} bytes; at most {MAX_BYTES:,} are read")
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RedundancyError(f"cannot read the atlas {path}: {exc}") from None
    return atlas_from_json(doc, where=str(path))


def bundled_path() -> Path:
    """Where the bundled atlas of Task 1's neighbourhood is (package data)."""
    return Path(str(resources.files("redundancy_lab.app") / "data" / BUNDLED))


def bundled_atlas() -> tuple[AtlasData, list[dict[str, Any]]]:
    """The bundled atlas of Task 1's neighbourhood and its folds (no pyarrow needed)."""
    return read_atlas_json(bundled_path())


def write_atlas_json(path: str | Path, data: AtlasData, folds: list[dict[str, Any]]) -> int:
    """Write the document (compact JSON); the bytes written."""
    text = json.dumps(atlas_to_json(data, folds), separators=(",", ":"), allow_nan=False) + "\n"
    Path(path).write_text(text, encoding="utf-8")
    return len(text.encode())
