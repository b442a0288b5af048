"""The launcher's equations of motion, written once (model.md sections 2-8).

:func:`evaluate` maps (t, state, parameters, stage, contact mode) to the
state derivative and the auxiliary outputs (flows, forces, normal forces).
Every integrator, the event functions and the time-series post-processing
call it, so no equation exists twice.
"""


import math

from numba import njit

from . import params as P
from .contact import select_mode_ext, solve_contact_ext
from .gas import R_LAMINAR, nozzle_flow
from .heat import wall_heat_flow
from .kernel import kernel
from .pneumatics import cylinder_pressure_rate, gas_temperature, internal_energy, tank_pressure_rate
from .seals import seal_force, seal_force_magnitude
from .transmission import cable_geometry, travel_at_payout
from .valve import valve_flow
from .variant import on, param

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
# valve timing (section 11.2): starts to open, starts to close, shut
EV_VALVE_START = EV_FLOW_REGIME + 2 * N_FLOW_BOUNDARIES
EV_VALVE_CLOSE = EV_VALVE_START + 1
EV_VALVE_SHUT = EV_VALVE_START + 2
# cable (section 11.5): goes slack (with a rigid cable: an error, it cannot
# push), becomes taut again, the elastic cable's piston comes back to the head
EV_SLACK = EV_VALVE_START + 3
EV_TAUT = EV_VALVE_START + 4
EV_PISTON_HEAD = EV_VALVE_START + 5
# the rod side's cushion closes the main exhaust port (section 11.4)
EV_CUSHION = EV_VALVE_START + 6
# the elastic cable's piston reaches the end of its stroke and stops there
EV_PISTON_END = EV_VALVE_START + 7
N_EVENTS = EV_PISTON_END + 1
# not an event function: a mode chosen anew after an unlocated contact change
EV_MODE_RESELECT = N_EVENTS


@kernel
def _geometry(p, T0, m_t, cb, sb, fx, fy, mz):
    """The arguments of contact.solve_contact_ext / select_mode_ext after
    (mode, mu): this launcher's shuttle with the given pull inputs."""
    return (p[P.FRICTION_MODEL] == 1.0, p[P.MASS], p[P.X_CG], p[P.Y_CG], p[P.X_B],
            p[P.R_WHEEL], T0, m_t, cb, sb, p[P.X_F], p[P.Y_F], p[P.G], p[P.COS_THETA],
            p[P.SIN_THETA], fx, fy, mz)


@kernel
def _pull_only(p, T):
    """Pull T [N] at the cable angle of x = 0, no inertia or aerodynamic terms."""
    return _geometry(p, T, 0.0, p[P.COS_BETA], p[P.SIN_BETA], 0.0, 0.0, 0.0)


@kernel
def _pull_from(p, aux):
    """The pull, inertia, cable direction and aerodynamic inputs that
    :func:`evaluate` left in aux."""
    return _geometry(p, aux[P.AX_T0], aux[P.AX_MT], aux[P.AX_CB], aux[P.AX_SB], aux[P.AX_FX],
                     aux[P.AX_FY], aux[P.AX_MZ])


@njit(cache=True, inline="always", error_model="numpy")
def _solve_contact_with(mode, mu, inputs):
    """contact.solve_contact_ext for the inputs of :func:`_geometry`. The
    solve is inlined where it is called, and numba inlines no call with
    ``*args``: this is the one place its arguments are written out."""
    (gravity_only, M, x_cg, y_cg, x_B, r, T0, m_t, cb, sb, x_F, y_F, g, ct, st, fx, fy,
     mz) = inputs
    return solve_contact_ext(mode, mu, gravity_only, M, x_cg, y_cg, x_B, r, T0, m_t, cb, sb,
                             x_F, y_F, g, ct, st, fx, fy, mz)


@kernel
def shuttle_contact(p, mode, mu, T):
    """solve_contact for this launcher's geometry at cable tension T [N]
    (cable angle at x = 0, no inertia or aerodynamic terms)."""
    return _solve_contact_with(mode, mu, _pull_only(p, T))


