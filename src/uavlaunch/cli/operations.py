"""The operations commands: ``uavlaunch flight`` (the first seconds after
separation), ``uavlaunch card`` (the crew's pressure-setting card) and
``uavlaunch sequence`` (launches one after another, with the compressor).

Added to the app by ``register(app)`` (``cli/main.py`` does it); exit codes
as every command: 0 success, 2 invalid input, 3 failed simulation, 1
unexpected. Messages go to stderr as ``error: ...``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from ..results.outputs import jsonable
from .common import (
    EXIT_INVALID,
    OutputFormat,
    check_output,
    console,
    fail,
    format_option,
    reported_errors,
    say,
)
from .report import ReportFile, check_report_path, write_html_report

__all__ = ["register"]

_CONFIG = typer.Argument(metavar="CONFIG", help="Launcher file (.toml, .yaml or .yml).",
                         show_default=False)
_SETS = typer.Option("--set", metavar="SECTION.KEY=VALUE",
                     help="Override one setting, e.g. --set flight.rail_height='1.5 m' "
                     "(repeatable).", show_default=False)
_FORMAT = format_option("text: readable summary; json: one JSON object.")


def _print_json(obj: Any) -> None:
    sys.stdout.write(json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n")
    sys.stdout.flush()


def _load(config: Path, sets: list[str] | None):
    from ..config import load_config

    return load_config(config, sets or [])


def _busy(text: str):
    from contextlib import nullcontext

    err = console(err=True)
    return err.status(text) if err.is_terminal else nullcontext()


def _check_suffix(option: str, path: Path | None, allowed: tuple[str, ...]) -> None:
    """Exit 2 before any work when ``path`` has none of the ``allowed``
    suffixes or cannot be written (common.check_output)."""
    if path is not None and path.suffix.lower() not in allowed:
        raise fail(EXIT_INVALID, f"{option} {path}: use a file ending in {' or '.join(allowed)}")
    check_output(option, path)


def flight_command(
    config: Annotated[Path, _CONFIG],
    sets: Annotated[list[str] | None, _SETS] = None,
    output_format: Annotated[OutputFormat, _FORMAT] = OutputFormat.text,
    plot: Annotated[Path | None, typer.Option(
        "--plot", metavar="FILE", help="Write the trajectory beside the rail (.png, .svg, .pdf).",
        show_default=False)] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", metavar="FILE", help="Save the flight with its trajectory (.json).",
        show_default=False)] = None,
    report_file: ReportFile = None,
) -> None:
    """Simulate the launch of CONFIG and the first seconds of flight after it
    (settings: the flight table of the file; aerodynamics: model.aero).

    \b
    Example:
        uavlaunch flight examples/pl40_class.toml --plot flight.png
    """
    _check_suffix("--plot", plot, (".png", ".svg", ".pdf"))
    _check_suffix("--out", out, (".json",))
    check_report_path(report_file)
    with reported_errors(str(config)):
        launcher = _load(config, sets)
        from ..simulation import simulate
        from ..studies.flight import fly, plot_flight

        with _busy("simulating (the first run compiles, a few seconds)"):
            result = simulate(launcher)
            flight = fly(launcher, result)
    written = []
    with reported_errors(str(config)):
        if plot is not None:
            plot_flight(flight).savefig(plot, dpi=150)
            written.append(plot)
        if out is not None:
            flight.to_json(out)
            written.append(out)
    as_json = output_format is OutputFormat.json
    if as_json:
        body = {"launch_velocity": result.summary.launch_velocity, **flight.summary(),
                "uavlaunch_version": flight.version}
        _print_json(body)
    else:
        say(f"launch velocity {result.summary.launch_velocity:.3f} m/s")
        say(flight.info())
    for path in written:
        say(f"wrote {path}", err=as_json)
    if report_file is not None:
        from ..studies.operations_reports import flight_report_html

        with reported_errors(str(config)):
            write_html_report(report_file, lambda: flight_report_html(result, flight),
                              err=as_json)


_CARD_SUFFIXES = (".html", ".pdf", ".csv", ".json")


def card_command(
    config: Annotated[Path, _CONFIG],
    sets: Annotated[list[str] | None, _SETS] = None,
    output_format: Annotated[OutputFormat, _FORMAT] = OutputFormat.text,
    out: Annotated[list[Path] | None, typer.Option(
        "--out", "-o", metavar="FILE", help="Write the card: .html (printable, a page per "
        "headwind), .pdf (needs weasyprint), .csv or .json (repeatable).",
        show_default=False)] = None,
    report_file: ReportFile = None,
) -> None:
    """The launch card of CONFIG: the gauge tank pressure for each aircraft
    mass, ambient temperature and headwind (settings: the card table of the file).

    \b
    Example:
        uavlaunch card examples/pl40_class.toml --out card.html
    """
    outputs = list(out or [])
    for path in outputs:
        _check_suffix("--out", path, _CARD_SUFFIXES)
    check_report_path(report_file)
    with reported_errors(str(config)):
        launcher = _load(config, sets)
        from ..studies.card import launch_card

        with _busy("computing the card (the first run compiles, about a minute)"):
            card = launch_card(launcher)
    with reported_errors(str(config)):
        for path in outputs:
            if path.parent != Path():
                path.parent.mkdir(parents=True, exist_ok=True)
            suffix = path.suffix.lower()
            if suffix == ".html":
                card.to_html(path)
            elif suffix == ".pdf":
                card.to_pdf(path)
            elif suffix == ".csv":
                card.to_csv(path)
            else:
                card.to_json(path)
    as_json = output_format is OutputFormat.json
    if as_json:
        sys.stdout.write(card.to_json() + "\n")
        sys.stdout.flush()
    else:
        say(card.info())
    for path in outputs:
        say(f"wrote {path}", err=as_json)
    if report_file is not None:
        from ..studies.operations_reports import card_report_html

        with reported_errors(str(config)):
            write_html_report(report_file, lambda: card_report_html(card, launcher),
                              err=as_json)


def sequence_command(
    config: Annotated[Path, _CONFIG],
    sets: Annotated[list[str] | None, _SETS] = None,
    output_format: Annotated[OutputFormat, _FORMAT] = OutputFormat.text,
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", metavar="FILE", help="Save the sequence, its launches and config (.json).",
        show_default=False)] = None,
    report_file: ReportFile = None,
) -> None:
    """Launches one after another from the tank of CONFIG, refilled by the
    compressor in between (settings: the sequence and compressor tables of the file).

    \b
    Example:
        uavlaunch sequence examples/pl40_class.toml --set compressor.enabled=true
    """
    _check_suffix("--out", out, (".json",))
    check_report_path(report_file)
    with reported_errors(str(config)):
        launcher = _load(config, sets)
        from ..studies.sequence import run_sequence

        with _busy("simulating the sequence (the first run compiles, a few seconds)"):
            seq = run_sequence(launcher)
        if out is not None:
            if out.parent != Path():
                out.parent.mkdir(parents=True, exist_ok=True)
            seq.to_json(out)
    as_json = output_format is OutputFormat.json
    if as_json:
        sys.stdout.write(seq.to_json() + "\n")
        sys.stdout.flush()
    else:
        say(seq.info())
    if out is not None:
        say(f"wrote {out}", err=as_json)
    if report_file is not None:
        from ..studies.operations_reports import sequence_report_html

        with reported_errors(str(config)):
            write_html_report(report_file, lambda: sequence_report_html(seq, launcher),
                              err=as_json)


def register(app: typer.Typer) -> None:
    """Add ``flight``, ``card`` and ``sequence`` to the app."""
    app.command("flight")(flight_command)
    app.command("card")(card_command)
    app.command("sequence")(sequence_command)
