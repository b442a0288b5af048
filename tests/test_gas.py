"""Valve flow laws (model.md section 2) against closed forms and their
required properties: continuity, reverse flow, the ISO 6358 form."""

import math

import numpy as np
import pytest

from uavlaunch.physics import params as P
from uavlaunch.physics.gas import (
    R_LAMINAR,
    critical_ratio,
    iso6358_mass_flow,
    jet_speed,
    nozzle_constants,
    nozzle_flow,
    nozzle_mass_flow,
)
from uavlaunch.physics.valve import opening_fraction, valve_flow

K, R, T0 = 1.4, 287.05, 293.15


def test_critical_ratio_of_air():
    assert critical_ratio(1.4) == pytest.approx(0.528282, abs=1e-6)


def test_choked_flow_closed_form():
    S, Pu = 1e-4, 1e6
    mdot, choked = nozzle_mass_flow(S, Pu, T0, 1e5, K, R)
    expected = S * Pu * math.sqrt(K / (R * T0)) * (2 / (K + 1)) ** ((K + 1) / (2 * (K - 1)))
    assert choked and mdot == pytest.approx(expected, rel=1e-14)
    # the textbook value for air: 0.0404 * S * P / sqrt(T) in SI
    assert mdot == pytest.approx(0.040418 * S * Pu / math.sqrt(T0), rel=1e-4)


def test_subsonic_flow_is_continuous_at_critical_and_tail_ratios():
    S, Pu = 1e-4, 1e6
    B = critical_ratio(K)
    for r0 in (B, R_LAMINAR):
        lo = nozzle_mass_flow(S, Pu, T0, Pu * (r0 - 1e-12), K, R)[0]
        hi = nozzle_mass_flow(S, Pu, T0, Pu * (r0 + 1e-12), K, R)[0]
        assert lo == pytest.approx(hi, rel=1e-8)
    assert nozzle_mass_flow(S, Pu, T0, Pu, K, R)[0] == 0.0


def test_subsonic_flow_monotone_in_downstream_pressure():
    r = np.linspace(0.0, 1.0, 2001)
    m = np.array([nozzle_mass_flow(1e-4, 1e6, T0, 1e6 * x, K, R)[0] for x in r])
    assert np.all(np.diff(m) <= 1e-15)


def test_iso6358_choked_and_subsonic():
    C, b, m_idx, Pu = 2e-8, 0.3, 0.5, 8e5
    choked = iso6358_mass_flow(C, b, m_idx, Pu, T0, 1e5)
    assert choked[1] and choked[0] == pytest.approx(C * 1.185 * Pu, rel=1e-14)
    r = 0.65
    sub = iso6358_mass_flow(C, b, m_idx, Pu, T0, r * Pu)[0]
    assert sub == pytest.approx(C * 1.185 * Pu * math.sqrt(1 - ((r - b) / (1 - b)) ** 2))


def valve_params(kind=0.0):
    p = np.zeros(P.N_PARAMS)
    p[P.K], p[P.R] = K, R
    _, p[P.B_CRIT], p[P.C_CHOKED], p[P.C_SUB], p[P.C_TAIL] = nozzle_constants(K, R)
    p[P.VALVE_KIND] = kind
    p[P.S_VALVE] = 1e-4
    p[P.C_VALVE], p[P.B_VALVE], p[P.M_VALVE] = 2e-8, 0.3, 0.5
    return p


@pytest.mark.parametrize("kind", [0.0, 1.0])
def test_reverse_flow_is_antisymmetric(kind):
    p = valve_params(kind)
    fwd = valve_flow(1.0, p, 8e5, 300.0, 5e5, 250.0)[0]
    rev = valve_flow(1.0, p, 5e5, 250.0, 8e5, 300.0)[0]
    assert fwd > 0 and rev == pytest.approx(-fwd, rel=1e-14)


def test_opening_ramp():
    p = valve_params()
    p[P.T_OPEN] = 0.02
    assert opening_fraction(0.0, p) == 0.0
    assert opening_fraction(0.005, p) == pytest.approx(0.25)
    assert opening_fraction(0.03, p) == 1.0
    half = valve_flow(0.01, p, 8e5, 300.0, 1e5, 300.0)[0]
    full = valve_flow(0.05, p, 8e5, 300.0, 1e5, 300.0)[0]
    assert half == pytest.approx(0.5 * full, rel=1e-14)


def test_jet_speed():
    # choked: the throat speed is the sonic speed at the throat temperature
    T_star = T0 * 2 / (K + 1)
    assert jet_speed(0.1, T0, K, R, True) == pytest.approx(math.sqrt(K * R * T_star))
    # subsonic jet speed from the isentropic energy equation, at r -> 1 it vanishes
    assert jet_speed(1.0, T0, K, R, False) == 0.0
    cp = K * R / (K - 1)
    assert jet_speed(0.8, T0, K, R, False) == pytest.approx(
        math.sqrt(2 * cp * T0 * (1 - 0.8 ** ((K - 1) / K))))


@pytest.mark.parametrize("r", [0.2, 0.7, 0.99, 0.9995, 0.99999])
def test_power_is_taken_only_where_it_is_used(r):
    """nozzle_flow's r^(1/k): exact (the library's power) wherever the flow
    or the jet speed uses it; in the laminar tail only for the jet, and the
    flow is the same either way (the hot path skips the power there)."""
    S, Pu = 1e-4, 1e6
    inv_k, B, c_ch, c_sub, c_tail = nozzle_constants(K, R)
    with_jet = nozzle_flow(S, Pu, T0, r * Pu, inv_k, B, c_ch, c_sub, c_tail, True)
    without = nozzle_flow(S, Pu, T0, r * Pu, inv_k, B, c_ch, c_sub, c_tail, False)
    assert with_jet[:2] == without[:2]
    if r <= B:  # choked: neither the flow nor the jet speed reads it
        assert with_jet[2] == without[2] == 1.0
    else:
        assert with_jet[2] == (r * Pu / Pu) ** inv_k
        assert without[2] == (with_jet[2] if r <= R_LAMINAR else 1.0)
