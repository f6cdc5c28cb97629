"""Helpers shared by the test files (the browser's are in ``tests/browser/helpers.py``)."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest

from redundancy_lab.app.cli import main


def run_json(capsys: pytest.CaptureFixture[str], *argv: str, code: int = 0) -> dict[str, Any]:
    """Run ``redundancy-lab ARGV --json`` in-process; its exit status must be ``code``; the JSON it printed."""
    assert main([*argv, "--json"]) == code
    return json.loads(capsys.readouterr().out)


def assert_same_optimum(a: Any, b: Any) -> None:
    """Two :class:`~redundancy_lab.core.PeriodicOptimum` of one class agree to the direct solve's accuracy:
    the same minima (r to 1e-10 relative, s to 1e-8), the same optimum (θ₀* to 1e-8) and its multipliers."""
    assert len(a.minima) == len(b.minima)
    for p, q in zip(a.minima, b.minima, strict=True):
        assert p.point.solution.r == pytest.approx(q.point.solution.r, rel=1e-10)
        assert abs(math.remainder(p.point.s - q.point.s, 2 * math.pi)) < 1e-8
    star, ref = a.optimum.point, b.optimum.point
    assert star.solution.r == pytest.approx(ref.solution.r, rel=1e-10)
    np.testing.assert_allclose(star.solution.theta0, ref.solution.theta0, rtol=0, atol=1e-8)
    np.testing.assert_allclose(np.abs(a.multipliers), np.abs(b.multipliers), rtol=1e-5)
