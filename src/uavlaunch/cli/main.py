"""The ``uavlaunch`` command line: the app, ``run`` a launcher file (or a
ground test), write a starter file, print the configuration schema; the
other commands register from their own modules (``_register_commands``).

Exit codes: 0 success; 1 unexpected failure; 2 invalid input (bad
configuration or ``--set``, missing file, bad option, an output path that
cannot be written); 3 the simulation failed. Errors go to stderr as one
``error: ...`` message, never as a Python traceback.
"""

from __future__ import annotations

import json
import sys
from contextlib import nullcontext
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.text import Text

from .. import __version__
from ..config import (
    json_schema,
    load_config,
)
from ..engine.summary import SUMMARY_KEYS as _SUMMARY_NUMBERS
from ..results.figures import DEFAULT_DPI
from ..results.outputs import jsonable
from .common import (
    EXIT_FAILURE,
    EXIT_INVALID,
    EXIT_SIMULATION,
    OUTPUT_SUFFIXES,
    Dpi,
    Format,
    ImageFormat,
    OutputFormat,
    check_output,
    console,
    fail,
    interrupted,
    is_interrupt,
    plot_format_option,
    reported_errors,
    say,
    show_warnings,
)
from .report import ReportFile, check_report_path, write_html_report

__all__ = ["EXIT_FAILURE", "EXIT_INVALID", "EXIT_SIMULATION", "SUMMARY_KEYS", "app", "main"]  # noqa: F822 (app: __getattr__)

SUMMARY_KEYS = (*_SUMMARY_NUMBERS, "energy")
"""The keys that open the ``run --format json`` object, in this order."""

