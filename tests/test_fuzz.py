"""Property-based fuzzing of the command line (issue #10).

Mutated launcher files (values, units, keys, types, nesting, encodings,
starting from the two examples) and hostile command-line values go through
the real CLI entry point, in-process with typer's CliRunner for speed and a
few through the console script. For every case:

- it ends within a time limit (no hang);
- the exit code is 0, 2 (bad input) or 3 (the simulation failed), never 1
  (an unexpected error);
- no Python traceback and no numpy RuntimeWarning reaches the user;
- an exit-0 result is finite, its energy audit closes within
  solver.max_energy_residual, and it keeps the accuracy contract against a
  tight reference (or carries the accuracy check's warning).

Hypothesis runs derandomized with no example database, so CI sees the same
cases every time (about 500 cases). The whole module took 91 to 167 s here (a
busy shared 2-core machine, 43 s of CPU; `pytest -q tests/test_fuzz.py`).
"""

from __future__ import annotations

import copy
import json
import math
import signal
import subprocess
import sys
import time
import tomllib
import warnings
from contextlib import contextmanager
from pathlib import Path

import pytest
import tomli_w
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from uavlaunch.cli import app

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
BASES = {name: tomllib.loads((EXAMPLES / name).read_text(encoding="utf-8"))
         for name in ("pl40_class.toml", "light_tackle_iso6358.toml")}
PL40 = EXAMPLES / "pl40_class.toml"

TIME_LIMIT = 60.0
"""Seconds one case may take (a simulation takes well under one; the limit
only catches hangs, on a slow shared CI machine)."""

FUZZ = settings(
    derandomize=True, database=None, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                           HealthCheck.function_scoped_fixture],
)

runner = CliRunner()


# --------------------------------------------------------------------------
# running one case


