"""Time integration with event location (model.md section 7).

Three one-step methods share one driver:

* ``METHOD_RK4``: fixed-step classical Runge-Kutta (the paper's method);
* ``METHOD_DOPRI5``: adaptive Dormand-Prince 5(4), the explicit reference;
* ``METHOD_RODAS4``: adaptive Rosenbrock Rodas4 for the stiff phases (the
  default engine).

Every non-smooth change (valve fully open, breakaway, contact-mode switch,
stick, separation, end of stroke, end of rail, flow-regime boundaries) is an
event function of :mod:`uavlaunch.dynamics`. An event is located by root
finding on the step size: g(step(y_n, s)) is solved for s with the Illinois
method, so the located state is exactly a step of the method itself and
keeps its order (Rodas4 first finds a close guess on its dense output, so
only a few trial steps are needed). Integration restarts at the event.

The driver also accumulates the launch summary (peaks, event times, energy)
as it goes, so a batch run needs no stored time series (``record=False``).
"""

import math

import numpy as np
from numba import njit

from ..physics import params as P
from ..physics.contact import force_scale
from ..physics.dynamics import (
    EV_BREAKAWAY,
    EV_CONTACT_A,
    EV_CONTACT_B,
    EV_DECELERATION,
    EV_FLOW_REGIME,
    EV_MODE_RESELECT,
    EV_PISTON_END,
    EV_PISTON_HEAD,
    EV_RAIL_END,
    EV_SLACK,
    EV_STICK,
    EV_STROKE_END,
    N_EVENTS,
    N_FLOW_BOUNDARIES,
    contact_at,
    evaluate,
    event_functions,
    event_scale,
    initial_mode,
    mode_at,
    piston_body_mass,
    rod_volume,
    total_energy,
)
from ..physics.kernel import kernel
from ..physics.valve import valve_moving
from ..physics.variant import options_off
from .error_control import nominal_size, state_count, state_ok
from .rosenbrock import N_WORK, dense_output, jacobian, rodas4_step, spectral_radius
from .runge_kutta import dopri5_dense, dopri5_step, dopri5_stiffness, rk4_step

METHOD_RK4 = 0
METHOD_DOPRI5 = 1
METHOD_RODAS4 = 2
METHOD_AUTO = 3  # DOPRI5, switching to Rodas4 for good once the launch turns stiff
STIFF_RATIO = 3.25  # h |lambda| above which a DOPRI5 step is limited by stability
STIFF_STEPS = 15    # ... in this many accepted steps before a switch (as DOPRI5's code)
CALM_RATIO = 3.0    # h |lambda| of a Rodas4 step below which DOPRI5 can take it
CALM_STEPS = 3      # ... in this many accepted steps in a row before switching back
PI_BETA = 0.04      # DOPRI5's PI step control: weight of the last accepted error
LOCATE_FRACTION = 1e-3  # an event is located to this fraction of rtol (see _location_tolerance)
KINK_FRACTION = 1.0     # ... a flow-regime boundary to this fraction (see _location_tolerance)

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
# (10-14 are the batch's own codes, see batch.STATUS_NAMES)
ST_CABLE_SLACK = 15   # a rigid cable's tension fell to zero (it would have to push)

MAX_EVENTS = 256

# summary accumulators (returned as one array)
ACC_PEAK_A = 0       # peak shuttle acceleration while sliding [m/s^2]
ACC_PEAK_PULL = 1    # peak cable tension [N]
ACC_MAX_FRICTION = 2  # peak total rail friction while sliding [N]
ACC_PEAK_PC = 3      # peak cylinder pressure, absolute [Pa]
ACC_T_BREAK = 4      # breakaway time [s] (NaN if none)
ACC_T_LIFT = 5       # first front-wheel lift (station B to the upper rail) [s]
ACC_T_SEP = 6        # separation time [s]
ACC_SEP_EVENT = 7    # event code of the separation (-1 if none)
ACC_E0 = 8           # total energy at t = 0 [J]
ACC_E_END = 9        # total energy at the end [J]
ACC_MAX_DE = 10      # max |E(t) - E(0)| over the stored points [J]
ACC_T_STICK = 11     # first time the sliding shuttle came to rest (NaN if never) [s]
ACC_MIN_DECEL = 12   # least margin a - a_free of the deceleration event past the peak [m/s^2]
N_ACC = 13


