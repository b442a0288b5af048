"""Hostile input: every reproducer of the hardening issue (#10) gives a clear
ConfigError / ValueError naming the field (exit 2 on the command line), never
a hang, an unexpected exception or a silently changed value.

Each case here failed before the fix (hung, raised an unexpected exception
type, or was accepted); the fuzz test (test_fuzz.py) keeps the general rule.
"""

import math
import os
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from uavlaunch.cli import app
from uavlaunch.config import ConfigError, load_config
from uavlaunch.config.errors import shorten
from uavlaunch.config.units import QuantityError, parse_quantity
from uavlaunch.studies.targets import parse_condition

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PL40 = EXAMPLES / "pl40_class.toml"


# --------------------------------------------------------------------------
# the quantity parser


@pytest.mark.parametrize("text, unit, why", [
    ("80 mm**9**9**9", "m", "power"),          # pint evaluated the tower (a hang)
    ("80 mm^2^2", "m^2", "only one"),
    ("2 m)", "m", "parentheses"),              # TokenError
    ("2 (m", "m", "parentheses"),
    ("40 L/0", "m^3", "'0' is not part of a unit"),       # ZeroDivisionError
    ("40 L**-0", "m^3", "power"),              # KeyError
    ("1 " + "m*" * 3000 + "m", "m", "too long"),  # RecursionError
    ("1 bar**", "Pa", "between two units"),    # AssertionError
    ("2 m,m", "m", "',m' is not part of a unit"),         # was read as 2 mm
    ("2 m'", "m", "not part of a unit"),               # was accepted
    ("10 bar,", "Pa", "',' is not part of a unit"),       # was accepted
    ("1" * 400 + " m", "m", "too long"),
    ("1" * 45, "m", "more than 40"),
    ("1e308 km", "m", "finite"),
    ("1e16 Pa", "Pa", "out of range"),
    ("1e-40 m", "m", "out of range"),
    ("1 m^7", "m^7", "power"),
    ("1 ()", "", "parentheses"),
])
def test_bad_quantity_strings_name_the_problem(text, unit, why):
    with pytest.raises(QuantityError) as info:
        parse_quantity(text, unit, "cylinder.bore")
    message = str(info.value)
    assert why in message and "cylinder.bore" in message
    assert len(message) < 400  # the value is shortened


@pytest.mark.parametrize("text, unit, si", [
    ("2 dm^3/(s*bar)", "m^3/(s*Pa)", 2e-8),
    ("20 N*s^2/m^2", "kg/m", 20.0),
    ("20 W/(m^2*K)", "W/(m^2*K)", 20.0),
    ("1 N m", "J", 1.0),                       # a space multiplies
    ("2 (m/s)^2", "m^2/s^2", 2.0),
    ("1 m**-2", "1/m^2", 1.0),
    ("3 1/s", "1/s", 3.0),
    ("5 cm²", "m^2", 5e-4),
    ("20 degC", "K", 293.15),
    ("80 %", "", 0.8),
    ("0 m", "m", 0.0),
])
def test_units_engineers_write_still_parse(text, unit, si):
    assert parse_quantity(text, unit) == pytest.approx(si, rel=1e-12)


def test_huge_integer_names_the_field():
    with pytest.raises(QuantityError, match="tank.volume.*too large"):
        parse_quantity(10**400, "m^3", "tank.volume")   # OverflowError before


def test_messages_shorten_huge_values():
    nested = [1] * 9
    for _ in range(9):  # 9**10 items if printed whole
        nested = [nested] * 9
    assert len(shorten(nested)) <= 80
    assert len(shorten(10**5000)) <= 80  # str() of it raises ValueError
    assert len(shorten("x" * 10**6)) <= 80


# --------------------------------------------------------------------------
# conditions (--target, --limit, --threshold)


