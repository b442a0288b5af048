"""Time integration with event location (model.md section 7).

Two one-step methods share one driver:

* ``METHOD_RK4``: fixed-step classical Runge-Kutta (the paper's method);
* ``METHOD_DOPRI5``: adaptive Dormand-Prince 5(4) with error control.

Every non-smooth change (valve fully open, breakaway, contact-mode switch,
stick, separation, end of stroke, end of rail) is an event function of
:mod:`uavlaunch.dynamics`. An event is located by root finding on the step
size: the function g(step(y_n, s)) is solved for s with the Illinois method,
so the located state is exactly a step of the method itself and keeps its
order. Integration restarts cleanly from the event.
"""

import math

import numpy as np
from numba import njit

from . import params as P
from .contact import force_scale
from .dynamics import (
    EV_BREAKAWAY,
    EV_CONTACT_A,
    EV_CONTACT_B,
    EV_DECELERATION,
    EV_MODE_RESELECT,
    EV_RAIL_END,
    EV_STICK,
    EV_STROKE_END,
    N_EVENTS,
    evaluate,
    event_functions,
    initial_mode,
    shuttle_contact,
    shuttle_mode,
    total_energy,
)

METHOD_RK4 = 0
METHOD_DOPRI5 = 1

# run status
ST_SEPARATED = 0
ST_T_END = 1          # reached the requested end time (only when allowed)
ST_NO_SEPARATION = 2  # reached t_max without separation
ST_MAX_STEPS = 3
ST_STEP_UNDERFLOW = 4
ST_NON_FINITE = 5
ST_LEFT_RAIL = 6
ST_TOO_MANY_EVENTS = 7
ST_GAS_STATE = 8      # a pressure or gas mass became non-positive
ST_NO_REST_MODE = 9

MAX_EVENTS = 256

# Dormand-Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Norsett & Wanner,
# Solving ODEs I, table 5.2)
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0],
        [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0],
        [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
    ]
)
# difference between the 5th- and 4th-order weights (error estimate)
_E = np.array(
    [71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40]
)


@njit(cache=True)
def _error_norm(err, y0, y1, p, rtol, atol):
    """RMS of the error scaled per state: atol x nominal size + rtol x |y|."""
    total = 0.0
    for i in range(P.N_STATES):
        if i == P.S_MT or i == P.S_MC:
            nominal = p[P.SCALE_M]
        elif i == P.S_PT or i == P.S_PC:
            nominal = p[P.SCALE_P]
        elif i == P.S_X:
            nominal = p[P.SCALE_X]
        elif i == P.S_V:
            nominal = p[P.SCALE_V]
        else:
            nominal = p[P.SCALE_E]
        sc = atol * nominal + rtol * max(abs(y0[i]), abs(y1[i]))
        total += (err[i] / sc) ** 2
    return math.sqrt(total / P.N_STATES)


@njit(cache=True)
def step(method, t, y, f0, h, p, stage, mode, K, y1, aux, rtol, atol):
    """One step of size h from (t, y) with f0 = f(t, y); writes y1 and
    returns the scaled error norm (0 for RK4). K is a (7, N_STATES) work array."""
    n = P.N_STATES
    ytmp = np.empty(n)
    if method == METHOD_RK4:
        for i in range(n):
            ytmp[i] = y[i] + 0.5 * h * f0[i]
        evaluate(t + 0.5 * h, ytmp, p, stage, mode, K[1], aux)
        for i in range(n):
            ytmp[i] = y[i] + 0.5 * h * K[1, i]
        evaluate(t + 0.5 * h, ytmp, p, stage, mode, K[2], aux)
        for i in range(n):
            ytmp[i] = y[i] + h * K[2, i]
        evaluate(t + h, ytmp, p, stage, mode, K[3], aux)
        for i in range(n):
            y1[i] = y[i] + h / 6.0 * (f0[i] + 2.0 * K[1, i] + 2.0 * K[2, i] + K[3, i])
        return 0.0
    for i in range(n):
        K[0, i] = f0[i]
    for s in range(1, 7):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            ytmp[i] = y[i] + h * acc
        evaluate(t + _C[s] * h, ytmp, p, stage, mode, K[s], aux)
    err = np.empty(n)
    for i in range(n):
        y1[i] = ytmp[i]  # stage 7 is evaluated at the 5th-order solution (FSAL)
        acc = 0.0
        for j in range(7):
            acc += _E[j] * K[j, i]
        err[i] = h * acc
    return _error_norm(err, y, y1, p, rtol, atol)


