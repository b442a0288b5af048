"""The ``uavlaunch validate`` command: the published PL-40 points (a shipped
campaign) or your own campaign, predicted against measured, with the
verification cases against closed forms.

Registered with ``size`` by ``cli/design.py`` ``register(app)``. Exit codes:
0 every check passes, 1 one fails, 2 invalid input, 3 failed simulation."""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any

import typer

from . import common
from .files import SETS_HELP, check_json_path, load_launcher, null_context, out_console, write_json
from .report import ReportFile, check_report_path, write_html_report

# --------------------------------------------------------------------------
# validate


def _pf(passed: bool) -> str:
    return "PASS" if passed else "FAIL"


def _num(x: Any, spec: str, suffix: str = "") -> str:
    """A number formatted with ``spec`` (``"-"`` for a missing one)."""
    return "-" if x is None else f"{x:{spec}}{suffix}"


def _print_validation(results: Mapping[str, Any], source: str) -> None:
    from rich.table import Table

    console = out_console()
    console.print(f"Validation of {source}", markup=False)
    pub = results["published"]
    points = ", ".join(f"{p['mass']:g} kg -> {p['velocity']:g} m/s" for p in pub["points"])
    console.print(f"Published points: {points} ({pub['source']})", markup=False)
    console.print(f"Calibration: {results['rationale']}", markup=False)

    t = Table(title="1. Calibrate to ONE published point, predict the other",
              title_justify="left")
    for col in ("parameter", "assumed", "calibrated on", "fitted", "reproduced", "d ln v/d ln x",
                "predicted", "published", "error", "check"):
        t.add_column(col, justify="left" if col in ("parameter", "calibrated on") else "right")
    for r in results["calibration"]:
        t.add_row(
            f"{r['parameter']} ({r['role']})", r["assumed_text"],
            f"{r['calibrated_on_mass']:g} kg -> {r['calibrated_on_velocity']:g} m/s",
            r["fitted_text"], _num(r["reproduced_velocity"], ".6g", " m/s"),
            _num(r["sensitivity"], ".3g"),
            f"{r['predicted_mass']:g} kg: " + _num(r["predicted_velocity"], ".4g", " m/s"),
            f"{r['published_velocity']:g} m/s", _num(r["prediction_error_pct"], "+.2f", " %"),
            _pf(r["passed"]),
        )
    console.print(t)
    for r in results["calibration"]:
        if r.get("note"):
            console.print(f"  {r['parameter']} on {r['calibrated_on_mass']:g} kg: {r['note']}",
                          markup=False)
    u = Table(title="   reference: as assumed, nothing fitted",
              title_justify="left")
    for col in ("payload", "predicted", "published", "error"):
        u.add_column(col, justify="right")
    for r in results["uncalibrated"]:
        u.add_row(f"{r['mass']:g} kg", _num(r["predicted_velocity"], ".4g", " m/s"),
                  f"{r['published_velocity']:g} m/s", _num(r["error_pct"], "+.2f", " %"))
    console.print(u)

    v = Table(title="2. Verification against closed forms (docs/model.md section 9)",
              title_justify="left")
    for col in ("case", "error", "tolerance", "check"):
        v.add_column(col, justify="left" if col == "case" else "right")
    for r in results["verification"]:
        v.add_row(r["case"], _num(r["error"], ".3g"), f"{r['tolerance']:.3g}", _pf(r["passed"]))
    console.print(v)

    f = Table(title="3. Friction models (gravity-only must launch faster)", title_justify="left")
    for col in ("payload", "v pull-coupled", "v gravity-only", "difference", "max friction p-c",
                "max friction g-o", "ratio", "check"):
        f.add_column(col, justify="right")
    for r in results["friction"]:
        f.add_row(
            f"{r['mass']:g} kg", f"{r['velocity_pull_coupled']:.4g} m/s",
            f"{r['velocity_gravity_only']:.4g} m/s", f"{r['velocity_difference_pct']:+.2f} %",
            f"{r['max_friction_pull_coupled']:.4g} N", f"{r['max_friction_gravity_only']:.4g} N",
            f"{r['friction_ratio']:.3g}", _pf(r["passed"]),
        )
    console.print(f)
    if results["passed"]:
        console.print("All checks passed.", markup=False)
    else:
        console.print(f"{len(results['failed'])} check(s) FAILED: "
                      + "; ".join(results["failed"]), markup=False)


