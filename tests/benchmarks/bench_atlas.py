"""Scale of the atlas: the same grid on 1 and on 2 dask workers, the speed-up, throughput per core, a 200 × 200 estimate.

Each run computes a fresh dataset of the same grid (default R = 0.5 … 1.0 (3) ×
C = 5.0 … 6.0 (3), all reachable, the paper's arm, start θ₁ = π/4) on a new
LocalCluster of worker processes. Every worker count is run ``--repeat`` times
(alternating 1, 2, 1, 2, … so that a change in the machine's load hits both alike) and
the best (shortest wall) run of each is compared. Per run it reports:

- **wall**: the compute phase, first chunk submitted → last chunk written;
- **CPU**: the workers' summed CPU time inside the points (thread time: what the cores
  actually gave, whatever else loads the machine);
- **parallel efficiency** CPU / (wall × workers): 1 when every worker had a core to
  itself all the time; below 1 when it waited for a core (a loaded machine), for a task
  (scheduling) or for the others (the tail);
- **stretch** = worker-seconds inside points / CPU seconds inside them: how much longer
  a point took than the CPU it got (1 on an idle machine; 2 when two processes share
  each core); it is the machine's share of the lost efficiency, the rest is the engine's;
- the **load average** (1 min) and the **free cores** (cores − load) just before and
  just after the run (the run's own workers count in the "after").

And two speed-ups of N workers over 1:

- **wall**: wall(1) / wall(N), what a user saw on this machine at this load;
- **CPU-normalised**: the same with each run's wall divided by its stretch, i.e. what the
  speed-up would have been had every worker had its core (the time lost to the machine's
  other load is taken out; the engine's own losses, scheduling gaps and the last
  chunks' tail, stay in).

The verdict line says how far to trust the wall speed-up: it is only meaningful if the
machine had ≥ N free cores before the runs and the stretch stayed near 1.

Then: CPU seconds per grid point and the throughput per core (points per core-hour),
dask's own cost of one task (200 no-op round trips) as a fraction of a chunk, and what
a 200 × 200 atlas over the same region costs on N cores (CPU per point × 40,000 / N,
divided by the engine's efficiency in the best run on the most workers: worker-seconds
inside chunks / (workers × wall), i.e. the parallel efficiency with the stretch taken out).

    python tests/benchmarks/bench_atlas.py [--workers 1,2] [--repeat 2] [--radius 0.5:1.0:3] [--center 5.0:6.0:3] [--chunk 1]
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
from typing import Any

from redundancy_lab.app._atlas import AtlasSpec, compute_atlas, grid_axis, load_atlas, local_cluster

GRID_200 = 200 * 200
"""Points of the estimated atlas."""
TRUST_STRETCH = 1.15
"""A stretch above this means the run waited for cores: its wall time says more about the machine than the engine."""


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


def free_cores() -> tuple[float, float]:
    """(1-minute load average, cores − load)."""
    load = os.getloadavg()[0]
    return load, (os.cpu_count() or 1) - load


def one_run(root: Path, n: int, k: int, radii: list[float], centers: list[float], chunk: int) -> dict[str, Any]:
    """One fresh atlas on n workers; its measurements."""
    path = root / f"w{n}-r{k}.parquet"
    load_before, free_before = free_cores()
    run = compute_atlas(path, AtlasSpec(), radii, centers, workers=n, chunk=chunk)
    load_after, free_after = free_cores()
    data = load_atlas(path)
    shutil.rmtree(path, ignore_errors=True)
    reachable = [i for i in range(len(data)) if data.status[i] == "reachable"]
    wall, cpu = run.compute_s, run.cpu_s
    stretch = run.busy_s / cpu if cpu > 0 else float("nan")
    return {
        "workers": n,
        "repeat": k,
        "points": run.computed,
        "reachable": len(reachable),
        "wall_s": wall,
        "elapsed_s": run.elapsed_s,
        "cpu_s": cpu,
        "busy_s": run.busy_s,
        "parallel_efficiency": cpu / (wall * n) if wall > 0 else 0.0,
        "stretch": stretch,
        "normalised_wall_s": wall / stretch if stretch > 0 else wall,
        "cpu_s_per_point": cpu / max(1, run.computed),
        "wall_s_per_point": statistics.fmean(data.elapsed_s[reachable]) if reachable else 0.0,
        "scheduling_overhead": run.scheduling_overhead,
        "engine_efficiency": run.efficiency,
        "warm_s": run.warm_s,
        "load_average": [load_before, load_after],
        "free_cores": [free_before, free_after],
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", default="1,2", help="worker counts to compare (default 1,2)")
    parser.add_argument("--repeat", type=int, default=2, help="runs per worker count; the best is compared (default 2)")
    parser.add_argument("--radius", default="0.5:1.0:3")
    parser.add_argument("--center", default="5.0:6.0:3")
    parser.add_argument("--chunk", type=int, default=1, help="points per task (default 1: the finest load balance)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    radii, centers = grid_axis(args.radius), grid_axis(args.center)
    counts = [int(v) for v in args.workers.split(",")]
    cores = os.cpu_count() or 1
    runs: list[dict[str, Any]] = []
    root = Path(tempfile.mkdtemp(prefix="bench-atlas-"))
    try:
        for k in range(args.repeat):
            for n in counts:
                runs.append(one_run(root, n, k, radii, centers, args.chunk))
                if not args.json:
                    r = runs[-1]
                    print(f"  run {k + 1}/{args.repeat} on {n} workers: {r['wall_s']:.1f} s wall", file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    best = {n: min((r for r in runs if r["workers"] == n), key=lambda r: r["wall_s"]) for n in counts}
    base = best[counts[0]]
    speedup = {str(n): base["wall_s"] / best[n]["wall_s"] for n in counts}
    speedup_normalised = {str(n): base["normalised_wall_s"] / best[n]["normalised_wall_s"] for n in counts}
    per_task = task_overhead()
    cpu_per_point = statistics.fmean(r["cpu_s_per_point"] for r in runs)
    chunk_s = cpu_per_point * args.chunk
    top = best[counts[-1]]
    engine_eff = top["engine_efficiency"]  # = parallel efficiency × stretch: the machine's share taken out
    estimate = {str(n): GRID_200 * cpu_per_point / n / 3600.0 / max(1e-9, engine_eff) for n in (1, 2, 8, 32, 128)}
    free_min = min(r["free_cores"][0] for r in runs)
    worst_stretch = max(r["stretch"] for r in best.values())
    trustworthy = free_min >= max(counts) - 0.25 and worst_stretch <= TRUST_STRETCH
    verdict = (
        "trustworthy: the machine had the cores free and no run waited for them"
        if trustworthy
        else f"NOT trustworthy as a wall-time speed-up: the fewest free cores before a run was {free_min:.1f} "
        f"(of {cores}), the best runs' stretch up to {worst_stretch:.2f} (1 = a core each); "
        "read the CPU-normalised speed-up, and re-run on a quiet machine"
    )
    summary = {
        "grid": [len(radii), len(centers)],
        "cores": cores,
        "repeat": args.repeat,
        "runs": runs,
        "best": {str(n): runs.index(r) for n, r in best.items()},
        "speedup_wall": speedup,
        "speedup_cpu_normalised": speedup_normalised,
        "trustworthy": trustworthy,
        "verdict": verdict,
        "cpu_s_per_point": cpu_per_point,
        "points_per_core_hour": 3600.0 / cpu_per_point,
        "engine_parallel_efficiency": engine_eff,
        "task_overhead_s": per_task,
        "task_overhead_fraction_of_chunk": per_task / chunk_s,
        "hours_200x200_on_n_cores": estimate,
    }
    if args.json:
        json.dump(summary, sys.stdout, indent=1)
        print()
        return 0
    first = runs[0]
    grid = f"{len(radii)} R × {len(centers)} C = {first['points']} points ({first['reachable']} reachable)"
    print(f"atlas of {grid}, chunk {args.chunk}, {args.repeat} runs per worker count, {cores} cores on this machine")
    head = ("workers", "run", "wall [s]", "CPU [s]", "par. eff.", "stretch", "sched.", "load before→after", "free cores b→a")
    widths = (7, 3, 8, 7, 9, 7, 6, 17, 14)
    print("  ".join(f"{h:>{w}}" for h, w in zip(head, widths, strict=True)))
    for r in runs:
        mark = "*" if best[r["workers"]] is r else " "
        print(
            f"{r['workers']:>7}  {r['repeat'] + 1:>2}{mark}  {r['wall_s']:>8.1f}  {r['cpu_s']:>7.1f}  "
            f"{100 * r['parallel_efficiency']:>8.0f}%  {r['stretch']:>7.2f}  {100 * r['scheduling_overhead']:>5.2f}%  "
            f"{r['load_average'][0]:>7.1f} → {r['load_average'][1]:<7.1f}  "
            f"{r['free_cores'][0]:>5.1f} → {r['free_cores'][1]:<5.1f}"
        )
    print("(* the best run of its worker count; par. eff. = CPU / (wall × workers); stretch = in-point wall / CPU)")
    for n in counts[1:]:
        print(
            f"speed-up of {n} workers over {counts[0]}: {speedup[str(n)]:.2f} in wall time, "
            f"{speedup_normalised[str(n)]:.2f} CPU-normalised (ideal {n / counts[0]:.0f})"
        )
    print(verdict)
    print(f"throughput per core: {3600.0 / cpu_per_point:.0f} points per core-hour ({cpu_per_point:.2f} CPU s per point)")
    print(f"one dask task costs {1e3 * per_task:.1f} ms = {100 * per_task / chunk_s:.2f} % of a {args.chunk}-point chunk")
    print(
        f"a 200 × 200 atlas of this region (engine efficiency {100 * engine_eff:.0f} %): "
        + ", ".join(f"{h:.1f} h on {n} cores" for n, h in estimate.items())
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
