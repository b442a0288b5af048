"""The launcher's equations of motion, written once (model.md sections 2-8).

:func:`evaluate` maps (t, state, parameters, stage, contact mode) to the
state derivative and the auxiliary outputs (flows, forces, normal forces).
Every integrator, the event functions and the time-series post-processing
call it, so no equation exists twice.
"""


from numba import njit

from . import params as P
from .contact import select_mode, solve_contact_cs
from .gas import R_LAMINAR, critical_ratio
from .pneumatics import cylinder_pressure_rate, gas_temperature, internal_energy, tank_pressure_rate
from .transmission import (
    cable_tension,
    piston_position,
    piston_speed,
    shuttle_travel_at_stroke_end,
)
from .valve import valve_flow

# events (model.md section 7): index into the event-function vector
EV_VALVE_OPEN = 0
EV_BREAKAWAY = 1
EV_CONTACT_A = 2
EV_CONTACT_B = 3
EV_STICK = 4
EV_DECELERATION = 5
EV_STROKE_END = 6
EV_RAIL_END = 7
# valve flow-regime boundaries of the pressure ratio q = P_c / P_t, crossed in
# either direction (each a pair of event functions, +(q - q_j) and -(q - q_j)):
# choked/subsonic, the laminar tail, flow reversal, the reverse laminar tail.
# The flow function is not smooth there, so a step must not straddle them.
EV_FLOW_REGIME = 8
N_FLOW_BOUNDARIES = 4
N_EVENTS = EV_FLOW_REGIME + 2 * N_FLOW_BOUNDARIES
# not an event function: a mode chosen anew after an unlocated contact change
EV_MODE_RESELECT = N_EVENTS


@njit(cache=True)
def shuttle_contact(p, mode, mu, T):
    """solve_contact for this launcher's geometry at cable tension T [N]."""
    return solve_contact_cs(
        mode, mu, p[P.FRICTION_MODEL] == 1.0, p[P.MASS], p[P.X_CG], p[P.Y_CG], p[P.X_B],
        p[P.R_WHEEL], T, p[P.COS_BETA], p[P.SIN_BETA], p[P.X_F], p[P.Y_F], p[P.G],
        p[P.COS_THETA], p[P.SIN_THETA],
    )


@njit(cache=True)
def shuttle_mode(p, current, mu, T):
    """select_mode for this launcher's geometry at cable tension T [N]."""
    return select_mode(
        current, mu, p[P.FRICTION_MODEL] == 1.0, p[P.MASS], p[P.X_CG], p[P.Y_CG], p[P.X_B],
        p[P.R_WHEEL], T, p[P.BETA], p[P.X_F], p[P.Y_F], p[P.G], p[P.THETA],
    )


