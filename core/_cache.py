"""The on-disk cache of the compiled kernel, made to heal itself.

numba's ``cache=True`` trusts its files: a truncated, empty or overwritten index
(``.nbi``) or data file (``.nbc``) raises ``UnpicklingError``/``EOFError`` on every
later run until someone deletes it; a data file with flipped bytes in its object
code loads "fine" and crashes the process (SIGILL) when called; and when no cache
location is writable, decorating the kernel raises "no locator available".

:func:`njit` is ``numba.njit`` with a cache that

* writes every data file with a SHA-256 digest of its payload and checks it on load,
* on any failure to read a function's entry (index or data; corrupt, foreign or
  unreadable) deletes that function's cache files, notes it and lets numba compile
  afresh, which writes a new entry (so the next run loads it again),
* never lets a failed save break a compile (the result stays in memory),
* and, when numba finds no writable cache location at all, compiles in memory.

Each such event leaves one line in :func:`cache_notes` (for the dashboard) and one
warning on the ``redundancy_lab.core`` logger (printed to stderr when nothing
configures logging).
"""

from __future__ import annotations

import glob
import hashlib
import logging
import os
import pickle
import shutil
import threading
from collections.abc import Callable
from typing import Any

import numba
from numba.core import caching

_LOG = logging.getLogger("redundancy_lab.core")
_LOCK = threading.Lock()
_NOTES: list[str] = []

_MAGIC = b"redundancy-lab numba cache v1\n"
"""First bytes of every data file this module writes; then 32 bytes of SHA-256, then the payload."""
_DIGEST = 32
_MAX_REASON = 160
"""Longest exception text quoted in a note [characters]."""


def cache_notes() -> tuple[str, ...]:
    """What happened to the compiled cache in this process, one line each (oldest first).

    Empty when every compiled function was loaded from, or saved to, its disk cache.
    """
    with _LOCK:
        return tuple(_NOTES)


def _note(message: str) -> None:
    """Record ``message`` once (in :func:`cache_notes`) and log it as a warning."""
    with _LOCK:
        if message in _NOTES:
            return
        _NOTES.append(message)
    _LOG.warning("%s", message)


def _reason(exc: BaseException) -> str:
    """``Type: message`` of ``exc`` on one short line."""
    text = str(exc) if isinstance(exc, CorruptEntry) else f"{type(exc).__name__}: {exc}"
    text = " ".join(text.split())
    return text if len(text) <= _MAX_REASON else text[: _MAX_REASON - 1] + "…"


class CorruptEntry(Exception):
    """A cache data file that is not what this module wrote, or whose digest does not match."""


class _CheckedCacheFile(caching.IndexDataCacheFile):
    """numba's index + data files, the data files carrying a digest of their payload."""

    def __init__(self, cache_path: str, filename_base: str, source_stamp: object) -> None:
        super().__init__(cache_path=cache_path, filename_base=filename_base, source_stamp=source_stamp)
        self.filename_base = filename_base

    def entry_paths(self) -> list[str]:
        """The index and every data file of this function (existing ones only)."""
        base = os.path.join(self._cache_path, glob.escape(self.filename_base))
        return sorted({*glob.glob(base + ".nbi"), *glob.glob(base + ".*.nbc")})

    def load(self, key: Any) -> object:
        # As numba's, except that only a missing data file reads as a miss: numba also
        # swallows other OSErrors (a directory or an unreadable file in its place), which
        # would then break the save of the recompiled function.
        data_name = self._load_index().get(key)
        if data_name is None:
            return None
        try:
            return self._load_data(data_name)
        except FileNotFoundError:
            return None

    def _load_index(self) -> dict[Any, str]:
        # As numba's, except that an index of another numba version is noted and its
        # entries discarded (numba would silently ignore it, leaving its data files).
        try:
            with open(self._index_path, "rb") as f:
                version = pickle.load(f)
                data = f.read()
        except FileNotFoundError:
            return {}
        if version != self._version:
            _note(
                f"compiled cache in {self._cache_path} was written by numba {version!r}, "
                f"this is numba {self._version}: rebuilding it"
            )
            discard(self)
            return {}
        stamp, overloads = pickle.loads(data)
        if not isinstance(overloads, dict):
            raise CorruptEntry(f"index holds a {type(overloads).__name__}, not a dict")
        return overloads if stamp == self._source_stamp else {}

    def _save_data(self, name: str, data: object) -> None:
        payload = self._dump(data)
        with self._open_for_write(self._data_path(name)) as f:
            f.write(_MAGIC + hashlib.sha256(payload).digest() + payload)

    def _load_data(self, name: str) -> object:
        with open(self._data_path(name), "rb") as f:
            raw = f.read()
        if not raw.startswith(_MAGIC):
            raise CorruptEntry(f"{name} is not a checked cache file ({len(raw)} bytes)")
        head = len(_MAGIC) + _DIGEST
        payload = raw[head:]
        if len(raw) < head or hashlib.sha256(payload).digest() != raw[len(_MAGIC) : head]:
            raise CorruptEntry(f"{name} does not match its digest ({len(raw)} bytes)")
        return pickle.loads(payload)


