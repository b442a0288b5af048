"""uavlaunch: a simulator for pneumatic UAV launchers.

>>> from uavlaunch import load_config, simulate
>>> result = simulate(load_config("examples/pl40_class.toml"))
>>> result.summary.launch_velocity  # m/s

The package is layered (docs/architecture.md): ``config`` < ``physics`` <
``engine`` < ``results`` < ``simulation`` < ``studies`` < ``cli``; each
layer imports only the layers before it.
"""

__version__ = "0.1.0"

from typing import TYPE_CHECKING  # noqa: E402

from . import startup  # noqa: E402, F401  (numba cache location, before numba compiles)

if TYPE_CHECKING:  # for type checkers and the API docs; at run time: __getattr__
    from .config import ConfigError, Launcher, load_config
    from .results.saved import load_result
    from .simulation import SimulationError, simulate

__all__ = ["ConfigError", "Launcher", "SimulationError", "load_config", "load_result",
           "simulate", "__version__"]

# The public names are imported on first use (PEP 562), so that a command
# that needs only the configuration (or neither pandas nor the compiled core)
# does not pay for them at start-up.
_LAZY = {
    "ConfigError": "config", "Launcher": "config", "load_config": "config",
    "load_result": "results.saved",
    "SimulationError": "simulation", "simulate": "simulation",
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'uavlaunch' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
