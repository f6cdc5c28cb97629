"""The phase portrait's obstacle map computed in the background while a disc is dragged (``_discs.prefetch_shading``)."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from redundancy_lab.app.dashboard import _discs
from redundancy_lab.app.dashboard._model import Inputs
from redundancy_lab.core import Arm, CircleTask, obstacle_hits


def _settle(timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while _discs._PREFETCH.thread is not None:
        assert time.monotonic() < deadline, "the prefetch thread did not finish"
        time.sleep(0.01)


def test_a_prefetched_map_is_the_map_and_is_computed_once() -> None:
    _settle()
    inputs = dataclasses.replace(Inputs(), obstacles=((4.37, -1.61, 0.45),))
    misses = _discs._shading.cache_info().misses
    assert _discs.prefetch_shading(inputs) is inputs
    axis, hit = _discs.phase_shading(inputs.lengths, inputs.radius, inputs.center, inputs.obstacles)
    _settle()
    assert _discs._shading.cache_info().misses == misses + 1  # computed by one of them, not both
    arm = Arm.create(list(inputs.lengths), [1.0] * 3)
    t2, t3 = np.meshgrid(axis, axis, indexing="ij")
    expected = obstacle_hits(arm, CircleTask.create(inputs.radius, inputs.center), inputs.obstacles, t2, t3)
    assert np.array_equal(hit, expected) and hit.any()
    _discs.prefetch_shading(inputs)  # cached: nothing more is computed
    _settle()
    assert _discs._shading.cache_info().misses == misses + 1


def test_a_drag_computes_the_newest_map_and_drops_the_ones_overtaken() -> None:
    _settle()
    computed = _discs._PREFETCH.computed
    base = Inputs()
    drags = [dataclasses.replace(base, obstacles=((3.0 + 0.011 * i, -2.2, 0.4),)) for i in range(20)]
    for inputs in drags:  # a drag: 20 positions in quick succession
        _discs.prefetch_shading(inputs)
    _settle()
    done = _discs._PREFETCH.computed - computed
    assert 1 <= done < len(drags)  # the ones overtaken while another was computed are dropped
    hits = _discs._shading.cache_info().hits
    last = drags[-1]
    _discs.phase_shading(last.lengths, last.radius, last.center, last.obstacles)
    assert _discs._shading.cache_info().hits == hits + 1  # the newest is ready when the portrait is drawn


def test_nothing_is_computed_without_discs_or_for_four_links() -> None:
    _settle()
    computed = _discs._PREFETCH.computed
    _discs.prefetch_shading(Inputs())
    _discs.prefetch_shading(dataclasses.replace(Inputs(), lengths=(2.0, 2.0, 1.5, 1.5), obstacles=((1.0, 1.0, 0.3),)))
    assert _discs._PREFETCH.thread is None and _discs._PREFETCH.computed == computed