@njit(cache=True)
def evaluate(t, y, p, stage, mode, dy, aux):
    """Fill dy (state derivative) and aux (auxiliary outputs, params.AX_*)."""
    k = p[P.K]
    R = p[P.R]
    V_t = p[P.V_T]
    A_p = p[P.A_P]
    n = p[P.RATIO]
    eta = p[P.ETA]
    P_t = y[P.S_PT]
    P_c = y[P.S_PC]
    x = y[P.S_X]
    v = y[P.S_V]

    # gas (sections 2-4)
    x_p = piston_position(x, n, p[P.COS_BETA])
    V_c = p[P.V_0] + A_p * x_p
    T_t = gas_temperature(P_t, V_t, y[P.S_MT], R)
    T_c = gas_temperature(P_c, V_c, y[P.S_MC], R)
    mdot, choked, v_jet, frac = valve_flow(t, p, P_t, T_t, P_c, T_c)
    T_u = T_t if mdot >= 0.0 else T_c

    # piston and cable (sections 4, 5); the paper's inlet-momentum option
    F_jet = 0.0
    if p[P.INLET_MOMENTUM] != 0.0 and mdot > 0.0:
        F_jet = mdot * v_jet * p[P.COS_PHI]
    F_p = (P_c - p[P.P_ATM]) * A_p + F_jet
    T = cable_tension(F_p, n, eta)

    # shuttle on the rail (section 6)
    if stage == P.STAGE_SLIDING:
        a, N1, N2, F1, F2 = shuttle_contact(p, mode, p[P.MU_K], T)
        a_s = a
        v_p = piston_speed(v, n, p[P.COS_BETA])
        dx = v
    else:
        # held: impending slip with mu_s decides breakaway; the friction
        # carries what the pull exceeds of the slope force (the rear stop
        # takes the rest), shared in proportion to the normals
        a_s, N1, N2, F1, F2 = shuttle_contact(p, mode, p[P.MU_S], T)
        a = 0.0
        v_p = 0.0
        dx = 0.0
        need = max(0.0, T * p[P.COS_BETA] - p[P.MASS] * p[P.G] * p[P.SIN_THETA])
        total = N1 + N2
        F1 = need * N1 / total if total > 0.0 else 0.5 * need
        F2 = need - F1

    dy[P.S_MT] = -mdot
    dy[P.S_PT] = tank_pressure_rate(mdot, T_u, V_t, k, R)
    dy[P.S_MC] = mdot
    dy[P.S_PC] = cylinder_pressure_rate(mdot, T_u, P_c, V_c, A_p, v_p, k, R)
    dy[P.S_X] = dx
    dy[P.S_V] = a
    # energy-audit integrals (section 8)
    dy[P.S_WF] = (F1 + F2) * dx
    dy[P.S_WA] = p[P.P_ATM] * A_p * v_p
    dy[P.S_WL] = (1.0 - eta) * F_p * v_p
    dy[P.S_WJ] = F_jet * v_p

    aux[P.AX_MDOT] = mdot
    aux[P.AX_CHOKED] = 1.0 if choked else 0.0
    aux[P.AX_VJET] = v_jet
    aux[P.AX_TT] = T_t
    aux[P.AX_TC] = T_c
    aux[P.AX_XP] = x_p
    aux[P.AX_VP] = v_p
    aux[P.AX_FP] = F_p
    aux[P.AX_TCABLE] = T
    aux[P.AX_A] = a
    aux[P.AX_N1] = N1
    aux[P.AX_N2] = N2
    aux[P.AX_F1] = F1
    aux[P.AX_F2] = F2
    aux[P.AX_ASTATIC] = a_s
    aux[P.AX_AFREE] = free_acceleration(p)
    aux[P.AX_FJET] = F_jet
    aux[P.AX_AREA] = frac


@njit(cache=True)
def free_acceleration(p):
    """Acceleration of the free payload along the rail [m/s^2] (section 6):
    a_free = -g sin(theta) (no thrust or drag in the paper model)."""
    return -p[P.G] * p[P.SIN_THETA]


@njit(cache=True)
def travel_limits(p):
    """(shuttle travel at the piston's end of stroke, travel at the rail end) [m]."""
    return shuttle_travel_at_stroke_end(p[P.STROKE], p[P.RATIO], p[P.COS_BETA]), p[P.X_RAIL]


@njit(cache=True)
def flow_boundary(p, j):
    """Pressure ratio P_c / P_t of flow-regime boundary j (see EV_FLOW_REGIME)."""
    if j == 0:
        return critical_ratio(p[P.K]) if p[P.VALVE_KIND] == 0.0 else p[P.B_VALVE]
    if j == 1:
        return R_LAMINAR
    if j == 2:
        return 1.0
    return 1.0 / R_LAMINAR


