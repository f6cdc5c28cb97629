"""CLI command ``atlas``: the periodic solutions over a grid of tasks (R, C), on dask.distributed.

dask and pyarrow are the optional ``atlas`` extra; nothing here imports them at module
level, so the rest of the CLI works without them.

Folds: once the grid is complete, every pair of grid neighbours whose class-K counts
differ has its class-K branches followed from one point to the other by the core's
``track``, which locates a fold to 1e-6 in the parameter (``folds`` in ``--json``: each
``homotopy_class``, ``param``, ``value``, ``radius``, ``center``, ``mu``). ``--html FILE``
writes the heat maps with the fold curves drawn over them (``app.atlas_figures``).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from redundancy_lab.core import PAPER, SCAN_STEPS, Arm, AtlasStart, RedundancyError

from ._arguments import add_problem_arguments, count
from ._limits import ATLAS_CHUNK, ATLAS_MAX_CHUNKS, ATLAS_WORKERS, OPTIMUM_STEPS
from ._output import Progress, dump_json, fmt, table

TABLE_LIMIT = 60
"""Grids larger than this print a summary instead of one line per point."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``atlas`` subcommand."""
    p = sub.add_parser(
        "atlas",
        conflict_handler="resolve",  # --radius/--center take grids here
        help="workspace status, catalog and class optima over a grid of tasks (R, C), on dask",
        description="For every circle task (R, C) of the grid: the workspace status (reachable, fibers change "
        "topology, unreachable), the catalog of periodic solutions from the start (their homotopy classes, μ_f "
        "and r) and each class's periodic optimum r*. Results go to a Parquet dataset; a run resumes or extends "
        "it, computing only the points it lacks. Runs on a dask LocalCluster over this machine's cores, or on a "
        "running cluster (--scheduler). Needs: pip install 'redundancy-lab[atlas]'.",
    )
    add_problem_arguments(p)
    p.add_argument("--radius", default=None, metavar="A:B:N", help="grid of R: N values from A to B, or one value (default 1)")
    p.add_argument(
        "--center",
        default=None,
        metavar="A:B:M",
        help="grid of C: M values from A to B, or one value (default 6; a negative A needs '=': --center=-2:2:5)",
    )
    p.add_argument(
        "--start",
        default=None,
        metavar="theta1:X|optimal",
        help="start at every point: theta1:X (θ₁ = X, the last two joints by IK, --elbow) or optimal "
        "(the start θ₀* of the cheapest class optimum, seeded from --theta1) (default theta1:π/4)",
    )
    p.add_argument(
        "--dataset", default="atlas.parquet", metavar="DIR", help="dataset directory, created or extended (default atlas.parquet)"
    )
    p.add_argument(
        "--scheduler", default=None, metavar="tcp://HOST:PORT", help="a running dask scheduler (default: LocalCluster)"
    )
    p.add_argument(
        "--workers",
        type=count(ATLAS_WORKERS),
        default=None,
        metavar="N",
        help="LocalCluster worker processes (default: the cores)",
    )
    p.add_argument("--chunk", type=count(ATLAS_CHUNK), default=None, metavar="N", help="grid points per dask task (default 4)")
    p.add_argument(
        "--max-chunks", type=count(ATLAS_MAX_CHUNKS), default=None, metavar="K", help="stop after K chunks (a later run resumes)"
    )
    p.add_argument(
        "--steps",
        type=count(OPTIMUM_STEPS),
        default=SCAN_STEPS,
        metavar="N",
        help=f"continuation steps of each class optimum's scan (default {SCAN_STEPS})",
    )
    p.add_argument(
        "--folds",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="once the grid is complete, locate the folds between neighbours whose class counts differ "
        "with `track` (default on; --no-folds skips it)",
    )
    p.add_argument(
        "--html",
        default=None,
        metavar="FILE",
        help="also write the heat maps (status, counts and r* per class, with the fold curves) to one HTML page",
    )
    p.set_defaults(handler=run_atlas)


def _start(args: argparse.Namespace) -> AtlasStart:
    if args.theta0 is not None:
        raise RedundancyError("the atlas cannot hold one explicit --theta0 over a grid of tasks: use --start theta1:X or optimal")
    theta1 = PAPER.theta1_ab
    if args.theta1 is not None:
        if len(args.theta1) != 1:
            raise RedundancyError(f"--theta1 takes one value for the 3-link atlas, got {len(args.theta1)}")
        theta1 = args.theta1[0]
    text = args.start
    if text is None:
        return AtlasStart(theta1=theta1, elbow=args.elbow)
    if text == "optimal":
        return AtlasStart(theta1=theta1, elbow=args.elbow, optimal=True)
    head, _, value = text.partition(":")
    if head != "theta1" or not value:
        raise RedundancyError(f"--start takes theta1:X or optimal, got {text!r}")
    if args.theta1 is not None:
        raise RedundancyError("give either --start theta1:X or --theta1, not both")
    try:
        x = float(value)
    except ValueError:
        raise RedundancyError(f"cannot read {value!r} in --start {text} as a number") from None
    if not math.isfinite(x):
        raise RedundancyError(f"θ₁ must be finite, got {value}")
    return AtlasStart(theta1=x, elbow=args.elbow)


