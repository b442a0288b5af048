"""Error norm and state checks shared by the adaptive integrators
(model.md section 7)."""

import math

from ..physics import params as P
from ..physics.dynamics import piston_body_mass
from ..physics.kernel import kernel
from ..physics.variant import on


@kernel
def _piston_scale(p):
    """Piston travel that stretches the elastic cable by its stretch under
    the full initial pressure force [m] (model.md 11.5): the cable force is
    k n x_p - k s, so x_p must be controlled on the scale of the stretch,
    not of the stroke (an error of 1e-8 of the stroke was 1e-4 of a weak
    launch's velocity)."""
    n = p[P.RATIO]
    pull = p[P.ETA] * (p[P.P_T0] - p[P.P_ATM]) * p[P.A_P] / n
    return max(pull, 1.0) / (p[P.K_CABLE] * n)


@kernel
def _cable_frequency(p):
    """Natural frequency of the piston on the elastic cable [rad/s]:
    sqrt(n^2 k / (eta m)), m the piston's body mass (model.md 11.5)."""
    n = p[P.RATIO]
    return math.sqrt(n * n * p[P.K_CABLE] / (p[P.ETA] * piston_body_mass(p)))


@kernel
def nominal_size(p, i):
    """Nominal magnitude of state i, so one dimensionless atol fits all states."""
    if i >= P.N_PAPER_STATES:  # the options' states (model.md section 11)
        if i == P.S_MR:
            return p[P.SCALE_M]
        if i == P.S_PR:
            return p[P.SCALE_P]
        if i == P.S_XP or i == P.S_VP:  # their own only with an elastic cable
            if p[P.ELASTIC] == 0.0 or not p[P.K_CABLE] > 0.0:
                return p[P.SCALE_X] if i == P.S_XP else p[P.SCALE_V]
            if i == P.S_XP:
                return min(p[P.SCALE_X], _piston_scale(p))
            return min(p[P.SCALE_V], _piston_scale(p) * _cable_frequency(p))
        return p[P.SCALE_E]
    if i == P.S_MT or i == P.S_MC:
        return p[P.SCALE_M]
    if i == P.S_PT or i == P.S_PC:
        return p[P.SCALE_P]
    if i == P.S_X:
        return p[P.SCALE_X]
    if i == P.S_V:
        return p[P.SCALE_V]
    return p[P.SCALE_E]


@kernel
def state_count(p, paper=None):
    """Length of the state vector the integrators step: the paper model's
    N_PAPER_STATES, or all N_STATES when an option with states of its own
    is on (model.md section 11); the others then stay zero. (A constant
    in the PAPER variant, physics/variant.py.)"""
    return P.N_STATES if states_in_use(p, paper) > P.N_PAPER_STATES else P.N_PAPER_STATES


@kernel
def states_in_use(p, paper=None):
    """Number of states the launcher's model uses: the paper's 6 physical
    states and 4 audit integrals, plus those of the options switched on
    (model.md section 11). States of options that are off stay zero."""
    n = P.N_PAPER_STATES
    if on(paper, p, P.ROD_SIDE):
        n += 3  # rod-side mass, pressure, exhaust enthalpy
    if on(paper, p, P.ELASTIC):
        n += 4  # piston position, speed, damper work, stop loss
    if on(paper, p, P.PISTON):
        n += 1  # seal work
    if on(paper, p, P.HEAT):
        n += 1  # wall heat
    if on(paper, p, P.AERO):
        n += 2  # drag and thrust work
    return n


@kernel
def error_norm(err, y0, y1, p, rtol, atol, n, paper=None):
    """RMS of the local error scaled per state (atol x nominal size + rtol x
    |y|) over the states in use (the unused ones have zero error); n is
    state_count(p), which the caller has at hand."""
    total = 0.0
    # the paper's states in a loop of fixed length (unrolled by the
    # compiler: this is the hot path), then those of the options if used
    for i in range(P.N_PAPER_STATES):
        sc = atol * nominal_size(p, i) + rtol * max(abs(y0[i]), abs(y1[i]))
        total += (err[i] / sc) ** 2
    if n == P.N_PAPER_STATES:
        return math.sqrt(total / P.N_PAPER_STATES)
    for i in range(P.N_PAPER_STATES, P.N_STATES):
        sc = atol * nominal_size(p, i) + rtol * max(abs(y0[i]), abs(y1[i]))
        total += (err[i] / sc) ** 2
    return math.sqrt(total / states_in_use(p, paper))


@kernel
def state_ok(y, p, paper=None):
    """Finite, with positive gas masses and pressures (the rod side's too
    when it is modelled)."""
    for i in range(state_count(p, paper)):
        if not math.isfinite(y[i]):
            return False
    if on(paper, p, P.ROD_SIDE) and (y[P.S_MR] <= 0.0 or y[P.S_PR] <= 0.0):
        return False
    return y[P.S_MT] > 0.0 and y[P.S_PT] > 0.0 and y[P.S_MC] > 0.0 and y[P.S_PC] > 0.0
