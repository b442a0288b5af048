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

from ..config import NO_VALUE, OPTION_TABLES, ConfigError, Launcher
from . import params as P
from .gas import nozzle_constants
from .lines import combine_line, iso6358_equivalent_area

V_REG = 1e-3  # seal friction regularisation speed of the elastic cable [m/s] (fixed)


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
    v.update(_option_values(launcher))
    if valve.kind == "iso6358":
        v["valve.kind"] = 1.0
        v["valve.sonic_conductance"] = valve.sonic_conductance
        v["valve.critical_ratio"] = valve.critical_ratio
        v["valve.subsonic_index"] = valve.subsonic_index
    else:
        v["valve.kind"] = 0.0
        v["valve.effective_area"] = valve.flow_area()
    return v


# codes of the string choices of the option tables, as packed (model.md section 11)
VALVE_LAWS = {"linear": 0.0, "smooth": 1.0}
HEAT_CORRELATIONS = {"constant": 1.0, "natural": 2.0}
BRAKE_KINDS = {"constant": 1.0, "spring-damper": 2.0, "hydraulic": 3.0}
# design values that select rather than measure: not sweepable
_CHOICES = ("model.valve_timing.law", "model.heat_transfer.correlation", "model.brake.kind")


def _nan_if_none(x: float | None) -> float:
    return math.nan if x is None else float(x)


def _option_values(launcher: Launcher) -> dict[str, float]:
    """Design values of the option tables (model.md section 11): every field,
    SI, under ``model.<table>.<field>``; the switches as 1.0 / 0.0; the string
    choices as their codes (:data:`VALVE_LAWS`, :data:`HEAT_CORRELATIONS`,
    :data:`BRAKE_KINDS`). An unset field that is derived from others is NaN
    here and derived in :func:`pack_values`, so it follows its sources when
    they are swept; an unset ``close_at`` (never) is inf."""
    opt = launcher.model
    v: dict[str, float] = {}
    for name in OPTION_TABLES:
        table = getattr(opt, name)
        for key, value in table:
            path = f"model.{name}.{key}"
            if isinstance(value, bool):
                v[path] = 1.0 if value else 0.0
            elif isinstance(value, str):
                continue
            else:
                v[path] = _nan_if_none(value)
    v["model.valve_timing.law"] = VALVE_LAWS[opt.valve_timing.law]
    v["model.valve_timing.close_at"] = (
        math.inf if opt.valve_timing.close_at is None else opt.valve_timing.close_at
    )
    v["model.heat_transfer.correlation"] = HEAT_CORRELATIONS[opt.heat_transfer.correlation]
    v["model.brake.kind"] = BRAKE_KINDS[opt.brake.kind]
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
    _pack_options(p, v)
    return p


def _on(v: Mapping[str, float | np.ndarray], table: str) -> np.ndarray:
    """The switch of option ``table`` as a boolean (array), off if absent."""
    return np.asarray(v.get(f"model.{table}.enabled", 0.0), float) == 1.0


