"""The dashboard's render rate limit (app.dashboard._throttle): one call per interval, the last always, idle honestly."""

from __future__ import annotations

import threading
import time

import pytest

from redundancy_lab.app.dashboard._throttle import Throttle


def _wait(condition, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return False


def test_a_burst_runs_the_first_at_once_and_the_last_once_after_the_interval() -> None:
    throttle = Throttle()
    calls: list[int] = []
    for i in range(10):
        throttle("part", 0.1, lambda i=i: calls.append(i))
    assert calls == [0]  # the first at once
    assert _wait(throttle.idle)
    assert calls == [0, 9]  # the burst merged into one trailing call, the newest


def test_not_idle_while_a_trailing_call_runs() -> None:
    # a test or benchmark that waits for idle() must not see it while a trailing render is still drawing
    throttle = Throttle()
    started, release = threading.Event(), threading.Event()

    def slow() -> None:
        started.set()
        release.wait(5.0)

    throttle("part", 0.05, lambda: None)
    throttle("part", 0.05, slow)
    assert started.wait(5.0)
    assert not throttle.idle()  # its timer is gone, but the call is still running
    release.set()
    assert _wait(throttle.idle)


def test_not_idle_while_an_immediate_call_runs() -> None:
    throttle = Throttle()
    seen: list[bool] = []
    throttle("part", 0.05, lambda: seen.append(throttle.idle()))
    assert seen == [False] and throttle.idle()


def test_a_call_that_raises_still_ends_its_run() -> None:
    # an Exception is printed and the part stays throttled; a BaseException (KeyboardInterrupt in an
    # immediate call) propagates, and neither leaves the call counted as running
    throttle = Throttle()

    def broken() -> None:
        raise ValueError("render failed")

    throttle("part", 0.05, broken)
    assert throttle.idle()

    def interrupted() -> None:
        raise KeyboardInterrupt

    time.sleep(0.06)
    with pytest.raises(KeyboardInterrupt):
        throttle("other", 0.05, interrupted)
    assert throttle.idle()
