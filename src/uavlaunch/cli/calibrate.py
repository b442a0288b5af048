"""The ``uavlaunch calibrate`` command: fit launcher parameters to a
measured launch record (see :mod:`uavlaunch.calibration`).

Wired into the app by ``uavlaunch.cli`` with :func:`register`. Heavy
modules (scipy, matplotlib, the simulator) are imported when the command
runs, not when the CLI starts.
"""

from __future__ import annotations

import json
import sys
from contextlib import nullcontext
from pathlib import Path
from typing import Annotated, Any

import typer

from ..results.figures import DEFAULT_DPI
from .common import (
    Dpi,
    Format,
    ImageFormat,
    OutputFormat,
    plot_format_option,
)
from .report import ReportFile, check_report_path, write_html_report

__all__ = ["calibrate_command", "register"]


def register(app: typer.Typer) -> None:
    """Add the ``calibrate`` command to ``app``."""
    app.command(name="calibrate")(calibrate_command)


def calibrate_command(
    config: Annotated[
        Path,
        typer.Argument(metavar="CONFIG", help="Launcher file (.toml, .yaml or .yml): the "
                       "starting point.", show_default=False),
    ],
    fit: Annotated[
        list[str],
        typer.Option("--fit", metavar="PATH", show_default=False,
                     help="Config field to fit, e.g. --fit valve.effective_area "
                     "--fit shuttle.kinetic_friction (repeatable, at least one)."),
    ],
    testdata: Annotated[
        Path | None,
        typer.Argument(metavar="[TESTDATA]", help="Measured launch record (.csv or .parquet) "
                       "with units in the header, e.g. 'time \\[ms]', "
                       "'cylinder_pressure_gauge \\[bar]', 'displacement \\[m]'; or a "
                       "record of scalar lines only ('# launch_velocity = 26.1 +- 0.2 m/s').",
                       show_default=False),
    ] = None,
    bounds: Annotated[
        list[str] | None,
        typer.Option("--bounds", metavar="PATH=LOW:HIGH[unit]", show_default=False,
                     help="Range of a fitted field, e.g. --bounds valve.effective_area=1:10cm^2 "
                     "(default: a factor 10 around the start value); t0=20:30ms bounds the "
                     "time offset (repeatable)."),
    ] = None,
    sets: Annotated[
        list[str] | None,
        typer.Option("--set", metavar="SECTION.KEY=VALUE", show_default=False,
                     help="Override one setting of CONFIG before fitting (repeatable)."),
    ] = None,
    out: Annotated[
        Path,
        typer.Option("--out", "-o", metavar="DIR",
                     help="Output directory: fitted.toml, calibration.json, overlay.png."),
    ] = Path("calibration_out"),
    align: Annotated[
        bool,
        typer.Option("--align/--no-align",
                     help="Fit the record's time offset t0 (record time = model time + t0); "
                     "--no-align: the record's zero is the valve opening."),
    ] = True,
    measured: Annotated[
        list[str] | None,
        typer.Option("--measured", metavar="NAME=VALUE[unit]", show_default=False,
                     help="A scalar measurement, e.g. --measured launch_velocity=23.1m/s or "
                     "launch_velocity='23.1 +- 0.2 m/s' (default uncertainty 1 %; repeatable; "
                     "replaces one in the record's header)."),
    ] = None,
    sigma: Annotated[
        list[str] | None,
        typer.Option("--sigma", metavar="CHANNEL=VALUE[unit]", show_default=False,
                     help="Noise scale of a channel, e.g. --sigma cylinder_pressure_gauge=0.05bar "
                     "(default: estimated from the record; repeatable)."),
    ] = None,
    max_evaluations: Annotated[
        int, typer.Option("--max-evaluations", min=1, help="Simulation budget of the fit.")
    ] = 400,
    plot: Annotated[
        bool, typer.Option("--plot/--no-plot", help="Write the overlay plot overlay.png.")
    ] = True,
    plot_formats: Annotated[
        list[ImageFormat] | None,
        plot_format_option("the overlay plot"),
    ] = None,
    dpi: Dpi = DEFAULT_DPI,
    output_format: Format = OutputFormat.text,
    report_file: ReportFile = None,
    campaign: Annotated[
        Path | None,
        typer.Option("--campaign", metavar="FILE", show_default=False,
                     help="Fit one parameter set to several launches of a campaign file "
                     "(shared parameters, each launch at its own conditions)."),
    ] = None,
    on: Annotated[
        list[str] | None,
        typer.Option("--on", metavar="ID[,ID...]", show_default=False,
                     help="With --campaign: fit on these launches only (default: all)."),
    ] = None,
) -> None:
    """Fit config fields of CONFIG (and the record's time offset) to the measured TESTDATA.

    \b
    Example:
        uavlaunch calibrate examples/pl40_class.toml \\
            examples/pl40_test_launch.csv \\
            --fit valve.effective_area --fit shuttle.kinetic_friction \\
            --out calibration_out --report calibration.html
    """
    from ..config import ConfigError, load_config
    from .common import (
        EXIT_INVALID,
        assignments,
        check_output,
        console,
        fail,
        reported_errors,
        say,
    )

    bound_specs = assignments("--bounds", bounds, "KEY=VALUE", "valve.effective_area=1:10cm^2")
    measured_specs = assignments("--measured", measured, "KEY=VALUE", "launch_velocity=23.1m/s")
    sigma_specs = assignments("--sigma", sigma, "KEY=VALUE", "cylinder_pressure_gauge=0.05bar")
    check_output("--out", out, directory=True)  # before the fit, not after it
    check_report_path(report_file)
    as_json = output_format is OutputFormat.json

    with reported_errors(str(config)):
        launcher = load_config(config, sets or [])

    if campaign is not None or testdata is None or _scalar_only(testdata):
        if report_file is not None:
            raise fail(EXIT_INVALID, "--report: not available for a campaign fit yet; use "
                       "--format json or the files written to --out")
        _fit_launches(launcher, config, testdata, campaign, on or [], fit, bound_specs,
                      measured_specs, out, max_evaluations, sets, as_json)
        return

    with reported_errors(str(config)):
        from ..studies.calibration import T0, CalibrationError, calibrate
        from ..studies.sweep import parse_range
        from ..studies.testdata import TestDataError, load_test_data

        try:
            record = load_test_data(testdata, measured_specs)
        except TestDataError as exc:
            raise fail(EXIT_INVALID, f"invalid test data: {exc}") from None
        box: dict[str, Any] = {}
        for path, spec in bound_specs.items():
            if path == T0:
                box[T0] = spec  # read by calibrate(), in s unless a unit is given
                continue
            try:
                box[path] = parse_range(path, spec)
            except ConfigError as exc:
                raise fail(EXIT_INVALID, f"--bounds {path}={spec}: {exc}") from None

        err = console(err=True)
        busy = err.status("calibrating (the first simulation compiles, a few seconds)")

        def progress(evaluations: int, chi2: float) -> None:
            busy.update(f"calibrating: {evaluations} simulations, chi^2 {chi2:.5g}")

        try:
            with busy if err.is_terminal else nullcontext():
                result = calibrate(
                    launcher, record, fit, bounds=box, align=align, sigma=sigma_specs,
                    max_evaluations=max_evaluations,
                    progress=progress if err.is_terminal else None,
                )
        except (CalibrationError, TestDataError) as exc:
            raise fail(EXIT_INVALID, f"invalid calibration: {exc}") from None
        except ConfigError as exc:
            raise fail(EXIT_INVALID, f"invalid calibration (a fitted value or bound gives an "
                        f"invalid launcher):\n{exc}") from None

    inputs = {"config": str(config), "test_data_file": str(testdata),
              "sets": list(sets or []), "bounds_given": bound_specs,
              "measured_given": measured_specs, "sigma_given": sigma_specs}
    if as_json:
        sys.stdout.write(json.dumps(result.to_dict(inputs), indent=2, allow_nan=False) + "\n")
        sys.stdout.flush()
    else:
        say(result.report())
    with reported_errors(str(config)):
        if plot:
            import matplotlib

            matplotlib.use("Agg")  # files only
        formats = [str(f) for f in plot_formats or [ImageFormat.png]]
        written = result.save(out, inputs=inputs, plot=plot, formats=formats, dpi=dpi)
    for path in written:
        say(f"wrote {path}", err=as_json)
    if report_file is not None:
        from ..studies.study_reports import calibration_report_html

        with reported_errors(str(config)):
            write_html_report(report_file, lambda: calibration_report_html(result),
                              err=as_json)


