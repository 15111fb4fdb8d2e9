"""The one timing helper of the benchmark scripts."""

from __future__ import annotations

import statistics
import time


def median_time(fn, repeats: int = 5) -> float:
    """Median wall time (s) of ``repeats`` calls of fn, after one warm-up call (which compiles)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)
