"""One launch of the reference launcher: the compiled engine (method "auto",
the default: DOPRI5 with a stiffness switch to Rodas4) at the
default accuracy (solver.accuracy = "default": launch velocity and separation
time within 1e-6 of a tight reference, docs/engine.md) against scipy's LSODA
on the same model (benchmarks/lsoda_reference.py) at the largest rtol whose
launch velocity is within 1e-6 too (the same answer accuracy), the core's
fixed-step RK4 at the largest step that is accurate to 1e-6 m/s, and the
core's Rodas4 and DOPRI5 alone, all measured in this process. Times are best-of-N (minimum)
wall times: the machine is shared and noisy.

    python benchmarks/engine_vs_scipy.py
"""

import numpy as np
from _common import reference_launcher
from _timing import best_of, best_of_interleaved
from lsoda_reference import lsoda_launch

from uavlaunch import simulate
from uavlaunch.config.accuracy import fast_tolerances, tolerances
from uavlaunch.engine.fast_pass import solve
from uavlaunch.engine.integrators import (
    METHOD_AUTO,
    METHOD_DOPRI5,
    METHOD_RK4,
    METHOD_RODAS4,
    integrate,
)
from uavlaunch.physics import params as P
from uavlaunch.physics.packing import pack
from uavlaunch.physics.variant import variant_of

TARGET_US = 50.0        # one launch of the compiled engine (issue target)
TARGET_VS_LSODA = 100.0  # at least this many times faster than LSODA (issue target)
LSODA_RTOLS = (1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8)
ANSWER_ACCURACY = 1e-6  # relative, launch velocity
RK4_DTS = (2e-4, 1.5e-4, 1.3e-4, 1.2e-4, 1e-4, 8e-5)
RK4_ACCURACY = 1e-6     # m/s in launch velocity
LSODA_ROUNDS = 15       # interleaved rounds for the ratio to LSODA


