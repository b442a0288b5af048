"""From a validated launcher to the flat SI parameter vectors of
:mod:`uavlaunch.params`, for one launch or for many designs at once.

A launcher is first reduced to its *design values*: resolved SI numbers by
dotted config path (tank pressure made absolute, the valve reduced to its
flow law, the payload to a total mass and CG). :func:`pack_values` turns
design values, scalars or arrays of one value per design, into a parameter
matrix with numpy, so a sweep of a million designs packs in one vectorised
pass and a single launch uses the very same code.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from . import params as P
from .config import NO_VALUE, ConfigError, Launcher
from .gas import nozzle_constants


def design_values(launcher: Launcher) -> dict[str, float]:
    """The launcher's resolved design values (SI), by dotted config path."""
    env, tank, valve, cyl = launcher.environment, launcher.tank, launcher.valve, launcher.cylinder
    tr, rail, sh, pay, opt = (
        launcher.transmission, launcher.rail, launcher.shuttle, launcher.payload, launcher.model,
    )
    v = {
        "environment.pressure": env.pressure,
        "environment.temperature": env.temperature,
        "environment.gravity": env.gravity,
        "environment.heat_capacity_ratio": env.heat_capacity_ratio,
        "environment.gas_constant": env.gas_constant,
        "tank.volume": tank.volume,
        "tank.pressure_abs": launcher.tank_pressure_abs,
        "tank.temperature": launcher.tank_temperature,
        "valve.opening_time": valve.opening_time,
        "cylinder.bore": cyl.bore,
        "cylinder.stroke": cyl.stroke,
        "cylinder.dead_volume": cyl.dead_volume,
        "transmission.ratio": tr.ratio,
        "transmission.efficiency": tr.efficiency,
        "transmission.cable_angle": tr.cable_angle,
        "rail.angle": rail.angle,
        "rail.length": rail.length,
        "shuttle.mass": sh.mass,
        "shuttle.cg.0": sh.cg[0],
        "shuttle.cg.1": sh.cg[1],
        "shuttle.wheelbase": sh.wheelbase,
        "shuttle.wheel_radius": sh.wheel_radius,
        "shuttle.pull_point.0": sh.pull_point[0],
        "shuttle.pull_point.1": sh.pull_point[1],
        "shuttle.static_friction": sh.static_friction,
        "shuttle.kinetic_friction": sh.kinetic_friction,
        "payload.mass": pay.total_mass,
        "payload.cg.0": pay.total_cg[0],
        "payload.cg.1": pay.total_cg[1],
        "model.friction": 1.0 if opt.friction == "gravity-only" else 0.0,
        "model.inlet_momentum": 1.0 if opt.inlet_momentum else 0.0,
        "model.inlet_angle": opt.inlet_angle,
    }
    if valve.kind == "iso6358":
        v["valve.kind"] = 1.0
        v["valve.sonic_conductance"] = valve.sonic_conductance
        v["valve.critical_ratio"] = valve.critical_ratio
        v["valve.subsonic_index"] = valve.subsonic_index
    else:
        v["valve.kind"] = 0.0
        v["valve.effective_area"] = valve.flow_area()
    return v


