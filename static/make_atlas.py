"""Make the bundled atlas of Task 1's neighbourhood: static/atlas_task1.parquet and app/data/atlas_task1.json.

Run from the repository root (needs the ``atlas`` extra)::

    python static/make_atlas.py

The paper's arm l = (3, 2.5, 2), velocity cost, start θ₁ = π/4 elbow up (the start of
solutions A and B), over R = 0.5 … 1.5 (5 values) × C = 4.5 … 7 (6 values); Task 1 is
(R, C) = (1, 6). The grid reaches past the workspace limit (C + R ≥ 7.5) and into the
band where the fibers change topology (C − R ≤ 3.5), so every status appears. The run
resumes if interrupted; the result is compacted to one file per table. Then the folds
between neighbours are located (``folds.json``) and the whole dataset, folds included, is
written again as JSON into the package (``app/data/atlas_task1.json``): the dashboard's
Atlas tab reads that form with the core install, without pyarrow. ``--json-only`` only
rewrites the JSON from the Parquet dataset.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np

from redundancy_lab.app._atlas import AtlasSpec, compact, compute_atlas, load_atlas, locate_folds
from redundancy_lab.app._atlas_json import read_atlas_json, write_atlas_json

OUT = Path(__file__).resolve().parent / "atlas_task1.parquet"
JSON_OUT = Path(__file__).resolve().parents[1] / "app" / "data" / "atlas_task1.json"
RADII = np.linspace(0.5, 1.5, 5)
CENTERS = np.linspace(4.5, 7.0, 6)


def main() -> int:
    if "--fresh" in sys.argv and OUT.exists():
        shutil.rmtree(OUT)
    if "--json-only" not in sys.argv:
        run = compute_atlas(OUT, AtlasSpec(), RADII, CENTERS, chunk=2)
        compact(OUT)
        print(f"{OUT.name}: {run.computed} points computed now in {run.elapsed_s:.0f} s, {run.cpu_s:.0f} CPU s")
    data = load_atlas(OUT)
    folds = locate_folds(OUT, data)
    size = sum(f.stat().st_size for f in OUT.rglob("*") if f.is_file())
    print(f"{OUT.name}: {len(data)} points, {len(folds)} folds, {size / 1024:.0f} KiB")
    JSON_OUT.parent.mkdir(exist_ok=True)
    n = write_atlas_json(JSON_OUT, data, folds)
    read_atlas_json(JSON_OUT)  # it reads back
    print(f"{JSON_OUT.relative_to(JSON_OUT.parents[2])}: {n / 1024:.0f} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
