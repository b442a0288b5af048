"""Piston seal friction (model.md section 11.4): Coulomb + viscous, with an
optional Stribeck peak at low speed,

    F(v) = F_C + (F_S - F_C) exp(-(v/v_S)^2) + c v      for v > 0,

F_S the breakaway force, F_C the Coulomb force, v_S the Stribeck velocity,
c the viscous coefficient. With a rigid cable the piston moves only forward
while the shuttle slides, and at rest the seal holds up to F_S (it adds to
the shuttle's breakaway threshold). With an elastic cable the piston is its
own body and the sign function is regularised, tanh(v/v_reg), so the piston
can start and stop smoothly.
"""

import math

from .kernel import kernel


@kernel
def seal_force_magnitude(v, F_C, F_S, v_S, c):
    """|F| of the Stribeck curve at speed |v| [N] (c |v| included)."""
    va = abs(v)
    peak = (F_S - F_C) * math.exp(-((va / v_S) ** 2)) if v_S > 0.0 else 0.0
    return F_C + peak + c * va


@kernel
def seal_force(v, F_C, F_S, v_S, c, v_reg):
    """Seal friction force opposing a piston speed v [N]: the Stribeck curve
    with sign tanh(v/v_reg) (v_reg <= 0: the exact sign)."""
    mag = seal_force_magnitude(v, F_C, F_S, v_S, c)
    if v_reg > 0.0:
        return math.tanh(v / v_reg) * mag
    if v > 0.0:
        return mag
    if v < 0.0:
        return -mag
    return 0.0