@kernel
def shuttle_mode(p, current, mu, T):
    """select_mode for this launcher's geometry at cable tension T [N]
    (cable angle at x = 0, no inertia or aerodynamic terms)."""
    return select_mode_ext(current, mu, *_pull_only(p, T))


@njit(cache=True, inline="always", error_model="numpy")
def contact_at(p, mode, mu, aux):
    """solve_contact_ext with the inputs :func:`evaluate` left in aux
    (inlined into it, with the solve)."""
    return _solve_contact_with(mode, mu, _pull_from(p, aux))


@kernel
def mode_at(p, current, mu, aux):
    """select_mode_ext with the inputs :func:`evaluate` left in aux."""
    return select_mode_ext(current, mu, *_pull_from(p, aux))


@kernel
def cable_state(x, p, paper=None):
    """(cos beta, sin beta, d cos(beta)/dx, drawn cable length s) at travel x."""
    return cable_geometry(x, p[P.COS_BETA], p[P.SIN_BETA], on(paper, p, P.CABLE_GEOM),
                          p[P.D_PULLEY], p[P.H_PULLEY], p[P.L_CABLE0])


@kernel
def piston_travel(y, p, paper=None):
    """Piston position x_p [m]: its own state with an elastic cable, else
    the drawn cable length / ratio (rigid cable, section 5)."""
    if on(paper, p, P.ELASTIC):
        return y[P.S_XP]
    return cable_state(y[P.S_X], p, paper)[3] / p[P.RATIO]


@kernel
def cable_stretch(y, p, paper=None):
    """Elastic cable stretch n x_p - s(x) [m] (section 11.5; 0 if rigid).
    Only the GENERAL variant has an elastic cable; the PAPER variant's call
    is never reached, and passing ``paper`` on keeps it from compiling the
    GENERAL cable_state (and its option switches) into a paper launch."""
    if p[P.ELASTIC] == 0.0:
        return 0.0
    return p[P.RATIO] * y[P.S_XP] - cable_state(y[P.S_X], p, paper)[3]


@kernel
def piston_body_mass(p):
    """Mass of the piston as its own body (elastic cable, section 11.5):
    piston + rod, with the pulley and cable inertia lumped on it as
    n^2 m_c / eta so that the stiff limit is the rigid cable's."""
    n = p[P.RATIO]
    return p[P.M_PISTON] + n * n * p[P.M_CABLE_EQ] / p[P.ETA]


@kernel
def exhaust_area(x_p, p):
    """Effective area of the rod side's exhaust [m^2] (section 11.4): the
    main port, or only the cushion orifice once the piston is past the
    cushion's start (X_CUSHION > 0; 0: no cushion)."""
    if p[P.X_CUSHION] > 0.0 and x_p >= p[P.X_CUSHION]:
        return p[P.S_CUSHION]
    return p[P.S_EXHAUST]


@kernel
def cable_pull(stretch, d_stretch, p):
    """Spring-damper force of the elastic cable before clipping at zero [N]:
    k stretch + c d(stretch)/dt while stretched, k stretch (<= 0) when slack
    (section 11.5). The tension is max(0, this): it falls to zero (the cable
    goes slack) when the damper would push."""
    if stretch > 0.0:
        return p[P.K_CABLE] * stretch + p[P.C_CABLE] * d_stretch
    return p[P.K_CABLE] * stretch


@kernel
def rod_volume(x_p, p):
    """Rod-side chamber volume V_r = V_r0 + (A_p - A_rod)(stroke - x_p) [m^3]."""
    return p[P.V_R0] + (p[P.A_P] - p[P.A_ROD]) * (p[P.STROKE] - x_p)


@kernel
def aero_forces(v, p, paper=None):
    """(thrust - drag, lift, drag, thrust, airspeed) on the payload [N, m/s]
    (section 11.6): airspeed V = v + headwind (along the rail), drag
    D = 1/2 rho C_D A V|V| (it pushes forward in a tailwind), lift
    L = 1/2 rho C_L A V^2 in forward flow (none while the air comes from
    behind), thrust T_e = max(0, T_0 + (dT/dV) V)."""
    if not on(paper, p, P.AERO):
        return 0.0, 0.0, 0.0, 0.0, v
    V = v + p[P.V_WIND]
    D = p[P.CDA] * V * abs(V)
    L = p[P.CLA] * V * V if V > 0.0 else 0.0
    Th = max(0.0, p[P.THRUST0] + p[P.THRUST1] * V)
    return Th - D, L, D, Th, V


