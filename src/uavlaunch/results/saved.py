"""Reading a saved launch back: :func:`load_result` of a ``.csv``,
``.parquet`` or ``.json`` file written by ``LaunchResult.save`` (or
``uavlaunch run --out``), with the launcher it was made with and the
version that made it."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..config import Launcher, launcher_from_dict
from .launch import Summary

if TYPE_CHECKING:
    import pandas as pd


class ResultFileError(ValueError):
    """A file that is not a saved uavlaunch result; the message says why."""


@dataclass(frozen=True)
class SavedResult:
    """A launch read back from a file.

    ``config`` is the validated :class:`~uavlaunch.config.Launcher` the file
    records (``simulate(saved.config)`` reproduces it), ``version`` the
    uavlaunch version that wrote it, ``summary`` the headline figures,
    ``timeseries`` the table with ``units``. A JSON file also holds
    ``events``, ``energy`` and ``solver``; CSV and Parquet files leave
    ``events`` and ``energy`` None.
    """

    path: Path
    version: str
    config: Launcher
    summary: Summary
    units: dict[str, str]
    _timeseries: pd.DataFrame = field(repr=False)
    solver: dict[str, Any] | None = None
    events: list[dict[str, Any]] | None = None
    energy: dict[str, Any] | None = None

    @property
    def timeseries(self) -> pd.DataFrame:
        """The time series (a copy), units in ``df.attrs["units"]``."""
        df = self._timeseries.copy()
        df.attrs["units"] = dict(self.units)
        return df


def load_result(path: str | Path) -> SavedResult:
    """Read a saved result (``.csv``, ``.parquet``/``.pq`` or ``.json``).

    Raises :class:`ResultFileError` for a missing file, an unknown format or
    a file without the uavlaunch metadata (version and config).
    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileError(f"{path}: file not found")
    ext = path.suffix.lower()
    if ext == ".csv":
        meta, df = _read_csv(path)
    elif ext in (".parquet", ".pq"):
        meta, df = _read_parquet(path)
    elif ext == ".json":
        import pandas as pd

        meta = _json(path.read_text(encoding="utf-8"), path)
        df = pd.DataFrame(meta.get("timeseries") or {})
    else:
        raise ResultFileError(f"{path}: unknown result format {ext!r} (use .csv, .parquet "
                              "or .json)")
    for key in ("uavlaunch_version", "config", "summary"):
        if key not in meta:
            raise ResultFileError(f"{path}: not a uavlaunch result (no {key!r} recorded)")
    for column in ("stage", "contact_mode"):
        if column in df.columns:
            df[column] = df[column].astype("category")
    return SavedResult(
        path=path,
        version=str(meta["uavlaunch_version"]),
        config=launcher_from_dict(meta["config"], source=str(path)),
        summary=Summary(**{k: _tuples(meta["summary"].get(k))
                           for k in Summary.__dataclass_fields__}),
        units=dict(meta.get("units") or {}),
        _timeseries=df,
        solver=meta.get("solver"),
        events=meta.get("events"),
        energy=meta.get("energy"),
    )


def _tuples(value: Any) -> Any:
    """JSON lists back to the tuples the result holds."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def _json(text: str, path: Path) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultFileError(f"{path}: not JSON ({exc})") from None
    if not isinstance(value, dict):
        raise ResultFileError(f"{path}: not a uavlaunch result (not a JSON object)")
    return value


def _read_csv(path: Path) -> tuple[dict[str, Any], pd.DataFrame]:
    meta: dict[str, Any] = {}
    with path.open(encoding="utf-8") as f:
        for line in f:
            if not line.startswith("#"):
                break
            text = line[1:].strip()
            if text.startswith("uavlaunch ") and "uavlaunch_version" not in meta:
                meta["uavlaunch_version"] = text.split(" ", 1)[1]
                continue
            name, sep, value = text.partition(": ")
            if sep:
                meta[name] = _json(value, path) if value.startswith("{") else value
    import pandas as pd

    return meta, pd.read_csv(path, comment="#")


def _read_parquet(path: Path) -> tuple[dict[str, Any], pd.DataFrame]:
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as exc:  # pyarrow's ArrowInvalid and friends
        raise ResultFileError(f"{path}: cannot read as Parquet ({exc})") from None
    raw = (table.schema.metadata or {}).get(b"uavlaunch")
    meta = _json(raw.decode(), path) if raw else {}
    return meta, table.to_pandas()
