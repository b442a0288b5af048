"""The ``uavlaunch size`` command, and the registration of ``size`` and
``validate`` (:mod:`.validate`).

Added to the command-line app by ``register(app)`` (``cli/main.py`` does it), so
they share its exit codes and error handling: 0 success (for ``size`` also
an answer "no value works", printed with its reason), 2 invalid input,
3 failed simulation, 1 unexpected; for ``validate`` 1 also means that a
check failed. Messages go to stderr as ``error: ...``, never a traceback.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from . import common
from .files import SETS_HELP, check_json_path, load_launcher, out_console, write_json
from .report import ReportFile, check_report_path, write_html_report
from .validate import validate_command

__all__ = ["register"]


# --------------------------------------------------------------------------
# size


def _only_one(option: str, items: list[str]) -> str:
    """The one value of an option that sizing takes once (typer would keep the last)."""
    if len(items) != 1:
        raise common.fail(common.EXIT_INVALID, f"{option} given {len(items)} times: sizing "
                          f"solves for one variable and one target ({', '.join(items)})")
    return items[0]


def _parse_assignment(option: str, item: str) -> tuple[str, str]:

    path, sep, spec = item.partition("=")
    path, spec = path.strip(), spec.strip()
    if not sep or not path or not spec:
        raise common.fail(common.EXIT_INVALID, f"{option} {item!r}: expected PATH=VALUE")
    return path, spec


def size_command(
    config: Annotated[
        Path,
        typer.Argument(metavar="CONFIG", help="Base launcher file (.toml, .yaml or .yml).",
                       show_default=False),
    ],
    vary: Annotated[
        list[str],
        typer.Option("--vary", metavar="PATH=LOW:HIGH[unit]",
                     help="The design variable and its range, e.g. "
                     "--vary tank.pressure_gauge=1:12bar.", show_default=False),
    ],
    target: Annotated[
        list[str],
        typer.Option("--target", metavar="CONDITION",
                     help="The condition to meet, e.g. --target 'launch_velocity >= 1.15*16 m/s'.",
                     show_default=False),
    ],
    limits: Annotated[
        list[str] | None,
        typer.Option("--limit", metavar="CONDITION",
                     help="A condition that must also hold, e.g. --limit "
                     "'peak_acceleration_g <= 10' (repeatable).", show_default=False),
    ] = None,
    goal: Annotated[
        str | None,
        typer.Option("--goal", metavar="min|max",
                     help="min/max: the smallest/largest feasible value (default: the value "
                     "where the target is met exactly).", show_default=False),
    ] = None,
    at: Annotated[
        list[str] | None,
        typer.Option("--at", metavar="PATH=VALUE",
                     help="Fix another design value first, e.g. --at payload.mass=25kg (works "
                     "when the payload is given as parts; repeatable).", show_default=False),
    ] = None,
    sets: Annotated[
        list[str] | None,
        typer.Option("--set", metavar="SECTION.KEY=VALUE", help=SETS_HELP, show_default=False),
    ] = None,
    n_scan: Annotated[
        int, typer.Option("--n-scan", min=3, help="Number of values scanned before refining.")
    ] = 33,
    output_format: common.Format = common.OutputFormat.text,
    json_alias: Annotated[
        bool, typer.Option("--json", hidden=True, help="Deprecated: --format json.")
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="FILE.json",
                     help="Write inputs, version, config and result (with the scan) as JSON.",
                     show_default=False),
    ] = None,
    report_file: ReportFile = None,
) -> None:
    """Solve for one design variable so that a target is met within limits.

    Example: what tank pressure launches a 25 kg UAV at 1.15 x its 16 m/s
    stall speed without exceeding 10 g?

    \b
        uavlaunch size examples/pl40_class.toml \\
            --vary tank.pressure_gauge=1:12bar --at payload.mass=25kg \\
            --target 'launch_velocity >= 1.15*16 m/s' \\
            --limit 'peak_acceleration_g <= 10'
    """
    from ..config import ConfigError
    from ..studies.sizing import SizingError, check_variable, size
    from ..studies.sweep import parse_range, parse_values

    as_json = common.wants_json(output_format, json_alias)
    check_json_path(out)
    check_report_path(report_file)
    if goal is not None and goal not in ("min", "max"):
        raise common.fail(common.EXIT_INVALID, f"--goal {goal!r}: use min or max")
    vary, target = _only_one("--vary", vary), _only_one("--target", target)
    variable, range_spec = _parse_assignment("--vary", vary)
    fixed = [_parse_assignment("--at", item) for item in at or []]
    for i, (path, _) in enumerate(fixed):
        if path == variable:
            raise common.fail(common.EXIT_INVALID, f"--at {path}: this is the --vary "
                              "variable; --at fixes other fields")
        if path in (p for p, _ in fixed[:i]):
            raise common.fail(common.EXIT_INVALID, f"--at {path}: given twice")

    with common.reported_errors(str(config)):
        launcher = load_launcher(config, sets)
        try:
            check_variable(launcher, variable)
            low, high = parse_range(variable, range_spec)
            changes = {}
            for path, spec in fixed:
                values = parse_values(path, spec)
                if len(values) != 1:
                    raise common.fail(common.EXIT_INVALID, f"--at {path}={spec}: give one value")
                changes[path] = float(values[0])
            if changes:
                from ..physics.packing import launcher_at

                launcher = launcher_at(launcher, changes)
            result = size(launcher, variable, low, high, target=target, limits=limits or [],
                          goal=goal, n_scan=n_scan)
        except ConfigError as exc:
            raise common.fail(common.EXIT_INVALID, f"invalid sizing question:\n{exc}") from None
        except SizingError as exc:
            raise common.fail(common.EXIT_INVALID, f"invalid sizing question: {exc}") from None

    data = result.to_dict(scan=False)
    data["inputs"]["config_file"] = str(config)
    data["inputs"]["at"] = dict(fixed)
    if out is not None:
        full = result.to_dict(scan=True)
        full["inputs"] = data["inputs"]
        write_json(out, full)
    if as_json:
        sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")
        sys.stdout.flush()
    else:
        _print_sizing(result)
    if out is not None:
        common.say(f"wrote {out}", err=as_json)
    if report_file is not None:
        from ..studies.study_reports import sizing_report_html

        with common.reported_errors(str(config)):
            write_html_report(report_file, lambda: sizing_report_html(result, launcher),
                              err=as_json)


def _print_sizing(result) -> None:
    from rich.table import Table

    console = out_console()
    if not result.feasible:
        console.print(f"No value of {result.variable} in "
                      f"[{result.format(result.low)}, {result.format(result.high)}] works.",
                      markup=False)
        console.print(result.message, markup=False)
        return
    console.print(f"{result.variable} = {result.format(result.value, 7)}", markup=False)
    console.print(result.message, markup=False)
    checks = Table(title="Conditions simulated at the answer", title_justify="left")
    for col in ("condition", "value", "margin", "holds"):
        checks.add_column(col, justify="left" if col == "condition" else "right")
    for c in result.checks:
        checks.add_row(c["condition"], f"{c['value']:.6g}", f"{c['margin']:.3g}",
                       "yes" if c["holds"] else "NO")
    console.print(checks)
    s = result.summary
    rows = Table(title="Launch at the answer", title_justify="left", show_header=False)
    rows.add_column()
    rows.add_column(justify="right")
    rows.add_row("launch velocity", f"{s.launch_velocity:.4g} m/s")
    rows.add_row("peak acceleration", f"{s.peak_acceleration_g:.4g} g")
    rows.add_row("peak pull force", f"{s.peak_pull_force:.4g} N")
    rows.add_row("max rail friction", f"{s.max_friction_force:.4g} N")
    rows.add_row("separation", f"{s.separation_reason} at t = {s.separation_time:.4g} s")
    rows.add_row("air used", f"{s.air_mass_used:.4g} kg")
    console.print(rows)


def register(app: typer.Typer) -> None:
    """Add the ``size`` and ``validate`` commands to ``app``."""
    app.command(name="size")(size_command)
    app.command(name="validate")(validate_command)
