"""Shuttle on the rail: wheel contacts, friction and acceleration
(model.md section 6).

Rail frame: x along the rail toward launch, y normal to it; origin at the
centre of wheel A (rear); station B (front) at x = x_B. A station bears on
the lower rail (contact point y = -r, normal +y) or on the upper rail
(y = +r, normal -y). The contact *mode* is a 2-bit number:
bit 0 set = station A on the upper rail, bit 1 set = station B on the upper
rail. Mode 0 is "all wheels on the lower rail", mode 2 is the paper's "front
wheels lifted".
"""

import math

from numba import njit

from .kernel import kernel

MODE_NAMES = ("A lower, B lower", "A upper, B lower", "A lower, B upper", "A upper, B upper")


@njit(cache=True, inline="always", error_model="numpy")
def station_side(mode, station):
    """Normal direction n_i of station 0 (A) or 1 (B): +1 lower rail, -1 upper.
    Inlined where it is called (with the constants 0 and 1, each of which
    would otherwise compile a function of its own)."""
    return -1.0 if (mode >> station) & 1 else 1.0


@kernel
def _det3(a11, a12, a13, a21, a22, a23, a31, a32, a33):
    return a11 * (a22 * a33 - a23 * a32) - a12 * (a21 * a33 - a23 * a31) + a13 * (
        a21 * a32 - a22 * a31
    )


@kernel
def solve_contact(mode, mu, gravity_only, M, x_cg, y_cg, x_B, r, T, beta, x_F, y_F, g, theta):
    """:func:`solve_contact_ext` for a given cable tension T, cable angle beta
    and rail angle theta [rad], with no transmission inertia or aerodynamic
    forces (the paper model)."""
    return solve_contact_ext(
        mode, mu, gravity_only, M, x_cg, y_cg, x_B, r, T, 0.0, math.cos(beta), math.sin(beta),
        x_F, y_F, g, math.cos(theta), math.sin(theta), 0.0, 0.0, 0.0,
    )


@njit(cache=True, inline="always", error_model="numpy")
def solve_contact_ext(mode, mu, gravity_only, M, x_cg, y_cg, x_B, r, T0, m_t, cb, sb, x_F, y_F,
                      g, ct, st, fx, fy, mz):
    """Acceleration and normal forces of the shuttle in one contact mode
    (cb, sb, ct, st: cosine and sine of the cable angle beta and the rail
    angle theta). Inlined where it is called (into the model function
    through dynamics.contact_at), so its callers pass its arguments
    written out, never as ``*args`` (dynamics._solve_contact_with).

    Solves the 3 x 3 system of model.md section 6 for (a, N_A, N_B):
        x-force:  M a + mu (N_A + N_B)         = T cos(beta) - M g sin(theta) + fx
        y-force:  n_A N_A + n_B N_B            = T sin(beta) + M g cos(theta) - fy
        moment:   M y_cg a + sum (x_i n_i + mu y_i) N_i
                      = x_F T sin(beta) + y_F T cos(beta) + M g (x_cg cos(theta) - y_cg sin(theta))
                        + mz
    with friction mu N_i opposing forward motion at each contact. The cable
    tension is T = T0 - m_t a: m_t is the inertia of piston, pulley and cable
    reflected through the transmission (model.md section 11.5; 0 in the paper
    model), so its a-terms move to the left-hand side. fx, fy, mz are the
    payload's thrust - drag, lift and their moment (section 11.6). With
    ``gravity_only`` the friction is mu M g cos(theta) instead (the model of
    earlier studies), acting at the lower rail's height; the normal forces
    then follow from the y-force and moment balances.

    Returns (a [m/s^2], N_A [N], N_B [N], F_A [N], F_B [N]) where F_i is the
    friction force at station i.
    """
    n1 = station_side(mode, 0)
    n2 = station_side(mode, 1)
    y1 = -r * n1  # contact point height: -r on the lower rail, +r on the upper
    y2 = -r * n2
    arm = x_F * sb + y_F * cb  # moment arm of a unit cable tension
    bx = T0 * cb - M * g * st + fx
    by = T0 * sb + M * g * ct - fy
    bm = arm * T0 + M * g * (x_cg * ct - y_cg * st) + mz
    # coefficients of a in the three rows
    ax_ = M + m_t * cb
    ay_ = m_t * sb
    am_ = M * y_cg + m_t * arm
    if gravity_only:
        F = mu * M * g * ct
        a = (bx - F) / ax_
        # station A sits at x = 0, so the moment balance gives N_B directly
        N2 = (bm - am_ * a + r * F) / (x_B * n2)
        N1 = (by - ay_ * a - n2 * N2) / n1
        total = N1 + N2
        if total > 0.0:
            return a, N1, N2, F * N1 / total, F * N2 / total
        return a, N1, N2, 0.5 * F, 0.5 * F
    c1 = mu * y1
    c2 = x_B * n2 + mu * y2
    D = _det3(ax_, mu, mu, ay_, n1, n2, am_, c1, c2)
    if abs(D) <= 1e-9 * M * x_B:
        # friction wedge (e.g. 2 mu y_cg = x_B with station A on the upper
        # rail): the mode has no unique solution; report it as invalid
        return math.nan, math.nan, math.nan, math.nan, math.nan
    a = _det3(bx, mu, mu, by, n1, n2, bm, c1, c2) / D
    N1 = _det3(ax_, bx, mu, ay_, by, n2, am_, bm, c2) / D
    N2 = _det3(ax_, mu, bx, ay_, n1, by, am_, c1, bm) / D
    return a, N1, N2, mu * N1, mu * N2