@kernel
def evaluate(t, y, p, stage, mode, dy, aux, paper=None):
    """Fill dy (state derivative) and aux (auxiliary outputs, params.AX_*).

    The paper model (sections 2-8) and, each behind its own switch, the
    options of section 11: valve timing, wall heat, piston inertia and
    seals, rod-side chamber, transmission inertia, elastic cable, cable
    angle from the pulley position, aerodynamics and thrust. With
    ``paper`` = PAPER they are compiled out (physics/variant.py).
    """
    k = p[P.K]
    R = p[P.R]
    V_t = p[P.V_T]
    A_p = p[P.A_P]
    n = p[P.RATIO]
    eta = p[P.ETA]
    P_atm = p[P.P_ATM]
    P_t = y[P.S_PT]
    P_c = y[P.S_PC]
    x = y[P.S_X]
    v = y[P.S_V]
    elastic = on(paper, p, P.ELASTIC)
    rod_side = on(paper, p, P.ROD_SIDE)
    heat = on(paper, p, P.HEAT)
    sliding = stage == P.STAGE_SLIDING
    cb, sb, dcb, s = cable_state(x, p, paper)

    # piston position and speed (sections 5, 11.5)
    if elastic:
        x_p = y[P.S_XP]
        v_p = y[P.S_VP]
    else:
        x_p = s / n
        v_p = v * cb / n if sliding else 0.0

    # gas (sections 2-4, 11.3)
    V_c = p[P.V_0] + A_p * x_p
    T_t = gas_temperature(P_t, V_t, y[P.S_MT], R)
    T_c = gas_temperature(P_c, V_c, y[P.S_MC], R)
    mdot, choked, v_jet, frac = valve_flow(t, p, P_t, T_t, P_c, T_c, paper)
    T_u = T_t if mdot >= 0.0 else T_c
    Q_t = 0.0
    Q_c = 0.0
    if heat:
        cp = k * R / (k - 1.0)
        Q_t = wall_heat_flow(p[P.HEAT], p[P.H_TANK], p[P.A_TANK], T_t, p[P.T_WALL], P_t, R, cp,
                             p[P.G])
        Q_c = wall_heat_flow(p[P.HEAT], p[P.H_CYL], p[P.A_CYL0] + p[P.PERIM_CYL] * x_p, T_c,
                             p[P.T_WALL], P_c, R, cp, p[P.G])

    # rod-side chamber with its exhaust orifice (section 11.4)
    P_r = P_atm
    mdot_ex = 0.0
    h_ex = 0.0
    A_atm = A_p  # piston area the atmosphere pushes on
    if rod_side:
        A_r = A_p - p[P.A_ROD]
        P_r = y[P.S_PR]
        V_r = rod_volume(x_p, p)
        T_r = gas_temperature(P_r, V_r, y[P.S_MR], R)
        # out to the atmosphere, or back in, with upstream stagnation properties
        if P_r >= P_atm:
            p_u, T_ex, p_d, sign = P_r, T_r, P_atm, 1.0
        else:
            p_u, T_ex, p_d, sign = P_atm, p[P.T_ATM], P_r, -1.0
        mdot_ex = sign * nozzle_flow(exhaust_area(x_p, p), p_u, T_ex, p_d, 1.0 / k,
                                     p[P.B_CRIT], p[P.C_CHOKED], p[P.C_SUB], p[P.C_TAIL],
                                     False)[0]
        h_ex = k * R / (k - 1.0) * T_ex
        A_atm = p[P.A_ROD]
        dy[P.S_MR] = -mdot_ex
        # a chamber whose volume shrinks as the piston advances: the
        # cylinder's equation with the flow and the face speed reversed
        dy[P.S_PR] = cylinder_pressure_rate(-mdot_ex, T_ex, P_r, V_r, A_r, -v_p, k, R)
    else:
        dy[P.S_MR] = 0.0
        dy[P.S_PR] = 0.0

    # piston force: gas on both faces and the rod's section (+ the paper's jet)
    F_jet = 0.0
    if p[P.INLET_MOMENTUM] != 0.0 and mdot > 0.0:
        F_jet = mdot * v_jet * p[P.COS_PHI]
    if rod_side:
        F_p = P_c * A_p - P_r * (A_p - A_atm) - P_atm * A_atm + F_jet
    else:
        F_p = (P_c - P_atm) * A_p + F_jet

    # aerodynamics and thrust on the payload (section 11.6)
    fx, fy, drag, thrust, airspeed = aero_forces(v, p, paper)
    mz = p[P.Y_AERO] * fx - p[P.X_AERO] * fy

    # cable tension T = T0 - m_t a (sections 5, 11.4, 11.5)
    piston_on = on(paper, p, P.PISTON)
    m_p = p[P.M_PISTON]
    stretch = 0.0
    d_stretch = 0.0
    T_raw = 0.0
    a_p = 0.0
    F_seal = 0.0
    if elastic:
        # spring-damper cable between the piston (own body) and the shuttle
        # (a cable cannot push: the damper's share is clipped at zero tension)
        stretch = n * x_p - s
        d_stretch = n * v_p - cb * v
        T_raw = cable_pull(stretch, d_stretch, p)
        T0 = max(0.0, T_raw)
        m_t = 0.0
        if piston_on:
            F_seal = seal_force(v_p, p[P.F_COULOMB], p[P.F_STATIC], p[P.V_STRIBECK], p[P.C_SEAL],
                                p[P.V_REG])
        a_p = (F_p - F_seal - n * T0 / eta) / piston_body_mass(p)
        if x_p <= 0.0 and v_p <= 0.0 and a_p < 0.0:
            a_p = 0.0  # resting on the cylinder head
        elif x_p >= p[P.STROKE] and v_p >= 0.0 and a_p > 0.0:
            a_p = 0.0  # resting at the end of stroke
    else:
        m_e = param(paper, p, P.M_CABLE_EQ, 0.0) + (eta * m_p / (n * n) if piston_on else 0.0)
        if piston_on:
            if sliding:  # the piston moves forward (v_p >= 0): the full Stribeck force
                F_seal = seal_force_magnitude(v_p, p[P.F_COULOMB], p[P.F_STATIC],
                                              p[P.V_STRIBECK], p[P.C_SEAL])
            else:
                F_seal = min(max(F_p, 0.0), p[P.F_STATIC])  # held: up to breakaway
        T0 = eta * (F_p - F_seal) / n - m_e * dcb * v * v
        m_t = m_e * cb
    aux[P.AX_T0] = T0
    aux[P.AX_MT] = m_t
    aux[P.AX_CB] = cb
    aux[P.AX_SB] = sb
    aux[P.AX_FX] = fx
    aux[P.AX_FY] = fy
    aux[P.AX_MZ] = mz

    # shuttle on the rail (section 6)
    if sliding:
        a, N1, N2, F1, F2 = contact_at(p, mode, p[P.MU_K], aux)
        a_s = a
        dx = v
    else:
        # held: impending slip with mu_s decides breakaway; the friction
        # carries what the pull exceeds of the slope force (the rear stop
        # takes the rest), shared in proportion to the normals
        a_s, N1, N2, F1, F2 = contact_at(p, mode, p[P.MU_S], aux)
        a = 0.0
        dx = 0.0
        need = max(0.0, T0 * cb - p[P.MASS] * p[P.G] * p[P.SIN_THETA] + fx)
        total = N1 + N2
        F1 = need * N1 / total if total > 0.0 else 0.5 * need
        F2 = need - F1
    T = T0 - m_t * a

    dy[P.S_MT] = -mdot
    dy[P.S_PT] = tank_pressure_rate(mdot, T_u, V_t, k, R)
    dy[P.S_MC] = mdot
    dy[P.S_PC] = cylinder_pressure_rate(mdot, T_u, P_c, V_c, A_p, v_p, k, R)
    if heat:  # wall heat, dU = V dP / (k - 1) at fixed volume (11.3)
        dy[P.S_PT] += (k - 1.0) * Q_t / V_t
        dy[P.S_PC] += (k - 1.0) * Q_c / V_c
    dy[P.S_X] = dx
    dy[P.S_V] = a
    if elastic:
        dy[P.S_XP] = v_p
        dy[P.S_VP] = a_p
        F_cable_p = n * T0 / eta  # force the piston puts into the cable
        damp = (T0 - p[P.K_CABLE] * stretch) * d_stretch if stretch > 0.0 else 0.0
    else:
        dy[P.S_XP] = 0.0
        dy[P.S_VP] = 0.0
        if piston_on and sliding:
            a_p = (cb * a + dcb * v * v) / n
        F_cable_p = F_p - F_seal - (m_p * a_p if piston_on else 0.0)
        damp = 0.0
    # energy-audit integrals (sections 8, 11)
    dy[P.S_WF] = (F1 + F2) * dx
    dy[P.S_WA] = P_atm * A_atm * v_p
    dy[P.S_WL] = (1.0 - eta) * F_cable_p * v_p
    dy[P.S_WJ] = F_jet * v_p
    dy[P.S_WSEAL] = F_seal * v_p
    dy[P.S_WDAMP] = damp
    dy[P.S_Q] = Q_t + Q_c
    dy[P.S_WDRAG] = drag * v
    dy[P.S_WTHRUST] = thrust * v
    dy[P.S_HEX] = mdot_ex * h_ex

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
    aux[P.AX_AFREE] = -p[P.G] * p[P.SIN_THETA]  # the free payload (section 6)
    if fx != 0.0:
        aux[P.AX_AFREE] += fx / p[P.M_PAYLOAD]  # with thrust and drag (11.6)
    aux[P.AX_FJET] = F_jet
    aux[P.AX_AREA] = frac
    aux[P.AX_FSEAL] = F_seal
    aux[P.AX_QT] = Q_t
    aux[P.AX_QC] = Q_c
    aux[P.AX_MDOT_EX] = mdot_ex
    aux[P.AX_STRETCH] = stretch
    aux[P.AX_PULL_RAW] = T_raw if elastic else T
    aux[P.AX_DRAG] = drag
    aux[P.AX_THRUST] = thrust
    aux[P.AX_AIRSPEED] = airspeed
    aux[P.AX_PR] = P_r