@pytest.mark.parametrize("text, why", [
    ("launch_velocity >= 9**9**9 m/s", "powers"),   # a hang before
    ("launch_velocity >= 10**400 m/s", "powers"),   # OverflowError before
    ("launch_velocity >= 1e308*10 m/s", "not finite"),
    ("launch_velocity >= " + "1" * 400 + " m/s", "too long"),
    ("launch_velocity >= 1/0 m/s", "cannot evaluate"),
    ("launch_velocity >= 2 m,m/s", "not part of a unit"),
    ("launch_velocity >= 2 m/s**9", "power"),
])
def test_bad_conditions_are_value_errors(text, why):
    with pytest.raises(ValueError, match=why):
        parse_condition(text)


def test_condition_arithmetic_still_works():
    assert parse_condition("launch_velocity >= 1.15*16 m/s").value == pytest.approx(18.4)
    assert parse_condition("launch_velocity >= 1e3*1e-2 m/s").value == pytest.approx(10.0)
    assert parse_condition("tank_pressure_final > 2 bar").value == pytest.approx(2e5)


# --------------------------------------------------------------------------
# launcher files


def _error(path, *sets):
    with pytest.raises(ConfigError) as info:
        load_config(path, sets)
    return str(info.value)


def test_yaml_alias_bomb_is_refused_fast(tmp_path):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)]
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    assert "more than 100,000 values" in _error(path)


