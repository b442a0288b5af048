"""Energy audit (model.md section 8) and the agreement of the two
integrators (section 7)."""

import numpy as np
import pytest

from conftest import frictionless_level, with_payload
from uavlaunch import simulate

TIGHT = {"solver.rtol": 1e-9, "solver.atol": 1e-9}


@pytest.mark.parametrize("mass", [10.0, 45.0])
@pytest.mark.parametrize("friction", ["pull-coupled", "gravity-only"])
def test_energy_audit_closes_on_reference_launcher(pl40, mass, friction):
    launcher = with_payload(pl40, mass).replace_many({**TIGHT, "model.friction": friction})
    r = simulate(launcher)
    assert abs(r.summary.energy_audit_residual) < 1e-7
    # the audit is an invariant along the whole run, not only at the end
    E0 = r.energy.initial_total
    assert np.max(np.abs(r.timeseries["energy_residual"])) < 1e-7 * E0
    # and it is not trivially zero: energy really moved between stores
    assert r.energy.final["payload_kinetic"] > 0.01 * E0
    assert r.energy.final["rail_friction"] > 0


def test_energy_audit_with_tackle_losses_and_inlet_momentum(pl40):
    """Efficiency < 1 and the paper's jet-momentum force: both appear as
    their own lines and the balance still closes."""
    launcher = pl40.replace_many({
        **TIGHT, "transmission.ratio": 2.0, "transmission.efficiency": 0.85,
        "transmission.cable_angle": "5 deg", "model.inlet_momentum": True,
        "cylinder.stroke": 1.0,
    })
    r = simulate(launcher)
    assert abs(r.summary.energy_audit_residual) < 1e-7
    assert r.energy.final["transmission_loss"] > 0
    assert r.energy.final["inlet_jet_work"] < 0  # a source of energy
    assert r.summary.separation_reason == "stroke-end"
    # piston travel = shuttle travel cos(beta) / n at the end of stroke; events
    # are located to 1e-10 of their natural size (here the travel)
    assert r.summary.separation_position == pytest.approx(2.0 / np.cos(np.radians(5)), rel=1e-9)


def test_energy_audit_on_verification_cases(pl40):
    cases = [
        frictionless_level(pl40, **{"tank.volume": 0.01, "valve.effective_area": 4e-3,
                                    "shuttle.mass": 990.0, **TIGHT}),
        pl40.replace_many({"valve.sonic_conductance": 1e-7, "valve.critical_ratio": 0.3,
                           "valve.opening_time": "20 ms", **TIGHT}),
    ]
    for launcher in cases:
        r = simulate(launcher)
        assert abs(r.summary.energy_audit_residual) < 1e-7


def test_energy_audit_detects_a_coarse_solution(pl40):
    """The audit measures integration error: a loose tolerance shows a
    larger residual than a tight one (so the check can fail)."""
    # the audit rule does not relax with rtol: allow this coarse run a coarse audit
    loose = simulate(pl40.replace_many({"solver.rtol": 1e-4, "solver.atol": 1e-4,
                                        "solver.max_energy_residual": 1e-2}))
    tight = simulate(pl40.replace_many(TIGHT))
    assert abs(loose.summary.energy_audit_residual) > 100 * abs(tight.summary.energy_audit_residual)


def test_rk4_converges_at_fourth_order_to_adaptive(pl40):
    """Launch velocity of fixed-step RK4 against the adaptive solution at
    rtol 1e-13 (whose own error, ~1e-11 m/s, is far below the RK4 errors
    used here, 1e-9 to 1e-8 m/s). A 2 L dead volume keeps the cylinder's fast
    time constant above RK4's stability limit for these steps; the
    reference launcher itself is measured in benchmarks/rk4_convergence.py."""
    launcher = pl40.replace("cylinder.dead_volume", 2e-3)
    ref = simulate(launcher.replace_many({"solver.rtol": 1e-13, "solver.atol": 1e-13}))
    dts = np.array([4e-4, 2e-4, 1e-4])
    errors = []
    for dt in dts:
        r = simulate(launcher.replace_many({"solver.method": "rk4", "solver.dt": dt}))
        assert r.summary.separation_reason == ref.summary.separation_reason
        errors.append(abs(r.summary.launch_velocity - ref.summary.launch_velocity))
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert 3.7 < slope < 4.5, (slope, errors)


