"""The warm start of ``uavlaunch run`` (benchmarks/startup.py): machine code
loaded from the cache without numba's registry refresh
(uavlaunch.startup.light_cache_loads) gives the same launch, a compile
afterwards in the same process still works, and the run imports none of the
heavy packages it does not use."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "examples" / "pl40_class.toml"


def _run(code, **env):
    environ = dict(os.environ, **env)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env=environ, timeout=600)
    assert res.returncode == 0, res.stderr
    return res.stdout


def test_a_light_cache_load_gives_the_same_launch(tmp_path):
    light, full = tmp_path / "light.csv", tmp_path / "full.csv"
    for out, env in ((light, {}), (full, {"UAVLAUNCH_FULL_CACHE_LOAD": "1"}), (light, {})):
        res = subprocess.run([sys.executable, "-m", "uavlaunch", "run", str(CONFIG),
                              "--out", str(out)], capture_output=True, text=True, cwd=ROOT,
                             env=dict(os.environ, **env), timeout=600)
        assert res.returncode == 0, res.stderr
    assert light.read_bytes() == full.read_bytes()


def test_a_light_load_skips_the_registries_and_a_later_compile_still_works():
    code = f"""
import sys
import numpy as np
from uavlaunch import load_config, simulate
launcher = load_config({str(CONFIG)!r})
simulate(launcher)  # fills the cache if it is empty
from uavlaunch import startup
print(startup.light_cache_loads())
from numba import njit

@njit
def fresh(a):
    return np.sum(np.sort(a)) + np.linalg.norm(a) * 0.0

print(fresh(np.array([3.0, 1.0, 2.0])))
"""
    assert _run(code).split() == ["True", "6.0"]
    probe = f"""
import sys
from uavlaunch import load_config, simulate
result = simulate(load_config({str(CONFIG)!r}))
print(round(result.summary.launch_velocity, 2), "numba.np.arraymath" in sys.modules,
      "scipy.linalg" in sys.modules)
"""
    assert _run(probe).split() == ["25.48", "False", "False"]
    assert _run(probe, UAVLAUNCH_FULL_CACHE_LOAD="1").split() == ["25.48", "True", "True"]


def test_run_imports_only_what_it_needs():
    code = f"""
import atexit, runpy, sys
heavy = ("pandas", "pint", "scipy.linalg", "matplotlib", "pyarrow", "dask", "xarray",
         "uavlaunch.cli.sweep", "uavlaunch.cli.app", "uavlaunch.studies.sweep")
atexit.register(lambda: print("LOADED", *[m for m in heavy if m in sys.modules],
                              file=sys.stderr))
sys.argv = ["uavlaunch", "run", {str(CONFIG)!r}]
runpy.run_module("uavlaunch", run_name="__main__")
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "launch velocity" in res.stdout
    assert res.stderr.strip().splitlines()[-1] == "LOADED"