@kernel
def travel_limits(p, paper=None):
    """(shuttle travel at the piston's end of stroke, travel at the rail end) [m]:
    with a rigid cable the shuttle is there when the piston reaches its stroke;
    an elastic cable's piston stops there first (EV_PISTON_END)."""
    x_stroke = travel_at_payout(p[P.STROKE] * p[P.RATIO], p[P.COS_BETA],
                                on(paper, p, P.CABLE_GEOM),
                                p[P.D_PULLEY], p[P.H_PULLEY], p[P.L_CABLE0])
    return x_stroke, p[P.X_RAIL]


@kernel
def flow_boundary(p, j):
    """Pressure ratio P_c / P_t of flow-regime boundary j (see EV_FLOW_REGIME)."""
    if j == 0:
        return p[P.B_CRIT] if p[P.VALVE_KIND] == 0.0 else p[P.B_VALVE]
    if j == 1:
        return R_LAMINAR
    if j == 2:
        return 1.0
    return 1.0 / R_LAMINAR


@kernel
def event_functions(t, y, p, stage, aux, g, paper=None):
    """Event functions of model.md section 7; each event fires when its
    function falls from > 0 to <= 0. Inactive events hold 1.0."""
    for i in range(N_EVENTS):
        g[i] = 1.0
    # valve schedule (sections 2, 11.2): the kinks of the opening fraction
    t_start = param(paper, p, P.T_DELAY, 0.0)
    if t_start > 0.0:
        g[EV_VALVE_START] = t_start - t
    if p[P.T_OPEN] > 0.0:
        g[EV_VALVE_OPEN] = t_start + p[P.T_OPEN] - t
    t_close = param(paper, p, P.T_CLOSE, math.inf)
    if t_close > 0.0:
        g[EV_VALVE_CLOSE] = t_close - t
        if p[P.T_CLOSING] > 0.0:
            g[EV_VALVE_SHUT] = t_close + p[P.T_CLOSING] - t
    g[EV_CONTACT_A] = aux[P.AX_N1]
    g[EV_CONTACT_B] = aux[P.AX_N2]
    q = y[P.S_PC] / y[P.S_PT]
    for j in range(N_FLOW_BOUNDARIES):
        d = q - flow_boundary(p, j)
        g[EV_FLOW_REGIME + 2 * j] = d
        g[EV_FLOW_REGIME + 2 * j + 1] = -d
    if on(paper, p, P.ELASTIC):
        if aux[P.AX_STRETCH] > 1e-9 * p[P.SCALE_X]:  # (not on round-off stretch)
            g[EV_SLACK] = aux[P.AX_PULL_RAW]  # the tension reaches zero
        g[EV_TAUT] = -aux[P.AX_STRETCH]   # stretched again
        if y[P.S_VP] < 0.0:
            g[EV_PISTON_HEAD] = y[P.S_XP]  # the piston comes back to the head
        elif y[P.S_VP] > 0.0:
            g[EV_PISTON_END] = p[P.STROKE] - y[P.S_XP]  # it reaches its end of stroke
    elif stage == P.STAGE_SLIDING:
        g[EV_SLACK] = aux[P.AX_TCABLE]  # a rigid cable would have to push
    if on(paper, p, P.ROD_SIDE) and p[P.X_CUSHION] > 0.0:
        g[EV_CUSHION] = p[P.X_CUSHION] - aux[P.AX_XP]
    if stage == P.STAGE_HELD:
        g[EV_BREAKAWAY] = -aux[P.AX_ASTATIC]
    elif stage == P.STAGE_SLIDING:
        x_stroke, x_rail = travel_limits(p, paper)
        g[EV_STICK] = y[P.S_V]
        g[EV_DECELERATION] = aux[P.AX_A] - aux[P.AX_AFREE]
        # the shuttle reaches its brake at the stroke-end travel; with an
        # elastic cable the piston stops at its end first and the stretched
        # cable pulls the shuttle on
        g[EV_STROKE_END] = x_stroke - y[P.S_X]
        g[EV_RAIL_END] = x_rail - y[P.S_X]


