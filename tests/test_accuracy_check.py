"""The accuracy check (engine/accuracy_check.py, docs/engine.md): a launch
the measured contract does not cover (a physics option on, or tolerances
given by hand) is solved again 10 times tighter, and its answers keep the
promise of ``solver.accuracy`` or the run says it could not (issue #10).

Every accuracy here is compared with an independent tight reference:
Rodas4 at rtol 1e-12, atol 1e-14 (given by hand, so the reference is not
itself tightened). Its own error is below 1e-10 on these launches
(benchmarks/accuracy_options.py compares it with the unchecked solves), far
below the promises checked (1e-6 and 1e-8).
"""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from uavlaunch import SimulationError, load_config, simulate
from uavlaunch.config.accuracy import ACCURACY_LEVELS
from uavlaunch.engine.batch import simulate_designs

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "pl40_class.toml"
sys.path.insert(0, str(ROOT / "benchmarks"))

from design_set import base_launchers, design_set  # noqa: E402

OPTIONS = ("hose", "valve_timing", "heat_transfer", "piston", "rod_side",
           "transmission_inertia", "cable_elasticity", "cable_geometry", "aero", "brake")
ALL_ON = {f"model.{o}.enabled": True for o in OPTIONS}
REFERENCE = {"solver.method": "rodas4", "solver.rtol": 1e-12, "solver.atol": 1e-14}


def _relative_error(result, reference):
    s, r = result.summary, reference.summary
    return max(abs(s.launch_velocity / r.launch_velocity - 1.0),
               abs(s.separation_time / r.separation_time - 1.0))


@pytest.fixture(scope="module")
def weak_all_options():
    """The issue's case: every option on and a 5.6234 mm^2 valve (a 0.44 m/s
    launch), at the default method and accuracy."""
    return base_launchers()["isentropic"].replace_many(
        {**ALL_ON, "valve.effective_area": 5.6234e-6})


@pytest.mark.parametrize("method", ["auto", "rodas4", "dopri5"])
@pytest.mark.parametrize("accuracy", ["default", "tight"])
def test_all_options_on_keep_the_promise(weak_all_options, accuracy, method):
    # unchecked, Rodas4 missed "default" here (3.2e-6) and DOPRI5 too (1.5e-6)
    launcher = weak_all_options.replace_many({"solver.accuracy": accuracy,
                                              "solver.method": method})
    result = simulate(launcher)
    reference = simulate(weak_all_options.replace_many(REFERENCE))
    assert _relative_error(result, reference) <= ACCURACY_LEVELS[accuracy]
    check = result.solver["accuracy_check"]
    assert check["met"] and check["estimate"] * 2.0 <= ACCURACY_LEVELS[accuracy]
    assert not any("estimated error" in w for w in result.summary.warnings)


def test_elastic_piston_is_controlled_on_the_scale_of_the_cable_stretch(weak_all_options):
    # the reproducer: the example's pinned Rodas4 rtol = atol = 1e-8.
    # With the stroke and the shuttle's speed scale for the piston's states the
    # launch velocity was off by 9.4e-5; on the stretch's scale it is 1.4e-6 (about 100 x rtol, what
    # atol = rtol gives on the paper model too, config/accuracy.py). 1e-5
    # bounds that with room and fails on the old scale.
    pinned = {"solver.method": "rodas4", "solver.rtol": 1e-8, "solver.atol": 1e-8}
    result = simulate(weak_all_options.replace_many(pinned))
    reference = simulate(weak_all_options.replace_many(REFERENCE))
    assert _relative_error(result, reference) <= 1e-5


def test_hand_given_tolerances_too_loose_for_the_launcher_say_so(weak_all_options):
    # rtol = atol = 1e-6 on this launch: an error of about 6e-5 (it was the
    # issue's 9.4e-5 at 1e-8 before the piston's own error scale)
    loose = simulate(weak_all_options.replace_many({"solver.rtol": 1e-6, "solver.atol": 1e-6}))
    reference = simulate(weak_all_options.replace_many(REFERENCE))
    error = _relative_error(loose, reference)
    check = loose.solver["accuracy_check"]
    assert error > 1e-6 and not check["met"] and not check["tightened"]
    # the estimate is the change to a 10x tighter solve: the same order as the error
    assert error / 10 < check["estimate"] < error * 10
    assert any("estimated error" in w and "too loose" in w for w in loose.summary.warnings)