def validate_command(
    config: Annotated[
        Path | None,
        typer.Argument(metavar="[CONFIG]",
                       help="Launcher file (default: the reference examples/pl40_class.toml).",
                       show_default=False),
    ] = None,
    sets: Annotated[
        list[str] | None,
        typer.Option("--set", metavar="SECTION.KEY=VALUE", help=SETS_HELP, show_default=False),
    ] = None,
    secondary: Annotated[
        bool, typer.Option("--secondary/--no-secondary",
                           help="Also calibrate the shuttle mass (the secondary variant).")
    ] = True,
    output_format: common.Format = common.OutputFormat.text,
    json_alias: Annotated[
        bool, typer.Option("--json", hidden=True, help="Deprecated: --format json.")
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", metavar="FILE.json",
                     help="Write inputs, version, config and results as JSON.",
                     show_default=False),
    ] = None,
    report_file: ReportFile = None,
    campaign: Annotated[
        Path | None,
        typer.Option("--campaign", metavar="FILE", show_default=False,
                     help="Compare with your own measured launches (a campaign file, see "
                     "docs/campaigns.md) instead of the published PL-40 points."),
    ] = None,
    fit: Annotated[
        list[str] | None,
        typer.Option("--fit", metavar="PATH", show_default=False,
                     help="With --campaign: parameters to calibrate (repeatable)."),
    ] = None,
    calibrate_on: Annotated[
        list[str] | None,
        typer.Option("--calibrate-on", metavar="ID[,ID...]", show_default=False,
                     help="With --fit: calibrate on these launches, predict the others."),
    ] = None,
    leave_one_out: Annotated[
        bool, typer.Option("--leave-one-out",
                           help="With --fit: predict each launch from a fit to all the others.")
    ] = False,
    bounds: Annotated[
        list[str] | None,
        typer.Option("--bounds", metavar="PATH=LOW:HIGH[unit]", show_default=False,
                     help="Bounds of a fitted parameter (default: x10 either side)."),
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option("--plot", metavar="PNG", show_default=False,
                     help="With --campaign: write the predicted-vs-measured plot."),
    ] = None,
) -> None:
    """Validate against measured launches and verify against closed forms.

    Without --campaign: calibrates the valve effective area (and the shuttle
    mass) to ONE published PL-40 point (examples/pl40_published.toml),
    predicts the other, both ways; runs the verification cases of docs/model.md
    section 9 and compares the two friction models. With --campaign FILE:
    predicted against measured for every launch of your campaign, optionally
    calibrated on some (--fit, --calibrate-on) or cross-validated
    (--leave-one-out). Exit code 0 if every check passes, 1 if one fails.

    \b
    Example:
        uavlaunch validate --format json > validation.json
    """
    from ..studies.validation import report

    as_json = common.wants_json(output_format, json_alias)
    check_json_path(out)
    check_report_path(report_file)
    if campaign is not None:
        _validate_campaign(config, sets, campaign, fit or [], calibrate_on or [],
                           leave_one_out, bounds or [], plot, out, as_json)
        return
    if fit or calibrate_on or leave_one_out or bounds or plot:
        raise common.fail(common.EXIT_INVALID, "--fit, --calibrate-on, --leave-one-out, "
                          "--bounds and --plot need --campaign FILE")
    source = str(config) if config is not None else "examples/pl40_class.toml (reference)"
    with common.reported_errors(source):
        launcher = load_launcher(config, sets)
        err = common.console(err=True)
        busy = err.status("validating (calibration, verification cases, friction models)")
        with busy if err.is_terminal else null_context():
            data = report(launcher, source=source, secondary=secondary)
    data["inputs"]["set"] = list(sets or [])
    if out is not None:
        write_json(out, data)
    if as_json:
        sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")
        sys.stdout.flush()
    else:
        _print_validation(data["results"], source)
    if out is not None:
        common.say(f"wrote {out}", err=as_json)
    if report_file is not None:
        from ..studies.study_reports import validation_report_html

        with common.reported_errors(source):
            write_html_report(report_file, lambda: validation_report_html(data, launcher),
                              err=as_json)
    if not data["results"]["passed"]:
        raise typer.Exit(common.EXIT_FAILURE)


