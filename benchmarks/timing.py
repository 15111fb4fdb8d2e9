"""The one timing helper of the benchmark scripts."""

from __future__ import annotations

import statistics
import time


def median_time(fn, repeats: int = 5) -> float:
    """Median wall time (s) of ``repeats`` calls of fn, after one warm-up call (which compiles)."""
    return time_stats(fn, repeats)[0]


def time_stats(fn, repeats: int = 5) -> tuple[float, float, float]:
    """(median, min, max) wall time (s) of ``repeats`` calls of fn after one warm-up call: the
    spread shows how much the machine's load moved the median."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), max(times)