@njit(cache=True)
def _state_ok(y):
    for i in range(P.N_STATES):
        if not math.isfinite(y[i]):
            return False
    return y[P.S_MT] > 0.0 and y[P.S_PT] > 0.0 and y[P.S_MC] > 0.0 and y[P.S_PC] > 0.0


@njit(cache=True)
def _events_at(method, t, y, f0, s, p, stage, mode, K, ys, aux, g, rtol, atol):
    """Event functions at the state one step of size s from (t, y)."""
    step(method, t, y, f0, s, p, stage, mode, K, ys, aux, rtol, atol)
    fs = np.empty(P.N_STATES)
    evaluate(t + s, ys, p, stage, mode, fs, aux)  # fills aux at the trial state
    event_functions(t + s, ys, p, stage, aux, g)


@njit(cache=True)
def _locate(method, t, y, f0, h, ev, g_lo, g_hi, p, stage, mode, K, aux, rtol, atol):
    """Step size s in (0, h] at which event ``ev`` fires, given its values
    g_lo > 0 at s = 0 and g_hi <= 0 at s = h (Illinois method). Returns the
    end of the final bracket, where g(s) <= 0, so the event has happened."""
    ys = np.empty(P.N_STATES)
    g = np.empty(N_EVENTS)
    s_lo, s_hi = 0.0, h
    side = 0
    tol = 1e-14 * max(1.0, t) + 1e-15
    for _ in range(100):
        if s_hi - s_lo <= tol:
            break
        s = (s_lo * g_hi - s_hi * g_lo) / (g_hi - g_lo)
        if not (s_lo < s < s_hi):
            s = 0.5 * (s_lo + s_hi)
        _events_at(method, t, y, f0, s, p, stage, mode, K, ys, aux, g, rtol, atol)
        gs = g[ev]
        if gs <= 0.0:
            s_hi, g_hi = s, gs
            if side == -1:
                g_lo *= 0.5
            side = -1
        else:
            s_lo, g_lo = s, gs
            if side == 1:
                g_hi *= 0.5
            side = 1
    return s_hi


@njit(cache=True)
def _grow(arr, n_new):
    out = np.empty((n_new,) + arr.shape[1:], dtype=arr.dtype)
    out[: arr.shape[0]] = arr
    return out


