"""A bad geometry is rejected before simulating; a failed run says why and
never returns a number."""

import pytest

from uavlaunch import ConfigError, SimulationError, simulate


def test_cg_outside_wheelbase_is_rejected_before_simulating(pl40):
    launcher = pl40.replace_many({
        "shuttle.cg": [0.7, 0.05],
        "payload.parts": [{"name": "uav", "mass": 10.0, "cg": [0.9, 0.25]}],
    })
    with pytest.raises(ConfigError) as info:
        simulate(launcher)
    text = str(info.value)
    assert "shuttle.cg" in text and "0.8" in text and "lower rail" in text


def test_jamming_geometry_is_rejected(pl40):
    """A pull far above the wheels with a huge wheel radius and friction:
    no contact mode has all normals >= 0 at full pull."""
    launcher = pl40.replace_many({
        "shuttle.pull_point": [0.0, 3.0], "shuttle.wheel_radius": 0.19,
        "shuttle.static_friction": 2.0, "shuttle.kinetic_friction": 2.0,
    })
    with pytest.raises(ConfigError) as info:
        simulate(launcher)
    assert "shuttle.pull_point" in str(info.value)


def test_no_separation_before_t_max_fails_with_reason(pl40):
    with pytest.raises(SimulationError) as info:
        simulate(pl40.replace("solver.t_max", 0.01))
    err = info.value
    assert "no separation before solver.t_max" in err.reason
    assert err.time == pytest.approx(0.01) and err.stage == "sliding"
    assert 0 < err.state["shuttle_velocity"] < 25


def test_too_few_steps_fails_with_reason(pl40):
    with pytest.raises(SimulationError, match="max_steps"):
        simulate(pl40.replace("solver.max_steps", 50))


def test_rk4_step_that_breaks_the_gas_state_fails_with_reason(pl40):
    """dt = 10 ms empties the cylinder's 0.5 L head in one step."""
    with pytest.raises(SimulationError) as info:
        simulate(pl40.replace_many({"solver.method": "rk4", "solver.dt": 1e-2}))
    assert "non-positive" in info.value.reason and info.value.time == 0.0


def test_coarse_run_fails_the_energy_audit_instead_of_returning_a_number(pl40):
    """dt = 5 ms gives a launch velocity 0.6 % off, with an audit residual of
    ~1e-3 of E(0); the guard (default 1e-4) rejects it."""
    with pytest.raises(SimulationError, match="energy audit failed"):
        simulate(pl40.replace_many({"solver.method": "rk4", "solver.dt": 5e-3}))
    # the same run passes when the user accepts a coarser audit explicitly
    r = simulate(pl40.replace_many({"solver.method": "rk4", "solver.dt": 5e-3,
                                    "solver.max_energy_residual": 1e-2}))
    assert 1e-4 < abs(r.summary.energy_audit_residual) < 1e-2
