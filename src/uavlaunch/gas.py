"""Ideal gas and compressible flow through a restriction (model.md section 2).

Pure functions, compiled by numba, shared by every integrator. Pressures are
absolute [Pa], temperatures [K], areas [m^2], mass flows [kg/s].
"""

import math

from numba import njit

# Above this pressure ratio the flow functions are continued by a straight
# line to zero at r = 1 (model.md section 2: the subsonic branch has an
# infinite slope at r -> 1, which would make the step size collapse).
R_LAMINAR = 0.999

# ISO 6358 reference state (ISO 6358-1 / model.md section 2)
RHO_REF = 1.185   # [kg/m^3]
T_REF = 293.15    # [K]


@njit(cache=True)
def critical_ratio(k):
    """Critical pressure ratio B = (2/(k+1))^(k/(k-1)) [-] (0.528 for k = 1.4)."""
    return (2.0 / (k + 1.0)) ** (k / (k - 1.0))


@njit(cache=True)
def _nozzle_flux(r, k, R, T_u):
    """Isentropic nozzle mass flux per unit area and upstream pressure [s/m].

    choked (r <= B): sqrt(k/(R T_u)) (2/(k+1))^((k+1)/(2(k-1)))
    subsonic:        sqrt(2k/((k-1) R T_u) (r^(2/k) - r^((k+1)/k)))
    """
    if r <= critical_ratio(k):
        return math.sqrt(k / (R * T_u)) * (2.0 / (k + 1.0)) ** ((k + 1.0) / (2.0 * (k - 1.0)))
    return math.sqrt(
        2.0 * k / ((k - 1.0) * R * T_u) * (r ** (2.0 / k) - r ** ((k + 1.0) / k))
    )


@njit(cache=True)
def nozzle_mass_flow(S, p_u, T_u, p_d, k, R):
    """Mass flow through an isentropic nozzle of effective area S = Cd*A [kg/s].

    Parameters: S [m^2]; p_u, T_u upstream stagnation pressure [Pa] and
    temperature [K]; p_d downstream pressure [Pa] (p_d <= p_u); k [-]; R [J/(kg K)].
    Returns (mdot [kg/s], choked [bool]).
    """
    r = p_d / p_u
    if r > R_LAMINAR:
        # linear tail through zero at r = 1, continuous at R_LAMINAR
        flux = _nozzle_flux(R_LAMINAR, k, R, T_u) * (1.0 - r) / (1.0 - R_LAMINAR)
        return S * p_u * flux, False
    return S * p_u * _nozzle_flux(r, k, R, T_u), r <= critical_ratio(k)


@njit(cache=True)
def _iso6358_factor(r, b, m):
    if r <= b:
        return 1.0
    return (1.0 - ((r - b) / (1.0 - b)) ** 2) ** m


@njit(cache=True)
def iso6358_mass_flow(C, b, m, p_u, T_u, p_d):
    """ISO 6358 mass flow [kg/s] from sonic conductance C [m^3/(s Pa)],
    critical ratio b [-] and subsonic index m [-].

    choked (r <= b): C rho_0 p_u sqrt(T_0/T_u)
    subsonic:        C rho_0 p_u sqrt(T_0/T_u) (1 - ((r-b)/(1-b))^2)^m
    Returns (mdot, choked).
    """
    r = p_d / p_u
    base = C * RHO_REF * p_u * math.sqrt(T_REF / T_u)
    if r > R_LAMINAR:
        return base * _iso6358_factor(R_LAMINAR, b, m) * (1.0 - r) / (1.0 - R_LAMINAR), False
    return base * _iso6358_factor(r, b, m), r <= b


@njit(cache=True)
def jet_speed(r, T_u, k, R, choked):
    """Jet speed at the valve throat [m/s] from the upstream stagnation
    temperature (model.md section 4): choked sqrt(2kRT_u/(k+1)), subsonic
    sqrt(2 cp T_u (1 - r^((k-1)/k)))."""
    if choked:
        return math.sqrt(2.0 * k * R * T_u / (k + 1.0))
    cp = k * R / (k - 1.0)
    return math.sqrt(max(0.0, 2.0 * cp * T_u * (1.0 - r ** ((k - 1.0) / k))))
