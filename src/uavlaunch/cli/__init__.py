"""Layer 7, the command line: one module per command group and one module
of shared helpers (``common``) that the commands import.

The console script is ``uavlaunch = uavlaunch.__main__:main``.
"""

from .main import main

__all__ = ["app", "main"]


def __getattr__(name: str):
    if name == "app":  # the whole app, its commands registered on first use
        import importlib

        return importlib.import_module(".main", __name__).app
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