def test_adaptive_tolerance_controls_the_error(pl40):
    ref = simulate(pl40.replace_many({"solver.rtol": 1e-13, "solver.atol": 1e-13})).summary
    for rtol, bound in [(1e-6, 1e-4), (1e-9, 1e-7)]:
        r = simulate(pl40.replace_many({"solver.rtol": rtol, "solver.atol": rtol})).summary
        assert abs(r.launch_velocity / ref.launch_velocity - 1) < bound


def test_results_are_reproducible(pl40):
    a = simulate(pl40)
    b = simulate(pl40)
    assert a.summary == b.summary
    assert a.timeseries.equals(b.timeseries)


def _dopri5_stages(f, t0, y0, h):
    """The seven DOPRI5 stages of a scalar ODE y' = f(t, y) and the 5th-order
    y1, from the engine's own tableau (engine/runge_kutta.py)."""
    from uavlaunch.engine.runge_kutta import _A, _C

    K = np.zeros((7, 1))
    K[0, 0] = f(t0, y0)
    for s in range(1, 7):
        ys = y0 + h * sum(_A[s, j] * K[j, 0] for j in range(s))
        K[s, 0] = f(t0 + _C[s] * h, ys)
    return K, ys  # the 7th stage is evaluated at y1 (first same as last)


def test_dopri5_dense_output_is_exact_for_a_quartic_and_of_order_5_otherwise():
    # the dense output of DOPRI5 is a continuous extension of order 4: exact
    # (to round-off) for a solution that is a polynomial of degree 4, and its
    # error on a smooth solution falls as h^5 (a 32-fold drop per halving)
    from uavlaunch.engine.runge_kutta import dopri5_dense

    t0, h = 0.3, 0.5
    K, y1 = _dopri5_stages(lambda t, y: 4 * t**3, t0, t0**4, h)
    out = np.zeros(1)
    for s in (0.0, 0.25, 0.5, 0.9, 1.0):
        dopri5_dense(np.array([t0**4]), np.array([y1]), K, h, s, out, 1)
        assert out[0] == pytest.approx((t0 + s * h) ** 4, abs=1e-14)

    def worst(h):
        K, y1 = _dopri5_stages(lambda t, y: -y, 0.0, 1.0, h)
        errors = []
        for s in np.linspace(0.05, 0.95, 19):
            dopri5_dense(np.array([1.0]), np.array([y1]), K, h, s, out, 1)
            errors.append(abs(out[0] - np.exp(-s * h)))
        return max(errors)

    assert worst(0.2) < 1e-6
    assert worst(0.2) / worst(0.1) > 20.0  # h^5: 32, with room for the constant


@pytest.mark.parametrize("h_lam", [0.5, 3.3, 12.0])
def test_dopri5_stiffness_estimate_is_h_lambda_on_a_linear_problem(h_lam):
    # engine/runge_kutta.py: dopri5_stiffness (auto's switch to Rodas4) reads
    # h |lambda| off stages 6 and 7 of the last step. For y' = lambda y the
    # stages are K_s = lambda Y_s, so K7 - K6 = lambda (y7 - y6) exactly and
    # the estimate must be h |lambda| to round-off, whatever the state's
    # nominal size (it scales both differences alike) and on the one state
    # that moves (the others have K = 0)
    from uavlaunch.engine.rosenbrock import N_WORK
    from uavlaunch.engine.runge_kutta import _A, _C, dopri5_stiffness

    lam, h, y0, n = -1.8e4, h_lam / 1.8e4, 2.0, 10
    K = np.zeros((N_WORK, n))
    for s in range(7):
        Y = y0 + h * sum(_A[s, j] * K[j, 3] for j in range(s))
        K[s, 3] = lam * Y
    assert _C[5] == _C[6] == 1.0  # both stages at t + h
    for size in (1.0, 1e5):
        inv_size = np.full(n, 1.0 / size)
        assert dopri5_stiffness(K, inv_size, n) == pytest.approx(h_lam, rel=1e-12)
    assert dopri5_stiffness(np.zeros((N_WORK, n)), np.ones(n), n) == 0.0  # y7 = y6: no estimate


