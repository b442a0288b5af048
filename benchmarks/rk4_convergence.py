"""Convergence of fixed-step RK4 to the adaptive solution on the reference
launcher (model.md section 7): launch velocity and final tank pressure
errors against adaptive Dormand-Prince at rtol 1e-13, and the observed order
(slope of log error vs log dt between successive steps).

    python benchmarks/rk4_convergence.py
"""

import math

from _common import reference_launcher

from uavlaunch import simulate


def main():
    base = reference_launcher()
    ref = simulate(base.replace_many({"solver.rtol": 1e-13, "solver.atol": 1e-13})).summary
    print(f"reference: adaptive DOPRI5 rtol 1e-13, {ref.steps} steps, "
          f"v = {ref.launch_velocity:.12f} m/s")
    print(f"{'dt [s]':>9} {'steps':>7} {'|dv| [m/s]':>11} {'order':>6} "
          f"{'|dP_t| [Pa]':>11} {'order':>6}")
    prev = None
    for dt in (1e-4, 8e-5, 6.4e-5, 5.12e-5, 4.096e-5):
        s = simulate(base.replace_many({"solver.method": "rk4", "solver.dt": dt})).summary
        ev = abs(s.launch_velocity - ref.launch_velocity)
        ep = abs(s.tank_pressure_final - ref.tank_pressure_final)
        if prev is None:
            ov = op = float("nan")
        else:
            ov = math.log(prev[1] / ev) / math.log(prev[0] / dt)
            op = math.log(prev[2] / ep) / math.log(prev[0] / dt)
        print(f"{dt:9.3g} {s.steps:7d} {ev:11.3e} {ov:6.2f} {ep:11.3e} {op:6.2f}")
        prev = (dt, ev, ep)
    print("Errors below ~1e-10 m/s reach the reference's own error and round-off;")
    print("for dt above ~1.2e-4 s RK4 is near its stability limit in the cylinder's")
    print("laminar-tail phase (time constant ~55 us), where the order is not yet visible.")


if __name__ == "__main__":
    main()
