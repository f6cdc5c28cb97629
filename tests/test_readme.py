"""Every command the README shows runs as shown, and prints what the README says it prints first."""

from __future__ import annotations

import re
import shlex
import subprocess
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
SKIP = {"redundancy-lab [--host 127.0.0.1] [--port 8080]", "redundancy-lab bench"}
"""Not run here: the dashboard serves until interrupted (the browser tests start it), and ``bench``
takes minutes (it is a benchmark; ``tests/test_cli.py`` runs a short one)."""


def readme_examples() -> list[tuple[str, str]]:
    """(command, the first line it prints) of every ``$ redundancy-lab …`` block of the README."""
    out = []
    for block in re.findall(r"```text\n(.*?)```", README.read_text(), re.S):
        lines = block.splitlines()
        if lines and lines[0].startswith("$ redundancy-lab"):
            out.append((lines[0][2:], lines[1] if len(lines) > 1 else ""))
    return out


EXAMPLES = readme_examples()


def test_the_readme_shows_the_commands() -> None:
    names = {cmd.split()[1] for cmd, _ in EXAMPLES if len(cmd.split()) > 1 and not cmd.split()[1].startswith("[")}
    assert {"reproduce", "solve", "sweep", "catalog", "lift", "continue", "optimize-start", "track", "local"} <= names


@pytest.mark.parametrize(("command", "first_line"), [e for e in EXAMPLES if e[0] not in SKIP], ids=lambda v: v[:40])
def test_readme_example_runs_as_shown(command: str, first_line: str) -> None:
    proc = subprocess.run(shlex.split(command), capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout.splitlines()[0].strip() == first_line.strip()
