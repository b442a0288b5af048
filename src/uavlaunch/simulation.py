"""``simulate()``: one launch from valve opening to separation.

Packs the validated :class:`~uavlaunch.config.Launcher` into the flat
parameter vector of :mod:`uavlaunch.params` (SI), checks that the shuttle can
sit on and be pulled along the rail, runs the compiled integrator and turns
its arrays into an immutable :class:`~uavlaunch.results.LaunchResult`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .config import NO_VALUE, ConfigError, Launcher
from .config.accuracy import SAFETY, fast_tolerances
from .engine.accuracy_check import (
    CHECK_FACTOR,
    finer,
    met,
    needs_check,
    promise,
    relative_change,
)
from .engine.fast_pass import FILL_RATIO, fill_ratio, uses_fast_pass
from .engine.fast_pass import solve as solve_at_accuracy
from .engine.integrators import (
    ACC_T_BREAK,
    ACC_T_STICK,
    METHOD_RK4,
    ST_NO_REST_MODE,
    ST_NO_SEPARATION,
    ST_SEPARATED,
    ST_T_END,
    auxiliary_series,
    energy_series,
    integrate,
)
from .engine.methods import METHODS, STAGE_NAMES, audit_limit
from .physics import params as P
from .physics.contact import MODE_NAMES
from .physics.dynamics import GEOM_JAM, GEOM_REST, geometry_check
from .physics.packing import pack
from .physics.variant import variant_of
from .results.launch import build_result
from .startup import light_cache_loads, prepare

light_cache_loads()  # before the first call of a compiled function (pack)


class SimulationError(RuntimeError):
    """A launch that could not be completed. ``reason`` says why, ``time``
    [s], ``stage`` and ``state`` (dict of the state variables, SI) say where."""

    def __init__(self, reason: str, time: float, stage: str, state: dict[str, float]):
        self.reason = reason
        self.time = time
        self.stage = stage
        self.state = state
        where = ", ".join(f"{k}={v:.6g}" for k, v in state.items())
        super().__init__(f"{reason} (at t = {time:.6g} s, stage {stage}; state: {where})")


def check_geometry(p: np.ndarray) -> None:
    """Reject a shuttle that cannot rest on, or be pulled along, the rail
    (before any simulation runs)."""
    code, mu, pull = geometry_check(p)
    if code == GEOM_REST:
        raise ConfigError([(
            "shuttle.cg / payload.cg",
            f"combined CG x = {p[P.X_CG]:.4g} m",
            "at rest both wheel stations must bear on the lower rail: the combined centre of "
            f"gravity must lie between wheel A (x = 0) and wheel B (x = {p[P.X_B]:.4g} m); "
            f"total mass {p[P.MASS]:.4g} kg",
        )])
    if code == GEOM_JAM:
        name = "static_friction" if mu == p[P.MU_S] else "kinetic_friction"
        raise ConfigError([(
            "shuttle.pull_point",
            f"[{p[P.X_F]:.4g}, {p[P.Y_F]:.4g}] m",
            f"with a pull of {pull:.4g} N and shuttle.{name} = {mu:.4g} no contact mode keeps "
            "the wheels on the rails (the shuttle jams or lifts both wheels off): move the pull "
            "point toward the wheels' height or reduce the friction",
        )])


_STATUS_TEXT = {
    2: "no separation before solver.t_max: the shuttle did not reach the end of stroke or "
    "rail, nor decelerate (raise solver.t_max, or the launcher is too weak for the load)",
    3: "solver.max_steps reached before separation",
    4: "step size fell below round-off: the equations are too stiff or discontinuous here",
    5: "the state became non-finite (NaN or inf)",
    6: "the shuttle leaves the rail: no contact mode has all normal forces >= 0",
    7: "too many events (the shuttle chatters between stick and slip or contact modes)",
    8: "a gas pressure or mass became non-positive (step too large for rk4: reduce solver.dt)",
    ST_NO_REST_MODE: "the shuttle cannot rest on the rail (no valid contact mode at rest)",
    15: "the cable goes slack: its tension fell to zero while the shuttle slides (drag, "
    "back pressure or a closing valve), and a rigid cable cannot push; switch on "
    "model.cable_elasticity to follow the slack cable",
}

def _state_dict(y) -> dict[str, float]:
    return {
        "tank_pressure_abs": float(y[P.S_PT]),
        "cylinder_pressure_abs": float(y[P.S_PC]),
        "shuttle_position": float(y[P.S_X]),
        "shuttle_velocity": float(y[P.S_V]),
    }


def _raise_if_failed(out) -> None:
    """Raise the error that says why a solve ``out`` of integrate() failed."""
    T, Y, stage, mode, _, _, _, _, status, _, _, _, acc, _ = out
    if status == ST_NO_REST_MODE:  # check_geometry's closed form missed it: still the input
        raise ConfigError([(
            "shuttle.cg / payload.cg / shuttle.wheelbase", NO_VALUE,
            _STATUS_TEXT[ST_NO_REST_MODE] + ": both wheel stations must bear on the lower rail "
            "at rest (move the centre of gravity between the wheels, or lengthen the wheelbase)",
        )])
    if status not in (ST_SEPARATED, ST_T_END):
        reason = _STATUS_TEXT.get(int(status), f"integration failed (status {status})")
        if status == ST_NO_SEPARATION and math.isnan(acc[ACC_T_BREAK]):
            reason = ("no breakaway before solver.t_max: the pull never overcame static friction "
                      "and the slope (the launcher is too weak for this load)")
        elif status == ST_NO_SEPARATION and math.isfinite(acc[ACC_T_STICK]):
            reason = (f"stalled: the shuttle came to rest on the rail at t = "
                      f"{acc[ACC_T_STICK]:.4g} s, x = {Y[-1, P.S_X]:.4g} m, before any "
                      "separation (the pull only balances friction and slope)")
        raise SimulationError(
            reason + f"; contact mode {MODE_NAMES[int(mode[-1])]}",
            float(T[-1]), STAGE_NAMES[int(stage[-1])], _state_dict(Y[-1]),
        )


def _answer(out) -> tuple[float, float]:
    """(launch velocity [m/s], separation time [s]) of a separated solve."""
    return float(out[1][-1, P.S_V]), float(out[0][-1])


def _accuracy_check(out, s, rtol, atol, args):
    """The accuracy check of engine/accuracy_check.py for one launch. With
    tolerances from ``solver.accuracy`` a change above its promise tightens
    the solve until the promise holds; the launch fails (SimulationError)
    if it cannot be confirmed above CHECK_FLOOR. With tolerances given by
    hand nothing is tightened: the estimate is reported, with a warning
    (results.launch) when it exceeds the default promise.

    Returns (out, rtol, atol, check, wall): the solve to report, its
    tolerances, the check's record for ``result.solver`` and the wall time
    of the reported solve when it is not the first (else None).
    """
    pinned = s.tolerances_given
    target = promise(s)
    wall = None
    while True:
        level = finer(rtol, atol)
        if level is None:
            estimate = None
            break
        t0 = time.perf_counter()
        fine = integrate(args[0], args[1], *level, *args[4:])
        t1 = time.perf_counter() - t0
        if fine[8] != ST_SEPARATED:  # the finer solve failed: no estimate
            estimate = None
            break
        estimate = float(relative_change(*_answer(out), *_answer(fine)))
        if met(estimate, target) or pinned:
            break
        out, (rtol, atol), wall = fine, level, t1
    check = {"estimate": estimate, "target": target, "limit": target / SAFETY,
             "check_rtol": rtol / CHECK_FACTOR,
             "met": estimate is not None and bool(met(estimate, target)),
             "tightened": wall is not None}
    if estimate is None and not pinned:
        T, Y, stage = out[0], out[1], out[2]
        raise SimulationError(
            f"the accuracy check could not confirm the promised accuracy {target:.3g} "
            f"(solver.accuracy): the solve at rtol {rtol / CHECK_FACTOR:.3g} "
            + ("would be below round-off" if level is None
               else f"failed ({_STATUS_TEXT.get(int(fine[8]), fine[8])})")
            + "; set a looser solver.accuracy or give solver.rtol and solver.atol",
            float(T[-1]), STAGE_NAMES[int(stage[-1])], _state_dict(Y[-1]),
        )
    return out, rtol, atol, check, wall


def simulate(launcher: Launcher, *, t_end: float | None = None, dt: float | None = None):
    """Simulate one launch and return a :class:`~uavlaunch.results.LaunchResult`.

    Parameters
    ----------
    launcher : Launcher
        The validated configuration (see :func:`uavlaunch.load_config`).
    t_end : float, optional
        Stop at this time [s] even without separation (verification runs such
        as a locked-piston blowdown). The summary then has no launch velocity.
        Default: run to separation, failing after ``solver.t_max``.
    dt : float, optional
        Give the time series on the uniform grid 0, dt, 2 dt, ... [s] (to
        line it up with a data-acquisition record), read from the dense
        output of the solver's own steps (:mod:`uavlaunch.engine.resample`);
        the steps, the summary and the energy audit are unchanged. Default:
        one row per solver step and both sides of each event.

    Raises
    ------
    ConfigError
        The geometry cannot rest on or be pulled along the rail.
    SimulationError
        The run failed; the message says which event, time and state.
    """
    if dt is not None and not (math.isfinite(dt) and dt > 0):
        raise ConfigError([("dt", dt, "the output interval must be > 0 s")])
    p = pack(launcher)
    check_geometry(p)
    s = launcher.solver
    method = METHODS[s.method]
    h0 = s.dt if method == METHOD_RK4 else min(1e-6, s.t_max)
    t_max = s.t_max if t_end is None else float(t_end)
    h_max = math.inf if s.max_step is None else s.max_step
    rtol, atol = s.tolerances()
    paper = variant_of(p)  # the lean compiled path when every option is off
    args = (p, method, rtol, atol, h0, t_max, s.max_steps, t_end is not None, True, h_max, paper)
    loaded = prepare(integrate, *args)  # a first call loads or compiles: not solver time
    fast = None
    if t_end is None and uses_fast_pass(paper, method, s.tolerances_given):
        fast = fast_tolerances(s.method, s.accuracy)
    wall = time.perf_counter()
    out, (rtol, atol), fast_kept = solve_at_accuracy(p, method, (rtol, atol), fast, args[4:])
    wall = time.perf_counter() - wall
    _raise_if_failed(out)
    check = None
    if t_end is None and out[8] == ST_SEPARATED and needs_check(paper, method,
                                                                 s.tolerances_given):
        out, rtol, atol, check, finer_wall = _accuracy_check(out, s, rtol, atol, args)
        wall = finer_wall or wall
    T, Y, stage, mode, ev_code, ev_t, ev_y, ev_mode, status, n_acc, n_rej, nfev, acc, switches = out
    aux = auxiliary_series(p, T, Y, stage, mode, paper)
    energy = energy_series(p, Y, paper)
    residual = abs(energy[-1] - energy[0]) / energy[0]
    limit = audit_limit(s)
    if not residual <= limit:
        raise SimulationError(
            f"energy audit failed: |E(end) - E(0)| = {residual:.3g} of E(0) exceeds "
            f"{limit:.3g} (solver.max_energy_residual); "
            "the integration is too coarse (reduce solver.dt for rk4 or solver.rtol)",
            float(T[-1]), STAGE_NAMES[int(stage[-1])], _state_dict(Y[-1]),
        )
    series = None
    if dt is not None:
        from .engine.resample import resample

        count = int(math.floor(T[-1] / dt * (1 + 1e-12))) + 1
        grid = np.arange(count) * dt
        Yg, stage_g, mode_g = resample(p, method, T, Y, stage, mode, grid, rtol, atol)
        series = (grid, Yg, stage_g, mode_g, auxiliary_series(p, grid, Yg, stage_g, mode_g),
                  energy_series(p, Yg))
    stats = {
        "method": s.method,
        "steps": int(n_acc),
        "rejected_steps": int(n_rej),
        "function_evaluations": int(nfev),
        "method_switches": int(switches),  # auto: between DOPRI5 and Rodas4
        "wall_time": wall,
        "load_or_compile_time": loaded,
        "rtol": rtol,
        "atol": atol,
        "accuracy_check": check,
        "fast_pass": fast_kept,  # None: not used; True: its answer stood; False: solved again
        # fill time / run time (engine/fast_pass.py) when the fast pass applied to the
        # kind of launch; above FILL_RATIO it was not tried (valve-limited)
        "fill_ratio": None if fast is None else float(fill_ratio(p)),
        "fill_ratio_limit": FILL_RATIO,
    }
    return build_result(
        launcher, p, T, Y, stage, mode, aux, energy, ev_code, ev_t, ev_y, ev_mode, acc,
        separated=status == ST_SEPARATED, stats=stats, series=series,
    )
