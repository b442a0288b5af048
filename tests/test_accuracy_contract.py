"""The accuracy contract (docs/engine.md): at the default ``solver.accuracy``
the launch velocity and the separation time of every design are within
1e-6 relative of a tight reference, and within 1e-8 at "tight".

The designs are the first 200 (100 per valve law) of the fixed random set of
benchmarks/design_set.py, whose full 1,000 designs benchmarks/accuracy.py
measures; the tolerances behind each accuracy were chosen there with a
factor 2 of margin (config/accuracy.py), so a change to the engine that
makes the answers twice as inaccurate fails here. The reference is Rodas4
at rtol 1e-12; its own error, bounded by DOPRI5 at rtol 1e-12 on the full
set, is ~1e-9, far below both promises.
"""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from uavlaunch import load_config
from uavlaunch.config import ConfigError
from uavlaunch.config.accuracy import ACCURACY_LEVELS, ATOL_RATIO, MEASURED, tolerances
from uavlaunch.engine.batch import simulate_designs

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from design_set import design_set, separation_causes  # noqa: E402


def _run(designs, **solver):
    frames = []
    for base, changes in designs.values():
        launcher = base.replace_many({f"solver.{k}": v for k, v in solver.items()})
        frames.append(simulate_designs(launcher, changes))
    return pd.concat(frames, ignore_index=True)


@pytest.fixture(scope="module")
def designs():
    return design_set(200)


@pytest.fixture(scope="module")
def reference(designs):
    return _run(designs, method="rodas4", rtol=1e-12, atol=1e-14)


def _max_error(frame, ref):
    ok = ref["status"] == "ok"
    assert (frame["status"].astype(str) == ref["status"].astype(str)).all()
    ev = np.abs(frame["launch_velocity"][ok] / ref["launch_velocity"][ok] - 1.0).max()
    et = np.abs(frame["separation_time"][ok] / ref["separation_time"][ok] - 1.0).max()
    return max(ev, et)


def test_the_subset_covers_both_valve_laws_and_all_separation_causes(designs, reference):
    assert set(designs) == {"isentropic", "iso6358"}
    assert set(separation_causes(reference)) == {"deceleration", "stroke-end", "rail-end"}
    assert (reference["status"] == "ok").sum() >= 190


@pytest.mark.parametrize("accuracy", ["default", "tight"])
def test_accuracy_promise_holds_on_the_subset(designs, reference, accuracy):
    frame = _run(designs, accuracy=accuracy)
    assert _max_error(frame, reference) <= ACCURACY_LEVELS[accuracy]


def test_default_accuracy_sets_the_tolerances_and_rtol_overrides_it():
    base = design_set(2)["isentropic"][0]
    assert base.solver.rtol is None and base.solver.accuracy == "default"
    assert base.solver.method == "auto"
    assert base.solver.tolerances() == tolerances("auto", "default")
    rtol, atol = base.solver.tolerances()
    assert atol == pytest.approx(rtol * ATOL_RATIO, rel=1e-12)
    pinned = base.replace_many({"solver.rtol": 1e-9})
    assert pinned.solver.tolerances() == (1e-9, 1e-9)  # atol follows rtol
    assert pinned.replace("solver.atol", 1e-7).solver.tolerances() == (1e-9, 1e-7)
    assert base.replace("solver.accuracy", 1e-5).solver.tolerances()[0] > 3e-9
    # the examples keep the rtol they pin
    assert load_config(ROOT / "examples" / "pl40_class.toml").solver.tolerances() == (1e-8, 1e-8)


def test_tolerances_come_from_the_measured_table_with_margin():
    for method, table in MEASURED.items():
        for name, target in ACCURACY_LEVELS.items():
            rtol, atol = tolerances(method, name)
            assert atol == pytest.approx(rtol * ATOL_RATIO, rel=1e-12)
            assert dict(table)[rtol] * 2.0 <= target


@pytest.mark.parametrize("bad", [1e-12, 0.1, "loose", -1.0])
def test_out_of_range_accuracy_is_a_config_error(bad):
    base = design_set(2)["isentropic"][0]
    with pytest.raises(ConfigError, match="solver.accuracy"):
        base.replace("solver.accuracy", bad)