def test_yaml_duplicate_key_is_refused(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("tank:\n  volume: 1\n  volume: 2\n")
    assert "key 'volume' given twice (line 2 and line 3)" in _error(path)


def test_top_level_list_is_not_printed_whole(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("".join(f"- {'x' * 50}\n" for _ in range(200)))
    message = _error(path)
    assert "expected a table of sections" in message and len(message) < 400


def test_deep_dotted_toml_header_is_refused(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("[" + ".".join(["a"] * 400) + "]\nx = 1\n")
    assert "nested too deeply" in _error(path)
    path.write_text("[" + ".".join(["a"] * 10**5) + "]\n")  # minutes in tomllib
    assert "characters long" in _error(path)


@pytest.mark.parametrize("suffix, text", [
    (".toml", "x = " + "[" * 3000 + "]" * 3000),
    (".yaml", "x: " + "[" * 3000 + "]" * 3000),
])
def test_deep_nesting_is_refused(tmp_path, suffix, text):
    path = tmp_path / f"deep{suffix}"
    path.write_text(text.replace("[" * 3000, "[\n" * 3000).replace("]" * 3000, "]\n" * 3000))
    assert "nested too deeply" in _error(path)


def test_large_file_is_refused_before_reading(tmp_path):
    path = tmp_path / "huge.toml"
    with path.open("wb") as f:
        f.truncate(3 * 10**9)  # sparse: no disk used
    assert "too large (3,000,000,000 bytes" in _error(path)


def test_utf8_bom_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_text(PL40.read_text(encoding="utf-8"), encoding="utf-8-sig")
    assert load_config(path) == load_config(PL40)


def test_latin1_byte_is_not_a_yaml_error(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes(PL40.read_text().replace("(estimated)", "(estim\xe9)").encode("latin-1"))
    assert "not UTF-8 text: byte 0xe9 at line 13" in _error(path)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_not_regular_files_say_what_they_are(tmp_path):
    (tmp_path / "dir.toml").mkdir()
    os.mkfifo(tmp_path / "fifo.toml")       # opening it would block
    os.symlink(tmp_path / "loop.toml", tmp_path / "loop.toml")
    os.symlink("/dev/zero", tmp_path / "dev.toml")
    assert "is a directory" in _error(tmp_path / "dir.toml")
    assert "is a FIFO" in _error(tmp_path / "fifo.toml")
    assert "symbolic links" in _error(tmp_path / "loop.toml")
    assert "is a device" in _error(tmp_path / "dev.toml")
    assert "file not found" in _error(tmp_path / "missing.toml")


# --------------------------------------------------------------------------
# fields


@pytest.mark.parametrize("setting, why", [
    ('model.hose.enabled="yes"', "true or false"),
    ('model.hose.enabled="on"', "true or false"),
    ("model.hose.enabled=1", "true or false"),
    ('model.inlet_momentum="on"', "true or false"),
    ("solver.max_steps=18446744073709551616", "less than or equal to 1000000000"),
    ("solver.max_steps=true", "whole number"),
    ("solver.t_max='5e-324 s'", "out of range"),   # ZeroDivisionError before
    ("solver.t_max='1e-9 s'", ">= 1e-06 s"),
    ("solver.dt='1e-12 s'", ">= 1e-09 s"),
    ("tank.temperature='1.797e308 K'", "out of range"),  # ZeroDivisionError before
    ("tank.temperature='1e5 K'", "<= 2000 K"),
    ("environment.temperature='1e9 K'", "<= 2000 K"),
    ("tank.volume=" + "1" * 400, "too large"),
    ("tank.volume=" + "[" * 2000 + "]" * 2000, "too long"),
])
def test_bad_settings_name_the_field(setting, why):
    message = _error(PL40, setting)
    assert setting.partition("=")[0] in message and why in message


def test_true_is_still_a_boolean():
    assert load_config(PL40, ["model.hose.enabled=true"]).model.hose.enabled is True


def test_zero_gravity_gives_a_finite_g_load(pl40, recwarn):
    from uavlaunch.simulation import simulate

    base = simulate(pl40).summary
    weightless = simulate(pl40.replace("environment.gravity", 0.0)).summary
    # g is the standard gravity 9.80665 m/s^2, whatever environment.gravity says
    assert base.peak_acceleration_g == pytest.approx(base.peak_acceleration / 9.80665, rel=1e-15)
    assert math.isfinite(weightless.peak_acceleration_g)
    assert weightless.peak_acceleration_g == pytest.approx(
        weightless.peak_acceleration / 9.80665, rel=1e-15)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_short_wheelbase_that_tips_is_a_config_error(pl40):
    from uavlaunch.simulation import simulate

    tipping = pl40.replace_many({
        "shuttle.wheelbase": 0.04, "shuttle.cg": [0.02, 0.05], "shuttle.pull_point": [0.02, -0.05],
        "payload.parts.0.cg": [0.02, 0.25], "payload.parts.1.cg": [0.02, 0.25],
    })
    with pytest.raises(ConfigError, match="cannot rest on the rail"):
        simulate(tipping)   # exit 3 "cannot rest on the rail" before


def test_cli_exit_2_for_unit_tower():
    res = CliRunner().invoke(app, ["run", str(PL40), "--set", "cylinder.bore=80 mm**9**9**9"])
    assert res.exit_code == 2, res.output
    assert "cylinder.bore" in res.output and "Traceback" not in res.output


# --------------------------------------------------------------------------
# studies and outputs (through the command line, in-process)

runner = CliRunner()


def _cli(*args):
    res = runner.invoke(app, [str(a) for a in args])
    assert "Traceback" not in res.output
    return res


@pytest.mark.parametrize("args, why", [
    (["sweep", PL40, "--vary", "tank.pressure_gauge=1:12:1000000000000000bar"],
     "more than 10,000,000"),
    (["sweep", PL40, "--sample", "random", "--n", "1000000000", "--range", "payload.mass=5:45kg"],
     "about 320 GB"),
    (["sweep", PL40, "--vary", "payload.mass=1:2:4000kg", "--vary", "tank.volume=1:2:4000L"],
     "the grid has 16,000,000 cases"),
    (["montecarlo", PL40, "--n", "1000000000", "--uncertain", "payload.mass=normal(10kg,1kg)"],
     "more than 10,000,000"),
    (["montecarlo", PL40, "--n", "8", "--uncertain", "payload.mass=normal(10kg,1kg)",
      "--threshold", "launch_velocity < 9**9**9 m/s"], "powers"),
    (["size", PL40, "--vary", "tank.pressure_gauge=1:12bar", "--target",
      "launch_velocity >= 10**400 m/s"], "powers"),
    (["size", PL40, "--vary", "tank.pressure_gauge=1:12bar", "--vary", "payload.mass=1:10kg",
      "--target", "launch_velocity >= 20 m/s"], "--vary given 2 times"),
    (["size", PL40, "--vary", "tank.pressure_gauge=1:12bar", "--at", "tank.pressure_gauge=5bar",
      "--target", "launch_velocity >= 20 m/s"], "this is the --vary variable"),
    (["run", PL40, "--out", "/proc/x.json"], "--out /proc/x.json: cannot write"),
    (["flight", PL40, "--out", "/proc/x.json"], "--out /proc/x.json: cannot write"),
    (["card", PL40, "--out", "/proc/x.html"], "--out /proc/x.html: cannot write"),
    (["sequence", PL40, "--out", "/proc/x.json"], "--out /proc/x.json: cannot write"),
    (["report", PL40, "--out", "/proc/x.html"], "--out /proc/x.html: cannot write"),
    (["flight", PL40, "--report", "/proc/x.html"], "--report /proc/x.html: cannot write"),
    (["run", PL40, "--set", "tank.volume=40 L/0"], "tank.volume"),
    (["run", PL40, "--set", "cylinder.bore=80 mm**9**9**9"], "cylinder.bore"),
])
def test_cli_hostile_values_exit_2(tmp_path, args, why):
    if args[0] == "sweep":
        args = [*args, "--out", tmp_path / "sweep"]
    res = _cli(*args)
    assert res.exit_code == 2, res.output
    assert why in " ".join(res.output.split())


def test_run_out_directory_is_refused(tmp_path):
    res = _cli("run", PL40, "--out", tmp_path)
    assert res.exit_code == 2 and "unknown output format" in res.output
    (tmp_path / "a.json").mkdir()
    res = _cli("run", PL40, "--out", tmp_path / "a.json")
    assert res.exit_code == 2 and "is a directory" in res.output


def test_calibrate_checks_out_before_fitting(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    res = _cli("calibrate", PL40, EXAMPLES / "pl40_test_launch.csv", "--fit",
               "valve.effective_area=1:10cm^2", "--out", blocker / "sub")
    assert res.exit_code == 2, res.output
    assert "is not a directory" in res.output and "Fitted" not in res.output


def test_bad_scheduler_is_refused_before_out_is_made(tmp_path):
    out = tmp_path / "sweep"
    res = _cli("sweep", PL40, "--vary", "payload.mass=5:10:2kg", "--scheduler", "not a url",
               "--out", out)
    assert res.exit_code == 2 and "not a dask scheduler address" in res.output
    assert not out.exists()


def test_sweep_that_wrote_only_its_manifest_can_be_rerun(pl40, tmp_path):
    from uavlaunch.studies import sweep as sw

    out = tmp_path / "sweep"
    sw.sweep(pl40, {"payload.mass": "5:10:2kg"}, out=out, progress=False, _max_chunks=0)
    assert [p.name for p in out.iterdir()] == [sw.MANIFEST]
    df = sw.sweep(pl40, {"payload.mass": "5:10:2kg"}, out=out, progress=False)
    assert len(df) == 2


def test_sample_sweep_resumes_with_its_recorded_seed(pl40, tmp_path):
    from uavlaunch.studies import sweep as sw

    out = tmp_path / "sample"
    first = sw.sweep(pl40, {"payload.mass": "5:45kg"}, sample="random", n=4, out=out,
                     chunk_size=2, progress=False, _max_chunks=1)
    seed = first.attrs["uavlaunch"]["sweep"]["seed"]
    # the same command again (no seed given): the seed comes from the manifest
    res = _cli("sweep", PL40, "--sample", "random", "--n", "4", "--range",
               "payload.mass=5:45kg", "--chunk-size", "2", "--out", out, "--resume",
               "--no-progress")
    assert res.exit_code == 0, res.output
    assert f"seed {seed}" in res.output and "1 chunks were already done" in res.output


def test_small_sobol_base_warns(pl40):
    from uavlaunch.studies.sensitivity import sobol

    result = sobol(pl40, {"payload.mass": "normal(10kg, 1kg)",
                          "valve.effective_area": "uniform(4cm^2, 6cm^2)"}, 2, seed=1,
                   progress=False, num_resamples=10)
    assert any("too few for Sobol' indices" in w for w in result.warnings)


def test_loose_rtol_does_not_relax_the_audit(pl40):
    from uavlaunch.simulation import SimulationError, simulate

    # rtol 1e-2 closed its audit at 2.1e-4 and passed under a 10 x rtol rule
    with pytest.raises(SimulationError, match="energy audit failed.*exceeds 0.0001"):
        simulate(pl40.replace("solver.rtol", 1e-2))
    coarse = simulate(pl40.replace_many({"solver.rtol": 1e-2,
                                         "solver.max_energy_residual": 1e-2}))
    assert 1e-4 < abs(coarse.summary.energy_audit_residual) < 1e-2


def _record_with_header(tmp_path, old, new):
    path = tmp_path / "record.csv"
    text = (EXAMPLES / "pl40_test_launch.csv").read_text(encoding="utf-8")
    assert old in text
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


@pytest.mark.parametrize("extra, why", [
    (["--bounds", "valve.effective_area=1cm^2**9**9:10cm^2"], "valve.effective_area"),
    (["--measured", "launch_velocity=23 m/s**9**9"], "launch_velocity"),
    (["--measured", "launch_velocity=23 m/0"], "launch_velocity"),
    (["--sigma", "cylinder_pressure_gauge=0.05 bar)"], "cylinder_pressure_gauge"),
])
def test_calibrate_hostile_units_exit_2(tmp_path, extra, why):
    res = _cli("calibrate", PL40, EXAMPLES / "pl40_test_launch.csv", "--fit",
               "valve.effective_area", *extra, "--out", tmp_path / "cal")
    assert res.exit_code == 2, res.output
    assert why in res.output and "Fitted" not in res.output


def test_record_header_with_a_bad_unit_exits_2(tmp_path):
    record = _record_with_header(tmp_path, "[bar]", "[bar**]")   # AssertionError before
    res = _cli("calibrate", PL40, record, "--fit", "valve.effective_area", "--out",
               tmp_path / "cal")
    assert res.exit_code == 2, res.output
    assert "bar**" in res.output and "Assertion" not in res.output


@pytest.mark.parametrize("dist", ["normal(10 kg**9**9**9, 1 kg)", "normal(10 (kg, 1 kg)",
                                  "uniform(5 kg, 1" + "0" * 400 + " kg)"])
def test_montecarlo_hostile_distributions_exit_2(dist):
    res = _cli("montecarlo", PL40, "--n", "4", "--uncertain", f"payload.mass={dist}",
               "--no-progress")
    assert res.exit_code == 2, res.output
    assert "payload.mass" in res.output


@pytest.mark.parametrize(("text", "example"), [
    ("launch_velocity >= 18", "'launch_velocity >= 18 m/s'"),
    ("tank_pressure_final > 2", "'tank_pressure_final > 2 bar'"),
])
def test_a_condition_on_a_dimensional_quantity_needs_its_unit(text, example):
    """A bare number in --target/--limit/--threshold would be read as SI (18 m/s
    happens to be right, 2 Pa is a slip): like a file value, it needs a unit."""
    with pytest.raises(ValueError, match="give a unit, for example " + re.escape(example)):
        parse_condition(text)
    # a dimensionless quantity takes a bare number
    assert parse_condition("peak_acceleration_g <= 14").value == 14.0
