"""Error norm and state checks shared by the adaptive integrators
(model.md section 7)."""

import math

from numba import njit

from . import params as P


@njit(cache=True)
def nominal_size(p, i):
    """Nominal magnitude of state i, so one dimensionless atol fits all states."""
    if i == P.S_MT or i == P.S_MC:
        return p[P.SCALE_M]
    if i == P.S_PT or i == P.S_PC:
        return p[P.SCALE_P]
    if i == P.S_X:
        return p[P.SCALE_X]
    if i == P.S_V:
        return p[P.SCALE_V]
    return p[P.SCALE_E]


@njit(cache=True)
def error_norm(err, y0, y1, p, rtol, atol):
    """RMS of the local error scaled per state: atol x nominal size + rtol x |y|."""
    total = 0.0
    for i in range(P.N_STATES):
        sc = atol * nominal_size(p, i) + rtol * max(abs(y0[i]), abs(y1[i]))
        total += (err[i] / sc) ** 2
    return math.sqrt(total / P.N_STATES)


@njit(cache=True)
def state_ok(y):
    """Finite, with positive gas masses and pressures."""
    for i in range(P.N_STATES):
        if not math.isfinite(y[i]):
            return False
    return y[P.S_MT] > 0.0 and y[P.S_PT] > 0.0 and y[P.S_MC] > 0.0 and y[P.S_PC] > 0.0