def pack_values(v: Mapping[str, float | np.ndarray], n: int = 1) -> np.ndarray:
    """Parameter matrix (n, params.N_PARAMS) from design values; each value
    is a scalar (the same for every design) or an array of n values."""
    p = np.zeros((n, P.N_PARAMS))

    def put(index, value):
        p[:, index] = value

    k, R = v["environment.heat_capacity_ratio"], v["environment.gas_constant"]
    P_atm = v["environment.pressure"]
    put(P.K, k)
    put(P.R, R)
    put(P.P_ATM, P_atm)
    put(P.T_ATM, v["environment.temperature"])
    put(P.G, v["environment.gravity"])
    put(P.V_T, v["tank.volume"])
    put(P.P_T0, v["tank.pressure_abs"])
    put(P.T_T0, v["tank.temperature"])
    put(P.VALVE_KIND, v["valve.kind"])
    if np.any(np.asarray(v["valve.kind"]) == 1.0):
        put(P.C_VALVE, v["valve.sonic_conductance"])
        put(P.B_VALVE, v["valve.critical_ratio"])
        put(P.M_VALVE, v["valve.subsonic_index"])
    else:
        put(P.S_VALVE, v["valve.effective_area"])
    put(P.T_OPEN, v["valve.opening_time"])
    put(P.A_P, np.pi * np.asarray(v["cylinder.bore"]) ** 2 / 4.0)
    put(P.STROKE, v["cylinder.stroke"])
    put(P.V_0, v["cylinder.dead_volume"])
    put(P.RATIO, v["transmission.ratio"])
    put(P.ETA, v["transmission.efficiency"])
    put(P.BETA, v["transmission.cable_angle"])
    put(P.THETA, v["rail.angle"])
    # the rail end is reached when wheel station B reaches it
    put(P.X_RAIL, np.asarray(v["rail.length"]) - np.asarray(v["shuttle.wheelbase"]))
    m_s, m_pay = np.asarray(v["shuttle.mass"]), np.asarray(v["payload.mass"])
    M = m_s + m_pay
    put(P.MASS, M)
    put(P.X_CG, (m_s * v["shuttle.cg.0"] + m_pay * v["payload.cg.0"]) / M)
    put(P.Y_CG, (m_s * v["shuttle.cg.1"] + m_pay * v["payload.cg.1"]) / M)
    put(P.X_B, v["shuttle.wheelbase"])
    put(P.R_WHEEL, v["shuttle.wheel_radius"])
    put(P.X_F, v["shuttle.pull_point.0"])
    put(P.Y_F, v["shuttle.pull_point.1"])
    put(P.MU_S, v["shuttle.static_friction"])
    put(P.MU_K, v["shuttle.kinetic_friction"])
    put(P.M_PAYLOAD, m_pay)
    put(P.FRICTION_MODEL, v["model.friction"])
    put(P.INLET_MOMENTUM, v["model.inlet_momentum"])
    put(P.PHI_INLET, v["model.inlet_angle"])
    # derived constants for the compiled hot path
    put(P.COS_BETA, np.cos(p[:, P.BETA]))
    put(P.SIN_BETA, np.sin(p[:, P.BETA]))
    put(P.COS_THETA, np.cos(p[:, P.THETA]))
    put(P.SIN_THETA, np.sin(p[:, P.THETA]))
    put(P.COS_PHI, np.cos(p[:, P.PHI_INLET]))
    gases, which = np.unique(p[:, [P.K, P.R]], axis=0, return_inverse=True)
    for j, (k_j, R_j) in enumerate(gases):
        rows = which.reshape(-1) == j
        _, b, c_choked, c_sub, c_tail = nozzle_constants(k_j, R_j)
        p[rows, P.B_CRIT], p[rows, P.C_CHOKED] = b, c_choked
        p[rows, P.C_SUB], p[rows, P.C_TAIL] = c_sub, c_tail
    # nominal sizes for error control (model.md section 7)
    p[:, P.SCALE_M] = p[:, P.P_T0] * p[:, P.V_T] / (p[:, P.R] * p[:, P.T_T0])
    p[:, P.SCALE_P] = p[:, P.P_T0]
    p[:, P.SCALE_X] = p[:, P.STROKE] * p[:, P.RATIO]
    E0 = (p[:, P.P_T0] - p[:, P.P_ATM]) * p[:, P.V_T] / (p[:, P.K] - 1.0)
    p[:, P.SCALE_E] = E0
    p[:, P.SCALE_V] = np.sqrt(2.0 * E0 / p[:, P.MASS])
    return p


def pack(launcher: Launcher) -> np.ndarray:
    """The launcher as the flat SI parameter vector of :mod:`uavlaunch.params`."""
    return pack_values(design_values(launcher), 1)[0]


# -- varying a design -------------------------------------------------------

def _kv_area(launcher: Launcher, kv: float) -> float:
    """Effective area [m^2] of a valve of flow coefficient kv (config.Valve.flow_area)."""
    from .config import Valve

    return Valve(kv=kv).flow_area()


