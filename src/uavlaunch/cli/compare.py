"""The ``uavlaunch compare`` command: a launcher's physics options, one at a time.

Runs the baseline (CONFIG with ``--set`` applied) and then each ``--toggle``
alone on top of it, and prints one table row per run: launch velocity, peak
acceleration, peak cylinder pressure, separation time, air used, energy audit
residual and the change of the launch velocity against the baseline.

A toggle PATH flips ``PATH.enabled`` when PATH is a table with an ``enabled``
field (``model.hose``), or PATH itself when it is a boolean field
(``model.inlet_momentum``); ``A+B`` flips several together in one variant;
``--all-options`` adds one variant per option table.

Added to the command-line app by ``register(app)`` (``cli/main.py`` does it), so it
shares its exit codes: 0 every run succeeded; 2 invalid input (bad
configuration, ``--set`` or toggle path, or a variant whose configuration is
invalid); 3 a simulation failed; 1 unexpected. A failed run is reported in
its row with its reason, never with numbers, and the exit code comes after
all runs (2 before 3 before 1 when several kinds failed).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from ..results.figures import DEFAULT_DPI
from ..studies.compare import (
    STATUS_FAILED,
    STATUS_INVALID,
    ToggleError,
    Variant,
    comparison_json,
    option_tables,
    run_variants,
    table_rows,
    toggleable_paths,
    variants_from_toggles,
    write_csv,
)
from . import common
from .report import ReportFile, check_report_path, write_html_report

__all__ = ["Variant", "compare_command", "option_tables", "register",
           "run_variants", "toggleable_paths", "variants_from_toggles"]


OUT_SUFFIXES = (".csv", ".json")

# the text table: header, column key, divisor from the CSV unit, format
_TABLE = (
    ("launch\nvelocity\n[m/s]", "launch_velocity", 1.0, ".5g"),
    ("peak\nacceleration\n[g]", "peak_acceleration_g", 1.0, ".4g"),
    ("peak cylinder\npressure\n[bar gauge]", "peak_cylinder_pressure_gauge", 1e5, ".4g"),
    ("separation\ntime\n[s]", "separation_time", 1.0, ".4g"),
    ("air used\n\n[g]", "air_mass_used", 1e-3, ".4g"),
    ("energy audit\nresidual\n[-]", "energy_audit_residual", 1.0, ".2e"),
    ("change of\nvelocity vs\nbaseline [%]", "velocity_change_pct", 1.0, "+.2f"),
)


def _short_error(variant: Variant, limit: int = 160) -> str:
    """The failure reason for the table: a simulation error without its
    state dump, otherwise the first line, at most ``limit`` characters (the
    JSON outputs keep the whole message)."""
    text = variant.error or ""
    if variant.status == STATUS_FAILED and "; state:" in text:
        text = text.split("; state:")[0] + ")"
    if variant.status == STATUS_INVALID:
        text = " ".join(text.split())  # one problem per line: join them
    text = text.splitlines()[0] if text else "failed"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def print_table(variants: list[Variant], title: str) -> None:
    from rich.table import Table
    from rich.text import Text  # plain text: "[m/s]" is no markup

    from .files import out_console

    table = Table(title=Text(title), title_justify="left")
    longest = max(len(v.name) for v in variants)
    table.add_column(Text("variant"), justify="left", min_width=min(longest, 60))
    for header, *_ in _TABLE:
        table.add_column(Text(header), justify="right")
    table.add_column(Text("status"), justify="left")
    for variant, row in zip(variants, table_rows(variants), strict=True):
        cells = []
        for _, key, scale, spec in _TABLE:
            value = row[key]
            if not variant.ok:
                cells.append("-")
            elif key == "velocity_change_pct" and variant is variants[0]:
                cells.append("ref")
            else:
                cells.append("-" if value is None else f"{value / scale:{spec}}")
        status = "ok" if variant.ok else f"FAILED: {_short_error(variant)}"
        table.add_row(*(Text(cell) for cell in (variant.name, *cells, status)))
    out_console().print(table)


def _write_plot(path: Path, variants: list[Variant], title: str, dpi: float) -> bool:
    from ..results import plots
    from ..results.figures import save_figure

    if not any(v.ok for v in variants):
        return False
    fig = plots.option_comparison([v.result if v.ok else None for v in variants],
                                  [v.name for v in variants], title=title)
    save_figure(fig, path, dpi)
    fig.clear()
    return True


# --------------------------------------------------------------------------
# the command


def compare_command(
    config: Annotated[
        Path,
        typer.Argument(metavar="CONFIG", help="Launcher file (.toml, .yaml or .yml).",
                       show_default=False),
    ],
    toggles: Annotated[
        list[str] | None,
        typer.Option(
            "--toggle", "-t", metavar="PATH[+PATH...]",
            help="A variant: flip PATH.enabled of an option table (model.hose) or a true/false "
            "setting (model.inlet_momentum) on top of the baseline; A+B flips several in one "
            "variant (repeatable).", show_default=False,
        ),
    ] = None,
    all_options: Annotated[
        bool, typer.Option("--all-options",
                           help="Add one variant per physics option table "
                           "(model.hose, model.aero...).")
    ] = False,
    sets: Annotated[
        list[str] | None,
        typer.Option("--set", metavar="SECTION.KEY=VALUE", show_default=False,
                     help="Override one setting of the baseline (and so of every variant), "
                     "e.g. --set tank.pressure_gauge='8 bar' (repeatable)."),
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option("--plot", metavar="FILE.png|.svg|.pdf", show_default=False,
                     help="Save the time histories of all variants overlaid to this image."),
    ] = None,
    dpi: common.Dpi = DEFAULT_DPI,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="FILE.csv|FILE.json", show_default=False,
                     help="Write the table with the version and the full config (by extension)."),
    ] = None,
    output_format: common.Format = common.OutputFormat.text,
    report_file: ReportFile = None,
) -> None:
    """Compare physics options: the baseline, then each --toggle alone on top of it.

    \b
    Example: what do the hose losses and the heat transfer each change?
        uavlaunch compare examples/pl40_class.toml --toggle model.hose \\
            --toggle model.heat_transfer --plot options.svg --report options.html
    """
    from contextlib import nullcontext

    as_json = output_format is common.OutputFormat.json
    if out is not None and out.suffix.lower() not in OUT_SUFFIXES:
        raise common.fail(common.EXIT_INVALID, f"--out {out}: unknown output format "
                        f"{out.suffix!r} (use {', '.join(OUT_SUFFIXES)})")
    check_report_path(report_file)
    if plot is not None:
        import matplotlib

        from ..results.figures import figure_format

        matplotlib.use("Agg")  # files only: no display needed
        try:
            figure_format(plot)
        except ValueError as exc:
            raise common.fail(common.EXIT_INVALID, f"--plot {exc}") from None
        if plot.is_dir():
            raise common.fail(common.EXIT_INVALID,
                              f"--plot {plot} is a directory, give a file name")
    common.check_output("--out", out)
    common.check_output("--plot", plot)
    if not toggles and not all_options:
        names = ", ".join(toggleable_paths()) or "none"
        raise common.fail(common.EXIT_INVALID, "nothing to compare: give --toggle PATH "
                        f"(toggleable: {names}) or --all-options")

    with common.reported_errors(str(config)):
        from ..config import load_config

        baseline = load_config(config, sets or [])
    try:
        variants = variants_from_toggles(baseline, list(toggles or []), all_options)
    except ToggleError as exc:
        raise common.fail(common.EXIT_INVALID, str(exc)) from None

    err = common.console(err=True)
    status = err.status("simulating") if err.is_terminal else nullcontext()
    with common.reported_errors(str(config)), status as busy:
        def progress(i: int, variant: Variant) -> None:
            if busy is not None:
                busy.update(f"simulating {variant.name} ({i + 1}/{len(variants)}; the first "
                            "run compiles, a few seconds)")

        run_variants(variants, baseline, progress)

    title = f"Physics options compared: {baseline.name or config}"
    inputs = {"config_file": str(config), "set": list(sets or []),
              "toggle": list(toggles or []), "all_options": all_options}
    written: list[Path] = []
    with common.reported_errors(str(config)):
        try:
            if out is not None:
                if out.parent != Path():
                    out.parent.mkdir(parents=True, exist_ok=True)
                if out.suffix.lower() == ".json":
                    text = json.dumps(comparison_json(variants, baseline, inputs), indent=1,
                                      allow_nan=False)
                    out.write_text(text + "\n", encoding="utf-8")
                else:
                    write_csv(out, variants, baseline)
                written.append(out)
            if plot is not None:
                if plot.parent != Path():
                    plot.parent.mkdir(parents=True, exist_ok=True)
                if _write_plot(plot, variants, title, dpi):
                    written.append(plot)
                else:
                    common.say(f"--plot {plot}: no run succeeded, nothing to plot", err=True)
        except OSError as exc:
            raise common.fail(common.EXIT_FAILURE, f"cannot write {exc.filename}: {exc.strerror}"
                            ) from None

    if as_json:
        data = comparison_json(variants, baseline, inputs)
        sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")
        sys.stdout.flush()
    else:
        print_table(variants, title)
    for path in written:
        common.say(f"wrote {path}", err=as_json)
    if report_file is not None:
        from ..studies.study_reports import comparison_report_html

        with common.reported_errors(str(config)):
            write_html_report(report_file,
                              lambda: comparison_report_html(variants, baseline, title),
                              err=as_json)

    failed = [v for v in variants if not v.ok]
    if failed:
        statuses = {v.status for v in failed}
        code = (common.EXIT_INVALID if STATUS_INVALID in statuses
                else common.EXIT_SIMULATION if STATUS_FAILED in statuses else common.EXIT_FAILURE)
        raise common.fail(code, f"{len(failed)} of {len(variants)} runs failed: "
                        + "; ".join(f"{v.name}: {_short_error(v)}" for v in failed))


def register(app: typer.Typer) -> None:
    """Add the ``compare`` command to ``app``."""
    app.command(name="compare")(compare_command)