@kernel
def event_scale(p, ev):
    """Natural size of event function ``ev``: an event is located once its
    function is within 1e-10 of this of zero."""
    if ev == EV_VALVE_OPEN or ev == EV_VALVE_START or ev == EV_VALVE_CLOSE or (
            ev == EV_VALVE_SHUT):
        return max(p[P.T_OPEN], 1e-3)
    if ev == EV_CONTACT_A or ev == EV_CONTACT_B:
        return p[P.MASS] * p[P.G] + 1.0
    if ev == EV_BREAKAWAY or ev == EV_DECELERATION:
        return p[P.G] + 1.0
    if ev == EV_STICK:
        return p[P.SCALE_V]
    if ev == EV_STROKE_END or ev == EV_RAIL_END:
        return p[P.SCALE_X]
    if ev == EV_SLACK:
        return p[P.MASS] * p[P.G] + 1.0
    if ev == EV_TAUT or ev == EV_PISTON_HEAD or ev == EV_CUSHION or ev == EV_PISTON_END:
        return p[P.SCALE_X] * 1e-3
    return 1.0  # flow-regime boundaries: pressure ratios


# lines of the energy audit (sections 8 and 11): stores, then the work and
# heat that left (+) or entered (-) the system; they sum to the constant E
E_TANK_GAS = 0
E_CYLINDER_GAS = 1      # cylinder chamber, without the hose
E_HOSE_GAS = 2          # gas in the hose volume (11.1)
E_ROD_GAS = 3           # rod-side chamber (11.4)
E_KINETIC = 4           # shuttle + payload
E_TRANSMISSION_KINETIC = 5  # piston, pulley and cable (11.4, 11.5)
E_POTENTIAL = 6
E_CABLE_SPRING = 7      # elastic cable (11.5)
E_RAIL_FRICTION = 8
E_ATMOSPHERE = 9
E_TRANSMISSION_LOSS = 10
E_SEAL_FRICTION = 11    # 11.4
E_CABLE_DAMPING = 12    # 11.5
E_WALL_HEAT = 13        # minus the heat the walls gave the gas (11.3)
E_AERO_DRAG = 14        # 11.6
E_THRUST = 15           # minus the propeller's work (11.6)
E_ROD_EXHAUST = 16      # enthalpy blown out of the rod side (11.4)
E_INLET_JET = 17        # minus the inlet jet's work (paper option)
E_PISTON_STOP = 18      # piston's kinetic energy lost at its stops, head or end (11.5)
N_ENERGY = 19


