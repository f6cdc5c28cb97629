"""The worker side of the atlas: the warm-up plugin and the task that computes one chunk.

Imported only on dask workers and by :func:`app._atlas.compute_atlas` (it imports
``distributed`` at module level).
"""

from __future__ import annotations

import time
from typing import Any

from distributed import WorkerPlugin, get_worker

from redundancy_lab.core import Arm, AtlasPoint, AtlasStart, atlas_point, warm_kernels

_WARM_S: list[float] = []


class WarmKernels(WorkerPlugin):
    """Compiles (or loads from numba's cache) the kernels once per worker, before its first task."""

    def setup(self, worker: Any) -> None:
        """Runs on every worker of the cluster, and on every worker that joins later."""
        if not _WARM_S:
            _WARM_S.append(warm_kernels())


def warm_seconds() -> float:
    """Seconds this worker's warm-up took (NaN if it has not run)."""
    return _WARM_S[0] if _WARM_S else float("nan")


def _records(point: AtlasPoint, worker: str) -> dict[str, dict[str, list[Any]]]:
    key = {"radius": point.radius, "center": point.center}
    points = {
        **{k: [v] for k, v in key.items()},
        "status": [point.status],
        "status_reason": [point.status_reason],
        "start_reason": [point.start_reason],
        "catalog_reason": [point.catalog_reason],
        "theta0": [point.theta0.tolist()],
        "n_solutions": [len(point.solutions)],
        "unclassified": [point.unclassified],
        "catalog_gaps": [point.catalog_gaps],
        "catalog_warnings": [list(point.catalog_warnings)],
        "elapsed_s": [point.elapsed_s],
        "cpu_s": [point.cpu_s],
        "worker": [worker],
    }
    solutions = {
        "radius": [point.radius] * len(point.solutions),
        "center": [point.center] * len(point.solutions),
        "homotopy_class": [s.homotopy_class.value if s.homotopy_class is not None else None for s in point.solutions],
        "mu_f": [float(s.mu[0]) for s in point.solutions],
        "r": [s.r for s in point.solutions],
        "E": [s.E for s in point.solutions],
        "velocity_mismatch": [s.velocity_mismatch for s in point.solutions],
    }
    optima = {
        "radius": [point.radius] * len(point.optima),
        "center": [point.center] * len(point.optima),
        "homotopy_class": [o.homotopy_class for o in point.optima],
        "r_star": [o.r_star for o in point.optima],
        "reason": [o.reason for o in point.optima],
        "theta0_star": [o.theta0_star.tolist() for o in point.optima],
        "mu_f_star": [o.mu_f_star for o in point.optima],
        "velocity_mismatch": [o.velocity_mismatch for o in point.optima],
        "closure_error_5": [o.closure_error_5 for o in point.optima],
        "elapsed_s": [o.elapsed_s for o in point.optima],
    }
    return {"points": points, "solutions": solutions, "optima": optima}


def compute_chunk(spec: dict[str, Any], keys: list[tuple[float, float]]) -> dict[str, Any]:
    """The atlas points of one chunk as plain columns, with the chunk's timing on this worker."""
    start_wall, start_cpu = time.time(), time.thread_time()
    try:
        worker = get_worker().address
    except ValueError:  # called outside a worker (tests)
        worker = "local"
    arm = Arm.create(spec["links"], spec["masses"])
    s = spec["start"]
    start = AtlasStart(theta1=float(s["theta1"]), elbow=str(s["elbow"]), optimal=bool(s["optimal"]))
    out: dict[str, Any] = {t: {} for t in ("points", "solutions", "optima")}
    for radius, center in keys:
        point = atlas_point(arm, radius, center, start=start, cost=spec["cost"], steps=int(spec["steps"]))
        for table, columns in _records(point, worker).items():
            for name, values in columns.items():
                out[table].setdefault(name, []).extend(values)
    out["timing"] = {"worker": worker, "start": start_wall, "stop": time.time(), "cpu_s": time.thread_time() - start_cpu}
    return out
