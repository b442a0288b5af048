"""LaunchResult: exports record the version and the full config, read back
to the same numbers, and a saved config reproduces the run."""

import json

import pandas as pd
import pyarrow.parquet as pq
import pytest

from uavlaunch import __version__, simulate
from uavlaunch.config import launcher_from_dict


@pytest.fixture(scope="module")
def result(pl40):
    return simulate(pl40)


def test_csv_records_version_config_and_reads_back(result, tmp_path):
    path = result.save(tmp_path / "run.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == f"# uavlaunch {__version__}"
    config = json.loads(lines[1].removeprefix("# config: "))
    assert config == json.loads(json.dumps(result.config.to_dict()))
    df = pd.read_csv(path, comment="#")
    ts = result.timeseries
    assert list(df.columns) == list(ts.columns)
    pd.testing.assert_series_equal(df["shuttle_velocity"], ts["shuttle_velocity"],
                                   check_exact=False, rtol=1e-15)


def test_parquet_records_version_config_and_reads_back(result, tmp_path):
    path = result.save(tmp_path / "run.parquet")
    meta = json.loads(pq.read_schema(path).metadata[b"uavlaunch"])
    assert meta["uavlaunch_version"] == __version__
    assert meta["summary"]["launch_velocity"] == result.summary.launch_velocity
    df = pd.read_parquet(path)
    assert df["cylinder_pressure_abs"].equals(result.timeseries["cylinder_pressure_abs"])


def test_json_round_trip_reproduces_the_run(result, tmp_path):
    path = result.save(tmp_path / "run.json")
    data = json.loads(path.read_text())
    assert data["uavlaunch_version"] == __version__
    assert set(data["units"]) == set(result.timeseries.columns)
    again = simulate(launcher_from_dict(data["config"]))
    assert again.summary == result.summary


def test_result_is_immutable_and_renders(result):
    ts = result.timeseries
    ts.loc[:, "shuttle_velocity"] = 0.0
    assert result.timeseries["shuttle_velocity"].max() > 20  # the copy changed, not the result
    with pytest.raises(AttributeError):
        result.summary.launch_velocity = 1.0
    html = result._repr_html_()
    assert "launch velocity" in html and "25.48 m/s" in html and "Energy audit" in html
    text = result.info()
    assert "separation" in text and "stroke-end" in text


def test_unknown_output_format_is_refused(result, tmp_path):
    with pytest.raises(ValueError, match="unknown output format"):
        result.save(tmp_path / "run.xlsx")
