"""Rodas4: a stiffly accurate, L-stable Rosenbrock method of order 4 with an
embedded order-3 error estimate and a dense output of order 3 (model.md
section 7: the compiled engine for stiff launches).

Coefficients: Hairer & Wanner, Solving Ordinary Differential Equations II,
section IV.7, as published with their code RODAS (method 1). Each step
solves six linear systems with the one matrix E = I / (gamma h) - J.

The Jacobian J is computed by forward differences of the same
:func:`uavlaunch.dynamics.evaluate` every integrator uses. Only the six
physical states (gas masses and pressures, position, velocity; and the
rod-side gas and the piston of the options of model.md section 11) feed
back into the derivatives; the energy-audit integrals do not, so J has zero
columns there and the linear solve factors only the block of those states
(dynamic_size: 6 for the paper model, 8 or 10 with the options).
"""

import math

import numpy as np
from numba import njit

from ..physics import params as P
from ..physics.dynamics import evaluate
from ..physics.kernel import kernel
from ..physics.valve import valve_moving
from ..physics.variant import on
from .error_control import error_norm, nominal_size, state_count

GAMMA = 0.25
C2, C3, C4 = 0.386, 0.21, 0.63
D1, D2, D3, D4 = 0.25, -0.1043, 0.1035, -0.03620000000000023
A21 = 1.544
A31, A32 = 0.9466785280815826, 0.2557011698983284
A41, A42, A43 = 3.314825187068521, 2.896124015972201, 0.9986419139977817
A51, A52, A53, A54 = 1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950
C21 = -5.6688
C31, C32 = -2.430093356833875, -0.2063599157091915
C41, C42, C43 = -0.1073529058151375, -9.594562251023355, -20.47028614809616
C51, C52, C53, C54 = 7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160
C61, C62, C63, C64, C65 = (
    8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136,
    -6.058818238834054,
)
# dense output
D21, D22, D23, D24, D25 = (
    10.12623508344586, -7.487995877610167, -34.80091861555747, -7.992771707568823,
    1.025137723295662,
)
D31, D32, D33, D34, D35 = (
    -0.6762803392801253, 6.087714651680015, 16.43084320892478, 24.76722511418386,
    -6.594389125716872,
)

_EPS_SQRT = math.sqrt(2.220446049250313e-16)

# rows of the work array K
_K1, _K2, _K3, _K4, _K5, _K6 = 0, 1, 2, 3, 4, 5
_YS = 6     # stage state
_FS = 7     # stage derivative
_RHS = 8
_DFDT = 9   # df/dt (valve opening ramp)
_CONT2 = 10  # dense output coefficients
_CONT3 = 11
_PIV = 12   # pivot indices (stored as floats)
_Z = 13     # compact solution of the linear solve
_RDIAG = 14  # reciprocals of U's diagonal (the solves multiply, not divide)
N_WORK = 15


@kernel
def dynamic_size(p, paper=None):
    """Number of states that feed back into f: the paper's six, + 2 for the
    rod side, + 2 for the elastic cable's piston (see dynamic_state)."""
    return 6 + (2 if on(paper, p, P.ROD_SIDE) else 0) + (2 if on(paper, p, P.ELASTIC) else 0)


@kernel
def dynamic_state(p, j):
    """State index of the j-th state that feeds back into f: m_t, P_t, m_c,
    P_c, x, v, then the rod side's m_r, P_r and the piston's x_p, v_p when
    those options are on."""
    if j < 6:
        return j
    if p[P.ROD_SIDE] != 0.0:
        return P.S_MR + j - 6 if j < 8 else P.S_XP + j - 8
    return P.S_XP + j - 6


@kernel
def is_dynamic(p, i):
    """True if state i feeds back into f (see dynamic_state)."""
    if i < 6:
        return True
    if i == P.S_MR or i == P.S_PR:
        return p[P.ROD_SIDE] != 0.0
    if i == P.S_XP or i == P.S_VP:
        return p[P.ELASTIC] != 0.0
    return False


@kernel
def jacobian(t, y, f0, p, stage, mode, J, K, aux, paper=None):
    """Forward-difference Jacobian J[:, s] = df/dy_s for every state s that
    feeds back into f (the other columns stay zero) and, while the valve is
    opening or closing, K[_DFDT] = df/dt (zero otherwise)."""
    n = state_count(p, paper)
    ys = K[_YS]
    fs = K[_FS]
    for i in range(n):
        ys[i] = y[i]
    for j in range(dynamic_size(p, paper)):
        s = dynamic_state(p, j)
        delta = _EPS_SQRT * max(abs(y[s]), nominal_size(p, s))
        ys[s] = y[s] + delta
        evaluate(t, ys, p, stage, mode, fs, aux, paper)
        inv = 1.0 / delta
        for i in range(n):
            J[i, s] = (fs[i] - f0[i]) * inv
        ys[s] = y[s]
    dfdt = K[_DFDT]
    if valve_moving(t, p, paper):
        delta = _EPS_SQRT * max(t, 1e-6)
        evaluate(t + delta, y, p, stage, mode, fs, aux, paper)
        for i in range(n):
            dfdt[i] = (fs[i] - f0[i]) / delta
    else:
        for i in range(n):
            dfdt[i] = 0.0


