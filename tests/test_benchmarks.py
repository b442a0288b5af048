"""The benchmark scripts still run (benchmarks/, docs/benchmarks.md).

Nothing else imports them, so a change to an engine signature could break
one unnoticed (profile_engine.py did, twice). Each quick script runs here
as a user runs it, at a small size where it takes one, and must exit 0 and
print its headline line. Timings are not checked: the machines are shared
and speed is the benchmarks' own business. accuracy.py exits non-zero if a
promise of solver.accuracy fails on its designs, so its run here also
checks the contract on a 25-design subset of the fixed set.

Left out for their run time (20-90 s each, or a compile of the options'
variant): single_launch, first_call, card_speed, batch_throughput,
startup, sweep_cli, accuracy_options, options_table, app_latency;
cold_compile runs in tests/test_numba_cache.py, which checks its counts.
"""

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"

SCRIPTS = [
    ("engine_vs_scipy.py", (), "ratio LSODA / engine:"),
    ("profile_engine.py", (), "the default path: method auto"),
    ("design_set_speed.py", ("20", "5"), "mean per launch, as simulate() solves it:"),
    ("accuracy.py", ("20", "5"), "solver.accuracy -> tolerances, checked on this set:"),
    ("robustness.py", ("200",), "failed rows carrying a launch velocity: 0"),
    ("reference_summary.py", (), "not calibrated"),
    ("rk4_convergence.py", (), "least-squares order"),
    ("lsoda_reference.py", (), "LSODA rtol 1e-8: v ="),
]


@pytest.mark.parametrize(("script", "args", "headline"), SCRIPTS,
                         ids=[s[0] for s in SCRIPTS])
def test_benchmark_script_runs(script, args, headline):
    res = subprocess.run([sys.executable, script, *args], cwd=BENCHMARKS, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, f"{script} exited {res.returncode}:\n{res.stderr[-3000:]}"
    assert headline in res.stdout, f"{script} did not print {headline!r}:\n{res.stdout[-3000:]}"


def test_every_quick_script_is_listed():
    """A new benchmark script is either run above or named as left out."""
    left_out = {"single_launch.py", "first_call.py", "card_speed.py", "batch_throughput.py",
                "startup.py", "sweep_cli.py", "accuracy_options.py", "app_latency.py",
                "options_table.py", "cold_compile.py"}
    helpers = {"_common.py", "_timing.py", "design_set.py"}
    listed = {s[0] for s in SCRIPTS}
    on_disk = {p.name for p in BENCHMARKS.glob("*.py")}
    assert on_disk - helpers - left_out == listed
