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


def best_of_interleaved(fns, repeats, rounds):
    """Minimum wall time [s] of each fn in ``fns``, measured in ``rounds``
    rounds that each time every fn ``repeats[k]`` times in turn, so that a
    ratio of two of them is taken over the same stretches of the machine's
    load (a burst of other work slows both, not one)."""
    best = [float("inf")] * len(fns)
    for _ in range(rounds):
        for k, (fn, n) in enumerate(zip(fns, repeats, strict=True)):
            best[k] = min(best[k], best_of(fn, n)[0])
    return best
