"""The ``uavlaunch sweep`` command: a design sweep around a launcher file
(grid, random or Latin-hypercube), chunked into a Parquet store with
resume, optionally on dask; the envelope chart and the summary.

Added to the command-line app by ``register(app)`` (``cli/main.py`` does it)."""

from __future__ import annotations

import enum
import json
import sys
from contextlib import suppress
from pathlib import Path
from typing import Annotated, Any

import typer

from .. import __version__
from ..config import (
    ConfigError,
    load_config,
)
from ..results.figures import DEFAULT_DPI, figure_format, save_figure
from ..results.outputs import jsonable
from .common import (
    EXIT_INVALID,
    EXIT_SIMULATION,
    Dpi,
    Format,
    OutputFormat,
    assignments,
    check_output,
    fail,
    interrupted,
    is_interrupt,
    reported_errors,
    say,
)
from .report import ReportFile, check_report_path, write_html_report

__all__ = ["register"]

class SampleMethod(enum.StrEnum):
    random = "random"
    lhs = "lhs"


def sweep_command(
    config: Annotated[
        Path,
        typer.Argument(
            metavar="CONFIG", help="Base launcher file (.toml, .yaml or .yml).",
            show_default=False,
        ),
    ],
    out: Annotated[
        Path,
        typer.Option(
            "--out", "-o", metavar="DIR",
            help="Output directory (a Parquet dataset, e.g. sweep.parquet).",
            show_default=False,
        ),
    ],
    vary: Annotated[
        list[str] | None,
        typer.Option(
            "--vary", metavar="PATH=START:STOP:COUNT[unit]",
            help="A grid axis, e.g. --vary tank.pressure_gauge=4:12:9bar (9 values from 4 to "
            "12 bar), or one value (8bar) or a list (4,6,8bar); repeatable, full factorial.",
            show_default=False,
        ),
    ] = None,
    sample_method: Annotated[
        SampleMethod | None,
        typer.Option("--sample", help="Sample --range fields instead of a grid.",
                     show_default=False),
    ] = None,
    n: Annotated[
        int | None,
        typer.Option("--n", min=1, help="Number of sample points (with --sample).",
                     show_default=False),
    ] = None,
    seed: Annotated[
        int | None,
        typer.Option("--seed", min=0, help="Seed of the sample (random if not given; recorded).",
                     show_default=False),
    ] = None,
    ranges: Annotated[
        list[str] | None,
        typer.Option(
            "--range", metavar="PATH=LOW:HIGH[unit]",
            help="A sampled field and its range, e.g. --range payload.mass=5:45kg (repeatable).",
            show_default=False,
        ),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue the sweep in DIR: compute missing chunks.")
    ] = False,
    chunk_size: Annotated[
        int | None,
        typer.Option("--chunk-size", min=1, show_default=False,
                     help="Cases per chunk (one file, one task); default 2000, with --resume "
                     "the directory's."),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", min=1, help="Run on a local dask cluster of N processes.",
                     show_default=False),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", metavar="ADDR",
                     help="Run on the dask scheduler at ADDR (tcp://host:port).",
                     show_default=False),
    ] = None,
    sets: Annotated[
        list[str] | None,
        typer.Option(
            "--set", metavar="SECTION.KEY=VALUE",
            help="Override one setting of the base launcher (repeatable).", show_default=False,
        ),
    ] = None,
    progress: Annotated[
        bool, typer.Option("--progress/--no-progress", help="Show a progress bar on stderr.")
    ] = True,
    envelope: Annotated[
        Path | None,
        typer.Option("--envelope", metavar="FILE.png|.svg|.pdf", show_default=False,
                     help="Also draw the launch envelope chart (a grid of payload.mass x "
                     "tank.pressure_gauge) to this image."),
    ] = None,
    dpi: Dpi = DEFAULT_DPI,
    output_format: Format = OutputFormat.text,
    report_file: ReportFile = None,
    stall_speed: Annotated[
        str | None,
        typer.Option("--stall-speed", metavar="SPEED", show_default=False,
                     help="Stall speed for the chart's margin line (launch speed = 1.15 x "
                     "stall speed), e.g. 16m/s."),
    ] = None,
) -> None:
    """Simulate a grid or a sample of designs around CONFIG, written chunk by chunk to DIR.

    \b
    Example:
        uavlaunch sweep examples/pl40_class.toml --out sweep.parquet \\
            --vary payload.mass=10:40:7kg --vary tank.pressure_gauge=4:12:9bar \\
            --envelope envelope.svg --stall-speed 16m/s --report sweep.html
    """
    import time

    from ..studies import sweep as sw

    as_json = output_format is OutputFormat.json
    check_report_path(report_file)
    if envelope is not None:
        try:
            figure_format(envelope)
        except ValueError as exc:
            raise fail(EXIT_INVALID, f"--envelope {exc}") from None
    stall = _stall_speed(stall_speed)

    grid_specs = assignments("--vary", vary)
    range_specs = assignments("--range", ranges)
    if sample_method is None:
        if range_specs:
            raise fail(EXIT_INVALID, "--range needs --sample random|lhs (a grid uses --vary)")
        if n is not None or seed is not None:
            raise fail(EXIT_INVALID, "--n and --seed need --sample random|lhs")
        if not grid_specs:
            raise fail(EXIT_INVALID, "nothing to vary: give --vary PATH=SPEC "
                        "(or --sample with --range)")
        specs, method = grid_specs, None
    else:
        if grid_specs:
            raise fail(EXIT_INVALID, "--vary and --sample do not mix: sample with --range "
                        "(fix other fields with --set)")
        if not range_specs:
            raise fail(EXIT_INVALID, f"--sample {sample_method}: give the fields to sample "
                        "with --range PATH=LOW:HIGH[unit]")
        if n is None:
            raise fail(EXIT_INVALID, f"--sample {sample_method}: give the number of points "
                        "with --n")
        specs, method = range_specs, str(sample_method)
    if workers is not None and scheduler is not None:
        raise fail(EXIT_INVALID, "give --workers or --scheduler, not both")
    check_output("--out", out, directory=True)
    check_output("--envelope", envelope)

    with reported_errors(str(config)):
        launcher = load_config(config, sets or [])

    if chunk_size is None:
        chunk_size = 2000
        if resume and (out / sw.MANIFEST).is_file():
            with suppress(sw.SweepOutputError, KeyError, TypeError, ValueError):
                chunk_size = int(sw.read_manifest(out)["chunk_size"])

    t0 = time.perf_counter()
    kept = f"the finished chunks are kept in {out}; rerun with --resume"
    with reported_errors(str(config), kept):
        try:
            df = sw.sweep(
                launcher, specs, sample=method, n=n, seed=seed, out=out,
                chunk_size=chunk_size, resume=resume, scheduler=scheduler, workers=workers,
                progress=progress,  # one chunk at a time unless a chart or report needs all
                collect=envelope is not None or report_file is not None,
            )
        except ConfigError as exc:
            raise fail(EXIT_INVALID, f"invalid sweep:\n{exc}") from None
        except sw.SweepOutputError as exc:
            raise fail(EXIT_INVALID, str(exc)) from None
        except sw.SweepError as exc:
            if is_interrupt(exc):
                raise interrupted(kept) from None
            raise fail(EXIT_SIMULATION, f"sweep failed: {exc}\n(the finished chunks are kept "
                        f"in {out}; rerun with --resume)") from None
        except KeyboardInterrupt:
            raise interrupted(kept) from None
    wall = time.perf_counter() - t0
    totals = df if isinstance(df, sw.SweepTotals) else sw.SweepTotals.of(df)
    if as_json:
        sys.stdout.write(json.dumps(_sweep_json(totals, wall), indent=2, allow_nan=False) + "\n")
        sys.stdout.flush()
    else:
        say(_sweep_summary(totals, wall))
    if envelope is not None:
        _write_envelope(df, launcher, envelope, stall, dpi, err=as_json)
    if report_file is not None:
        from ..studies.study_reports import sweep_report_html

        with reported_errors(str(config)):
            write_html_report(report_file, lambda: sweep_report_html(df, launcher, stall),
                              err=as_json)


