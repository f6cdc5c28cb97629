"""The atlas over tasks: a Parquet dataset, computed chunk by chunk on dask.distributed.

Why Parquet (and not xarray → Zarr/NetCDF). What an atlas point holds is ragged: from
none to dozens of periodic solutions and homotopy classes, a different number at
every (R, C). Tidy tables store that as it is, without padding a class axis to a
guessed maximum. And a run must be resumable and extendable:

- every finished chunk of grid points becomes one immutable Parquet file per table,
  written to a hidden temporary name and renamed into place (atomic on one file
  system), so an interruption loses at most the chunks in flight and can never leave
  a half-written file that looks finished;
- the points table is written last: a chunk counts as done exactly when its points
  file exists, so the set of done points is the union of the points files;
- a later run over any grid (finer, wider, shifted) computes only the (R, C) not yet
  present; a gridded store (Zarr/NetCDF) has fixed coordinates, and interleaving new
  points would mean rewriting it.

Anything reads it: ``pandas.read_parquet("atlas.parquet/points")`` (likewise
``solutions`` and ``optima``), pyarrow, polars, DuckDB, dask.dataframe, R's arrow.

Layout of a dataset directory::

    atlas.json                    what was computed: arm, cost, start rule (checked on reopen)
    points/part-000001.parquet    one row per grid point (status, reasons, start, timings)
    solutions/part-000001.parquet one row per periodic solution of a point's catalog
    optima/part-000001.parquet    one row per (point, class): r* or the reason it is missing

Each row carries ``radius``, ``center`` and ``chunk``. If a point appears in two
chunks (a compaction interrupted half-way), the higher chunk wins.

The engine is dask.distributed: a :class:`distributed.LocalCluster` over this machine's
cores by default, or any running cluster (``scheduler="tcp://host:port"``; its workers
need redundancy-lab installed). Chunks of points are the tasks; each worker compiles
(or loads) the numba kernels once through a worker plugin before its first chunk. The
client process writes every file, so the dataset needs to be reachable from the
client only. dask and pyarrow are imported only here, inside functions: they are the
optional ``atlas`` extra.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import itertools
import json
import logging
import math
import os
import socket
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from redundancy_lab.core import PAPER, SCAN_STEPS, AtlasStart, RedundancyError

from ._limits import ATLAS_AXIS

FloatArray = NDArray[np.float64]

FORMAT = "redundancy-lab atlas"
"""The manifest's ``format``."""
VERSION = 1
"""The manifest's ``version`` (a reader refuses a newer one)."""
MANIFEST = "atlas.json"
"""Manifest file name inside the dataset directory."""
TABLES = ("points", "solutions", "optima")
"""The tables, each a sub-directory of part files."""
KEY_DIGITS = 10
"""(R, C) are matched to this many decimals when deciding whether a point is done."""
DEFAULT_CHUNK = 4
"""Grid points per dask task (a reachable point takes seconds; the per-task overhead is milliseconds)."""
INSTALL_HINT = "the atlas needs the optional extra: pip install 'redundancy-lab[atlas]'"


def require_extra() -> None:
    """Raise a one-line RedundancyError unless dask.distributed and pyarrow are importable."""
    try:
        import distributed  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError as exc:
        raise RedundancyError(f"{INSTALL_HINT} ({exc})") from None


