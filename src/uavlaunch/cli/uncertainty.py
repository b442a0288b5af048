"""The ``uavlaunch montecarlo`` command: uncertain inputs through the model,
statistics, threshold probabilities, tornado and Sobol' sensitivity.

Wired into the main app with :func:`register` (``cli/main.py``):

    from . import uncertainty
    uncertainty.register(app)

Exit codes as the other commands: 0 success, 2 invalid input (bad config,
``--set``, distribution, threshold or option), 3 every sample failed, 1
anything unexpected; messages on stderr, no traceback.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from ..results.figures import DEFAULT_DPI
from ..results.outputs import jsonable
from .common import (
    Dpi,
    Format,
    ImageFormat,
    OutputFormat,
    plot_format_option,
)
from .report import ReportFile, check_report_path, write_html_report

__all__ = ["MAIN_QUANTITIES", "register"]

MAIN_QUANTITIES = (
    "launch_velocity",
    "peak_acceleration_g",
    "peak_pull_force",
    "max_friction_force",
    "separation_time",
    "peak_cylinder_pressure",
    "tank_pressure_final_gauge",
    "air_mass_used",
)
"""The quantities of the statistics table (threshold quantities are added)."""

# SI unit of an input -> (divisor, unit) for display
_INPUT_DISPLAY = {"m^2": (1e-4, "cm^2"), "Pa": (1e5, "bar"), "m^3": (1e-3, "L"),
                  "rad": (math.pi / 180, "deg")}


def register(app: typer.Typer) -> None:
    """Add the ``montecarlo`` command to ``app``."""
    app.command(name="montecarlo")(montecarlo)


def montecarlo(
    config: Annotated[
        Path,
        typer.Argument(metavar="CONFIG", help="Base launcher file (.toml, .yaml or .yml).",
                       show_default=False),
    ],
    uncertain: Annotated[
        list[str] | None,
        typer.Option(
            "--uncertain", "-u", metavar="PATH=DIST",
            help="An uncertain input and its distribution, e.g. "
            "--uncertain 'payload.mass=normal(25kg,0.5kg)'; distributions: normal(mean,sd), "
            "uniform(low,high), triangular(low,mode,high), truncnormal(mean,sd,low,high), "
            "lognormal(median,gsd). Repeatable.",
            show_default=False,
        ),
    ] = None,
    n: Annotated[int, typer.Option("--n", min=1, help="Number of Monte Carlo samples.")] = 1000,
    seed: Annotated[
        int | None,
        typer.Option("--seed", min=0, help="Seed of the samples (random if not given; "
                     "printed and recorded).", show_default=False),
    ] = None,
    thresholds: Annotated[
        list[str] | None,
        typer.Option(
            "--threshold", "-t", metavar="CONDITION",
            help="A condition whose probability to estimate, e.g. "
            "--threshold 'launch_velocity<18.4 m/s' (repeatable).", show_default=False,
        ),
    ] = None,
    sobol_base: Annotated[
        int | None,
        typer.Option("--sobol", metavar="N_BASE", min=2,
                     help="Also compute Sobol' indices with N_BASE (a power of 2) base samples: "
                     "N_BASE x (inputs + 2) runs.", show_default=False),
    ] = None,
    sets: Annotated[
        list[str] | None,
        typer.Option("--set", metavar="SECTION.KEY=VALUE",
                     help="Override one setting of the base launcher (repeatable).",
                     show_default=False),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="DIR",
                     help="Write montecarlo.parquet, montecarlo.json and PNG plots into DIR.",
                     show_default=False),
    ] = None,
    chunk_size: Annotated[
        int, typer.Option("--chunk-size", min=1, help="Runs per batch call.")
    ] = 5000,
    progress: Annotated[
        bool, typer.Option("--progress/--no-progress", help="Show a progress bar on stderr.")
    ] = True,
    plot_formats: Annotated[
        list[ImageFormat] | None,
        plot_format_option("the plots in --out DIR"),
    ] = None,
    dpi: Dpi = DEFAULT_DPI,
    output_format: Format = OutputFormat.text,
    report_file: ReportFile = None,
) -> None:
    """Monte Carlo uncertainty study around CONFIG: statistics of the launch,
    probabilities of thresholds, and which inputs drive the spread.

    \b
    Example:
        uavlaunch montecarlo examples/pl40_class.toml \\
            --uncertain 'payload.mass=normal(25kg,0.5kg)' --n 2000 --seed 1 \\
            --threshold 'launch_velocity < 18.4 m/s' --out mc --report mc.html
    """
    from ..config import load_config
    from ..studies import uncertainty as uq
    from ..studies.targets import parse_condition
    from .common import (
        EXIT_INVALID,
        EXIT_SIMULATION,
        assignments,
        check_output,
        fail,
        reported_errors,
        say,
    )

    specs = assignments("--uncertain", uncertain, "PATH=DIST",
                         "'payload.mass=normal(25kg,0.5kg)'")
    if not specs:
        raise fail(EXIT_INVALID, "nothing is uncertain: give --uncertain PATH=DIST, e.g. "
                    "--uncertain 'payload.mass=normal(25kg,0.5kg)'")
    conditions = []
    for text in thresholds or []:
        try:
            conditions.append(parse_condition(text))
        except ValueError as exc:
            raise fail(EXIT_INVALID, f"--threshold: {exc}") from None
    if sobol_base is not None and sobol_base & (sobol_base - 1):
        raise fail(EXIT_INVALID, f"--sobol {sobol_base}: must be a power of 2 "
                    "(e.g. 256, 512, 1024)")
    check_output("--out", out, directory=True)
    check_report_path(report_file)
    as_json = output_format is OutputFormat.json

    with reported_errors(str(config)):
        launcher = load_config(config, sets or [])
        try:
            dists = uq.resolve_inputs(launcher, specs)
        except uq.DistributionError as exc:
            raise fail(EXIT_INVALID, f"--uncertain {exc}") from None
        result = uq.monte_carlo(launcher, dists, n, seed, conditions, chunk_size, progress)
        if result.n_failed < result.n:
            result.tornado = uq.tornado_table(launcher, dists)
            if sobol_base is not None:
                result.sobol = uq.sobol(launcher, dists, sobol_base, result.seed,
                                        chunk_size=chunk_size, progress=progress)

    written: list[Path] = []
    if out is not None:
        with reported_errors(str(config)):
            import matplotlib

            matplotlib.use("Agg")  # files only
            formats = [str(f) for f in plot_formats or [ImageFormat.png]]
            written = result.save(out, formats=formats, dpi=dpi)

    if result.n_failed == result.n:
        counts = ", ".join(f"{k} {v}" for k, v in result.failures["count"].items())
        where = f" (samples written to {out})" if written else ""
        raise fail(EXIT_SIMULATION, f"simulation failed: all {result.n} samples failed "
                    f"({counts}){where}")
    if as_json:
        sys.stdout.write(json.dumps(jsonable(result.to_dict()), indent=2, allow_nan=False)
                         + "\n")
        sys.stdout.flush()
    else:
        _print_report(result)
    for warning in result.sobol.warnings if result.sobol is not None else ():
        say(f"warning: {warning}", err=True)
    if result.n_failed:
        counts = ", ".join(f"{k} {v}" for k, v in result.failures["count"].items())
        say(f"warning: {result.n_failed} of {result.n} runs failed ({counts}); the statistics "
             "use the successful runs and the probabilities leave the failed ones out",
             err=True)
    for path in written:
        say(f"wrote {path}", err=as_json)
    if report_file is not None:
        from ..studies.study_reports import montecarlo_report_html

        with reported_errors(str(config)):
            write_html_report(report_file, lambda: montecarlo_report_html(result),
                              err=as_json)


# --------------------------------------------------------------------------
# the printed report


def _fmt(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}" if x is not None and math.isfinite(x) else "-"


def _pm(value: float, half: float) -> str:
    """``19.404 +- 0.004``: the value to the digits its CI half-width resolves."""
    if not (math.isfinite(value) and math.isfinite(half)):
        return _fmt(value)
    if half <= 0:
        return f"{value:.6g}"
    decimals = max(0, 1 - math.floor(math.log10(half)))
    return f"{value:.{decimals}f} +- {half:.{decimals}f}"


def _fmt_p(p: float) -> str:
    """A probability: 4 decimals, more digits near 0 and 1 (0.000384, 0.999616)."""
    if not math.isfinite(p):
        return "-"
    if p == 0 or p == 1 or 1e-3 <= p <= 1 - 1e-3:
        return f"{p:.4f}"
    return f"{p:.3g}" if p < 0.5 else f"{p:.6f}"


def _print_report(result: Any) -> None:
    from rich import box
    from rich.console import Console
    from rich.table import Table

    from ..studies import uncertainty as uq

    console = Console(highlight=False)
    if not console.is_terminal:
        console = Console(highlight=False, width=140)
    rate = result.n / result.wall_time if result.wall_time > 0 else math.nan
    console.print(f"Monte Carlo: {result.n} samples, seed {result.seed}, "
                  f"{result.n - result.n_failed} ok, {result.n_failed} failed "
                  f"({result.wall_time:.3g} s, {rate:,.0f} runs/s)", markup=False, soft_wrap=True)

    inputs = Table(title="Uncertain inputs", box=box.SIMPLE, title_justify="left")
    for col in ("input", "distribution", "unit", "mean", "std", "5 %", "95 %",
                "sample mean", "sample std"):
        inputs.add_column(col, justify="left" if col in ("input", "distribution") else "right")
    for path, dist in result.distributions.items():
        scale, unit = _INPUT_DISPLAY.get(dist.unit or "", (1.0, dist.unit or ""))
        x = result.data[path].to_numpy(dtype=float)
        inputs.add_row(path, dist.text, unit, _fmt(dist.mean / scale), _fmt(dist.std / scale),
                       _fmt(float(dist.ppf(0.05)) / scale), _fmt(float(dist.ppf(0.95)) / scale),
                       _fmt(float(x.mean()) / scale), _fmt(float(x.std(ddof=1)) / scale
                                                           if len(x) > 1 else math.nan))
    console.print(inputs)

    quantities = list(MAIN_QUANTITIES)
    quantities += [c.quantity for c in result.conditions if c.quantity not in quantities]
    stats = Table(title="Statistics of the successful runs (mean with 95 % CI; percentiles)",
                  box=box.SIMPLE, title_justify="left")
    for col in ("quantity", "unit", "mean +- 95 % CI", "std", "1 %", "5 %", "50 %", "95 %",
                "99 %"):
        stats.add_column(col, justify="left" if col == "quantity" else "right")
    for q in quantities:
        if q not in result.statistics.index:
            continue
        row = result.statistics.loc[q]
        scale, unit = uq.display_unit(q)
        v = {key: _fmt(row[key] / scale) for key in ("std", "p1", "p5", "p50", "p95", "p99")}
        mean = _pm(row["mean"] / scale, (row["mean_hi"] - row["mean"]) / scale)
        stats.add_row(q, unit, mean, v["std"], v["p1"], v["p5"], v["p50"], v["p95"], v["p99"])
    console.print(stats)
    console.print("  (95 % CIs of the percentiles, from order statistics, are in the JSON "
                  "report)", markup=False, soft_wrap=True)

    if len(result.failures):
        fails = ", ".join(f"{k} {v} ({f:.2%})" for k, (v, f) in result.failures.iterrows())
        console.print(f"Failed runs: {fails}", markup=False, soft_wrap=True)
    else:
        console.print("Failed runs: none", markup=False, soft_wrap=True)

    if len(result.probabilities):
        probs = Table(title="Probabilities (successful runs; 95 % Wilson score interval)",
                      box=box.SIMPLE, title_justify="left")
        for col in ("condition", "P", "95 % CI", "holds / ok runs", "failed runs",
                    "over all runs"):
            probs.add_column(col, justify="left" if col == "condition" else "right")
        for r in result.probabilities.itertuples():
            probs.add_row(r.condition, _fmt_p(r.probability),
                          f"{_fmt_p(r.ci_lo)} .. {_fmt_p(r.ci_hi)}", f"{r.holds} / {r.n_ok}",
                          str(r.n_failed),
                          f"{_fmt_p(r.all_lo)} .. {_fmt_p(r.all_hi)}" if r.n_failed else "same")
        console.print(probs)
        if result.n_failed:
            console.print("  failed runs are left out of P; 'over all runs' is P if none / "
                          "all of them met the condition", markup=False, soft_wrap=True)

    if result.tornado is not None and len(result.tornado):
        torn = Table(title="Tornado: each input at its 5 % and 95 % quantiles, the others at "
                     "their medians", box=box.SIMPLE, title_justify="left")
        for col in ("output", "input", "input 5 % .. 95 %", "output at 5 %", "output at 95 %",
                    "swing"):
            torn.add_column(col, justify="left" if col in ("output", "input") else "right")
        for r in result.tornado.itertuples():
            scale, unit = uq.display_unit(r.output)
            dist = result.distributions[r.input]
            iscale, iunit = _INPUT_DISPLAY.get(dist.unit or "", (1.0, dist.unit or ""))
            torn.add_row(f"{r.output} [{unit}]" if unit else r.output, r.input,
                         f"{_fmt(r.input_low / iscale)} .. {_fmt(r.input_high / iscale)} {iunit}",
                         _fmt(r.output_low / scale), _fmt(r.output_high / scale),
                         _fmt(r.swing / scale, 3))
        console.print(torn)

    if result.sobol is not None:
        sob = result.sobol
        table = Table(title=f"Sobol' indices (N = {sob.n_base}, {sob.n_runs} runs, "
                      f"{sob.conf_level:.0%} bootstrap CI), ranked by total index",
                      box=box.SIMPLE, title_justify="left")
        for col in ("output", "rank", "input", "S1", "ST"):
            table.add_column(col, justify="left" if col in ("output", "input") else "right")
        for q in sob.outputs:
            for i, r in enumerate(sob.ranking(q).itertuples(), 1):
                table.add_row(q, str(i), r.input, f"{r.S1:.3f} +- {r.S1_conf:.3f}",
                              f"{r.ST:.3f} +- {r.ST_conf:.3f}")
        console.print(table)
        console.print("Which inputs drive the spread:", markup=False, soft_wrap=True)
        for q in sob.outputs:
            console.print("  " + sob.drivers(q), markup=False, soft_wrap=True)
    elif result.tornado is not None and len(result.tornado):
        console.print("Which inputs drive the spread (tornado swing; --sobol N for "
                      "variance shares):", markup=False, soft_wrap=True)
        for q, rows in result.tornado.groupby("output", sort=False):
            scale, unit = uq.display_unit(q)
            order = " > ".join(f"{r.input} ({_fmt(r.swing / scale, 3)} {unit})".replace(" )", ")")
                               for r in rows.itertuples())
            console.print(f"  {q}: {order}", markup=False, soft_wrap=True)
