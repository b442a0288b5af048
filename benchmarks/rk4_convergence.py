"""Convergence of fixed-step RK4 to the adaptive solution (model.md section
7): launch-velocity error against the adaptive engine at rtol 1e-13 (own
error ~1e-11 m/s), and the observed order (least-squares slope of log error
vs log dt, and the local slope between successive steps).

Two launchers: the reference launcher with a 2 L dead volume (its fast
cylinder time constant stays above RK4's stability limit for dt <= 4e-4 s,
so the asymptotic regime is wide) -- the case the test suite checks -- and
the reference launcher itself, whose RK4 errors reach round-off (~1e-10 m/s)
soon after the stability limit (dt ~ 1.2e-4 s).

    python benchmarks/rk4_convergence.py
"""

import math

import numpy as np
from _common import reference_launcher

from uavlaunch import simulate


def study(name, launcher, dts):
    ref = simulate(launcher.replace_many({"solver.rtol": 1e-13, "solver.atol": 1e-13})).summary
    print(f"{name}: reference rodas4 rtol 1e-13, {ref.steps} steps, "
          f"v = {ref.launch_velocity:.12f} m/s")
    print(f"{'dt [s]':>10} {'steps':>7} {'|dv| [m/s]':>11} {'local order':>12}")
    errors, prev = [], None
    for dt in dts:
        s = simulate(launcher.replace_many({"solver.method": "rk4", "solver.dt": dt})).summary
        err = abs(s.launch_velocity - ref.launch_velocity)
        local = math.log(prev / err) / math.log(2.0) if prev else float("nan")
        print(f"{dt:10.3g} {s.steps:7d} {err:11.3e} {local:12.2f}")
        errors.append(err)
        prev = err
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    print(f"  least-squares order over dt = {dts[0]:g} .. {dts[-1]:g} s: {slope:.2f}\n")


def main():
    base = reference_launcher()
    study("reference launcher, 2 L dead volume", base.replace("cylinder.dead_volume", 2e-3),
          [4e-4, 2e-4, 1e-4])
    study("reference launcher", base, [1e-4, 5e-5, 2.5e-5])


if __name__ == "__main__":
    main()