@kernel
def force_scale(M, g, T):
    """Force scale used for the tolerance of the N >= 0 test [N]."""
    return M * g + abs(T) + 1.0


@kernel
def mode_is_valid_ext(mode, mu, gravity_only, M, x_cg, y_cg, x_B, r, T0, m_t, cb, sb, x_F, y_F,
                      g, ct, st, fx, fy, mz):
    """True when every normal force of ``mode`` is non-negative (to round-off)."""
    _, N1, N2, _, _ = solve_contact_ext(
        mode, mu, gravity_only, M, x_cg, y_cg, x_B, r, T0, m_t, cb, sb, x_F, y_F, g, ct, st,
        fx, fy, mz,
    )
    tol = 1e-9 * (force_scale(M, g, T0) + abs(fx) + abs(fy))
    return N1 >= -tol and N2 >= -tol


@kernel
def select_mode_ext(current, mu, gravity_only, M, x_cg, y_cg, x_B, r, T0, m_t, cb, sb, x_F, y_F,
                    g, ct, st, fx, fy, mz):
    """The contact mode whose normal forces are all non-negative, keeping the
    current one while it stays valid (no chatter). Returns -1 if none holds
    (the shuttle would leave the rail)."""
    args = (mu, gravity_only, M, x_cg, y_cg, x_B, r, T0, m_t, cb, sb, x_F, y_F, g, ct, st,
            fx, fy, mz)
    if current >= 0 and mode_is_valid_ext(current, *args):
        return current
    for mode in range(4):
        if mode != current and mode_is_valid_ext(mode, *args):
            return mode
    return -1


@kernel
def select_mode(current, mu, gravity_only, M, x_cg, y_cg, x_B, r, T, beta, x_F, y_F, g, theta):
    """:func:`select_mode_ext` for a given cable tension T, cable angle beta
    and rail angle theta [rad] (the paper model)."""
    return select_mode_ext(
        current, mu, gravity_only, M, x_cg, y_cg, x_B, r, T, 0.0, math.cos(beta), math.sin(beta),
        x_F, y_F, g, math.cos(theta), math.sin(theta), 0.0, 0.0, 0.0,
    )
