"""Readers for the catalogs trn knows, each returning the one schema (see ``schema``)."""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path

import numpy as np
import pandas as pd

from trn.atomic import atomic_write
from trn.data.catalog.schema import ELLIPSE, CatalogError, numeric, require_columns, validate

log = logging.getLogger(__name__)

ROBBINS_COLUMNS = [
    "CRATER_ID", "LAT_CIRC_IMG", "LON_CIRC_IMG", "LAT_ELLI_IMG", "LON_ELLI_IMG", "LAT_ELLI_SD_IMG",
    "LON_ELLI_SD_IMG", "DIAM_CIRC_IMG", "DIAM_CIRC_SD_IMG", "DIAM_ELLI_MAJOR_IMG", "DIAM_ELLI_MINOR_IMG",
    "DIAM_ELLI_ANGLE_IMG", "DIAM_ELLI_MAJOR_SD_IMG", "DIAM_ELLI_MINOR_SD_IMG", "DIAM_ELLI_ANGLE_SD_IMG",
    "DIAM_ELLI_ECCEN_IMG", "DIAM_ELLI_ELLIP_IMG", "DIAM_ELLI_ECCEN_SD_IMG", "DIAM_ELLI_ELLIP_SD_IMG",
    "ARC_IMG", "PTS_RIM_IMG",
]  # fmt: skip
NASA_COLUMNS = [
    "ellipseCenterX(px)", "ellipseCenterY(px)", "ellipseSemimajor(px)", "ellipseSemiminor(px)",
    "ellipseRotation(deg)", "inputImage", "crater_classification",
]  # fmt: skip


def _read_csv(path: str | Path, **kwargs) -> pd.DataFrame:
    path = Path(path)
    if not path.is_file():
        raise CatalogError(f"{path}: no such catalog file")
    try:
        return pd.read_csv(path, **kwargs)
    except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError) as exc:
        raise CatalogError(f"{path}: not a readable CSV: {exc}") from exc


def read_head(path: str | Path) -> pd.DataFrame:
    """Head et al. (2010) LOLA catalog, D >= 20 km: columns Lon, Lat, Diam_km."""
    df = _read_csv(path)
    require_columns(df, ["Lon", "Lat", "Diam_km"], path)
    ids = [f"H{i:05d}" for i in range(len(df))]
    return validate(pd.DataFrame({"id": ids, "lat": df["Lat"], "lon": df["Lon"], "diameter_km": df["Diam_km"]}), path)


def read_lroc(path: str | Path) -> pd.DataFrame:
    """Povilaitis et al. (2018) LROC catalog, 5-20 km within +-60 deg: Diameter (km), Long, Lat."""
    df = _read_csv(path)
    require_columns(df, ["Diameter (km)", "Long", "Lat"], path)
    ids = [f"L{i:05d}" for i in range(len(df))]
    cat = pd.DataFrame({"id": ids, "lat": df["Lat"], "lon": df["Long"], "diameter_km": df["Diameter (km)"]})
    return validate(cat, path)


def read_lroc_head(lroc_path: str | Path, head_path: str | Path, min_diameter_km: float = 0.0) -> pd.DataFrame:
    """The real catalogs shipped in data/catalogs: LROC 5-20 km and Head >= 20 km (disjoint in size)."""
    cat = pd.concat([read_lroc(lroc_path), read_head(head_path)], ignore_index=True)
    cat = cat[cat["diameter_km"] >= min_diameter_km].reset_index(drop=True)
    cat.attrs["source"] = f"{lroc_path} + {head_path}"
    return cat


