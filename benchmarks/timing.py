"""Timing helper shared by the benchmark scripts (run them as ``python benchmarks/NAME.py``)."""

from __future__ import annotations

import statistics
import time


def timed_median(function, repeat: int) -> tuple[float, object]:
    """Median wall time of ``repeat`` calls of ``function`` (s) and its last return value."""
    samples = []
    value = None
    for _ in range(repeat):
        start = time.perf_counter()
        value = function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples), value


def median_seconds(function, repeat: int) -> float:
    """Median wall time of ``repeat`` calls of ``function``, in s."""
    return timed_median(function, repeat)[0]
