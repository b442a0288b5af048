"""Helpers every command shares: exit codes, the console, error reporting
and ``KEY=VALUE`` option parsing. Imported by the command modules; imports
no command module (no cycle)."""

from __future__ import annotations

import enum
import errno
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.text import Text

from ..config import ConfigError
from ..simulation import SimulationError

EXIT_FAILURE = 1
EXIT_INVALID = 2
EXIT_SIMULATION = 3

OUTPUT_SUFFIXES = (".csv", ".parquet", ".pq", ".json")


class OutputFormat(enum.StrEnum):
    """``--format``: what a command prints on stdout."""

    text = "text"
    json = "json"


class ImageFormat(enum.StrEnum):
    """``--plot-format``: the image format of figures written to a folder."""

    png = "png"
    svg = "svg"
    pdf = "pdf"


DPI_HELP = "Resolution of PNG figures in dots per inch."


def dpi_option():
    """The ``--dpi N`` option of every command that writes figures."""
    return typer.Option("--dpi", min=10, max=1200, metavar="N", help=DPI_HELP)


def plot_format_option(what: str):
    """The repeatable ``--plot-format png|svg|pdf`` option; ``what``: the figures."""
    return typer.Option("--plot-format", metavar="png|svg|pdf", show_default=False,
                        help=f"Image format of {what} (repeatable; default png).")
FORMAT_HELP = "text: readable tables; json: one JSON object on stdout (messages on stderr)."


def format_option(help: str = FORMAT_HELP):
    """The ``--format text|json`` option of every command that computes something."""
    return typer.Option("--format", "-f", help=help)


# the options every command declares the same way, as parameter types:
# ``dpi: Dpi = DEFAULT_DPI``, ``output_format: Format = OutputFormat.text``
Dpi = Annotated[float, dpi_option()]
Format = Annotated[OutputFormat, format_option()]


def wants_json(output_format: OutputFormat, json_alias: bool = False) -> bool:
    """Whether a command prints JSON: ``--format json``, or the deprecated
    ``--json`` flag (which says so on stderr)."""
    if json_alias:
        say("warning: --json is deprecated, use --format json", err=True)
    return json_alias or output_format is OutputFormat.json


# --------------------------------------------------------------------------
# console output


def console(err: bool = False) -> Console:
    # made per call so it writes to the current sys.stdout / sys.stderr
    return Console(stderr=err, soft_wrap=True, highlight=False)


def say(text: str | Text, *, err: bool = False) -> None:
    console(err).print(text, markup=False)


def show_warnings() -> None:
    """Show the package's warnings (implausible values) as ``warning: ...``
    lines on stderr, every time, instead of Python's file-and-line form."""
    import warnings

    from ..config.plausibility import PlausibilityWarning

    default = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, PlausibilityWarning):
            say(Text.assemble(("warning: ", "bold yellow"), str(message)), err=True)
        else:
            default(message, category, filename, lineno, file, line)

    warnings.showwarning = show
    warnings.simplefilter("always", PlausibilityWarning)


def fail(code: int, message: str) -> typer.Exit:
    """Print ``error: message`` on stderr and return the exit to raise."""
    say(Text.assemble(("error: ", "bold red"), message), err=True)
    return typer.Exit(code)


EXIT_INTERRUPTED = 130
"""Ctrl-C: the shell's code for SIGINT (128 + 2)."""


def is_interrupt(exc: BaseException | None) -> bool:
    """Whether ``exc`` is a Ctrl-C: a KeyboardInterrupt, or an error raised
    because of one. Ctrl-C inside a compiled numba function surfaces as
    ``SystemError: CPUDispatcher(...) returned a result with an exception
    set`` whose cause (or context) is the KeyboardInterrupt."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def interrupted(kept: str = "nothing was written") -> typer.Exit:
    """The one-line message and exit 130 of a Ctrl-C; ``kept`` says what stays."""
    return fail(EXIT_INTERRUPTED, f"interrupted ({kept})")


@contextmanager
def reported_errors(source: str, kept: str = "nothing was written") -> Iterator[None]:
    """Turn every exception into a one-message error and an exit code;
    Ctrl-C exits 130 with one line saying what was ``kept``."""
    try:
        yield
    except (typer.Exit, typer.Abort, typer.TyperException):
        raise
    except KeyboardInterrupt:
        raise interrupted(kept) from None
    except ConfigError as exc:
        raise fail(EXIT_INVALID, f"invalid configuration {source}:\n{exc}") from None
    except SimulationError as exc:
        if is_interrupt(exc):
            raise interrupted(kept) from None
        raise fail(EXIT_SIMULATION, f"simulation failed: {exc}") from None
    except MemoryError:
        raise fail(EXIT_INVALID, "out of memory: the study is too large for this machine "
                   "(use fewer cases)") from None
    except OSError as exc:  # an output that could not be written
        what = f" {exc.filename}" if exc.filename else ""
        raise fail(EXIT_INVALID, f"cannot write{what}: {exc.strerror or exc}") from None
    except Exception as exc:
        if is_interrupt(exc):
            raise interrupted(kept) from None
        raise fail(EXIT_FAILURE, f"unexpected {type(exc).__name__}: {exc}") from None



def check_output(option: str, path: Path | None, *, directory: bool = False) -> None:
    """Refuse an output path that cannot be written, before any work is done:
    ``option PATH: why`` (exit 2). ``directory``: the output is a directory
    (created if missing), else a file (its folder is created if missing)."""
    if path is None:
        return
    if directory:
        if path.exists() and not path.is_dir():
            raise fail(EXIT_INVALID, f"{option} {path}: exists and is not a directory")
    elif path.is_dir():
        raise fail(EXIT_INVALID, f"{option} {path}: is a directory, give a file name")
    elif path.exists() and not path.is_file():
        raise fail(EXIT_INVALID, f"{option} {path}: exists and is not a regular file")
    folder = path if directory else path.parent
    existing = folder.absolute()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise fail(EXIT_INVALID, f"{option} {path}: {existing} is not a directory")
    try:
        if path.is_file():
            if not os.access(path, os.W_OK):
                raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))
        elif not directory and existing == folder.absolute():
            path.open("x").close()  # try to create the file (and remove it again)
            path.unlink()
        else:  # try to create a folder where the output's folders will go
            os.rmdir(tempfile.mkdtemp(prefix=".uavlaunch-probe-", dir=existing))
    except OSError as exc:
        raise fail(EXIT_INVALID, f"{option} {path}: cannot write there "
                   f"({exc.strerror or exc})") from None


def assignments(option: str, items: list[str] | None, form: str = "PATH=SPEC",
                 example: str = "tank.pressure_gauge=4:12:9bar") -> dict[str, str]:
    """``KEY=VALUE`` items of a repeatable option, in order; one per key.
    ``form`` and ``example`` word the error (e.g. "PATH=DIST")."""
    out: dict[str, str] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise fail(EXIT_INVALID, f"{option} {item!r}: expected {form}, "
                        f"e.g. {option} {example}")
        if key in out:
            raise fail(EXIT_INVALID, f"{option} {key}: given twice")
        out[key] = value
    return out
