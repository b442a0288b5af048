"""Explicit one-step methods (model.md section 7): classical RK4 (the
paper's method) and Dormand-Prince 5(4) with an embedded error estimate."""

import math

import numpy as np
from numba import njit

from ..physics.dynamics import evaluate
from .error_control import error_norm, nominal_size, state_count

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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def dopri5_stiffness(K, h, p, n):
    """h |lambda| of the last DOPRI5 step (Hairer, Norsett & Wanner, Solving
    ODEs I, section IV.2 / their code DOPRI5): the ratio of the change of f
    to the change of y between stages 6 and 7 (both at t + h), on the states
    scaled by their nominal sizes. Above about 3.25 the step is held back by
    stability, not accuracy: the problem is stiff there."""
    num = 0.0
    den = 0.0
    for i in range(n):
        dy = 0.0
        for j in range(6):
            dy += (_A[6, j] - _A[5, j]) * K[j, i]
        sc = nominal_size(p, i)
        num += ((K[6, i] - K[5, i]) / sc) ** 2
        den += (h * dy / sc) ** 2
    return h * math.sqrt(num / den) if den > 0.0 else 0.0
