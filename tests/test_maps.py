"""Map sources on GeoTIFFs the tests write: craters land where the camera says, in any Moon CRS."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.maps_helpers import EQC, GEOGRAPHIC, blob_image, centroid, write_global
from trn.data.maps import GeoTiffMap, MapError, normalize_percentile
from trn.geo.cameras import OrthoCamera, PinholeCamera, nadir_pose
from trn.geo.constants import R_MOON
from trn.geo.frames import latlon_to_unit, latlonalt_to_xyz

# Patch centers: equator, +-80 deg, straddling the antimeridian (both sides).
CENTERS = [(0.0, 0.0), (80.0, 30.0), (-80.0, -100.0), (0.3, 179.9), (45.0, -179.95)]


def offset(lat, lon, east_km=10.0, north_km=6.0):
    """A point east_km/north_km from (lat, lon): where each test crater sits, off the patch center."""
    dlat = np.degrees(north_km / (R_MOON / 1e3))
    dlon = np.degrees(east_km / (R_MOON / 1e3) / np.cos(np.radians(lat)))
    return lat + dlat, (lon + dlon + 180.0) % 360.0 - 180.0


BLOBS = [offset(*c) for c in CENTERS]


@pytest.fixture(scope="module")
def blob_map(tmp_path_factory) -> Path:
    img = blob_image(3600, 1800, -180.0, BLOBS).astype(np.float32)
    return write_global(tmp_path_factory.mktemp("maps") / "blobs.tif", img)


def pose_at(lat, lon):
    return nadir_pose(latlonalt_to_xyz(np.radians(lat), np.radians(lon), 100e3))


@pytest.mark.parametrize("center,blob", list(zip(CENTERS, BLOBS, strict=True)))
def test_crater_appears_where_the_ortho_camera_projects_it(blob_map, center, blob):
    camera = OrthoCamera()
    pose = pose_at(*center)
    with GeoTiffMap(blob_map) as m:
        image = m.render(camera, pose)
    uv, seen = camera.project(pose, latlon_to_unit(*np.radians(blob))[None] * R_MOON)
    assert seen[0]
    assert np.abs(centroid(image, 10.0) - uv[0]).max() < 0.1


def test_crater_appears_near_the_pinhole_projection(blob_map):
    # Perspective skews a blob's centroid slightly towards the image center; 0.3 px bounds it.
    camera = PinholeCamera()
    for center, blob in zip(CENTERS, BLOBS, strict=True):
        pose = pose_at(*center)
        with GeoTiffMap(blob_map) as m:
            image = m.render(camera, pose)
        uv, _ = camera.project(pose, latlon_to_unit(*np.radians(blob))[None] * R_MOON)
        assert np.abs(centroid(image, 10.0) - uv[0]).max() < 0.3


@pytest.fixture(scope="module")
def wac_like(tmp_path_factory) -> dict[str, Path]:
    """uint8 equirectangular maps of the same Moon: metres or degrees, -180..180 or 0..360."""
    folder = tmp_path_factory.mktemp("wac")
    rng = np.random.default_rng(0)
    base = blob_image(2048, 1024, -180.0, BLOBS, sigma_km=20.0) + rng.normal(0, 3, (1024, 2048))
    img = np.clip(base, 0, 255).astype(np.uint8)
    shifted = np.roll(img, -1024, axis=1)  # column 0 at 0 deg E
    return {
        "eqc_180": write_global(folder / "eqc_180.tif", img, -180.0, EQC),
        "eqc_360": write_global(folder / "eqc_360.tif", shifted, 0.0, EQC),
        "geo_180": write_global(folder / "geo_180.tif", img, -180.0, GEOGRAPHIC),
        "geo_360": write_global(folder / "geo_360.tif", shifted, 0.0, GEOGRAPHIC),
    }


@pytest.mark.parametrize("center", CENTERS)
def test_wac_like_maps_give_the_same_patch_in_every_convention(wac_like, center):
    camera = OrthoCamera()
    pose = pose_at(*center)
    patches = {}
    for name, path in wac_like.items():
        with GeoTiffMap(path) as m:
            assert m.is_global
            patches[name] = m.render(camera, pose)
    ref = patches["eqc_180"]
    assert np.isfinite(ref).all()
    for name, patch in patches.items():
        np.testing.assert_allclose(patch, ref, atol=1e-3, err_msg=name)


def test_patch_reads_only_a_window(wac_like):
    with GeoTiffMap(wac_like["eqc_180"]) as m:
        m.render(OrthoCamera(), pose_at(10.0, 50.0))
        assert m.bytes_read < 0.01 * m.ds.width * m.ds.height


def test_normalize_percentile_stretches_to_full_range():
    img = np.linspace(0, 1, 10_000).reshape(100, 100)
    img[0, 0] = np.nan
    out = normalize_percentile(img, 1, 99)
    assert out.dtype == np.uint8 and out.min() == 0 and out.max() == 255 and out[0, 0] == 0


def test_missing_crs_is_refused(tmp_path):
    path = write_global(tmp_path / "nocrs.tif", np.zeros((90, 180), np.uint8), crs=None)
    with pytest.raises(MapError, match=r"nocrs\.tif.*no CRS"):
        GeoTiffMap(path)


def test_earth_crs_is_refused(tmp_path):
    path = write_global(tmp_path / "earth.tif", np.zeros((90, 180), np.uint8), crs="EPSG:4326")
    with pytest.raises(MapError, match=r"earth\.tif.*not the Moon"):
        GeoTiffMap(path)


def test_corrupt_and_missing_files_are_named(tmp_path):
    good = write_global(tmp_path / "good.tif", np.zeros((90, 180), np.uint8))
    truncated = tmp_path / "truncated.tif"
    truncated.write_bytes(good.read_bytes()[:200])
    with pytest.raises(MapError, match="truncated.tif"):
        GeoTiffMap(truncated)
    (tmp_path / "text.tif").write_text("not a tiff")
    with pytest.raises(MapError, match="text.tif"):
        GeoTiffMap(tmp_path / "text.tif")
    with pytest.raises(MapError, match="absent.tif: no such map file"):
        GeoTiffMap(tmp_path / "absent.tif")
