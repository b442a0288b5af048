"""The compiled core's cache is keyed by the source of every compiled module
(uavlaunch/startup.py): an edit anywhere in physics/ or engine/ selects a
new cache folder, so it never meets stale machine code. (numba alone checks
only the file that defines a function, not the callees it inlined.)"""

import re
import shutil
from pathlib import Path

import numba

from uavlaunch import startup

PACKAGE = Path(startup.__file__).resolve().parent


def test_the_cache_folder_is_named_by_the_source_hash():
    assert Path(numba.config.CACHE_DIR).name == f"numba-{startup.source_hash()}"


def test_an_edit_to_any_compiled_module_changes_the_key(tmp_path):
    copy = tmp_path / "uavlaunch"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = startup.source_hash(copy)
    assert before == startup.source_hash(copy)  # deterministic
    # a callee in another file than its caller: numba alone would not notice
    dynamics = copy / "physics" / "dynamics.py"
    dynamics.write_text(dynamics.read_text() + "\n# edited\n")
    edited = startup.source_hash(copy)
    assert edited != before
    rosenbrock = copy / "engine" / "rosenbrock.py"
    rosenbrock.write_text(rosenbrock.read_text() + "\n# edited\n")
    assert startup.source_hash(copy) not in (before, edited)
    # a module that holds no compiled code does not invalidate the cache
    again = startup.source_hash(copy)
    report = copy / "results" / "report.py"
    report.write_text(report.read_text() + "\n# edited\n")
    assert startup.source_hash(copy) == again


def test_a_child_process_keeps_its_parents_folder(tmp_path):
    # the parent exports NUMBA_CACHE_DIR=<base>/numba-<hash>; a child (dask
    # worker, subprocess) must use it as it is, not nest another folder in it
    folder = tmp_path / f"numba-{startup.source_hash()}"
    directory, cache, notice = startup.choose_cache({"NUMBA_CACHE_DIR": str(folder)})
    assert (directory, cache, notice) == (str(folder), True, None)


def test_clear_cache_removes_only_the_numba_folders(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(startup.tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    base = tmp_path / "uavlaunch"
    for name in ("numba-aaaa/physics/f.nbi", "numba-bbbb/engine/g.nbc", "keep/h.txt"):
        (base / name).parent.mkdir(parents=True, exist_ok=True)
        (base / name).write_text("x")
    assert startup.clear_cache() == 2
    assert sorted(p.name for p in base.iterdir()) == ["keep"]


def holds_reference(numba_type: str) -> bool:
    """Whether a numba type, as numba writes it, is or holds an array, a
    list or a dict: objects whose references numba's runtime counts."""
    return re.search(r"\b(array|list|reflected list|DictType|MemInfoPointer)\(", numba_type) \
        is not None


def test_the_reference_check_reads_numba_types():
    from numba.core import types

    vec = types.float64[:]
    assert holds_reference(str(vec))
    assert holds_reference(str(types.Tuple((types.float64, vec))))
    assert holds_reference(str(types.UniTuple(vec, 2)))
    assert not holds_reference(str(types.UniTuple(types.float64, 5)))
    assert not holds_reference(str(types.Tuple((types.float64, types.boolean, types.int64))))


def test_a_cold_run_compiles_no_helper_once_per_constant(tmp_path):
    """numba compiles a function once per combination of argument types, and
    a literal constant is a type of its own: a helper called once with ``0``
    and once with a variable compiles twice (docs/engine.md, "Where the cold
    compile goes"). In a cold ``uavlaunch run`` of the paper-model example
    (benchmarks/cold_compile.py, about 30 s of CPU) no uavlaunch function is
    compiled twice for argument types that differ only by such a constant,
    and none in both model variants (the paper launch compiles the PAPER
    variant alone). The same run checks the rule of physics/kernel.py: no
    function compiled without reference counting returns an array."""
    import json
    import subprocess
    import sys
    from collections import Counter

    bench = Path(__file__).resolve().parents[1] / "benchmarks"
    out = tmp_path / "compiles.json"
    res = subprocess.run([sys.executable, "cold_compile.py", "--json", str(out)], cwd=bench,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    compiles = json.loads(out.read_text())["compiles"]
    ours = [(name, sig) for name, sig, _, _, _ in compiles if name.startswith("uavlaunch.")]
    assert len(ours) > 80  # the whole core was compiled, not loaded
    as_int64 = Counter((name, re.sub(r"Literal\[int\]\(-?\d+\)", "int64", sig))
                       for name, sig in ours)
    assert [key for key, n in as_int64.items() if n > 1] == []
    general = {name for name, sig in ours if "none" in sig.split(", ")[-1]}
    paper = {name for name, sig in ours if sig.endswith(", bool)")}
    assert sorted(general & paper) == []
    kernel = [(name, returns) for name, _, _, returns, counted in compiles if not counted]
    assert len(kernel) > 40  # the hot path compiled as kernel functions
    assert [k for k in kernel if k[1] == "?"] == []  # every return type was read
    assert [k for k in kernel if holds_reference(k[1])] == []
