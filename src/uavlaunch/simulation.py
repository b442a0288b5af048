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

from . import params as P
from .config import ConfigError, Launcher
from .contact import MODE_NAMES
from .dynamics import shuttle_mode
from .gas import nozzle_constants
from .integrators import (
    METHOD_DOPRI5,
    METHOD_RK4,
    METHOD_RODAS4,
    ST_SEPARATED,
    ST_T_END,
    auxiliary_series,
    energy_series,
    integrate,
)
from .results import build_result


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


def pack(launcher: Launcher) -> np.ndarray:
    """The launcher as the flat SI parameter vector of :mod:`uavlaunch.params`."""
    env, tank, valve, cyl = launcher.environment, launcher.tank, launcher.valve, launcher.cylinder
    tr, rail, sh, pay, opt = (
        launcher.transmission, launcher.rail, launcher.shuttle, launcher.payload, launcher.model,
    )
    p = np.zeros(P.N_PARAMS)
    p[P.K] = env.heat_capacity_ratio
    p[P.R] = env.gas_constant
    p[P.P_ATM] = env.pressure
    p[P.T_ATM] = env.temperature
    p[P.G] = env.gravity
    p[P.V_T] = tank.volume
    p[P.P_T0] = launcher.tank_pressure_abs
    p[P.T_T0] = launcher.tank_temperature
    if valve.kind == "iso6358":
        p[P.VALVE_KIND] = 1.0
        p[P.C_VALVE] = valve.sonic_conductance
        p[P.B_VALVE] = valve.critical_ratio
        p[P.M_VALVE] = valve.subsonic_index
    else:
        p[P.S_VALVE] = valve.flow_area()
    p[P.T_OPEN] = valve.opening_time
    p[P.A_P] = cyl.area
    p[P.STROKE] = cyl.stroke
    p[P.V_0] = cyl.dead_volume
    p[P.RATIO] = tr.ratio
    p[P.ETA] = tr.efficiency
    p[P.BETA] = tr.cable_angle
    p[P.THETA] = rail.angle
    p[P.X_RAIL] = rail.length - sh.wheelbase  # wheel B reaches the rail end
    m_pay = pay.total_mass
    M = sh.mass + m_pay
    p[P.MASS] = M
    p[P.X_CG] = (sh.mass * sh.cg[0] + m_pay * pay.total_cg[0]) / M
    p[P.Y_CG] = (sh.mass * sh.cg[1] + m_pay * pay.total_cg[1]) / M
    p[P.X_B] = sh.wheelbase
    p[P.R_WHEEL] = sh.wheel_radius
    p[P.X_F] = sh.pull_point[0]
    p[P.Y_F] = sh.pull_point[1]
    p[P.MU_S] = sh.static_friction
    p[P.MU_K] = sh.kinetic_friction
    p[P.M_PAYLOAD] = m_pay
    p[P.FRICTION_MODEL] = 1.0 if opt.friction == "gravity-only" else 0.0
    p[P.INLET_MOMENTUM] = 1.0 if opt.inlet_momentum else 0.0
    p[P.PHI_INLET] = opt.inlet_angle
    # derived constants for the compiled hot path
    p[P.COS_BETA], p[P.SIN_BETA] = math.cos(tr.cable_angle), math.sin(tr.cable_angle)
    p[P.COS_THETA], p[P.SIN_THETA] = math.cos(rail.angle), math.sin(rail.angle)
    p[P.COS_PHI] = math.cos(opt.inlet_angle)
    _, p[P.B_CRIT], p[P.C_CHOKED], p[P.C_SUB], p[P.C_TAIL] = nozzle_constants(
        env.heat_capacity_ratio, env.gas_constant
    )
    # nominal sizes for error control (section 7)
    p[P.SCALE_M] = p[P.P_T0] * tank.volume / (env.gas_constant * p[P.T_T0])
    p[P.SCALE_P] = p[P.P_T0]
    p[P.SCALE_X] = cyl.stroke * tr.ratio
    E0 = (p[P.P_T0] - env.pressure) * tank.volume / (env.heat_capacity_ratio - 1.0)
    p[P.SCALE_E] = E0
    p[P.SCALE_V] = math.sqrt(2.0 * E0 / M)
    return p


def check_geometry(p: np.ndarray) -> None:
    """Reject a shuttle that cannot rest on, or be pulled along, the rail
    (before any simulation runs)."""
    M, x_cg = p[P.MASS], p[P.X_CG]
    if shuttle_mode(p, 0, 0.0, 0.0) != 0:  # statics of the weight alone
        raise ConfigError(
            [
                (
                    "shuttle.cg / payload.cg",
                    f"combined CG x = {x_cg:.4g} m",
                    f"at rest both wheel stations must bear on the lower rail: the combined "
                    f"centre of gravity must lie between wheel A (x = 0) and wheel B "
                    f"(x = {p[P.X_B]:.4g} m); total mass {M:.4g} kg",
                )
            ]
        )
    T_max = p[P.ETA] * (p[P.P_T0] - p[P.P_ATM]) * p[P.A_P] / p[P.RATIO]
    for mu, name in ((p[P.MU_S], "static_friction"), (p[P.MU_K], "kinetic_friction")):
        for frac in (0.25, 0.5, 1.0):
            if shuttle_mode(p, 0, mu, frac * T_max) < 0:
                raise ConfigError(
                    [
                        (
                            "shuttle.pull_point",
                            f"[{p[P.X_F]:.4g}, {p[P.Y_F]:.4g}] m",
                            f"with a pull of {frac * T_max:.4g} N and shuttle.{name} = {mu:.4g} "
                            "no contact mode keeps the wheels on the rails (the shuttle "
                            "jams or lifts both wheels off): move the pull point toward the "
                            "wheels' height or reduce the friction",
                        )
                    ]
                )