@njit(cache=True)
def event_functions(t, y, p, stage, aux, g):
    """Event functions of model.md section 7; each event fires when its
    function falls from > 0 to <= 0. Inactive events hold 1.0."""
    for i in range(N_EVENTS):
        g[i] = 1.0
    if p[P.T_OPEN] > 0.0:
        g[EV_VALVE_OPEN] = p[P.T_OPEN] - t
    g[EV_CONTACT_A] = aux[P.AX_N1]
    g[EV_CONTACT_B] = aux[P.AX_N2]
    q = y[P.S_PC] / y[P.S_PT]
    for j in range(N_FLOW_BOUNDARIES):
        d = q - flow_boundary(p, j)
        g[EV_FLOW_REGIME + 2 * j] = d
        g[EV_FLOW_REGIME + 2 * j + 1] = -d
    if stage == P.STAGE_HELD:
        g[EV_BREAKAWAY] = -aux[P.AX_ASTATIC]
    elif stage == P.STAGE_SLIDING:
        x_stroke, x_rail = travel_limits(p)
        g[EV_STICK] = y[P.S_V]
        g[EV_DECELERATION] = aux[P.AX_A] - aux[P.AX_AFREE]
        g[EV_STROKE_END] = x_stroke - y[P.S_X]
        g[EV_RAIL_END] = x_rail - y[P.S_X]


@njit(cache=True)
def event_scale(p, ev):
    """Natural size of event function ``ev``: an event is located once its
    function is within 1e-10 of this of zero."""
    if ev == EV_VALVE_OPEN:
        return max(p[P.T_OPEN], 1e-3)
    if ev == EV_CONTACT_A or ev == EV_CONTACT_B:
        return p[P.MASS] * p[P.G] + 1.0
    if ev == EV_BREAKAWAY or ev == EV_DECELERATION:
        return p[P.G] + 1.0
    if ev == EV_STICK:
        return p[P.SCALE_V]
    if ev == EV_STROKE_END or ev == EV_RAIL_END:
        return p[P.SCALE_X]
    return 1.0  # flow-regime boundaries: pressure ratios


@njit(cache=True)
def total_energy(y, p):
    """E of model.md section 8: gas internal energy + kinetic + potential +
    friction, atmosphere and transmission work - inlet-jet work [J]. It is
    constant along every exact solution."""
    k = p[P.K]
    x = y[P.S_X]
    V_c = p[P.V_0] + p[P.A_P] * piston_position(x, p[P.RATIO], p[P.COS_BETA])
    M = p[P.MASS]
    return (
        internal_energy(y[P.S_PT], p[P.V_T], k)
        + internal_energy(y[P.S_PC], V_c, k)
        + 0.5 * M * y[P.S_V] ** 2
        + M * p[P.G] * x * p[P.SIN_THETA]
        + y[P.S_WF]
        + y[P.S_WA]
        + y[P.S_WL]
        - y[P.S_WJ]
    )


@njit(cache=True)
def initial_mode(p):
    """Contact mode at rest with no pull (-1 if the shuttle cannot rest on the rail)."""
    return shuttle_mode(p, 0, p[P.MU_S], 0.0)


# geometry checks before a launch (see geometry_check)
GEOM_OK = 0
GEOM_REST = 1   # the weight alone does not keep both stations on the lower rail
GEOM_JAM = 2    # under pull no contact mode has all normals >= 0


@njit(cache=True)
def geometry_check(p):
    """(code, friction coefficient, pull [N]) of the first failed check:
    the shuttle must rest on the lower rail under its weight alone, and a
    contact mode must exist at 1/4, 1/2 and all of the largest pull with
    either friction coefficient."""
    if shuttle_mode(p, 0, 0.0, 0.0) != 0:
        return GEOM_REST, 0.0, 0.0
    T_max = p[P.ETA] * (p[P.P_T0] - p[P.P_ATM]) * p[P.A_P] / p[P.RATIO]
    for mu in (p[P.MU_S], p[P.MU_K]):
        for frac in (0.25, 0.5, 1.0):
            if shuttle_mode(p, 0, mu, frac * T_max) < 0:
                return GEOM_JAM, mu, frac * T_max
    return GEOM_OK, 0.0, 0.0
