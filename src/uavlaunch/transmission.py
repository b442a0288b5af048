"""Cable, pulley and tackle between piston and shuttle (model.md section 5).

Rigid massless cable, tackle ratio n (shuttle travel = n x piston travel),
efficiency eta, constant cable angle beta below the rail (its cosine is
passed, precomputed). Kinematics and forces are consistent, so the
transmission conserves energy up to eta:
v_p = v cos(beta) / n,  T = eta F_p / n.
"""

from numba import njit


@njit(cache=True)
def piston_position(x, n, cos_beta):
    """Piston travel x_p = x cos(beta) / n [m] for shuttle travel x [m]."""
    return x * cos_beta / n


@njit(cache=True)
def piston_speed(v, n, cos_beta):
    """Piston speed v_p = v cos(beta) / n [m/s]."""
    return v * cos_beta / n


@njit(cache=True)
def cable_tension(F_p, n, eta):
    """Cable tension at the shuttle T = eta F_p / n [N] from piston force F_p [N]."""
    return eta * F_p / n


@njit(cache=True)
def shuttle_travel_at_stroke_end(stroke, n, cos_beta):
    """Shuttle travel when the piston reaches its stroke [m]."""
    return stroke * n / cos_beta