def _validate_campaign(config, sets, campaign_path, fit, calibrate_on, loo, bounds, plot,
                       out, as_json) -> None:
    from ..studies.campaign import (
        CampaignError,
        load_campaign,
        predicted_vs_measured_plot,
        validate_campaign,
    )
    from ..studies.designs import parse_range

    if config is None:
        raise common.fail(common.EXIT_INVALID, "--campaign: give the launcher file CONFIG")
    ids = [i.strip() for item in calibrate_on for i in item.split(",") if i.strip()]
    source = str(config)
    with common.reported_errors(source):
        launcher = load_launcher(config, sets)
        try:
            campaign = load_campaign(campaign_path)
            box = {p: parse_range(p, spec) for p, spec in
                   common.assignments("--bounds", bounds, "PATH=LOW:HIGH[unit]",
                                      "valve.effective_area=1:10cm^2").items()}
            err = common.console(err=True)
            busy = err.status(f"simulating the {len(campaign.launches)} launches of "
                              f"{campaign_path}")
            with busy if err.is_terminal else null_context():
                results = validate_campaign(launcher, campaign, fit=fit, calibrate_on=ids,
                                            loo=loo, bounds=box)
        except CampaignError as exc:
            raise common.fail(common.EXIT_INVALID, f"invalid campaign: {exc}") from None
    from .. import __version__

    data = {"uavlaunch_version": __version__,
            "inputs": {"config": source, "campaign": str(campaign_path), "set": list(sets or []),
                       "fit": fit, "calibrate_on": ids, "leave_one_out": loo,
                       "bounds": list(bounds)},
            "config": launcher.to_dict(), "results": results}
    written = []
    with common.reported_errors(source):
        if out is not None:
            write_json(out, data)
            written.append(out)
        if plot is not None:
            import matplotlib

            matplotlib.use("Agg")
            fig = predicted_vs_measured_plot(results)
            plot.parent.mkdir(parents=True, exist_ok=True)
            fig.savefig(plot, dpi=130, bbox_inches="tight")
            written.append(plot)
    if as_json:
        sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")
        sys.stdout.flush()
    else:
        _print_campaign(results, source)
    for path in written:
        common.say(f"wrote {path}", err=as_json)
    if not results["passed"]:
        raise typer.Exit(common.EXIT_FAILURE)


def _print_campaign(results: Mapping[str, Any], source: str) -> None:
    from rich.table import Table

    from ..studies.sizing import format_value

    console = out_console()
    label = " (SYNTHETIC data, made with the model)" if results["synthetic"] else ""
    console.print(f"Campaign {results['campaign']!r}{label}: {results['source']}", markup=False)
    console.print(f"Launcher: {source}", markup=False)
    for f in results.get("fits", []):
        fitted = ", ".join(f"{p} = {format_value(p, f['values'][p], 5)} +- "
                           f"{format_value(p, f['std_errors'][p], 2)}" for p in f["parameters"])
        on = ", ".join(f["calibrated_on"])
        console.print(f"Fitted on {on}: {fitted} (chi2 {f['chi2']:.3g}, dof {f['dof']})",
                      markup=False)
    t = Table(title="Predicted against measured (check: |error| <= 2 sqrt(sd^2 + sigma^2))",
              title_justify="left")
    for col in ("launch", "role", "quantity", "measured", "predicted", "error", "z", "check"):
        t.add_column(col, justify="left" if col in ("launch", "role", "quantity") else "right")
    for r in results["rows"]:
        unit = r["unit"]
        sd = r["predicted_sd"] or 0.0
        pred = "-" if r["predicted"] is None else (
            f"{r['predicted']:.4g} +- {sd:.2g} {unit}" if sd else f"{r['predicted']:.4g} {unit}")
        t.add_row(r["launch"], r["role"], r["quantity"],
                  f"{r['measured']:.4g} +- {r['sigma']:.2g} {unit}", pred,
                  _num(r["error_pct"], "+.2f", " %"), _num(r["z"], "+.2f"), _pf(r["passed"]))
    console.print(t)
    if results["passed"]:
        console.print("All checks passed.", markup=False)
    else:
        console.print(f"{len(results['failed'])} check(s) FAILED: "
                      + "; ".join(results["failed"]), markup=False)
