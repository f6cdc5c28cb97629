"""The atlas over tasks: on a real dask LocalCluster, checked against direct catalog and optimize-start runs.

Needs the ``atlas`` extra (dask[distributed], pyarrow), which the ``test`` extra installs.

Also: interrupting and resuming (nothing lost, nothing computed twice), extending a
dataset with a larger grid, damaged or partial datasets (clear messages), the figures,
and the CLI without the optional extra installed.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from redundancy_lab.app.cli import main
from redundancy_lab.core import (
    PAPER,
    Arm,
    AtlasStart,
    CircleTask,
    Problem,
    RedundancyError,
    atlas_point,
    catalog,
    optimize_start,
    start_configuration,
    workspace_status,
)

pytest.importorskip("distributed", reason="the atlas extra (dask[distributed], pyarrow) is part of the test extra")
pytest.importorskip("pyarrow")

from redundancy_lab.app._atlas import AtlasSpec, compact, compute_atlas, load_atlas, local_cluster, point_key
from redundancy_lab.app.atlas_figures import class_figures, count_figure, grid, optimum_figure

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = ROOT / "static" / "atlas_task1.parquet"
SUMMARY_KEYS = {"grid_points", "computed", "elapsed_s", "points"}
POINT_KEYS = {"radius", "center", "status", "classes", "optimum"}
# three reachable tasks and one outside the workspace (C + R = 7.5 = l₁ + l₂ + l₃)
RADII = (0.5, 1.0)
CENTERS = (5.5, 6.5)

pytestmark = pytest.mark.slow


def _json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def small_atlas(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """A 2 × 2 atlas by the CLI on its default engine: a LocalCluster of 2 worker processes."""
    path = tmp_path_factory.mktemp("atlas") / "small.parquet"
    argv = ["atlas", "--radius", "0.5:1.0:2", "--center", "5.5:6.5:2", "--dataset", str(path), "--workers", "2", "--chunk", "1"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main([*argv, "--json"]) == 0
    return path, json.loads(out.getvalue())


@pytest.fixture(scope="module")
def cluster():
    """A running 2-worker LocalCluster for the --scheduler runs."""
    with local_cluster(2) as c:
        yield c


def test_small_atlas_json_contract(small_atlas: tuple[Path, dict]) -> None:
    _, out = small_atlas
    assert out.keys() >= SUMMARY_KEYS
    assert out["grid_points"] == 4 and out["computed"] == 4 and out["remaining"] == 0
    assert out["workers"] == 2 and out["chunks"] == 4
    assert len(out["warm_s"]) == 2  # every worker warmed its kernels once
    assert out["elapsed_s"] > 0
    assert [(p["radius"], p["center"]) for p in out["points"]] == [(r, c) for r in RADII for c in CENTERS]
    for p in out["points"]:
        assert p.keys() >= POINT_KEYS and p["done"] is True
    status = {(p["radius"], p["center"]): p["status"] for p in out["points"]}
    assert status == {(0.5, 5.5): "reachable", (0.5, 6.5): "reachable", (1.0, 5.5): "reachable", (1.0, 6.5): "unreachable"}
    outside = out["points"][3]
    assert outside["classes"] == {} and outside["optimum"] == {} and "workspace" in outside["status_reason"]


@pytest.mark.parametrize("radius, center", [(0.5, 5.5), (0.5, 6.5), (1.0, 5.5)])
def test_atlas_points_equal_direct_runs(small_atlas: tuple[Path, dict], radius: float, center: float) -> None:
    """Each reachable point's catalog and class optima, as computed on the workers, equal direct runs here."""
    _, out = small_atlas
    point = next(p for p in out["points"] if (p["radius"], p["center"]) == (radius, center))
    arm = PAPER.arm()
    task = CircleTask.create(radius, center)
    problem = Problem.create(arm, task, start_configuration(arm, task, PAPER.theta1_ab, elbow="up"))
    direct = catalog(problem)
    classes: dict[str, int] = {}
    for s in direct.solutions:
        assert s.solution.homotopy_class.value is not None
        classes[str(s.solution.homotopy_class.value)] = classes.get(str(s.solution.homotopy_class.value), 0) + 1
    assert point["classes"] == classes
    assert point["mu_f"] == pytest.approx([s.solution.mu[0] for s in direct.solutions], rel=1e-9, abs=1e-12)
    assert point["r"] == pytest.approx([s.solution.r for s in direct.solutions], rel=1e-9)
    assert np.allclose(point["theta0"], problem.theta0, atol=1e-15)
    assert set(point["optimum"]) == set(classes)
    for k in classes:
        try:
            r_star = optimize_start(problem, int(k)).optimum.point.solution.r
        except RedundancyError as exc:
            assert point["optimum"][k] is None
            assert point["optimum_reason"][k] == str(exc)
        else:
            assert point["optimum"][k] == pytest.approx(r_star, rel=1e-9)
            assert point["optimum_reason"][k] is None
    assert any(v is not None for v in point["optimum"].values())  # class 0's optimum is found at each of these tasks


