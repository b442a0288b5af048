"""Design sweeps (uavlaunch.studies.sweep and ``uavlaunch sweep``): specs, sampling,
the chunked Parquet dataset, resume, xarray conversion, the command line."""

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from uavlaunch import __version__
from uavlaunch.cli import app
from uavlaunch.config import ConfigError
from uavlaunch.engine.batch import simulate_designs
from uavlaunch.studies import sweep as sw

PL40 = Path(__file__).parents[1] / "examples" / "pl40_class.toml"
GRID = {"tank.pressure_gauge": "6:10:3bar", "payload.mass": "10:40:3kg"}
PRESSURES = [6e5, 8e5, 10e5]
MASSES = [10.0, 25.0, 40.0]

runner = CliRunner()


def chunk_files(out):
    return sorted(p for p in Path(out).iterdir() if p.name.startswith("chunk-"))


def stamps(paths):
    return {p.name: (os.stat(p).st_ino, os.stat(p).st_mtime_ns) for p in paths}


@pytest.fixture(scope="module")
def grid_run(pl40, tmp_path_factory):
    """The 3 x 3 grid written in chunks of 4 cases (3 chunk files)."""
    out = tmp_path_factory.mktemp("grid") / "sweep.parquet"
    df = sw.sweep(pl40, GRID, out=out, chunk_size=4, progress=False)
    return out, df


# -- specs -----------------------------------------------------------------


def test_grid_spec_values_and_units():
    assert sw.parse_values("tank.pressure_gauge", "4:12:9bar").tolist() == [
        4e5, 5e5, 6e5, 7e5, 8e5, 9e5, 10e5, 11e5, 12e5
    ]
    assert sw.parse_values("payload.mass", "5:45:41kg").tolist() == [float(m) for m in range(5, 46)]
    assert sw.parse_values("tank.pressure_gauge", "8bar").tolist() == [8e5]
    assert sw.parse_values("tank.pressure_gauge", "8 bar").tolist() == [8e5]
    # bare numbers are SI; a number's own unit wins over the trailing one
    assert sw.parse_values("tank.pressure_gauge", "1e5:3e5:3Pa").tolist() == [1e5, 2e5, 3e5]
    assert sw.parse_values("tank.pressure_gauge", "4bar:1.2MPa:3").tolist() == [4e5, 8e5, 12e5]
    assert sw.parse_values("cylinder.bore", "60:100:3 mm").tolist() == [0.06, 0.08, 0.1]
    assert sw.parse_values("shuttle.cg.0", "10,20,25cm").tolist() == [0.1, 0.2, 0.25]
    assert sw.parse_values("shuttle.cg.0", "0.1m,200mm").tolist() == [0.1, 0.2]
    # linspace round-off is snapped to the decimal
    assert sw.parse_values("shuttle.kinetic_friction", "0:0.1:11").tolist()[3] == 0.03
    np.testing.assert_allclose(sw.parse_values("rail.angle", "5:15:3deg"),
                               np.radians([5, 10, 15]), rtol=1e-15)
    np.testing.assert_allclose(sw.parse_values("tank.temperature", "10:30:3degC"),
                               [283.15, 293.15, 303.15], rtol=1e-15)
    # Python forms: (start, stop, count), arrays, scalars, quantity strings
    assert sw.parse_values("payload.mass", (5, 15, 3)).tolist() == [5.0, 10.0, 15.0]
    assert sw.parse_values("tank.pressure_gauge", ("4 bar", "8 bar", 2)).tolist() == [4e5, 8e5]
    assert sw.parse_values("payload.mass", np.array([1.0, 2.0])).tolist() == [1.0, 2.0]
    assert sw.parse_values("payload.mass", 7).tolist() == [7.0]
    axes = sw.grid({"tank.pressure_gauge": "4:12:9bar"}, payload__mass="5:45:41kg")
    assert list(axes) == ["tank.pressure_gauge", "payload.mass"]
    assert [len(v) for v in axes.values()] == [9, 41]


@pytest.mark.parametrize("path, spec", [
    ("payload.mass", "5:45:4.5kg"),      # count not whole
    ("payload.mass", "5:45:0kg"),        # count < 1
    ("payload.mass", "5:45:3bar"),       # wrong dimension
    ("payload.mass", "5:45"),            # a range, not a grid axis
    ("payload.mass", "5:45:3:1kg"),
    ("payload.mass", "5:6:1kg"),         # COUNT 1 with START != STOP
    ("payload.mass", "5:5:3kg"),         # START == STOP with COUNT > 1
    ("payload.mass", "5,5kg"),           # repeated value
    ("payload.mass", "heavy"),
    ("payload.mass", "5:45:3furlong"),
])
def test_bad_grid_specs(path, spec):
    with pytest.raises(ConfigError) as info:
        sw.parse_values(path, spec)
    assert path in str(info.value)


