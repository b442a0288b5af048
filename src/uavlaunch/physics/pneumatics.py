"""Tank and cylinder gas volumes, adiabatic (model.md sections 3 and 4).

Each volume is described by its gas mass m [kg] and absolute pressure P [Pa];
the temperature follows from the ideal gas law T = P V / (m R).
"""

from .kernel import kernel


@kernel
def gas_temperature(P, V, m, R):
    """Ideal-gas temperature T = P V / (m R) [K]."""
    return P * V / (m * R)


@kernel
def tank_pressure_rate(mdot, T_u, V_t, k, R):
    """dP_t/dt = -k R T_u mdot / V_t [Pa/s] (section 3), mdot + leaving the
    tank, T_u the temperature of the gas crossing the valve."""
    return -k * R * T_u * mdot / V_t


@kernel
def cylinder_pressure_rate(mdot, T_u, P_c, V_c, A_p, v_p, k, R):
    """dP_c/dt = (k R T_u mdot - k P_c A_p v_p) / V_c [Pa/s] (section 4)."""
    return (k * R * T_u * mdot - k * P_c * A_p * v_p) / V_c


@kernel
def internal_energy(P, V, k):
    """Internal energy of an ideal gas volume, U = P V / (k - 1) [J] (section 8)."""
    return P * V / (k - 1.0)
