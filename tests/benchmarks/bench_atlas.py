"""Scale of the atlas: the same grid on 1 and on 2 dask workers, the speed-up, throughput per core, a 200 × 200 estimate.

Each run computes a fresh dataset of the same grid (default R = 0.5 … 1.0 (3) ×
C = 5.0 … 6.0 (3), all reachable, the paper's arm, start θ₁ = π/4) on a new
LocalCluster of worker processes, then reports, in the same run:

- wall time of the compute phase (first chunk submitted → last chunk written) per
  worker count, and the speed-up of N workers over 1;
- CPU seconds per grid point (thread time inside the points: what a core pays,
  whatever else loads the machine) and the throughput per core, points per core-hour;
- the scheduling overhead (fraction of a worker's time spent between its chunks), the
  efficiency (worker-seconds in chunks / (workers × wall)) and the cores the run actually
  got (CPU seconds / wall): a speed-up below N with efficiency near 1 but fewer than N
  cores used means the machine had no N free cores, not that the engine scales badly;
- dask's own cost of one task (200 no-op round trips), as a fraction of a chunk;
- what a 200 × 200 atlas over the same region costs on N cores.

The machine's load average is printed beside: on a machine shared with other work the
wall times (and so the speed-up) are only as good as the cores that were free.

    python tests/benchmarks/bench_atlas.py [--workers 1,2] [--radius 0.5:1.0:3] [--center 5.0:6.0:3] [--chunk 1]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from redundancy_lab.app._atlas import AtlasSpec, compute_atlas, grid_axis, load_atlas, local_cluster


def _noop(x: int) -> int:
    return x


def task_overhead(tasks: int = 200) -> float:
    """Seconds per dask task round trip (submit → result) on a 1-worker LocalCluster, tasks in flight together."""
    from distributed import Client

    with local_cluster(1) as cluster, Client(cluster) as c:
        c.gather(c.map(_noop, range(20), pure=False))  # warm the connection
        tic = time.perf_counter()
        c.gather(c.map(_noop, range(tasks), pure=False))
        return (time.perf_counter() - tic) / tasks


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", default="1,2", help="worker counts to compare (default 1,2)")
    parser.add_argument("--radius", default="0.5:1.0:3")
    parser.add_argument("--center", default="5.0:6.0:3")
    parser.add_argument("--chunk", type=int, default=1, help="points per task (default 1: the finest load balance)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    radii, centers = grid_axis(args.radius), grid_axis(args.center)
    counts = [int(v) for v in args.workers.split(",")]
    rows = []
    root = Path(tempfile.mkdtemp(prefix="bench-atlas-"))
    try:
        for n in counts:
            path = root / f"w{n}.parquet"
            load_before = os.getloadavg()[0]
            run = compute_atlas(path, AtlasSpec(), radii, centers, workers=n, chunk=args.chunk)
            data = load_atlas(path)
            reachable = [i for i in range(len(data)) if data.status[i] == "reachable"]
            rows.append(
                {
                    "workers": n,
                    "points": run.computed,
                    "reachable": len(reachable),
                    "compute_s": run.compute_s,
                    "elapsed_s": run.elapsed_s,
                    "cpu_s": run.cpu_s,
                    "cpu_s_per_point": run.cpu_s / max(1, run.computed),
                    "wall_s_per_point": statistics.fmean(data.elapsed_s[reachable]) if reachable else 0.0,
                    "scheduling_overhead": run.scheduling_overhead,
                    "efficiency": run.efficiency,
                    "cores_used": run.cpu_s / run.compute_s if run.compute_s > 0 else 0.0,
                    "warm_s": run.warm_s,
                    "load_average": [load_before, os.getloadavg()[0]],
                }
            )
    finally:
        shutil.rmtree(root, ignore_errors=True)
    per_task = task_overhead()
    base = rows[0]["compute_s"]
    cpu_per_point = statistics.fmean(r["cpu_s_per_point"] for r in rows)
    chunk_s = cpu_per_point * args.chunk
    estimate = {
        str(n): 40_000 * cpu_per_point / n / 3600.0 / max(1e-9, min(1.0, 1.0 - rows[-1]["scheduling_overhead"]))
        for n in (1, 2, 8, 32, 128)
    }
    summary = {
        "grid": [len(radii), len(centers)],
        "runs": rows,
        "speedup": {str(r["workers"]): base / r["compute_s"] for r in rows},
        "cpu_s_per_point": cpu_per_point,
        "points_per_core_hour": 3600.0 / cpu_per_point,
        "task_overhead_s": per_task,
        "task_overhead_fraction_of_chunk": per_task / chunk_s,
        "hours_200x200_on_n_cores": estimate,
        "cores": os.cpu_count(),
    }
    if args.json:
        json.dump(summary, sys.stdout, indent=1)
        print()
        return 0
    first = rows[0]
    grid = f"{len(radii)} R × {len(centers)} C = {first['points']} points ({first['reachable']} reachable)"
    print(f"atlas of {grid}, chunk {args.chunk}")
    head = ("workers", "wall [s]", "speed-up", "CPU s/pt", "sched. overhead", "efficiency", "cores used")
    print("  ".join(f"{h:>{w}}" for h, w in zip(head, (7, 9, 8, 8, 15, 10, 10), strict=True)) + "  load avg")
    for r in rows:
        print(
            f"{r['workers']:>7}  {r['compute_s']:>9.1f}  {base / r['compute_s']:>8.2f}  {r['cpu_s_per_point']:>8.2f}  "
            f"{100 * r['scheduling_overhead']:>14.2f}%  {100 * r['efficiency']:>9.0f}%  {r['cores_used']:>10.2f}  "
            f"{r['load_average'][0]:.1f} → {r['load_average'][1]:.1f}"
        )
    print(f"throughput per core: {3600.0 / cpu_per_point:.0f} points per core-hour ({cpu_per_point:.2f} CPU s per point)")
    print(f"one dask task costs {1e3 * per_task:.1f} ms = {100 * per_task / chunk_s:.2f} % of a {args.chunk}-point chunk")
    print("a 200 × 200 atlas of this region: " + ", ".join(f"{h:.1f} h on {n} cores" for n, h in estimate.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