def _scalar_only(path: Path) -> bool:
    """A CSV record holding '# name = value' lines and no table."""
    if path.suffix.lower() != ".csv" or not path.is_file():
        return False
    try:
        with path.open(encoding="utf-8-sig") as f:
            return all(not line.strip() or line.lstrip().startswith("#") for line in f)
    except (OSError, UnicodeDecodeError):
        return False


def _fit_launches(launcher, config, testdata, campaign_path, on, fit, bound_specs,
                  measured_specs, out, max_evaluations, sets, as_json=False) -> None:
    """calibrate --campaign FILE (or a scalar-only record): one parameter set
    fitted to the launches' scalar measurements and records
    (studies/campaign.py)."""
    import json

    import tomli_w

    from .. import __version__
    from ..config import ConfigError, load_config
    from ..studies.campaign import (
        CampaignError,
        fit_campaign,
        load_campaign,
        predict,
        record_as_launch,
    )
    from ..studies.designs import parse_range
    from ..studies.testdata import TestDataError
    from .common import EXIT_INVALID, fail, reported_errors, say

    if campaign_path is not None and testdata is not None:
        raise fail(EXIT_INVALID, "give a record TESTDATA or --campaign FILE, not both")
    if testdata is None and campaign_path is None:
        raise fail(EXIT_INVALID, "give the record TESTDATA or --campaign FILE")
    with reported_errors(str(config)):
        try:
            if campaign_path is not None:
                campaign = load_campaign(campaign_path)
                ids = [i.strip() for item in on for i in item.split(",") if i.strip()]
                launches = campaign.select(ids) if ids else list(campaign.launches)
                source = str(campaign_path)
            else:
                launches = [record_as_launch(testdata, measured_specs)]
                source = str(testdata)
            box = {p: parse_range(p, s) for p, s in bound_specs.items()}
            fitted = fit_campaign(launcher, launches, fit, box, max_evaluations)
        except (CampaignError, TestDataError, ConfigError) as exc:
            raise fail(EXIT_INVALID, f"invalid calibration: {exc}") from None
        from ..physics.packing import launcher_at
        from ..studies.sizing import format_value

        rows = predict(launcher, launches, fitted, role="calibration")
        result = launcher_at(launcher, fitted.values)
    lines = [f"Calibration of {config} on {len(launches)} launch(es) of {source} "
             f"(shared parameters; scalar measurements and records' time series):"]
    for p in fitted.parameters:
        lines.append(f"  {p:28s} {format_value(p, fitted.values[p], 5)} +- "
                     f"{format_value(p, fitted.std_errors[p], 2)}   "
                     f"(start {format_value(p, fitted.start[p], 5)})")
    lines.append(f"  chi2 {fitted.chi2:.4g} for {fitted.dof} degrees of freedom, "
                 f"{fitted.evaluations} simulations")
    for r in rows:
        lines.append(f"  {r['launch']:>8s} {r['quantity']:18s} measured {r['measured']:.5g} "
                     f"+- {r['sigma']:.2g}, model {r['predicted']:.5g} {r['unit']} "
                     f"({r['error_pct']:+.2f} %)")
    if not as_json:
        say("\n".join(lines))
    with reported_errors(str(config)):
        out.mkdir(parents=True, exist_ok=True)
        toml_path = out / "fitted.toml"
        header = f"# Fitted by uavlaunch {__version__} calibrate on {source}\n\n"
        toml_path.write_text(header + tomli_w.dumps(result.to_file_dict()), encoding="utf-8")
        if load_config(toml_path).to_dict() != result.to_dict():
            raise fail(EXIT_INVALID, f"{toml_path}: does not reload to the fitted launcher")
        json_path = out / "calibration.json"
        data = {"uavlaunch_version": __version__,
                "inputs": {"config": str(config), "source": source, "sets": list(sets or []),
                           "fit": list(fit), "bounds_given": bound_specs},
                "fit": fitted.to_dict(), "rows": rows, "config": result.to_dict()}
        from ..results.outputs import jsonable

        json_path.write_text(json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n",
                             encoding="utf-8")
    if as_json:  # the JSON alone on stdout, as for every command
        sys.stdout.write(json_path.read_text(encoding="utf-8"))
        sys.stdout.flush()
    say(f"wrote {toml_path}", err=as_json)
    say(f"wrote {json_path}", err=as_json)
