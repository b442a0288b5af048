"""The accuracy contract with physics options on (docs/engine.md, "Accuracy
check"): the measured table of config/accuracy.py covers the paper model;
a launch with an option of model.md section 11 on is checked a posteriori
(engine/accuracy_check.py). This script measures what that check delivers.

Designs: for each option combination (each of the ten options alone with
the example's values, all ten together, and seeded random combinations),
the first designs of the fixed random set of benchmarks/design_set.py.
Reference: Rodas4 at rtol 1e-12, atol 1e-14 (given by hand, so not
checked). For each accuracy level it prints, per combination, the largest
relative error of launch velocity and separation time with the check
(what a user gets) and without it (the same tolerances given by hand), the
designs the check failed ("accuracy" status) and the cost of the check
(wall time with / without, same process).

    python benchmarks/accuracy_options.py          # 20 designs per combination
    python benchmarks/accuracy_options.py 50
"""

import sys
import time

import numpy as np
import pandas as pd
from design_set import design_set

from uavlaunch.config.accuracy import ACCURACY_LEVELS
from uavlaunch.engine.batch import simulate_designs

OPTIONS = ("hose", "valve_timing", "heat_transfer", "piston", "rod_side",
           "transmission_inertia", "cable_elasticity", "cable_geometry", "aero", "brake")
SEED = 20261216


def combinations(n_random=5, seed=SEED):
    """{name: options switched on}: each alone, all ten, n_random random sets."""
    rng = np.random.default_rng(seed)
    combos = {name: (name,) for name in OPTIONS}
    combos["all ten"] = OPTIONS
    for i in range(n_random):
        chosen = tuple(o for o in OPTIONS if rng.random() < 0.5) or ("hose",)
        combos[f"random {i + 1}"] = chosen
    return combos


def run(designs, options, **solver):
    """One frame over the design set with ``options`` on and ``solver`` set."""
    frames = []
    for base, changes in designs.values():
        b = base.replace_many({**{f"model.{o}.enabled": True for o in options},
                               **{f"solver.{k}": v for k, v in solver.items()}})
        frames.append(simulate_designs(b, changes))
    return pd.concat(frames, ignore_index=True)


def max_error(frame, ref):
    """Largest relative error of launch velocity and separation time over
    the designs both solved."""
    ok = (ref["status"] == "ok") & (frame["status"] == "ok")
    ev = np.abs(frame["launch_velocity"][ok] / ref["launch_velocity"][ok] - 1.0)
    et = np.abs(frame["separation_time"][ok] / ref["separation_time"][ok] - 1.0)
    return float(np.maximum(ev, et).max()) if ok.any() else float("nan")


def timed(*args, **solver):
    """run(*args, **solver) and its wall time [s]."""
    t0 = time.perf_counter()
    out = run(*args, **solver)
    return out, time.perf_counter() - t0


def main(per_combo=20):
    designs = design_set(per_combo)
    combos = combinations()
    # compile or load the kernels (both variants) before timing
    run(design_set(2), ("hose",))
    run(design_set(2), ())
    print(f"{per_combo} designs per combination, {len(combos)} combinations; "
          "reference Rodas4 rtol 1e-12 atol 1e-14\n")
    worst = {level: 0.0 for level in ACCURACY_LEVELS}
    for name, options in combos.items():
        ref = run(designs, options, method="rodas4", rtol=1e-12, atol=1e-14)
        n_ok = int((ref["status"] == "ok").sum())
        line = [f"{name:<22} ({n_ok:>3} ok)"]
        for level, target in ACCURACY_LEVELS.items():
            checked, t_checked = timed(designs, options, accuracy=level)
            launcher = designs["isentropic"][0].replace("solver.accuracy", level)
            rtol, atol = launcher.solver.tolerances()
            plain, t_plain = timed(designs, options, rtol=rtol, atol=atol)
            e_checked, e_plain = max_error(checked, ref), max_error(plain, ref)
            n_fail = int((checked["status"] == "accuracy").sum())
            worst[level] = max(worst[level], e_checked)
            flag = "" if e_checked <= target else "  NOT MET"
            line.append(f"{level}: {e_checked:8.2e} (unchecked {e_plain:8.2e}, "
                        f"{n_fail} unconfirmed, cost x{t_checked / t_plain:4.1f}){flag}")
        print("  ".join(line))
    print()
    for level, target in ACCURACY_LEVELS.items():
        verdict = "holds" if worst[level] <= target else "DOES NOT HOLD"
        print(f"{level} (promise {target:g}): worst {worst[level]:.2e} -> {verdict}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