def discard(cache_file: _CheckedCacheFile) -> bool:
    """Delete a function's cache files; False if some could not be deleted."""
    ok = True
    for path in cache_file.entry_paths():
        try:
            if os.path.isdir(path) and not os.path.islink(path):
                shutil.rmtree(path)
            else:
                os.unlink(path)
        except FileNotFoundError:
            pass
        except OSError:
            ok = False
    return ok


class _HealingCache(caching.FunctionCache):
    """numba's per-function cache; an entry that fails to load is discarded and rebuilt."""

    def __init__(self, py_func: Callable[..., Any]) -> None:
        super().__init__(py_func)  # RuntimeError "no locator available" if nothing is writable
        self._checked = _CheckedCacheFile(
            cache_path=self._cache_path,
            filename_base=self._impl.filename_base,
            source_stamp=self._impl.locator.get_source_stamp(),
        )
        self._cache_file = self._checked
        self._label = f"{py_func.__module__.rsplit('.', 1)[-1]}.{py_func.__qualname__}"

    def load_overload(self, sig: Any, target_context: Any) -> Any:
        try:
            return super().load_overload(sig, target_context)
        except Exception as exc:  # any unreadable entry: discard it, numba then compiles afresh
            if discard(self._checked):
                _note(f"compiled cache of {self._label} was unreadable ({_reason(exc)}): discarded, compiling afresh")
            else:
                self.disable()
                _note(
                    f"compiled cache of {self._label} was unreadable ({_reason(exc)}) and could not be deleted "
                    f"from {self._cache_path}: compiling it in memory"
                )
            return None

    def save_overload(self, sig: Any, data: Any) -> None:
        try:
            super().save_overload(sig, data)
        except Exception as exc:  # the compiled function is in memory either way
            self.disable()
            discard(self._checked)
            _note(f"could not save the compiled {self._label} to {self._cache_path} ({_reason(exc)}): kept in memory only")


def njit(*, cache: bool = False, **options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(**options)``; with ``cache=True`` the self-healing disk cache.

    When numba finds no writable cache location (``NUMBA_CACHE_DIR``, the module's
    ``__pycache__``, the user cache directory), the function compiles in memory
    instead, with one note.
    """

    def decorate(func: Callable[..., Any]) -> Any:
        dispatcher = numba.njit(cache=False, **options)(func)
        if cache and hasattr(dispatcher, "enable_caching"):  # not a plain function (NUMBA_DISABLE_JIT)
            try:
                healing = _HealingCache(dispatcher.py_func)
            except RuntimeError:  # numba: "cannot cache function …: no locator available"
                where = os.path.join(os.path.dirname(func.__code__.co_filename), "__pycache__")
                _note(
                    f"no writable cache location for the compiled kernel (NUMBA_CACHE_DIR="
                    f"{os.environ.get('NUMBA_CACHE_DIR') or 'unset'}, {where}, the user cache directory): "
                    "compiling in memory, so every process compiles it afresh"
                )
            else:
                dispatcher._cache = healing  # what Dispatcher.enable_caching() does with numba's own class
        return dispatcher

    return decorate