@kernel
def _take_step(method, t, y, f0, h, p, stage, mode, K, J, LU, y1, aux, rtol, atol, paper):
    """One step of the chosen method; returns its scaled error norm (0 for RK4)."""
    if method == METHOD_RK4:
        rk4_step(t, y, f0, h, p, stage, mode, K, y1, aux, paper)
        return 0.0
    if method == METHOD_DOPRI5:
        return dopri5_step(t, y, f0, h, p, stage, mode, K, y1, aux, rtol, atol, paper)
    return rodas4_step(t, y, f0, h, p, stage, mode, J, LU, K, y1, aux, rtol, atol, paper)


@kernel
def _event_after(method, ev, t, y, f0, s, p, stage, mode, K, J, LU, ys, fs, aux, g, rtol, atol,
                 paper):
    """Event function ``ev`` at the state one real step of size s from (t, y)."""
    _take_step(method, t, y, f0, s, p, stage, mode, K, J, LU, ys, aux, rtol, atol, paper)
    evaluate(t + s, ys, p, stage, mode, fs, aux, paper)
    event_functions(t + s, ys, p, stage, aux, g, paper)
    return g[ev]


@kernel
def _location_tolerance(method, ev, p, rtol):
    """|g| within which event ``ev`` counts as located, of the event's
    natural size: LOCATE_FRACTION of rtol, at most 1e-10; KINK_FRACTION of
    rtol for a flow-regime boundary, a kink of f that is no answer (the
    step need only end near it); rk4: 1e-14, its convergence study must not
    see the location error. docs/engine.md, "Events"."""
    if method == METHOD_RK4:
        frac = 1e-14
    elif EV_FLOW_REGIME <= ev < EV_FLOW_REGIME + 2 * N_FLOW_BOUNDARIES:
        frac = KINK_FRACTION * rtol
    else:
        frac = min(1e-10, LOCATE_FRACTION * rtol)
    return frac * event_scale(p, ev)


@kernel
def _illinois_point(s_lo, g_lo, s_hi, g_hi):
    """Next trial of the Illinois method: the secant through the bracket
    ends, or its middle if that falls outside."""
    if g_hi == g_lo:  # a flat bracket (an event firing from exactly 0)
        return 0.5 * (s_lo + s_hi)
    s = (s_lo * g_hi - s_hi * g_lo) / (g_hi - g_lo)
    return s if s_lo < s < s_hi else 0.5 * (s_lo + s_hi)


@kernel
def _illinois_update(s, gs, s_lo, g_lo, s_hi, g_hi, side, strict):
    """Shrink the bracket [s_lo (g > 0), s_hi (g <= 0)] with the trial (s, gs);
    halve the kept end's value when the same end moves twice (Illinois).
    ``strict``: the event fires from exactly 0 (breakaway of a shuttle held
    by no friction at no pull), so only g < 0 counts as fired and a trial
    on the g = 0 plateau before the first pull moves the lower end."""
    if gs < 0.0 or (gs == 0.0 and not strict):
        if side == -1:
            g_lo *= 0.5
        return s_lo, g_lo, s, gs, -1
    if side == 1:
        g_hi *= 0.5
    return s, gs, s_hi, g_hi, 1