def _pack_options(p: np.ndarray, v: Mapping[str, float | np.ndarray]) -> None:
    """Fill params 49..95 (model.md section 11) from the option design values,
    and the paper's entries the enabled options change: S_VALVE / C_VALVE and
    V_0 (hose), T_OPEN (valve timing), BETA, COS_BETA, SIN_BETA (cable
    geometry). Every switch and every value may be an array of one per design.

    A disabled option packs its switch as 0 and every coefficient through
    which it acts as 0 (so the paper's equations come out even where a switch
    test were missed): T_DELAY, T_CLOSING, VALVE_LAW 0 and T_CLOSE inf; H_TANK,
    H_CYL; the seal friction; A_ROD, S_EXHAUST; M_CABLE_EQ; CDA, CLA, V_WIND,
    THRUST0, THRUST1; the brake coefficients; V_HOSE. Reference values that
    only matter through their switch (wall areas and temperature, V_R0,
    cable stiffness and damping, pulley position, the point of action of the
    aerodynamic forces, the Stribeck and regularisation speeds) are packed as
    configured, so they stay finite and positive. M_PISTON is always packed
    (the elastic cable uses it), and STALL_SPEED whenever it is given (NaN if not).
    """
    def get(path):
        return np.asarray(v[path], float)

    def put(index, value):
        p[:, index] = value

    zero = np.zeros(p.shape[0])
    k, R = p[:, P.K], p[:, P.R]
    T_atm, P_atm = p[:, P.T_ATM], p[:, P.P_ATM]

    # 11.1 hose: folded into the valve, its volume into the dead volume
    V_hose, hose_wall = zero.copy(), zero.copy()
    rows = np.nonzero(_on(v, "hose") & np.ones(p.shape[0], bool))[0]
    if rows.size:
        def at_rows(path):
            return np.broadcast_to(get(path), (p.shape[0],))[rows]

        iso = p[rows, P.VALVE_KIND] == 1.0
        S_v = np.where(iso, iso6358_equivalent_area(p[rows, P.C_VALVE], k[rows], R[rows]),
                       p[rows, P.S_VALVE])
        line = combine_line(S_v, p[rows, P.P_T0], T_atm[rows], k[rows], R[rows],
                            at_rows("model.hose.diameter"), at_rows("model.hose.length"),
                            at_rows("model.hose.roughness"), at_rows("model.hose.minor_loss"))
        # the valve's area (or conductance) scaled to the composite S_tot / S_v
        scale = line.S_total / S_v
        p[rows, P.S_VALVE] = np.where(iso, p[rows, P.S_VALVE], line.S_total)
        p[rows, P.C_VALVE] = np.where(iso, p[rows, P.C_VALVE] * scale, p[rows, P.C_VALVE])
        V_hose[rows], hose_wall[rows] = line.volume, line.wall_area
    put(P.V_HOSE, V_hose)
    p[:, P.V_0] += V_hose

    # 11.2 valve timing
    timing = _on(v, "valve_timing")
    opening = get("model.valve_timing.opening_time")
    put(P.T_OPEN, np.where(timing & ~np.isnan(opening), opening, p[:, P.T_OPEN]))
    put(P.VALVE_LAW, np.where(timing, get("model.valve_timing.law"), 0.0))
    put(P.T_DELAY, np.where(timing, get("model.valve_timing.delay"), 0.0))
    put(P.T_CLOSE, np.where(timing, get("model.valve_timing.close_at"), np.inf))
    put(P.T_CLOSING, np.where(timing, get("model.valve_timing.closing_time"), 0.0))

    # 11.3 wall heat transfer
    heat = _on(v, "heat_transfer")
    put(P.HEAT, np.where(heat, get("model.heat_transfer.correlation"), 0.0))
    put(P.H_TANK, np.where(heat, get("model.heat_transfer.tank_coefficient"), 0.0))
    put(P.H_CYL, np.where(heat, get("model.heat_transfer.cylinder_coefficient"), 0.0))
    # unset tank area: a closed cylinder of length 2 D holding V, D = (2 V / pi)^(1/3)
    D_tank = (2.0 * p[:, P.V_T] / np.pi) ** (1.0 / 3.0)
    area = get("model.heat_transfer.tank_area")
    put(P.A_TANK, np.where(np.isnan(area), 2.5 * np.pi * D_tank**2, area))
    put(P.A_CYL0, 2.0 * p[:, P.A_P] + hose_wall)
    put(P.PERIM_CYL, np.pi * get("cylinder.bore"))
    wall = get("model.heat_transfer.wall_temperature")
    put(P.T_WALL, np.where(np.isnan(wall), T_atm, wall))

    # 11.4 piston, rod and seals
    piston = _on(v, "piston")
    put(P.M_PISTON, get("model.piston.mass"))
    put(P.PISTON, np.where(piston, 1.0, 0.0))
    coulomb = get("model.piston.seal_coulomb")
    breakaway = get("model.piston.seal_breakaway")
    put(P.F_COULOMB, np.where(piston, coulomb, 0.0))
    put(P.F_STATIC, np.where(piston, np.where(np.isnan(breakaway), coulomb, breakaway), 0.0))
    put(P.V_STRIBECK, get("model.piston.stribeck_velocity"))
    put(P.C_SEAL, np.where(piston, get("model.piston.seal_viscous"), 0.0))
    put(P.V_REG, V_REG)
    rod = _on(v, "rod_side")
    put(P.ROD_SIDE, np.where(rod, 1.0, 0.0))
    put(P.A_ROD, np.where(rod, np.pi * get("model.rod_side.rod_diameter") ** 2 / 4.0, 0.0))
    put(P.V_R0, get("model.rod_side.dead_volume"))
    exhaust = (get("model.rod_side.exhaust_discharge_coefficient") * np.pi
               * get("model.rod_side.exhaust_diameter") ** 2 / 4.0)
    put(P.S_EXHAUST, np.where(rod, exhaust, 0.0))
    cushion = np.asarray(get("model.rod_side.cushion_length"), dtype=float)
    put(P.X_CUSHION, np.where(rod & (cushion > 0.0),
                              np.asarray(v["cylinder.stroke"]) - cushion, 0.0))
    put(P.S_CUSHION, np.where(rod, get("model.rod_side.exhaust_discharge_coefficient") * np.pi
                              * get("model.rod_side.cushion_diameter") ** 2 / 4.0, 0.0))

    # 11.5 transmission: inertia, elasticity, geometry
    inertia = _on(v, "transmission_inertia")
    r = get("model.transmission_inertia.pulley_radius")
    J = get("model.transmission_inertia.pulley_inertia")
    J = np.where(np.isnan(J), 0.5 * get("model.transmission_inertia.pulley_mass") * r**2, J)
    M_eq = J / r**2 + get("model.transmission_inertia.cable_mass")
    put(P.M_CABLE_EQ, np.where(inertia, M_eq, 0.0))
    elastic = _on(v, "cable_elasticity")
    put(P.ELASTIC, np.where(elastic, 1.0, 0.0))
    put(P.K_CABLE, get("model.cable_elasticity.stiffness"))
    put(P.C_CABLE, get("model.cable_elasticity.damping"))
    geometry = _on(v, "cable_geometry")
    D, H = get("model.cable_geometry.pulley_distance"), get("model.cable_geometry.pulley_offset")
    put(P.CABLE_GEOM, np.where(geometry, 1.0, 0.0))
    put(P.D_PULLEY, D)
    put(P.H_PULLEY, H)
    put(P.L_CABLE0, np.hypot(D, H))
    if np.any(geometry):  # the angle at x = 0 replaces transmission.cable_angle
        put(P.BETA, np.where(geometry, np.arctan2(H, D), p[:, P.BETA]))
        put(P.COS_BETA, np.cos(p[:, P.BETA]))
        put(P.SIN_BETA, np.sin(p[:, P.BETA]))

    # 11.6 aerodynamics and thrust, at the payload CG
    aero = _on(v, "aero")
    rho = get("model.aero.air_density")
    rho = np.where(np.isnan(rho), P_atm / (R * T_atm), rho)
    half_rho_area = 0.5 * rho * get("model.aero.reference_area")
    put(P.AERO, np.where(aero, 1.0, 0.0))
    put(P.CDA, np.where(aero, half_rho_area * get("model.aero.drag_coefficient"), 0.0))
    put(P.CLA, np.where(aero, half_rho_area * get("model.aero.lift_coefficient"), 0.0))
    put(P.V_WIND, np.where(aero, get("model.aero.headwind"), 0.0))
    put(P.THRUST0, np.where(aero, get("model.aero.thrust"), 0.0))
    put(P.THRUST1, np.where(aero, get("model.aero.thrust_slope"), 0.0))
    put(P.X_AERO, get("payload.cg.0"))
    put(P.Y_AERO, get("payload.cg.1"))
    put(P.STALL_SPEED, get("model.aero.stall_speed"))

    # leading dynamic states of the Rosenbrock Jacobian

    # 11.7 brake phase after separation
    brake = _on(v, "brake")
    put(P.BRAKE, np.where(brake, get("model.brake.kind"), 0.0))
    put(P.F_BRAKE, np.where(brake, get("model.brake.force"), 0.0))
    put(P.K_BRAKE, np.where(brake, get("model.brake.stiffness"), 0.0))
    put(P.C_BRAKE, np.where(brake, get("model.brake.damping"), 0.0))
    put(P.C_HYD, np.where(brake, get("model.brake.coefficient"), 0.0))


