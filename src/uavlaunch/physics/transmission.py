"""Cable, pulley and tackle between piston and shuttle (model.md sections 5
and 11.5): the cable's direction and the length the shuttle draws.

Tackle ratio n (shuttle travel = n x piston travel), efficiency eta, cable
angle beta below the rail: constant (the paper) or from the pulley position.
With a rigid cable the piston travel is the drawn length / n, so
v_p = v cos(beta) / n and the kinematics stay consistent with the tension
T = eta F_p / n (the forces, with the transmission's inertia, are in
:func:`uavlaunch.dynamics.evaluate`).
"""

import math

from .kernel import kernel


@kernel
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


@kernel
def travel_at_payout(s, cos_beta0, geometric, D, H, L0):
    """Shuttle travel x at which the shuttle has drawn cable length s [m]
    (inverse of :func:`cable_geometry`'s s; NaN if the cable cannot give it)."""
    if not geometric:
        return s / cos_beta0
    L = L0 - s
    if L < H:
        return math.nan
    return D - math.sqrt(L * L - H * H)