@kernel
def _dense_guess(method, ev, t, y, y1, h, g_lo, g_hi, p, stage, mode, K, ys, fs, aux, g, tol_g,
                 paper):
    """Root of event ``ev`` on the dense output of the last step (Rodas4's
    order 3, DOPRI5's order 4), as a step size in (0, h] (Illinois method;
    only f evaluations, no steps), to within tol_g of zero or a bracket at
    round-off; ys, fs and g are scratch for the trial points' state, f and
    event functions. Returns (s, f evaluations)."""
    s_lo, s_hi = 0.0, 1.0
    side = np.int64(0)  # not a literal 0: one compiled _illinois_update (see _log_event)
    strict = g_lo == 0.0
    n = state_count(p, paper)
    evals = 0
    for _ in range(60):
        if s_hi - s_lo <= 1e-13:
            break
        s = _illinois_point(s_lo, g_lo, s_hi, g_hi)
        if method == METHOD_DOPRI5:
            dopri5_dense(y, y1, K, h, s, ys, n)
        else:
            dense_output(y, y1, K, s, ys, n)
        evaluate(t + s * h, ys, p, stage, mode, fs, aux, paper)
        event_functions(t + s * h, ys, p, stage, aux, g, paper)
        evals += 1
        if abs(g[ev]) <= tol_g and not (strict and g[ev] >= 0.0):
            return s * h, evals
        s_lo, g_lo, s_hi, g_hi, side = _illinois_update(s, g[ev], s_lo, g_lo, s_hi, g_hi, side,
                                                        strict)
    return s_hi * h, evals


@kernel
def _locate(method, ev, t, y, f0, h, g_lo, g_hi, s_guess, p, stage, mode, K, J, LU, aux,
            rtol, atol, ys, fs, g, paper):
    """Step size s in (0, h] at which event ``ev`` fires, given g_lo > 0 at
    s = 0 and g_hi <= 0 at s = h: the Illinois method on real steps, tried
    first at ``s_guess`` when one is given (> 0). It stops at a trial whose
    event function is within its location tolerance of zero (or when the
    bracket is at round-off, returning its end where the event has
    happened). Returns (s, number of trial steps, whether ``ys`` holds the
    state one real step s from (t, y): then the caller need not take that
    step again). ``fs`` and ``g`` are scratch for f and the event functions
    at the trial points."""
    tol_g = _location_tolerance(method, ev, p, rtol)
    tol_s = 1e-14 * max(1.0, t) + 1e-15
    s_lo, s_hi = 0.0, h
    trials = 0
    side = np.int64(0)  # not a literal 0: one compiled _illinois_update (see _log_event)
    strict = g_lo == 0.0
    s = s_guess if 0.0 < s_guess < h else -1.0
    for _ in range(100):
        if s_hi - s_lo <= tol_s:
            break
        if s < 0.0:
            s = _illinois_point(s_lo, g_lo, s_hi, g_hi)
        gs = _event_after(method, ev, t, y, f0, s, p, stage, mode, K, J, LU, ys, fs, aux, g,
                          rtol, atol, paper)
        trials += 1
        if abs(gs) <= tol_g and not (strict and gs >= 0.0):
            return s, trials, True
        s_lo, g_lo, s_hi, g_hi, side = _illinois_update(s, gs, s_lo, g_lo, s_hi, g_hi, side,
                                                        strict)
        s = -1.0
    return s_hi, trials, False


@kernel
def _method_constants(method):
    """(f evaluations per step, order of the error estimate's step-size rule)."""
    if method == METHOD_RK4:
        return 3, 4.0
    if method == METHOD_DOPRI5:
        return 6, 5.0
    return 6, 4.0


@kernel
def _crossing_step(g0, g1, h):
    """A step 2 % past the earliest event crossing in a step of size h with
    event functions g0 at its start and g1 at its end, from the linear
    interpolation of g (h if no event function crosses)."""
    s = 1.0
    for i in range(g0.shape[0]):
        if g0[i] > 0.0 and g1[i] <= 0.0:
            s = min(s, g0[i] / (g0[i] - g1[i]))
    return h if s >= 1.0 else h * min(1.0, 1.02 * s + 1e-3)


@kernel
def _rest_tolerance(p, aux):
    """Acceleration below which a shuttle at rest counts as pushed back
    [m/s^2]: the relative 1e-9 of the normal-force test (contact.force_scale)
    over the moving mass."""
    return 1e-9 * force_scale(p[P.MASS], p[P.G], aux[P.AX_TCABLE]) / p[P.MASS]


