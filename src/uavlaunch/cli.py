"""The ``uavlaunch`` command line: run a launcher file, write a starter file,
print the configuration schema.

Exit codes: 0 success; 1 unexpected failure (for example an output file that
cannot be written); 2 invalid input (bad configuration or ``--set``, missing
file, bad option); 3 the simulation failed. Errors go to stderr as one
``error: ...`` message, never as a Python traceback.
"""

from __future__ import annotations

import enum
import json
import math
import sys
from collections.abc import Iterator, Mapping
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.text import Text

from . import __version__
from .config import (
    ConfigError,
    _read_file,
    apply_overrides,
    example_toml,
    json_schema,
    launcher_from_dict,
)

__all__ = ["EXIT_FAILURE", "EXIT_INVALID", "EXIT_SIMULATION", "SUMMARY_KEYS", "app", "main"]

EXIT_FAILURE = 1
EXIT_INVALID = 2
EXIT_SIMULATION = 3

SUMMARY_KEYS = (
    "launch_velocity",
    "separation_time",
    "separation_position",
    "separation_reason",
    "breakaway_time",
    "wheel_lift_time",
    "peak_acceleration_g",
    "peak_pull_force",
    "max_friction_force",
    "tank_pressure_final",
    "cylinder_pressure_final",
    "air_mass_used",
    "energy_audit_residual",
    "energy",
)
"""The keys that open the ``run --format json`` object, in this order."""

OUTPUT_SUFFIXES = (".csv", ".parquet", ".pq", ".json")


class OutputFormat(enum.StrEnum):
    text = "text"
    json = "json"