@njit(cache=True)
def integrate(p, method, rtol, atol, h0, t_max, max_steps, allow_t_end):
    """Integrate one launch from valve opening to separation.

    Returns (t, y, stage, mode) at every accepted step and both sides of each
    event, the event log (code, t, state, mode after), the status
    (ST_*), and the counts (accepted steps, rejected steps, f evaluations).
    """
    n = P.N_STATES
    cap = 4096
    T_out = np.empty(cap)
    Y_out = np.empty((cap, n))
    stage_out = np.empty(cap, dtype=np.int64)
    mode_out = np.empty(cap, dtype=np.int64)
    ev_code = np.empty(MAX_EVENTS, dtype=np.int64)
    ev_t = np.empty(MAX_EVENTS)
    ev_y = np.empty((MAX_EVENTS, n))
    ev_mode = np.empty(MAX_EVENTS, dtype=np.int64)
    n_ev = 0

    y = np.empty(n)
    y[:] = 0.0
    V_t = p[P.V_T]
    y[P.S_PT] = p[P.P_T0]
    y[P.S_MT] = p[P.P_T0] * V_t / (p[P.R] * p[P.T_T0])
    y[P.S_PC] = p[P.P_ATM]
    y[P.S_MC] = p[P.P_ATM] * p[P.V_0] / (p[P.R] * p[P.T_ATM])
    t = 0.0
    stage = P.STAGE_HELD
    mode = initial_mode(p)
    status = -1
    if mode < 0:
        status = ST_NO_REST_MODE
        mode = 0

    K = np.empty((7, n))
    aux = np.empty(P.N_AUX)
    f0 = np.empty(n)
    y1 = np.empty(n)
    f1 = np.empty(n)
    g0 = np.empty(N_EVENTS)
    g1 = np.empty(N_EVENTS)
    evaluate(t, y, p, stage, mode, f0, aux)
    event_functions(t, y, p, stage, aux, g0)
    n_out = 0
    T_out[0] = t
    Y_out[0] = y
    stage_out[0] = stage
    mode_out[0] = mode
    n_out = 1
    n_acc = 0
    n_rej = 0
    nfev = 1
    h = h0
    fsal = 7 if method == METHOD_DOPRI5 else 4

    while status < 0:
        if n_out + 2 >= T_out.shape[0]:  # room for a step and an event point
            cap = 2 * T_out.shape[0]
            T_out = _grow(T_out, cap)
            Y_out = _grow(Y_out, cap)
            stage_out = _grow(stage_out, cap)
            mode_out = _grow(mode_out, cap)
        if n_acc + n_rej >= max_steps:
            status = ST_MAX_STEPS
            break
        if t >= t_max * (1.0 - 1e-15):
            status = ST_T_END if allow_t_end else ST_NO_SEPARATION
            break
        # already past breakaway when a step starts (e.g. the inlet jet's
        # force at t = 0 exceeds static friction): break away at once
        ev = -1
        if stage == P.STAGE_HELD and g0[EV_BREAKAWAY] < 0.0:
            ev = EV_BREAKAWAY
        else:
            h_try = min(h, t_max - t)
            err = step(method, t, y, f0, h_try, p, stage, mode, K, y1, aux, rtol, atol)
            nfev += fsal - 1
            ok = _state_ok(y1)
            if method == METHOD_DOPRI5:
                if not ok or not math.isfinite(err) or err > 1.0:
                    n_rej += 1
                    if ok and math.isfinite(err):
                        h = h_try * max(0.2, 0.9 * err ** -0.2)
                    else:
                        h = 0.25 * h_try
                    if h < 1e-14 * max(1.0, t):
                        status = ST_STEP_UNDERFLOW
                    continue
            elif not ok:
                finite = math.isfinite(y1[0] + y1[1] + y1[2] + y1[3])
                status = ST_GAS_STATE if finite else ST_NON_FINITE
                break
            evaluate(t + h_try, y1, p, stage, mode, f1, aux)
            nfev += 1
            event_functions(t + h_try, y1, p, stage, aux, g1)

            # the earliest event in this step, if any
            s_ev = h_try
            for i in range(N_EVENTS):
                # fires when g falls from > 0 to <= 0; breakaway also from exactly 0
                # (a frictionless level shuttle breaks away at the first pull)
                falls = g0[i] > 0.0 and g1[i] <= 0.0
                if falls or (i == EV_BREAKAWAY and g0[i] == 0.0 and g1[i] < 0.0):
                    s = _locate(method, t, y, f0, h_try, i, g0[i], g1[i],
                                p, stage, mode, K, aux, rtol, atol)
                    nfev += 40  # an upper estimate of the location cost
                    if s < s_ev or ev < 0:
                        ev = i
                        s_ev = s
            if ev >= 0 and s_ev < h_try:
                step(method, t, y, f0, s_ev, p, stage, mode, K, y1, aux, rtol, atol)
                h_try = s_ev
            t = t + h_try
            y[:] = y1
            n_acc += 1
            T_out[n_out] = t
            Y_out[n_out] = y
            stage_out[n_out] = stage
            mode_out[n_out] = mode
            n_out += 1

        if ev >= 0:
            # state transition at the event (model.md sections 1 and 6)
            evaluate(t, y, p, stage, mode, f1, aux)
            T = aux[P.AX_TCABLE]
            if ev == EV_BREAKAWAY:
                stage = P.STAGE_SLIDING
                mode = shuttle_mode(p, mode, p[P.MU_K], T)
            elif ev == EV_CONTACT_A or ev == EV_CONTACT_B:
                flipped = mode ^ (1 if ev == EV_CONTACT_A else 2)
                mu = p[P.MU_K] if stage == P.STAGE_SLIDING else p[P.MU_S]
                mode = shuttle_mode(p, flipped, mu, T)
            elif ev == EV_STICK:
                y[P.S_V] = 0.0
                a_s = shuttle_contact(p, mode, p[P.MU_S], T)[0]
                if a_s <= 0.0:
                    stage = P.STAGE_HELD
            elif ev == EV_DECELERATION or ev == EV_STROKE_END or ev == EV_RAIL_END:
                stage = P.STAGE_SEPARATED
                status = ST_SEPARATED
            if mode < 0:
                status = ST_LEFT_RAIL
                mode = 0
            if n_ev >= MAX_EVENTS:
                status = ST_TOO_MANY_EVENTS
            else:
                ev_code[n_ev] = ev
                ev_t[n_ev] = t
                ev_y[n_ev] = y
                ev_mode[n_ev] = mode
                n_ev += 1
            if stage != P.STAGE_SEPARATED:
                T_out[n_out] = t
                Y_out[n_out] = y
                stage_out[n_out] = stage
                mode_out[n_out] = mode
                n_out += 1
        elif method == METHOD_DOPRI5:
            h = h_try * min(5.0, max(0.2, 0.9 * max(err, 1e-10) ** -0.2))

        evaluate(t, y, p, stage, mode, f0, aux)
        nfev += 1
        event_functions(t, y, p, stage, aux, g0)
        if status < 0:
            # a contact that went negative without a located crossing (it
            # started the step at round-off below zero): choose the mode anew
            tol = 1e-9 * force_scale(p[P.MASS], p[P.G], aux[P.AX_TCABLE])
            if g0[EV_CONTACT_A] < -tol or g0[EV_CONTACT_B] < -tol:
                mu = p[P.MU_K] if stage == P.STAGE_SLIDING else p[P.MU_S]
                mode = shuttle_mode(p, mode, mu, aux[P.AX_TCABLE])
                if mode < 0:
                    status = ST_LEFT_RAIL
                    mode = 0
                elif n_ev < MAX_EVENTS:
                    ev_code[n_ev] = EV_MODE_RESELECT
                    ev_t[n_ev] = t
                    ev_y[n_ev] = y
                    ev_mode[n_ev] = mode
                    n_ev += 1
                evaluate(t, y, p, stage, mode, f0, aux)
                event_functions(t, y, p, stage, aux, g0)
    return (
        T_out[:n_out].copy(),
        Y_out[:n_out].copy(),
        stage_out[:n_out].copy(),
        mode_out[:n_out].copy(),
        ev_code[:n_ev].copy(),
        ev_t[:n_ev].copy(),
        ev_y[:n_ev].copy(),
        ev_mode[:n_ev].copy(),
        status,
        n_acc,
        n_rej,
        nfev,
    )


@njit(cache=True)
def auxiliary_series(p, T_out, Y_out, stage_out, mode_out):
    """Auxiliary outputs (params.AX_*) at every stored point, from the same
    :func:`evaluate` the integrators use."""
    m = T_out.shape[0]
    aux = np.empty((m, P.N_AUX))
    dy = np.empty(P.N_STATES)
    for j in range(m):
        evaluate(T_out[j], Y_out[j], p, stage_out[j], mode_out[j], dy, aux[j])
    return aux


@njit(cache=True)
def energy_series(p, Y_out):
    """Total energy E(t) of model.md section 8 at every stored point [J]."""
    m = Y_out.shape[0]
    E = np.empty(m)
    for j in range(m):
        E[j] = total_energy(Y_out[j], p)
    return E
