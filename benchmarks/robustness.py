"""Robustness at scale: random designs over wide ranges of every major
field; each design must either succeed with its energy audit closed or
report its failure cause in the ``status`` column, with no NaN in a
successful row and no number in a failed one.

    python benchmarks/robustness.py [N] [--default-accuracy]

N defaults to 100000. The base is the example with its pinned Rodas4
tolerances; ``--default-accuracy`` removes them, so the default method and
accuracy apply (with the fast pass of engine/fast_pass.py).
"""

import sys
import time

import numpy as np
from _common import default_accuracy_launcher, reference_launcher

from uavlaunch.engine.batch import simulate_designs
from uavlaunch.engine.summary import SUMMARY_KEYS

# wheel_lift_time legitimately has no value when the front wheels never lift;
# the stall margin needs a stall speed and the brake figures a brake (model.md 11)
MAY_BE_NAN = {"wheel_lift_time", "launch_airspeed", "stall_margin", "brake_stopping_distance",
              "brake_peak_deceleration_g", "brake_rail_margin"}


def wide_designs(n, seed=2026):
    rng = np.random.default_rng(seed)
    log = lambda lo, hi: np.exp(rng.uniform(np.log(lo), np.log(hi), n))  # noqa: E731
    return {
        "payload.mass": log(0.5, 300.0),
        "shuttle.mass": log(0.5, 50.0),
        "tank.pressure_gauge": log(0.2e5, 30e5),
        "tank.volume": log(5e-4, 0.5),
        "valve.effective_area": log(1e-6, 5e-2),
        "valve.opening_time": rng.uniform(0.0, 0.1, n),
        "cylinder.bore": log(0.01, 0.3),
        "cylinder.stroke": log(0.1, 5.0),
        "cylinder.dead_volume": log(1e-6, 1e-2),
        "transmission.ratio": log(0.5, 8.0),
        "transmission.efficiency": rng.uniform(0.5, 1.0, n),
        "rail.angle": rng.uniform(-0.2, 1.0, n),
        "rail.length": log(0.5, 20.0),
        "shuttle.kinetic_friction": rng.uniform(0.0, 0.15, n),
        "shuttle.pull_point.1": rng.uniform(-0.2, 0.2, n),
        "payload.cg.1": rng.uniform(0.0, 0.6, n),
    }


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    n = int(args[0]) if args else 100_000
    launcher = (default_accuracy_launcher() if "--default-accuracy" in sys.argv
                else reference_launcher())
    base = launcher.replace("solver.t_max", 5.0)
    designs = wide_designs(n)
    t0 = time.perf_counter()
    df = simulate_designs(base, designs)
    wall = time.perf_counter() - t0
    ok = df["status"] == "ok"
    bad_ok = [k for k in SUMMARY_KEYS if k not in MAY_BE_NAN and k != "separation_reason"
              and df.loc[ok, k].isna().any()]
    numbers_in_failed = df.loc[~ok, "launch_velocity"].notna().sum()
    print(f"{n} random designs over wide ranges in {wall:.1f} s ({n / wall:.0f} designs/s)")
    print("counts by status:")
    for name, count in df["status"].value_counts().items():
        if count:
            print(f"  {name:16s} {count:7d}")
    print(f"successful rows with a NaN summary value: {len(bad_ok)} fields {bad_ok}")
    print(f"failed rows carrying a launch velocity: {numbers_in_failed}")
    print(f"largest |energy audit residual| of a successful run: "
          f"{df.loc[ok, 'energy_audit_residual'].abs().max():.2e}")
    return 0 if not bad_ok and numbers_in_failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
