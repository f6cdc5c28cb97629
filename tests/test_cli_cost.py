"""The CLI flags of the whole cost (eq. 6): --cost weighted, --weights, --weight-matrix, --rho, --potential, --obstacle."""

from __future__ import annotations

import csv

import pytest

from redundancy_lab.app.cli import main

from .helpers import run_json


def test_weighted_identity_solves_like_velocity(capsys) -> None:
    plain = run_json(capsys, "solve")
    weighted = run_json(capsys, "solve", "--cost", "weighted", "--weights", "1,1,1")
    assert weighted["mu_f"][0] == pytest.approx(plain["mu_f"][0], abs=1e-9)
    assert weighted["cost"] == "weighted" and weighted["weight"] == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    assert weighted["r_motion"] == pytest.approx(weighted["r"], rel=1e-9) and weighted["r_potential"] == 0.0


def test_potential_parts_add_up(capsys) -> None:
    out = run_json(
        capsys,
        "solve",
        "--method",
        "newton",
        "--rho",
        "0.5",
        "--potential",
        "obstacles",
        "--obstacle",
        "2.5,3,0.6",
        "--obstacle",
        "5,2,0.4",
    )
    assert out["converged"] and out["potential"] == "obstacles" and len(out["obstacles"]) == 2
    assert out["r_motion"] + out["r_potential"] == pytest.approx(out["r"], rel=1e-7)  # Simpson vs the integrated r
    assert out["r_potential"] > 0


def test_full_weight_matrix_and_manipulability(capsys) -> None:
    out = run_json(
        capsys, "solve", "--method", "newton", "--cost", "weighted", "--weight-matrix", "2,1,1,1,2,1,1,1,2",
        "--rho", "-0.2", "--potential", "manipulability",
    )  # fmt: skip
    assert out["converged"] and out["r_potential"] < 0  # ρ < 0 rewards w > 0
    assert out["weight"] == [[2.0, 1.0, 1.0], [1.0, 2.0, 1.0], [1.0, 1.0, 2.0]]


def test_trajectory_csv(tmp_path, capsys) -> None:
    path = tmp_path / "traj.csv"
    assert main(["solve", "--rho", "-0.1", "--potential", "manipulability", "--trajectory-csv", str(path)]) == 0
    capsys.readouterr()
    text = path.read_text(encoding="utf-8")
    assert text.splitlines()[0].startswith('"t","theta1","theta2","theta3","theta_dot1"')
    rows = list(csv.reader(text.splitlines()))
    assert rows[0][-3:] == ["p", "p_motion", "p_potential"] and len(rows) == 402
    last = [float(v) for v in rows[-1]]
    assert last[0] == 1.0 and last[-3] == pytest.approx(last[-2] + last[-1], rel=1e-12)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--cost", "weighted", "--weight-matrix", "1,2,0,2,1,0,0,0,1"], "not positive definite"),
        (["--cost", "weighted", "--weight-matrix", "1,2,0,0,1,0,0,0,1"], "not symmetric"),
        (["--cost", "weighted", "--weight-matrix", "1,0,0,1"], "needs 9 numbers"),
        (["--cost", "weighted", "--weights", "1,2"], "3 links need 3 weights"),
        (["--cost", "weighted"], "either weights"),
        (["--weights", "1,1,1"], "weights are for the weighted cost"),
        (["--rho", "1"], "needs a potential"),
        (["--rho", "1", "--potential", "obstacles"], "at least one obstacle"),
        (["--rho", "1", "--potential", "obstacles", "--obstacle", "1,1,-0.5"], "--obstacle: the radius must be between"),
        (["--rho", "1", "--potential", "obstacles", "--obstacle", "1,1"], "needs three numbers"),
        (["--rho", "1e9", "--potential", "manipulability"], "--rho must be between"),
        (["--cost", "weighted", "--weights", "1,0,1"], "--weights must hold weights between"),
        (["--obstacle", "1,1,0.5"], "obstacles need the obstacle potential"),
    ],
)
def test_bad_cost_input_exits_2_with_one_line(capsys, argv: list[str], needle: str) -> None:
    assert main(["solve", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