def test_paper_model_at_an_accuracy_level_is_not_checked():
    result = simulate(base_launchers()["isentropic"])
    assert result.solver["accuracy_check"] is None


def test_an_unconfirmable_accuracy_fails_the_run(weak_all_options, monkeypatch):
    import uavlaunch.engine.accuracy_check as accuracy_check

    monkeypatch.setattr(accuracy_check, "CHECK_FLOOR", 1.0)  # no check solve is allowed
    with pytest.raises(SimulationError, match="accuracy check could not confirm"):
        simulate(weak_all_options)


def test_a_tolerance_that_misses_the_promise_is_tightened():
    # design 3 of the ISO 6358 group of the fixed set with an elastic cable:
    # the default accuracy's rtol 1e-8 changes its answers by more than
    # 5e-7 at 1e-9, so the check tightens the solve until the change is small
    base, changes = design_set(40)["iso6358"]
    launcher = base.replace_many({"model.cable_elasticity.enabled": True,
                                  **{k: float(v[3]) for k, v in changes.items()}})
    result = simulate(launcher)
    reference = simulate(launcher.replace_many(REFERENCE))
    check = result.solver["accuracy_check"]
    assert check["tightened"] and check["met"]
    assert result.solver["rtol"] < launcher.solver.tolerances()[0]
    assert _relative_error(result, reference) <= ACCURACY_LEVELS["default"]
    # without the check (the same tolerances given by hand) the promise fails
    rtol, atol = launcher.solver.tolerances()
    plain = simulate(launcher.replace_many({"solver.rtol": rtol, "solver.atol": atol}))
    assert _relative_error(plain, reference) > ACCURACY_LEVELS["default"]


@pytest.mark.parametrize("option", ["cable_elasticity", "rod_side", "valve_timing"])
def test_a_sweep_with_an_option_on_keeps_the_promise(option):
    designs = design_set(12)
    frames, refs = [], []
    for base, changes in designs.values():
        on = base.replace(f"model.{option}.enabled", True)
        frames.append(simulate_designs(on, changes))
        refs.append(simulate_designs(on.replace_many(REFERENCE), changes))
    frame, ref = pd.concat(frames), pd.concat(refs)
    ok = (ref["status"] == "ok").to_numpy()
    assert ok.sum() >= 8
    assert (frame["status"].astype(str).to_numpy()[ok] == "ok").all()
    error = np.maximum(
        np.abs(frame["launch_velocity"].to_numpy()[ok] / ref["launch_velocity"].to_numpy()[ok]
               - 1.0),
        np.abs(frame["separation_time"].to_numpy()[ok] / ref["separation_time"].to_numpy()[ok]
               - 1.0))
    assert error.max() <= ACCURACY_LEVELS["default"]


@pytest.mark.parametrize("method", ["auto", "rodas4", "dopri5"])
@pytest.mark.parametrize("rtol", [1e-7, 1e-9, 1e-10, 1e-11])
def test_frictionless_breakaway_with_valve_timing_does_not_chatter(method, rtol):
    # issue #10: a frictionless shuttle breaks away at a located instant
    # where its acceleration is zero to round-off; it used to stick again
    # at once and break away again, without end ("too many events")
    changes = {"model.valve_timing.enabled": True, "shuttle.static_friction": 0.0,
               "shuttle.kinetic_friction": 0.0}
    base = load_config(EXAMPLE).replace_many(changes)
    result = simulate(base.replace_many({"solver.method": method, "solver.rtol": rtol,
                                         "solver.atol": rtol * 1e-2}))
    reference = simulate(base.replace_many(REFERENCE))
    # atol = rtol / 100 as solver.accuracy sets it: the answer error is
    # 10-40 x rtol (config/accuracy.py), so 100 x rtol bounds it
    assert _relative_error(result, reference) <= 100 * rtol
    names = [e.name for e in result.events]
    assert names.count("breakaway") == 1
