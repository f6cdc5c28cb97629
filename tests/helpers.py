"""Helpers shared by the test files (the browser's are in ``tests/browser/helpers.py``)."""

from __future__ import annotations

import json
from typing import Any

import pytest

from redundancy_lab.app.cli import main


def run_json(capsys: pytest.CaptureFixture[str], *argv: str, code: int = 0) -> dict[str, Any]:
    """Run ``redundancy-lab ARGV --json`` in-process; its exit status must be ``code``; the JSON it printed."""
    assert main([*argv, "--json"]) == code
    return json.loads(capsys.readouterr().out)