def sweepable_paths(launcher: Launcher) -> list[str]:
    """Config paths that can be varied across designs."""
    paths = [k for k in design_values(launcher) if k not in ("valve.kind", "tank.pressure_abs")]
    paths += ["tank.pressure_gauge", "tank.pressure_abs"]
    if launcher.valve.kind == "isentropic":
        paths += ["valve.diameter", "valve.discharge_coefficient", "valve.kv"]
    paths.remove("model.friction")
    paths.remove("model.inlet_momentum")
    return sorted(paths)


def vary(launcher: Launcher, changes: Mapping[str, np.ndarray]) -> tuple[dict, int]:
    """Design values of ``launcher`` with ``changes`` (config path -> array
    of SI values, one per design) applied. Returns (values, number of designs)."""
    allowed = sweepable_paths(launcher)
    n = None
    for path, values in changes.items():
        if path not in allowed:
            raise ConfigError([(path, NO_VALUE, "is not a field that can be varied; "
                                "these can: " + ", ".join(allowed))])
        size = np.asarray(values).shape[0]
        if n is not None and size != n:
            raise ValueError(f"{path}: {size} values, but other fields have {n}")
        n = size
    if n is None:
        n = 1
    v = design_values(launcher)
    base_valve = launcher.valve
    for path, values in changes.items():
        arr = np.asarray(values, dtype=float)
        if path == "tank.pressure_gauge":
            continue  # needs the final ambient pressure: below
        if path == "valve.diameter":
            cd = base_valve.discharge_coefficient or 0.8
            v["valve.effective_area"] = cd * np.pi * arr**2 / 4.0
        elif path == "valve.discharge_coefficient":
            d = base_valve.diameter
            if d is None:
                raise ConfigError([(path, NO_VALUE, "can be varied only when the base valve "
                                    "is given by diameter")])
            v["valve.effective_area"] = arr * np.pi * d**2 / 4.0
        elif path == "valve.kv":
            v["valve.effective_area"] = arr * _kv_area(launcher, 1.0)  # linear in kv
        else:
            v[path] = arr
    if "tank.pressure_gauge" in changes:
        v["tank.pressure_abs"] = np.asarray(changes["tank.pressure_gauge"], float) + np.asarray(
            v["environment.pressure"]
        )
    return v, n


def launcher_at(launcher: Launcher, changes: Mapping[str, float]) -> Launcher:
    """The validated launcher with scalar ``changes`` applied (the config
    path semantics of :func:`vary`); raises ConfigError when invalid."""
    edits: dict[str, object] = {}
    for path, value in changes.items():
        if path in ("payload.mass", "payload.cg.0", "payload.cg.1"):
            cg = list(edits.get("payload.cg", launcher.payload.total_cg))
            mass = edits.get("payload.mass", launcher.payload.total_mass)
            if path == "payload.mass":
                mass = value
            else:
                cg[int(path[-1])] = value
            edits["payload.mass"], edits["payload.cg"] = mass, cg
        elif path.endswith((".0", ".1")):
            base = path[:-2]
            current = list(edits.get(base, _get(launcher, base)))
            current[int(path[-1])] = value
            edits[base] = current
        else:
            edits[path] = value
    return launcher.replace_many(edits)


def _get(launcher: Launcher, path: str):
    obj = launcher
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def check_ranges(launcher: Launcher, changes: Mapping[str, np.ndarray]) -> None:
    """Validate a variation before any simulation: each varied field at its
    smallest and largest value (the others at base), and all fields at their
    smallest and at their largest together."""
    lows = {k: float(np.min(v)) for k, v in changes.items()}
    highs = {k: float(np.max(v)) for k, v in changes.items()}
    trials = [lows, highs] + [{k: lows[k]} for k in lows] + [{k: highs[k]} for k in highs]
    for trial in trials:
        for k, x in trial.items():
            if not math.isfinite(x):
                raise ConfigError([(k, x, "varied values must be finite")])
        launcher_at(launcher, trial)