def test_field_unit():
    assert sw.field_unit("tank.pressure_gauge") == "Pa"
    assert sw.field_unit("payload.mass") == "kg"
    assert sw.field_unit("shuttle.cg.0") == "m"
    assert sw.field_unit("payload.cg.1") == "m"
    assert sw.field_unit("valve.effective_area") == "m^2"
    assert sw.field_unit("rail.angle") == "rad"
    assert sw.field_unit("shuttle.kinetic_friction") == ""
    for bad in ("tank.nothing", "shuttle.cg", "shuttle.mass.0", "model.friction", "x"):
        with pytest.raises(ConfigError):
            sw.field_unit(bad)


def test_full_factorial_order():
    cases = sw.full_factorial({"a": np.array([1.0, 2.0]), "b": np.array([10.0, 20.0, 30.0])})
    assert cases["a"].tolist() == [1, 1, 1, 2, 2, 2]  # the first path varies slowest
    assert cases["b"].tolist() == [10, 20, 30, 10, 20, 30]


@pytest.mark.parametrize("method", ["random", "lhs"])
def test_sampling_reproducible_and_inside(method):
    ranges = {"tank.pressure_gauge": "4:12bar", "payload.mass": (5.0, 45.0)}
    a = sw.sample(ranges, 50, method, seed=7)
    b = sw.sample(ranges, 50, method, seed=7)
    c = sw.sample(ranges, 50, method, seed=8)
    for path in ranges:
        np.testing.assert_array_equal(a[path], b[path])
        assert not np.array_equal(a[path], c[path])
        assert len(a[path]) == 50
    assert np.all((a["tank.pressure_gauge"] >= 4e5) & (a["tank.pressure_gauge"] < 12e5))
    assert np.all((a["payload.mass"] >= 5) & (a["payload.mass"] < 45))
    if method == "lhs":  # one point in each of the 50 strata of every axis
        for path, (lo, hi) in {"tank.pressure_gauge": (4e5, 12e5), "payload.mass": (5, 45)}.items():
            strata = np.floor((a[path] - lo) / (hi - lo) * 50).astype(int)
            assert sorted(strata.tolist()) == list(range(50))


def test_sample_spec_and_errors():
    spec = sw.make_spec({"payload.mass": "5:45kg"}, sample="lhs", n=10)
    assert spec.method == "lhs" and spec.n == 10 and isinstance(spec.seed, int)  # seed recorded
    assert spec.vary == {"payload.mass": [5.0, 45.0]}
    np.testing.assert_array_equal(spec.cases()["payload.mass"], spec.cases()["payload.mass"])
    for kwargs in ({"sample": "sobol", "n": 5}, {"sample": "lhs"}, {"sample": "lhs", "n": 0}):
        with pytest.raises(ConfigError):
            sw.make_spec({"payload.mass": "5:45kg"}, **kwargs)
    with pytest.raises(ConfigError):
        sw.parse_range("payload.mass", "45:5kg")
    with pytest.raises(ConfigError):
        sw.parse_range("payload.mass", "5:10:3kg")
    assert sw.parse_range("tank.pressure_gauge", "4:12bar") == (4e5, 12e5)


def test_design_table():
    spec = sw.make_spec(GRID)
    table = sw.design_table(spec)
    assert list(table.columns) == ["case", "tank.pressure_gauge", "payload.mass"]
    assert table["case"].tolist() == list(range(9))
    assert spec.shape == (3, 3) and spec.n_cases == 9


# -- a grid sweep on disk ---------------------------------------------------


def test_grid_sweep_rows_inputs_status(grid_run):
    out, df = grid_run
    assert len(df) == 9 and df["case"].tolist() == list(range(9))
    assert list(df.columns[:4]) == ["case", "tank.pressure_gauge", "payload.mass", "status"]
    cases = sw.full_factorial({"tank.pressure_gauge": PRESSURES, "payload.mass": MASSES})
    for path, values in cases.items():
        np.testing.assert_array_equal(df[path].to_numpy(), values)
    assert (df["status"] == "ok").all()
    assert df.attrs["sweep_run"]["cases_computed"] == 9


