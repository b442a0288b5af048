"""The integration methods by config name, the stage names, and the energy
audit's acceptance limit (model.md section 8)."""

from __future__ import annotations

from .integrators import METHOD_AUTO, METHOD_DOPRI5, METHOD_RK4, METHOD_RODAS4

STAGE_NAMES = ("held", "sliding", "separated")
METHODS = {"auto": METHOD_AUTO, "adaptive": METHOD_AUTO, "rodas4": METHOD_RODAS4,
           "dopri5": METHOD_DOPRI5, "rk4": METHOD_RK4}


def audit_limit(solver) -> float:
    """Largest accepted |E(end) - E(0)| / E(0): solver.max_energy_residual
    for every method. A loose rtol does not relax it (a run at rtol 1e-2 whose
    audit reads 2e-4 fails): whoever wants a coarser audit says so with
    solver.max_energy_residual."""
    return solver.max_energy_residual
