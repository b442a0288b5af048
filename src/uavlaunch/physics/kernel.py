"""How the functions of the hot path are compiled (docs/engine.md, "No
reference counting on the hot path").

numba counts the references to every array a compiled function holds: a
call into its runtime to increment the count and one to decrement it, for
each array argument of a function that calls another one, and for each row
view such as ``K[s]``. On the paper model's :func:`~uavlaunch.physics.dynamics.evaluate`
that bookkeeping was half the time of the call (104 -> 52 ns measured).
The functions of the hot path neither allocate nor return nor keep an
array, so nothing needs counting there: :data:`kernel` compiles them
without numba's runtime (its ``_nrt=False`` option). A function decorated
with it that allocates an array fails to compile, loudly; one that
returned an array (or a view) would hand its caller an uncounted
reference, so the rule is tested on the cold compile, where every
signature is typed (tests/test_numba_cache.py): no ``kernel`` function
returns an array. tests/test_kernel.py checks that the hot path is
compiled so and that numba's memory stays balanced.
"""

from numba import njit
from numba.core.cpu import CPUTargetOptions

WITHOUT_COUNTING = hasattr(CPUTargetOptions, "_nrt")
"""Whether this numba has the option (a private one, present in every
release the project supports); without it the hot path still runs, with
the counting and at about half the speed (tests/test_kernel.py fails)."""

OPTIONS = {"cache": True, "error_model": "numpy", **({"_nrt": False} if WITHOUT_COUNTING else {})}
"""numba options of a hot-path function (error_model "numpy": a division
by zero gives inf or nan, as numpy does, instead of raising)."""

kernel = njit(**OPTIONS)
"""Decorator: compile a hot-path function without reference counting."""
