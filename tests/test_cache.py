"""The compiled kernel's disk cache heals itself (core/_cache.py).

Each case copies this process's warm cache of ``core/_kernel.py`` into a fresh
``NUMBA_CACHE_DIR``, damages the entry of ``arm_terms`` (the cheapest entry point to
recompile, ~1 s) and runs a subprocess that imports the real kernel and calls it. The
first run must give the right answer with one note naming ``arm_terms``; a second
run must load the rebuilt entry from disk with no note.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
import random
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numba
import pytest
from numba.core.caching import _CacheLocator

import redundancy_lab
from redundancy_lab.core import Arm, _cache, _kernel, cache_notes

pytestmark = pytest.mark.slow

PROBE = """
import json, math
from redundancy_lab.core import Arm, cache_notes, _kernel
theta = [0.1, 0.2, 0.3]
lengths = (3.0, 2.5, 2.0)
tip = Arm.create(lengths).tip(theta).tolist()
phi = [sum(theta[: k + 1]) for k in range(3)]
expected = [sum(l * math.cos(p) for l, p in zip(lengths, phi)), sum(l * math.sin(p) for l, p in zip(lengths, phi))]
stats = _kernel.arm_terms.stats
print(json.dumps({
    "kernel": _kernel.__file__,
    "tip": tip,
    "expected": expected,
    "hits": sum(stats.cache_hits.values()),
    "misses": sum(stats.cache_misses.values()),
    "notes": list(cache_notes()),
}))
"""

UNREADABLE = "compiled cache of _kernel.arm_terms was unreadable"


def run_probe(env: dict[str, str], *, prelude: str = "", cwd: Path | None = None) -> tuple[dict, str]:
    """Run PROBE in a fresh interpreter; its JSON line and its stderr."""
    proc = subprocess.run(
        [sys.executable, "-c", prelude + PROBE], env=env, cwd=cwd, capture_output=True, text=True, timeout=280, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr


def probe_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(extra)
    return env


def assert_right_answer(out: dict) -> None:
    assert out["tip"] == pytest.approx(out["expected"], abs=1e-12)


@pytest.fixture(scope="module")
def warm_kernel_cache() -> Path:
    """The directory of this process's kernel cache, with arm_terms compiled or loaded."""
    Arm.create((3.0, 2.5, 2.0)).tip([0.1, 0.2, 0.3])
    path = _kernel.arm_terms.stats.cache_path
    assert path is not None, f"this test process has no disk cache: {cache_notes()}"
    assert list(Path(path).glob("_kernel.arm_terms-*.nbi")), f"no cache of arm_terms in {path}"
    return Path(path)


@pytest.fixture
def cache_copy(tmp_path: Path, warm_kernel_cache: Path) -> tuple[Path, Path]:
    """(NUMBA_CACHE_DIR, the kernel's folder in it) holding a copy of the warm kernel cache."""
    root = tmp_path / "numba-cache"
    folder = root / _CacheLocator.get_suitable_cache_subpath(_kernel.__file__)
    folder.mkdir(parents=True)
    for f in warm_kernel_cache.glob("_kernel.*.nb[ic]"):
        shutil.copy2(f, folder / f.name)
    return root, folder


def _entry() -> str:
    """File-name stem of arm_terms' cache entry: numba names it by the function's first line, so
    a working tree that has seen older versions of core/_kernel.py holds stale entries beside it."""
    return f"_kernel.arm_terms-{_kernel.arm_terms.py_func.__code__.co_firstlineno}."


def _index(folder: Path) -> Path:
    (index,) = folder.glob(f"{_entry()}*nbi")
    return index


def _data(folder: Path) -> list[Path]:
    files = sorted(folder.glob(f"{_entry()}*nbc"))
    assert files
    return files


def _checked(payload: bytes) -> bytes:
    """A data file in core/_cache's format whose digest matches ``payload``."""
    return _cache._MAGIC + hashlib.sha256(payload).digest() + payload


def _rewrite(paths: list[Path], change: Callable[[bytes], bytes]) -> None:
    for p in paths:
        p.write_bytes(change(p.read_bytes()))


def _flip_middle(raw: bytes) -> bytes:
    """16 bytes inside the object code set to 0xff: numba's own cache loads this and dies of SIGILL."""
    mid = len(raw) // 3
    return raw[:mid] + b"\xff" * 16 + raw[mid + 16 :]


def _foreign_version_index(raw: bytes) -> bytes:
    f = io.BytesIO(raw)
    pickle.load(f)  # numba's version header
    return pickle.dumps("0.1.0", protocol=-1) + f.read()


def _as_directory(path: Path) -> None:
    path.unlink()
    path.mkdir()
    (path / "junk").write_text("x")