def main():
    launcher = reference_launcher()
    simulate(launcher)  # load or compile everything first
    p = pack(launcher)
    s = launcher.solver
    t_max, max_steps = s.t_max, s.max_steps

    paper = variant_of(p)  # the lean compiled path (every option off), as simulate() uses

    def run(method, rtol, atol, h0):
        return integrate(p, method, rtol, atol, h0, t_max, max_steps, False, False, np.inf,
                         paper)

    def v_of(out):
        assert out[8] == 0, f"no separation (status {out[8]})"
        return out[1][-1, P.S_V]

    ref_out = run(METHOD_DOPRI5, 1e-13, 1e-13, 1e-6)
    v_ref = v_of(ref_out)
    v_chk = v_of(run(METHOD_RODAS4, 1e-12, 1e-12, 1e-6))
    print(f"tight reference: DOPRI5 rtol 1e-13, v = {v_ref:.12f} m/s ({ref_out[9]} steps); "
          f"Rodas4 rtol 1e-12 differs by {abs(v_chk - v_ref):.1e} m/s")
    print("all times: best (minimum) wall time of N repeats, this process, this machine\n")

    # (a) the compiled engine at the default accuracy, as simulate() solves it:
    # the fast pass first (engine/fast_pass.py), again at rtol if it does not stand
    rd, ad = tolerances("auto", "default")
    fast = fast_tolerances("auto", "default")
    rest = (1e-6, t_max, max_steps, False, False, np.inf, paper)
    t_eng, (out, _, kept) = best_of(
        lambda: solve(p, METHOD_AUTO, (rd, ad), fast, rest), 200)
    print(f"(a) engine 'auto', accuracy 'default' (rtol {rd:g}, atol {ad:g}; fast pass rtol "
          f"{fast[0]:g}, {'its answer stood' if kept else 'solved again'}; best of 200): "
          f"{t_eng * 1e6:8.1f} us, {out[9]} steps, {out[10]} rejected, {out[11]} f-evals, "
          f"|dv/v| = {abs(v_of(out) / v_ref - 1):.1e}")
    t_one, out1 = best_of(lambda: run(METHOD_AUTO, rd, ad, 1e-6), 200)
    print(f"    without the fast pass (rtol {rd:g} at once; best of 200): {t_one * 1e6:8.1f} us, "
          f"{out1[9]} steps, |dv/v| = {abs(v_of(out1) / v_ref - 1):.1e}")
    rr, ar = tolerances("rodas4", "default")
    t_ro, out_ro = best_of(lambda: run(METHOD_RODAS4, rr, ar, 1e-6), 200)
    print(f"    Rodas4 alone, accuracy 'default' (rtol {rr:g}; best of 200): "
          f"{t_ro * 1e6:8.1f} us, {out_ro[9]} steps, {out_ro[10]} rejected, "
          f"|dv/v| = {abs(v_of(out_ro) / v_ref - 1):.1e}")
    t_eng8, out8 = best_of(lambda: run(METHOD_AUTO, 1e-8, 1e-8, 1e-6), 200)
    print(f"    engine 'auto' rtol = atol = 1e-8 (the examples' pinned tolerances; best of 200): "
          f"{t_eng8 * 1e6:8.1f} us, {out8[9]} steps, |dv/v| = {abs(v_of(out8) / v_ref - 1):.1e}")

    # (b) LSODA on the same model, at the same answer accuracy
    rtol_ls = None
    for rtol in LSODA_RTOLS:
        r = lsoda_launch(launcher, rtol, rtol)
        err = abs(r["launch_velocity"] / v_ref - 1)
        print(f"    LSODA rtol {rtol:7.0e}: |dv/v| = {err:.1e}")
        if err <= ANSWER_ACCURACY:
            rtol_ls = rtol
            break
    t_ls, r = best_of(lambda: lsoda_launch(launcher, rtol_ls, rtol_ls), 5)
    print(f"(b) scipy LSODA rtol {rtol_ls:g} (largest with |dv/v| <= {ANSWER_ACCURACY:g}; best "
          f"of 5): {t_ls * 1e6:8.0f} us, {r['steps']} steps, {r['rhs_calls']} RHS calls "
          f"(+{r['event_calls']} event evaluations), "
          f"|dv/v| = {abs(r['launch_velocity'] / v_ref - 1):.1e}")

    # (c) fixed-step RK4: the largest step of the scan accurate to 1e-6 m/s
    print(f"(c) RK4 step scan (|dv| <= {RK4_ACCURACY:g} m/s wanted):")
    dt_ok = None
    for dt in RK4_DTS:
        o = run(METHOD_RK4, 0.0, 0.0, dt)
        if o[8] != 0:
            print(f"      dt {dt:8.2e} s: failed (status {o[8]})")
            continue
        dv = abs(v_of(o) - v_ref)
        ok = dv <= RK4_ACCURACY
        print(f"      dt {dt:8.2e} s: {o[9]:5d} steps, {o[11]:6d} f-evals, |dv| = {dv:.2e} m/s"
              f"{'  ok' if ok else ''}")
        if ok and dt_ok is None:
            dt_ok = dt
    t_rk, out_rk = best_of(lambda: run(METHOD_RK4, 0.0, 0.0, dt_ok), 20)
    print(f"    RK4 dt {dt_ok:g} s (best of 20):          {t_rk * 1e6:8.1f} us, {out_rk[9]} steps, "
          f"{out_rk[11]} f-evals")

    # (d) DOPRI5 for reference
    rp, ap = tolerances("dopri5", "default")
    t_dp, out_dp = best_of(lambda: run(METHOD_DOPRI5, rp, ap, 1e-6), 200)
    print(f"(d) DOPRI5 accuracy 'default' (rtol {rp:g}; best of 200): {t_dp * 1e6:8.1f} us, "
          f"{out_dp[9]} steps, "
          f"{out_dp[10]} rejected, {out_dp[11]} f-evals, "
          f"|dv| = {abs(v_of(out_dp) - v_ref):.1e} m/s")

    t_sim, _ = best_of(lambda: simulate(launcher), 20)
    print(f"    full simulate() of the example (pinned tolerances: with its accuracy check; "
          f"records the series, builds the result; best of 20): "
          f"{t_sim * 1e3:.2f} ms")

    # the ratio to LSODA, both timed in the same rounds (LSODA's runs are
    # ms long, so a burst of other work on the shared machine would
    # otherwise hit one of the two)
    t_eng_i, t_ls_i = best_of_interleaved(
        (lambda: solve(p, METHOD_AUTO, (rd, ad), fast, rest),
         lambda: lsoda_launch(launcher, rtol_ls, rtol_ls)), (20, 1), LSODA_ROUNDS)
    ratio = t_ls_i / t_eng_i

    print()
    print(f"ratio LSODA / engine:  {ratio:7.1f}x   (target >= {TARGET_VS_LSODA:.0f}x: "
          f"{'met' if ratio >= TARGET_VS_LSODA else 'NOT met'}; {LSODA_ROUNDS} rounds of 20 "
          f"engine launches and one LSODA launch: {t_eng_i * 1e6:.1f} us, "
          f"{t_ls_i * 1e6:.0f} us)")
    print(f"ratio RK4 / engine:    {t_rk / t_eng:7.2f}x")
    print(f"ratio DOPRI5 / engine: {t_dp / t_eng:7.2f}x")
    print(f"ratio Rodas4 / engine: {t_ro / t_eng:7.2f}x")
    print(f"engine, one launch:    {t_eng * 1e6:7.1f} us  (target <= {TARGET_US:.0f} us: "
          f"{'met' if t_eng * 1e6 <= TARGET_US else 'NOT met'}, "
          f"{t_eng * 1e6 / TARGET_US:.2f} of it)")


if __name__ == "__main__":
    main()
