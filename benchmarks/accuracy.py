"""The accuracy contract, measured (docs/engine.md): the maximum relative
error of the launch velocity and the separation time over the fixed random
design set of benchmarks/design_set.py, against a tight reference, as a
function of rtol (atol = rtol) for the adaptive methods; and the energy-audit
residual |E(end) - E(0)| / E(0) (its maximum over the set) at every
tolerance. atol = rtol x ATOL_RATIO (config/accuracy.py), as solver.accuracy
sets them.

Reference: Rodas4 at rtol = atol = 1e-12; its own error is bounded by
comparing it with DOPRI5 at 1e-12 (an independent method, a different step
sequence), printed first. A design counts only if the reference separates;
every tolerance must give the same status for every design.

    python benchmarks/accuracy.py            # 1,000 designs (about 1 minute)
    python benchmarks/accuracy.py 2000       # more designs

It ends with the tolerances solver.accuracy maps to, and checks that each
promised accuracy holds on this set.
"""

import sys
import time

import numpy as np
import pandas as pd
from design_set import design_set, separation_causes

from uavlaunch.config.accuracy import ACCURACY_LEVELS, ATOL_RATIO, tolerances
from uavlaunch.engine.batch import simulate_designs

RTOLS = (1e-11, 1e-10, 1e-9, 3e-9, 1e-8, 2e-8, 3e-8, 5e-8, 1e-7, 2e-7, 3e-7, 1e-6)
METHODS = ("auto", "rodas4", "dopri5")


def run(designs, method, rtol, atol=None):
    """One simulate_designs frame over the whole design set."""
    frames = []
    for law, (base, changes) in designs.items():
        b = base.replace_many({"solver.method": method, "solver.rtol": rtol,
                               "solver.atol": rtol * ATOL_RATIO if atol is None else atol})
        frame = simulate_designs(b, changes)
        frame["valve_law"] = law
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def errors(frame, ref):
    """(max rel. error of launch velocity, of separation time, max |energy
    residual|, all statuses equal, mean steps) against the reference."""
    ok = ref["status"] == "ok"
    same = bool((frame["status"].astype(str) == ref["status"].astype(str)).all())
    ev = np.abs(frame["launch_velocity"][ok] / ref["launch_velocity"][ok] - 1.0).max()
    et = np.abs(frame["separation_time"][ok] / ref["separation_time"][ok] - 1.0).max()
    de = np.abs(frame["energy_audit_residual"][ok]).max()
    return ev, et, de, same, frame["steps"][ok].mean()


def main(n=1000):
    designs = design_set(n)
    run(design_set(4), "rodas4", 1e-8)  # compile / load the kernel first
    t0 = time.perf_counter()
    ref = run(designs, "rodas4", 1e-12, 1e-14)
    wall = time.perf_counter() - t0
    print(f"design set: {n} designs (benchmarks/design_set.py), seed fixed; reference Rodas4 "
          f"rtol 1e-12 ({wall:.1f} s)")
    print(f"  statuses of the reference: {ref['status'].value_counts()[lambda c: c > 0].to_dict()}")
    print(f"  separation causes: {separation_causes(ref)}")
    print(f"  valve laws: {ref['valve_law'].value_counts().to_dict()}")
    chk = run(designs, "dopri5", 1e-12, 1e-14)
    ev, et, de, same, _ = errors(chk, ref)
    print(f"  reference check, DOPRI5 rtol 1e-12 vs Rodas4 rtol 1e-12: max |dv/v| {ev:.1e}, "
          f"max |dt/t| {et:.1e}, same statuses {same}\n")

    print(f"{'method':8s} {'rtol':>8s} {'max|dv/v|':>10s} {'max|dt/t|':>10s} "
          f"{'max|dE/E0|':>10s} {'steps':>6s}  statuses")
    for method in METHODS:
        for rtol in RTOLS:
            ev, et, de, same, steps = errors(run(designs, method, rtol), ref)
            print(f"{method:8s} {rtol:8.0e} {ev:10.2e} {et:10.2e} {de:10.2e} {steps:6.0f}  "
                  f"{'same' if same else 'DIFFER'}")
        print()

    print("solver.accuracy -> tolerances, checked on this set:")
    failed = False
    for method in METHODS:
        for name, target in ACCURACY_LEVELS.items():
            rtol, atol = tolerances(method, name)
            ev, et, de, same, steps = errors(run(designs, method, rtol, atol), ref)
            worst = max(ev, et)
            held = worst <= target and same
            failed |= not held
            print(f"  {method:8s} accuracy {name!r:10s} (<= {target:.0e}): rtol {rtol:.0e} -> "
                  f"max error {worst:.2e}, max |dE/E0| {de:.1e}, {steps:.0f} steps: "
                  f"{'held' if held else 'NOT HELD'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 1000))