@dataclasses.dataclass(frozen=True)
class AtlasSpec:
    """What every point of one dataset is computed with (stored in the manifest)."""

    links: tuple[float, ...] = PAPER.lengths
    """Link lengths l₁, l₂, l₃."""
    masses: tuple[float, ...] = PAPER.masses
    """Point masses (the kinetic-energy cost)."""
    cost: str = "velocity"
    """``velocity`` or ``kinetic``."""
    start: AtlasStart = dataclasses.field(default_factory=AtlasStart)
    """How θ(t₀) is chosen at each point."""
    steps: int = SCAN_STEPS
    """Continuation steps of each class's optimisation."""

    def manifest(self) -> dict[str, Any]:
        """The JSON the dataset stores."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "links": list(self.links),
            "masses": list(self.masses),
            "cost": self.cost,
            "start": {"theta1": self.start.theta1, "elbow": self.start.elbow, "optimal": self.start.optimal},
            "steps": self.steps,
        }

    @classmethod
    def from_manifest(cls, data: dict[str, Any]) -> AtlasSpec:
        """The inverse of :meth:`manifest`."""
        start = data["start"]
        return cls(
            links=tuple(float(v) for v in data["links"]),
            masses=tuple(float(v) for v in data["masses"]),
            cost=str(data["cost"]),
            start=AtlasStart(theta1=float(start["theta1"]), elbow=str(start["elbow"]), optimal=bool(start["optimal"])),
            steps=int(data["steps"]),
        )

    def describe(self) -> str:
        """One line for titles and messages."""
        links = ",".join(f"{v:g}" for v in self.links)
        return f"l=({links}), cost={self.cost}, start {self.start.describe()}"


def point_key(radius: float, center: float) -> tuple[float, float]:
    """The (R, C) a point is matched by."""
    return (round(float(radius), KEY_DIGITS), round(float(center), KEY_DIGITS))


# ----------------------------------------------------------------------------- the loaded dataset


@dataclasses.dataclass(frozen=True)
class AtlasData:
    """A dataset in memory: one entry per point, per solution, per (point, class)."""

    spec: AtlasSpec
    """What the points were computed with."""
    radius: FloatArray
    """R of each point, shape (P,)."""
    center: FloatArray
    """C of each point, shape (P,)."""
    status: tuple[str, ...]
    """Workspace status of each point (``core.ATLAS_STATUSES``)."""
    status_reason: tuple[str | None, ...]
    """Why a point is not reachable."""
    start_reason: tuple[str | None, ...]
    """Why a point has no start."""
    catalog_reason: tuple[str | None, ...]
    """Why a point has no catalog."""
    theta0: FloatArray
    """The start the catalog was taken at, shape (P, 3) (NaN if none)."""
    elapsed_s: FloatArray
    """Wall time of each point, shape (P,)."""
    cpu_s: FloatArray
    """CPU time of each point, shape (P,)."""
    solution_point: NDArray[np.int64]
    """Index of the point of each solution, shape (S,)."""
    solution_class: FloatArray
    """Class of each solution, NaN where undefined, shape (S,)."""
    solution_mu_f: FloatArray
    """μ_f of each solution, shape (S,)."""
    solution_r: FloatArray
    """r of each solution, shape (S,)."""
    optimum_point: NDArray[np.int64]
    """Index of the point of each (point, class) optimum, shape (Q,)."""
    optimum_class: NDArray[np.int64]
    """Its class, shape (Q,)."""
    optimum_r: FloatArray
    """r*, NaN where not found, shape (Q,)."""
    optimum_reason: tuple[str | None, ...]
    """Why r* is missing."""
    optimum_theta0: FloatArray
    """θ₀* of each optimum, shape (Q, 3)."""

    def __len__(self) -> int:
        return int(self.radius.size)

    def index(self) -> dict[tuple[float, float], int]:
        """Point key → row."""
        return {point_key(r, c): i for i, (r, c) in enumerate(zip(self.radius, self.center, strict=True))}

    def classes(self) -> list[int]:
        """Every class that appears anywhere, sorted."""
        found = set(self.optimum_class.tolist())
        found.update(int(k) for k in self.solution_class[np.isfinite(self.solution_class)])
        return sorted(found)

    def counts(self, klass: int | None = None) -> NDArray[np.int64]:
        """Periodic solutions per point (of class ``klass``, or all), shape (P,)."""
        mask = np.ones(self.solution_class.size, dtype=bool) if klass is None else self.solution_class == klass
        return np.bincount(self.solution_point[mask], minlength=len(self)).astype(np.int64)

    def optimum(self, klass: int) -> FloatArray:
        """r* of class ``klass`` per point, NaN where absent or not found, shape (P,)."""
        out = np.full(len(self), np.nan)
        mask = self.optimum_class == klass
        out[self.optimum_point[mask]] = self.optimum_r[mask]
        return out

    @functools.cached_property
    def _rows(self) -> tuple[list[NDArray[np.int64]], list[NDArray[np.int64]]]:
        """Per point: its solution rows (by μ_f as stored) and its optimum rows (by class), grouped once."""

        def group(owner: NDArray[np.int64], order_key: NDArray[Any]) -> list[NDArray[np.int64]]:
            order = np.lexsort((order_key, owner))
            bounds = np.searchsorted(owner[order], np.arange(len(self) + 1))
            return [order[bounds[i] : bounds[i + 1]] for i in range(len(self))]

        return (
            group(self.solution_point, np.arange(self.solution_point.size)),
            group(self.optimum_point, self.optimum_class),
        )

    def record(self, i: int) -> dict[str, Any]:
        """Point ``i`` as the ``--json`` summary lists it."""
        sol_rows, opt_rows = self._rows
        mine = sol_rows[i]
        classes: dict[str, int] = {}
        for k in self.solution_class[mine]:
            if math.isfinite(k):
                classes[str(int(k))] = classes.get(str(int(k)), 0) + 1
        order = opt_rows[i]
        return {
            "radius": float(self.radius[i]),
            "center": float(self.center[i]),
            "status": self.status[i],
            "status_reason": self.status_reason[i],
            "classes": dict(sorted(classes.items(), key=lambda kv: int(kv[0]))),
            "unclassified": int(np.sum(~np.isfinite(self.solution_class[mine]))),
            "optimum": {str(int(self.optimum_class[j])): float(self.optimum_r[j]) for j in order},
            "optimum_reason": {str(int(self.optimum_class[j])): self.optimum_reason[j] for j in order},
            "theta0": self.theta0[i].tolist(),
            "start_reason": self.start_reason[i],
            "catalog_reason": self.catalog_reason[i],
            "mu_f": [float(v) for v in self.solution_mu_f[mine]],
            "r": [float(v) for v in self.solution_r[mine]],
            "solution_class": [int(v) if math.isfinite(v) else None for v in self.solution_class[mine]],
            "elapsed_s": float(self.elapsed_s[i]),
            "cpu_s": float(self.cpu_s[i]),
        }


# ----------------------------------------------------------------------------- files


def _damaged(path: Path, what: str) -> RedundancyError:
    return RedundancyError(f"the atlas dataset {path} is damaged: {what}")


def read_manifest(path: Path) -> AtlasSpec:
    """The dataset's spec; a clear RedundancyError for a missing, foreign or damaged dataset."""
    path = Path(path)
    if not path.exists():
        raise RedundancyError(f"no atlas dataset at {path}")
    if not path.is_dir():
        raise RedundancyError(f"{path} is a file, not an atlas dataset (a directory)")
    manifest = path / MANIFEST
    if not manifest.exists():
        raise RedundancyError(f"{path} is not an atlas dataset: it has no {MANIFEST}")
    try:
        data = json.loads(manifest.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise _damaged(path, f"{MANIFEST} cannot be read ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise RedundancyError(f"{path} is not an atlas dataset: {MANIFEST} does not say format {FORMAT!r}")
    version = data.get("version")
    if not isinstance(version, int) or version > VERSION:
        raise RedundancyError(f"the atlas dataset {path} has version {version!r}; this redundancy-lab reads up to {VERSION}")
    try:
        return AtlasSpec.from_manifest(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise _damaged(path, f"{MANIFEST} lacks or garbles {exc}") from None


def _atomic_write_bytes(target: Path, data: bytes) -> None:
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, target)


def _write_table(directory: Path, chunk: int, columns: dict[str, list[Any]], schema: Any) -> None:
    """One part file, written under a hidden name and renamed into place."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    directory.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pydict(columns, schema=schema)
    target = directory / f"part-{chunk:06d}.parquet"
    tmp = directory / f".part-{chunk:06d}.{os.getpid()}.tmp"
    pq.write_table(table, tmp, compression="zstd")
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, target)


def _schemas() -> dict[str, Any]:
    import pyarrow as pa

    key = [("chunk", pa.int64()), ("radius", pa.float64()), ("center", pa.float64())]
    return {
        "points": pa.schema(
            [
                *key,
                ("status", pa.string()),
                ("status_reason", pa.string()),
                ("start_reason", pa.string()),
                ("catalog_reason", pa.string()),
                ("theta0", pa.list_(pa.float64())),
                ("n_solutions", pa.int64()),
                ("unclassified", pa.int64()),
                ("catalog_gaps", pa.int64()),
                ("catalog_warnings", pa.list_(pa.string())),
                ("elapsed_s", pa.float64()),
                ("cpu_s", pa.float64()),
                ("worker", pa.string()),
            ]
        ),
        "solutions": pa.schema(
            [
                *key,
                ("homotopy_class", pa.int64()),
                ("mu_f", pa.float64()),
                ("r", pa.float64()),
                ("E", pa.float64()),
                ("velocity_mismatch", pa.float64()),
            ]
        ),
        "optima": pa.schema(
            [
                *key,
                ("homotopy_class", pa.int64()),
                ("r_star", pa.float64()),
                ("reason", pa.string()),
                ("theta0_star", pa.list_(pa.float64())),
                ("mu_f_star", pa.float64()),
                ("velocity_mismatch", pa.float64()),
                ("closure_error_5", pa.float64()),
                ("elapsed_s", pa.float64()),
            ]
        ),
    }


def _parts(path: Path, table: str) -> dict[int, Path]:
    """Chunk number → finished part file of ``table`` (hidden temporaries are not parts)."""
    directory = path / table
    out: dict[int, Path] = {}
    if not directory.is_dir():
        return out
    for f in directory.iterdir():
        if f.name.startswith(".") or f.suffix != ".parquet":
            continue
        stem = f.stem
        if not stem.startswith("part-") or not stem[5:].isdigit():
            raise _damaged(path, f"unexpected file {f.relative_to(path)}")
        out[int(stem[5:])] = f
    return out


def _read_parts(path: Path, table: str, chunks: Sequence[int], files: dict[int, Path]) -> dict[str, list[Any]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = _schemas()[table]
    tables = []
    for c in chunks:
        f = files.get(c)
        if f is None:
            raise _damaged(
                path, f"chunk {c} has its points file but no {table} file; delete points/part-{c:06d}.parquet to recompute it"
            )
        try:
            t = pq.read_table(f)
        except (OSError, pa.ArrowException) as exc:
            raise _damaged(
                path, f"{f.relative_to(path)} cannot be read ({exc}); delete it (and its chunk's other files) to recompute"
            ) from None
        missing = [n for n in schema.names if n not in t.column_names]
        if missing:
            raise _damaged(path, f"{f.relative_to(path)} lacks the columns {', '.join(missing)}")
        tables.append(t.select(schema.names).cast(schema))
    if not tables:
        return {n: [] for n in schema.names}
    return pa.concat_tables(tables).to_pydict()


def load_atlas(path: str | Path) -> AtlasData:
    """Read a dataset (needs pyarrow); a damaged or partial one raises a clear RedundancyError."""
    require_extra()
    path = Path(path)
    spec = read_manifest(path)
    point_files = _parts(path, "points")
    chunks = sorted(point_files)
    pts = _read_parts(path, "points", chunks, point_files)
    # keep the highest chunk of each (R, C)
    best: dict[tuple[float, float], tuple[int, int]] = {}
    for row, (c, r, x) in enumerate(zip(pts["chunk"], pts["radius"], pts["center"], strict=True)):
        key = point_key(r, x)
        if key not in best or c > best[key][0]:
            best[key] = (c, row)
    rows = sorted((row for _, row in best.values()), key=lambda i: (pts["radius"][i], pts["center"][i]))
    index = {(pts["chunk"][i], point_key(pts["radius"][i], pts["center"][i])): n for n, i in enumerate(rows)}
    sol = _read_parts(path, "solutions", chunks, _parts(path, "solutions"))
    opt = _read_parts(path, "optima", chunks, _parts(path, "optima"))

    def owner(table: dict[str, list[Any]]) -> tuple[list[int], list[int]]:
        keep, owners = [], []
        for j, (c, r, x) in enumerate(zip(table["chunk"], table["radius"], table["center"], strict=True)):
            n = index.get((c, point_key(r, x)))
            if n is not None:
                keep.append(j)
                owners.append(n)
        return keep, owners

    sk, so = owner(sol)
    ok, oo = owner(opt)

    def theta(values: list[Any]) -> FloatArray:
        return np.array([v if v is not None and len(v) == 3 else [np.nan] * 3 for v in values], dtype=float).reshape(-1, 3)

    return AtlasData(
        spec=spec,
        radius=np.array([pts["radius"][i] for i in rows], dtype=float),
        center=np.array([pts["center"][i] for i in rows], dtype=float),
        status=tuple(pts["status"][i] for i in rows),
        status_reason=tuple(pts["status_reason"][i] for i in rows),
        start_reason=tuple(pts["start_reason"][i] for i in rows),
        catalog_reason=tuple(pts["catalog_reason"][i] for i in rows),
        theta0=theta([pts["theta0"][i] for i in rows]),
        elapsed_s=np.array([pts["elapsed_s"][i] for i in rows], dtype=float),
        cpu_s=np.array([pts["cpu_s"][i] for i in rows], dtype=float),
        solution_point=np.array(so, dtype=np.int64),
        solution_class=np.array(
            [np.nan if sol["homotopy_class"][j] is None else sol["homotopy_class"][j] for j in sk], dtype=float
        ),
        solution_mu_f=np.array([sol["mu_f"][j] for j in sk], dtype=float),
        solution_r=np.array([sol["r"][j] for j in sk], dtype=float),
        optimum_point=np.array(oo, dtype=np.int64),
        optimum_class=np.array([opt["homotopy_class"][j] for j in ok], dtype=np.int64),
        optimum_r=np.array([np.nan if opt["r_star"][j] is None else opt["r_star"][j] for j in ok], dtype=float),
        optimum_reason=tuple(opt["reason"][j] for j in ok),
        optimum_theta0=theta([opt["theta0_star"][j] for j in ok]),
    )


def open_dataset(path: str | Path, spec: AtlasSpec) -> None:
    """Create ``path`` for ``spec``, or check that the existing dataset there was made with ``spec``."""
    path = Path(path)
    if path.exists() and not (path / MANIFEST).exists() and path.is_dir() and not any(path.iterdir()):
        path.rmdir()  # an empty directory: take it
    if not path.exists():
        path.mkdir(parents=True)
        _atomic_write_bytes(path / MANIFEST, (json.dumps(spec.manifest(), indent=2) + "\n").encode())
        return
    have = read_manifest(path)
    if have != spec:
        raise RedundancyError(
            f"the atlas dataset {path} was made with {have.describe()} (steps {have.steps}); "
            f"this run asks for {spec.describe()} (steps {spec.steps}): use another --dataset"
        )


@contextlib.contextmanager
def writer_lock(path: Path) -> Iterator[None]:
    """One writing run per dataset: ``.lock`` holds host and pid; a lock of a dead process on this host is taken over."""
    lock = Path(path) / ".lock"
    me = f"{socket.gethostname()} {os.getpid()}"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                host, pid = lock.read_text().split()
            except (OSError, ValueError):
                host, pid = "", "0"
            if host == socket.gethostname() and not _alive(int(pid)):
                lock.unlink(missing_ok=True)
                continue
            raise RedundancyError(
                f"another atlas run ({host} pid {pid}) is writing {path}; wait for it, or delete {lock} if it is gone"
            ) from None
        with os.fdopen(fd, "w") as fh:
            fh.write(me)
        break
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _clean(path: Path) -> int:
    """Remove hidden temporaries and the solutions/optima parts of chunks that never got their points file."""
    done = set(_parts(path, "points"))
    removed = 0
    for table in TABLES:
        directory = path / table
        if not directory.is_dir():
            continue
        for f in directory.iterdir():
            if f.name.startswith(".") and f.name.endswith(".tmp"):
                f.unlink()
                removed += 1
        if table != "points":
            for c, f in _parts(path, table).items():
                if c not in done:
                    f.unlink()
                    removed += 1
    return removed


def done_keys(path: Path) -> set[tuple[float, float]]:
    """The points already in the dataset (reads only the points tables' key columns)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    keys: set[tuple[float, float]] = set()
    for f in _parts(path, "points").values():
        try:
            t = pq.read_table(f, columns=["radius", "center"])
        except (OSError, pa.ArrowException) as exc:
            raise _damaged(
                path, f"{f.relative_to(path)} cannot be read ({exc}); delete it (and its chunk's other files) to recompute"
            ) from None
        keys.update(point_key(r, c) for r, c in zip(t["radius"].to_pylist(), t["center"].to_pylist(), strict=True))
    return keys


def write_chunk(path: Path, chunk: int, result: dict[str, dict[str, list[Any]]]) -> None:
    """The three part files of one chunk; the points file last (it marks the chunk done)."""
    schemas = _schemas()
    for table in ("solutions", "optima", "points"):
        columns = {**result[table], "chunk": [chunk] * len(result[table]["radius"])}
        _write_table(path / table, chunk, columns, schemas[table])


def compact(path: str | Path) -> int:
    """Rewrite the dataset's part files as one chunk per table; returns the number of files removed.

    Safe to interrupt: the compacted chunk is written (points last) before the old parts
    are deleted, and a point present in both is read from the higher (compacted) chunk.
    """
    require_extra()
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    path = Path(path)
    read_manifest(path)
    with writer_lock(path):
        _clean(path)
        files = {t: _parts(path, t) for t in TABLES}
        chunks = sorted(files["points"])
        if len(chunks) <= 1:
            return 0
        schemas = _schemas()
        pts = pa.Table.from_pydict(_read_parts(path, "points", chunks, files["points"]), schema=schemas["points"])
        best: dict[tuple[float, float], int] = {}
        for c, r, x in zip(pts["chunk"].to_pylist(), pts["radius"].to_pylist(), pts["center"].to_pylist(), strict=True):
            key = point_key(r, x)
            best[key] = max(c, best.get(key, c))
        new = chunks[-1] + 1

        def winners(table: Any) -> Any:
            keep = [
                best[point_key(r, x)] == c
                for c, r, x in zip(
                    table["chunk"].to_pylist(), table["radius"].to_pylist(), table["center"].to_pylist(), strict=True
                )
            ]
            kept = table.filter(pa.array(keep, type=pa.bool_()))
            return kept.set_column(
                kept.schema.get_field_index("chunk"), "chunk", pc.cast(pa.array([new] * kept.num_rows), pa.int64())
            )

        for table in ("solutions", "optima", "points"):
            data = (
                pts
                if table == "points"
                else pa.Table.from_pydict(_read_parts(path, table, chunks, files[table]), schema=schemas[table])
            )
            out = winners(data)
            target = path / table / f"part-{new:06d}.parquet"
            tmp = path / table / f".part-{new:06d}.{os.getpid()}.tmp"
            pq.write_table(out, tmp, compression="zstd")
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
            os.replace(tmp, target)
        removed = 0
        for table in ("points", "solutions", "optima"):  # points first: a chunk without points is an orphan, cleaned later
            for c in chunks:
                f = files[table].get(c)
                if f is not None:
                    f.unlink()
                    removed += 1
        return removed


# ----------------------------------------------------------------------------- the engine


@dataclasses.dataclass(frozen=True)
class ChunkTiming:
    """When one chunk ran on its worker (wall clock of that worker)."""

    worker: str
    """Worker address."""
    start: float
    """time.time() at the chunk's start."""
    stop: float
    """time.time() at its end."""
    cpu_s: float
    """CPU time of its points."""
    points: int
    """Grid points in it."""


@dataclasses.dataclass(frozen=True)
class AtlasRun:
    """What one ``compute_atlas`` call did."""

    grid_points: int
    """Points of the requested grid."""
    computed: int
    """Points this run computed (the rest were in the dataset already)."""
    remaining: int
    """Points of the grid still missing (non-zero after ``max_chunks`` or an interruption)."""
    chunks: int
    """Chunks written by this run."""
    workers: int
    """Workers of the cluster."""
    warm_s: dict[str, float]
    """Seconds each worker spent warming the kernels (0 if its cache was warm)."""
    elapsed_s: float
    """Wall time of the whole run (cluster start included)."""
    compute_s: float
    """Wall time from the first chunk submitted to the last written."""
    timings: tuple[ChunkTiming, ...]
    """Every chunk's run on its worker."""

    @property
    def cpu_s(self) -> float:
        """CPU seconds of all points computed."""
        return float(sum(t.cpu_s for t in self.timings))

    @property
    def busy_s(self) -> float:
        """Worker-seconds spent inside chunks."""
        return float(sum(t.stop - t.start for t in self.timings))

    @property
    def scheduling_overhead(self) -> float:
        """Fraction of a worker's time between its chunks (idle while waiting for the next task), excluding the tail.

        For each worker: the gaps between the end of one of its chunks and the start of
        its next, over the span from its first chunk's start to its last chunk's end.
        """
        by_worker: dict[str, list[ChunkTiming]] = {}
        for t in self.timings:
            by_worker.setdefault(t.worker, []).append(t)
        gaps = spans = 0.0
        for ts in by_worker.values():
            ts.sort(key=lambda t: t.start)
            spans += ts[-1].stop - ts[0].start
            gaps += sum(max(0.0, b.start - a.stop) for a, b in itertools.pairwise(ts))
        return gaps / spans if spans > 0 else 0.0

    @property
    def efficiency(self) -> float:
        """Worker-seconds in chunks over workers × compute wall time (1 = every worker always busy)."""
        return self.busy_s / (self.workers * self.compute_s) if self.compute_s > 0 and self.workers else 0.0


def local_cluster(workers: int, *, processes: bool = True) -> Any:
    """A quiet LocalCluster: one thread per worker, no dashboard, its HTTP endpoint on a free port (not 8787)."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=processes,
        dashboard_address=None,
        scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"},
        silence_logs=logging.ERROR,  # e.g. a slow worker's shutdown is not the user's business
    )


def chunked(keys: Sequence[tuple[float, float]], size: int) -> list[list[tuple[float, float]]]:
    """Consecutive chunks of ``size`` points."""
    return [list(keys[i : i + size]) for i in range(0, len(keys), size)]


def compute_atlas(
    path: str | Path,
    spec: AtlasSpec,
    radii: Sequence[float],
    centers: Sequence[float],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    processes: bool = True,
    chunk: int = DEFAULT_CHUNK,
    max_chunks: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> AtlasRun:
    """Compute the points of the grid radii × centers not yet in the dataset at ``path``.

    Args:
        path: Dataset directory (created if missing; must have been made with ``spec``).
        spec: Arm, cost and start rule.
        radii: Grid of R.
        centers: Grid of C.
        scheduler: Address of a running dask scheduler; None starts a LocalCluster.
        workers: LocalCluster workers (default: this machine's cores).
        processes: LocalCluster workers as processes (True) or threads of this process.
        chunk: Grid points per task.
        max_chunks: Stop after writing this many chunks (the rest stays for a later run).
        progress: Told the fraction of this run's points done.

    Raises:
        RedundancyError: The extra is missing, the dataset is damaged, locked or made with another spec.
    """
    require_extra()
    from distributed import Client, as_completed

    from ._atlas_worker import WarmKernels, compute_chunk

    tic = time.perf_counter()
    path = Path(path)
    if chunk < 1:
        raise RedundancyError(f"--chunk must be at least 1, got {chunk}")
    grid = [point_key(r, c) for r in radii for c in centers]
    grid = list(dict.fromkeys(grid))
    open_dataset(path, spec)
    with writer_lock(path):
        _clean(path)
        have = done_keys(path)
        todo = [k for k in grid if k not in have]
        parts = _parts(path, "points")
        next_chunk = max(parts, default=0) + 1
        groups = chunked(todo, chunk)
        if max_chunks is not None:
            groups = groups[: max(0, max_chunks)]
        timings: list[ChunkTiming] = []
        warm: dict[str, float] = {}
        n_workers = 0
        t_compute = time.perf_counter()
        computed = 0
        if groups:
            cluster = None
            if scheduler is None:
                cluster = local_cluster(workers or os.cpu_count() or 1, processes=processes)
            try:
                client = Client(cluster if cluster is not None else scheduler, timeout="10s")
            except OSError as exc:
                if cluster is not None:
                    cluster.close()
                raise RedundancyError(f"cannot reach the dask scheduler {scheduler}: {exc}") from None
            try:
                responses = client.register_plugin(WarmKernels(), name="redundancy-lab-warm")
                n_workers = len(client.scheduler_info().get("workers", {}))
                if n_workers == 0:
                    raise RedundancyError(f"the dask cluster {scheduler or 'LocalCluster'} has no workers")
                warm = {addr: float(v) for addr, v in client.run(_warm_seconds).items()}
                del responses
                t_compute = time.perf_counter()
                payload = spec.manifest()
                run_token = uuid.uuid4().hex[:12]  # keys never collide with a cancelled run's tasks still on the cluster
                futures = {
                    client.submit(compute_chunk, payload, group, key=f"atlas-chunk-{next_chunk + i}-{run_token}", pure=False): (
                        next_chunk + i,
                        len(group),
                    )
                    for i, group in enumerate(groups)
                }
                for future in as_completed(futures):
                    number, size = futures[future]
                    result = future.result()
                    write_chunk(path, number, result)
                    t = result["timing"]
                    timings.append(ChunkTiming(t["worker"], t["start"], t["stop"], t["cpu_s"], size))
                    computed += size
                    if progress is not None:
                        progress(computed / max(1, len(todo)))
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
        compute_s = time.perf_counter() - t_compute if groups else 0.0
    return AtlasRun(
        grid_points=len(grid),
        computed=computed,
        remaining=len(todo) - computed,
        chunks=len(timings),
        workers=n_workers,
        warm_s=warm,
        elapsed_s=time.perf_counter() - tic,
        compute_s=compute_s,
        timings=tuple(timings),
    )


def _warm_seconds(dask_worker: Any = None) -> float:
    """The warm-up time the plugin recorded on this worker."""
    from ._atlas_worker import warm_seconds

    return warm_seconds()


def grid_axis(text: str) -> list[float]:
    """'A:B:N' (N values from A to B) or 'X' (one value) → the values (argparse type helper)."""
    parts = text.split(":")
    bad = f"cannot read {text!r} as a grid: give A:B:N (N values from A to B) or one number"
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        raise RedundancyError(bad) from None
    if len(parts) == 1:
        values = numbers
    elif len(parts) == 3:
        a, b, n = numbers
        if n != int(n) or not ATLAS_AXIS.low <= n <= ATLAS_AXIS.high:
            raise RedundancyError(
                f"{text!r}: N must be a whole number between {ATLAS_AXIS.low:g} and {ATLAS_AXIS.high:g}, got {parts[2]}"
            )
        if n == 1 and a != b:
            raise RedundancyError(f"{text!r}: one value from {a:g} to {b:g}? give N ≥ 2, or A:A:1")
        values = np.linspace(a, b, int(n)).tolist()
    else:
        raise RedundancyError(bad)
    if not all(math.isfinite(v) for v in values):
        raise RedundancyError(f"the grid {text!r} has non-finite values")
    return values
