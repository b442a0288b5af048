"""The fast first pass of a launch at a named accuracy (docs/engine.md,
"The fast pass").

The tolerances of an accuracy (config/accuracy.py) are set by the hardest
designs of the measured set: weak launches that separate by deceleration,
where the separation instant is a shallow crossing of a(t) through the free
payload's deceleration and the answer's error reaches 25 x rtol. A launch
that ends at the end of the stroke or of the rail, well clear of such a
crossing, carries an error of about 1 x rtol. So a launch of the paper
model is solved first at the looser tolerances measured for those launches
(config/accuracy.py: MEASURED_FAST), and that answer is kept only if it

* separated at the end of the stroke or of the rail, and
* never came near a separation by deceleration: past the peak
  acceleration, a - a_free stayed above FAST_MARGIN x (g + 1) m/s^2 (the
  deceleration event's own scale). On the measured set the one design
  whose cause changed with the tolerance had a margin of 1.1e-3.

Any other launch is solved again at the accuracy's own tolerances.

A launch whose valve starves the cylinder is not tried fast at all: its
fast answer would not stand (its pull decays during the stroke, and it
separates by deceleration or close to it), so the fast pass would only add
its cost. :func:`fill_ratio` measures that from the design alone, before
any solve: the time the valve's choked flow needs to fill the cylinder to
tank pressure over the travel, over the time the full pressure force would
need to run that travel. On the measured set every launch whose fast
answer did not stand had a ratio above 10, and 99 % of those whose answer
stood were below 24 (benchmarks/design_set_speed.py); above FILL_RATIO the
launch is solved once, at the accuracy's own tolerances. The rule chooses
which of the two measured solves runs first; it never changes what an
answer is held to.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..physics import params as P
from ..physics.dynamics import EV_RAIL_END, EV_STROKE_END
from ..physics.gas import RHO_REF, T_REF
from ..physics.variant import PAPER
from .integrators import ACC_MIN_DECEL, ACC_SEP_EVENT, METHOD_RK4, ST_SEPARATED, integrate

FAST_MARGIN = 0.1
"""Least margin a - a_free past the peak, in units of (g + 1) m/s^2, for the
fast pass's answer to stand (about 1 m/s^2; 100 x the margin of the
design whose separation cause changed with the tolerance)."""


FILL_RATIO = 15.0
"""Fill time / run time above which a launch is valve-limited: solved once
at the accuracy's tolerances, without a fast pass (see :func:`fill_ratio`)."""


@njit(cache=True, error_model="numpy")
def fill_ratio(p):
    """Fill time / run time of a launch (parameter vector p): the gas mass
    that fills the cylinder's dead volume and swept volume over the travel
    at the initial tank pressure and temperature, over the valve's choked
    flow at that state (model.md section 2), against sqrt(2 x M / F), the
    time to run the travel x with the moving mass M under the full initial
    pressure force F through the tackle. Large: the valve, not the
    cylinder, limits the launch. (Compiled: it runs before every launch
    at a named accuracy.)"""
    P0 = p[P.P_T0]
    T0 = p[P.T_T0]
    if p[P.VALVE_KIND] == 0.0:
        choked = p[P.S_VALVE] * P0 * p[P.C_CHOKED] / math.sqrt(T0)
    else:
        choked = p[P.C_VALVE] * RHO_REF * P0 * math.sqrt(T_REF / T0)
    travel = min(p[P.STROKE] * p[P.RATIO], p[P.X_RAIL])
    fill = P0 * (p[P.V_0] + p[P.A_P] * travel / p[P.RATIO]) / (p[P.R] * T0)
    pull = p[P.ETA] * (P0 - p[P.P_ATM]) * p[P.A_P] / p[P.RATIO]
    run = math.sqrt(2.0 * travel * p[P.MASS] / max(pull, 1e-300))
    return fill / choked / run


@njit(cache=True, error_model="numpy")
def fill_ratios(Pm):
    """:func:`fill_ratio` of every row of a parameter matrix."""
    out = np.empty(Pm.shape[0])
    for i in range(Pm.shape[0]):
        out[i] = fill_ratio(Pm[i])
    return out


def valve_limited(p) -> np.ndarray | bool:
    """Whether a launch (parameter vector), or each row of a parameter
    matrix, is solved without a fast pass: :func:`fill_ratio` above
    FILL_RATIO."""
    p = np.asarray(p)
    return (fill_ratios(p) if p.ndim == 2 else fill_ratio(p)) > FILL_RATIO


def uses_fast_pass(paper, method: int, pinned: bool) -> bool:
    """Whether a launch is solved with the fast pass first: the paper model
    (the measured one), an adaptive method and tolerances from
    solver.accuracy (none given by hand)."""
    return paper is PAPER and method != METHOD_RK4 and not pinned


@njit(cache=True, error_model="numpy")
def _stands(status, acc, p):
    """The rule of :func:`accepted` for one launch (compiled: it runs after
    every fast pass, where numpy's calls on scalars cost more than it)."""
    sep = acc[ACC_SEP_EVENT]
    return (status == ST_SEPARATED and (sep == EV_STROKE_END or sep == EV_RAIL_END)
            and acc[ACC_MIN_DECEL] >= FAST_MARGIN * (p[P.G] + 1.0))


@njit(cache=True, error_model="numpy")
def _stand_rows(status, acc, Pm):
    """:func:`_stands` for every row."""
    out = np.empty(status.shape[0], dtype=np.bool_)
    for i in range(status.shape[0]):
        out[i] = _stands(status[i], acc[i], Pm[i])
    return out


def accepted(status, acc, p) -> np.ndarray | bool:
    """Whether the fast pass's answer stands, per launch (status [n],
    acc [n, N_ACC], parameter rows p [n, N_PARAMS]; or one launch's)."""
    acc, p = np.asarray(acc, dtype=float), np.asarray(p, dtype=float)
    if acc.ndim == 1:
        return bool(_stands(int(status), acc, p))
    return _stand_rows(np.asarray(status, dtype=np.int64), acc, p)


def solve(p, method, tol, fast, rest):
    """integrate(p, method, rtol, atol, *rest) at the accuracy's tolerances
    ``tol`` = (rtol, atol), through the fast pass when ``fast`` (its
    tolerances) is given and the launch is not :func:`valve_limited`.
    Returns (integrate's output, the (rtol, atol) of that output, whether
    the fast answer stood: None without a fast pass)."""
    if fast is None or valve_limited(p):
        return integrate(p, method, tol[0], tol[1], *rest), tol, None
    out = integrate(p, method, fast[0], fast[1], *rest)
    if accepted(out[8], out[12], p):
        return out, fast, True
    return integrate(p, method, tol[0], tol[1], *rest), tol, False
