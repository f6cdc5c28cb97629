"""Playback of a solution's motion: one thread per tab, ticking only while playing."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

FPS = 30.0
"""Pose updates per second while playing."""


def pose_at(t: FloatArray, theta: FloatArray, when: float) -> FloatArray:
    """θ at task time ``when`` (wrapped into the period) by linear interpolation, shape (n,)."""
    t0, t1 = float(t[0]), float(t[-1])
    u = t0 + (when - t0) % (t1 - t0)
    return np.array([np.interp(u, t, theta[:, j]) for j in range(theta.shape[1])])


class Playback:
    """Advances task time t ∈ [0, 1) and calls ``show(t)`` at :data:`FPS` while playing.

    Args:
        show: Draws the pose at task time t (called in the playback thread).
        name: Thread name.
    """

    def __init__(self, show: Callable[[float], None], *, name: str = "playback") -> None:
        self._show = show
        self._cond = threading.Condition()
        self._playing = False
        self._closed = False
        self._t = 0.0
        self.speed = 0.25
        """Task periods per second of wall time."""
        self.frames = 0
        """Frames shown so far (for the benchmark)."""
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    @property
    def playing(self) -> bool:
        """Whether playback runs."""
        return self._playing

    @property
    def time(self) -> float:
        """Current task time t ∈ [0, 1)."""
        return self._t

    def play(self) -> None:
        """Start (or continue) playing."""
        with self._cond:
            self._playing = True
            self._cond.notify_all()

    def pause(self) -> None:
        """Stop at the current time."""
        with self._cond:
            self._playing = False

    def seek(self, t: float) -> None:
        """Jump to task time ``t`` (shown at once when paused)."""
        with self._cond:
            self._t = float(t) % 1.0
            playing = self._playing
        if not playing:
            self._show(self._t)

    def close(self) -> None:
        """End the thread."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(1.0)

    def _run(self) -> None:
        last = time.monotonic()
        while True:
            with self._cond:
                while not self._playing and not self._closed:
                    self._cond.wait()
                    last = time.monotonic()
                if self._closed:
                    return
                now = time.monotonic()
                self._t = (self._t + (now - last) * self.speed) % 1.0
                last = now
                t = self._t
            try:
                self._show(t)
                self.frames += 1
            except Exception:  # a closed client must not kill the thread loudly
                if self._closed:
                    return
            time.sleep(max(0.0, 1.0 / FPS - (time.monotonic() - now)))
