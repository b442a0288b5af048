"""Many launches at once: the compiled batch kernel (``numba.prange`` over
designs) and :func:`simulate_designs`, which varies config fields of a base
launcher and returns one row of inputs and summary per design.

Each design runs the same compiled driver as :func:`uavlaunch.simulate`
(default engine Rodas4, the base launcher's solver settings), without
storing its time series, so memory stays flat in the number of designs.
Every design either succeeds with its energy audit closed or carries its
failure cause in the ``status`` column; a failed design has NaN results.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from numba import njit, prange

from ..config.accuracy import fast_tolerances
from ..physics import params as P
from ..physics.dynamics import GEOM_OK, geometry_check
from ..physics.packing import check_ranges, pack_values, vary
from ..physics.variant import variant_of
from ..startup import watch_compiles
from .accuracy_check import finer, met, needs_check, promise, relative_change
from .fast_pass import accepted, uses_fast_pass, valve_limited
from .integrators import (
    ACC_E0,
    ACC_E_END,
    ACC_T_BREAK,
    ACC_T_SEP,
    ACC_T_STICK,
    N_ACC,
    ST_NO_SEPARATION,
    ST_SEPARATED,
    initial_state,
    integrate,
)
from .methods import METHODS, audit_limit
from .summary import summary_columns

# status codes of a design (integrator codes first, see integrators.ST_*)
STATUS_NAMES = (
    "ok",                 # 0: separated, energy audit closed
    "t-end",              # 1: (not used by sweeps)
    "no-separation",      # 2: no separation before solver.t_max
    "max-steps",          # 3
    "step-underflow",     # 4
    "non-finite",         # 5
    "left-rail",          # 6: no contact mode with all normals >= 0
    "too-many-events",    # 7
    "gas-state",          # 8: a pressure or gas mass became non-positive
    "no-rest-mode",       # 9
    "geometry-rest",      # 10: the shuttle cannot rest on the lower rail
    "geometry-jam",       # 11: the shuttle jams under pull
    "energy-audit",       # 12: the energy audit did not close
    "no-breakaway",       # 13: the pull never overcame static friction and slope
    "stalled",            # 14: the shuttle came to rest on the rail before separation
    "cable-slack",        # 15: a rigid cable's tension fell to zero (model.md 11.5)
    "accuracy",           # 16: the accuracy check could not confirm the promise
)
ST_GEOMETRY = 10
ST_AUDIT = 12
ST_NO_BREAKAWAY = 13
ST_STALLED = 14
ST_ACCURACY = 16


@njit(parallel=True, cache=True, error_model="numpy")
def run_batch(Pm, method, rtol, atol, h0, t_max, max_steps, audit_limit, paper=None):
    """Integrate every row of the parameter matrix Pm in parallel (``paper``:
    the model variant of every row, physics/variant.py).

    Returns (status, steps, accumulators, initial states, final states)."""
    n = Pm.shape[0]
    status = np.empty(n, dtype=np.int64)
    steps = np.zeros(n, dtype=np.int64)
    acc = np.full((n, N_ACC), np.nan)
    Y0 = np.full((n, P.N_STATES), np.nan)
    Y1 = np.full((n, P.N_STATES), np.nan)
    for i in prange(n):
        p = Pm[i]
        Y0[i] = initial_state(p)
        code, _, _ = geometry_check(p)
        if code != GEOM_OK:
            status[i] = ST_GEOMETRY + code - 1
            continue
        out = integrate(p, method, rtol, atol, h0, t_max, max_steps, False, False, np.inf, paper)
        st = out[8]
        a = out[12]
        if st == ST_SEPARATED:
            residual = abs(a[ACC_E_END] - a[ACC_E0]) / a[ACC_E0]
            if not residual <= audit_limit:
                st = ST_AUDIT
        status[i] = st
        steps[i] = out[9]
        acc[i] = a
        Y1[i] = out[1][-1]
    return status, steps, acc, Y0, Y1


def _check_accuracy(Pm, status, steps, acc, Y1, method, rtol, atol, h0, s, paper) -> None:
    """The accuracy check of engine/accuracy_check.py over a batch, in place:
    every successful design is solved again CHECK_FACTOR times tighter; one
    whose answers change by more than half (SAFETY) the promise of ``solver.accuracy``
    takes the finer solve and is checked in turn; a design that cannot be
    confirmed above CHECK_FLOOR (or whose finer solve fails) gets the status
    "accuracy" and no numbers. Only for tolerances from ``solver.accuracy``:
    a sweep with rtol and atol given by hand is not checked."""
    target = promise(s)
    rows = np.flatnonzero(status == ST_SEPARATED)
    while rows.size:
        level = finer(rtol, atol)
        if level is None:
            status[rows] = ST_ACCURACY
            break
        rtol, atol = level
        st_f, steps_f, acc_f, _, Y1_f = run_batch(Pm[rows], method, rtol, atol, h0, s.t_max,
                                                  s.max_steps, audit_limit(s), paper)
        ran = st_f == ST_SEPARATED
        change = relative_change(Y1[rows, P.S_V], acc[rows, ACC_T_SEP],
                                 Y1_f[:, P.S_V], acc_f[:, ACC_T_SEP])
        status[rows[~ran]] = ST_ACCURACY
        # not met (with the contract's margin): the finer solve is the answer
        not_met = ran & ~met(change, target)
        rows = rows[not_met]
        steps[rows], acc[rows], Y1[rows] = steps_f[not_met], acc_f[not_met], Y1_f[not_met]


def simulate_designs(launcher, changes: Mapping[str, np.ndarray] | None = None, *,
                     check: bool = True) -> pd.DataFrame:
    """Simulate the base ``launcher`` with ``changes`` applied per design.

    Parameters
    ----------
    launcher : Launcher
        The base configuration; its solver settings apply to every design.
    changes : mapping of config path -> array of SI values, one per design
        e.g. ``{"tank.pressure_gauge": [6e5, 8e5], "payload.mass": [10, 20]}``
        (see :func:`uavlaunch.packing.sweepable_paths`).
    check : bool
        Validate the ranges of the varied fields against the config rules
        first (raises ConfigError).

    Returns
    -------
    DataFrame with one row per design: the varied inputs (columns named by
    config path, SI), ``status`` (see :data:`STATUS_NAMES`), the summary
    quantities of ``uavlaunch run --format json`` (NaN where a design failed
    or the quantity does not exist) with ``energy_*`` fractions, and ``steps``.
    """

    changes = {k: np.asarray(v, dtype=float) for k, v in (changes or {}).items()}
    values, n = vary(launcher, changes)  # checks the paths first
    if check and changes:
        check_ranges(launcher, changes)
    Pm = pack_values(values, n)
    watch_compiles()
    s = launcher.solver
    method = METHODS[s.method]
    h0 = s.dt if s.method == "rk4" else min(1e-6, s.t_max)
    rtol, atol = s.tolerances()
    paper = variant_of(Pm)
    fast = None
    if uses_fast_pass(paper, method, s.tolerances_given):
        fast = fast_tolerances(s.method, s.accuracy)
    limits = (h0, s.t_max, s.max_steps, audit_limit(s), paper)
    if fast is None:
        status, steps, acc, Y0, Y1 = run_batch(Pm, method, rtol, atol, *limits)
    else:
        # engine/fast_pass.py: the designs that are not valve-limited at the
        # fast tolerances first; those and the ones whose fast answer does
        # not stand at the accuracy's own
        status = np.empty(n, dtype=np.int64)
        steps = np.zeros(n, dtype=np.int64)
        acc = np.full((n, N_ACC), np.nan)
        Y0 = np.full((n, P.N_STATES), np.nan)
        Y1 = np.full((n, P.N_STATES), np.nan)
        again = valve_limited(Pm)
        rows = np.flatnonzero(~again)
        if rows.size:
            status[rows], steps[rows], acc[rows], Y0[rows], Y1[rows] = run_batch(
                Pm[rows], method, *fast, *limits)
            again[rows] = ~accepted(status[rows], acc[rows], Pm[rows])
        rows = np.flatnonzero(again)
        if rows.size:
            status[rows], steps[rows], acc[rows], Y0[rows], Y1[rows] = run_batch(
                Pm[rows], method, rtol, atol, *limits)
    if not s.tolerances_given and needs_check(paper, method, False):
        _check_accuracy(Pm, status, steps, acc, Y1, method, rtol, atol, h0, s, paper)
    cols, _, _ = summary_columns(Pm, Y0, Y1, acc)
    no_sep = status == ST_NO_SEPARATION
    status = np.where(no_sep & np.isnan(acc[:, ACC_T_BREAK]), ST_NO_BREAKAWAY, status)
    status = np.where(no_sep & np.isfinite(acc[:, ACC_T_STICK]), ST_STALLED, status)
    failed = status != 0
    out = {k: v for k, v in changes.items()}
    out["status"] = pd.Categorical(np.asarray(STATUS_NAMES)[status], categories=STATUS_NAMES)
    for key, col in cols.items():
        col = np.asarray(col)
        if col.dtype.kind == "f":
            col = np.where(failed, np.nan, col)
        else:
            col = np.where(failed, "", col)
        out[key] = col
    out["steps"] = steps
    return pd.DataFrame(out)
