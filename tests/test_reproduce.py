"""`redundancy-lab reproduce`: every printed number recomputed, differences reported honestly."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from redundancy_lab.app._reproduce import reproduce


@pytest.fixture(scope="module")
def report() -> dict:
    return reproduce()


def _row(report: dict, prefix: str) -> dict:
    (row,) = [r for r in report["rows"] if r["what"].startswith(prefix)]
    return row


@pytest.mark.parametrize(
    "prefix",
    [
        "θ(t₀) of A, B",
        "M_m at the A, B start",
        "Z at the A, B start",
        "θ(t₀) of C, D",
        "M_m at the C, D start",
        "Z at the C, D start",
        "A: μ_f",
        "B: μ_f",
        "C: μ_f",
        "kinetic energy: μ_f",
    ],
)
def test_rows_that_match_the_printed_digits(report, prefix) -> None:
    row = _row(report, prefix)
    assert row["within_rounding"], row


def test_known_differences_are_reported_not_hidden(report) -> None:
    d = _row(report, "D: μ_f")
    assert not d["within_rounding"]
    assert abs(d["from_exact"] - d["printed"]) < 1e-3
    for prefix in ("kinetic energy: its cost", "kinetic energy along solution A"):
        row = _row(report, prefix)
        assert row["within_rounding"]  # checked at 1 % for these two (README, Conventions)
        assert 0.003 < row["difference"] / row["printed"] < 0.01


def test_printed_start_moves_mu_f_only_in_the_4th_to_5th_digit(report) -> None:
    for prefix in ("A: μ_f", "B: μ_f", "C: μ_f", "D: μ_f"):
        row = _row(report, prefix)
        assert row["from_printed"] == pytest.approx(row["from_exact"], abs=2e-3), row


def test_fig2_solutions_and_velocity_mismatch(report) -> None:
    fig2 = _row(report, "periodic solutions along Fig. 2")
    assert fig2["within_rounding"] and len(fig2["from_exact"]) == 5
    for m in report["velocity_mismatch"]:
        assert m["status"] == "converged" and m["velocity_mismatch"] > 1e-2


def test_core_never_imports_viser_or_plotly() -> None:
    code = (
        "import sys, redundancy_lab.core as core; core.catalog; "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('viser', 'plotly')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert json.loads(out.replace("'", '"')) == []