@contextmanager
def time_limit(seconds: float):
    """Fail a case that runs longer than ``seconds`` (SIGALRM interrupts
    Python code; compiled code is bounded by solver.max_steps)."""
    def expired(signum, frame):
        raise TimeoutError(f"case ran longer than {seconds} s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def invoke(args: list[str]):
    """Run the CLI in-process and check the rules every case must keep."""
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught, time_limit(TIME_LIMIT):
        warnings.simplefilter("always")
        res = runner.invoke(app, [str(a) for a in args], catch_exceptions=True)
    wall = time.perf_counter() - t0
    shown = " ".join(str(a) for a in args)[:300]
    assert wall < TIME_LIMIT, shown
    assert res.exception is None or isinstance(res.exception, SystemExit), (
        shown, repr(res.exception))
    assert res.exit_code in (0, 2, 3), (shown, res.exit_code, res.output[-2000:])
    assert "Traceback" not in res.output, (shown, res.output[-2000:])
    assert "error: unexpected" not in res.output, (shown, res.output[-2000:])
    leaked = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert not leaked, (shown, leaked)
    return res


def check_run_json(res, max_residual: float) -> None:
    """An exit-0 ``run --format json``: finite numbers, audit closed."""
    summary = json.loads(res.stdout)
    for key, value in summary.items():
        if isinstance(value, float):
            assert math.isfinite(value), (key, value)
    for key, value in summary["energy"].items():
        assert value is None or math.isfinite(value), (key, value)
    assert summary["launch_velocity"] is not None
    assert abs(summary["energy_audit_residual"]) <= max_residual


REFERENCE_SETS = ["--set", "solver.method=rodas4", "--set", "solver.rtol=1e-12",
                  "--set", "solver.atol=1e-14"]


def check_accuracy(res, path: Path, sets: list[str] = ()) -> None:
    """An exit-0 launch keeps the accuracy contract (docs/engine.md): within
    the promise of solver.accuracy (1e-6 for tolerances given by hand) of a
    tight reference (Rodas4, rtol 1e-12), unless it says it does not (an
    accuracy-check warning). Not for rk4, whose fixed step has no promise."""
    from uavlaunch.config import load_config
    from uavlaunch.config.accuracy import ACCURACY_LEVELS, target_error

    summary = json.loads(res.stdout)
    if summary["method"] == "rk4" or any("accuracy check" in w or "estimated error" in w
                                         for w in summary["warnings"]):
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # plausibility warnings of the mutated values
        solver = load_config(path, sets).solver
    promise = ACCURACY_LEVELS["default"] if solver.tolerances_given else target_error(
        solver.accuracy)
    ref = invoke(["run", path, "--format", "json",
                  *[a for s in sets for a in ("--set", s)], *REFERENCE_SETS])
    if ref.exit_code != 0:  # e.g. a mutated step limit too small for the tight solve
        return
    r = json.loads(ref.stdout)
    for key in ("launch_velocity", "separation_time"):
        error = abs(summary[key] / r[key] - 1.0)
        # the reference's own error (~1e-10, tests/test_accuracy_check.py) is
        # far below every promise
        assert error <= promise, (key, summary[key], r[key], error, promise, path, sets)


def max_residual_of(path: Path, sets: list[str] = ()) -> float:
    from uavlaunch.config import load_config

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # plausibility warnings of the mutated values
        return load_config(path, sets).solver.max_energy_residual


# --------------------------------------------------------------------------
# strategies: hostile values


_UNITS = ["m", "mm", "cm^2", "L", "bar", "Pa", "kg", "s", "ms", "deg", "degC", "K", "%",
          "m/s", "N*s/m", "dm^3/(s*bar)", "W/(m^2*K)", "kN/m", "atm", "psi", "1/s"]
_JUNK_UNITS = ["m**9**9**9", "m)", "(m", "L/0", "L**-0", "bar**", "m,m", "m'", "bar,",
               "m^2^2", "m^99", "*" * 50, "m*" * 60 + "m", "()", "in", "nan", "e", "°",
               "\u00e9", "m\x00", "m^-1.5", "m ^ 2", "foo", "m/s**9", "1 1 1"]
_NUMBERS = ["0", "-0", "1", "-1", "0.5", "1e308", "1e-324", "5e-324", "1.797e308", "2**64",
            "9" * 400, "1e400", "nan", "inf", "-inf", "1e16", "1e-31", "80", "10", "0.04",
            "18446744073709551616", "9223372036854775808", ".5", "1.", "+3", "1_000"]

numbers = st.one_of(
    st.sampled_from(_NUMBERS),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
)
units = st.one_of(st.sampled_from(_UNITS), st.sampled_from(_JUNK_UNITS),
                  st.text(alphabet="m^*/()0123456789 -+.,'", max_size=12))
quantity_text = st.one_of(
    st.builds(lambda n, u, sep: f"{n}{sep}{u}", numbers, units, st.sampled_from(["", " "])),
    numbers,
    st.text(max_size=30),
)
toml_values = st.recursive(
    st.one_of(
        quantity_text,
        st.floats(allow_nan=False, allow_infinity=False),
        st.integers(min_value=-(2**70), max_value=2**70),
        st.booleans(),
        st.sampled_from(["yes", "on", "true", "1", "", "gravity-only", "rodas4"]),
    ),
    lambda inner: st.one_of(st.lists(inner, max_size=3),
                            st.dictionaries(st.sampled_from(["a", "enabled", "mass", "x"]),
                                            inner, max_size=2)),
    max_leaves=6,
)


_FACTORS = [0.0, 1e-6, 0.01, 0.1, 0.5, 0.9, 1.1, 2.0, 10.0, 100.0, 1e4, -1.0]


def _scaled(value, factor: float):
    """``value`` (a number or "NUMBER UNIT") times ``factor``, unit kept."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, int | float):
        return value * factor
    if isinstance(value, str):
        number, _, unit = value.partition(" ")
        try:
            return f"{float(number) * factor:g} {unit}".strip()
        except ValueError:
            return value
    if isinstance(value, list):
        return [_scaled(v, factor) for v in value]
    return value


def _leaves(data, prefix=()):
    """Dotted paths of the leaves of nested data (list items by index)."""
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _leaves(value, (*prefix, key))
    elif isinstance(data, list) and data and isinstance(data[0], dict):
        for i, value in enumerate(data):
            yield from _leaves(value, (*prefix, i))
    else:
        yield prefix


LEAVES = sorted({leaf for base in BASES.values() for leaf in _leaves(base)}, key=str)
"""Every leaf path of the examples (``("tank", "volume")``...)."""
SETTABLE = sorted(".".join(str(k) for k in leaf) for leaf in LEAVES
                  if all(isinstance(k, str) for k in leaf))


def _node(data, path):
    for key in path[:-1]:
        data = data[key]
    return data


@st.composite
def mutated_launcher(draw):
    """A launcher's nested data with one to three mutations."""
    name = draw(st.sampled_from(sorted(BASES)))
    data = copy.deepcopy(BASES[name])
    for _ in range(draw(st.integers(1, 3))):
        leaf = draw(st.sampled_from([p for p in LEAVES if _has(data, p)] or [("name",)]))
        parent, key = _node(data, leaf), leaf[-1]
        kind = draw(st.sampled_from(["scale", "scale", "scale", "toggle", "toggle", "value",
                                     "value", "delete", "rename", "add", "nest", "unit"]))
        if kind == "scale":
            parent[key] = _scaled(parent[key], draw(st.sampled_from(_FACTORS)))
        elif kind == "toggle" and isinstance(data.get("model"), dict):
            option = draw(st.sampled_from(sorted(k for k, v in data["model"].items()
                                                 if isinstance(v, dict)) or ["hose"]))
            data["model"].setdefault(option, {})["enabled"] = True
        elif kind == "value":
            parent[key] = draw(toml_values)
        elif kind == "unit" and isinstance(parent[key], str):
            number = parent[key].split(" ")[0]
            parent[key] = f"{number} {draw(units)}"
        elif kind == "delete":
            del parent[key]
        elif kind == "rename" and isinstance(key, str):
            parent[key + draw(st.sampled_from(["_", "s", "X"]))] = parent.pop(key)
        elif kind == "add" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["extra", "enabled", "volume", "mass", "rtol"]))] = \
                draw(toml_values)
        elif kind == "nest":
            parent[key] = {"value": parent[key]}
    # a step limit far above the default could run for hours by request: keep
    # the fuzz case fast (what a huge value does is tested with hostile CLI values)
    solver = data.get("solver")
    if isinstance(solver, dict) and isinstance(solver.get("max_steps"), int) \
            and not isinstance(solver["max_steps"], bool) \
            and 2_000_000 < solver["max_steps"] <= 10**9:
        solver["max_steps"] = 2_000_000
    if isinstance(solver, dict) and "dt" in solver:
        solver.pop("dt")  # a tiny rk4 step is only slow, not wrong
    return data


