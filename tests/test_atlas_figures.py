"""The atlas's pictures: fold curves over the heat maps, the JSON form of the bundled atlas, the HTML page.

The fold curves are checked two ways: :func:`fold_curves` on folds placed by hand (how
folds on the edges of neighbouring grid cells are joined), and on a real atlas whose
fold is known (an unequal-mass kinetic arm whose class-0 count drops from 3 to 1
between C = 4.95 and 5.0, located by ``track``; see tests/test_atlas.py): the figures
draw a fold trace through it, and the atlas command's HTML page holds that trace.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from redundancy_lab.app._atlas_json import FORMAT, atlas_from_json, atlas_to_json, bundled_atlas, bundled_path
from redundancy_lab.app.atlas_figures import count_figure, fold_curves, optimum_figure
from redundancy_lab.core import RedundancyError

ROOT = Path(__file__).resolve().parents[1]
PARQUET = ROOT / "static" / "atlas_task1.parquet"


def fold(klass: int, param: str, radius: float, center: float, mu: float) -> dict:
    return {
        "homotopy_class": klass,
        "param": param,
        "value": radius if param == "radius" else center,
        "radius": radius,
        "center": center,
        "mu": mu,
    }


# ----------------------------------------------------------------------------- joining folds into curves

AXIS = [1.0, 2.0, 3.0]


def test_folds_on_the_edges_of_neighbouring_cells_join_into_one_curve_in_order() -> None:
    # a staircase through cells (0,0) → (0,1) → (1,1): bottom edge, right edge, top edge, right edge
    path = [
        fold(0, "center", 1.0, 1.5, 0.10),
        fold(0, "radius", 1.5, 2.0, 0.12),
        fold(0, "center", 2.0, 2.5, 0.15),
        fold(0, "radius", 2.5, 3.0, 0.18),
    ]
    other_class = fold(1, "radius", 1.5, 2.0, 0.12)  # same edge, another class: not joined to class 0
    shuffled = [path[2], other_class, path[0], path[3], path[1]]
    (curve,) = fold_curves(shuffled, AXIS, AXIS, 0)
    assert [f["mu"] for f in curve] in ([0.10, 0.12, 0.15, 0.18], [0.18, 0.15, 0.12, 0.10])
    assert fold_curves(shuffled, AXIS, AXIS, 1) == [[other_class]]
    assert fold_curves(shuffled, AXIS, AXIS, 2) == []


def test_a_cell_with_four_folds_pairs_them_by_nearest_mu() -> None:
    # cell (0,0): two curves cross it, one near μ = 5, one near μ = −5; pairing by position alone is ambiguous
    folds = [
        fold(0, "center", 1.0, 1.4, 5.0),  # bottom
        fold(0, "center", 2.0, 1.6, -5.1),  # top
        fold(0, "radius", 1.3, 1.0, -5.0),  # left
        fold(0, "radius", 1.7, 2.0, 5.2),  # right
    ]
    curves = fold_curves(folds, AXIS, AXIS, 0)
    assert sorted(sorted(f["mu"] for f in c) for c in curves) == [[-5.1, -5.0], [5.0, 5.2]]


def test_duplicate_folds_count_once_and_a_fold_off_the_grid_stays_single() -> None:
    a = fold(0, "center", 1.0, 1.5, 0.3)
    twin = {**a, "value": 1.5 + 1e-8, "center": 1.5 + 1e-8, "mu": 0.3000001}  # found again from the other end
    off = fold(0, "center", 1.25, 2.5, 0.3)  # R = 1.25 is no grid radius
    curves = fold_curves([a, twin, off], AXIS, AXIS, 0)
    assert sorted(len(c) for c in curves) == [1, 1]
    assert {c[0]["radius"] for c in curves} == {1.0, 1.25}


# ----------------------------------------------------------------------------- a real atlas with a known fold

KINETIC = [
    "--links",
    "2.21,2.87,2.14",
    "--masses",
    "0.24,1.71,0.38",
    "--cost",
    "kinetic",
    "--start",
    "theta1:-0.735",
    "--elbow",
    "down",
    "--radius",
    "1.716",
    "--center",
    "4.95:5.0:2",
    "--steps",
    "8",  # the class optima's scan, the costly part, at its coarsest: the fold does not depend on it
]


@pytest.fixture(scope="module")
def kinetic_atlas(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, Path]:
    """The 1 × 2 atlas around the known fold, by the CLI on one worker, with its HTML page."""
    pytest.importorskip("distributed")
    pytest.importorskip("pyarrow")
    from redundancy_lab.app.cli import main

    root = tmp_path_factory.mktemp("kinetic")
    path, page = root / "kinetic.parquet", root / "atlas.html"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["atlas", *KINETIC, "--dataset", str(path), "--workers", "1", "--html", str(page), "--json"])
    assert code == 0
    return path, json.loads(out.getvalue()), page


def _fold_traces(fig, klass: int) -> list:
    return [t for t in fig.data if isinstance(t.meta, dict) and t.meta.get("kind") == "folds" and t.meta["class"] == klass]


@pytest.mark.slow
@pytest.mark.timeout(1500)  # the fixture's atlas: ~50 CPU s, many minutes on a loaded 2-core machine
def test_the_located_fold_is_drawn_through_its_point(kinetic_atlas: tuple[Path, dict, Path]) -> None:
    from redundancy_lab.app._atlas import load_atlas

    path, out, _ = kinetic_atlas
    (located,) = [f for f in out["folds"] if f["homotopy_class"] == 0]
    assert located["param"] == "center" and 4.95 < located["value"] < 5.0
    assert located["value"] == pytest.approx(4.9817033, abs=2e-6)  # the fold tests/test_atlas.py locates independently
    data = load_atlas(path)
    assert data.counts(0).tolist() == [3, 1]
    for fig in (
        count_figure(data, 0, folds=out["folds"]),
        count_figure(data, folds=out["folds"]),
        optimum_figure(data, 0, folds=out["folds"]),
    ):
        (trace,) = _fold_traces(fig, 0)
        xs, ys = np.array(trace.x, dtype=float), np.array(trace.y, dtype=float)
        hit = np.flatnonzero(np.isclose(xs, located["center"], atol=1e-12) & np.isclose(ys, 1.716, atol=1e-12))
        assert hit.size == 1
        assert "class 0" in trace.text[hit[0]] and "C = 4.98170" in trace.text[hit[0]] and "R = 1.716" in trace.text[hit[0]]
        casing = [t for t in fig.data if t.name == "folds of class 0 (casing)"]
        assert len(casing) == 1 and list(casing[0].x) == list(trace.x)  # the black casing under the white line
    assert _fold_traces(count_figure(data, 1, folds=out["folds"]), 0) == []  # a class's map draws only its folds


@pytest.mark.slow
@pytest.mark.timeout(1500)
def test_the_atlas_commands_html_page_draws_the_fold(kinetic_atlas: tuple[Path, dict, Path]) -> None:
    _, out, page = kinetic_atlas
    assert out["html"] == str(page)
    text = page.read_text(encoding="utf-8")
    assert text.count("Plotly.newPlot") >= 4  # status, all-class count, class 0's count and r*
    assert "folds of class 0" in text and f"{out['folds'][0]['center']!r}"[:10] in text


# ----------------------------------------------------------------------------- the bundled atlas as JSON


def test_the_bundled_json_is_package_data_and_reads_without_pyarrow() -> None:
    code = (
        "import sys\n"
        "for name in ('pyarrow', 'distributed', 'dask'):\n"
        "    sys.modules[name] = None\n"
        "from redundancy_lab.app._atlas_json import bundled_atlas\n"
        "from redundancy_lab.app.atlas_figures import count_figure\n"
        "data, folds = bundled_atlas()\n"
        "fig = count_figure(data, folds=folds)\n"
        "print(len(data), len(fig.data))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr
    points, traces = (int(v) for v in proc.stdout.split())
    assert points == 30 and traces >= 3
    assert bundled_path().parent.name == "data" and bundled_path().parent.parent.name == "app"


def test_the_bundled_json_equals_the_parquet_dataset() -> None:
    pytest.importorskip("pyarrow")
    from redundancy_lab.app._atlas import FOLDS_FILE, load_atlas

    parquet = load_atlas(PARQUET)
    data, folds = bundled_atlas()
    assert data.spec == parquet.spec
    for field in parquet.__dataclass_fields__:
        a, b = getattr(parquet, field), getattr(data, field)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape, field
            assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), field  # exact: JSON keeps every float
        else:
            assert a == b, field
    cache = json.loads((PARQUET / FOLDS_FILE).read_text())
    located = [f for entry in cache.values() for f in entry["folds"]]
    assert sorted(json.dumps(f, sort_keys=True) for f in folds) == sorted(json.dumps(f, sort_keys=True) for f in located)


def _doc() -> dict:
    data, folds = bundled_atlas()
    return atlas_to_json(data, folds)


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda d: d.update(format="something else"), "is not an atlas"),
        (lambda d: d.update(version=99), "version 99"),
        (lambda d: d["spec"].pop("links"), "spec lacks"),
        (lambda d: d["points"]["radius"].pop(), "differ in length"),
        (lambda d: d["points"].pop("status"), "lacks the columns status"),
        (lambda d: d["points"]["radius"].__setitem__(0, "1.0"), "not a finite number"),
        (lambda d: d["points"]["center"].__setitem__(3, None), "not a finite number"),
        (lambda d: d["points"]["radius"].__setitem__(0, -1.0), "not positive"),
        (lambda d: d["points"]["status"].__setitem__(0, "fine"), "status 'fine'"),
        (lambda d: d["solutions"]["point"].__setitem__(0, 10_000), "not a whole number in 0 … 29"),
        (lambda d: d["points"]["theta0"].__setitem__(0, [1.0, 2.0]), "not three angles"),
        (lambda d: d["points"]["center"].__setitem__(1, d["points"]["center"][0]), "appears twice"),
        (lambda d: d.update(folds=[{"homotopy_class": 0}]), "a fold lacks"),
    ],
)
def test_a_damaged_json_atlas_gets_a_clear_message(damage, message: str) -> None:
    doc = copy.deepcopy(_doc())
    damage(doc)
    with pytest.raises(RedundancyError, match=message.replace("(", r"\(")) as info:
        atlas_from_json(doc, where="test document")
    assert "\n" not in str(info.value)


def test_the_json_document_round_trips() -> None:
    doc = _doc()
    assert doc["format"] == FORMAT
    data, folds = atlas_from_json(json.loads(json.dumps(doc)))
    again = atlas_to_json(data, folds)
    assert json.dumps(again, sort_keys=True) == json.dumps(doc, sort_keys=True)
    assert all(math.isfinite(v) for v in data.radius)