_SETTINGS = dict(
    name="uavlaunch",
    help="Simulate pneumatic UAV launchers (tank, valve, cylinder, cable, shuttle on a rail).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
_app = typer.Typer(**_SETTINGS)
"""The whole command line, as :data:`app` (PEP 562 ``__getattr__`` below):
this module's commands here, the others registered from their modules on
first use of ``app`` (:func:`_register_commands`)."""


def summary_json(result: Any) -> dict[str, Any]:
    """The JSON object printed by ``run --format json``: :data:`SUMMARY_KEYS`
    first, then the other summary keys, then ``uavlaunch_version``."""
    summary = result.summary.to_dict()
    ordered = {key: summary.get(key) for key in SUMMARY_KEYS}
    ordered.update((k, v) for k, v in summary.items() if k not in ordered)
    ordered["uavlaunch_version"] = getattr(result, "version", __version__)
    return jsonable(ordered)


# --------------------------------------------------------------------------
# commands


def _version_callback(value: bool) -> None:
    if value:
        say(f"uavlaunch {__version__}")
        raise typer.Exit()


@_app.callback()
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
    show_warnings()


@_app.command()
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
    output_format: Format = OutputFormat.text,
    plot: Annotated[
        Path | None,
        typer.Option(
            "--plot", metavar="DIR", help="Write the standard figures into DIR "
            "(time_history, friction_vs_pull, energy_split).",
            show_default=False,
        ),
    ] = None,
    plot_formats: Annotated[
        list[ImageFormat] | None,
        plot_format_option("--plot"),
    ] = None,
    dpi: Dpi = DEFAULT_DPI,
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
    report_file: ReportFile = None,
    test: Annotated[
        str | None,
        typer.Option("--test", metavar="blowdown|static", show_default=False,
                     help="A ground test instead of a launch: blowdown (tank through the valve "
                     "to atmosphere) or static (shuttle locked); needs --duration."),
    ] = None,
    duration: Annotated[
        str | None,
        typer.Option("--duration", metavar="TIME", show_default=False,
                     help="Simulate this long, e.g. 0.5s (a launch stops earlier at "
                     "separation)."),
    ] = None,
    dt: Annotated[
        str | None,
        typer.Option("--dt", metavar="TIME", show_default=False,
                     help="Time series on a uniform grid of this interval, e.g. 1ms (read from "
                     "the solver's dense output; the steps are not limited)."),
    ] = None,
) -> None:
    """Simulate one launch (or a ground test) from CONFIG and print its summary.

    \b
    Example:
        uavlaunch run examples/pl40_class.toml --out launch.csv --plot figures
        uavlaunch run examples/pl40_class.toml --test static --duration 0.3s
    """
    from ..studies.ground_tests import GROUND_TESTS

    if test is not None and test not in GROUND_TESTS:
        raise fail(EXIT_INVALID, f"--test {test!r}: unknown ground test (use "
                   f"{', '.join(GROUND_TESTS)})")
    if test is not None and duration is None:
        raise fail(EXIT_INVALID, f"--test {test}: a ground test has no natural end, give "
                   "--duration, e.g. --duration 0.5s")
    t_end = _time_option("--duration", duration)
    step = _time_option("--dt", dt)
    as_json = output_format is OutputFormat.json
    check_report_path(report_file)
    outputs = list(out or [])
    for path in outputs:
        if path.suffix.lower() not in OUTPUT_SUFFIXES:
            raise fail(
                EXIT_INVALID,
                f"--out {path}: unknown output format {path.suffix!r} "
                f"(use {', '.join(OUTPUT_SUFFIXES)})",
            )
        check_output("--out", path)
    check_output("--plot", plot, directory=True)

    with reported_errors(str(config)):
        launcher = load_config(config, sets or [])

        from ..studies.ground_tests import run_ground_test

        err = console(err=True)
        with err.status("simulating") if err.is_terminal else nullcontext():
            result = run_ground_test(launcher, test, t_end, step)

    written: list[Path] = []
    with reported_errors(str(config)):
        for path in outputs:
            try:
                if path.parent != Path():
                    path.parent.mkdir(parents=True, exist_ok=True)
                written.append(Path(result.save(path)))
            except OSError as exc:
                raise fail(EXIT_INVALID, f"--out {path}: cannot write it "
                           f"({exc.strerror or exc})") from None
        if plot is not None:
            formats = [str(f) for f in plot_formats or [ImageFormat.png]]
            written.extend(_save_plots(result, plot, formats, dpi))

    if as_json:
        sys.stdout.write(json.dumps(summary_json(result), indent=2, allow_nan=False) + "\n")
        sys.stdout.flush()
    else:
        say(result.info())
    for path in written:
        say(f"wrote {path}", err=as_json)
    if report_file is not None:
        from ..results.html_report import launch_report_html

        with reported_errors(str(config)):
            write_html_report(report_file, lambda: launch_report_html(result), err=as_json)


def _time_option(option: str, text: str | None) -> float | None:
    """A time given on the command line (with its unit), in s; > 0."""
    if text is None:
        return None
    from ..config.fields import missing_unit
    from ..config.units import parse_quantity

    problem = missing_unit(text, "s", "s")
    if problem is not None:
        raise fail(EXIT_INVALID, f"{option} {text}: {problem.reason}")
    try:
        value = parse_quantity(text, "s", option)
    except ValueError as exc:
        raise fail(EXIT_INVALID, str(exc)) from None
    if not value > 0:
        raise fail(EXIT_INVALID, f"{option} {text}: must be > 0 s")
    return value


def _save_plots(result: Any, directory: Path, formats: list[str], dpi: float) -> list[Path]:
    try:
        import matplotlib

        matplotlib.use("Agg")  # files only: no display needed
        from ..results import plots
    except ImportError as exc:
        raise fail(EXIT_FAILURE, f"--plot: plotting is not available ({exc})") from None
    directory.mkdir(parents=True, exist_ok=True)
    return [Path(p) for p in plots.save_figures(result, directory, formats, dpi)]


