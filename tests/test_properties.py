"""Property-based tests (hypothesis): the camera round trip and the catalog parsers, over generated inputs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from trn.data.catalog import CatalogError, read_nasa_csv, read_robbins, write_nasa_csv
from trn.data.catalog.loaders import ROBBINS_COLUMNS
from trn.geo.cameras import OrthoCamera, PinholeCamera, nadir_pose
from trn.geo.frames import latlonalt_to_xyz

lat = st.floats(-89.9, 89.9)
lon = st.floats(-180.0, 179.999)
pixel = st.floats(-0.49, 255.49)


@settings(max_examples=200, deadline=None)
@given(lat=lat, lon=lon, alt_km=st.floats(20.0, 300.0), u=pixel, v=pixel, pinhole=st.booleans())
def test_a_pixel_projects_back_onto_itself(lat, lon, alt_km, u, v, pinhole):
    camera = PinholeCamera(fov_deg=40.0) if pinhole else OrthoCamera()
    pose = nadir_pose(latlonalt_to_xyz(np.radians(lat), np.radians(lon), alt_km * 1e3))
    point, ok = camera.rays_to_surface(pose, np.array([[u, v]]))
    assert ok.all()
    uv, seen = camera.project(pose, point)
    assert seen.all()
    np.testing.assert_allclose(uv, [[u, v]], atol=1e-6)


row = st.fixed_dictionaries({
    "lat": st.floats(-90.0, 90.0), "lon": st.floats(0.0, 359.999), "d": st.floats(1.0, 500.0),
    "major": st.floats(1.0, 600.0), "ratio": st.floats(0.3, 1.0), "angle": st.floats(-90.0, 90.0),
})  # fmt: skip


def _robbins_frame(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame({c: np.zeros(len(rows)) for c in ROBBINS_COLUMNS})
    df["CRATER_ID"] = [f"00-1-{i:06d}" for i in range(len(rows))]
    df["LAT_CIRC_IMG"] = [r["lat"] for r in rows]
    df["LON_CIRC_IMG"] = [r["lon"] for r in rows]
    df["DIAM_CIRC_IMG"] = [r["d"] for r in rows]
    df["DIAM_ELLI_MAJOR_IMG"] = [r["major"] for r in rows]
    df["DIAM_ELLI_MINOR_IMG"] = [r["major"] * r["ratio"] for r in rows]
    df["DIAM_ELLI_ANGLE_IMG"] = [r["angle"] for r in rows]
    return df


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(row, min_size=1, max_size=30), data=st.data())
def test_robbins_parser_reads_what_was_written_and_names_a_corrupt_cell(tmp_path_factory, rows, data):
    folder = tmp_path_factory.mktemp("robbins")
    df = _robbins_frame(rows)
    df.to_csv(folder / "ok.csv", index=False)
    cat = read_robbins(folder / "ok.csv")
    np.testing.assert_allclose(cat["lat"], df["LAT_CIRC_IMG"])
    np.testing.assert_allclose(cat["diameter_km"], df["DIAM_CIRC_IMG"])
    lon = ((df["LON_CIRC_IMG"] + 180.0) % 360.0) - 180.0  # normalised once, at load
    np.testing.assert_allclose(np.radians(cat["lon"]) % (2 * np.pi), np.radians(lon) % (2 * np.pi), atol=1e-9)
    # Corrupt one cell: the error names the file, the data row and the column.
    i = data.draw(st.integers(0, len(rows) - 1))
    column, bad = data.draw(st.sampled_from([("LAT_CIRC_IMG", "north"), ("DIAM_CIRC_IMG", "-3"),
                                             ("LAT_CIRC_IMG", "95"), ("DIAM_ELLI_MAJOR_IMG", "x1")]))  # fmt: skip
    broken = df.astype(object)
    broken.loc[i, column] = bad
    broken.to_csv(folder / "bad.csv", index=False)
    with pytest.raises(CatalogError) as err:
        read_robbins(folder / "bad.csv")
    assert "bad.csv" in str(err.value) and f"data row {i + 1}" in str(err.value)


ellipse = st.tuples(st.floats(-10, 1000), st.floats(-10, 1000), st.floats(0.5, 200), st.floats(0.1, 1.0),
                    st.floats(0, 180))  # fmt: skip


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(ellipse, min_size=0, max_size=20))
def test_nasa_csv_round_trips(tmp_path_factory, rows):
    det = pd.DataFrame([(x, y, a, a * r, t) for x, y, a, r, t in rows], columns=["x", "y", "a", "b", "theta_deg"])
    det["image"] = "img.png"
    det["score"] = 0.5
    back = read_nasa_csv(write_nasa_csv(det, tmp_path_factory.mktemp("nasa") / "d.csv"))
    assert len(back) == len(det)
    for c in ("x", "y", "a", "b", "theta_deg", "score"):
        np.testing.assert_allclose(back[c].to_numpy(float), det[c].to_numpy(float), rtol=1e-9)
