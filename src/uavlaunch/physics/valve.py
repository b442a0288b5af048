"""The valve between tank and cylinder (model.md section 2).

Flow runs from the higher to the lower pressure with upstream stagnation
properties, so reverse flow is handled; the flow area follows the opening law.
"""

import math

from numba import njit

from . import params as P
from .gas import iso6358_mass_flow, jet_speed_from, nozzle_flow
from .kernel import kernel
from .variant import param


@kernel
def _ramp(s, law):
    """Opening law on the normalised time s in [0, 1]: linear, or smooth
    (smoothstep 3s^2 - 2s^3: zero slope at both ends, model.md section 11.2)."""
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return 1.0
    if law == 1.0:
        return s * s * (3.0 - 2.0 * s)
    return s


@kernel
def opening_fraction(t, p, paper=None):
    """Fraction of the full flow area open at time t [-] (model.md sections 2
    and 11.2): it starts to open after the delay, opens over the opening
    time by the opening law (instantly when that is 0) and, once the closing
    command time is passed (if it is > 0), closes by the same law over the
    closing time. (``paper``: see physics/variant.py.)"""
    law = param(paper, p, P.VALVE_LAW, 0.0)
    t_open = p[P.T_OPEN]
    s = t - param(paper, p, P.T_DELAY, 0.0)
    if t_open > 0.0:
        frac = _ramp(s / t_open, law)
    else:
        frac = 1.0 if s >= 0.0 else 0.0
    t_close_at = param(paper, p, P.T_CLOSE, math.inf)
    s = t - t_close_at
    if t_close_at > 0.0 and s >= 0.0:  # T_CLOSE <= 0 or inf: never closes
        t_close = p[P.T_CLOSING]
        frac *= 1.0 - (_ramp(s / t_close, law) if t_close > 0.0 else 1.0)
    return frac


@kernel
def valve_moving(t, p, paper=None):
    """True while the opening fraction changes with time (opening or closing)."""
    t0 = param(paper, p, P.T_DELAY, 0.0)
    if t0 <= t < t0 + p[P.T_OPEN]:
        return True
    t1 = param(paper, p, P.T_CLOSE, math.inf)
    return 0.0 < t1 <= t < t1 + p[P.T_CLOSING]


@njit(cache=True, inline="always", error_model="numpy")
def valve_flow(t, p, P_t, T_t, P_c, T_c, paper=None):
    """Signed valve mass flow, + from tank to cylinder [kg/s].

    Returns (mdot, choked, jet speed [m/s], opening fraction). Inlined where
    it is called (the model function: a call less per evaluation, about
    10 % of it; docs/engine.md, "No reference counting on the hot path").
    """
    frac = opening_fraction(t, p, paper)
    if P_t >= P_c:
        p_u, T_u, p_d, sign = P_t, T_t, P_c, 1.0
    else:
        p_u, T_u, p_d, sign = P_c, T_c, P_t, -1.0
    k = p[P.K]
    jet = p[P.INLET_MOMENTUM] != 0.0
    if p[P.VALVE_KIND] == 0.0:
        mdot, choked, r1k = nozzle_flow(
            frac * p[P.S_VALVE], p_u, T_u, p_d, 1.0 / k, p[P.B_CRIT], p[P.C_CHOKED],
            p[P.C_SUB], p[P.C_TAIL], jet,
        )
    else:
        mdot, choked = iso6358_mass_flow(
            frac * p[P.C_VALVE], p[P.B_VALVE], p[P.M_VALVE], p_u, T_u, p_d
        )
        r1k = (p_d / p_u) ** (1.0 / k) if jet else 1.0
    v_jet = 0.0
    if jet:
        v_jet = jet_speed_from(r1k, p_d / p_u, T_u, k, p[P.R], choked)
    return sign * mdot, choked, v_jet, frac
