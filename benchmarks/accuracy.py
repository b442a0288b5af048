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

    python benchmarks/accuracy.py            # the full set: 1,500 designs (about 1 minute)
    python benchmarks/accuracy.py 2000 1000  # more: 2,000 + 1,000 large ISO 6358 valves

It ends with the tolerances solver.accuracy maps to, and checks that each
promised accuracy holds on this set.
"""

import sys
import time

import numpy as np
import pandas as pd
from design_set import FULL, design_set, separation_causes

from uavlaunch.config.accuracy import ACCURACY_LEVELS, ATOL_RATIO, fast_tolerances, tolerances
from uavlaunch.engine.batch import simulate_designs

FAST_RTOLS = (1e-9, 3e-9, 1e-8, 3e-8, 1e-7, 3e-7, 1e-6, 2e-6, 3e-6)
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


def run_level(designs, method, accuracy):
    """One simulate_designs frame at a named accuracy (no tolerance given by
    hand: the fast pass and the accuracy's own rtol, as a user gets them)."""
    frames = []
    for law, (base, changes) in designs.items():
        b = base.replace_many({"solver.method": method, "solver.accuracy": accuracy})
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


def kernel(designs, method, rtol, atol):
    """(status, acc, parameter rows) of the batch kernel over the design set
    (what the fast pass decides on), the valve laws one after the other."""
    from uavlaunch.engine.batch import run_batch
    from uavlaunch.engine.methods import METHODS as CODES
    from uavlaunch.engine.methods import audit_limit
    from uavlaunch.physics.packing import pack_values, vary
    from uavlaunch.physics.variant import variant_of

    parts = []
    for base, changes in designs.values():
        values, count = vary(base, changes)
        Pm = pack_values(values, count)
        s = base.solver
        status, _, acc, _, Y1 = run_batch(Pm, CODES[method], rtol, atol, 1e-6, s.t_max,
                                          s.max_steps, audit_limit(s), variant_of(Pm))
        parts.append((status, acc, Pm, Y1))
    return [np.concatenate(x) for x in zip(*parts, strict=True)]


def fast_pass_table(designs):
    """The fast pass (engine/fast_pass.py): per method and rtol, the designs
    whose fast answer stands, their largest error and whether their
    separation cause is the reference's."""
    from uavlaunch.engine.fast_pass import accepted
    from uavlaunch.engine.integrators import ACC_SEP_EVENT, ACC_T_SEP
    from uavlaunch.physics import params as P

    _, r_acc, _, r_Y1 = kernel(designs, "rodas4", 1e-12, 1e-14)
    print(f"{'method':8s} {'rtol':>8s} {'accepted':>8s} {'max error':>10s}  causes")
    for method in METHODS:
        for rtol in FAST_RTOLS:
            status, acc, Pm, Y1 = kernel(designs, method, rtol, rtol * ATOL_RATIO)
            ok = accepted(status, acc, Pm)
            ev = np.abs(Y1[ok, P.S_V] / r_Y1[ok, P.S_V] - 1.0)
            et = np.abs(acc[ok, ACC_T_SEP] / r_acc[ok, ACC_T_SEP] - 1.0)
            same = bool((acc[ok, ACC_SEP_EVENT] == r_acc[ok, ACC_SEP_EVENT]).all())
            worst = float(np.maximum(ev, et).max()) if ok.any() else float("nan")
            print(f"{method:8s} {rtol:8.0e} {int(ok.sum()):8d} {worst:10.2e}  "
                  f"{'same' if same else 'DIFFER'}")
        print()


def main(n=FULL["n"], large=FULL["large"]):
    designs = design_set(n, large=large)
    run(design_set(4), "rodas4", 1e-8)  # compile / load the kernel first
    t0 = time.perf_counter()
    ref = run(designs, "rodas4", 1e-12, 1e-14)
    wall = time.perf_counter() - t0
    print(f"design set: {n + large} designs (benchmarks/design_set.py), seed fixed; "
          f"reference Rodas4 rtol 1e-12 ({wall:.1f} s)")
    print(f"  statuses of the reference: {ref['status'].value_counts()[lambda c: c > 0].to_dict()}")
    print(f"  separation causes: {separation_causes(ref)}")
    print(f"  groups: {ref['valve_law'].value_counts().to_dict()}")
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

    print("fast pass (engine/fast_pass.py): designs whose fast answer stands")
    fast_pass_table(designs)

    print("solver.accuracy -> tolerances, checked on this set:")
    failed = False
    for method in METHODS:
        for name, target in ACCURACY_LEVELS.items():
            rtol, atol = tolerances(method, name)
            ev, et, de, same, steps = errors(run_level(designs, method, name), ref)
            worst = max(ev, et)
            held = worst <= target and same
            failed |= not held
            fast = fast_tolerances(method, name)
            print(f"  {method:8s} accuracy {name!r:10s} (<= {target:.0e}): rtol {rtol:.0e}, "
                  f"fast pass {fast[0] if fast else 'none'} -> "
                  f"max error {worst:.2e}, max |dE/E0| {de:.1e}, {steps:.0f} steps: "
                  f"{'held' if held else 'NOT HELD'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(*(int(a) for a in sys.argv[1:3])))
