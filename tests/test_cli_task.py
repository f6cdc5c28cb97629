"""The CLI's task flags: --task SPEC, --time-law, --clockwise, and the ``task`` object of --json."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from redundancy_lab.app.cli import main
from redundancy_lab.core import CircleTask

from .helpers import run_json


def test_task_circle_spec_is_task_1(capsys) -> None:
    plain = run_json(capsys, "solve")
    spec = run_json(capsys, "solve", "--task", "circle:6,0,1")
    assert spec["mu_f"] == plain["mu_f"] and spec["r"] == plain["r"]
    assert plain["task"] == spec["task"]
    assert plain["task"]["family"] == "circle" and plain["task"]["harmonics"] == 1
    assert plain["task"]["parameters"] == {"CX": 6.0, "CY": 0.0, "R": 1.0, "PHASE": pytest.approx(np.pi)}
    assert plain["task"]["time_law"] == "constant" and plain["task"]["direction"] == "counter-clockwise"


def test_every_family_solves_and_reports_its_task(capsys) -> None:
    for spec, family, harmonics in (
        ("ellipse:5.8,0.4,1.1,0.6,0.3", "ellipse", 1),
        ("figure8:5.8,0.3,0.9,0.5", "figure8", 2),
        ("lissajous:5.8,0.3,0.6,0.5,1,3,0.2", "lissajous", 3),
    ):
        out = run_json(capsys, "solve", "--task", spec)
        assert out["converged"] and out["task"]["family"] == family and out["task"]["harmonics"] == harmonics


def test_time_law_and_direction_flags(capsys) -> None:
    out = run_json(capsys, "solve", "--time-law", "rest-to-rest", "--clockwise")
    assert out["task"]["time_law"] == "rest-to-rest" and out["task"]["direction"] == "clockwise"
    assert out["converged"]
    # at rest at t₀: J⁺ẋ(t₀) = 0, so θ̇(t₀) = −Zμ_f lies along the null space
    z = np.asarray(out["Z"])[:, 0]
    np.testing.assert_allclose(np.asarray(out["theta_dot0"]), -z * out["mu_f"][0], atol=1e-12)


def test_csv_task_from_the_cli(tmp_path: Path, capsys) -> None:
    t = np.arange(256) / 255
    path = tmp_path / "task1.csv"
    path.write_text("".join(f"{x:.17g},{y:.17g}\n" for x, y in CircleTask.create(1.0, 6.0).position(t)))
    plain = run_json(capsys, "solve")
    out = run_json(capsys, "solve", "--task", f"csv:{path}")
    assert out["task"]["family"] == "csv" and out["task"]["harmonics"] == 1 and out["task"]["fit_residual"] < 1e-12
    assert out["mu_f"][0] == pytest.approx(plain["mu_f"][0], abs=1e-7)


def test_sweep_and_catalog_json_gain_the_task(capsys) -> None:
    sweep = run_json(capsys, "sweep", "--samples", "5", "--task", "ellipse:5.8,0.4,1.1,0.6,0.3")
    assert sweep["task"]["family"] == "ellipse" and len(sweep["mu"]) == 5
    cat = run_json(capsys, "catalog", "--task", "figure8:5.8,0.3,0.9,0.5")
    assert cat["task"]["family"] == "figure8"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["solve", "--task", "circle:6,0,1", "--radius", "1"], "give either --task or --radius/--center, not both"),
        (["solve", "--task", "circle:6,0,1", "--center", "5"], "give either --task or --radius/--center, not both"),
        (["solve", "--task", "square:1"], "FAMILY:PARAMETERS"),
        (["solve", "--task", "circle:6,0,5000"], "--task circle: R must be between 0.001 and 1000, got 5000"),
        (["solve", "--task", "lissajous:6,0,1,1,1,65"], "--task lissajous: Q must be between 1 and 64, got 65"),
        (["solve", "--task", "circle:6,0,3"], "leaves the workspace of reach 7.5"),
        (["solve", "--task", "csv:/nonexistent/path.csv"], "cannot read"),
        (["solve", "--time-law", "jerky"], "invalid choice"),
    ],
)
def test_bad_task_input_exits_2(capsys, argv, message) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 2
