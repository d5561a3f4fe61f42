"""Global lunar maps read from GeoTIFFs by windowed reads only, sampled where a camera looks.

Any Moon CRS that PROJ understands works (geographic ``IAU_2015:30100``, equirectangular
``+proj=eqc +R=1737400``; longitudes 0-360 or -180..180). Only the window a patch needs is read, so a
6 GB mosaic never enters memory whole: memory is bounded by the patch's footprint in map pixels (a
patch over a pole needs full-width rows, still a few tens of MB at 100 m/px).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pyproj
import rasterio
from rasterio.windows import Window

from trn.geo.cameras import Camera, Pose
from trn.geo.constants import R_MOON

log = logging.getLogger(__name__)

#: Bodies accepted as "the Moon": sphere/ellipsoid semi-major axis within this of R_MOON.
MOON_RADIUS_TOLERANCE = 0.01


class MapError(ValueError):
    """A map file that cannot be used; the message names the file and the reason."""


def moon_crs(crs, path: str | Path) -> pyproj.CRS:
    if crs is None:
        raise MapError(f"{path}: the GeoTIFF has no CRS; trn needs a Moon CRS (e.g. IAU_2015:30100)")
    try:
        pcrs = pyproj.CRS.from_wkt(crs.to_wkt())
    except pyproj.exceptions.CRSError as exc:
        raise MapError(f"{path}: unreadable CRS: {exc}") from exc
    a = pcrs.ellipsoid.semi_major_metre if pcrs.ellipsoid else float("nan")
    if not abs(a - R_MOON) <= MOON_RADIUS_TOLERANCE * R_MOON:
        raise MapError(
            f"{path}: CRS '{pcrs.name}' is on a body of radius {a:.0f} m, not the Moon ({R_MOON:.0f} m); "
            "trn refuses Earth (or other) CRSs rather than sample the wrong places"
        )
    return pcrs


def bilinear(block: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Bilinear values of `block` (H, W) at fractional (rows, cols), clamped to its edges: what
    scipy.ndimage.map_coordinates(order=1, mode="nearest") gives, to float32 rounding, at half its cost (four
    gathers, no spline machinery: the render's hot loop)."""
    H, W = block.shape
    rows, cols = np.clip(rows, 0.0, H - 1.0), np.clip(cols, 0.0, W - 1.0)
    r0, c0 = np.minimum(rows.astype(np.intp), max(H - 2, 0)), np.minimum(cols.astype(np.intp), max(W - 2, 0))
    fr, fc = (rows - r0).astype(np.float32), (cols - c0).astype(np.float32)
    flat, i = block.ravel(), r0 * W + c0
    down, right = (W if H > 1 else 0), (1 if W > 1 else 0)
    top = flat[i] * (1 - fc) + flat[i + right] * fc
    bottom = flat[i + down] * (1 - fc) + flat[i + down + right] * fc
    return top * (1 - fr) + bottom * fr


def normalize_percentile(image: np.ndarray, low: float = 1.0, high: float = 99.0) -> np.ndarray:
    """The paper's percentile contrast normalisation: [p_low, p_high] -> [0, 255] uint8 (NaN -> 0)."""
    finite = np.isfinite(image)
    if not finite.any():
        return np.zeros(image.shape, np.uint8)
    lo, hi = np.percentile(image[finite], [low, high])
    scale = 255.0 / (hi - lo) if hi > lo else 0.0
    out = np.clip((np.where(finite, image, lo) - lo) * scale, 0, 255)
    return np.rint(out).astype(np.uint8)


