"""`uavlaunch sweep` from the command line: throughput of the issue's grid
and peak memory against the number of cases.

Throughput: the 200 x 100 grid payload 5..45 kg x tank 4..12 bar gauge of
the reference launcher at the default accuracy (the example with its pinned
method and rtol removed, so method "auto" at solver.accuracy = "default" applies), in cases/s on all
cores; process start, imports and cache load are excluded by timing a 2 x 2
grid the same way and subtracting it (best of N each).

Memory: peak resident set (GNU time's %M) of a CLI sweep of growing size.
Only the memory is measured here, so these sweeps run at a loose tolerance
(--set solver.rtol=1e-4) to be quick; a chunk holds 2,000 cases at any
tolerance. A sweep written to disk keeps one chunk and the running summary
(studies/sweep_totals.py), so the peak must not grow with the cases.

    python benchmarks/sweep_cli.py [--cases 20000,200000,1000000] [--repeat 2]
"""

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PL40 = ROOT / "examples" / "pl40_class.toml"
TARGET_RATE = 40_000.0  # cases/s on 2 cores (issue target)
TARGET_MB = 400.0       # peak RSS of a 10^6-case CLI sweep (issue target)


def default_accuracy_config(folder: Path) -> Path:
    """The example without its pinned method and rtol/atol lines."""
    text = PL40.read_text(encoding="utf-8")
    text = re.sub(r"(?m)^(method|rtol|atol) = .*\n", "", text)
    path = folder / "pl40_default_accuracy.toml"
    path.write_text(text, encoding="utf-8")
    return path


def sweep(config, out, masses, pressures, extra=()):
    """(wall s, peak RSS MB, stdout) of one CLI sweep."""
    cmd = ["/usr/bin/time", "-f", "%M", sys.executable, "-m", "uavlaunch", "sweep", str(config),
           "--vary", f"payload.mass=5:45:{masses}kg",
           "--vary", f"tank.pressure_gauge=4:12:{pressures}bar",
           "--out", str(out), "--no-progress", *extra]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise RuntimeError(res.stderr)
    rss_kb = int(res.stderr.strip().splitlines()[-1])
    return wall, rss_kb / 1024, res.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="20000,200000")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--skip-rate", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        config = default_accuracy_config(tmp)
        sweep(config, tmp / "warm", 2, 2)  # fill the cache
        if not args.skip_rate:
            small = min(sweep(config, tmp / f"s{i}", 2, 2)[0] for i in range(args.repeat))
            big = [sweep(config, tmp / f"g{i}", 200, 100) for i in range(args.repeat)]
            wall = min(b[0] for b in big)
            rate = 20_000 / (wall - small)
            print("throughput, accuracy 'default', 200 x 100 grid (20,000 cases), best of "
                  f"{args.repeat}:")
            print(f"  whole command {wall:.2f} s, 2 x 2 grid (start, imports, cache load) "
                  f"{small:.2f} s")
            print(f"  {rate:,.0f} cases/s, process start excluded (target >= {TARGET_RATE:,.0f}: "
                  f"{'met' if rate >= TARGET_RATE else 'NOT met'}, {rate / TARGET_RATE:.2f} of it)")
            # reference: the accuracy's own tolerances given by hand, in one pass (no fast pass)
            from uavlaunch.config.accuracy import tolerances

            rtol, atol = tolerances("auto", "default")
            one = ("--set", f"solver.rtol={rtol:g}", "--set", f"solver.atol={atol:g}")
            wall1 = min(sweep(config, tmp / f"o{i}", 200, 100, one)[0]
                        for i in range(args.repeat))
            rate1 = 20_000 / (wall1 - small)
            print(f"  the same tolerances in one pass (rtol {rtol:g} by hand, no fast pass): "
                  f"{rate1:,.0f} cases/s; the fast pass is {rate / rate1:.2f}x faster")
        print("peak memory of a CLI sweep (rtol 1e-4, chunks of 2,000 cases):")
        for n in (int(c) for c in args.cases.split(",")):
            masses = 1000
            pressures = max(1, n // masses)
            wall, mb, _ = sweep(PL40, tmp / f"m{n}", masses, pressures,
                                ("--set", "solver.rtol=1e-4", "--set", "solver.atol=1e-4"))
            print(f"  {masses * pressures:>9,d} cases: peak RSS {mb:6.0f} MB, {wall:6.1f} s"
                  + (f"  (target <= {TARGET_MB:.0f} MB: {'met' if mb <= TARGET_MB else 'NOT met'})"
                     if masses * pressures >= 1_000_000 else ""))


if __name__ == "__main__":
    main()