def test_grid_sweep_files_and_metadata(grid_run, pl40):
    out, df = grid_run
    manifest = json.loads((out / "_manifest.json").read_text())
    assert manifest["uavlaunch_version"] == __version__
    assert manifest["config"] == json.loads(json.dumps(pl40.to_dict()))
    assert manifest["sweep"] == {"method": "grid", "vary": {"tank.pressure_gauge": PRESSURES,
                                                            "payload.mass": MASSES},
                                 "n": None, "seed": None}
    assert manifest["chunk_size"] == 4 and manifest["cases"] == 9 and manifest["chunks"] == 3
    assert "created" in manifest
    files = chunk_files(out)
    assert [p.name for p in files] == [f"chunk-{i:06d}.parquet" for i in range(3)]
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporaries left
    for i, path in enumerate(files):
        meta = json.loads(pq.read_schema(path).metadata[b"uavlaunch"])
        assert meta["uavlaunch_version"] == __version__
        assert meta["config"] == manifest["config"]
        assert meta["sweep"] == manifest["sweep"]
        assert meta["chunk"] == i and meta["cases"] == [4 * i, min(4 * i + 4, 9)]


def test_grid_sweep_physics_and_equal_to_simulate_designs(grid_run, pl40):
    out, df = grid_run
    v = df.pivot(index="tank.pressure_gauge", columns="payload.mass",
                 values="launch_velocity").to_numpy()
    assert np.all(np.diff(v, axis=0) > 0)  # rises with pressure
    assert np.all(np.diff(v, axis=1) < 0)  # falls with mass
    cases = sw.full_factorial({"tank.pressure_gauge": PRESSURES, "payload.mass": MASSES})
    direct = simulate_designs(pl40, cases)
    pd.testing.assert_frame_equal(df.drop(columns="case"), direct)


def test_reload(grid_run):
    out, df = grid_run
    loaded = sw.load_sweep(out)
    pd.testing.assert_frame_equal(loaded, df)
    assert loaded.attrs["uavlaunch"]["cases"] == 9
    plain = pd.read_parquet(out).sort_values("case").reset_index(drop=True)
    pd.testing.assert_frame_equal(plain, df)


def test_in_memory_equals_on_disk(grid_run, pl40):
    _, df = grid_run
    mem = sw.sweep(pl40, GRID, chunk_size=4, progress=False)
    pd.testing.assert_frame_equal(mem, df)


def test_to_xarray(grid_run):
    out, df = grid_run
    ds = sw.to_xarray(sw.load_sweep(out))
    assert ds["launch_velocity"].dims == ("tank.pressure_gauge", "payload.mass")
    assert ds["tank.pressure_gauge"].values.tolist() == PRESSURES
    assert ds["payload.mass"].values.tolist() == MASSES
    assert ds["tank.pressure_gauge"].attrs["units"] == "Pa"
    assert ds.attrs["uavlaunch_version"] == __version__
    v = ds["launch_velocity"].sel({"tank.pressure_gauge": 8e5, "payload.mass": 25.0}).item()
    row = df[(df["tank.pressure_gauge"] == 8e5) & (df["payload.mass"] == 25.0)]
    assert v == row["launch_velocity"].item()
    same = sw.to_xarray(df, ["tank.pressure_gauge", "payload.mass"])
    assert same["launch_velocity"].shape == (3, 3)
    with pytest.raises(ValueError, match="not one full grid"):
        sw.to_xarray(df.iloc[:5], ["tank.pressure_gauge", "payload.mass"])


def test_sample_sweep_and_no_xarray(pl40, tmp_path):
    ranges = {"tank.pressure_gauge": "6:10bar", "payload.mass": "10:40kg"}
    df = sw.sweep(pl40, ranges, sample="lhs", n=12, seed=3, out=tmp_path / "s", chunk_size=5,
                  progress=False)
    want = sw.sample(ranges, 12, "lhs", seed=3)
    np.testing.assert_array_equal(df["payload.mass"].to_numpy(), want["payload.mass"])
    assert (df["status"] == "ok").all() and len(chunk_files(tmp_path / "s")) == 3
    with pytest.raises(ValueError, match="grid"):
        sw.to_xarray(df)


# -- resume -----------------------------------------------------------------


def test_resume_recomputes_only_missing_chunks(pl40, tmp_path, grid_run):
    _, fresh = grid_run
    out = tmp_path / "sweep.parquet"
    sw.sweep(pl40, GRID, out=out, chunk_size=2, progress=False)
    files = chunk_files(out)
    assert len(files) == 5
    files[2].unlink()
    kept = stamps(files[:2] + files[3:])
    df = sw.sweep(pl40, GRID, out=out, chunk_size=2, resume=True, progress=False)
    assert df.attrs["sweep_run"]["chunks_computed"] == 1
    assert df.attrs["sweep_run"]["cases_computed"] == 2
    assert df.attrs["sweep_run"]["chunks_skipped"] == 4
    assert stamps([out / name for name in kept]) == kept  # the others were not rewritten
    assert files[2].exists()
    pd.testing.assert_frame_equal(df, fresh)


