"""The model variant the hot path is compiled for (model.md section 7;
docs/engine.md, "lean hot path").

Every compiled function of the hot path takes a last argument ``paper``:

* ``GENERAL`` (None, the default): every option switch of model.md
  section 11 is read from the parameter vector at run time;
* ``PAPER`` (True): the paper model, every option off. numba compiles this
  as a specialisation of its own in which :func:`on` and :func:`param` are
  constants, so the options' code is removed by the compiler, not skipped
  at run time.

The physics stays written once: the option code is the same source in both
variants, and these two functions are the only place a switch is read.
"""

import math

import numpy as np

from . import params as P
from .kernel import kernel

GENERAL = None
PAPER = True

# the switches of section 11 and the value that means "off" (packing.py
# writes these when an option is disabled)
OFF_VALUES = {
    P.VALVE_LAW: 0.0, P.T_DELAY: 0.0, P.T_CLOSE: math.inf, P.HEAT: 0.0, P.PISTON: 0.0,
    P.ROD_SIDE: 0.0, P.M_CABLE_EQ: 0.0, P.ELASTIC: 0.0, P.CABLE_GEOM: 0.0, P.AERO: 0.0,
}
_OFF_INDEX = np.array(list(OFF_VALUES), dtype=np.int64)
_OFF_VALUE = np.array(list(OFF_VALUES.values()))


@kernel
def param(paper, p, i, off):
    """Parameter i of an option, or ``off`` (its value when the option is
    off) in the PAPER variant, where it is then a compile-time constant."""
    if paper is None:
        return p[i]
    return off


@kernel
def on(paper, p, i):
    """True when the option switch i is on (always False for PAPER)."""
    return param(paper, p, i, 0.0) != 0.0


@kernel
def options_off(p):
    """True if the parameter vector p has every option of section 11 off,
    so that the PAPER variant computes it exactly."""
    for j in range(_OFF_INDEX.shape[0]):
        if p[_OFF_INDEX[j]] != _OFF_VALUE[j]:
            return False
    return True


def is_paper(p: np.ndarray) -> bool:
    """:func:`options_off` for every row of a parameter vector or matrix."""
    p = np.atleast_2d(p)
    return bool(np.all(p[:, _OFF_INDEX] == _OFF_VALUE))


def variant_of(p: np.ndarray):
    """PAPER if :func:`is_paper`, else GENERAL: the variant to compile for."""
    return PAPER if is_paper(p) else GENERAL