def test_rerun_computes_nothing_and_reads_the_dataset(small_atlas: tuple[Path, dict], capsys: pytest.CaptureFixture[str]) -> None:
    path, first = small_atlas
    again = _json(capsys, "atlas", "--radius", "0.5:1.0:2", "--center", "5.5:6.5:2", "--dataset", str(path))
    assert again["computed"] == 0 and again["grid_points"] == 4
    assert json.dumps(again["points"]) == json.dumps(first["points"])


def test_workspace_status_names_the_critical_distance() -> None:
    arm = PAPER.arm()
    assert workspace_status(arm, CircleTask.create(1.0, 6.0)) == ("reachable", None)
    status, reason = workspace_status(arm, CircleTask.create(1.0, 4.0))  # |x(t)| ∈ [3, 5] passes 3.5
    assert status == "topology_change" and "3.5" in reason and "|l₁ + l₂ − l₃|" in reason
    status, reason = workspace_status(arm, CircleTask.create(1.0, 7.0))
    assert status == "unreachable" and "7.5" in reason
    point = atlas_point(arm, 1.0, 4.0)
    assert point.status == "topology_change" and point.catalog_reason is not None and point.solutions == ()


def test_optimal_start_takes_the_catalog_at_the_cheapest_optimum() -> None:
    """--start optimal: the catalog is taken at θ₀* of the cheapest class optimum found from the seed start."""
    arm = PAPER.arm()
    task = CircleTask.create(0.5, 4.5)  # one class (0) from the paper's start
    seed = Problem.create(arm, task, start_configuration(arm, task, PAPER.theta1_ab, elbow="up"))
    best = optimize_start(seed, 0).optimum.point
    point = atlas_point(arm, 0.5, 4.5, start=AtlasStart(optimal=True))
    assert point.start_reason is None and point.catalog_reason is None
    assert np.allclose(point.theta0, best.solution.theta0, atol=1e-12)
    direct = catalog(seed.with_start(best.solution.theta0))
    assert [s.mu[0] for s in point.solutions] == pytest.approx([s.solution.mu[0] for s in direct.solutions], rel=1e-9, abs=1e-12)
    assert point.optimum[0] == pytest.approx(best.solution.r, rel=1e-9)
    # at θ₀* the class-0 solution is the optimum itself
    zero = next(s for s in point.solutions if s.homotopy_class.value == 0)
    assert zero.r == pytest.approx(best.solution.r, rel=1e-6)


def _spec_keys(path: Path) -> list[tuple[float, float]]:
    import pyarrow.parquet as pq

    t = pq.read_table(path / "points")
    return [point_key(r, c) for r, c in zip(t["radius"].to_pylist(), t["center"].to_pylist(), strict=True)]


def _files(path: Path) -> dict[str, int]:
    return {str(f.relative_to(path)): f.stat().st_mtime_ns for f in path.rglob("*.parquet")}


