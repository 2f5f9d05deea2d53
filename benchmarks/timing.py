"""Timing shared by the benchmark scripts (imported as a sibling module: ``from timing import ...``)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


def best_of(run: Callable[[], Any], repeats: int) -> tuple[Any, float, float]:
    """``(first result, first call's seconds, best of `repeats` later calls' seconds)``.

    ``run()`` must return only once its work is done (``jax.block_until_ready``, a CUDA
    synchronize); the first call compiles and warms up, so it is timed apart.
    """
    t0 = time.perf_counter()
    result = run()
    first_s = time.perf_counter() - t0
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - t0)
    return result, first_s, best
