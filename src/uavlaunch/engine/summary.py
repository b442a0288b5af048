"""The launch summary computed from the integrator's accumulators and final
state, vectorised: the same code serves one launch (1-D arrays) and a batch
of launches (2-D arrays, one row per design).

The keys of :data:`SUMMARY_KEYS` are the public contract of
``uavlaunch run --format json`` and of a sweep's columns (SI units).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..physics import params as P
from ..physics.brake import brake_phase
from ..physics.dynamics import (
    E_AERO_DRAG,
    E_ATMOSPHERE,
    E_CABLE_DAMPING,
    E_CABLE_SPRING,
    E_CYLINDER_GAS,
    E_HOSE_GAS,
    E_INLET_JET,
    E_KINETIC,
    E_PISTON_STOP,
    E_POTENTIAL,
    E_RAIL_FRICTION,
    E_ROD_EXHAUST,
    E_ROD_GAS,
    E_SEAL_FRICTION,
    E_TANK_GAS,
    E_THRUST,
    E_TRANSMISSION_KINETIC,
    E_TRANSMISSION_LOSS,
    E_WALL_HEAT,
    EV_DECELERATION,
    EV_RAIL_END,
    EV_STROKE_END,
    N_ENERGY,
    energy_terms,
)
from ..physics.variant import variant_of
from .integrators import (
    ACC_E0,
    ACC_E_END,
    ACC_MAX_FRICTION,
    ACC_PEAK_A,
    ACC_PEAK_PC,
    ACC_PEAK_PULL,
    ACC_SEP_EVENT,
    ACC_T_BREAK,
    ACC_T_LIFT,
    ACC_T_SEP,
)

STANDARD_GRAVITY = 9.80665
"""The unit g [m/s^2] of the ``*_g`` accelerations (standard gravity, as in
test records): a launch's g-load does not depend on environment.gravity, which
may even be 0."""

SEPARATION_REASONS = {
    EV_STROKE_END: "stroke-end",
    EV_RAIL_END: "rail-end",
    EV_DECELERATION: "deceleration",
}

SUMMARY_KEYS = (
    "launch_velocity",          # m/s
    "separation_time",          # s
    "separation_position",      # m
    "separation_reason",        # stroke-end | rail-end | deceleration
    "breakaway_time",           # s
    "wheel_lift_time",          # s, NaN/None if the front wheels never lift
    "peak_acceleration_g",      # g
    "peak_pull_force",          # N
    "max_friction_force",       # N
    "tank_pressure_final",      # Pa absolute
    "cylinder_pressure_final",  # Pa absolute
    "air_mass_used",            # kg
    "energy_audit_residual",    # (E(end) - E(0)) / E(0)
    # model.md section 11 (NaN/None when the option is off or not given)
    "launch_airspeed",          # m/s, launch velocity + headwind (11.6)
    "stall_margin",             # launch airspeed / stall speed (11.6)
    "payload_mean_acceleration_g",  # g, launch velocity / (separation - breakaway time)
    "brake_stopping_distance",  # m (11.7)
    "brake_peak_deceleration_g",  # g (11.7)
    "brake_rail_margin",        # m, rail left after the shuttle stops; < 0: too short (11.7)
)

# a launch airspeed below this multiple of the stall speed gets a warning
STALL_MARGIN_WARNING = 1.15

# SI unit of every numeric summary quantity ("" = pure number)
SUMMARY_UNITS = {
    "launch_velocity": "m/s", "separation_time": "s", "separation_position": "m",
    "breakaway_time": "s", "wheel_lift_time": "s", "peak_acceleration_g": "",
    "peak_pull_force": "N", "max_friction_force": "N", "tank_pressure_final": "Pa",
    "cylinder_pressure_final": "Pa", "air_mass_used": "kg", "energy_audit_residual": "",
    "peak_acceleration": "m/s^2", "peak_cylinder_pressure": "Pa",
    "tank_pressure_final_gauge": "Pa", "cylinder_pressure_final_gauge": "Pa",
    "payload_kinetic_energy": "J", "launch_airspeed": "m/s", "stall_margin": "",
    "payload_mean_acceleration_g": "", "brake_stopping_distance": "m",
    "brake_peak_deceleration_g": "", "brake_rail_margin": "m", "brake_stopping_time": "s",
    "brake_energy": "J",
}

# energy-audit lines (model.md sections 8 and 11) in the order of
# dynamics.energy_terms; the kinetic line is split into payload and shuttle
ENERGY_LINES = {
    "tank_gas": E_TANK_GAS, "cylinder_gas": E_CYLINDER_GAS, "hose_gas": E_HOSE_GAS,
    "rod_gas": E_ROD_GAS, "transmission_kinetic": E_TRANSMISSION_KINETIC,
    "potential": E_POTENTIAL, "cable_spring": E_CABLE_SPRING,
    "rail_friction": E_RAIL_FRICTION, "atmosphere": E_ATMOSPHERE,
    "transmission_loss": E_TRANSMISSION_LOSS, "seal_friction": E_SEAL_FRICTION,
    "cable_damping": E_CABLE_DAMPING, "wall_heat": E_WALL_HEAT, "aero_drag": E_AERO_DRAG,
    "thrust_work": E_THRUST, "rod_exhaust": E_ROD_EXHAUST, "inlet_jet_work": E_INLET_JET,
    "piston_stop": E_PISTON_STOP,
}
ENERGY_FINAL_KEYS = (
    "tank_gas", "cylinder_gas", "hose_gas", "rod_gas", "payload_kinetic", "shuttle_kinetic",
    "transmission_kinetic", "potential", "cable_spring", "rail_friction", "atmosphere",
    "transmission_loss", "seal_friction", "cable_damping", "wall_heat", "aero_drag",
    "thrust_work", "rod_exhaust", "inlet_jet_work", "piston_stop",
)
# the lines of the paper model, always reported; the others only when used
PAPER_ENERGY_KEYS = (
    "tank_gas", "cylinder_gas", "payload_kinetic", "shuttle_kinetic", "potential",
    "rail_friction", "atmosphere", "transmission_loss", "inlet_jet_work",
)
INITIAL_ENERGY_KEYS = ("tank_gas", "cylinder_gas", "hose_gas", "rod_gas")


@njit(cache=True, error_model="numpy")
def _energy_rows(p, y, paper):
    """energy_terms for every row of the 2-D arrays p and y (``paper``: the
    variant of every row, physics/variant.py; the one the launches were
    solved with, so that no other variant is compiled for the summary)."""
    out = np.empty((y.shape[0], N_ENERGY))
    for j in range(y.shape[0]):
        energy_terms(y[j], p[j], out[j], paper)
    return out


def _lines(p, y):
    p2 = np.atleast_2d(np.asarray(p, dtype=float))
    y2 = np.atleast_2d(np.asarray(y, dtype=float))
    if p2.shape[0] == 1 and y2.shape[0] > 1:
        p2 = np.repeat(p2, y2.shape[0], axis=0)
    e = _energy_rows(np.ascontiguousarray(p2), np.ascontiguousarray(y2), variant_of(p2))
    return e if np.ndim(y) > 1 else e[0]


def energy_stores(p, y0, y1):
    """Initial and final energy-audit lines of model.md sections 8 and 11 [J],
    as two dicts of arrays (or floats); their sums are E(0) and E(end)."""
    e0, e1 = _lines(p, y0), _lines(p, y1)
    M, m_pay = p[..., P.MASS], p[..., P.M_PAYLOAD]
    initial = {key: e0[..., ENERGY_LINES[key]] for key in INITIAL_ENERGY_KEYS}
    final = {key: e1[..., i] for key, i in ENERGY_LINES.items()}
    kinetic = e1[..., E_KINETIC]
    final["payload_kinetic"] = kinetic * m_pay / M
    final["shuttle_kinetic"] = kinetic * (M - m_pay) / M
    return initial, {key: final[key] for key in ENERGY_FINAL_KEYS}


def summary_columns(p, y0, y1, acc):
    """Summary quantities (SI) from parameters p, initial and final states
    and the accumulators of :func:`uavlaunch.integrators.integrate`.

    Works on one launch (1-D) or a batch (2-D, one row each). Quantities that
    do not exist for a run (no separation, no wheel lift) are NaN; the
    separation reason is '' then.
    """
    g = STANDARD_GRAVITY
    sep_code = np.asarray(acc[..., ACC_SEP_EVENT]).astype(int)
    separated = sep_code >= 0
    nan = np.nan
    reasons = np.array(["", "stroke-end", "rail-end", "deceleration"])
    reason_index = np.select(
        [sep_code == EV_STROKE_END, sep_code == EV_RAIL_END, sep_code == EV_DECELERATION],
        [1, 2, 3], 0,
    )
    E0 = acc[..., ACC_E0]
    initial, final = energy_stores(p, y0, y1)
    cols = {
        "launch_velocity": np.where(separated, y1[..., P.S_V], nan),
        "separation_time": np.where(separated, acc[..., ACC_T_SEP], nan),
        "separation_position": np.where(separated, y1[..., P.S_X], nan),
        "separation_reason": reasons[reason_index],
        "breakaway_time": acc[..., ACC_T_BREAK],
        "wheel_lift_time": acc[..., ACC_T_LIFT],
        "peak_acceleration_g": acc[..., ACC_PEAK_A] / g,
        "peak_pull_force": acc[..., ACC_PEAK_PULL],
        "max_friction_force": acc[..., ACC_MAX_FRICTION],
        "tank_pressure_final": y1[..., P.S_PT],
        "cylinder_pressure_final": y1[..., P.S_PC],
        "air_mass_used": y0[..., P.S_MT] - y1[..., P.S_MT],
        "energy_audit_residual": (acc[..., ACC_E_END] - E0) / E0,
        "peak_acceleration": acc[..., ACC_PEAK_A],
        "peak_cylinder_pressure": acc[..., ACC_PEAK_PC],
        "tank_pressure_final_gauge": y1[..., P.S_PT] - p[..., P.P_ATM],
        "cylinder_pressure_final_gauge": y1[..., P.S_PC] - p[..., P.P_ATM],
        "payload_kinetic_energy": final["payload_kinetic"],
    }
    # aircraft (section 11.6): airspeed at separation and stall margin
    v_sep = cols["launch_velocity"]
    airspeed = np.where(p[..., P.AERO] != 0.0, v_sep + p[..., P.V_WIND], nan)
    cols["launch_airspeed"] = airspeed
    cols["stall_margin"] = airspeed / p[..., P.STALL_SPEED]
    duration = acc[..., ACC_T_SEP] - acc[..., ACC_T_BREAK]
    with np.errstate(divide="ignore", invalid="ignore"):
        cols["payload_mean_acceleration_g"] = np.where(
            duration > 0.0, v_sep / (duration * g), np.where(separated, 0.0, nan))
    # brake phase after separation (section 11.7)
    keys = ("stopping_distance", "stopping_time", "peak_deceleration", "rail_margin",
            "brake_energy")
    if np.any(p[..., P.BRAKE] != 0.0):
        brake = brake_phase(p, np.where(separated, v_sep, nan), y1[..., P.S_X])
    else:  # no brake anywhere: skip the closed forms
        brake = dict.fromkeys(keys, np.full(np.shape(v_sep), nan))
    cols["brake_stopping_distance"] = brake["stopping_distance"]
    cols["brake_stopping_time"] = brake["stopping_time"]
    cols["brake_peak_deceleration_g"] = brake["peak_deceleration"] / g
    cols["brake_rail_margin"] = brake["rail_margin"]
    cols["brake_energy"] = brake["brake_energy"]
    E_init = sum(initial.values())
    for key in ENERGY_FINAL_KEYS:
        cols["energy_" + key] = final[key] / E_init
    return cols, initial, final
