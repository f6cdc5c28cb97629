"""The wheel installs one import package, redundancy_lab, and both entry points work."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(out), str(ROOT)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (path,) = out.glob("redundancy_lab-*.whl")
    return path


def test_wheel_has_one_top_level_package(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith((".dist-info", ".data"))}
    assert top == {"redundancy_lab"}
    for module in (
        "redundancy_lab/__init__.py",
        "redundancy_lab/__main__.py",
        "redundancy_lab/core/__init__.py",
        "redundancy_lab/core/_kernel.py",
        "redundancy_lab/app/cli.py",
        "redundancy_lab/app/dashboard/__init__.py",
    ):
        assert module in names, module
    top_level = next(n for n in names if n.endswith(".dist-info/top_level.txt"))
    assert zipfile.ZipFile(wheel).read(top_level).decode().split() == ["redundancy_lab"]


def test_wheel_holds_the_bundled_atlas_as_valid_json(wheel: Path) -> None:
    """The dashboard's Atlas tab reads the bundled atlas from package data, without pyarrow."""
    import json

    from redundancy_lab.app._atlas_json import atlas_from_json

    name = "redundancy_lab/app/data/atlas_task1.json"
    assert name in zipfile.ZipFile(wheel).namelist()
    data, _ = atlas_from_json(json.loads(zipfile.ZipFile(wheel).read(name)), where=name)
    assert len(data) == 30 and data.status.count("reachable") > 0


def test_wheel_declares_the_console_script(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    entry = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry).decode()
    assert "redundancy-lab = redundancy_lab.app.cli:main" in text


@pytest.mark.parametrize("command", [["redundancy-lab"], [sys.executable, "-m", "redundancy_lab"]], ids=["script", "module"])
def test_entry_points_run(command: list[str]) -> None:
    proc = subprocess.run([*command, "solve", "--json"], capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr
    assert '"mu_f"' in proc.stdout
