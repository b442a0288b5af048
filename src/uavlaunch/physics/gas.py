"""Ideal gas and compressible flow through a restriction (model.md section 2).

Pure functions, compiled by numba, shared by every integrator. Pressures are
absolute [Pa], temperatures [K], areas [m^2], mass flows [kg/s].

Each flow law exists once, in a form that takes its gas constants
precomputed (``nozzle_constants``) so the hot path does no repeated powers;
the plain forms (``nozzle_mass_flow``, ``iso6358_mass_flow``) wrap it.
"""

import math

from .kernel import kernel

# Above this pressure ratio the flow functions are continued by a straight
# line to zero at r = 1 (model.md section 2: the subsonic branch has an
# infinite slope at r -> 1, which would make the step size collapse).
R_LAMINAR = 0.999

# ISO 6358 reference state (ISO 6358-1 / model.md section 2)
RHO_REF = 1.185   # [kg/m^3]
T_REF = 293.15    # [K]


@kernel
def critical_ratio(k):
    """Critical pressure ratio B = (2/(k+1))^(k/(k-1)) [-] (0.528 for k = 1.4)."""
    return (2.0 / (k + 1.0)) ** (k / (k - 1.0))


@kernel
def choked_coefficient(k, R):
    """sqrt(k/R) (2/(k+1))^((k+1)/(2(k-1))) [s sqrt(K)/m]: a nozzle of effective
    area S passes S p_u c / sqrt(T_u) when choked (model.md section 2)."""
    return math.sqrt(k / R) * (2.0 / (k + 1.0)) ** ((k + 1.0) / (2.0 * (k - 1.0)))


@kernel
def nozzle_constants(k, R):
    """Constants of the isentropic nozzle law for gas (k, R):
    (1/k, B, choked coefficient sqrt(k/R) (2/(k+1))^((k+1)/(2(k-1))),
    subsonic coefficient sqrt(2k/((k-1)R)), tail coefficient = the subsonic
    flux at R_LAMINAR x sqrt(T_u) / (1 - R_LAMINAR))."""
    inv_k = 1.0 / k
    c_choked = choked_coefficient(k, R)
    c_sub = math.sqrt(2.0 * k / ((k - 1.0) * R))
    r1k = R_LAMINAR**inv_k
    c_tail = c_sub * math.sqrt(r1k * r1k - R_LAMINAR * r1k) / (1.0 - R_LAMINAR)
    return inv_k, critical_ratio(k), c_choked, c_sub, c_tail


@kernel
def nozzle_flow(S, p_u, T_u, p_d, inv_k, B, c_choked, c_sub, c_tail, jet):
    """Isentropic nozzle, effective area S = Cd*A [m^2] (model.md section 2):

    choked (r <= B): mdot = S p_u sqrt(k/(R T_u)) (2/(k+1))^((k+1)/(2(k-1)))
    subsonic:        mdot = S p_u sqrt(2k/((k-1) R T_u) (r^(2/k) - r^((k+1)/k)))
    r > R_LAMINAR:   linear in (1 - r) to zero at r = 1, continuous at R_LAMINAR

    with r = p_d / p_u <= 1 and the constants of :func:`nozzle_constants`.
    Returns (mdot [kg/s], choked, r^(1/k)). The power r^(1/k), the dearest
    operation of the hot path, is computed only where it is used: by the
    subsonic flow, and in the laminar tail by the jet speed when ``jet``
    (the inlet-jet force is on). Elsewhere (choked; the tail without the
    jet) it is 1.0, which jet_speed_from then never reads.
    """
    r = p_d / p_u
    root_T = math.sqrt(T_u)
    if r <= B:
        return S * p_u * c_choked / root_T, True, 1.0
    if r > R_LAMINAR:
        return S * p_u * c_tail * (1.0 - r) / root_T, False, r**inv_k if jet else 1.0
    r1k = r**inv_k
    return S * p_u * c_sub * math.sqrt(r1k * r1k - r * r1k) / root_T, False, r1k


@kernel
def nozzle_mass_flow(S, p_u, T_u, p_d, k, R):
    """Mass flow through an isentropic nozzle of effective area S = Cd*A.

    Parameters: S [m^2]; p_u, T_u upstream stagnation pressure [Pa] and
    temperature [K]; p_d downstream pressure [Pa] (p_d <= p_u); k [-]; R [J/(kg K)].
    Returns (mdot [kg/s], choked [bool]).
    """
    inv_k, B, c_choked, c_sub, c_tail = nozzle_constants(k, R)
    mdot, choked, _ = nozzle_flow(S, p_u, T_u, p_d, inv_k, B, c_choked, c_sub, c_tail, False)
    return mdot, choked


@kernel
def iso6358_factor(r, b, m):
    """Subsonic reduction (1 - ((r-b)/(1-b))^2)^m of ISO 6358 (1 when choked),
    continued linearly to zero above R_LAMINAR."""
    if r <= b:
        return 1.0
    if r > R_LAMINAR:
        return iso6358_factor(R_LAMINAR, b, m) * (1.0 - r) / (1.0 - R_LAMINAR)
    base = 1.0 - ((r - b) / (1.0 - b)) ** 2
    return math.sqrt(base) if m == 0.5 else base**m  # m = 0.5 is the usual index


@kernel
def iso6358_mass_flow(C, b, m, p_u, T_u, p_d):
    """ISO 6358 mass flow [kg/s] from sonic conductance C [m^3/(s Pa)],
    critical ratio b [-] and subsonic index m [-]:

    choked (r <= b): C rho_0 p_u sqrt(T_0/T_u)
    subsonic:        C rho_0 p_u sqrt(T_0/T_u) (1 - ((r-b)/(1-b))^2)^m
    Returns (mdot, choked).
    """
    r = p_d / p_u
    return C * RHO_REF * p_u * math.sqrt(T_REF / T_u) * iso6358_factor(r, b, m), r <= b


@kernel
def jet_speed_from(r1k, r, T_u, k, R, choked):
    """Jet speed at the valve throat [m/s] from the upstream stagnation
    temperature (model.md section 4): choked sqrt(2kRT_u/(k+1)), subsonic
    sqrt(2 cp T_u (1 - r^((k-1)/k))), with r1k = r^(1/k) given."""
    if choked:
        return math.sqrt(2.0 * k * R * T_u / (k + 1.0))
    cp = k * R / (k - 1.0)
    return math.sqrt(max(0.0, 2.0 * cp * T_u * (1.0 - r / r1k))) if r > 0.0 else 0.0


@kernel
def jet_speed(r, T_u, k, R, choked):
    """Jet speed at the valve throat [m/s] for pressure ratio r (see jet_speed_from)."""
    return jet_speed_from(r ** (1.0 / k), r, T_u, k, R, choked)