def test_resume_after_interrupted_run(pl40, tmp_path, grid_run):
    _, fresh = grid_run
    out = tmp_path / "sweep.parquet"
    partial = sw.sweep(pl40, GRID, out=out, chunk_size=2, progress=False, _max_chunks=2)
    assert len(partial) == 4 and len(chunk_files(out)) == 2  # as if killed after two chunks
    with pytest.raises(sw.SweepOutputError, match="unfinished"):
        sw.load_sweep(out)
    (out / ".chunk-000002.parquet.tmp-1-2").write_bytes(b"half a file")  # a killed write
    kept = stamps(chunk_files(out))
    df = sw.sweep(pl40, GRID, out=out, chunk_size=2, resume=True, progress=False)
    assert df.attrs["sweep_run"]["chunks_computed"] == 3
    assert stamps([out / name for name in kept]) == kept
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
    pd.testing.assert_frame_equal(df, fresh)


def test_failed_chunk_keeps_finished_ones(pl40, tmp_path, grid_run, monkeypatch):
    import uavlaunch.engine.batch as batch

    _, fresh = grid_run
    out = tmp_path / "sweep.parquet"
    real = batch.simulate_designs
    calls = []

    def flaky(launcher, changes, check=True):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("worker lost")
        return real(launcher, changes, check=check)

    monkeypatch.setattr(batch, "simulate_designs", flaky)
    with pytest.raises(sw.SweepError, match="chunk 2 .*worker lost"):
        sw.sweep(pl40, GRID, out=out, chunk_size=2, progress=False)
    assert len(chunk_files(out)) == 2
    monkeypatch.setattr(batch, "simulate_designs", real)
    df = sw.sweep(pl40, GRID, out=out, chunk_size=2, resume=True, progress=False)
    pd.testing.assert_frame_equal(df, fresh)


def test_refuses_existing_output_without_resume(pl40, grid_run):
    out, _ = grid_run
    with pytest.raises(sw.SweepOutputError, match="--resume"):
        sw.sweep(pl40, GRID, out=out, chunk_size=4, progress=False)


def test_refuses_mismatched_resume(pl40, grid_run):
    out, _ = grid_run
    before = stamps(chunk_files(out))
    other_grid = {"tank.pressure_gauge": "6:10:5bar", "payload.mass": "10:40:3kg"}
    with pytest.raises(sw.SweepOutputError, match="sweep spec"):
        sw.sweep(pl40, other_grid, out=out, chunk_size=4, resume=True, progress=False)
    with pytest.raises(sw.SweepOutputError, match="base config"):
        sw.sweep(pl40.replace("tank.volume", "50 L"), GRID, out=out, chunk_size=4, resume=True,
                 progress=False)
    with pytest.raises(sw.SweepOutputError, match="chunk size"):
        sw.sweep(pl40, GRID, out=out, chunk_size=3, resume=True, progress=False)
    swapped = {"payload.mass": "10:40:3kg", "tank.pressure_gauge": "6:10:3bar"}
    with pytest.raises(sw.SweepOutputError):
        sw.sweep(pl40, swapped, out=out, chunk_size=4, resume=True, progress=False)
    assert stamps(chunk_files(out)) == before