app = typer.Typer(
    name="uavlaunch",
    help="Simulate pneumatic UAV launchers (tank, valve, cylinder, cable, shuttle on a rail).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


# --------------------------------------------------------------------------
# console output


def _console(err: bool = False) -> Console:
    # made per call so it writes to the current sys.stdout / sys.stderr
    return Console(stderr=err, soft_wrap=True, highlight=False)


def _say(text: str | Text, *, err: bool = False) -> None:
    _console(err).print(text, markup=False)


def _fail(code: int, message: str) -> typer.Exit:
    """Print ``error: message`` on stderr and return the exit to raise."""
    _say(Text.assemble(("error: ", "bold red"), message), err=True)
    return typer.Exit(code)


@contextmanager
def _reported_errors(source: str) -> Iterator[None]:
    """Turn every exception into a one-message error and an exit code."""
    from .simulation import SimulationError

    try:
        yield
    except (typer.Exit, typer.Abort, typer.TyperException):
        raise
    except ConfigError as exc:
        raise _fail(EXIT_INVALID, f"invalid configuration {source}:\n{exc}") from None
    except SimulationError as exc:
        raise _fail(EXIT_SIMULATION, f"simulation failed: {exc}") from None
    except KeyboardInterrupt:
        raise _fail(130, "interrupted") from None
    except Exception as exc:
        raise _fail(EXIT_FAILURE, f"unexpected {type(exc).__name__}: {exc}") from None


def _jsonable(value: Any) -> Any:
    """Plain JSON types: numpy scalars as Python numbers, NaN and inf as None."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if hasattr(value, "item") and not isinstance(value, int | float):  # numpy scalar
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return value


def summary_json(result: Any) -> dict[str, Any]:
    """The JSON object printed by ``run --format json``: :data:`SUMMARY_KEYS`
    first, then the other summary keys, then ``uavlaunch_version``."""
    summary = result.summary.to_dict()
    ordered = {key: summary.get(key) for key in SUMMARY_KEYS}
    ordered.update((k, v) for k, v in summary.items() if k not in ordered)
    ordered["uavlaunch_version"] = getattr(result, "version", __version__)
    return _jsonable(ordered)


# --------------------------------------------------------------------------
# commands


def _version_callback(value: bool) -> None:
    if value:
        _say(f"uavlaunch {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            callback=_version_callback,
            is_eager=True,
            help="Show the version and exit.",
        ),
    ] = False,
) -> None:
    """Simulate pneumatic UAV launchers (tank, valve, cylinder, cable, shuttle on a rail)."""


@app.command()
def run(
    config: Annotated[
        Path,
        typer.Argument(
            metavar="CONFIG", help="Launcher file (.toml, .yaml or .yml).", show_default=False
        ),
    ],
    sets: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            metavar="SECTION.KEY=VALUE",
            help="Override one setting, e.g. --set tank.pressure_gauge='8 bar' (repeatable).",
            show_default=False,
        ),
    ] = None,
    output_format: Annotated[
        OutputFormat,
        typer.Option("--format", "-f", help="text: readable summary; json: one JSON object."),
    ] = OutputFormat.text,
    plot: Annotated[
        Path | None,
        typer.Option(
            "--plot", metavar="DIR", help="Write the standard figures as PNG into DIR.",
            show_default=False,
        ),
    ] = None,
    out: Annotated[
        list[Path] | None,
        typer.Option(
            "--out",
            "-o",
            metavar="FILE",
            help="Save the full result; format by extension: .csv, .parquet or .json "
            "(repeatable).",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Simulate one launch from CONFIG and print its summary."""
    as_json = output_format is OutputFormat.json
    outputs = list(out or [])
    for path in outputs:
        if path.suffix.lower() not in OUTPUT_SUFFIXES:
            raise _fail(
                EXIT_INVALID,
                f"--out {path}: unknown output format {path.suffix!r} "
                f"(use {', '.join(OUTPUT_SUFFIXES)})",
            )
    if plot is not None and plot.exists() and not plot.is_dir():
        raise _fail(EXIT_INVALID, f"--plot {plot}: exists and is not a directory")

    with _reported_errors(str(config)):
        data = _read_file(config)
        if not isinstance(data, Mapping):
            launcher_from_dict(data)  # raises the ConfigError that names the problem
        if sets:
            data = apply_overrides(data, sets)
        launcher = launcher_from_dict(data)

        from .simulation import simulate

        err = _console(err=True)
        busy = err.status("simulating (the first run compiles, a few seconds)")
        with busy if err.is_terminal else nullcontext():
            result = simulate(launcher)

    written: list[Path] = []
    with _reported_errors(str(config)):
        for path in outputs:
            if path.parent != Path():
                path.parent.mkdir(parents=True, exist_ok=True)
            written.append(Path(result.save(path)))
        if plot is not None:
            written.extend(_save_plots(result, plot))

    if as_json:
        sys.stdout.write(json.dumps(summary_json(result), indent=2, allow_nan=False) + "\n")
        sys.stdout.flush()
    else:
        _say(result.info())
    for path in written:
        _say(f"wrote {path}", err=as_json)


def _save_plots(result: Any, directory: Path) -> list[Path]:
    try:
        import matplotlib

        matplotlib.use("Agg")  # files only: no display needed
        from . import plots
    except ImportError as exc:
        raise _fail(EXIT_FAILURE, f"--plot: plotting is not available ({exc})") from None
    directory.mkdir(parents=True, exist_ok=True)
    return [Path(p) for p in plots.save_figures(result, directory)]


@app.command()
def init(
    path: Annotated[
        Path,
        typer.Argument(
            metavar="PATH", help="Where to write the example launcher (.toml).", show_default=False
        ),
    ],
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing file.")] = False,
) -> None:
    """Write a commented example launcher file to PATH, to edit and run."""
    if path.suffix.lower() != ".toml":
        raise _fail(EXIT_INVALID, f"{path}: the example is TOML, give a path ending in .toml")
    if path.is_dir():
        raise _fail(EXIT_INVALID, f"{path} is a directory")
    if path.exists() and not force:
        raise _fail(EXIT_INVALID, f"{path} already exists (use --force to overwrite it)")
    with _reported_errors(str(path)):
        try:
            path.write_text(example_toml(), encoding="utf-8")
        except OSError as exc:
            raise _fail(EXIT_FAILURE, f"cannot write {path}: {exc.strerror}") from None
    _say(f"wrote {path}")


@app.command()
def schema() -> None:
    """Print the JSON Schema of a launcher file."""
    with _reported_errors("schema"):
        text = json.dumps(json_schema(), indent=2)
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def main() -> None:
    """Console-script entry point (``uavlaunch``, ``python -m uavlaunch``)."""
    try:
        app(prog_name="uavlaunch")
    except Exception as exc:  # a last resort: never show a traceback
        _say(Text.assemble(("error: ", "bold red"), f"unexpected {type(exc).__name__}: {exc}"),
             err=True)
        sys.exit(EXIT_FAILURE)