def _stall_speed(text: str | None) -> float | None:
    """The --stall-speed in m/s (exit 2 for a bad one)."""
    from ..config.fields import missing_unit
    from ..config.units import parse_quantity

    if text is None:
        return None
    problem = missing_unit(text, "m/s")
    if problem is not None:
        raise fail(EXIT_INVALID, f"--stall-speed {text}: {problem.reason}")
    try:
        return parse_quantity(text, "m/s", "--stall-speed")
    except ValueError as exc:
        raise fail(EXIT_INVALID, str(exc)) from None


def _sweep_json(totals: Any, wall: float) -> dict[str, Any]:
    """The ``sweep --format json`` object: cases, status counts, the launch
    velocity range, wall time, where it was written, the sweep spec, version;
    from the sweep's totals (accumulated chunk by chunk)."""
    manifest = totals.attrs.get("uavlaunch") or {}
    run_info = totals.attrs.get("sweep_run", {})
    ok = bool(totals.status.get("ok"))
    return jsonable({
        "uavlaunch_version": manifest.get("uavlaunch_version", __version__),
        "cases": totals.cases,
        "status": dict(totals.status_counts()),
        "launch_velocity": {"min": totals.launch_velocity_min if ok else None,
                            "max": totals.launch_velocity_max if ok else None,
                            "unit": "m/s"},
        "wall_time": wall,
        "cases_computed": run_info.get("cases_computed", totals.cases),
        "out": str(run_info.get("out", "")),
        "chunks": manifest.get("chunks", 0),
        "sweep": manifest.get("sweep", {}),
    })


