"""The a-posteriori accuracy check (docs/engine.md, "Accuracy check").

The accuracy contract of config/accuracy.py was measured on the paper model
with the tolerances it chooses. A launch outside that measurement (a
physics option of model.md section 11 on, or tolerances given by hand) is
solved a second time with rtol and atol CHECK_FACTOR times tighter; the
relative change of the answers (launch velocity and separation time)
estimates the error of the first solve. Where the tolerances come from
``solver.accuracy`` and the change exceeds its promise, the finer solve
becomes the answer and is checked in turn, down to CHECK_FLOOR.
"""

from __future__ import annotations

import numpy as np

from ..config.accuracy import ACCURACY_LEVELS, SAFETY, target_error
from ..physics.variant import PAPER
from .methods import METHOD_RK4

CHECK_FACTOR = 10.0
"""The check solve's rtol and atol are this many times tighter."""
CHECK_FLOOR = 1e-13
"""No check solve below this rtol (round-off then dominates the change)."""


def needs_check(paper, method: int, pinned: bool) -> bool:
    """Whether a launch of this model variant, method and tolerance origin
    lies outside the measured contract (rk4 has no tolerances to tighten)."""
    return method != METHOD_RK4 and (paper is not PAPER or pinned)


def promise(solver) -> float:
    """The relative error a launch is held to: the promise of its
    solver.accuracy, or the default one for tolerances given by hand."""
    return ACCURACY_LEVELS["default"] if solver.tolerances_given else target_error(
        solver.accuracy)


def met(change, target):
    """Whether a change of the answers keeps ``target`` with the contract's
    factor SAFETY of margin (arrays or floats)."""
    return change * SAFETY <= target


def finer(rtol: float, atol: float) -> tuple[float, float] | None:
    """The tolerances of the check solve after (rtol, atol), or None when
    they would be below CHECK_FLOOR."""
    if rtol / CHECK_FACTOR < CHECK_FLOOR:
        return None
    return rtol / CHECK_FACTOR, atol / CHECK_FACTOR


def relative_change(v_a, t_a, v_b, t_b):
    """Largest relative change of launch velocity [m/s] and separation time
    [s] between solve a and the finer solve b (arrays or floats)."""
    dv = np.abs(np.asarray(v_a) - v_b) / np.maximum(np.abs(v_b), 1e-300)
    dt = np.abs(np.asarray(t_a) - t_b) / np.maximum(np.abs(t_b), 1e-300)
    return np.maximum(dv, dt)
