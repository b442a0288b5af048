"""The accuracy contract: ``solver.accuracy`` -> (rtol, atol) (model.md
section 7, docs/engine.md).

An accuracy is an answer-level promise: the launch velocity and the
separation time are within that relative error of a tight reference
(Rodas4 at rtol 1e-12), as the maximum over the fixed random design set of
benchmarks/design_set.py (1,500 designs, both valve laws with small and
large valves, all three separation causes). The tolerances come from the measured table below
(benchmarks/accuracy.py prints it): the largest rtol whose measured maximum
error is at most half the target (a factor 2 of margin for designs outside
the set). atol = rtol x ATOL_RATIO, on states scaled by their nominal
sizes: with atol = rtol the error control of a weak launch (0.4 m/s
against a velocity scale of 50 m/s) was absolute, and its relative error
100 x rtol; a hundredth of rtol makes it relative down to 1 % of the scale.
"""

# named accuracies: target relative error of launch velocity and separation time
ACCURACY_LEVELS = {"default": 1e-6, "tight": 1e-8}
SAFETY = 2.0  # the chosen rtol's measured max error is <= target / SAFETY
FINEST = 3e-9  # the finest numeric accuracy accepted (the tables' reach)
ATOL_RATIO = 1e-2  # atol / rtol of every accuracy level

# (rtol, measured max relative error over the design set, launch velocity
# and separation time together), by method, atol = rtol x ATOL_RATIO:
# benchmarks/accuracy.py, 1,500 designs (the worst are the small ISO 6358
# valves' weak launches: the 500 large ones added this round changed no
# entry). Only tolerances at which every
# design kept the reference's outcome (status) are listed (at 1e-7 and 2e-7 a
# weak design near the stall limit changes outcome with DOPRI5). The
# error is 10-40 x rtol: rtol bounds the local error of one step, the
# answer carries the global error of a whole launch.
MEASURED = {
    "auto": (
        (1e-11, 2.41e-10), (1e-10, 2.4e-09), (1e-09, 2.47e-08), (3e-09, 7.44e-08),
        (1e-08, 2.52e-07), (2e-08, 5.27e-07), (3e-08, 7.72e-07), (5e-08, 1.34e-06),
        (3e-07, 7.81e-06), (1e-06, 2.91e-05),
    ),
    "rodas4": (
        (1e-11, 1.1e-10), (1e-10, 1.24e-09), (1e-09, 1.23e-08), (3e-09, 3.61e-08),
        (1e-08, 1.16e-07), (2e-08, 2.28e-07), (3e-08, 3.36e-07), (5e-08, 5.47e-07),
        (1e-07, 1.05e-06), (2e-07, 2e-06), (3e-07, 2.91e-06), (1e-06, 8.67e-06),
    ),
    "dopri5": (
        (1e-11, 2.41e-10), (1e-10, 2.4e-09), (1e-09, 2.47e-08), (3e-09, 7.44e-08),
        (1e-08, 2.52e-07), (2e-08, 5.27e-07), (3e-08, 7.72e-07), (5e-08, 1.34e-06),
        (3e-07, 7.81e-06), (1e-06, 2.91e-05),
    ),
}


# The fast pass (engine/fast_pass.py): (rtol, measured max relative error
# over the designs whose fast-pass answer stands: separated at the end of
# the stroke or rail, clear of a separation by deceleration), by method,
# atol = rtol x ATOL_RATIO; benchmarks/accuracy.py, the same 1,500 designs
# (950 of them stand at every rtol listed). Every listed rtol kept the
# reference's separation cause on those designs; the error is 0.3-0.8 x rtol.
MEASURED_FAST = {
    "auto": (
        (1e-09, 7.59e-10), (3e-09, 2.07e-09), (1e-08, 6.27e-09), (3e-08, 1.56e-08),
        (1e-07, 4.32e-08), (3e-07, 1.13e-07), (1e-06, 3e-07), (2e-06, 6.86e-07),
        (3e-06, 1.21e-06),
    ),
    "rodas4": (
        (1e-09, 2.11e-10), (3e-09, 6.37e-10), (1e-08, 2.72e-09), (3e-08, 9.9e-09),
        (1e-07, 3.22e-08), (3e-07, 9.18e-08), (1e-06, 2.83e-07), (2e-06, 5.72e-07),
        (3e-06, 8.32e-07),
    ),
    "dopri5": (
        (1e-09, 7.59e-10), (3e-09, 2.07e-09), (1e-08, 6.27e-09), (3e-08, 1.56e-08),
        (1e-07, 4.32e-08), (3e-07, 1.13e-07), (1e-06, 3e-07), (2e-06, 6.86e-07),
        (3e-06, 1.21e-06),
    ),
}


def target_error(accuracy: str | float) -> float:
    """The promised maximum relative error of a named or numeric accuracy."""
    return ACCURACY_LEVELS[accuracy] if isinstance(accuracy, str) else float(accuracy)


def tolerances(method: str, accuracy: str | float) -> tuple[float, float]:
    """(rtol, atol) that meet ``accuracy`` with ``method`` ("auto",
    "adaptive", "rodas4" or "dopri5"; rk4 has no tolerances and gets the
    default's)."""
    table = MEASURED[method if method in MEASURED else "auto"]
    target = target_error(accuracy)
    fitting = [rtol for rtol, worst in table if worst * SAFETY <= target]
    rtol = max(fitting) if fitting else min(rtol for rtol, _ in table)
    return rtol, float(f"{rtol * ATOL_RATIO:.12g}")


def fast_tolerances(method: str, accuracy: str | float) -> tuple[float, float] | None:
    """(rtol, atol) of the fast pass of ``accuracy`` with ``method``, or None
    when no measured rtol looser than the accuracy's own meets it."""
    table = MEASURED_FAST.get(method if method in MEASURED_FAST else "auto", ())
    target = target_error(accuracy)
    fitting = [rtol for rtol, worst in table if worst * SAFETY <= target]
    if not fitting or max(fitting) <= tolerances(method, accuracy)[0]:
        return None
    rtol = max(fitting)
    return rtol, float(f"{rtol * ATOL_RATIO:.12g}")