@kernel
def _copy(dst, src):
    """dst[i] = src[i] for every i of src, as a plain loop (an array
    assignment would compile numba's broadcast checks and their error
    messages: about 3 s of the cold compile)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@njit(cache=True, error_model="numpy")
def _grow(arr, n_new):
    out = np.empty((n_new,) + arr.shape[1:], dtype=arr.dtype)
    flat, old = out.reshape(-1), arr.reshape(-1)
    for i in range(old.shape[0]):
        flat[i] = old[i]
    return out


@kernel
def _accumulate(acc, y, aux, stage, p, paper):
    """Fold one stored point into the summary accumulators."""
    if stage == P.STAGE_SLIDING:
        if aux[P.AX_A] < acc[ACC_PEAK_A]:  # past the peak: how near a separation by deceleration
            acc[ACC_MIN_DECEL] = min(acc[ACC_MIN_DECEL], aux[P.AX_A] - aux[P.AX_AFREE])
        acc[ACC_PEAK_A] = max(acc[ACC_PEAK_A], aux[P.AX_A])
        acc[ACC_MAX_FRICTION] = max(acc[ACC_MAX_FRICTION], aux[P.AX_F1] + aux[P.AX_F2])
    acc[ACC_PEAK_PULL] = max(acc[ACC_PEAK_PULL], aux[P.AX_TCABLE])
    acc[ACC_PEAK_PC] = max(acc[ACC_PEAK_PC], y[P.S_PC])
    E = total_energy(y, p, paper)
    acc[ACC_E_END] = E
    acc[ACC_MAX_DE] = max(acc[ACC_MAX_DE], abs(E - acc[ACC_E0]))


@kernel
def _log_event(ev_code, ev_t, ev_y, ev_mode, n_ev, code, t, y, mode):
    """Append one event to the log if it has room; returns the new count.

    Its callers pass np.int64 values, not literal constants: numba compiles a
    function once for every literal an argument is given (a compile of its
    own, about 0.1 s of the cold start each), once for all int64 values."""
    if n_ev < ev_code.shape[0]:
        ev_code[n_ev] = code
        ev_t[n_ev] = t
        _copy(ev_y[n_ev], y)
        ev_mode[n_ev] = mode
        n_ev += 1
    return n_ev


@kernel
def _note_wheel_lift(acc, before, mode, t):
    """Record the first time station B moves from the lower to the upper rail."""
    if (before & 2) == 0 and (mode & 2) == 2 and math.isnan(acc[ACC_T_LIFT]):
        acc[ACC_T_LIFT] = t


@njit(cache=True, error_model="numpy")
def initial_state(p):
    """State at t = 0: tank charged, cylinder at ambient, shuttle at rest."""
    y = np.zeros(P.N_STATES)
    y[P.S_PT] = p[P.P_T0]
    y[P.S_MT] = p[P.P_T0] * p[P.V_T] / (p[P.R] * p[P.T_T0])
    y[P.S_PC] = p[P.P_ATM]
    y[P.S_MC] = p[P.P_ATM] * p[P.V_0] / (p[P.R] * p[P.T_ATM])
    if p[P.ROD_SIDE] != 0.0:  # rod side at ambient, piston at x_p = 0 (section 11.4)
        y[P.S_PR] = p[P.P_ATM]
        y[P.S_MR] = p[P.P_ATM] * rod_volume(0.0, p) / (p[P.R] * p[P.T_ATM])
    return y


@njit(cache=True, error_model="numpy")
def integrate(p, method, rtol, atol, h0, t_max, max_steps, allow_t_end, record, h_max=np.inf,
              paper=None):
    """Integrate one launch from valve opening to separation.

    Returns, in order: the stored points (t, y, stage, mode) at every accepted
    step and both sides of each event (only the last point unless
    ``record``; steps are at most ``h_max`` long; ``paper``: the model
    variant, physics/variant.py), the event log (code, t,
    state, mode after), the status
    (ST_*), the counts (accepted steps, rejected steps, f evaluations), the
    summary accumulators (ACC_*) and the number of switches between DOPRI5
    and Rodas4 (method auto; 0 otherwise).
    """
    if paper is not None and not options_off(p):
        raise ValueError("integrate: the PAPER variant needs every option off")
    n = P.N_STATES
    cap = 4096 if record else 2
    T_out = np.empty(cap)
    Y_out = np.empty((cap, n))
    stage_out = np.empty(cap, dtype=np.int64)
    mode_out = np.empty(cap, dtype=np.int64)
    ev_cap = MAX_EVENTS if record else 1
    ev_code = np.empty(ev_cap, dtype=np.int64)
    ev_t = np.empty(ev_cap)
    ev_y = np.empty((ev_cap, n))
    ev_mode = np.empty(ev_cap, dtype=np.int64)
    n_ev = np.int64(0)  # np.int64, not the literal 0: see _log_event
    n_events_total = 0
    acc = np.zeros(N_ACC)
    acc[ACC_T_BREAK] = np.nan
    acc[ACC_T_LIFT] = np.nan
    acc[ACC_T_SEP] = np.nan
    acc[ACC_T_STICK] = np.nan
    acc[ACC_SEP_EVENT] = -1.0
    acc[ACC_MIN_DECEL] = np.inf

    y = initial_state(p)
    t = 0.0
    stage = P.STAGE_HELD
    mode = initial_mode(p)
    status = -1
    if mode < 0:
        status = ST_NO_REST_MODE
        mode = 0

    # zeros: the steps touch only the first state_count(p) entries (model.md 11)
    K = np.zeros((N_WORK, n))
    J = np.zeros((n, n))
    LU = np.empty((n, n))
    aux = np.empty(P.N_AUX)
    aux_s = np.empty(P.N_AUX)  # scratch: aux of trial points that must not overwrite aux
    f0 = np.zeros(n)
    y1 = np.zeros(n)
    f1 = np.zeros(n)
    g0 = np.empty(N_EVENTS)
    g1 = np.empty(N_EVENTS)
    ys_loc = np.zeros(n)  # the event location's trial state (zeros: see K)
    fs_loc = np.zeros(n)  # ... f there
    g_loc = np.empty(N_EVENTS)  # ... and the event functions (scratch)
    y_ev = np.zeros(n)
    ev_found = np.empty(N_EVENTS, dtype=np.int64)
    s_guess = np.empty(N_EVENTS)
    evaluate(t, y, p, stage, mode, f0, aux, paper)
    event_functions(t, y, p, stage, aux, g0, paper)
    acc[ACC_E0] = total_energy(y, p, paper)
    _accumulate(acc, y, aux, stage, p, paper)
    T_out[0] = t
    _copy(Y_out[0], y)
    stage_out[0] = stage
    mode_out[0] = mode
    n_out = 1
    n_acc = 0
    n_rej = 0
    nfev = 1
    h = h0
    need_jac = True
    rejected = False  # the last step attempt was rejected
    auto = method == METHOD_AUTO
    if auto:
        method = METHOD_DOPRI5
    err_old = 1e-4  # error of the last accepted step (DOPRI5's PI control)
    h_acc = 0.0  # the last accepted step and its error (predictive control; 0: none)
    err_acc = 1.0
    n_stiff = 0  # DOPRI5 steps that looked stiff (auto), see dopri5_stiffness
    n_calm = 0  # (DOPRI5) steps since the last stiff one; (Rodas4) calm steps in a row
    rho = 0.0   # spectral radius of the last Jacobian (auto)
    n_switch = 0  # switches between DOPRI5 and Rodas4 (auto)
    inv_size = np.empty(n)  # 1 / nominal size of each state (the stiffness test)
    for i in range(n):
        inv_size[i] = 1.0 / nominal_size(p, i)
    step_evals, order = _method_constants(method)

    while status < 0:
        if record and n_out + 2 >= T_out.shape[0]:  # room for a step and an event point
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
        elif stage == P.STAGE_SLIDING and y[P.S_V] <= 0.0 and f0[P.S_V] < -_rest_tolerance(p, aux):
            # at rest and pushed back: it never slides backwards. Not on the
            # round-off of a located breakaway (|a| within the tolerance of the
            # normal-force test): that would stick and break away again at
            # the same instant, without end (chatter)
            ev = EV_STICK
        elif stage == P.STAGE_SLIDING and p[P.ELASTIC] == 0.0 and g0[EV_SLACK] < 0.0:
            ev = EV_SLACK  # a rigid cable that would already have to push
        else:
            if method == METHOD_RODAS4 and need_jac:
                jacobian(t, y, f0, p, stage, mode, J, K, aux, paper)
                nfev += 7 if valve_moving(t, p, paper) else 6
                need_jac = False
                if auto:
                    rho = spectral_radius(J, K, p, paper)
            h_try = min(h, h_max, t_max - t)
            err = _take_step(method, t, y, f0, h_try, p, stage, mode, K, J, LU, y1, aux,
                             rtol, atol, paper)
            nfev += step_evals
            ok = state_ok(y1, p, paper)
            if method != METHOD_RK4:
                if not ok or not math.isfinite(err) or err > 1.0:
                    n_rej += 1
                    rejected = True
                    if ok and math.isfinite(err):
                        h = h_try * max(0.2, 0.9 * err ** (-1.0 / order))
                        # a step across a kink of f (an event: a flow-regime
                        # boundary, the valve fully open) fails however small
                        # it gets until it ends near the kink: end the next
                        # trial just past the crossing, where the event is
                        # then located with steps that stay on one side
                        evaluate(t + h_try, y1, p, stage, mode, f1, aux_s, paper)
                        event_functions(t + h_try, y1, p, stage, aux_s, g1, paper)
                        nfev += 1
                        h = min(h, _crossing_step(g0, g1, h_try))
                    else:
                        h = 0.25 * h_try
                    if h < 1e-14 * max(1.0, t):
                        status = ST_STEP_UNDERFLOW
                    continue
            elif not ok:
                finite = math.isfinite(y1[0] + y1[1] + y1[2] + y1[3])
                status = ST_GAS_STATE if finite else ST_NON_FINITE
                break
            if method == METHOD_DOPRI5:
                # first same as last: its 7th stage was f (and aux) at y1
                _copy(f1, K[6])
            else:
                evaluate(t + h_try, y1, p, stage, mode, f1, aux, paper)
                nfev += 1
            event_functions(t + h_try, y1, p, stage, aux, g1, paper)
            if auto and method == METHOD_DOPRI5:
                if dopri5_stiffness(K, inv_size, state_count(p, paper)) > STIFF_RATIO:
                    n_stiff += 1
                    n_calm = 0
                else:
                    n_calm += 1
                    if n_calm >= 6:
                        n_stiff = 0

            # the events that fire in this step: g falls from > 0 to <= 0;
            # breakaway also from exactly 0 (a frictionless level shuttle
            # breaks away at the first pull)
            n_found = 0
            for i in range(N_EVENTS):
                falls = g0[i] > 0.0 and g1[i] <= 0.0
                if falls or (i == EV_BREAKAWAY and g0[i] == 0.0 and g1[i] < 0.0):
                    ev_found[n_found] = i
                    s_guess[n_found] = -1.0
                    if method == METHOD_RODAS4 or method == METHOD_DOPRI5:
                        # scratch rows the step's dense output does not use
                        row = 6 if method == METHOD_RODAS4 else 9
                        s_guess[n_found], evals = _dense_guess(
                            method, i, t, y, y1, h_try, g0[i], g1[i], p, stage, mode, K, K[row],
                            K[row + 1], aux, g_loc, _location_tolerance(method, i, p, rtol),
                            paper,
                        )
                        nfev += evals
                    n_found += 1
            s_ev = h_try
            stepped = False  # y_ev holds the state one real step s_ev from (t, y)
            for k in range(n_found):
                i = ev_found[k]
                s, trials, exact = _locate(method, i, t, y, f0, h_try, g0[i], g1[i], s_guess[k],
                                           p, stage, mode, K, J, LU, aux, rtol, atol, ys_loc,
                                           fs_loc, g_loc, paper)
                nfev += trials * (step_evals + 1)
                if s < s_ev or ev < 0:
                    ev = i
                    s_ev = s
                    stepped = exact
                    if exact:
                        _copy(y_ev, ys_loc)
            if ev >= 0 and s_ev < h_try:
                if stepped:  # the located trial was that step: the same numbers
                    _copy(y1, y_ev)
                else:
                    _take_step(method, t, y, f0, s_ev, p, stage, mode, K, J, LU, y1, aux, rtol,
                               atol, paper)
                    nfev += step_evals
                h_try = s_ev
            t = t + h_try
            _copy(y, y1)
            n_acc += 1
            need_jac = True
            if method != METHOD_RK4 and ev < 0:
                # no growth right after a rejection (Hairer & Wanner's facmax = 1):
                # the error constant is changing there, and growing at once
                # was rejected again, ~1,000-fold, on the approach to a kink
                grow = 1.0 if rejected else 5.0
                if method != METHOD_DOPRI5:
                    fac = 0.9 * max(err, 1e-10) ** (-1.0 / order)
                else:
                    # PI control (Gustafsson; the beta of Hairer & Wanner's
                    # DOPRI5): the last accepted error damps the growth, so a
                    # step limited by stability does not oscillate about its
                    # limit with a rejection every few steps
                    fac = 0.9 * max(err, 1e-10) ** (PI_BETA * 0.75 - 1.0 / order) * (
                        err_old ** PI_BETA)
                    err_old = max(err, 1e-4)
                if h_acc > 0.0:
                    # Gustafsson's predictive control (Hairer & Wanner, Solving
                    # ODEs II, section IV.8; their RADAU5): an error constant
                    # err / h^order that grows from step to step (the subsonic
                    # flow law's square root as q -> 1) would fail the next
                    # step; the smaller of the two factors
                    fac = min(fac, 0.9 * (h_try / h_acc) * (
                        err_acc / max(err, 1e-10) ** 2) ** (1.0 / order))
                h_acc = h_try
                err_acc = max(err, 1e-2)
                h = h_try * min(grow, max(0.2, fac))
            elif ev >= 0:
                h_acc = 0.0  # a new piece of the solution: no error history
            rejected = False
            if auto and n_stiff >= STIFF_STEPS and method == METHOD_DOPRI5:
                method = np.int64(METHOD_RODAS4)  # stiff: the L-stable method (auto)
                step_evals, order = _method_constants(method)
                n_stiff = 0
                n_calm = 0
                n_switch += 1
                h_acc = 0.0
            elif auto and method == METHOD_RODAS4:
                # no longer stiff: DOPRI5 is stable at these steps and costs
                # less than half a Rodas4 step (Jacobian and LU)
                n_calm = n_calm + 1 if h_try * rho <= CALM_RATIO else 0
                if n_calm >= CALM_STEPS:
                    method = np.int64(METHOD_DOPRI5)
                    step_evals, order = _method_constants(method)
                    h = min(h, CALM_RATIO / rho)
                    err_old = 1e-4
                    h_acc = 0.0
                    n_stiff = 0
                    n_calm = 0
                    n_switch += 1
            if record:
                T_out[n_out] = t
                _copy(Y_out[n_out], y)
                stage_out[n_out] = stage
                mode_out[n_out] = mode
                n_out += 1

        if ev >= 0:
            # state transition at the event (model.md sections 1 and 6)
            evaluate(t, y, p, stage, mode, f1, aux, paper)
            _accumulate(acc, y, aux, stage, p, paper)
            before = mode
            if ev == EV_BREAKAWAY:
                stage = P.STAGE_SLIDING
                mode = mode_at(p, mode, p[P.MU_K], aux)
                acc[ACC_T_BREAK] = t
            elif ev == EV_CONTACT_A or ev == EV_CONTACT_B:
                flipped = mode ^ (1 if ev == EV_CONTACT_A else 2)
                mu = p[P.MU_K] if stage == P.STAGE_SLIDING else p[P.MU_S]
                mode = mode_at(p, flipped, mu, aux)
            elif ev == EV_STICK:
                y[P.S_V] = 0.0
                if math.isnan(acc[ACC_T_STICK]):
                    acc[ACC_T_STICK] = t
                a_s = contact_at(p, mode, p[P.MU_S], aux)[0]
                if a_s <= 0.0:
                    stage = P.STAGE_HELD
            elif ev == EV_PISTON_HEAD or ev == EV_PISTON_END:
                # inelastic stop of the piston on the cylinder head or at the
                # end of its stroke (model.md 11.5)
                y[P.S_WSTOP] += 0.5 * piston_body_mass(p) * y[P.S_VP] ** 2
                y[P.S_VP] = 0.0
                y[P.S_XP] = 0.0 if ev == EV_PISTON_HEAD else p[P.STROKE]
            elif ev == EV_SLACK and p[P.ELASTIC] == 0.0:
                status = ST_CABLE_SLACK
            elif ev == EV_DECELERATION or ev == EV_STROKE_END or ev == EV_RAIL_END:
                stage = P.STAGE_SEPARATED
                status = ST_SEPARATED
                acc[ACC_T_SEP] = t
                acc[ACC_SEP_EVENT] = ev
            if mode < 0:
                status = ST_LEFT_RAIL
                mode = before
            _note_wheel_lift(acc, before, mode, t)
            n_events_total += 1
            if n_events_total > MAX_EVENTS:
                status = ST_TOO_MANY_EVENTS
            if record:
                n_ev = _log_event(ev_code, ev_t, ev_y, ev_mode, n_ev, ev, t, y, mode)
            if record and stage != P.STAGE_SEPARATED:
                T_out[n_out] = t
                _copy(Y_out[n_out], y)
                stage_out[n_out] = stage
                mode_out[n_out] = mode
                n_out += 1
            need_jac = True

        if ev < 0:
            # a plain step: f, aux and g at the new point were computed for
            # the event search
            _copy(f0, f1)
            _copy(g0, g1)
        else:
            evaluate(t, y, p, stage, mode, f0, aux, paper)
            nfev += 1
            event_functions(t, y, p, stage, aux, g0, paper)
            g0[ev] = 0.0  # handled: re-armed once its function is positive again
        if stage != P.STAGE_SEPARATED:
            _accumulate(acc, y, aux, stage, p, paper)
        if status < 0:
            # a contact that went negative without a located crossing (it
            # started the step at round-off below zero): choose the mode anew
            tol = 1e-9 * force_scale(p[P.MASS], p[P.G], aux[P.AX_TCABLE])
            if g0[EV_CONTACT_A] < -tol or g0[EV_CONTACT_B] < -tol:
                mu = p[P.MU_K] if stage == P.STAGE_SLIDING else p[P.MU_S]
                before = mode
                mode = mode_at(p, mode, mu, aux)
                if mode < 0:
                    status = ST_LEFT_RAIL
                    mode = before
                else:
                    _note_wheel_lift(acc, before, mode, t)
                    if record:
                        n_ev = _log_event(ev_code, ev_t, ev_y, ev_mode, n_ev,
                                          np.int64(EV_MODE_RESELECT), t, y, mode)
                evaluate(t, y, p, stage, mode, f0, aux, paper)
                event_functions(t, y, p, stage, aux, g0, paper)
                need_jac = True
    if not record:
        T_out[0] = t
        _copy(Y_out[0], y)
        stage_out[0] = stage
        mode_out[0] = mode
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
        acc,
        n_switch,
    )


@njit(cache=True, error_model="numpy")
def auxiliary_series(p, T_out, Y_out, stage_out, mode_out, paper=None):
    """Auxiliary outputs (params.AX_*) at every stored point, from the same
    :func:`evaluate` the integrators use."""
    m = T_out.shape[0]
    aux = np.empty((m, P.N_AUX))
    dy = np.empty(P.N_STATES)
    for j in range(m):
        evaluate(T_out[j], Y_out[j], p, stage_out[j], mode_out[j], dy, aux[j], paper)
    return aux


@njit(cache=True, error_model="numpy")
def energy_series(p, Y_out, paper=None):
    """Total energy E(t) of model.md section 8 at every stored point [J]."""
    m = Y_out.shape[0]
    E = np.empty(m)
    for j in range(m):
        E[j] = total_energy(Y_out[j], p, paper)
    return E
