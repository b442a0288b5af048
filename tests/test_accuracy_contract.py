"""The accuracy contract (docs/engine.md): at the default ``solver.accuracy``
the launch velocity and the separation time of every design are within
1e-6 relative of a tight reference, and within 1e-8 at "tight".

The designs are 250 of the fixed random set of benchmarks/design_set.py
(100 nozzles, 100 small and 50 large ISO 6358 valves), whose full 1,500
designs benchmarks/accuracy.py measures; the tolerances behind each
accuracy were chosen there with a factor 2 of margin (config/accuracy.py),
so a change to the engine that makes the answers twice as inaccurate fails
here. The reference is Rodas4
at rtol 1e-12; its own error, bounded by DOPRI5 at rtol 1e-12 on the full
set, is below 5e-11, far below both promises.
"""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from uavlaunch import load_config
from uavlaunch.config import ConfigError
from uavlaunch.config.accuracy import (
    ACCURACY_LEVELS,
    ATOL_RATIO,
    MEASURED,
    MEASURED_FAST,
    fast_tolerances,
    tolerances,
)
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
    return design_set(200, large=50)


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
    assert set(designs) == {"isentropic", "iso6358", "iso6358-large"}
    assert set(separation_causes(reference)) == {"deceleration", "stroke-end", "rail-end"}
    assert (reference["status"] == "ok").sum() >= 240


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


# --------------------------------------------------------------------------
# the fast pass (engine/fast_pass.py)


def test_fast_pass_answer_stands_for_a_stroke_end_launch_and_keeps_the_promise():
    from uavlaunch import simulate

    base = design_set(2)["isentropic"][0]  # the reference launcher at the default accuracy
    result = simulate(base)
    assert result.solver["fast_pass"] is True
    assert result.summary.separation_reason == "stroke-end"
    fast = fast_tolerances("auto", "default")
    assert (result.solver["rtol"], result.solver["atol"]) == fast
    assert fast[0] > tolerances("auto", "default")[0]
    reference = simulate(base.replace_many({"solver.method": "rodas4", "solver.rtol": 1e-12,
                                            "solver.atol": 1e-14}))
    error = abs(result.summary.launch_velocity / reference.summary.launch_velocity - 1.0)
    assert error <= ACCURACY_LEVELS["default"]
    from uavlaunch.results.report import summary_text

    assert f"Fast pass: its answer stood (rtol {fast[0]:.3g})" in summary_text(result)


def _iso_design(i, n=40, group="iso6358"):
    base, changes = design_set(n)[group]
    return base.replace_many({k: float(v[i]) for k, v in changes.items()})


def test_a_valve_limited_launch_is_solved_once_at_the_accuracy_tolerances():
    from uavlaunch import simulate
    from uavlaunch.engine.fast_pass import FILL_RATIO
    from uavlaunch.results.report import summary_text

    # the weakest valve of these ISO 6358 designs: its launch separates by
    # deceleration, and its valve is the limit (fill / run time far above
    # FILL_RATIO), so the fast pass is not tried
    changes = design_set(40)["iso6358"][1]
    launcher = _iso_design(int(np.argmin(changes["valve.sonic_conductance"])))
    result = simulate(launcher)
    assert result.summary.separation_reason == "deceleration"
    assert result.solver["fast_pass"] is None
    assert result.solver["fill_ratio"] > 10 * FILL_RATIO
    assert (result.solver["rtol"], result.solver["atol"]) == tolerances("auto", "default")
    assert "Fast pass: not tried, a valve-limited launch" in summary_text(result)
    # tolerances given by hand: no fast pass, and no line about it
    pinned = simulate(launcher.replace("solver.rtol", 1e-8))
    assert pinned.solver["fast_pass"] is None and pinned.solver["fill_ratio"] is None
    assert "Fast pass" not in summary_text(pinned)


