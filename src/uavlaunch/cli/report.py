"""The ``uavlaunch report`` command and the ``--report FILE`` option every
study command shares: one self-contained HTML file (or a PDF of it).

Added to the app by ``register(app)`` (``cli/main.py`` does it). Exit codes
as the other commands: 0 written, 2 invalid input (configuration, ``--set``,
report suffix), 3 failed simulation, 1 a file that cannot be written.
"""

from __future__ import annotations

from contextlib import nullcontext
from pathlib import Path
from typing import Annotated

import typer

from . import common

__all__ = ["check_report_path", "register", "report_command", "write_html_report"]

REPORT_HELP = "Also write a self-contained report: FILE.html, or FILE.pdf (needs weasyprint)."


def report_option():
    """The ``--report FILE.html|FILE.pdf`` option of every command that has a report."""
    return typer.Option("--report", metavar="FILE.html|FILE.pdf", help=REPORT_HELP,
                        show_default=False)


ReportFile = Annotated[Path | None, report_option()]
"""The ``--report`` option as a parameter type: ``report_file: ReportFile = None``."""


def check_report_path(path: Path | None, option: str = "--report") -> None:
    """Exit 2 before any simulation when ``path`` is not .html, .htm or .pdf,
    or cannot be written (common.check_output)."""
    from ..results.html_report import report_format

    if path is None:
        return
    try:
        report_format(path)
    except ValueError as exc:
        raise common.fail(common.EXIT_INVALID, f"{option} {exc}") from None
    common.check_output(option, path)  # writable, before any simulation


def write_html_report(path: Path, make_html, *, err: bool = False) -> Path:
    """Render ``make_html()`` and write it to ``path`` (HTML or PDF by the
    suffix); say "wrote PATH" (on stderr with ``err``)."""
    import matplotlib

    matplotlib.use("Agg")  # files only: no display needed
    from ..results.html_report import write_report

    try:
        written = write_report(path, make_html())
    except OSError as exc:
        raise common.fail(common.EXIT_FAILURE, f"cannot write {path}: {exc.strerror}") from None
    except RuntimeError as exc:  # weasyprint missing
        raise common.fail(common.EXIT_FAILURE, str(exc)) from None
    common.say(f"wrote {written}", err=err)
    return written


def report_command(
    config: Annotated[
        Path,
        typer.Argument(metavar="CONFIG", help="Launcher file (.toml, .yaml or .yml).",
                       show_default=False),
    ],
    out: Annotated[
        Path,
        typer.Option("--out", "-o", metavar="FILE.html|FILE.pdf",
                     help="The report file; .pdf needs weasyprint.", show_default=False),
    ],
    sets: Annotated[
        list[str] | None,
        typer.Option("--set", metavar="SECTION.KEY=VALUE", show_default=False,
                     help="Override one setting, e.g. --set tank.pressure_gauge='8 bar' "
                     "(repeatable)."),
    ] = None,
) -> None:
    """Simulate CONFIG and write its launch report: one self-contained file.

    The report holds the launcher in words, the summary, the events, the
    time histories, friction against pull, the energy split, the warnings,
    the full configuration and the version; it opens without a network.

    \b
    Example:
        uavlaunch report examples/pl40_class.toml --out launch.html
    """
    from ..config import load_config
    from ..results.html_report import launch_report_html

    check_report_path(out, "--out")
    with common.reported_errors(str(config)):
        launcher = load_config(config, sets or [])

        from ..simulation import simulate

        err = common.console(err=True)
        busy = err.status("simulating (the first run compiles, a few seconds)")
        with busy if err.is_terminal else nullcontext():
            result = simulate(launcher)
    with common.reported_errors(str(config)):
        write_html_report(out, lambda: launch_report_html(result))


def register(app: typer.Typer) -> None:
    """Add the ``report`` command to ``app``."""
    app.command(name="report")(report_command)