_STATUS_TEXT = {
    2: "no separation before solver.t_max: the shuttle did not reach the end of stroke or "
    "rail, nor decelerate (raise solver.t_max, or the launcher is too weak for the load)",
    3: "solver.max_steps reached before separation",
    4: "step size fell below round-off: the equations are too stiff or discontinuous here",
    5: "the state became non-finite (NaN or inf)",
    6: "the shuttle leaves the rail: no contact mode has all normal forces >= 0",
    7: "too many events (the shuttle chatters between stick and slip or contact modes)",
    8: "a gas pressure or mass became non-positive (step too large for rk4: reduce solver.dt)",
    9: "the shuttle cannot rest on the rail (no valid contact mode at rest)",
}

STAGE_NAMES = ("held", "sliding", "separated")
METHODS = {"rodas4": METHOD_RODAS4, "adaptive": METHOD_RODAS4, "dopri5": METHOD_DOPRI5,
           "rk4": METHOD_RK4}


def _state_dict(y) -> dict[str, float]:
    return {
        "tank_pressure_abs": float(y[P.S_PT]),
        "cylinder_pressure_abs": float(y[P.S_PC]),
        "shuttle_position": float(y[P.S_X]),
        "shuttle_velocity": float(y[P.S_V]),
    }


def audit_limit(solver) -> float:
    """Largest accepted |E(end) - E(0)| / E(0): solver.max_energy_residual,
    relaxed to 10 x rtol when an adaptive method was asked for a looser
    accuracy (its audit closes at about the tolerance)."""
    if solver.method == "rk4":
        return solver.max_energy_residual
    return max(solver.max_energy_residual, 10.0 * solver.rtol)


def simulate(launcher: Launcher, *, t_end: float | None = None):
    """Simulate one launch and return a :class:`~uavlaunch.results.LaunchResult`.

    Parameters
    ----------
    launcher : Launcher
        The validated configuration (see :func:`uavlaunch.load_config`).
    t_end : float, optional
        Stop at this time [s] even without separation (verification runs such
        as a locked-piston blowdown). The summary then has no launch velocity.
        Default: run to separation, failing after ``solver.t_max``.

    Raises
    ------
    ConfigError
        The geometry cannot rest on or be pulled along the rail.
    SimulationError
        The run failed; the message says which event, time and state.
    """
    p = pack(launcher)
    check_geometry(p)
    s = launcher.solver
    method = METHODS[s.method]
    h0 = s.dt if method == METHOD_RK4 else min(1e-6, s.t_max)
    t_max = s.t_max if t_end is None else float(t_end)
    wall = time.perf_counter()
    out = integrate(p, method, s.rtol, s.atol, h0, t_max, s.max_steps, t_end is not None, True)
    wall = time.perf_counter() - wall
    T, Y, stage, mode, ev_code, ev_t, ev_y, ev_mode, status, n_acc, n_rej, nfev, acc = out
    if status not in (ST_SEPARATED, ST_T_END):
        raise SimulationError(
            _STATUS_TEXT.get(int(status), f"integration failed (status {status})")
            + f"; contact mode {MODE_NAMES[int(mode[-1])]}",
            float(T[-1]), STAGE_NAMES[int(stage[-1])], _state_dict(Y[-1]),
        )
    aux = auxiliary_series(p, T, Y, stage, mode)
    energy = energy_series(p, Y)
    residual = abs(energy[-1] - energy[0]) / energy[0]
    limit = audit_limit(s)
    if not residual <= limit:
        raise SimulationError(
            f"energy audit failed: |E(end) - E(0)| = {residual:.3g} of E(0) exceeds "
            f"{limit:.3g} (solver.max_energy_residual, or 10 x rtol for an adaptive method); "
            "the integration is too coarse (reduce solver.dt for rk4 or solver.rtol)",
            float(T[-1]), STAGE_NAMES[int(stage[-1])], _state_dict(Y[-1]),
        )
    stats = {
        "method": s.method,
        "steps": int(n_acc),
        "rejected_steps": int(n_rej),
        "function_evaluations": int(nfev),
        "wall_time": wall,
    }
    return build_result(
        launcher, p, T, Y, stage, mode, aux, energy, ev_code, ev_t, ev_y, ev_mode, acc,
        separated=status == ST_SEPARATED, stats=stats,
    )