@kernel
def energy_lines(y, p, paper=None):
    """The energy-audit lines at state y [J], as a tuple in E_* order."""
    k = p[P.K]
    x = y[P.S_X]
    v = y[P.S_V]
    n = p[P.RATIO]
    x_p = piston_travel(y, p, paper)
    V_c = p[P.V_0] + p[P.A_P] * x_p
    M = p[P.MASS]
    m_p = p[P.M_PISTON]
    rod_gas = internal_energy(y[P.S_PR], rod_volume(x_p, p), k) if on(paper, p, P.ROD_SIDE) else 0.0
    spring = 0.0
    if on(paper, p, P.ELASTIC):
        v_p = y[P.S_VP]
        kinetic_tr = 0.5 * piston_body_mass(p) * v_p * v_p
        stretch = cable_stretch(y, p, paper)
        if stretch > 0.0:
            spring = 0.5 * p[P.K_CABLE] * stretch * stretch
    else:
        v_c = v * cable_state(x, p, paper)[0]  # cable speed
        m_pist = m_p if on(paper, p, P.PISTON) else 0.0
        kinetic_tr = 0.5 * (m_pist / (n * n) + param(paper, p, P.M_CABLE_EQ, 0.0)) * v_c * v_c
    return (
        internal_energy(y[P.S_PT], p[P.V_T], k),               # E_TANK_GAS
        internal_energy(y[P.S_PC], V_c - p[P.V_HOSE], k),      # E_CYLINDER_GAS
        internal_energy(y[P.S_PC], p[P.V_HOSE], k),            # E_HOSE_GAS
        rod_gas,                                               # E_ROD_GAS
        0.5 * M * v * v,                                       # E_KINETIC
        kinetic_tr,                                            # E_TRANSMISSION_KINETIC
        M * p[P.G] * x * p[P.SIN_THETA],                       # E_POTENTIAL
        spring,                                                # E_CABLE_SPRING
        y[P.S_WF],                                             # E_RAIL_FRICTION
        y[P.S_WA],                                             # E_ATMOSPHERE
        y[P.S_WL],                                             # E_TRANSMISSION_LOSS
        y[P.S_WSEAL],                                          # E_SEAL_FRICTION
        y[P.S_WDAMP],                                          # E_CABLE_DAMPING
        -y[P.S_Q],                                             # E_WALL_HEAT
        y[P.S_WDRAG],                                          # E_AERO_DRAG
        -y[P.S_WTHRUST],                                       # E_THRUST
        y[P.S_HEX],                                            # E_ROD_EXHAUST
        -y[P.S_WJ],                                            # E_INLET_JET
        y[P.S_WSTOP],                                          # E_PISTON_STOP
    )


@kernel
def energy_terms(y, p, e, paper=None):
    """Fill e (length N_ENERGY) with the energy-audit lines at state y [J]."""
    lines = energy_lines(y, p, paper)
    for i in range(N_ENERGY):
        e[i] = lines[i]


@kernel
def total_energy(y, p, paper=None):
    """E of model.md sections 8 and 11: the sum of the energy-audit lines of
    :func:`energy_lines` [J]. It is constant along every exact solution."""
    total = 0.0
    for value in energy_lines(y, p, paper):
        total += value
    return total


@kernel
def initial_mode(p):
    """Contact mode at rest with no pull (-1 if the shuttle cannot rest on the rail)."""
    return shuttle_mode(p, 0, p[P.MU_S], 0.0)


# geometry checks before a launch (see geometry_check)
GEOM_OK = 0
GEOM_REST = 1   # the weight alone does not keep both stations on the lower rail
GEOM_JAM = 2    # under pull no contact mode has all normals >= 0


@kernel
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
