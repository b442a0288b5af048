"""The hot path is compiled without numba's reference counting
(physics/kernel.py; docs/engine.md, "No reference counting on the hot
path"). That is only sound for functions that neither allocate nor hand an
array back. These tests check that the hot path is compiled so, and that
the memory numba's runtime tracks stays balanced over many launches; the
rule itself (no such function returns an array) is checked on the cold
compile of tests/test_numba_cache.py, where every signature is typed."""

import importlib
import pkgutil

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher
from numba.core.runtime import _nrt_python, rtsys

import uavlaunch.engine
import uavlaunch.physics
from uavlaunch.engine import rosenbrock, runge_kutta
from uavlaunch.engine.error_control import error_norm
from uavlaunch.engine.integrators import (
    METHOD_AUTO,
    METHOD_DOPRI5,
    METHOD_RK4,
    METHOD_RODAS4,
    ST_SEPARATED,
    integrate,
)
from uavlaunch.physics import dynamics
from uavlaunch.physics.packing import pack
from uavlaunch.physics.variant import variant_of


def kernel_functions():
    """Every dispatcher of physics/ and engine/ compiled without reference
    counting, by name."""
    found = {}
    for package in (uavlaunch.physics, uavlaunch.engine):
        for info in pkgutil.iter_modules(package.__path__):
            module = importlib.import_module(f"{package.__name__}.{info.name}")
            for name, obj in vars(module).items():
                if isinstance(obj, CPUDispatcher) and obj.targetoptions.get("_nrt") is False:
                    found[f"{obj.py_func.__module__}.{name}"] = obj
    return found


def launch_once(p, method, rtol=1e-6, record=True):
    paper = variant_of(p)
    h0 = 1e-4 if method == METHOD_RK4 else 1e-6
    return integrate(p, method, rtol, rtol * 1e-2, h0, 2.0, 200_000, False, record, np.inf,
                     paper)


@pytest.fixture(scope="module")
def launches(pl40):
    """One launch of each method on the paper model and on the general
    variant (rod side and aerodynamics on), so that every kernel function
    has compiled."""
    paper = pack(pl40)
    general = pack(pl40.replace_many({"model.rod_side.enabled": True,
                                      "model.aero.enabled": True}))
    assert variant_of(paper) is not variant_of(general)
    out = {}
    for label, p in (("paper", paper), ("general", general)):
        for method in (METHOD_RK4, METHOD_DOPRI5, METHOD_RODAS4, METHOD_AUTO):
            res = launch_once(p, method)
            assert res[8] == ST_SEPARATED, (label, method, res[8])
            out[label, method] = (p, res)
    return out


def test_the_hot_path_is_compiled_without_reference_counting():
    # dropping the option from any of these doubles the cost of a launch
    names = kernel_functions()
    for fn in (dynamics.evaluate, dynamics.event_functions, runge_kutta.dopri5_step,
               rosenbrock.rodas4_step, rosenbrock.jacobian, error_norm):
        assert f"{fn.py_func.__module__}.{fn.py_func.__name__}" in names, fn.py_func.__name__


def test_memory_stays_balanced_over_many_launches(launches):
    # what numba's runtime allocates for a launch (its work arrays, the
    # stored series) is freed when the results go: nothing leaks, and no
    # array is freed while it is still in use (a kernel function that kept
    # or returned a reference would upset the counts)
    _nrt_python.memsys_enable_stats()
    try:
        def live():
            s = rtsys.get_allocation_stats()
            return s.alloc - s.free, s.mi_alloc - s.mi_free

        before = live()
        velocities = []
        for (_label, method), (p, first) in launches.items():
            for _ in range(3):
                res = launch_once(p, method)
                velocities.append((res[1][-1].copy(), first[1][-1]))
                del res
        assert live() == before
        # and the answers did not change from one launch to the next
        for again, first in velocities:
            np.testing.assert_array_equal(again, first)
    finally:
        _nrt_python.memsys_disable_stats()