def test_stop_after_k_chunks_resume_and_extend(tmp_path: Path, cluster, capsys: pytest.CaptureFixture[str]) -> None:
    """Stopped after 2 chunks, a second run computes exactly the rest; a larger grid only the new points."""
    path = tmp_path / "resume.parquet"
    radii, centers = [1.0, 1.2], [3.0, 4.0]  # the fibers change topology along these tasks: cheap points
    kw = {"scheduler": cluster.scheduler_address, "chunk": 1}
    flags = ["--radius", "1.0:1.2:2", "--center", "3:4:2", "--dataset", str(path), "--chunk", "1", "--scheduler", kw["scheduler"]]
    first = _json(capsys, "atlas", *flags, "--max-chunks", "2")
    assert (first["grid_points"], first["computed"], first["remaining"], first["chunks"]) == (4, 2, 2, 2)
    assert [p["done"] for p in first["points"]] == [True, True, False, False]  # chunks go in grid order
    assert first["points"][2] == {"radius": 1.2, "center": 3.0, "status": None, "classes": {}, "optimum": {}, "done": False}
    files = _files(path)
    second = compute_atlas(path, AtlasSpec(), radii, centers, **kw)
    assert (second.computed, second.remaining) == (2, 0)
    assert all(_files(path)[f] == t for f, t in files.items())  # finished chunks are never rewritten
    keys = _spec_keys(path)
    assert sorted(keys) == sorted(point_key(r, c) for r in radii for c in centers)  # each point once
    third = compute_atlas(path, AtlasSpec(), radii, [*centers, 7.0], **kw)
    assert (third.grid_points, third.computed) == (6, 2)
    data = load_atlas(path)
    assert len(data) == 6 and len(set(_spec_keys(path))) == 6
    assert [data.status[i] for i in range(6)] == ["topology_change", "topology_change", "unreachable"] * 2
    before = [json.dumps(data.record(i)) for i in range(len(data))]
    assert compact(path) == 3 * 6
    after = load_atlas(path)
    assert [json.dumps(after.record(i)) for i in range(len(after))] == before
    assert len(list((path / "points").glob("*.parquet"))) == 1


