"""Tiny GeoTIFFs written by the tests: a global Moon raster with smooth crater-like blobs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rasterio
from rasterio.transform import from_origin

from trn.geo.constants import R_MOON
from trn.geo.frames import angular_distance, latlon_to_unit

GEOGRAPHIC = "IAU_2015:30100"
EQC = "+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=0 +x_0=0 +y_0=0 +R=1737400 +units=m +no_defs"


def blob_image(width: int, height: int, west_deg: float, blobs, sigma_km: float = 15.0) -> np.ndarray:
    """Global equirectangular grid (pixel centers) starting at `west_deg`, a Gaussian bump per blob."""
    lon = west_deg + (np.arange(width) + 0.5) * (360.0 / width)
    lat = 90.0 - (np.arange(height) + 0.5) * (180.0 / height)
    img = np.full((height, width), 10.0)
    reach = np.degrees(6 * sigma_km / (R_MOON / 1e3))
    for blat, blon in blobs:
        rows = np.flatnonzero(np.abs(lat - blat) < reach)  # only the band the bump can reach
        lat_g, lon_g = np.meshgrid(np.radians(lat[rows]), np.radians(lon), indexing="ij")
        d = angular_distance(latlon_to_unit(lat_g, lon_g), latlon_to_unit(np.radians(blat), np.radians(blon)))
        img[rows] += 200.0 * np.exp(-0.5 * (d * R_MOON / 1e3 / sigma_km) ** 2)
    return img


def write_global(path: Path, img: np.ndarray, west_deg: float = -180.0, crs: str | None = GEOGRAPHIC, dtype=None):
    height, width = img.shape
    scale = 1.0 if crs in (GEOGRAPHIC, None) or "longlat" in str(crs) or "4326" in str(crs) else np.pi * R_MOON / 180
    transform = from_origin(west_deg * scale, 90.0 * scale, 360.0 / width * scale, 180.0 / height * scale)
    profile = dict(driver="GTiff", width=width, height=height, count=1, dtype=dtype or img.dtype)
    profile.update(transform=transform, tiled=True, blockxsize=256, blockysize=256, compress="deflate")
    if crs is not None:
        profile["crs"] = crs
    with rasterio.open(path, "w", **profile) as ds:
        ds.write(img.astype(profile["dtype"]), 1)
    return path


def centroid(image: np.ndarray, background: float) -> np.ndarray:
    w = np.clip(image - background, 0, None)
    w = np.where(w > 0.05 * w.max(), w, 0)
    v, u = np.mgrid[0 : image.shape[0], 0 : image.shape[1]]
    return np.array([(w * u).sum() / w.sum(), (w * v).sum() / w.sum()])
