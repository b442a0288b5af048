"""Cost of one adaptive launch of the reference launcher: steps, function
evaluations and wall time of the compiled integrator alone and of the full
simulate() (packing, integration, post-processing into a DataFrame), with
fixed-step RK4 at the step that reaches 1e-6 m/s accuracy as the comparison,
measured in the same process.

    python benchmarks/single_launch.py
"""

import time

from _common import reference_launcher

from uavlaunch import simulate
from uavlaunch.integrators import METHOD_DOPRI5, METHOD_RK4, integrate
from uavlaunch.packing import pack


def best_of(fn, repeat=50):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    launcher = reference_launcher()
    t0 = time.perf_counter()
    simulate(launcher)
    print(f"first call in this process (numba cache load or compile): "
          f"{time.perf_counter() - t0:.2f} s")
    p = pack(launcher)
    s = launcher.solver
    t_dp, out = best_of(lambda: integrate(p, METHOD_DOPRI5, s.rtol, s.atol, 1e-6, s.t_max,
                                          s.max_steps, False))
    t_rk, out_rk = best_of(lambda: integrate(p, METHOD_RK4, 0, 0, 6e-5, s.t_max,
                                             s.max_steps, False))
    t_sim, res = best_of(lambda: simulate(launcher), repeat=20)
    print(f"adaptive DOPRI5 (rtol {s.rtol:g}): {out[9]} steps, {out[10]} rejected, "
          f"{out[11]} f-evals, {t_dp * 1e6:.0f} us (integrator), {t_sim * 1e3:.2f} ms "
          f"(full simulate)")
    print(f"RK4 dt 6e-5 s (error ~1e-9 m/s):   {out_rk[9]} steps, {t_rk * 1e6:.0f} us "
          f"(integrator)")
    print(f"ratio RK4 / adaptive integrator time: {t_rk / t_dp:.1f}")
    print(f"launch velocity {res.summary.launch_velocity:.6f} m/s")


if __name__ == "__main__":
    main()