@_app.command()
def init(
    path: Annotated[
        Path,
        typer.Argument(
            metavar="PATH", help="Where to write the example launcher (.toml).", show_default=False
        ),
    ],
    template: Annotated[
        str,
        typer.Option("--template", "-t", metavar="NAME",
                     help="Which starter: minimal, pl40-class or tackle (each commented)."),
    ] = "pl40-class",
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing file.")] = False,
) -> None:
    """Write a commented starter launcher file to PATH, to edit and run."""
    from ..config.starters import TEMPLATES, template_toml

    if template not in TEMPLATES:
        known = "; ".join(f"{k}: {v[1]}" for k, v in TEMPLATES.items())
        raise fail(EXIT_INVALID, f"--template {template!r}: unknown (known: {known})")
    if path.suffix.lower() != ".toml":
        raise fail(EXIT_INVALID, f"{path}: the example is TOML, give a path ending in .toml")
    if path.is_dir():
        raise fail(EXIT_INVALID, f"{path} is a directory")
    if path.exists() and not force:
        raise fail(EXIT_INVALID, f"{path} already exists (use --force to overwrite it)")
    with reported_errors(str(path)):
        try:
            path.write_text(template_toml(template), encoding="utf-8")
        except OSError as exc:
            raise fail(EXIT_FAILURE, f"cannot write {path}: {exc.strerror}") from None
    say(f"wrote {path}")


@_app.command()
def schema() -> None:
    """Print the JSON Schema of a launcher file."""
    with reported_errors("schema"):
        text = json.dumps(json_schema(), indent=2)
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


# A command of this module alone (``uavlaunch run ...``) is run by a Typer
# app that holds only these commands, so that the others' modules are not
# imported and converted to click commands at every start (the warm start-up,
# benchmarks/startup.py); it is the same callback and the same command
# objects, so the same options, help, errors and output.
_OWN = typer.Typer(**_SETTINGS)
_OWN.registered_callback = _app.registered_callback
_OWN.registered_commands = list(_app.registered_commands)
_OWN_NAMES = frozenset(info.name or info.callback.__name__ for info in _OWN.registered_commands)


def _register_commands() -> typer.Typer:
    """Commands that live in their own modules (design studies), added to
    ``_app`` once; returns the whole app."""
    if "app" in globals():
        return globals()["app"]
    import importlib

    from . import calibrate, compare, design, examples, operations, report, sweep, uncertainty

    app_command = importlib.import_module(".app", __package__)  # the `app` command's module

    sweep.register(_app)

    report.register(_app)
    design.register(_app)
    examples.register(_app)
    calibrate.register(_app)
    uncertainty.register(_app)
    compare.register(_app)
    operations.register(_app)
    app_command.register(_app)
    globals()["app"] = _app
    # importing cli/app.py made uavlaunch.cli.app that module: the package's
    # ``app`` is the whole command line (from uavlaunch.cli import app)
    sys.modules[__package__].app = _app
    return _app


def __getattr__(name: str):
    if name == "app":
        return _register_commands()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _app_for(args: list[str]) -> typer.Typer:
    """The app to run ``args`` with: :data:`_OWN` for one of this module's
    commands (the first argument names it: no root option before it),
    else the whole app."""
    if "app" not in globals() and args and args[0] in _OWN_NAMES:
        return _OWN
    return _register_commands()


def main() -> None:
    """Console-script entry point (``uavlaunch``, ``python -m uavlaunch``)."""
    try:
        _app_for(sys.argv[1:])(prog_name="uavlaunch")
    except KeyboardInterrupt:  # Ctrl-C outside a command's own handling
        raise SystemExit(interrupted().exit_code) from None
    except Exception as exc:  # a last resort: never show a traceback
        if is_interrupt(exc):
            raise SystemExit(interrupted().exit_code) from None
        say(Text.assemble(("error: ", "bold red"), f"unexpected {type(exc).__name__}: {exc}"),
             err=True)
        sys.exit(EXIT_FAILURE)