def test_a_fast_answer_that_does_not_stand_is_solved_again():
    from uavlaunch import simulate
    from uavlaunch.engine.fast_pass import FILL_RATIO, fill_ratios
    from uavlaunch.physics.packing import pack_values, vary
    from uavlaunch.results.report import summary_text

    # the first design of the set that is not valve-limited and yet separates
    # by deceleration: its fast pass is tried, and its answer does not stand
    base, changes = design_set(200, large=50)["iso6358-large"]
    values, n = vary(base, changes)
    ratio = fill_ratios(pack_values(values, n))
    frame = simulate_designs(base, changes)
    pick = np.flatnonzero((ratio <= FILL_RATIO) & (frame["separation_reason"] == "deceleration"))
    assert pick.size, "the subset has such a design"
    launcher = base.replace_many({k: float(v[pick[0]]) for k, v in changes.items()})
    result = simulate(launcher)
    assert result.solver["fast_pass"] is False
    assert (result.solver["rtol"], result.solver["atol"]) == tolerances("auto", "default")
    assert "Fast pass: not for this launch, solved again at rtol 1e-08" in summary_text(result)
    # the batch solved that design the same way: the same answer
    row = frame.iloc[pick[0]]
    assert row["launch_velocity"] == pytest.approx(result.summary.launch_velocity, rel=1e-12)


def test_fill_ratio_scales_as_its_definition():
    from uavlaunch.engine.fast_pass import fill_ratio, fill_ratios
    from uavlaunch.physics.packing import pack

    # fill time / run time: the fill time is inverse in the valve's flow, the
    # run time sqrt(2 x M / F) grows as the square root of the moving mass
    base = design_set(2)["isentropic"][0]
    r0 = fill_ratio(pack(base))
    double_valve = base.replace("valve.effective_area", 2 * base.valve.effective_area)
    assert fill_ratio(pack(double_valve)) == pytest.approx(r0 / 2, rel=1e-12)
    p = pack(base)
    from uavlaunch.physics import params as P

    p4 = p.copy()
    p4[P.MASS] *= 4.0
    assert fill_ratio(p4) == pytest.approx(r0 / 2, rel=1e-12)  # run time x 2
    # rows at once give the same as one by one
    rows = np.vstack([p, p4])
    assert np.array_equal(fill_ratios(rows), [fill_ratio(p), fill_ratio(p4)])


def test_fast_pass_rule():
    from uavlaunch.engine.fast_pass import FAST_MARGIN, accepted
    from uavlaunch.engine.integrators import ACC_MIN_DECEL, ACC_SEP_EVENT, N_ACC
    from uavlaunch.physics import params as P
    from uavlaunch.physics.dynamics import EV_DECELERATION, EV_RAIL_END, EV_STROKE_END
    from uavlaunch.physics.packing import pack

    p = pack(design_set(2)["isentropic"][0])
    scale = p[P.G] + 1.0

    def acc(event, margin):
        a = np.zeros(N_ACC)
        a[ACC_SEP_EVENT], a[ACC_MIN_DECEL] = event, margin * scale
        return a

    assert accepted(0, acc(EV_STROKE_END, 2 * FAST_MARGIN), p)
    assert accepted(0, acc(EV_RAIL_END, 2 * FAST_MARGIN), p)
    assert not accepted(0, acc(EV_STROKE_END, 0.5 * FAST_MARGIN), p)  # near a deceleration
    assert not accepted(0, acc(EV_DECELERATION, 0.0), p)
    assert not accepted(2, acc(EV_STROKE_END, 2 * FAST_MARGIN), p)  # did not separate
    # vectorised over a batch
    rows = np.stack([acc(EV_STROKE_END, 1.0), acc(EV_DECELERATION, 1.0)])
    batch = accepted(np.array([0, 0]), rows, np.stack([p, p]))
    assert batch.tolist() == [True, False]


def test_fast_tolerances_come_from_their_own_table_with_margin():
    for method, table in MEASURED_FAST.items():
        for name, target in ACCURACY_LEVELS.items():
            fast = fast_tolerances(method, name)
            assert fast is not None and fast[0] > tolerances(method, name)[0]
            assert dict(table)[fast[0]] * 2.0 <= target
            assert fast[1] == pytest.approx(fast[0] * ATOL_RATIO, rel=1e-12)
