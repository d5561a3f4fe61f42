"""The catalog schema and its validation.

Columns: ``id`` (str), ``lat`` (deg N, planetocentric), ``lon`` (deg E in [-180, 180)), ``diameter_km``;
optional ellipse columns ``major_km``, ``minor_km``, ``angle_deg`` (NaN where a source has none).
Errors name the file, the data row (1-based, as a spreadsheet shows it after the header) and the column.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

REQUIRED = ["id", "lat", "lon", "diameter_km"]
ELLIPSE = ["major_km", "minor_km", "angle_deg"]


class CatalogError(ValueError):
    """A catalog file that cannot be used as it is; the message says where and why."""


def wrap_lon_deg(lon: pd.Series | np.ndarray) -> np.ndarray:
    """Longitudes into [-180, 180): Robbins uses 0-360 E, the LROC/Head catalogs -180..180."""
    return (np.asarray(lon, dtype=float) + 180.0) % 360.0 - 180.0


def where(source: str | Path, index, column: str | None = None) -> str:
    loc = f"{source}: data row {int(index) + 1}"
    return f"{loc}, column '{column}'" if column else loc


def require_columns(df: pd.DataFrame, columns: list[str], source: str | Path) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise CatalogError(f"{source}: missing column(s) {missing}; found {list(df.columns)}")


def numeric(df: pd.DataFrame, column: str, source: str | Path, allow_empty: bool = False) -> pd.Series:
    """A column as float; text names its first offending row, an empty cell too unless allowed."""
    raw = df[column]
    values = pd.to_numeric(raw, errors="coerce").astype(float)
    blank = raw.isna() | (raw.astype(str).str.strip() == "")
    bad = values.isna() & ~blank
    if bad.any():
        i = int(np.flatnonzero(bad.to_numpy())[0])
        raise CatalogError(f"{where(source, i, column)}: not a number: {raw.iloc[i]!r}")
    if not allow_empty and blank.any():
        i = int(np.flatnonzero(blank.to_numpy())[0])
        raise CatalogError(f"{where(source, i, column)}: empty (NaN) value; {int(blank.sum())} such row(s)")
    return values


def validate(df: pd.DataFrame, source: str | Path) -> pd.DataFrame:
    """Check a catalog in the schema; returns it with clean dtypes. Raises CatalogError naming the culprit."""
    require_columns(df, REQUIRED, source)
    out = pd.DataFrame({"id": df["id"].astype(str)})
    for column in ("lat", "lon", "diameter_km"):
        out[column] = numeric(df, column, source)
    for column in ELLIPSE:
        out[column] = numeric(df, column, source, allow_empty=True) if column in df else np.nan

    checks = [
        ("lat", (out["lat"] < -90) | (out["lat"] > 90), "latitude outside [-90, 90]"),
        ("lon", (out["lon"] < -360) | (out["lon"] > 360), "longitude outside [-360, 360]"),
        ("diameter_km", out["diameter_km"] <= 0, "diameter must be positive"),
        ("major_km", out["major_km"] <= 0, "ellipse axis must be positive"),
        ("minor_km", out["minor_km"] <= 0, "ellipse axis must be positive"),
    ]
    for column, bad, problem in checks:
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            value, count = out[column].iloc[i], int(bad.sum())
            raise CatalogError(f"{where(source, i, column)}: {problem}: {value!r} ({count} such row(s))")
    dup = out["id"].duplicated(keep="first")
    if dup.any():
        i = int(np.flatnonzero(dup.to_numpy())[0])
        raise CatalogError(f"{where(source, i, 'id')}: duplicate id {out['id'].iloc[i]!r}")
    out["lon"] = wrap_lon_deg(out["lon"])
    out.attrs["source"] = str(source)
    return out.reset_index(drop=True)