def _summary(run: Any, data: Any, keys: list[tuple[float, float]]) -> dict[str, Any]:
    index = data.index()
    return {
        "grid_points": run.grid_points,
        "computed": run.computed,
        "remaining": run.remaining,
        "elapsed_s": run.elapsed_s,
        "compute_s": run.compute_s,
        "workers": run.workers,
        "chunks": run.chunks,
        "cpu_s": run.cpu_s,
        "scheduling_overhead": run.scheduling_overhead,
        "efficiency": run.efficiency,
        "warm_s": run.warm_s,
        "dataset_points": len(data),
        "spec": data.spec.manifest(),
        "points": [{**data.record(index[k]), "done": True} if k in index else _pending(k) for k in keys],
    }


def _pending(key: tuple[float, float]) -> dict[str, Any]:
    """A grid point not computed yet (the run stopped early): no status, no classes."""
    return {"radius": key[0], "center": key[1], "status": None, "classes": {}, "optimum": {}, "done": False}


def run_atlas(args: argparse.Namespace) -> int:
    """``redundancy-lab atlas``."""
    from ._atlas import DEFAULT_CHUNK, AtlasSpec, compute_atlas, grid_axis, load_atlas, locate_folds, point_key, require_extra

    if args.task is not None or args.time_law != "constant" or args.clockwise:
        raise RedundancyError("the atlas grids the circle about (C, 0); --task, --time-law, --clockwise don't apply")
    require_extra()
    arm = Arm.create(args.links, args.masses)
    if arm.n != 3:
        raise RedundancyError(f"the atlas is implemented for 3 links (one μ, homotopy classes), got {arm.n}")
    start = _start(args)
    radii = grid_axis(args.radius if args.radius is not None else "1")
    centers = grid_axis(args.center if args.center is not None else "6")
    bad = [r for r in radii if r <= 0]
    if bad:
        raise RedundancyError(f"the radius R must be positive, got {bad[0]:g} in --radius {args.radius}")
    if args.scheduler is not None and args.workers is not None:
        raise RedundancyError("--workers sizes a LocalCluster: it does not apply with --scheduler")
    masses = tuple(float(v) for v in arm.masses)
    spec = AtlasSpec(links=tuple(float(v) for v in arm.lengths), masses=masses, cost=args.cost, start=start, steps=args.steps)
    with Progress("atlas", enabled=not args.json) as bar:
        run = compute_atlas(
            args.dataset,
            spec,
            radii,
            centers,
            scheduler=args.scheduler,
            workers=args.workers,
            chunk=args.chunk or DEFAULT_CHUNK,
            max_chunks=args.max_chunks,
            progress=bar,
        )
    data = load_atlas(args.dataset)
    keys = list(dict.fromkeys(point_key(r, c) for r in radii for c in centers))
    summary = _summary(run, data, keys)
    if args.folds and not run.remaining:
        summary["folds"] = locate_folds(args.dataset, data)
    if args.html is not None:
        from .atlas_figures import atlas_html

        try:
            with open(args.html, "w", encoding="utf-8") as fh:
                fh.write(atlas_html(data, folds=summary.get("folds", [])))
        except OSError as exc:
            raise RedundancyError(f"cannot write --html {args.html}: {exc.strerror or exc}") from None
        summary["html"] = args.html
    if args.json:
        dump_json(summary)
        return 0
    print(f"atlas of {spec.describe()}: {len(radii)} R × {len(centers)} C = {run.grid_points} points -> {args.dataset}")
    points = summary["points"]
    points = [p for p in points if p["done"]]
    if len(points) <= TABLE_LIMIT:
        rows = [
            (
                p["radius"],
                p["center"],
                p["status"],
                " ".join(f"{k}:{v}" for k, v in p["classes"].items()) or "—",
                " ".join(f"{k}:{fmt(v, 5)}" for k, v in p["optimum"].items()) or "—",
            )
            for p in points
        ]
        print(table(["R", "C", "status", "class:count", "class:r*"], rows))
    else:
        by_status: dict[str, int] = {}
        for p in points:
            by_status[p["status"]] = by_status.get(p["status"], 0) + 1
        print(", ".join(f"{n} {s}" for s, n in by_status.items()))
    missing = sum(1 for p in points for v in p["optimum"].values() if v is None or not math.isfinite(v))
    if missing:
        print(f"{missing} class optima not found (the reasons are in the dataset's optima table and in --json)")
    line = f"computed {run.computed} new points in {run.elapsed_s:.1f} s on {run.workers} workers"
    if run.computed:
        line += (
            f" ({run.cpu_s / run.computed:.2f} CPU s per point, scheduling overhead {100 * run.scheduling_overhead:.2f} %, "
            f"efficiency {100 * run.efficiency:.0f} %)"
        )
    print(line + (f"; {run.remaining} points remain (run again to resume)" if run.remaining else ""))
    if args.html is not None:
        print(f"heat maps with the fold curves -> {args.html}")
    if "folds" in summary:
        folds = summary["folds"]
        print(f"{len(folds)} folds between grid neighbours whose class counts differ (located by track):")
        if folds:
            print(
                table(
                    ["class", "along", "at", "R", "C", "μ"],
                    [(f["homotopy_class"], f["param"], f["value"], f["radius"], f["center"], f["mu"]) for f in folds],
                )
            )
    return 0