def _has(data, path):
    node = data
    for key in path:
        if isinstance(node, dict) and key in node:
            node = node[key]
        elif isinstance(node, list) and isinstance(key, int) and key < len(node):
            node = node[key]
        else:
            return False
    return True


def _encode(data, how: str) -> tuple[str, bytes]:
    """File suffix and bytes of ``data`` written ``how``."""
    if how == "yaml":
        return ".yaml", yaml.safe_dump(data, allow_unicode=True).encode("utf-8")
    try:
        text = tomli_w.dumps(data)
    except (TypeError, ValueError):  # e.g. a None TOML cannot hold: write YAML
        return ".yaml", yaml.safe_dump(data).encode("utf-8")
    if how == "bom":
        return ".toml", text.encode("utf-8-sig")
    if how == "latin-1":
        return ".toml", text.replace("#", "\u00e9#").encode("utf-8", "replace")[:-1] + b"\xe9"
    if how == "truncated":
        return ".toml", text.encode("utf-8")[: len(text) // 2]
    return ".toml", text.encode("utf-8")


# --------------------------------------------------------------------------
# the fuzz tests


@settings(FUZZ, max_examples=200)
@given(data=mutated_launcher(),
       how=st.sampled_from(["toml", "toml", "toml", "yaml", "bom", "latin-1", "truncated"]))
def test_mutated_launcher_files(tmp_path_factory, data, how):
    suffix, raw = _encode(data, how)
    path = tmp_path_factory.mktemp("fuzz") / f"launcher{suffix}"
    path.write_bytes(raw)
    res = invoke(["run", path, "--format", "json"])
    if res.exit_code == 0:
        check_run_json(res, max_residual_of(path))
        check_accuracy(res, path)


@settings(FUZZ, max_examples=200)
@given(path=st.one_of(st.sampled_from(SETTABLE), st.text(max_size=20)),
       value=st.one_of(quantity_text, st.sampled_from(_FACTORS)), extra=st.booleans())
def test_hostile_set_values(path, value, extra):
    if isinstance(value, float):  # a plausible value: the example's, scaled
        leaf = tuple(path.split("."))
        base = BASES["pl40_class.toml"]
        value = _scaled(_node(base, leaf)[leaf[-1]], value) if _has(base, leaf) else value
        value = json.dumps(value) if not isinstance(value, str) or " " not in value else value
    setting = f"{path}={value}"
    if extra:  # and an option on
        setting_args = ["--set", setting, "--set", "model.cable_elasticity.enabled=true"]
    else:
        setting_args = ["--set", setting]
    res = invoke(["run", PL40, "--format", "json", *setting_args])
    if res.exit_code == 0:
        check_run_json(res, max_residual_of(PL40, setting_args[1::2]))
        check_accuracy(res, PL40, setting_args[1::2])


counts = st.one_of(st.sampled_from(["1", "2", "3", "0", "-1", "1.5", "1e3", "", "x",
                                    "1000000000000000", "9" * 40]), st.text(max_size=4))
sweep_specs = st.one_of(
    st.sampled_from(["4:12:3bar", "5,10,20kg", "0.5:1:2", "1:2:3cm^2", "10deg", "0:0.3:2"]),
    st.builds(lambda a, b, c, u: f"{a}:{b}:{c}{u}", numbers, numbers, counts, units),
    st.builds(lambda a, b, u: f"{a},{b}{u}", numbers, numbers, units),
    quantity_text,
)


@settings(FUZZ, max_examples=40)
@given(path=st.sampled_from(["tank.pressure_gauge", "payload.mass", "valve.effective_area",
                             "shuttle.kinetic_friction", "rail.angle", "name", "tank"]),
       spec=sweep_specs)
def test_hostile_sweep_axes(tmp_path_factory, path, spec):
    out = tmp_path_factory.mktemp("sweep") / "out"
    args = ["sweep", PL40, "--vary", f"{path}={spec}", "--out", out, "--no-progress"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        res = invoke(args)
    if res.exit_code == 0:
        import pandas as pd

        df = pd.read_parquet(out)
        ok = df[df["status"] == "ok"]
        assert ok["launch_velocity"].map(math.isfinite).all()


conditions = st.builds(
    lambda q, op, n, u: f"{q} {op} {n} {u}".strip(),
    st.sampled_from(["launch_velocity", "peak_acceleration_g", "tank_pressure_final", "x"]),
    st.sampled_from([">=", "<=", ">", "<", "=", "=="]),
    st.one_of(numbers, st.sampled_from(["9**9**9", "10**400", "1.15*16", "1/0", "(" * 60,
                                        "1e308*10", "2*(3+4)", "--1"])),
    units,
)


@settings(FUZZ, max_examples=40)
@given(target=st.one_of(conditions, st.text(max_size=40),
                        st.sampled_from(["launch_velocity >= 20 m/s",
                                         "peak_acceleration_g <= 10"])))
def test_hostile_size_targets(target):
    invoke(["size", PL40, "--vary", "tank.pressure_gauge=1:12bar", "--target", target,
            "--n-scan", "3", "--json"])


distributions = st.builds(
    lambda name, a, b: f"{name}({a}, {b})",
    st.sampled_from(["normal", "uniform", "lognormal", "triangular", "truncnormal", "foo"]),
    quantity_text, quantity_text,
) | st.sampled_from(["normal(10 kg, 1 kg)", "uniform(5 kg, 15 kg)", "normal(10kg, 0kg)",
                     "lognormal(10 kg, 1.1)", "uniform(-5 kg, 5 kg)"])


@settings(FUZZ, max_examples=30)
@given(dist=st.one_of(distributions, st.text(max_size=30)),
       threshold=st.one_of(st.sampled_from(["launch_velocity < 20 m/s",
                                            "peak_acceleration_g>10"]),
                           conditions, st.text(max_size=30)),
       n=st.sampled_from(["4", "4", "4", "0", "-3", "1000000000", "x"]))
def test_hostile_montecarlo_inputs(dist, threshold, n):
    res = invoke(["montecarlo", PL40, "--n", n, "--uncertain", f"payload.mass={dist}",
                  "--threshold", threshold, "--no-progress"])
    if res.exit_code == 0:
        assert "nan" not in res.stdout.split("Which inputs")[0].lower()


# --------------------------------------------------------------------------
# a handful through the console script (a fresh process each)


def _bomb(tmp_path: Path) -> Path:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)]
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("case", [
    "bomb", "tower", "target", "deep", "max_steps", "gravity",
])
def test_console_script(tmp_path, case):
    ex = str(PL40)
    args = {
        "bomb": ["run", str(_bomb(tmp_path))],
        "tower": ["run", ex, "--set", "cylinder.bore=80 mm**9**9**9"],
        "target": ["size", ex, "--vary", "tank.pressure_gauge=1:12bar", "--target",
                   "launch_velocity >= 9**9**9 m/s"],
        "deep": ["run", str(tmp_path / "deep.toml")],
        "max_steps": ["run", ex, "--set", "solver.max_steps=18446744073709551616"],
        "gravity": ["run", ex, "--set", "environment.gravity=0", "--format", "json"],
    }[case]
    if case == "deep":
        (tmp_path / "deep.toml").write_text("[" + ".".join(["a"] * 10**6) + "]\n")
    proc = subprocess.run([sys.executable, "-m", "uavlaunch", *args], capture_output=True,
                          text=True, timeout=300)
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr, proc.stderr
    if case == "gravity":
        assert proc.returncode == 0, proc.stderr
        assert math.isfinite(json.loads(proc.stdout)["peak_acceleration_g"])
    else:
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.startswith("error:"), proc.stderr
