"""Wall heat transfer of the tank and cylinder gas (model.md section 11.3).

The walls are thick enough to stay at a constant temperature T_w during a
launch; the heat flow into the gas is Qdot = h A (T_w - T). The coefficient h
is a constant given by the user, or follows a turbulent natural-convection
correlation, Nu = 0.10 Ra^(1/3) (McAdams, Heat Transmission, 1954, for
vertical surfaces at Ra > 1e9, as quoted in Incropera & DeWitt, Fundamentals
of Heat and Mass Transfer, section 9.6). With the 1/3 power the length
scale cancels:

    h = 0.10 k_air (g beta |T_w - T| rho^2 c_p / (mu k_air))^(1/3)

with beta = 1/T_film, T_film = (T_w + T)/2, and the gas density rho = P/(R T).
Natural convection is a lower bound during a launch, when the inflowing jet
stirs the gas; it is the quiescent-gas limit.
"""


from .kernel import kernel

# air at about 300 K (Incropera & DeWitt, Table A.4)
K_AIR = 0.0263     # thermal conductivity [W/(m K)]
MU_AIR = 1.846e-5  # dynamic viscosity [Pa s]
NUSSELT_C = 0.10   # Nu = C Ra^(1/3), turbulent natural convection


@kernel
def natural_convection_h(T, T_w, P, R, cp, g):
    """Natural-convection coefficient h [W/(m^2 K)] for gas at temperature
    T [K] and pressure P [Pa] against a wall at T_w [K] (module docstring)."""
    dT = abs(T_w - T)
    if dT == 0.0 or g <= 0.0:
        return 0.0
    rho = P / (R * T)
    beta = 2.0 / (T_w + T)
    return NUSSELT_C * K_AIR * (g * beta * dT * rho * rho * cp / (MU_AIR * K_AIR)) ** (1.0 / 3.0)


@kernel
def wall_heat_flow(kind, h_const, area, T, T_w, P, R, cp, g):
    """Heat flow from the wall into the gas [W]: 0 when kind is 0
    (adiabatic), h A (T_w - T) with the constant h (kind 1) or the
    natural-convection h (kind 2)."""
    if kind == 0.0:
        return 0.0
    h = h_const if kind == 1.0 else natural_convection_h(T, T_w, P, R, cp, g)
    return h * area * (T_w - T)
