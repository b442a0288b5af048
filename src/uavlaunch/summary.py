"""The launch summary computed from the integrator's accumulators and final
state, vectorised: the same code serves one launch (1-D arrays) and a batch
of launches (2-D arrays, one row per design).

The keys of :data:`SUMMARY_KEYS` are the public contract of
``uavlaunch run --format json`` and of a sweep's columns (SI units).
"""

from __future__ import annotations

import numpy as np

from . import params as P
from .dynamics import EV_DECELERATION, EV_RAIL_END, EV_STROKE_END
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
from .pneumatics import internal_energy
from .transmission import piston_position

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
)

# SI unit of every numeric summary quantity ("" = pure number)
SUMMARY_UNITS = {
    "launch_velocity": "m/s", "separation_time": "s", "separation_position": "m",
    "breakaway_time": "s", "wheel_lift_time": "s", "peak_acceleration_g": "",
    "peak_pull_force": "N", "max_friction_force": "N", "tank_pressure_final": "Pa",
    "cylinder_pressure_final": "Pa", "air_mass_used": "kg", "energy_audit_residual": "",
    "peak_acceleration": "m/s^2", "peak_cylinder_pressure": "Pa",
    "tank_pressure_final_gauge": "Pa", "cylinder_pressure_final_gauge": "Pa",
    "payload_kinetic_energy": "J",
}

ENERGY_FINAL_KEYS = (
    "tank_gas", "cylinder_gas", "payload_kinetic", "shuttle_kinetic", "potential",
    "rail_friction", "atmosphere", "transmission_loss", "inlet_jet_work",
)


def energy_stores(p, y0, y1):
    """Initial and final energy stores of model.md section 8 [J], as two
    dicts of arrays (or floats)."""
    k, M, m_pay = p[..., P.K], p[..., P.MASS], p[..., P.M_PAYLOAD]
    x1, v1 = y1[..., P.S_X], y1[..., P.S_V]
    V_c1 = p[..., P.V_0] + p[..., P.A_P] * piston_position(x1, p[..., P.RATIO], p[..., P.COS_BETA])
    initial = {
        "tank_gas": internal_energy(y0[..., P.S_PT], p[..., P.V_T], k),
        "cylinder_gas": internal_energy(y0[..., P.S_PC], p[..., P.V_0], k),
    }
    final = {
        "tank_gas": internal_energy(y1[..., P.S_PT], p[..., P.V_T], k),
        "cylinder_gas": internal_energy(y1[..., P.S_PC], V_c1, k),
        "payload_kinetic": 0.5 * m_pay * v1**2,
        "shuttle_kinetic": 0.5 * (M - m_pay) * v1**2,
        "potential": M * p[..., P.G] * x1 * p[..., P.SIN_THETA],
        "rail_friction": y1[..., P.S_WF],
        "atmosphere": y1[..., P.S_WA],
        "transmission_loss": y1[..., P.S_WL],
        "inlet_jet_work": 0.0 - y1[..., P.S_WJ],  # a source: enters E with a minus sign
    }
    return initial, final


def summary_columns(p, y0, y1, acc):
    """Summary quantities (SI) from parameters p, initial and final states
    and the accumulators of :func:`uavlaunch.integrators.integrate`.

    Works on one launch (1-D) or a batch (2-D, one row each). Quantities that
    do not exist for a run (no separation, no wheel lift) are NaN; the
    separation reason is '' then.
    """
    g = p[..., P.G]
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
    E_init = initial["tank_gas"] + initial["cylinder_gas"]
    for key in ENERGY_FINAL_KEYS:
        cols["energy_" + key] = final[key] / E_init
    return cols, initial, final
