"""The valve between tank and cylinder (model.md section 2).

Flow runs from the higher to the lower pressure with upstream stagnation
properties, so reverse flow is handled; the flow area follows the opening law.
"""

from numba import njit

from . import params as P
from .gas import iso6358_mass_flow, jet_speed_from, nozzle_flow


@njit(cache=True)
def opening_fraction(t, p):
    """Fraction of the full flow area open at time t [-]: a linear ramp over
    the opening time, instantaneous when it is 0."""
    t_open = p[P.T_OPEN]
    if t_open <= 0.0 or t >= t_open:
        return 1.0
    if t <= 0.0:
        return 0.0
    return t / t_open


@njit(cache=True)
def valve_flow(t, p, P_t, T_t, P_c, T_c):
    """Signed valve mass flow, + from tank to cylinder [kg/s].

    Returns (mdot, choked, jet speed [m/s], opening fraction).
    """
    frac = opening_fraction(t, p)
    if P_t >= P_c:
        p_u, T_u, p_d, sign = P_t, T_t, P_c, 1.0
    else:
        p_u, T_u, p_d, sign = P_c, T_c, P_t, -1.0
    k = p[P.K]
    if p[P.VALVE_KIND] == 0.0:
        mdot, choked, r1k = nozzle_flow(
            frac * p[P.S_VALVE], p_u, T_u, p_d, 1.0 / k, p[P.B_CRIT], p[P.C_CHOKED],
            p[P.C_SUB], p[P.C_TAIL],
        )
    else:
        mdot, choked = iso6358_mass_flow(
            frac * p[P.C_VALVE], p[P.B_VALVE], p[P.M_VALVE], p_u, T_u, p_d
        )
        r1k = (p_d / p_u) ** (1.0 / k) if p[P.INLET_MOMENTUM] != 0.0 else 1.0
    v_jet = 0.0
    if p[P.INLET_MOMENTUM] != 0.0:
        v_jet = jet_speed_from(r1k, p_d / p_u, T_u, k, p[P.R], choked)
    return sign * mdot, choked, v_jet, frac