def _write_envelope(df: Any, launcher: Any, path: Path, stall: float | None, dpi: float,
                    err: bool = False) -> None:
    """The launch envelope chart of a payload-mass x tank-pressure grid sweep."""
    from ..results import plots

    df.attrs["launcher"] = launcher.name or ""
    try:
        fig = plots.envelope_chart(df, stall_speed=stall)
    except (KeyError, ValueError) as exc:
        raise fail(EXIT_INVALID, f"--envelope needs a full grid of payload.mass x "
                    f"tank.pressure_gauge: {exc}") from None
    save_figure(fig, path, dpi, tight=True)  # the legend sits below the axes
    fig.clear()
    say(f"wrote {path}", err=err)


def _sweep_summary(totals: Any, wall: float) -> str:
    """A few lines: cases, how many of each status, wall time, rate, where
    written; from the sweep's totals (accumulated chunk by chunk)."""
    manifest = totals.attrs.get("uavlaunch") or {}
    spec = manifest.get("sweep", {})
    run_info = totals.attrs.get("sweep_run", {})
    if spec.get("method") == "grid":
        shape = " x ".join(str(len(v)) for v in spec["vary"].values())
        what = f"{shape} grid over {', '.join(spec['vary'])}"
    else:
        what = (f"{spec.get('method')} sample of {', '.join(spec.get('vary', {}))}, "
                f"seed {spec.get('seed')}")
    computed = run_info.get("cases_computed", totals.cases)
    lines = [f"Sweep: {totals.cases} cases ({what})"]
    lines.append("  status        " + ", ".join(f"{k} {v}" for k, v in totals.status_counts()))
    if totals.status.get("ok"):
        lines.append(f"  launch speed  {totals.launch_velocity_min:.4g} .. "
                     f"{totals.launch_velocity_max:.4g} m/s (ok cases)")
    rate = computed / wall if wall > 0 else float("nan")
    lines.append(f"  wall time     {wall:.3g} s, {computed} cases computed ({rate:,.0f} cases/s)")
    if run_info.get("chunks_skipped"):
        lines.append(f"  resumed       {run_info['chunks_skipped']} chunks were already done, "
                     f"{run_info['chunks_computed']} computed now")
    n_files = manifest.get("chunks", 0)
    lines.append(f"wrote {run_info.get('out')} ({n_files} chunk file{'s' * (n_files != 1)} "
                 f"+ _manifest.json)")
    return "\n".join(lines)


def register(app: typer.Typer) -> None:
    """Add ``sweep`` to the command-line app."""
    app.command(name="sweep")(sweep_command)
