"""The command line's entry point: ``uavlaunch`` (the console script) and
``python -m uavlaunch`` (see :mod:`uavlaunch.cli`)."""

import os


def main() -> None:
    """Run the command line in this process.

    The process is the command line's own, so it loads no pydantic plugins:
    their entry-point scan over every installed distribution costs 15-40 ms
    of CPU at each start (docs/engine.md, "Start-up: the numba cache");
    ``PYDANTIC_DISABLE_PLUGINS`` set by the user (even to an empty string)
    is kept as it is."""
    os.environ.setdefault("PYDANTIC_DISABLE_PLUGINS", "__all__")
    from .cli.main import main as run_command_line

    run_command_line()


if __name__ == "__main__":
    main()
