"""Best-of-N wall-clock timing for the benchmark scripts.

The benchmark machines are shared and noisy, so every figure is the minimum
over N repeats (the run least disturbed by other work), never a mean.
"""

import time


def best_of(fn, repeat):
    """(minimum wall time over ``repeat`` calls of fn() [s], the last result)."""
    best = float("inf")
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out