class GeoTiffMap:
    """A global (or regional) lunar raster; ``sample`` and ``render`` read only what they need."""

    def __init__(self, path: str | Path, band: int = 1, radius: float = R_MOON):
        self.path = Path(path)
        if not self.path.is_file():
            raise MapError(f"{self.path}: no such map file")
        try:
            self.ds = rasterio.open(self.path)
        except rasterio.errors.RasterioIOError as exc:
            raise MapError(f"{self.path}: not a readable GeoTIFF ({exc})") from exc
        if not 1 <= band <= self.ds.count:
            raise MapError(f"{self.path}: band {band} requested, the file has {self.ds.count}")
        self.band = band
        self.crs = moon_crs(self.ds.crs, self.path)
        self.radius = radius
        geographic = pyproj.CRS.from_proj4(f"+proj=longlat +R={radius} +no_defs +type=crs")
        self.to_map = pyproj.Transformer.from_crs(geographic, self.crs, always_xy=True)
        t = self.ds.transform
        if t.b != 0 or t.d != 0:
            raise MapError(f"{self.path}: rotated rasters are not supported (transform {tuple(t)[:6]})")
        self.left, self.top, self.xres, self.yres = t.c, t.f, t.a, t.e  # yres < 0 for north-up
        x_east, _ = self.to_map.transform(90.0, 0.0)
        x_west, _ = self.to_map.transform(-90.0, 0.0)
        self.period = 2.0 * abs(x_east - x_west)  # one turn of longitude, in map x units
        self.is_global = abs(self.ds.width * abs(self.xres) - self.period) < 1.5 * abs(self.xres)
        self.nodata = self.ds.nodata
        self.bytes_read = 0

    def close(self) -> None:
        self.ds.close()

    def __enter__(self) -> GeoTiffMap:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def pixel_coords(self, lat_deg: np.ndarray, lon_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fractional (col, row) of each point, with pixel centers at integers."""
        x, y = self.to_map.transform(np.asarray(lon_deg, float), np.asarray(lat_deg, float))
        x, y = np.asarray(x, float), np.asarray(y, float)
        if self.is_global:
            x = self.left + np.mod(x - self.left, self.period)
        return (x - self.left) / self.xres - 0.5, (y - self.top) / self.yres - 0.5

    def _ensure(self, row0: int, row1: int, col0: int, col1: int) -> None:
        """Hook before a read: maps built on demand (the synthetic world) make the window exist."""

    def _read(self, row0: int, row1: int, col0: int, col1: int) -> np.ndarray:
        """Rows row0..row1 and columns col0..col1 (inclusive; columns may run past either edge of a
        global map and wrap) as float32 with NaN for nodata."""
        self._ensure(row0, row1, col0, col1)
        W = self.ds.width
        pieces, c = [], col0
        while c <= col1:
            start = c % W if self.is_global else c
            n = min(col1 - c + 1, W - start)
            win = Window(start, row0, n, row1 - row0 + 1)
            pieces.append(self.ds.read(self.band, window=win, out_dtype="float32"))
            c += n
        block = pieces[0] if len(pieces) == 1 else np.concatenate(pieces, axis=1)
        self.bytes_read += block.size * np.dtype(self.ds.dtypes[self.band - 1]).itemsize
        if self.nodata is not None and not np.isnan(self.nodata):
            block[block == self.nodata] = np.nan
        return block

    def sample(self, lat_deg: np.ndarray, lon_deg: np.ndarray) -> np.ndarray:
        """Bilinear values at the points (any shape); NaN outside a regional map or on nodata."""
        lat_deg, lon_deg = np.asarray(lat_deg, float), np.asarray(lon_deg, float)
        shape = lat_deg.shape
        cols, rows = self.pixel_coords(lat_deg.ravel(), lon_deg.ravel())
        H, W = self.ds.height, self.ds.width
        out = np.full(cols.shape, np.nan, np.float32)
        rows = np.clip(rows, 0.0, H - 1.0)  # half a pixel beyond the first/last row: edge value
        if self.is_global:
            # Unwrap around one of the points so a patch across the seam is one contiguous window (a
            # patch spans far less than half the globe; one over a pole reads full rows either way).
            ref = cols[0]
            cols = ref + np.mod(cols - ref + W / 2.0, W) - W / 2.0
            inside = np.ones(cols.shape, bool)
        else:
            inside = (cols >= -0.5) & (cols <= W - 0.5)
            cols = np.clip(cols, 0.0, W - 1.0)
        if not inside.any():
            return out.reshape(shape)
        c, r = cols[inside], rows[inside]
        col0, col1 = int(np.floor(c.min())), int(np.floor(c.max())) + 1
        row0, row1 = int(np.floor(r.min())), min(int(np.floor(r.max())) + 1, H - 1)
        if not self.is_global:
            col1 = min(col1, W - 1)
        block = self._read(row0, row1, col0, col1)
        out[inside] = bilinear(block, r - row0, c - col0)
        return out.reshape(shape)

    def render(self, camera: Camera, pose: Pose) -> np.ndarray:
        """The raw map values seen by every pixel (H, W) float32; NaN where the camera sees no surface."""
        pts, ok = camera.surface_points(pose)
        # Points on the sphere: latitude from z alone is cheaper than the general unit_to_latlon.
        norm = np.sqrt(np.einsum("...i,...i->...", pts, pts))
        with np.errstate(invalid="ignore", divide="ignore"):  # a pixel that sees no surface: masked below
            lat = np.degrees(np.arcsin(np.clip(pts[..., 2] / norm, -1.0, 1.0)))
        lon = np.degrees(np.arctan2(pts[..., 1], pts[..., 0]))
        image = self.sample(lat, lon)
        image[~ok] = np.nan
        return image