@kernel
def spectral_radius(J, K, p, paper=None):
    """Estimate of the largest |eigenvalue| of df/dy [1/s] from the
    Jacobian's dynamic block (power iteration, 8 products from the states'
    nominal sizes). A guide for the automatic choice of method (the
    integrator's METHOD_AUTO), not a bound: a pair of equal-sized
    eigenvalues slows its convergence."""
    nd = dynamic_size(p, paper)
    v = K[_Z]
    w = K[_RHS]
    for j in range(nd):
        v[j] = nominal_size(p, dynamic_state(p, j))
    rho = 0.0
    for _ in range(8):
        vv = 0.0
        ww = 0.0
        for i in range(nd):
            si = dynamic_state(p, i)
            acc = 0.0
            for j in range(nd):
                acc += J[si, dynamic_state(p, j)] * v[j]
            w[i] = acc
            vv += v[i] * v[i]
            ww += acc * acc
        if not (ww > 0.0 and vv > 0.0):
            return 0.0
        rho = math.sqrt(ww / vv)
        scale = 1.0 / math.sqrt(ww)
        for i in range(nd):
            v[i] = w[i] * scale
    return rho


@njit(cache=True, inline="always", error_model="numpy")
def _lu(LU, piv, rdiag, nd):
    """LU factors of LU[:nd, :nd] in place, partial pivoting (pivot indices
    in piv, stored as floats; the reciprocals of U's diagonal in rdiag).
    Returns False if singular. Inlined, so the paper model's call with
    nd = 6 gets fixed-length loops."""
    for k in range(nd):
        m = k
        big = abs(LU[k, k])
        for i in range(k + 1, nd):
            if abs(LU[i, k]) > big:
                big = abs(LU[i, k])
                m = i
        piv[k] = m
        if big == 0.0:
            return False
        if m != k:
            for j in range(nd):
                LU[k, j], LU[m, j] = LU[m, j], LU[k, j]
        rdiag[k] = 1.0 / LU[k, k]
        for i in range(k + 1, nd):
            LU[i, k] *= rdiag[k]
            for j in range(k + 1, nd):
                LU[i, j] -= LU[i, k] * LU[k, j]
    return True


@kernel
def _factor(J, fac, LU, K, p, nd):
    """LU factors of fac I - J restricted to the nd states that feed back
    into f (compact numbering, see dynamic_state) into LU. Returns False if
    singular."""
    if nd == 6:
        # the paper model: the dynamic states are the leading six
        for i in range(6):
            for j in range(6):
                LU[i, j] = -J[i, j]
            LU[i, i] += fac
        return _lu(LU, K[_PIV], K[_RDIAG], 6)
    for i in range(nd):
        si = dynamic_state(p, i)
        for j in range(nd):
            LU[i, j] = -J[si, dynamic_state(p, j)]
        LU[i, i] += fac
    return _lu(LU, K[_PIV], K[_RDIAG], nd)


@njit(cache=True, inline="always", error_model="numpy")
def _substitute(LU, piv, rdiag, z, nd):
    """z = (LU)^-1 z in place (the pivots and reciprocal diagonal of
    _factor); inlined, like _lu."""
    for k in range(nd):
        m = int(piv[k])
        if m != k:
            z[k], z[m] = z[m], z[k]
    for i in range(1, nd):
        for j in range(i):
            z[i] -= LU[i, j] * z[j]
    for i in range(nd - 1, -1, -1):
        for j in range(i + 1, nd):
            z[i] -= LU[i, j] * z[j]
        z[i] *= rdiag[i]