def pack(launcher: Launcher) -> np.ndarray:
    """The launcher as the flat SI parameter vector of :mod:`uavlaunch.params`."""
    return pack_values(design_values(launcher), 1)[0]


# -- varying a design -------------------------------------------------------

def _kv_area(launcher: Launcher, kv: float) -> float:
    """Effective area [m^2] of a valve of flow coefficient kv (config.Valve.flow_area)."""
    from ..config import Valve

    return Valve(kv=kv).flow_area()


def sweepable_paths(launcher: Launcher) -> list[str]:
    """Config paths that can be varied across designs."""
    paths = [k for k in design_values(launcher) if k not in ("valve.kind", "tank.pressure_abs")]
    paths += ["tank.pressure_gauge", "tank.pressure_abs"]
    if launcher.valve.kind == "isentropic":
        paths += ["valve.diameter", "valve.discharge_coefficient", "valve.kv"]
    paths.remove("model.friction")
    paths.remove("model.inlet_momentum")
    # option switches and string choices select a model; they are not swept
    paths = [k for k in paths if not k.endswith(".enabled") and k not in _CHOICES]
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
    smallest and at their largest together. No designs: nothing to check."""
    if any(np.size(v) == 0 for v in changes.values()):
        return
    lows = {k: float(np.min(v)) for k, v in changes.items()}
    highs = {k: float(np.max(v)) for k, v in changes.items()}
    trials = [lows, highs] + [{k: lows[k]} for k in lows] + [{k: highs[k]} for k in highs]
    for trial in trials:
        for k, x in trial.items():
            if not math.isfinite(x):
                raise ConfigError([(k, x, "varied values must be finite")])
        launcher_at(launcher, trial)
