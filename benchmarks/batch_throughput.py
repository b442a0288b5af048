"""Throughput and memory of the batch path, ``uavlaunch.engine.batch.simulate_designs``,
on random designs of the reference launcher: payload mass uniform in 5..45 kg,
tank gauge pressure in 4..12 bar, valve effective area in 2..8 cm^2 (fixed
seed), at the default method and accuracy (the example's pinned method and
tolerances removed). 10^4 designs on all cores (best of 3) and on one thread (best of 2, for
the parallel speed-up), then 10^5 designs on all cores (one run). Times are
best-of-N (minimum) wall times of the whole call (packing, the compiled
prange kernel, the DataFrame), measured in this process; the machine is
shared and noisy.

Memory: tracemalloc's peak of the allocations during one call (it sees
numpy, pandas and numba's own arrays; the timed runs are made without it,
the memory runs separately with it), and the growth of the process's peak resident set
(resource.getrusage ru_maxrss) over each sweep size; the compiled kernel
keeps no time series, so both should scale with the inputs and outputs only,
i.e. stay flat per design.

    python benchmarks/batch_throughput.py
"""

import resource
import sys
import time
import tracemalloc

import numba
import numpy as np
from _common import default_accuracy_launcher
from _timing import best_of

from uavlaunch.engine.batch import simulate_designs

TARGET = 40_000.0  # launches/s on 2 cores (issue target)
SEED = 20240601


def designs(n, seed=SEED):
    rng = np.random.default_rng(seed)
    return {
        "payload.mass": rng.uniform(5.0, 45.0, n),
        "tank.pressure_gauge": rng.uniform(4e5, 12e5, n),
        "valve.effective_area": rng.uniform(2e-4, 8e-4, n),
    }


def max_rss_mb():
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / 2**20 if sys.platform == "darwin" else rss / 1024  # bytes on macOS, else kB


def traced(fn, repeat=1):
    """(last result, best wall time [s], largest tracemalloc peak [MB]) of
    ``repeat`` calls of fn() with tracemalloc on (reset before each call)."""
    best, peak, out = float("inf"), 0.0, None
    tracemalloc.start()
    try:
        for _ in range(repeat):
            tracemalloc.reset_peak()
            t0 = time.perf_counter()
            out = fn()
            best = min(best, time.perf_counter() - t0)
            peak = max(peak, tracemalloc.get_traced_memory()[1] / 2**20)
    finally:
        tracemalloc.stop()
    return out, best, peak


def main():
    launcher = default_accuracy_launcher()
    threads = numba.get_num_threads()
    simulate_designs(launcher, designs(64))  # load or compile the kernel first
    print(f"numba threads: {threads} (machine: {numba.config.NUMBA_NUM_THREADS} cores); "
          f"times are best-of-N wall times of one simulate_designs call")

    ch4 = designs(10_000)
    rss0 = max_rss_mb()
    t4, df4 = best_of(lambda: simulate_designs(launcher, ch4), 3)
    ok4 = (df4["status"] == "ok").mean()
    print(f"10^4 designs, {threads} threads (best of 3):  {t4:6.2f} s, "
          f"{1e4 / t4:8.0f} launches/s, {ok4:.1%} ok, mean {df4['steps'].mean():.0f} steps")
    rtol, atol = launcher.solver.tolerances()
    one_pass = launcher.replace_many({"solver.rtol": rtol, "solver.atol": atol})
    t4_one, df4_one = best_of(lambda: simulate_designs(one_pass, ch4), 3)
    print(f"10^4 designs, the same tolerances in one pass (rtol {rtol:g} by hand, no fast pass; "
          f"best of 3): {t4_one:6.2f} s, {1e4 / t4_one:8.0f} launches/s, mean "
          f"{df4_one['steps'].mean():.0f} steps; fast pass {t4_one / t4:.2f}x faster")
    _, t4_traced, peak4 = traced(lambda: simulate_designs(launcher, ch4))
    rss4 = max_rss_mb()
    print(f"10^4 designs, {threads} threads, tracemalloc on (1 run): {t4_traced:6.2f} s "
          f"({t4_traced / t4 - 1:+.1%}; memory figures only)")

    numba.set_num_threads(1)
    try:
        t1, _ = best_of(lambda: simulate_designs(launcher, ch4), 2)
    finally:
        numba.set_num_threads(threads)
    print(f"10^4 designs, 1 thread  (best of 2):  {t1:6.2f} s, {1e4 / t1:8.0f} launches/s; "
          f"parallel speed-up {t1 / t4:.2f}x on {threads} threads")

    ch5 = designs(100_000)
    t5, df5 = best_of(lambda: simulate_designs(launcher, ch5), 1)  # one run: ~30 s
    rss5 = max_rss_mb()
    ok5 = (df5["status"] == "ok").mean()
    print(f"10^5 designs, {threads} threads (1 run):  {t5:6.2f} s, {1e5 / t5:8.0f} launches/s, "
          f"{ok5:.1%} ok, mean {df5['steps'].mean():.0f} steps")
    del df5
    df5, _, peak5 = traced(lambda: simulate_designs(launcher, ch5))  # memory only

    print("\nmemory                       10^4 designs   10^5 designs   per 10^4 (10^4 / 10^5)")
    print(f"tracemalloc peak of a call  {peak4:10.1f} MB  {peak5:10.1f} MB   "
          f"{peak4:.1f} / {peak5 / 10:.1f} MB   (numpy, pandas and numba arrays)")
    d4, d5 = rss4 - rss0, rss5 - rss4
    print(f"growth of peak RSS          {d4:10.1f} MB  {d5:10.1f} MB   "
          f"{d4:.1f} / {d5 / 10:.1f} MB   (process peak {rss5:.0f} MB)")
    out_bytes = df5.memory_usage(deep=True).sum() / 1e5
    io_bytes = (49 + 1 + 1 + 11 + 10 + 10) * 8  # parameter row + kernel outputs per design
    print(f"per design: {peak5 * 2**20 / 1e5:.0f} bytes at the tracemalloc peak; the parameter "
          f"row and kernel outputs hold {io_bytes}, the result DataFrame {out_bytes:.0f}; "
          f"no time series is kept")

    print()
    for n, t in ((10_000, t4), (100_000, t5)):
        rate = n / t
        print(f"throughput at {n:>7,d} designs: {rate:6.0f} launches/s on {threads} cores vs "
              f"target >= {TARGET:.0f}: {rate / TARGET:.3f} of it "
              f"({'met' if rate >= TARGET else 'NOT met'}); {threads / rate * 1e6:.0f} us "
              f"per launch per core")


if __name__ == "__main__":
    main()
