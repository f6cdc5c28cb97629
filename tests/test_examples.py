"""Every script in examples/ runs as shown, using only the public API."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))
ARGS = {"04_embed_dashboard.py": ["--port", "0", "--seconds", "1"]}
"""Extra arguments that make a long-running example stop by itself."""


def test_there_are_examples() -> None:
    assert len(EXAMPLES) >= 4, [p.name for p in EXAMPLES]


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_has_a_docstring_and_imports_only_public_names(path: Path) -> None:
    tree = ast.parse(path.read_text())
    assert ast.get_docstring(tree), f"{path.name} needs a docstring saying what it shows"
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("redundancy_lab"):
            assert not any(part.startswith("_") for part in node.module.split(".")), node.module
            assert not any(alias.name.startswith("_") for alias in node.names), ast.dump(node)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, str(path), *ARGS.get(path.name, [])], capture_output=True, text=True, timeout=240, cwd=path.parent
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout.strip(), f"{path.name} printed nothing"


def test_solve_example_prints_the_papers_solutions() -> None:
    out = subprocess.run([sys.executable, str(EXAMPLES[0])], capture_output=True, text=True, check=True, timeout=240).stdout
    mus = [float(m) for m in re.findall(r"μ_f = (-?[\d.]+)", out)]
    assert mus[0] == pytest.approx(-0.0345, abs=5e-5) and mus[1] == pytest.approx(4.88272, abs=5e-6)
