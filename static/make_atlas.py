"""Make the bundled atlas of Task 1's neighbourhood: static/atlas_task1.parquet.

Run from the repository root (needs the ``atlas`` extra)::

    python static/make_atlas.py

The paper's arm l = (3, 2.5, 2), velocity cost, start θ₁ = π/4 elbow up (the start of
solutions A and B), over R = 0.5 … 1.5 (5 values) × C = 4.5 … 7 (6 values); Task 1 is
(R, C) = (1, 6). The grid reaches past the workspace limit (C + R ≥ 7.5) and into the
band where the fibers change topology (C − R ≤ 3.5), so every status appears. The run
resumes if interrupted; the result is compacted to one file per table.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np

from redundancy_lab.app._atlas import AtlasSpec, compact, compute_atlas, load_atlas

OUT = Path(__file__).resolve().parent / "atlas_task1.parquet"
RADII = np.linspace(0.5, 1.5, 5)
CENTERS = np.linspace(4.5, 7.0, 6)


def main() -> int:
    if "--fresh" in sys.argv and OUT.exists():
        shutil.rmtree(OUT)
    run = compute_atlas(OUT, AtlasSpec(), RADII, CENTERS, chunk=2)
    compact(OUT)
    data = load_atlas(OUT)
    size = sum(f.stat().st_size for f in OUT.rglob("*") if f.is_file())
    print(
        f"{OUT.name}: {len(data)} points ({run.computed} computed now in {run.elapsed_s:.0f} s, "
        f"{run.cpu_s:.0f} CPU s), {size / 1024:.0f} KiB"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