RNG = random.Random(8)
CORRUPTIONS: dict[str, Callable[[Path], None]] = {
    "index truncated": lambda d: _rewrite([_index(d)], lambda raw: raw[:20]),
    "index empty": lambda d: _rewrite([_index(d)], lambda raw: b""),
    "index random bytes": lambda d: _rewrite([_index(d)], lambda raw: RNG.randbytes(len(raw))),
    "index a pickle of the wrong thing": lambda d: _rewrite(
        [_index(d)], lambda raw: pickle.dumps(numba.__version__) + pickle.dumps(["not", "an", "index"])
    ),
    "index a directory": lambda d: _as_directory(_index(d)),
    "data truncated": lambda d: _rewrite(_data(d), lambda raw: raw[: len(raw) // 2]),
    "data empty": lambda d: _rewrite(_data(d), lambda raw: b""),
    "data random bytes": lambda d: _rewrite(_data(d), lambda raw: RNG.randbytes(len(raw))),
    "data bytes flipped in the object code": lambda d: _rewrite(_data(d), _flip_middle),
    "data in plain numba format": lambda d: _rewrite(_data(d), lambda raw: raw[len(_cache._MAGIC) + 32 :]),
    "data a pickle of the wrong thing": lambda d: _rewrite(_data(d), lambda raw: _checked(pickle.dumps({"a": 1}))),
    "data a pickle from foreign code": lambda d: _rewrite(_data(d), lambda raw: _checked(b"cnumba.no_such_module\nThing\n.")),
    "data a directory": lambda d: [_as_directory(p) for p in _data(d)],
}


@pytest.mark.parametrize("how", list(CORRUPTIONS))
def test_a_corrupt_entry_is_discarded_and_rebuilt_once(cache_copy, how) -> None:
    root, folder = cache_copy
    CORRUPTIONS[how](folder)
    env = probe_env(NUMBA_CACHE_DIR=str(root))

    out, stderr = run_probe(env)
    assert_right_answer(out)
    assert out["kernel"] == _kernel.__file__  # the real kernel module, not a stand-in
    assert out["hits"] == 0 and out["misses"] == 1
    assert len(out["notes"]) == 1, out["notes"]
    assert out["notes"][0].startswith(UNREADABLE) and out["notes"][0].endswith("discarded, compiling afresh")
    assert "\n" not in out["notes"][0]
    assert stderr.count(UNREADABLE) == 1  # the same one line, on stderr

    again, stderr = run_probe(env)
    assert_right_answer(again)
    assert again["hits"] == 1 and again["misses"] == 0, "the rebuilt entry was not saved"
    assert again["notes"] == [] and UNREADABLE not in stderr


def test_an_index_of_another_numba_version_is_noted_and_replaced(cache_copy) -> None:
    root, folder = cache_copy
    _rewrite([_index(folder)], _foreign_version_index)
    env = probe_env(NUMBA_CACHE_DIR=str(root))
    out, _ = run_probe(env)
    assert_right_answer(out)
    assert out["misses"] == 1
    assert out["notes"] == [
        f"compiled cache in {folder} was written by numba '0.1.0', this is numba {numba.__version__}: rebuilding it"
    ]
    again, _ = run_probe(env)
    assert again["hits"] == 1 and again["misses"] == 0 and again["notes"] == []


def test_a_cache_folder_that_vanishes_after_import_costs_only_the_save(cache_copy) -> None:
    """The folder is replaced by a regular file between import and first call: nothing can be loaded or saved."""
    root, folder = cache_copy
    prelude = (
        "import shutil, pathlib, redundancy_lab.core\n"
        f"shutil.rmtree({str(folder)!r}); pathlib.Path({str(folder)!r}).write_text('not a folder')\n"
    )
    out, stderr = run_probe(probe_env(NUMBA_CACHE_DIR=str(root)), prelude=prelude)
    assert_right_answer(out)
    assert out["misses"] == 1
    # arm_terms and each kernel function it calls (compiled with it): one of each note
    mine = [n.split(" (")[0] for n in out["notes"] if "_kernel.arm_terms " in n]
    assert mine == [UNREADABLE, f"could not save the compiled _kernel.arm_terms to {folder}"]
    assert all(n.endswith(("discarded, compiling afresh", "kept in memory only")) for n in out["notes"])
    assert "Traceback" not in stderr


def test_no_writable_cache_location_compiles_in_memory(tmp_path: Path) -> None:
    """NUMBA_CACHE_DIR and the user cache dir under a regular file, ``__pycache__`` a regular file.

    (Running as root, chmod would not stop writes.) Without core/_cache.py, importing the
    kernel raised numba's "cannot cache function 'forward': no locator available".
    """
    package = tmp_path / "site" / "redundancy_lab"
    (package / "core").mkdir(parents=True)
    shutil.copy2(Path(redundancy_lab.__file__), package / "__init__.py")
    for f in Path(_kernel.__file__).parent.glob("*.py"):
        shutil.copy2(f, package / "core" / f.name)
    (package / "core" / "__pycache__").write_text("not a folder")
    blocker = tmp_path / "blocker"
    blocker.write_text("a regular file")
    env = probe_env(
        NUMBA_CACHE_DIR=str(blocker / "numba"),
        XDG_CACHE_HOME=str(blocker / "xdg"),
        PYTHONPATH=str(tmp_path / "site"),
    )

    out, stderr = run_probe(env, cwd=tmp_path)  # not the repository root, whose redundancy_lab/ would win
    assert Path(out["kernel"]) == package / "core" / "_kernel.py"
    assert_right_answer(out)
    assert out["hits"] == 0 and out["misses"] == 1
    assert len(out["notes"]) == 1 and out["notes"][0].startswith("no writable cache location for the compiled kernel")
    assert out["notes"][0].endswith("compiling in memory, so every process compiles it afresh")
    assert stderr.count("no writable cache location") == 1
    assert sorted(p.name for p in package.rglob("*")) == sorted(
        ["core", "__init__.py", "__pycache__", *(f.name for f in Path(_kernel.__file__).parent.glob("*.py"))]
    )


def test_a_healthy_cache_leaves_no_note(warm_kernel_cache) -> None:
    assert not [n for n in cache_notes() if "arm_terms" in n]