def test_spectral_radius_of_the_jacobian_matches_its_eigenvalues():
    # engine/rosenbrock.py: spectral_radius (power iteration) guides auto's
    # way back from Rodas4 to DOPRI5; on states of a stiff launch (a 6.4 cm^2
    # valve: one eigenvalue of -1e3..-2e4 1/s far above the others) it must
    # find the largest |eigenvalue| of the Jacobian's dynamic block
    from uavlaunch.engine.integrators import METHOD_RODAS4, integrate
    from uavlaunch.engine.rosenbrock import N_WORK, jacobian, spectral_radius
    from uavlaunch.physics import params as P
    from uavlaunch.physics.dynamics import evaluate
    from uavlaunch.physics.packing import pack
    from uavlaunch.physics.variant import variant_of

    launcher = simulate_default_launcher().replace("valve.effective_area", 6.4e-4)
    p = pack(launcher)
    paper = variant_of(p)
    out = integrate(p, METHOD_RODAS4, 1e-6, 1e-8, 1e-6, 1.0, 10**5, False, True, np.inf, paper)
    T, Y, stage, mode = out[0], out[1], out[2], out[3]
    n = P.N_STATES
    K, J = np.zeros((N_WORK, n)), np.zeros((n, n))
    f0, aux = np.zeros(n), np.empty(P.N_AUX)
    checked = 0
    for k in range(0, len(T), 5):
        evaluate(T[k], Y[k], p, stage[k], mode[k], f0, aux, paper)
        J[:] = 0.0
        jacobian(T[k], Y[k], f0, p, stage[k], mode[k], J, K, aux, paper)
        eig = np.abs(np.linalg.eigvals(J[:6, :6]))
        if eig.max() > 10.0 * np.sort(eig)[-2]:  # one dominant eigenvalue
            assert spectral_radius(J, K, p, paper) == pytest.approx(eig.max(), rel=1e-6)
            checked += 1
    assert checked >= 5


def test_auto_goes_back_to_dopri5_when_the_launch_is_no_longer_stiff():
    # the same stiff launch: auto switches to Rodas4 while the pressures
    # equalise through the large valve and back to DOPRI5 near the end of
    # the stroke (two switches), so it needs fewer f evaluations than Rodas4
    # alone, with the same answer to the accuracy's promise; the reference
    # launcher (stiff only mildly, never 15 steps in a row) stays explicit
    from uavlaunch.config.accuracy import ACCURACY_LEVELS

    assert simulate(simulate_default_launcher()).solver["method_switches"] == 0
    launcher = simulate_default_launcher().replace("valve.effective_area", 6.4e-4)
    auto = simulate(launcher)
    assert auto.solver["method_switches"] == 2
    rodas4 = simulate(launcher.replace("solver.method", "rodas4"))
    assert rodas4.solver["method_switches"] == 0
    tight = simulate(launcher.replace_many({"solver.method": "rodas4", "solver.rtol": 1e-12,
                                            "solver.atol": 1e-14}))
    assert auto.solver["function_evaluations"] < 0.9 * rodas4.solver["function_evaluations"]
    v = tight.summary.launch_velocity
    assert abs(auto.summary.launch_velocity / v - 1.0) <= ACCURACY_LEVELS["default"]


def simulate_default_launcher():
    """The reference launcher (examples/pl40_class.toml) at the default method
    and accuracy: its pinned method and tolerances removed."""
    from conftest import EXAMPLES
    from uavlaunch import load_config
    from uavlaunch.config.launcher import launcher_from_dict

    data = load_config(EXAMPLES / "pl40_class.toml").model_dump(exclude_none=True)
    for key in ("method", "rtol", "atol"):
        data["solver"].pop(key, None)
    return launcher_from_dict(data)