def read_robbins(path: str | Path, cache_dir: str | Path | None = None, min_diameter_km: float = 0.0) -> pd.DataFrame:
    """Robbins (2018) lunar crater database (1.3 M rows, 21 columns, longitudes 0-360 E).

    The parsed catalog is cached as parquet beside ``cache_dir`` keyed by the file's size and
    modification time, so later loads take well under a second. Rows without ellipse fits (38 in the
    published file) are kept with NaN ellipse columns and counted in ``attrs['rows_without_ellipse']``.
    """
    path = Path(path)
    if not path.is_file():
        raise CatalogError(f"{path}: no such catalog file")
    cached = None
    if cache_dir is not None:
        stat = path.stat()
        key = hashlib.sha256(f"{path.resolve()}|{stat.st_size}|{stat.st_mtime_ns}|v1".encode()).hexdigest()[:16]
        cached = Path(cache_dir) / "catalogs" / f"robbins2018_{key}.parquet"
        if cached.is_file():
            cat = pd.read_parquet(cached)
            cat.attrs.update(source=str(path), rows_without_ellipse=int(cat["major_km"].isna().sum()))
            return cat[cat["diameter_km"] >= min_diameter_km].reset_index(drop=True)

    df = _read_csv(path, dtype={"CRATER_ID": str}, low_memory=False)
    df.columns = [c.strip() for c in df.columns]
    require_columns(df, ROBBINS_COLUMNS, path)
    cat = pd.DataFrame(
        {
            "id": df["CRATER_ID"],
            "lat": df["LAT_CIRC_IMG"],
            "lon": df["LON_CIRC_IMG"],
            "diameter_km": df["DIAM_CIRC_IMG"],
            "major_km": numeric(df, "DIAM_ELLI_MAJOR_IMG", path, allow_empty=True),
            "minor_km": numeric(df, "DIAM_ELLI_MINOR_IMG", path, allow_empty=True),
            "angle_deg": numeric(df, "DIAM_ELLI_ANGLE_IMG", path, allow_empty=True),
        }
    )
    cat = validate(cat, path)
    n_no_ellipse = int(cat[ELLIPSE].isna().any(axis=1).sum())
    if n_no_ellipse:
        log.info("%s: %d row(s) without ellipse fits kept with NaN ellipse columns", path, n_no_ellipse)
    if cached is not None:
        cached.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(cached) as tmp:
            cat.to_parquet(tmp, index=False)
    cat.attrs.update(source=str(path), rows_without_ellipse=n_no_ellipse)
    return cat[cat["diameter_km"] >= min_diameter_km].reset_index(drop=True)


def read_nasa_csv(path: str | Path) -> pd.DataFrame:
    """NASA Crater Detection Challenge ellipses (pixels) -> x, y, a, b, theta_deg, image, classification.

    Centers are required; empty ellipse cells are read as NaN (trn writes them for a detected center whose
    rim could not be fitted)."""
    df = _read_csv(path)
    require_columns(df, NASA_COLUMNS, path)
    out = pd.DataFrame(
        {
            "x": numeric(df, "ellipseCenterX(px)", path),
            "y": numeric(df, "ellipseCenterY(px)", path),
            "a": numeric(df, "ellipseSemimajor(px)", path, allow_empty=True),
            "b": numeric(df, "ellipseSemiminor(px)", path, allow_empty=True),
            "theta_deg": numeric(df, "ellipseRotation(deg)", path, allow_empty=True),
            "image": df["inputImage"].astype(str),
            "classification": df["crater_classification"],
        }
    )
    for column in ("a", "b"):
        bad = out[column] <= 0
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            raise CatalogError(f"{path}: data row {i + 1}, column '{column}': semi-axis must be positive")
    extra = [c for c in df.columns if c not in NASA_COLUMNS]
    for column in extra:  # e.g. a detector's score column
        out[column] = df[column]
    return out


def write_nasa_csv(detections: pd.DataFrame, path: str | Path) -> Path:
    """Write x, y, a, b, theta_deg, image[, classification, extra columns] in the challenge format."""
    path = Path(path)
    out = pd.DataFrame(
        {
            "ellipseCenterX(px)": detections["x"],
            "ellipseCenterY(px)": detections["y"],
            "ellipseSemimajor(px)": detections["a"],
            "ellipseSemiminor(px)": detections["b"],
            "ellipseRotation(deg)": detections["theta_deg"],
            "inputImage": detections["image"],
            "crater_classification": detections.get("classification", pd.Series(-1, index=detections.index)),
        }
    )
    known = {"x", "y", "a", "b", "theta_deg", "image", "classification"}
    for column in detections.columns:
        if column not in known:
            out[column] = detections[column]
    path.parent.mkdir(parents=True, exist_ok=True)
    out.to_csv(path, index=False)
    return path
