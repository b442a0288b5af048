"""Explicit one-step methods (model.md section 7): classical RK4 (the
paper's method) and Dormand-Prince 5(4) with an embedded error estimate."""

import math

import numpy as np

from ..physics.dynamics import evaluate
from ..physics.kernel import kernel
from .error_control import error_norm, state_count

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


@kernel
def rk4_step(t, y, f0, h, p, stage, mode, K, y1, aux, paper=None):
    """Classical RK4 step of size h from (t, y), f0 = f(t, y); writes y1."""
    n = state_count(p, paper)
    ytmp = K[7]
    for i in range(n):
        ytmp[i] = y[i] + 0.5 * h * f0[i]
    evaluate(t + 0.5 * h, ytmp, p, stage, mode, K[1], aux, paper)
    for i in range(n):
        ytmp[i] = y[i] + 0.5 * h * K[1, i]
    evaluate(t + 0.5 * h, ytmp, p, stage, mode, K[2], aux, paper)
    for i in range(n):
        ytmp[i] = y[i] + h * K[2, i]
    evaluate(t + h, ytmp, p, stage, mode, K[3], aux, paper)
    for i in range(n):
        y1[i] = y[i] + h / 6.0 * (f0[i] + 2.0 * K[1, i] + 2.0 * K[2, i] + K[3, i])


@kernel
def dopri5_step(t, y, f0, h, p, stage, mode, K, y1, aux, rtol, atol, paper=None):
    """Dormand-Prince 5(4) step; writes the 5th-order y1 and returns the
    scaled error norm. K is a work array of at least (9, N_STATES)."""
    n = state_count(p, paper)
    ytmp = K[7]
    for i in range(n):
        K[0, i] = f0[i]
    for s in range(1, 7):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            ytmp[i] = y[i] + h * acc
        evaluate(t + _C[s] * h, ytmp, p, stage, mode, K[s], aux, paper)
    err = K[8]
    for i in range(n):
        y1[i] = ytmp[i]  # stage 7 was evaluated at the 5th-order solution (FSAL)
        acc = 0.0
        for j in range(7):
            acc += _E[j] * K[j, i]
        err[i] = h * acc
    return error_norm(err, y, y1, p, rtol, atol, n, paper)


# the 7th stage row minus the 6th: y7 - y6 = h sum_j _DA[j] K[j] (both at t + h)
_DA = _A[6, :6] - _A[5, :6]


@kernel
def dopri5_stiffness(K, inv_size, n):
    """h |lambda| of the last DOPRI5 step (Hairer, Norsett & Wanner, Solving
    ODEs I, section IV.2 / their code DOPRI5): the ratio of the change of f
    to the change of y between stages 6 and 7 (both at t + h), on the states
    scaled by their nominal sizes (inv_size[i] = 1 / nominal_size(p, i),
    computed once per launch). h cancels: y7 - y6 = h sum_j _DA[j] K[j], so
    h |K7 - K6| / |y7 - y6| = |K7 - K6| / |sum_j _DA[j] K[j]|. Above about
    3.25 the step is held back by stability, not accuracy: the problem is
    stiff there."""
    num = 0.0
    den = 0.0
    for i in range(n):
        dy = 0.0
        for j in range(6):
            dy += _DA[j] * K[j, i]
        df = (K[6, i] - K[5, i]) * inv_size[i]
        dy *= inv_size[i]
        num += df * df
        den += dy * dy
    return math.sqrt(num / den) if den > 0.0 else 0.0


# dense output of DOPRI5 (order 4; Hairer, Norsett & Wanner, Solving ODEs I,
# section II.6, after Shampine): the coefficients d_j of their code's CONTD5
_D1 = -12715105075.0 / 11282082432.0
_D3 = 87487479700.0 / 32700410799.0
_D4 = -10690763975.0 / 1880347072.0
_D5 = 701980252875.0 / 199316789632.0
_D6 = -1453857185.0 / 822651844.0
_D7 = 69997945.0 / 29380423.0


@kernel
def dopri5_dense(y0, y1, K, h, s, out, n):
    """State at the fraction s in [0, 1] of the last DOPRI5 step from y0 to
    y1 with stages K[0..6] (K[6] = f at y1), for the first n states:
    y0 + s (r2 + (1 - s) (r3 + s (r4 + (1 - s) r5))) with r2 = y1 - y0,
    r3 = h k1 - r2, r4 = r2 - h k7 - r3, r5 = h sum_j d_j k_j."""
    u = 1.0 - s
    for i in range(n):
        r2 = y1[i] - y0[i]
        r3 = h * K[0, i] - r2
        r4 = r2 - h * K[6, i] - r3
        r5 = h * (_D1 * K[0, i] + _D3 * K[2, i] + _D4 * K[3, i] + _D5 * K[4, i]
                  + _D6 * K[5, i] + _D7 * K[6, i])
        out[i] = y0[i] + s * (r2 + u * (r3 + s * (r4 + u * r5)))