@kernel
def _solve(LU, J, fac, K, b, x, p, n, nd):
    """x = (fac I - J)^-1 b over the first n states, using the factors of the
    dynamic block; the other rows follow from it because their columns of J
    are zero."""
    if nd == 6:
        # the dynamic states are the leading six (fixed-length loops: the
        # compiler unrolls them, this is the hot path)
        for i in range(6):
            x[i] = b[i]
        _substitute(LU, K[_PIV], K[_RDIAG], x, 6)
        inv_fac = 1.0 / fac
        for i in range(6, n):
            acc = b[i]
            for j in range(6):
                acc += J[i, j] * x[j]
            x[i] = acc * inv_fac
        return
    z = K[_Z]
    for i in range(nd):
        z[i] = b[dynamic_state(p, i)]
    _substitute(LU, K[_PIV], K[_RDIAG], z, nd)
    for i in range(n):
        if not is_dynamic(p, i):
            acc = b[i]
            for j in range(nd):
                acc += J[i, dynamic_state(p, j)] * z[j]
            x[i] = acc / fac
    for i in range(nd):
        x[dynamic_state(p, i)] = z[i]


@kernel
def rodas4_step(t, y, f0, h, p, stage, mode, J, LU, K, y1, aux, rtol, atol, paper=None):
    """One Rodas4 step of size h from (t, y) with f0 = f(t, y) and J, df/dt
    from :func:`jacobian` at (t, y). Writes y1 and the dense-output rows;
    returns the scaled error norm (inf if the matrix is singular)."""
    n = state_count(p, paper)
    fac = 1.0 / (GAMMA * h)
    nd = dynamic_size(p, paper)
    if not _factor(J, fac, LU, K, p, nd):
        return np.inf
    ys, fs, rhs, dfdt = K[_YS], K[_FS], K[_RHS], K[_DFDT]
    k1, k2, k3, k4, k5, k6 = K[_K1], K[_K2], K[_K3], K[_K4], K[_K5], K[_K6]
    ih = 1.0 / h
    # stage 1
    for i in range(n):
        rhs[i] = f0[i] + h * D1 * dfdt[i]
    _solve(LU, J, fac, K, rhs, k1, p, n, nd)
    # stage 2
    for i in range(n):
        ys[i] = y[i] + A21 * k1[i]
    evaluate(t + C2 * h, ys, p, stage, mode, fs, aux, paper)
    for i in range(n):
        rhs[i] = fs[i] + h * D2 * dfdt[i] + ih * C21 * k1[i]
    _solve(LU, J, fac, K, rhs, k2, p, n, nd)
    # stage 3
    for i in range(n):
        ys[i] = y[i] + A31 * k1[i] + A32 * k2[i]
    evaluate(t + C3 * h, ys, p, stage, mode, fs, aux, paper)
    for i in range(n):
        rhs[i] = fs[i] + h * D3 * dfdt[i] + ih * (C31 * k1[i] + C32 * k2[i])
    _solve(LU, J, fac, K, rhs, k3, p, n, nd)
    # stage 4
    for i in range(n):
        ys[i] = y[i] + A41 * k1[i] + A42 * k2[i] + A43 * k3[i]
    evaluate(t + C4 * h, ys, p, stage, mode, fs, aux, paper)
    for i in range(n):
        rhs[i] = fs[i] + h * D4 * dfdt[i] + ih * (C41 * k1[i] + C42 * k2[i] + C43 * k3[i])
    _solve(LU, J, fac, K, rhs, k4, p, n, nd)
    # stage 5
    for i in range(n):
        ys[i] = y[i] + A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]
    evaluate(t + h, ys, p, stage, mode, fs, aux, paper)
    for i in range(n):
        rhs[i] = fs[i] + ih * (C51 * k1[i] + C52 * k2[i] + C53 * k3[i] + C54 * k4[i])
    _solve(LU, J, fac, K, rhs, k5, p, n, nd)
    # embedded solution, then stage 6 gives the solution and the error
    for i in range(n):
        ys[i] += k5[i]
    evaluate(t + h, ys, p, stage, mode, fs, aux, paper)
    for i in range(n):
        rhs[i] = fs[i] + ih * (C61 * k1[i] + C62 * k2[i] + C63 * k3[i] + C64 * k4[i]
                               + C65 * k5[i])
    _solve(LU, J, fac, K, rhs, k6, p, n, nd)
    for i in range(n):
        y1[i] = ys[i] + k6[i]
        K[_CONT2, i] = D21 * k1[i] + D22 * k2[i] + D23 * k3[i] + D24 * k4[i] + D25 * k5[i]
        K[_CONT3, i] = D31 * k1[i] + D32 * k2[i] + D33 * k3[i] + D34 * k4[i] + D35 * k5[i]
    return error_norm(k6, y, y1, p, rtol, atol, n, paper)


@kernel
def dense_output(y0, y1, K, s, out, n):
    """State at the fraction s in [0, 1] of the last step (order 3):
    (1 - s) y0 + s (y1 + (1 - s) (d2 + s d3)), for the first n states."""
    for i in range(n):
        out[i] = (1.0 - s) * y0[i] + s * (y1[i] + (1.0 - s) * (K[_CONT2, i] + s * K[_CONT3, i]))
