"""Mean time of one launch over the accuracy contract's random design set
(benchmarks/design_set.py: 1,500 designs, both valve laws, small and large
valves, all three separation causes), one thread, in the integrator, at the default accuracy
as ``simulate()`` solves it: method "auto" through the fast pass
(engine/fast_pass.py; a launch whose fast answer does not stand is solved
again, and pays both passes). The reference, timed in the same process per
design: the same launch in one pass at the accuracy's own tolerances (no
fast pass). Each design's time is its best of 3 (the machine is shared and
noisy); the figures are the mean, the quantiles and the breakdown by valve
law and separation cause of those per-design times.

    python benchmarks/design_set_speed.py [n [large]]   # design_set(n, large=large)
"""

import sys

import numpy as np
import pandas as pd
from _timing import best_of
from design_set import FULL, design_set

from uavlaunch import simulate
from uavlaunch.config.accuracy import fast_tolerances
from uavlaunch.engine.fast_pass import solve
from uavlaunch.engine.integrators import ACC_SEP_EVENT, ST_SEPARATED
from uavlaunch.engine.methods import METHODS
from uavlaunch.physics.dynamics import EV_DECELERATION, EV_RAIL_END, EV_STROKE_END
from uavlaunch.physics.packing import pack_values, vary
from uavlaunch.physics.variant import variant_of

TARGET_MEAN_US = 80.0  # mean over the design set (issue target)
REPEAT = 3
CAUSES = {EV_DECELERATION: "deceleration", EV_STROKE_END: "stroke end",
          EV_RAIL_END: "rail end"}


def time_designs(n, large):
    """One row per design: valve law, separation cause, fast-pass and
    one-pass times [s], steps and f-evaluations, whether the fast answer stood."""
    rows = []
    for law, (base, changes) in design_set(n, large=large).items():
        simulate(base)  # load or compile everything first
        values, m = vary(base, changes)
        Pm = pack_values(values, m)
        paper = variant_of(Pm)
        s = base.solver
        method = METHODS[s.method]
        tol, fast = s.tolerances(), fast_tolerances(s.method, s.accuracy)
        rest = (min(1e-6, s.t_max), s.t_max, s.max_steps, False, False, np.inf, paper)
        for i in range(m):
            p = Pm[i].copy()
            t_fast, (out, _, stood) = best_of(
                lambda p=p, m=method, t=tol, f=fast, r=rest: solve(p, m, t, f, r), REPEAT)
            t_one, (one, _, _) = best_of(
                lambda p=p, m=method, t=tol, r=rest: solve(p, m, t, None, r), REPEAT)
            sep = int(out[12][ACC_SEP_EVENT]) if out[8] == ST_SEPARATED else -1
            rows.append({"law": law, "cause": CAUSES.get(sep, "failed"), "t_fast": t_fast,
                         "t_one": t_one, "stood": bool(stood), "steps": out[9],
                         "nfev": out[11], "steps_one": one[9], "nfev_one": one[11]})
    return pd.DataFrame(rows)


def main(n=FULL["n"], large=FULL["large"]):
    df = time_designs(n, large)
    us = 1e6
    mean_fast, mean_one = df.t_fast.mean() * us, df.t_one.mean() * us
    print(f"design set: {len(df)} designs (benchmarks/design_set.py, fixed seed), one thread, "
          f"method auto, accuracy 'default', best of {REPEAT} per design\n")
    pd.set_option("display.width", 160)
    groups = df.groupby(["law", "cause"]).agg(
        designs=("t_fast", "size"), fast_stood=("stood", "mean"),
        mean_us=("t_fast", lambda x: x.mean() * us), one_pass_us=("t_one", lambda x: x.mean() * us),
        steps=("steps", "mean"), nfev=("nfev", "mean"))
    print(groups.round(2).to_string(), "\n")
    q = df.t_fast.quantile([0.5, 0.9, 0.99, 1.0]) * us
    print(f"per-design time, as simulate() solves it: median {q[0.5]:.1f} us, "
          f"90 % {q[0.9]:.1f} us, 99 % {q[0.99]:.1f} us, max {q[1.0]:.1f} us")
    print(f"fast answer stood for {df.stood.mean():.1%} of the designs; mean steps "
          f"{df.steps.mean():.1f}, f-evals {df.nfev.mean():.0f} "
          f"(one pass: {df.steps_one.mean():.1f}, {df.nfev_one.mean():.0f})")
    verdict = "met" if mean_fast <= TARGET_MEAN_US else "NOT met"
    print(f"\nmean per launch, as simulate() solves it: {mean_fast:7.1f} us  "
          f"(target <= {TARGET_MEAN_US:.0f} us: {verdict}, {mean_fast / TARGET_MEAN_US:.2f} of it)")
    print(f"mean per launch, one pass (reference):      {mean_one:7.1f} us  "
          f"(ratio one pass / fast pass {mean_one / mean_fast:.2f}x)")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
