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
"""

from __future__ import annotations

import numpy as np

from ..physics import params as P
from ..physics.dynamics import EV_RAIL_END, EV_STROKE_END
from ..physics.variant import PAPER
from .integrators import ACC_MIN_DECEL, ACC_SEP_EVENT, METHOD_RK4, ST_SEPARATED, integrate

FAST_MARGIN = 0.1
"""Least margin a - a_free past the peak, in units of (g + 1) m/s^2, for the
fast pass's answer to stand (about 1 m/s^2; 100 x the margin of the
design whose separation cause changed with the tolerance)."""


def uses_fast_pass(paper, method: int, pinned: bool) -> bool:
    """Whether a launch is solved with the fast pass first: the paper model
    (the measured one), an adaptive method and tolerances from
    solver.accuracy (none given by hand)."""
    return paper is PAPER and method != METHOD_RK4 and not pinned


def accepted(status, acc, p) -> np.ndarray | bool:
    """Whether the fast pass's answer stands, per launch (status [n],
    acc [n, N_ACC], parameter rows p [n, N_PARAMS]; or one launch's)."""
    status, acc, p = np.asarray(status), np.asarray(acc), np.asarray(p)
    ends = np.isin(acc[..., ACC_SEP_EVENT], (EV_STROKE_END, EV_RAIL_END))
    clear = acc[..., ACC_MIN_DECEL] >= FAST_MARGIN * (p[..., P.G] + 1.0)
    return (status == ST_SEPARATED) & ends & clear


def solve(p, method, tol, fast, rest):
    """integrate(p, method, rtol, atol, *rest) at the accuracy's tolerances
    ``tol`` = (rtol, atol), through the fast pass when ``fast`` (its
    tolerances) is given. Returns (integrate's output, the (rtol, atol) of
    that output, whether the fast answer stood: None without a fast pass)."""
    if fast is None:
        return integrate(p, method, tol[0], tol[1], *rest), tol, None
    out = integrate(p, method, fast[0], fast[1], *rest)
    if accepted(out[8], out[12], p):
        return out, fast, True
    return integrate(p, method, tol[0], tol[1], *rest), tol, False
