"""A launch's states on a uniform output grid (``simulate(..., dt=)``,
``run --dt``), read from the dense output of the steps the solver took,
not by limiting its step.

The integrator stores the state at every accepted step and on both sides of
each event. Between two stored points the stage and contact mode are fixed,
so each grid time inside a step is read from that step's continuous
extension:

- rodas4: the method's own order-3 dense output (model.md section 7). The
  step is retaken from its stored start with the same size (same Jacobian,
  same stages, so the same step to round-off) to get the dense-output rows.
- dopri5, rk4: the cubic Hermite interpolant through the two ends with the
  model's derivatives there (local error O(h^4), as accurate as the steps'
  own error control asks for the state at the ends).
"""

import numpy as np
from numba import njit

from ..physics import params as P
from ..physics.dynamics import evaluate
from .error_control import state_count
from .methods import METHOD_RODAS4
from .rosenbrock import N_WORK, dense_output, jacobian, rodas4_step


@njit(cache=True, error_model="numpy")
def _hermite(y0, f0, y1, f1, h, s, out, n):
    """Cubic Hermite interpolant at the fraction s of a step of size h."""
    h00 = (1.0 + 2.0 * s) * (1.0 - s) ** 2
    h10 = s * (1.0 - s) ** 2
    h01 = s * s * (3.0 - 2.0 * s)
    h11 = s * s * (s - 1.0)
    for i in range(n):
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i]


@njit(cache=True, error_model="numpy")
def resample(p, method, T, Y, stage, mode, grid, rtol, atol):
    """States, stages and modes at the sorted times ``grid`` (all within
    [T[0], T[-1]]) from the stored steps (T, Y, stage, mode). A grid time on
    an event takes the state after the event."""
    n = P.N_STATES
    nd = state_count(p)
    m = grid.shape[0]
    Yg = np.zeros((m, n))
    stage_g = np.empty(m, dtype=np.int64)
    mode_g = np.empty(m, dtype=np.int64)
    K = np.zeros((N_WORK, n))
    J = np.zeros((n, n))
    LU = np.empty((n, n))
    aux = np.empty(P.N_AUX)
    f0 = np.zeros(n)
    f1 = np.zeros(n)
    y1 = np.zeros(n)
    out = np.zeros(n)
    last = T.shape[0] - 1
    j = 0
    for i in range(last):
        t0, t1 = T[i], T[i + 1]
        if t1 <= t0:
            continue  # the two sides of an event
        while j < m and (grid[j] < t1 or (i == last - 1 and grid[j] <= t1)):
            stage_g[j] = stage[i]
            mode_g[j] = mode[i]
            if grid[j] <= t0:
                Yg[j] = Y[i]
                j += 1
                continue
            h = t1 - t0
            s = (grid[j] - t0) / h
            y0 = Y[i]
            evaluate(t0, y0, p, stage[i], mode[i], f0, aux)
            if method == METHOD_RODAS4:
                jacobian(t0, y0, f0, p, stage[i], mode[i], J, K, aux)
                rodas4_step(t0, y0, f0, h, p, stage[i], mode[i], J, LU, K, y1, aux, rtol, atol)
                # every grid time of this step from the same dense output
                while j < m and (grid[j] < t1 or (i == last - 1 and grid[j] <= t1)):
                    dense_output(y0, y1, K, (grid[j] - t0) / h, out, nd)
                    Yg[j, :nd] = out[:nd]
                    Yg[j, nd:] = y0[nd:]
                    stage_g[j] = stage[i]
                    mode_g[j] = mode[i]
                    j += 1
            else:
                evaluate(t1, Y[i + 1], p, stage[i], mode[i], f1, aux)
                _hermite(y0, f0, Y[i + 1], f1, h, s, out, nd)
                Yg[j, :nd] = out[:nd]
                Yg[j, nd:] = y0[nd:]
                j += 1
    return Yg, stage_g, mode_g
