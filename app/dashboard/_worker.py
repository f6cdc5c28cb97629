"""A background thread per session in which the newest request of each kind wins.

GUI callbacks only :meth:`Worker.submit` a request and return at once. The worker
thread hands its handler a :class:`Batch` of the latest request of every kind that
arrived since the last batch, so a burst of slider events computes only the last
values. Long work polls :meth:`Worker.superseded` (e.g. as a sweep's
``should_stop``) and is abandoned at its next chunk boundary once a newer request of
a kind it depends on is waiting. Requests the handler did not get to are kept for
the next batch unless a newer one of the same kind replaced them.
"""

from __future__ import annotations

import dataclasses
import threading
import time
import traceback
from collections.abc import Callable, Iterable
from typing import Any


@dataclasses.dataclass
class Batch:
    """The requests one handler call works on: at most one per kind, the newest."""

    requests: dict[str, Any]
    """Kind → payload of the newest request of that kind."""
    taken: set[str] = dataclasses.field(default_factory=set)
    """Kinds the handler has consumed (the rest are kept for the next batch)."""

    def __contains__(self, kind: str) -> bool:
        return kind in self.requests and kind not in self.taken

    def take(self, kind: str) -> Any:
        """The payload of ``kind``, marked as consumed (``KeyError`` if absent)."""
        if kind not in self:
            raise KeyError(kind)
        self.taken.add(kind)
        return self.requests[kind]

    def drop(self, kind: str) -> None:
        """Consume ``kind`` without using it (if present)."""
        if kind in self.requests:
            self.taken.add(kind)

    @property
    def kinds(self) -> list[str]:
        """Kinds not consumed yet, in submission order."""
        return [k for k in self.requests if k not in self.taken]


Handler = Callable[[Batch], None]


class Worker:
    """One daemon thread that runs ``handler`` on the newest requests.

    Args:
        handler: Called in the worker thread with each :class:`Batch`. Exceptions
            are caught and passed to ``on_error`` so the thread keeps serving.
        name: Thread name (shows in tracebacks and ``threading.enumerate()``).
        on_error: Called with the exception of a failed handler call; by default
            the traceback is printed.
    """

    def __init__(
        self, handler: Handler, *, name: str = "dashboard-worker", on_error: Callable[[BaseException], None] | None = None
    ) -> None:
        self._handler = handler
        self._on_error = on_error
        self._cond = threading.Condition()
        self._pending: dict[str, Any] = {}
        self._serial = 0
        self._done_serial = 0
        self._busy = False
        self._closed = False
        self._batches = 0
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, kind: str, payload: Any = None) -> None:
        """Queue ``payload`` as the newest request of ``kind`` (never blocks)."""
        with self._cond:
            if self._closed:
                return
            self._pending.pop(kind, None)  # re-insert: keeps submission order
            self._pending[kind] = payload
            self._serial += 1
            self._cond.notify_all()

    def superseded(self, *kinds: str) -> bool:
        """Whether a newer request of any of ``kinds`` waits, or the worker is closing.

        Without ``kinds``, any waiting request counts.
        """
        with self._cond:
            if self._closed:
                return True
            if not kinds:
                return bool(self._pending)
            return any(k in self._pending for k in kinds)

    def stopper(self, *kinds: str) -> Callable[[], bool]:
        """A ``should_stop`` callable for core's sweeps and searches."""
        return lambda: self.superseded(*kinds)

    @property
    def busy(self) -> bool:
        """Whether the handler is running or requests are waiting."""
        with self._cond:
            return self._busy or bool(self._pending)

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closed

    @property
    def batches(self) -> int:
        """How many handler calls have run (for tests and the status line)."""
        return self._batches

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until every request submitted so far has been handled."""
        deadline = time.monotonic() + timeout
        with self._cond:
            target = self._serial
            while (self._done_serial < target or self._busy or self._pending) and not self._closed:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._cond.wait(remaining)
            return not self._closed or self._done_serial >= target

    def close(self, timeout: float = 5.0) -> None:
        """Stop taking requests, drop waiting ones and let running work abandon itself."""
        with self._cond:
            self._closed = True
            self._pending.clear()
            self._cond.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self._pending and not self._closed:
                    self._cond.wait()
                if self._closed:
                    self._busy = False
                    self._cond.notify_all()
                    return
                batch = Batch(dict(self._pending))
                serial = self._serial
                self._pending.clear()
                self._busy = True
            try:
                self._handler(batch)
            except BaseException as exc:  # the thread must survive
                if self._on_error is not None:
                    self._on_error(exc)
                else:
                    traceback.print_exception(exc)
            with self._cond:
                self._requeue(batch.kinds, batch.requests)
                self._batches += 1
                self._busy = False
                if not self._pending:
                    self._done_serial = max(self._done_serial, serial)
                self._cond.notify_all()

    def _requeue(self, kinds: Iterable[str], requests: dict[str, Any]) -> None:
        """Put back what a batch did not consume, unless a newer request replaced it."""
        if self._closed:
            return
        leftovers = {k: requests[k] for k in kinds if k not in self._pending}
        if leftovers:
            self._pending = {**leftovers, **self._pending}
