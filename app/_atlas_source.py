"""The datasets the dashboard's Atlas tab shows: the bundled atlas (JSON) and a user's (Parquet), checked.

No viser here: the CLI checks a ``--atlas DIR`` before it starts the dashboard.
"""

from __future__ import annotations

import dataclasses
import json
import threading
from pathlib import Path
from typing import Any

import numpy as np

from redundancy_lab.core import RedundancyError

from ._atlas import FOLDS_FILE, AtlasData, load_atlas
from ._atlas_json import FOLD_KEYS, atlas_from_json, atlas_to_json, bundled_atlas

BUNDLED_NAME = "Task 1's neighbourhood (bundled)"
"""The bundled dataset's name in the dataset chooser."""
TOL = 1e-9
"""Grid coordinates match to this."""


@dataclasses.dataclass(frozen=True)
class AtlasSource:
    """One dataset the tab can show."""

    name: str
    """Its name in the dataset chooser."""
    data: AtlasData
    """The points, solutions and optima."""
    folds: tuple[dict[str, Any], ...]
    """The located folds (records as ``atlas --json`` lists them)."""

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """The grid's radii (NR,) and centres (NC,), sorted."""
        return np.unique(self.data.radius), np.unique(self.data.center)

    def point(self, radius: float, center: float) -> int | None:
        """The row of grid point (R, C), or None if the dataset lacks it."""
        near = np.isclose(self.data.radius, radius, atol=TOL, rtol=0) & np.isclose(self.data.center, center, atol=TOL, rtol=0)
        hit = np.flatnonzero(near)
        return int(hit[0]) if hit.size else None


_bundled: AtlasSource | None = None
_bundled_lock = threading.Lock()


def bundled_source() -> AtlasSource:
    """The bundled atlas of Task 1's neighbourhood (read once per process, from JSON)."""
    global _bundled
    with _bundled_lock:
        if _bundled is None:
            data, folds = bundled_atlas()
            _bundled = AtlasSource(BUNDLED_NAME, data, tuple(folds))
        return _bundled


def open_source(path: str | Path) -> AtlasSource:
    """A user's Parquet dataset and its ``folds.json``, read by the atlas loader and then checked like the JSON form.

    Raises:
        RedundancyError: The ``atlas`` extra is missing, or the dataset is missing, partial or damaged.
    """
    path = Path(path)
    try:
        path.exists()
    except (OSError, ValueError) as exc:  # e.g. a NUL byte in the name
        raise RedundancyError(f"cannot open the atlas dataset {str(path)!r}: {exc}") from None
    data = load_atlas(path)  # clear messages for a missing, foreign, partial or damaged dataset
    folds: list[dict[str, Any]] = []
    cache_file = path / FOLDS_FILE
    if cache_file.exists():
        try:
            cache = json.loads(cache_file.read_text(encoding="utf-8"))
            folds = [{k: f[k] for k in FOLD_KEYS} for entry in cache.values() for f in entry["folds"]]
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise RedundancyError(f"the atlas dataset {path} is damaged: {FOLDS_FILE} cannot be read ({exc})") from None
    try:
        doc = atlas_to_json(data, folds)
    except (TypeError, ValueError) as exc:
        raise RedundancyError(f"the atlas dataset {path} is damaged: {exc}") from None
    data, folds = atlas_from_json(doc, where=f"dataset {path}")
    return AtlasSource(str(path), data, tuple(folds))