def test_interrupted_cli_run_resumes(tmp_path: Path, cluster) -> None:
    """SIGINT in the middle of a real run: exit 130, finished chunks kept; the next run computes only the rest."""
    path = tmp_path / "interrupted.parquet"
    argv = [
        sys.executable,
        "-m",
        "redundancy_lab",
        "atlas",
        "--radius",
        "0.5:0.7:2",
        "--center",
        "3.0:5.0:5",  # C ≤ 4 cheap (the fibers change topology), then 4 reachable tasks of seconds each
        "--dataset",
        str(path),
        "--chunk",
        "1",
        "--scheduler",
        cluster.scheduler_address,
    ]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list((path / "points").glob("part-*.parquet"))) < 1:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    done = _spec_keys(path)
    assert 1 <= len(done) < 10
    rerun = subprocess.run([*argv, "--json"], capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    out = json.loads(rerun.stdout)
    assert out["computed"] == 10 - len(done) and out["grid_points"] == 10
    keys = _spec_keys(path)
    assert len(keys) == len(set(keys)) == 10
    assert not list(path.rglob(".*.tmp"))


def _broken_copy(tmp_path: Path, source: Path) -> Path:
    import shutil

    target = tmp_path / "copy.parquet"
    shutil.copytree(source, target)
    return target


def test_damaged_or_foreign_datasets_get_a_clear_message(
    tmp_path: Path, small_atlas: tuple[Path, dict], capsys: pytest.CaptureFixture[str]
) -> None:
    source, _ = small_atlas
    run = ["atlas", "--radius", "0.5:1.0:2", "--center", "5.5:6.5:2", "--dataset"]

    path = _broken_copy(tmp_path, source)
    part = sorted((path / "optima").glob("part-*.parquet"))[0]
    part.write_bytes(part.read_bytes()[:40])  # truncated
    assert main([*run, str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("redundancy-lab: error: the atlas dataset") and "damaged" in err and part.name in err
    assert len(err.splitlines()) == 1
    with pytest.raises(RedundancyError, match="damaged"):
        load_atlas(path)

    (path / "atlas.json").write_text("{not json")
    assert main([*run, str(path)]) == 2
    assert "atlas.json cannot be read" in capsys.readouterr().err

    (path / "atlas.json").unlink()
    assert main([*run, str(path)]) == 2
    assert "is not an atlas dataset: it has no atlas.json" in capsys.readouterr().err

    other = _broken_copy(tmp_path / "b", source)
    assert main([*run, str(other), "--cost", "kinetic"]) == 2
    err = capsys.readouterr().err
    assert "was made with" in err and "cost=velocity" in err and "cost=kinetic" in err

    lock = other / ".lock"
    lock.write_text(f"{os.uname().nodename} {os.getppid()}")  # a live process holds it
    assert main([*run, str(other)]) == 2
    assert "another atlas run" in capsys.readouterr().err
    lock.unlink()


def test_partial_chunk_is_recomputed(tmp_path: Path, small_atlas: tuple[Path, dict], cluster) -> None:
    """A chunk that died before its points file (the commit marker) counts as not done and is cleaned up."""
    import shutil

    source, _ = small_atlas
    path = tmp_path / "partial.parquet"
    shutil.copytree(source, path)
    victim = sorted((path / "points").glob("part-*.parquet"))[-1]  # the last chunk: (1.0, 6.5), outside, cheap
    victim.unlink()
    (path / "points" / ".part-000099.123.tmp").write_bytes(b"half")
    assert len(load_atlas(path)) == 3
    run = compute_atlas(path, AtlasSpec(), list(RADII), list(CENTERS), scheduler=cluster.scheduler_address)
    assert run.computed == 1
    assert not list(path.rglob(".*.tmp"))
    assert len(list((path / "solutions").glob("part-*.parquet"))) == 4  # the orphan's solutions part is gone, a new one written
    assert len(load_atlas(path)) == 4


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--radius", "1:2:0"], "N must be a whole number between 1 and 1000, got 0"),
        (["--radius=-1:1:3"], "must be positive"),
        (["--center", "4:6:2.5"], "N must be a whole number"),
        (["--center", "5:x:3"], "cannot read '5:x:3' as a grid"),
        (["--start", "theta2:1"], "--start takes theta1:X or optimal"),
        (["--theta0", "0.1,0.2,0.3"], "explicit --theta0"),
        (["--links", "1,1,1,1"], "3 links"),
        (["--chunk", "0"], "--chunk must be between 1 and 10000, got 0"),
    ],
)
def test_bad_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str) -> None:
    assert main(["atlas", "--dataset", str(tmp_path / "x"), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_unreachable_scheduler_is_a_clear_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    argv = ["atlas", "--radius", "1", "--center", "7", "--dataset", str(tmp_path / "x"), "--scheduler", f"tcp://127.0.0.1:{port}"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"redundancy-lab: error: cannot reach the dask scheduler tcp://127.0.0.1:{port}")
    assert len(err.splitlines()) == 1


def test_cli_without_the_extra() -> None:
    """With dask and pyarrow blocked, the CLI imports and runs; `atlas` says how to install the extra."""
    code = (
        "import sys\n"
        "for name in ('dask', 'distributed', 'pyarrow'):\n"
        "    sys.modules[name] = None\n"
        "from redundancy_lab.app.cli import build_parser, main\n"
        "build_parser()\n"
        "import redundancy_lab.app.atlas_figures\n"
        "sys.exit(main(['atlas', '--radius', '1', '--center', '6']))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "pip install 'redundancy-lab[atlas]'" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bundled_task1_atlas_and_figures() -> None:
    data = load_atlas(BUNDLED)
    assert data.spec == AtlasSpec()
    assert len(data) == 30 and set(data.status) == {"reachable", "topology_change", "unreachable"}
    task1 = data.index()[point_key(1.0, 6.0)]
    record = data.record(task1)
    assert record["classes"] == {"-2": 1, "-1": 1, "0": 1, "1": 1, "2": 1}
    assert sum(f.stat().st_size for f in BUNDLED.rglob("*") if f.is_file()) < 300_000

    radii, centers, _ = grid(data, data.counts())
    assert radii.tolist() == pytest.approx(np.linspace(0.5, 1.5, 5))
    assert centers.tolist() == pytest.approx(np.linspace(4.5, 7.0, 6))
    fig = count_figure(data)
    heat = fig.data[0]
    i, j = int(np.searchsorted(radii, 1.0)), int(np.searchsorted(centers, 6.0))
    assert heat.z[i][j] == 5
    for k in range(len(data)):  # blank exactly where there is no catalog
        a, b = int(np.searchsorted(radii, data.radius[k])), int(np.searchsorted(centers, data.center[k]))
        value = heat.z[a][b]
        assert (value is None or math.isnan(value)) == (data.catalog_reason[k] is not None)
    names = [t.name for t in fig.data[1:]]
    assert "workspace limit |x| = 7.5" in names and "critical distance 3.5" in names
    limit = next(t for t in fig.data if t.name == "workspace limit |x| = 7.5")
    finite = np.isfinite(np.asarray(limit.y, dtype=float))
    assert np.allclose(np.asarray(limit.y, dtype=float)[finite], 7.5 - np.asarray(limit.x)[finite])
    opt = optimum_figure(data, 0)
    assert opt.data[0].z[i][j] == pytest.approx(data.optimum(0)[task1])
    assert opt.layout.meta["found"] == int(np.sum(np.isfinite(data.optimum(0))))
    figures = class_figures(data)
    assert {"status", "count", "count +0", "optimum +0"} <= set(figures)


# ----------------------------------------------------------------------------- folds (issue 13, item 4)


def test_a_fold_between_two_grid_points_is_located_to_1e_6() -> None:
    """An unequal-mass kinetic arm whose class-0 count drops from 3 to 1 between C = 4.95 and 5.0: two of
    the branches meet at a fold, located by track; the third reaches the neighbour."""
    from redundancy_lab.core import folds_between

    arm = Arm.create((2.21, 2.87, 2.14), (0.24, 1.71, 0.38))

    def problem(center: float) -> Problem:
        task = CircleTask.create(1.716, center)
        return Problem.create(arm, task, start_configuration(arm, task, -0.735, elbow="down"), cost="kinetic")

    here, there = catalog(problem(4.95)), catalog(problem(5.0))
    mus = [s.solution.mu[0] for s in here.solutions if s.solution.homotopy_class.value == 0]
    assert len(mus) == 3 and sum(s.solution.homotopy_class.value == 0 for s in there.solutions) == 1
    found = folds_between(problem(4.95), "center", 5.0, 0, np.array(mus))
    (fold,) = found.folds  # the two branches that meet give one fold
    assert found.reached == 1 and not found.notes
    assert 4.95 < fold.value < 5.0 and fold.center == fold.value and fold.radius == 1.716
    # independently: just below the fold δ(μ) still has its two roots near the fold's μ, just above none
    for center, roots in ((fold.value - 1e-6, 2), (fold.value + 1e-6, 0)):
        near = catalog(problem(center), mu_min=fold.mu - 0.05, mu_max=fold.mu + 0.05, samples=401)
        assert sum(s.solution.homotopy_class.value == 0 for s in near.solutions) == roots, center


def test_folds_of_the_bundled_atlas_are_cached_per_pair(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Task 1's neighbourhood has class counts that change between neighbours but no fold (classes enter or
    leave the catalog's μ range); a second call tracks nothing."""
    from redundancy_lab.app import _atlas

    copy = tmp_path / "atlas.parquet"
    shutil.copytree(BUNDLED, copy)
    (copy / _atlas.FOLDS_FILE).unlink(missing_ok=True)  # the bundled cache (static/make_atlas.py): track afresh
    data = _atlas.load_atlas(copy)
    pairs = _atlas.neighbour_pairs(data)
    assert pairs, "the bundled atlas has neighbours whose class counts differ"
    assert _atlas.locate_folds(copy, data) == []
    cache = json.loads((copy / _atlas.FOLDS_FILE).read_text())
    assert len(cache) == len(pairs) and sum(entry["reached"] for entry in cache.values()) > 0

    def no_tracking(*args: object, **kwargs: object) -> None:
        raise AssertionError("a cached pair was tracked again")

    monkeypatch.setattr("redundancy_lab.core.folds_between", no_tracking)
    assert _atlas.locate_folds(copy, data) == []
