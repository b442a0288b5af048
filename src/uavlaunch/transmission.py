"""Cable, pulley and tackle between piston and shuttle (model.md section 5).

Rigid massless cable, tackle ratio n (shuttle travel = n x piston travel),
efficiency eta, constant cable angle beta below the rail (its cosine is
passed, precomputed). Kinematics and forces are consistent, so the
transmission conserves energy up to eta:
v_p = v cos(beta) / n,  T = eta F_p / n.
"""

import math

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


@njit(cache=True)
def cable_geometry(x, cos_beta0, sin_beta0, geometric, D, H, L0):
    """Cable direction and pay-out at shuttle travel x (model.md sections 5
    and 11.5): returns (cos beta, sin beta, d cos(beta)/dx [1/m], s [m]) where
    s is the cable length the shuttle has drawn (piston travel x ratio for a
    rigid cable).

    Constant angle (the paper): s = x cos(beta). From the pulley position
    (``geometric``: pulley D ahead along the rail and H below the pull
    point's path at x = 0): the free length is L = sqrt((D - x)^2 + H^2),
    s = L0 - L, cos(beta) = (D - x)/L, sin(beta) = H/L, and
    d cos(beta)/dx = -H^2/L^3; ds/dx = cos(beta) in both cases, so the
    kinematics stay consistent with the tension's direction.
    """
    if not geometric:
        return cos_beta0, sin_beta0, 0.0, x * cos_beta0
    d = D - x
    L = math.sqrt(d * d + H * H)
    return d / L, H / L, -H * H / (L * L * L), L0 - L


@njit(cache=True)
def travel_at_payout(s, cos_beta0, geometric, D, H, L0):
    """Shuttle travel x at which the shuttle has drawn cable length s [m]
    (inverse of :func:`cable_geometry`'s s; NaN if the cable cannot give it)."""
    if not geometric:
        return s / cos_beta0
    L = L0 - s
    if L < H:
        return math.nan
    return D - math.sqrt(L * L - H * H)
