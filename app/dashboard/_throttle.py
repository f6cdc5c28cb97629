"""Rate limits for what a tab sends to its browser: at most one render per interval, the last always."""

from __future__ import annotations

import math
import threading
import time
import traceback
from collections.abc import Callable


class Throttle:
    """Runs each keyed action at most once per interval; a suppressed one runs at the interval's end.

    The first request after a quiet spell runs at once (no added latency); requests
    that follow within ``interval`` are merged into one trailing call, which
    renders whatever is newest when it runs. So a burst of results costs the
    browser a bounded number of redraws, and the final state is always shown.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._last: dict[str, float] = {}
        self._pending: dict[str, Callable[[], bool | None]] = {}
        self._timers: dict[str, threading.Timer] = {}
        self._running = 0
        self._closed = False

    def __call__(self, key: str, interval: float, action: Callable[[], bool | None]) -> None:
        """Run ``action`` now, or once ``interval`` has passed since the last send of ``key``.

        ``action`` returns False when it had nothing to send; that does not count as a
        send (the next request may run at once).
        """
        with self._lock:
            if self._closed:
                return
            now = time.monotonic()
            wait = self._last.get(key, -math.inf) + interval - now
            if wait <= 0.0 and key not in self._timers:
                run_now = True
                self._running += 1
            else:
                self._pending[key] = action
                if key not in self._timers:
                    timer = threading.Timer(max(wait, 0.0), self._fire, (key,))
                    timer.daemon = True
                    self._timers[key] = timer
                    timer.start()
                run_now = False
        if run_now:
            self._run(key, action)

    def _fire(self, key: str) -> None:
        with self._lock:
            self._timers.pop(key, None)
            action = self._pending.pop(key, None)
            if self._closed or action is None:
                return
            self._running += 1  # counted before the timer is gone from view: idle() stays False throughout
        self._run(key, action)

    def _run(self, key: str, action: Callable[[], bool | None]) -> None:
        start = time.monotonic()
        sent: bool | None = True
        try:
            sent = action()
        except Exception as exc:  # a render must never kill a timer thread silently
            traceback.print_exception(exc)
        finally:  # even on a BaseException: a call left counted as running would keep idle() False for ever
            with self._lock:
                self._running -= 1
                if sent is not False:
                    self._last[key] = start

    def idle(self) -> bool:
        """Whether no trailing call is waiting and none is running."""
        with self._lock:
            return not self._timers and not self._running

    def close(self) -> None:
        """Drop waiting calls."""
        with self._lock:
            self._closed = True
            for timer in self._timers.values():
                timer.cancel()
            self._timers.clear()
            self._pending.clear()
