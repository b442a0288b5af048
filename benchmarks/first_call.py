"""Cost of the first launch in a fresh process: numba compiling the engine
(cold, empty cache) against loading it from numba's on-disk cache (warm).

Two fresh subprocesses each import uavlaunch and call simulate() once on the
reference launcher, with NUMBA_CACHE_DIR pointing at the same new, empty
temporary directory: the first compiles and fills the cache, the second
reuses it. Each is run once (a cold compile can only happen once per cache).

    python benchmarks/first_call.py
"""

import json
import os
import subprocess
import sys
import tempfile
import time

from _common import PL40

CHILD = """
import json, time
t0 = time.perf_counter()
from uavlaunch import load_config, simulate
t1 = time.perf_counter()
launcher = load_config({path!r})
t2 = time.perf_counter()
v = simulate(launcher).summary.launch_velocity
t3 = time.perf_counter()
v2 = simulate(launcher).summary.launch_velocity
t4 = time.perf_counter()
print(json.dumps({{"import": t1 - t0, "config": t2 - t1, "first": t3 - t2, "second": t4 - t3,
                  "v": v, "same": v == v2}}))
"""


def child(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", CHILD.format(path=str(PL40))], env=env,
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"child failed:\n{proc.stderr}")
    wall = time.perf_counter() - t0
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["wall"] = wall
    return out


def main():
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache_dir:
        cold = child(cache_dir)
        n_files = sum(len(files) for _, _, files in os.walk(cache_dir))
        warm = child(cache_dir)
    print(f"NUMBA_CACHE_DIR = a new empty temp dir; {n_files} cache files written by the cold run")
    print(f"{'':28s} {'cold (compile)':>15} {'warm (cache)':>13} {'ratio':>7}")
    for key, name in (("import", "import uavlaunch"), ("first", "first simulate()"),
                      ("second", "second simulate()"), ("wall", "whole subprocess")):
        c, w = cold[key], warm[key]
        unit, f = ("ms", 1e3) if key == "second" else ("s", 1.0)
        print(f"{name:28s} {c * f:12.3f} {unit:2s} {w * f:10.3f} {unit:2s} {c / w:7.1f}")
    print(f"launch velocity {cold['v']:.9f} (cold) / {warm['v']:.9f} (warm) m/s")
    print("(one run each: a compile from an empty cache can be measured only once per cache)")


if __name__ == "__main__":
    main()