def test_resume_into_foreign_directory(pl40, tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(sw.SweepOutputError, match="not a sweep directory"):
        sw.sweep(pl40, GRID, out=tmp_path, resume=True, progress=False)
    empty = tmp_path / "empty"
    empty.mkdir()
    df = sw.sweep(pl40, GRID, out=empty, resume=True, progress=False)  # nothing there yet
    assert len(df) == 9


def test_invalid_sweeps(pl40, tmp_path):
    with pytest.raises(ConfigError, match="cannot be varied"):
        sw.sweep(pl40, {"tank.colour": "1:2:2"}, progress=False)
    with pytest.raises(ConfigError, match="must be > 0"):
        sw.sweep(pl40, {"payload.mass": "-5:45:3kg"}, out=tmp_path / "x", progress=False)
    assert not (tmp_path / "x").exists()  # refused before anything was written
    with pytest.raises(ConfigError, match="static_friction"):
        sw.sweep(pl40, {"shuttle.kinetic_friction": "0.1:0.3:3"}, progress=False)
    with pytest.raises(ConfigError):
        sw.sweep(pl40, GRID, chunk_size=0, progress=False)
    with pytest.raises(ConfigError):
        sw.sweep(pl40, GRID, workers=2, scheduler="tcp://127.0.0.1:1", progress=False)


def test_progress_bar_does_not_break(pl40, capsys):
    df = sw.sweep(pl40, {"payload.mass": "10:20:2kg"}, progress=True)
    assert len(df) == 2
    assert "cases" in capsys.readouterr().err


# -- command line -----------------------------------------------------------


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_cli_grid_sweep(tmp_path):
    out = tmp_path / "sweep.parquet"
    res = invoke("sweep", PL40, "--vary", "tank.pressure_gauge=6:10:3bar",
                 "--vary", "payload.mass=10:40:3kg", "--out", out, "--chunk-size", 4,
                 "--no-progress")
    assert res.exit_code == 0, res.stderr
    assert out.is_dir() and len(chunk_files(out)) == 3
    assert "9 cases" in res.stdout and "ok 9" in res.stdout and str(out) in res.stdout
    assert "cases/s" in res.stdout
    df = sw.load_sweep(out)
    assert len(df) == 9 and (df["status"] == "ok").all()
    # again without --resume: refused; with it: nothing to do (chunk size from the directory)
    res = invoke("sweep", PL40, "--vary", "tank.pressure_gauge=6:10:3bar",
                 "--vary", "payload.mass=10:40:3kg", "--out", out)
    assert res.exit_code == 2 and "--resume" in res.stderr
    res = invoke("sweep", PL40, "--vary", "tank.pressure_gauge=6:10:3bar",
                 "--vary", "payload.mass=10:40:3kg", "--out", out, "--resume", "--no-progress")
    assert res.exit_code == 0, res.stderr
    assert "0 cases computed" in res.stdout


def test_cli_sample_and_set(tmp_path):
    out = tmp_path / "lhs"
    res = invoke("sweep", PL40, "--sample", "lhs", "--n", 6, "--seed", 1,
                 "--range", "payload.mass=10:40kg", "--set", "tank.pressure_gauge=8bar",
                 "--out", out, "--no-progress")
    assert res.exit_code == 0, res.stderr
    manifest = sw.read_manifest(out)
    assert manifest["config"]["tank"]["pressure_gauge"] == 8e5
    assert manifest["sweep"]["method"] == "lhs" and manifest["sweep"]["seed"] == 1
    assert len(sw.load_sweep(out)) == 6


@pytest.mark.parametrize("args, message", [
    (["--vary", "tank.colour=1:2:2"], "cannot be varied"),
    (["--vary", "payload.mass=-5:45:3kg"], "must be > 0"),
    (["--vary", "payload.mass=5:45:3bar"], "expected a mass"),
    (["--vary", "payload.mass"], "PATH=SPEC"),
    (["--vary", "payload.mass=5kg", "--vary", "payload.mass=6kg"], "twice"),
    ([], "nothing to vary"),
    (["--range", "payload.mass=5:45kg"], "--sample"),
    (["--sample", "lhs", "--n", "4"], "--range"),
    (["--sample", "lhs", "--range", "payload.mass=5:45kg"], "--n"),
    (["--sample", "lhs", "--n", "4", "--vary", "payload.mass=5kg",
      "--range", "payload.mass=5:45kg"], "do not mix"),
    (["--vary", "payload.mass=5kg", "--workers", "2", "--scheduler", "tcp://x:1"], "not both"),
    (["--vary", "payload.mass=5kg", "--set", "tank.volume=-1"], "tank.volume"),
])
def test_cli_invalid_input(tmp_path, args, message):
    out = tmp_path / "out"
    res = invoke("sweep", PL40, "--out", out, "--no-progress", *args)
    assert res.exit_code == 2, (res.stdout, res.stderr)
    assert message in res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    assert not out.exists()


def test_cli_failed_sweep_exit_3(tmp_path, monkeypatch):
    import uavlaunch.engine.batch as batch

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(batch, "simulate_designs", broken)
    res = invoke("sweep", PL40, "--vary", "payload.mass=10:40:3kg", "--out", tmp_path / "o",
                 "--no-progress")
    assert res.exit_code == 3
    assert "boom" in res.stderr and "--resume" in res.stderr


def test_no_designs_give_an_empty_frame_with_the_columns(pl40):
    """Zero designs (an empty variation, as a filter can leave) are not an
    error: the frame is empty and has the columns of a one-design frame
    (the range check once failed on numpy's reduction of an empty array)."""
    one = simulate_designs(pl40, {"payload.mass": np.array([12.0])})
    none = simulate_designs(pl40, {"payload.mass": np.array([])})
    assert len(none) == 0
    assert list(none.columns) == list(one.columns)
    assert one["status"].iloc[0] == "ok"
