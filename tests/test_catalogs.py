"""Catalog loaders, validation that names file/row/column, the NASA format, and the spatial index."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from trn import REPO_ROOT
from trn.data.catalog import (
    CatalogError,
    CraterIndex,
    read_head,
    read_lroc,
    read_lroc_head,
    read_nasa_csv,
    read_robbins,
    write_nasa_csv,
)
from trn.data.catalog.loaders import ROBBINS_COLUMNS
from trn.geo.cameras import OrthoCamera, nadir_pose
from trn.geo.frames import angular_distance, latlon_to_unit, latlonalt_to_xyz

CATALOGS = REPO_ROOT / "data" / "catalogs"


def robbins_csv(path: Path, n: int = 200, seed: int = 0, blank_ellipse_rows=(3, 7)) -> Path:
    """A file in the Robbins 2018 layout: 21 columns, longitudes 0-360 E, some rows without ellipses."""
    rng = np.random.default_rng(seed)
    df = pd.DataFrame({c: rng.uniform(0.1, 5, n) for c in ROBBINS_COLUMNS})
    df["CRATER_ID"] = [f"{i:02d}-1-{i:06d}" for i in range(n)]
    df["LAT_CIRC_IMG"] = rng.uniform(-90, 90, n)
    df["LON_CIRC_IMG"] = rng.uniform(0, 360, n)
    df["DIAM_CIRC_IMG"] = rng.uniform(1, 50, n)
    df = df.astype({"DIAM_ELLI_MAJOR_IMG": object, "DIAM_ELLI_MINOR_IMG": object, "DIAM_ELLI_ANGLE_IMG": object})
    for i in blank_ellipse_rows:
        df.loc[i, ["DIAM_ELLI_MAJOR_IMG", "DIAM_ELLI_MINOR_IMG", "DIAM_ELLI_ANGLE_IMG"]] = ""
    df.to_csv(path, index=False)
    return path


def test_shipped_real_catalogs_load():
    lroc, head = read_lroc(CATALOGS / "LROCCraters.csv"), read_head(CATALOGS / "HeadCraters.csv")
    assert len(lroc) > 19_000 and len(head) > 5_000
    assert lroc["diameter_km"].between(5, 20).all() and (head["diameter_km"] >= 20).all()
    both = read_lroc_head(CATALOGS / "LROCCraters.csv", CATALOGS / "HeadCraters.csv")
    assert len(both) == len(lroc) + len(head) and both["id"].is_unique
    assert both["lon"].between(-180, 180, inclusive="left").all()


def test_robbins_layout_longitudes_blank_ellipses_and_parquet_cache(tmp_path):
    path = robbins_csv(tmp_path / "robbins.csv")
    cat = read_robbins(path, cache_dir=tmp_path / "cache")
    assert len(cat) == 200 and cat.attrs["rows_without_ellipse"] == 2
    assert cat.loc[[3, 7], "major_km"].isna().all() and cat["major_km"].notna().sum() == 198
    raw = pd.read_csv(path)
    np.testing.assert_allclose(cat["lon"] % 360, raw["LON_CIRC_IMG"] % 360, atol=1e-9)
    assert cat["lon"].between(-180, 180, inclusive="left").all()
    (cached,) = (tmp_path / "cache" / "catalogs").glob("robbins2018_*.parquet")
    again = read_robbins(path, cache_dir=tmp_path / "cache")
    pd.testing.assert_frame_equal(again, cat)
    assert again.attrs["rows_without_ellipse"] == 2


@pytest.mark.parametrize(
    "column,value,message",
    [
        ("LAT_CIRC_IMG", "abc", r"data row 5, column 'lat': not a number: 'abc'"),
        ("LAT_CIRC_IMG", "95.0", r"data row 5, column 'lat': latitude outside \[-90, 90\]"),
        ("DIAM_CIRC_IMG", "-3.0", r"data row 5, column 'diameter_km': diameter must be positive"),
        ("DIAM_CIRC_IMG", "", r"data row 5, column 'diameter_km': empty \(NaN\) value"),
        ("CRATER_ID", "00-1-000000", r"data row 5, column 'id': duplicate id"),
        ("DIAM_ELLI_MAJOR_IMG", "big", r"data row 5, column 'DIAM_ELLI_MAJOR_IMG': not a number"),
    ],
)
def test_bad_robbins_values_are_named(tmp_path, column, value, message):
    path = robbins_csv(tmp_path / "bad.csv")
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    df.loc[4, column] = value
    df.to_csv(path, index=False)
    with pytest.raises(CatalogError, match=r"bad\.csv: " + message):
        read_robbins(path)


def test_missing_columns_are_listed(tmp_path):
    path = robbins_csv(tmp_path / "cols.csv")
    pd.read_csv(path).drop(columns=["DIAM_CIRC_IMG", "ARC_IMG"]).to_csv(path, index=False)
    with pytest.raises(CatalogError, match=r"cols\.csv: missing column\(s\) \['DIAM_CIRC_IMG', 'ARC_IMG'\]"):
        read_robbins(path)
    (tmp_path / "head.csv").write_text("Lon,Lat\n1,2\n")
    with pytest.raises(CatalogError, match=r"head\.csv: missing column\(s\) \['Diam_km'\]"):
        read_head(tmp_path / "head.csv")


def test_nasa_challenge_csv_round_trips(tmp_path):
    det = pd.DataFrame({"x": [10.5, 200.25], "y": [30.0, 40.75], "a": [5.0, 12.5], "b": [4.0, 12.0]})
    det = det.assign(theta_deg=[10.0, 170.0], image=["a.png", "b.png"], score=[0.9, 0.55])
    path = write_nasa_csv(det, tmp_path / "out.csv")
    header = path.read_text().splitlines()[0]
    assert header.startswith("ellipseCenterX(px),ellipseCenterY(px),ellipseSemimajor(px)")
    back = read_nasa_csv(path)
    pd.testing.assert_frame_equal(back[det.columns], det)


def test_cone_query_matches_brute_force_across_the_antimeridian_and_poles():
    rng = np.random.default_rng(3)
    n = 20_000
    cat = pd.DataFrame({"id": np.arange(n).astype(str), "lat": np.degrees(np.arcsin(rng.uniform(-1, 1, n))),
                        "lon": rng.uniform(-180, 180, n), "diameter_km": rng.uniform(1, 30, n)})  # fmt: skip
    index = CraterIndex(cat)
    for lat, lon in [(0, 179.99), (89.9, 0), (-45, -180)]:
        d = latlon_to_unit(np.radians(lat), np.radians(lon))
        brute = np.flatnonzero(angular_distance(index.unit, d) <= 0.05)
        np.testing.assert_array_equal(index.query_cone(d, 0.05), brute)


def test_field_of_view_query_on_a_robbins_sized_catalog_finds_what_the_camera_sees():
    rng = np.random.default_rng(4)
    n = 1_300_000
    cat = pd.DataFrame({"id": np.arange(n).astype(str), "lat": np.degrees(np.arcsin(rng.uniform(-1, 1, n))),
                        "lon": rng.uniform(-180, 180, n), "diameter_km": rng.uniform(1, 30, n)})  # fmt: skip
    index, camera = CraterIndex(cat), OrthoCamera()
    pose = nadir_pose(latlonalt_to_xyz(np.radians(20.0), np.radians(179.9), 100e3))
    idx, uv = index.in_view(camera, pose, min_diameter_km=10.0)
    _, seen_all = camera.project(pose, index.unit * index.radius)
    expected = np.flatnonzero(seen_all & (index.diameter_m >= 10e3))
    np.testing.assert_array_equal(idx, expected)
    assert len(idx) > 20 and camera.in_frame(uv).all()
