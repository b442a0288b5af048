"""What the one-time compile of `uavlaunch run examples/pl40_class.toml`
compiles: numba's compile events in a fresh process with an empty cache
(NUMBA_CACHE_DIR set to a new temporary directory), counted per compiled
function and signature, with each compile's exclusive CPU time (its own
typing, lowering and LLVM passes, less the callees it compiled meanwhile).

The reference, from the same run: the number of distinct functions, i.e.
the count if every function compiled once. A function compiled more than
once was given arguments of different types; a literal constant (``0``,
``EV_MODE_RESELECT``) is a type of its own to numba, so a helper called
once with a constant and once with a variable compiles twice. Some of the
repeats are meant: the PAPER / GENERAL variants (physics/variant.py) and a
literal ``False`` that removes code at compile time. The CPU seconds are of
the whole child process (noisy on a shared machine; the counts are not).

    python benchmarks/cold_compile.py [--all] [--json FILE]

--all lists every function, not the top 12; --json also writes the
compiles (function, argument types, exclusive CPU s, return type, whether
numba counts its references: False for physics/kernel.py's) to FILE.
"""

import json
import os
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

from _common import PL40

COLD_TARGET = 10.0  # CPU s of the whole `uavlaunch run` process (issue target)

CHILD = r"""
import json, resource, sys, time
from numba.core import event

rows, stack = [], []

class Compiles(event.Listener):
    def on_start(self, ev):
        stack.append([ev.data["dispatcher"], ev.data["args"], time.process_time(), 0.0])

    def on_end(self, ev):
        disp, args, t0, inner = stack.pop()
        total = time.process_time() - t0
        if stack:
            stack[-1][3] += total
        fn = disp.py_func
        cres = disp.overloads.get(tuple(args))
        returns = str(cres.signature.return_type) if cres is not None else "?"
        counted = disp.targetoptions.get("_nrt", True) is not False
        rows.append([fn.__module__ + "." + fn.__qualname__, str(args), total - inner, returns,
                     counted])

event.register("numba:compile", Compiles())
sys.argv = ["uavlaunch", "run", sys.argv[1]]
from uavlaunch.cli.main import main
try:
    main()
except SystemExit as stop:
    if stop.code:
        raise
use = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"rows": rows, "cpu": use.ru_utime + use.ru_stime}), file=sys.stderr)
"""


def cold_run():
    """(compile rows, CPU s of the child) of one `uavlaunch run` with an empty cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYDANTIC_DISABLE_PLUGINS="__all__")
        res = subprocess.run([sys.executable, "-c", CHILD, str(PL40)], capture_output=True,
                             text=True, env=env)
    if res.returncode != 0:
        sys.exit(f"the cold run failed:\n{res.stderr}")
    if "compiling the simulation core" not in res.stderr:
        sys.exit("the cold run did not compile (no notice on stderr): cache not emptied")
    data = json.loads(res.stderr.strip().splitlines()[-1])
    return data["rows"], data["cpu"]


def main(argv):
    rows, cpu = cold_run()
    if "--json" in argv:
        Path(argv[argv.index("--json") + 1]).write_text(json.dumps({"compiles": rows, "cpu": cpu}))
    by = defaultdict(list)
    for name, sig, seconds, _, _ in rows:
        by[name].append((seconds, sig))
    n_fn = len(by)
    repeated = {k: v for k, v in by.items() if len(v) > 1}
    extra = sum(len(v) - 1 for v in repeated.values())
    print("cold `uavlaunch run examples/pl40_class.toml`, empty numba cache, one run")
    print(f"  compiles: {len(rows)} of {n_fn} distinct functions (reference: {n_fn}, each "
          f"once; {len(rows) / n_fn:.2f} x it); {extra} repeats in {len(repeated)} functions")
    print(f"  exclusive CPU in the compiles: {sum(r[2] for r in rows):.1f} s; whole process "
          f"{cpu:.1f} s (target <= {COLD_TARGET} s: {'met' if cpu <= COLD_TARGET else 'NOT met'})")
    kernel = [r for r in rows if not r[4]]
    print(f"  without reference counting (physics/kernel.py): {len(kernel)} compiles of "
          f"{len({r[0] for r in kernel})} functions")
    ranked = sorted(by.items(), key=lambda kv: -sum(s for s, _ in kv[1]))
    shown = ranked if "--all" in argv else ranked[:12]
    print("\n  CPU s  compiles  function")
    for name, v in shown:
        print(f"  {sum(s for s, _ in v):5.2f}  {len(v):8d}  {name}")
    if repeated:
        print("\n  compiled more than once (argument types of each compile):")
        for name, v in sorted(repeated.items()):
            print(f"  {name}")
            for seconds, sig in v:
                short = sig if len(sig) <= 110 else "..." + sig[-107:]
                print(f"    {seconds:5.2f} s  {short}")


if __name__ == "__main__":
    main(sys.argv[1:])
