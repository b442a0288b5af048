"""Property tests of the shuttle's contact mechanics (model.md section 6)
over random geometries, checked against force and moment balances written
independently of contact.solve_contact (vector cross products about the CG)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uavlaunch.physics import params as P
from uavlaunch.physics.contact import (
    select_mode,
    select_mode_ext,
    solve_contact,
    solve_contact_ext,
    station_side,
)
from uavlaunch.physics.dynamics import _pull_only, shuttle_contact, shuttle_mode
from uavlaunch.physics.packing import pack

geometry = st.fixed_dictionaries(
    {
        "M": st.floats(1.0, 200.0),
        "x_B": st.floats(0.1, 1.0),
        "x_cg_frac": st.floats(0.05, 0.95),   # CG between the wheel stations
        "y_cg": st.floats(-0.1, 0.5),
        "r": st.floats(0.005, 0.05),
        "beta": st.floats(0.0, 0.5),
        "x_F": st.floats(-0.2, 1.0),
        "y_F": st.floats(-0.2, 0.2),
        "theta": st.floats(-0.3, 0.6),
        "mu": st.floats(0.0, 0.3),
        "T": st.floats(0.0, 2e4),
    }
)
G = 9.80665


def args(d, T=None, mu=None):
    return (
        d["mu"] if mu is None else mu, False, d["M"], d["x_cg_frac"] * d["x_B"], d["y_cg"],
        d["x_B"], d["r"], d["T"] if T is None else T, d["beta"], d["x_F"], d["y_F"], G,
        d["theta"],
    )


def balance_residual(d, mode, a, N1, N2, F1, F2):
    """Residuals of Newton's law for the rigid, non-rotating shuttle:
    sum F = M a e_x, and sum of moments about the CG = 0."""
    M, x_B, r = d["M"], d["x_B"], d["r"]
    cg = np.array([d["x_cg_frac"] * x_B, d["y_cg"]])
    forces, points = [], []
    for i, (N, F, x) in enumerate(((N1, F1, 0.0), (N2, F2, x_B))):
        n = station_side(mode, i)
        forces.append(np.array([-F, n * N]))  # friction opposes forward sliding
        points.append(np.array([x, -n * r]))
    T, b = d["T"], d["beta"]
    forces.append(T * np.array([math.cos(b), -math.sin(b)]))
    points.append(np.array([d["x_F"], d["y_F"]]))
    forces.append(M * G * np.array([-math.sin(d["theta"]), -math.cos(d["theta"])]))
    points.append(cg)
    total = sum(forces)
    moment = sum((p - cg)[0] * f[1] - (p - cg)[1] * f[0] for p, f in zip(points, forces,
                                                                          strict=True))
    scale = M * G + T
    return (
        abs(total[0] - M * a) / scale,
        abs(total[1]) / scale,
        abs(moment) / (scale * (x_B + 1.0)),
    )


@settings(max_examples=300, deadline=None)
@given(geometry)
def test_selected_mode_has_non_negative_normals_and_balances(d):
    mode = select_mode(0, *args(d))
    if mode < 0:
        return  # jammed: reported as an error by the simulator, tested elsewhere
    a, N1, N2, F1, F2 = solve_contact(mode, *args(d))
    tol = 1e-9 * (d["M"] * G + d["T"] + 1.0)
    assert N1 >= -tol and N2 >= -tol
    assert F1 == d["mu"] * N1 and F2 == d["mu"] * N2
    for res in balance_residual(d, mode, a, N1, N2, F1, F2):
        assert res < 1e-12


@settings(max_examples=300, deadline=None)
@given(geometry, st.floats(0.0, 2e4), st.integers(0, 3))
def test_every_mode_balances_forces_and_moments(d, T2, mode):
    """Each mode's solution satisfies the balances, valid or not; a mode
    without a unique solution (the friction wedge, e.g. station A on the
    upper rail with 2 mu y_cg = x_B) is reported as NaN, and only then."""
    a, N1, N2, F1, F2 = solve_contact(mode, *args(d))
    if math.isnan(a):
        # the 3 x 3 system of model.md section 6 in (a, N_A, N_B), written out
        # here: x-force, y-force, moment about station A's wheel centre
        M, mu, x_B, r, y_cg = d["M"], d["mu"], d["x_B"], d["r"], d["y_cg"]
        n1, n2 = station_side(mode, 0), station_side(mode, 1)
        system = np.array([[M, mu, mu], [0.0, n1, n2],
                           [M * y_cg, -mu * r * n1, x_B * n2 - mu * r * n2]])
        assert abs(np.linalg.det(system)) <= 2e-9 * M * x_B
        return
    for res in balance_residual(d, mode, a, N1, N2, F1, F2):
        assert res < 1e-12


@settings(max_examples=300, deadline=None)
@given(geometry, st.floats(0.0, 2e4), st.integers(0, 3))
def test_friction_and_acceleration_affine_in_pull_within_a_mode(d, T2, mode):
    T1 = d["T"]
    Tm = 0.5 * (T1 + T2)
    s1 = solve_contact(mode, *args(d, T=T1))
    s2 = solve_contact(mode, *args(d, T=T2))
    sm = solve_contact(mode, *args(d, T=Tm))
    scale = d["M"] * G + max(T1, T2) + 1.0
    for k in range(5):  # a, N_A, N_B, F_A, F_B
        mid = 0.5 * (s1[k] + s2[k])
        assert abs(sm[k] - mid) <= 1e-12 * scale * (1.0 if k else 1.0 / d["M"])


@settings(max_examples=200, deadline=None)
@given(geometry)
def test_gravity_only_friction_is_independent_of_pull(d):
    out = solve_contact(0, d["mu"], True, *args(d)[2:])
    a, N1, N2, F1, F2 = out
    expected = d["mu"] * d["M"] * G * math.cos(d["theta"])
    assert math.isclose(F1 + F2, expected, rel_tol=1e-12, abs_tol=1e-12)
    # and the normals still balance y-forces
    n1, n2 = station_side(0, 0), station_side(0, 1)
    by = d["T"] * math.sin(d["beta"]) + d["M"] * G * math.cos(d["theta"])
    assert math.isclose(n1 * N1 + n2 * N2, by, rel_tol=1e-10, abs_tol=1e-9)
    # and the whole body balances: forces and moments about the CG, with the
    # friction at the lower rail's height (mode 0), to round-off
    assert max(balance_residual(d, 0, *out)) < 1e-12


def test_mode_is_kept_while_valid():
    """No chatter: a valid current mode is kept even if another is valid too
    (with mu = 0 and N_B = 0 exactly both B sides are valid)."""
    d = dict(M=10.0, x_B=0.4, x_cg_frac=0.5, y_cg=0.0, r=0.01, beta=0.0, x_F=0.2,
             y_F=0.0, theta=0.0, mu=0.0, T=0.0)
    assert select_mode(0, *args(d)) == 0
    # a pull below the CG line with the CG high lifts the front wheel
    d.update(y_cg=0.3, y_F=-0.1, T=2000.0)
    assert select_mode(0, *args(d)) == 2


def test_the_launcher_level_contact_calls_agree_with_the_solve(pl40):
    # solve_contact_ext is inlined into its compiled callers, which must pass
    # its arguments written out (numba inlines no call with *args): each
    # launcher-level wrapper compiles and gives the solve's own numbers
    # (called here from Python with the same inputs)
    p = pack(pl40)
    for T in (0.0, 800.0, 4000.0):
        inputs = _pull_only(p, T)
        for mu in (p[P.MU_S], p[P.MU_K]):
            for mode in range(4):
                np.testing.assert_array_equal(shuttle_contact(p, mode, mu, T),
                                              solve_contact_ext(mode, mu, *inputs))
            assert shuttle_mode(p, 0, mu, T) == select_mode_ext(0, mu, *inputs)
