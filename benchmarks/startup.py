"""Start-up cost of the command line, in CPU seconds of the whole process
(user + system, resource.getrusage of the child), against ``python -c pass``
measured in the same run:

* warm: ``uavlaunch run examples/pl40_class.toml`` with the numba cache
  filled (best of N), and the same with numba's own cache load
  (``UAVLAUNCH_FULL_CACHE_LOAD=1``: its registries refreshed first, see
  ``uavlaunch.startup.light_cache_loads``) for comparison;
* import only: ``python -c "import uavlaunch.cli.main"`` (best of N), and
  the floor of any run on this machine: ``import numba, numpy, pydantic,
  typer`` alone;
* cold: the same run with an empty cache folder (NUMBA_CACHE_DIR set to a
  fresh temporary directory), i.e. the one-time compile (one run; pass
  ``--no-cold`` to skip it).

    python benchmarks/startup.py [--no-cold] [N]

The first run fills the caches: numba's, and Python's bytecode of uavlaunch
(``__pycache__``), written even where ``PYTHONDONTWRITEBYTECODE`` is set, as
an installed package has it (pip compiles it at install); without that
bytecode every start compiles uavlaunch's ~45 imported modules from source,
about 0.2 s of CPU more.
"""

import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "examples" / "pl40_class.toml"
WARM_TARGET = 0.8   # CPU s, issue target
COLD_TARGET = 10.0  # CPU s, issue target


def cpu_of(cmd, env=None):
    """(CPU seconds, wall-clock-free) of one child process running cmd."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode != 0:
        raise RuntimeError(f"{cmd} failed: {res.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, res


def best(cmd, n, env=None):
    return min(cpu_of(cmd, env)[0] for _ in range(n))


def main(argv):
    cold = "--no-cold" not in argv
    numbers = [a for a in argv if a.isdigit()]
    n = int(numbers[0]) if numbers else 5
    run = [sys.executable, "-m", "uavlaunch", "run", str(CONFIG)]
    fill = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    cpu_of(run, fill)  # fill the caches (numba's, and uavlaunch's bytecode)
    t_pass = best([sys.executable, "-c", "pass"], n)
    t_import = best([sys.executable, "-c", "import uavlaunch.cli.main"], n)
    # the floor on this machine: the libraries a run cannot start without
    t_libs = best([sys.executable, "-c", "import numba, numpy, pydantic, typer"], n)
    t_warm = best(run, n)
    t_full = best(run, n, dict(os.environ, UAVLAUNCH_FULL_CACHE_LOAD="1"))
    print(f"CPU seconds (user + system) of the whole process, best of {n}:")
    print(f"  python -c pass                      {t_pass:6.2f} s   (reference)")
    print(f"  import numba, numpy, pydantic, typer {t_libs:6.2f} s   "
          f"({t_libs / t_pass:.1f} x python -c pass; what any run must import)")
    print(f"  import uavlaunch.cli.main            {t_import:6.2f} s   "
          f"({t_import / t_pass:.1f} x python -c pass)")
    print(f"  uavlaunch run (warm cache)           {t_warm:6.2f} s   "
          f"({t_warm / t_pass:.1f} x python -c pass; target <= {WARM_TARGET} s: "
          f"{'met' if t_warm <= WARM_TARGET else 'NOT met'})")
    print(f"  the same, numba's own cache load     {t_full:6.2f} s   "
          f"({t_full / t_pass:.1f} x python -c pass)")
    if cold:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            t_cold, res = cpu_of(run, env)
        told = "compiling the simulation core" in res.stderr
        if not told:  # no compile happened: the figure would not be a cold start
            sys.exit("the cold run did not compile (no notice on stderr): cache not emptied")
        print(f"  uavlaunch run (empty cache: compile) {t_cold:6.2f} s   (target <= "
              f"{COLD_TARGET} s: {'met' if t_cold <= COLD_TARGET else 'NOT met'}; notice on "
              "stderr: yes)")


if __name__ == "__main__":
    main(sys.argv[1:])
