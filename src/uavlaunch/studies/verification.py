"""Verification cases: the launcher's equations against closed forms
(choked blowdown, constant-pressure and adiabatic-expansion launches,
static breakaway, friction affine in pull, energy audit), each a
:class:`Check` with its error and tolerance."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..config import Launcher
from ..simulation import simulate


class Check(NamedTuple):
    """One verification case: the measured error ``value``, its
    ``tolerance`` and whether ``value <= tolerance``."""

    name: str
    value: float
    tolerance: float
    passed: bool


def _check(name: str, value: float, tolerance: float, valid: bool = True) -> Check:
    value = float(value)
    return Check(name, value, float(tolerance), bool(valid and math.isfinite(value)
                                                     and value <= tolerance))


def default_config() -> Launcher:
    """The reference launcher: ``examples/pl40_class.toml`` of the repository
    when present, else the packaged example (the same launcher)."""
    from ..config import example_toml, launcher_from_dict, load_config

    repo_example = Path(__file__).resolve().parents[3] / "examples" / "pl40_class.toml"
    if repo_example.is_file():
        return load_config(repo_example)
    import tomllib

    return launcher_from_dict(tomllib.loads(example_toml()), source="packaged example")


def _gas(launcher: Launcher) -> tuple[float, float, float]:
    env = launcher.environment
    return env.heat_capacity_ratio, env.gas_constant, env.pressure


def _ideal(launcher: Launcher, **changes: Any) -> Launcher:
    """The launcher with the options that the closed forms leave out switched
    off: instantaneous valve, no inlet momentum, direct cable along the rail."""
    base = {
        "valve.opening_time": 0.0,
        "model.inlet_momentum": False,
        "transmission.ratio": 1.0,
        "transmission.efficiency": 1.0,
        "transmission.cable_angle": 0.0,
    }
    base.update(changes)
    return launcher.replace_many(base)


def _frictionless_level(launcher: Launcher, **changes: Any) -> Launcher:
    """Horizontal, frictionless, long rail, tight tolerances (cases 2, 3)."""
    base = {
        "rail.angle": 0.0,
        "rail.length": 10.0 + launcher.shuttle.wheelbase + launcher.cylinder.stroke,
        "shuttle.static_friction": 0.0,
        "shuttle.kinetic_friction": 0.0,
        "solver.rtol": 1e-10,
        "solver.atol": 1e-10,
        "solver.t_max": 10.0,
    }
    base.update(changes)
    return _ideal(launcher, **base)


# --------------------------------------------------------------------------
# 1. choked blowdown, piston locked


def _blowdown(launcher: Launcher, valve: Mapping[str, float]) -> Launcher:
    """The tank empties into a 100 m^3 cylinder head (which stays near
    ambient, so the flow stays choked) behind a shuttle far too heavy to move."""
    return _ideal(launcher, **{**valve, "cylinder.dead_volume": 100.0, "shuttle.mass": 1e9,
                               "solver.rtol": 1e-10, "solver.atol": 1e-10})


def _choked_error(launcher: Launcher, t_end: float,
                  closed_form: Callable[[np.ndarray], np.ndarray]) -> tuple[float, bool]:
    df = simulate(launcher, t_end=t_end).timeseries
    df = df[df["choked"] & (df["time"] > 0)]
    if len(df) < 8:
        return math.nan, False
    P = df["tank_pressure_abs"].to_numpy()
    expected = closed_form(df["time"].to_numpy())
    locked = bool((df["shuttle_position"] == 0).all())
    went_far = P[-1] < 0.6 * launcher.tank_pressure_abs  # not a vacuous test
    return float(np.max(np.abs(P / expected - 1.0))), locked and went_far


def blowdown_isentropic(launcher: Launcher) -> Check:
    """Tank pressure of a choked blowdown through an isentropic nozzle of
    S = 1 cm^2 against P/P0 = (1 + (k-1)/2 t/tau)^(2k/(1-k)),
    1/tau = (S/V_t) sqrt(k R T0) (2/(k+1))^((k+1)/(2(k-1))); tolerance 1e-6 (rel)."""
    S = 1e-4
    L = _blowdown(launcher, {"valve.effective_area": S})
    k, R, _ = _gas(L)
    P0, T0, V = L.tank_pressure_abs, L.tank_temperature, L.tank.volume
    inv_tau = S / V * math.sqrt(k * R * T0) * (2 / (k + 1)) ** ((k + 1) / (2 * (k - 1)))
    err, valid = _choked_error(
        L, 1.5 * (V / 0.04) * (1e-4 / S),  # 1.5 s for the 40 L reference tank
        lambda t: P0 * (1 + (k - 1) / 2 * t * inv_tau) ** (2 * k / (1 - k)),
    )
    return _check("1a. choked blowdown, isentropic nozzle: tank pressure", err, 1e-6, valid)


def blowdown_iso6358(launcher: Launcher) -> Check:
    """The same through an ISO 6358 valve (C = 10 dm^3/(s bar), b = 0.3):
    P/P0 = (1 + a c t/2)^(-2/a), a = (k-1)/k, c = k R C rho0 sqrt(T_ref T0)/V_t;
    tolerance 1e-6 (rel)."""
    from ..physics.gas import RHO_REF, T_REF

    C = 1e-7
    L = _blowdown(launcher, {"valve.sonic_conductance": C, "valve.critical_ratio": 0.3})
    k, R, _ = _gas(L)
    P0, T0, V = L.tank_pressure_abs, L.tank_temperature, L.tank.volume
    a = (k - 1) / k
    c = k * R * C * RHO_REF * math.sqrt(T_REF * T0) / V
    err, valid = _choked_error(L, 3.0 * V / 0.04, lambda t: P0 * (1 + a * c * t / 2) ** (-2 / a))
    return _check("1b. choked blowdown, ISO 6358 valve: tank pressure", err, 1e-6, valid)


# --------------------------------------------------------------------------
# 2. constant chamber pressure, 3. adiabatic quasi-static limit

_SHUTTLE_HEAVY = 990.0  # kg: a slow, heavy load keeps the valve's pressure drop small


def _constant_pressure_error(launcher: Launcher, S: float) -> tuple[float, bool]:
    L = _frictionless_level(launcher, **{"tank.volume": 1000.0, "valve.effective_area": S,
                                         "shuttle.mass": _SHUTTLE_HEAVY})
    # on a 1 ms grid (the solver's dense output): the adaptive steps alone
    # leave only a handful of points along the stroke
    r = simulate(L, dt=1e-3)
    df = r.timeseries
    df = df[(df["stage"] == "sliding") & (df["piston_position"] > 0.1)]
    _, _, P_atm = _gas(L)
    M = L.shuttle.mass + L.payload.total_mass
    v = np.sqrt(2 * (L.tank_pressure_abs - P_atm) * L.cylinder.area * df["piston_position"] / M)
    err = float(np.max(np.abs(df["shuttle_velocity"] / v - 1)))
    return err, r.summary.separation_reason == "stroke-end" and len(df) > 5


def constant_pressure_velocity(launcher: Launcher) -> Check:
    """Infinite tank (1000 m^3), S = 80 cm^2, frictionless, level:
    v = sqrt(2 (P - P_atm) A_p x_p / M) at every x_p > 0.1 m; tolerance 2e-4
    (the closed form is the S -> infinity limit; the error is O(1/S))."""
    err, valid = _constant_pressure_error(launcher, 8e-3)
    return _check("2. constant chamber pressure: velocity", err, 2e-4, valid)


def constant_pressure_convergence(launcher: Launcher) -> Check:
    """The error of case 2 is the valve's pressure drop, O(1/S): doubling S
    (40 -> 80 cm^2) halves it; value = |ratio / 2 - 1|, tolerance 0.1."""
    e1, v1 = _constant_pressure_error(launcher, 4e-3)
    e2, v2 = _constant_pressure_error(launcher, 8e-3)
    return _check("2b. constant pressure: error halves as S doubles", abs(e1 / e2 / 2 - 1), 0.1,
                  v1 and v2)


def _adiabatic_error(launcher: Launcher, S: float) -> tuple[float, bool]:
    V_t = 0.01
    L = _frictionless_level(launcher, **{"tank.volume": V_t, "valve.effective_area": S,
                                         "shuttle.mass": _SHUTTLE_HEAVY})
    df = simulate(L).timeseries
    df = df[(df["stage"] == "sliding") & (df["piston_position"] > 0.1)]
    k, _, P_atm = _gas(L)
    V_0, P0 = L.cylinder.dead_volume, L.tank_pressure_abs
    # the initial fill mixes the tank gas with the cylinder's air at constant
    # total internal energy; the expansion after it is isentropic
    P_fill = (P0 * V_t + P_atm * V_0) / (V_t + V_0)
    expected = P_fill * ((V_t + V_0) / (V_t + df["cylinder_volume"])) ** k
    err_c = np.max(np.abs(df["cylinder_pressure_abs"] / expected - 1))
    err_t = np.max(np.abs(df["tank_pressure_abs"] / expected - 1))
    return float(max(err_c, err_t)), bool(len(df) > 5 and expected.min() < 0.5 * P_fill)


def adiabatic_expansion(launcher: Launcher) -> Check:
    """10 L tank, S = 80 cm^2, heavy slow load: tank and cylinder pressure
    follow P (V_t + V_c)^k = const after the initial fill; tolerance 2e-4."""
    err, valid = _adiabatic_error(launcher, 8e-3)
    return _check("3. adiabatic expansion: P (V_t + V_c)^k constant", err, 2e-4, valid)


def adiabatic_expansion_convergence(launcher: Launcher) -> Check:
    """The deviation of case 3 is the valve's throttling, O(1/S): value =
    |ratio / 2 - 1| for S = 40 -> 80 cm^2, tolerance 0.1."""
    e1, v1 = _adiabatic_error(launcher, 4e-3)
    e2, v2 = _adiabatic_error(launcher, 8e-3)
    return _check("3b. adiabatic expansion: error halves as S doubles", abs(e1 / e2 / 2 - 1), 0.1,
                  v1 and v2)


# --------------------------------------------------------------------------
# 4. static friction


def static_breakaway(launcher: Launcher) -> Check:
    """At the breakaway instant the cable pull equals mu_s sum N + M g sin(theta)
    (cable along the rail), and the shuttle has not moved before; tolerance 1e-6 (rel)."""
    L = _ideal(launcher)
    r = simulate(L)
    brk = next((e for e in r.events if e.name == "breakaway"), None)
    df = r.timeseries
    held = df[df["stage"] == "held"]
    if brk is None or held.empty:
        return _check("4. static breakaway: pull = mu_s sum N + M g sin(theta)", math.nan, 1e-6)
    still = bool((held["shuttle_position"] == 0).all() and (held["shuttle_velocity"] == 0).all())
    row = held.iloc[-1]  # the held side of the breakaway instant
    M = L.shuttle.mass + L.payload.total_mass
    g, theta, mu_s = L.environment.gravity, L.rail.angle, L.shuttle.static_friction
    expected = mu_s * (row["normal_force_A"] + row["normal_force_B"]) + M * g * math.sin(theta)
    err = abs(row["cable_tension"] / expected - 1)
    return _check("4. static breakaway: pull = mu_s sum N + M g sin(theta)", err, 1e-6, still)


def no_motion_below_breakaway(launcher: Launcher) -> Check:
    """A 2 t shuttle with the tank pressure set so that the full cylinder
    force is half the breakaway pull: the shuttle never moves in 1 s; value =
    largest |position| + |velocity|, tolerance 0."""
    L = _ideal(launcher, **{"shuttle.mass": 2000.0})
    M = L.shuttle.mass + L.payload.total_mass
    g, theta, mu_s = L.environment.gravity, L.rail.angle, L.shuttle.static_friction
    breakaway = mu_s * M * g * math.cos(theta) + M * g * math.sin(theta)
    L = L.replace("tank.pressure_gauge", 0.5 * breakaway / L.cylinder.area)
    r = simulate(L, t_end=1.0)
    df = r.timeseries
    moved = float(df["shuttle_position"].abs().max() + df["shuttle_velocity"].abs().max())
    filled = df["cylinder_pressure_gauge"].iloc[-1] > 0.3 * L.tank_pressure_gauge  # not vacuous
    return _check("4b. below breakaway the shuttle never moves", moved, 0.0,
                  filled and r.summary.breakaway_time is None)


# --------------------------------------------------------------------------
# 5. friction affine in pull, 6. energy audit


def _affine_residual(launcher: Launcher) -> tuple[float, int]:
    df = simulate(launcher).timeseries
    df = df[df["stage"] == "sliding"]
    worst, fitted = 0.0, 0
    for _, part in df.groupby("contact_mode", observed=True):
        if len(part) < 5:
            continue
        T = part["cable_tension"].to_numpy()
        F = part["friction_total"].to_numpy()
        A = np.column_stack([np.ones_like(T), T])
        coef, *_ = np.linalg.lstsq(A, F, rcond=None)
        scale = np.max(np.abs(F))
        if scale > 0:
            worst = max(worst, float(np.max(np.abs(A @ coef - F)) / scale))
        fitted += 1
    return worst, fitted


def friction_affine_in_pull(launcher: Launcher) -> Check:
    """Over a launch, friction vs cable pull is affine within each contact
    mode, for both friction models; value = largest fit residual relative to
    the largest friction, tolerance 1e-9 (round-off)."""
    worst, fitted = 0.0, 0
    for model in ("pull-coupled", "gravity-only"):
        w, n = _affine_residual(launcher.replace("model.friction", model))
        worst, fitted = max(worst, w), fitted + n
    return _check("5. friction affine in pull per contact mode", worst, 1e-9, fitted >= 2)


_AUDIT_MASSES = (10.0, 45.0)  # kg: the payloads of the two published PL-40 points


def energy_audit(launcher: Launcher) -> Check:
    """|E(end) - E(0)| / E(0) at rtol 1e-9 on the launcher with 10 and 45 kg,
    both friction models, also along the run; tolerance 1e-7."""
    from ..physics.packing import launcher_at

    worst = 0.0
    for mass in _AUDIT_MASSES:
        for model in ("pull-coupled", "gravity-only"):
            L = launcher_at(launcher, {"payload.mass": mass}).replace_many(
                {"model.friction": model, "solver.rtol": 1e-9, "solver.atol": 1e-9})
            r = simulate(L)
            along = np.max(np.abs(r.timeseries["energy_residual"])) / r.energy.initial_total
            worst = max(worst, abs(r.summary.energy_audit_residual), float(along))
    return _check("6. energy audit closes (rtol 1e-9)", worst, 1e-7)


VERIFICATION_CASES: tuple[Callable[[Launcher], Check], ...] = (
    blowdown_isentropic,
    blowdown_iso6358,
    constant_pressure_velocity,
    constant_pressure_convergence,
    adiabatic_expansion,
    adiabatic_expansion_convergence,
    static_breakaway,
    no_motion_below_breakaway,
    friction_affine_in_pull,
    energy_audit,
)
"""The verification cases of docs/model.md section 9, in order."""


def verification_table(launcher: Launcher) -> list[dict[str, Any]]:
    """Every case of :data:`VERIFICATION_CASES` as a row: ``case``, ``error``,
    ``tolerance``, ``passed`` and ``closed_form`` (the function's docstring)."""
    rows = []
    for case in VERIFICATION_CASES:
        c = case(launcher)
        rows.append({
            "case": c.name, "error": c.value, "tolerance": c.tolerance, "passed": c.passed,
            "closed_form": " ".join((case.__doc__ or "").split()),
        })
    return rows
