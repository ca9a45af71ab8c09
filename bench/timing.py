"""The one timing helper of the benchmarks: the best wall time of repeated calls."""

import time

__all__ = ["best_time"]


def best_time(fun, repeat=5):
    """Best wall time (s) of ``repeat`` calls of ``fun()``: the least disturbed by a noisy machine."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fun()
        times.append(time.perf_counter() - start)
    return min(times)
